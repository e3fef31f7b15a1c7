"""Tracking controllers (HOST, ST, PID) and the feedback linearisation they share.

Each controller is a frozen dataclass of gains with pure functions of arrays:
``output(z, e, de) -> nu`` (the virtual input, d^2 e/dt^2 wanted, (2, N) m/s^2),
``integrand(z, e, de) -> dz/dt`` (its integral terms), both at once by
``output_and_integrand``, and ``step(z, e, de) -> (nu, integrand)`` where ``integrand()``
computes dz/dt from the same intermediate values when called (in the same step): the loop calls
it only when some robot's integrator is not held by the anti-windup.  The simulation loop owns
the integrator state ``z`` and integrates it (or holds it), as python-control keeps model,
controller and simulation apart.
"""

from sim.control.host import HostController, host_terms
from sim.control.linearisation import linearising_inputs
from sim.control.pid import PidController
from sim.control.st import SuperTwistingController, signed_power

CONTROLLERS = ("host", "st", "pid")


def gain_names(controller_class: type) -> tuple[str, ...]:
    """The gains a controller class takes (its dataclass fields, less bookkeeping ones)."""
    from dataclasses import fields

    return tuple(f.name for f in fields(controller_class) if f.init
                 and not f.name.endswith("_name") and f.name != "preset_name")


def make_controller(name: str, preset: str = "paper", **gains: float):
    """A controller by name (``host``, ``st``, ``pid``) with its preset and overridden gains."""
    from vass_base.errors import InputError

    key = str(name).lower()
    classes = {"host": HostController, "st": SuperTwistingController, "pid": PidController}
    if key in classes:
        known = gain_names(classes[key])
        unknown = sorted(set(gains) - set(known))
        if unknown:
            owners = [other for other, cls in classes.items()
                      if other != key and set(unknown) <= set(gain_names(cls))]
            hint = f" ({'/'.join(owners).upper()}'s)" if owners else ""
            raise InputError(f"{key.upper()} has no gain {', '.join(unknown)}{hint}; its gains "
                             f"are {', '.join(known)}")
    if key == "host":
        return HostController.preset(preset, **gains)
    if key == "st":
        return SuperTwistingController(**gains)
    if key == "pid":
        return PidController(**gains)
    raise InputError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")


__all__ = ["CONTROLLERS", "HostController", "PidController", "SuperTwistingController",
           "host_terms", "linearising_inputs", "make_controller", "signed_power"]
