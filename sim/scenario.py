"""Scenarios: a reference, three phases (nominal, perturbed parameters, shifted centre), a start.

The paper's experiment (section V-B): the circle x_r = cos(0.25 t), y_r = sin(0.25 t), three
cycles of 8 pi s (75.4 s); cycle 1 with nominal parameters, cycle 2 with the true parameters off
their nominal values by up to +-20 %, cycle 3 nominal with the centre shifted by (-0.2, -0.2) m;
start at (0.2, 0, 0).  The plant's parameters switch at the first control instant on or after a
phase boundary.

Cycle-2 perturbation (how the +-20 % is realised):

- ``worst-corner`` (default): the corner of the box that maximises the nominal linearisation's
  residual on the steady circle (:func:`sim.model.parameters.worst_case_corner`): c1 and c2 at
  -20 %, c3..c6 at +20 % (c3 more negative).  Chosen before any closed-loop result was seen.
- ``random``: each c_i uniform in [0.8, 1.2] c_0i, drawn from ``seed``.
- ``none``: nominal throughout.

The other references (``figure-eight``, ``rounded-square``) use the same three-phase plan over
three of their periods, so every figure and metric reads the same on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.model.parameters import draw_in_box, worst_case_corner
from sim.references import Circle, FigureEight, Reference, RoundedSquare
from vass_base.errors import InputError

SCENARIOS = ("paper", "figure-eight", "rounded-square")
PERTURBATIONS = ("worst-corner", "random", "none")


@dataclass(frozen=True)
class Phase:
    """One phase of a scenario.

    Parameters
    ----------
    name
        Its name (``nominal``, ``perturbed``, ...).
    start_s, end_s
        Its time span (s).
    parameter_factors
        Factors on the model's parameters c1..c6 during it.
    centre_offset
        Offset of the reference's centre during it (m).
    """

    name: str
    start_s: float
    end_s: float
    parameter_factors: tuple[float, ...] = (1.0,) * 6
    centre_offset: tuple[float, float] = (0.0, 0.0)

    def to_dict(self) -> dict:
        return {"name": self.name, "start_s": self.start_s, "end_s": self.end_s,
                "parameter_factors": list(self.parameter_factors),
                "centre_offset_m": list(self.centre_offset)}


@dataclass(frozen=True)
class Scenario:
    """A reference with its phases and the robot's start pose.

    Parameters
    ----------
    name
        The scenario's name (``paper``, ``figure-eight``, ...).
    reference
        The reference path.
    phases
        Its phases, in time order.
    start_pose
        The robot's start pose (x, y in m, theta in rad).
    perturbation
        How the parameters differ from nominal in cycle 2 (``worst-corner``, ``random``,
        ``none``).
    description
        One line for the run's meta.json.
    """

    name: str
    reference: Reference
    phases: tuple[Phase, ...]
    start_pose: tuple[float, float, float]
    perturbation: str = "worst-corner"
    description: str = field(default="", compare=False)

    @property
    def duration(self) -> float:
        return self.phases[-1].end_s

    def phase_index(self, t: np.ndarray) -> np.ndarray:
        """0-based phase of each time (the last phase continues past its end)."""
        starts = np.array([p.start_s for p in self.phases[1:]])
        return np.searchsorted(starts, np.asarray(t) + 1e-12, side="right")

    def reference_at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference position, velocity, acceleration at times t, each (K, 2).

        The centre shift is a step in position; the reference generator's velocity and
        acceleration do not contain it (the step enters the controllers through the error).
        """
        pos, vel, acc = self.reference.evaluate(t)
        offsets = np.array([p.centre_offset for p in self.phases])[self.phase_index(t)]
        return pos + offsets, vel, acc

    def factors(self) -> np.ndarray:
        """(P, 6) parameter factors of the phases."""
        return np.array([p.parameter_factors for p in self.phases])

    def to_dict(self) -> dict:
        ref = {"type": type(self.reference).__name__}
        ref.update({k: (list(v) if isinstance(v, tuple) else v)
                    for k, v in vars(self.reference).items()})
        return {"name": self.name, "reference": ref, "start_pose": list(self.start_pose),
                "perturbation": self.perturbation, "duration_s": self.duration,
                "description": self.description}


def make_scenario(name: str = "paper", perturbation: str = "worst-corner", seed: int | None = 0,
                  bound: float = 0.2) -> Scenario:
    """Build a scenario by name (``paper``, ``figure-eight``, ``rounded-square``).

    Parameters
    ----------
    perturbation : {"worst-corner", "random", "none"}
        How the true parameters differ from nominal in phase 2.
    seed : int
        Seed of the ``random`` perturbation.
    bound : float
        Half-width of the uncertainty box, as a fraction (0.2 = +-20 %).
    """
    if name not in SCENARIOS:
        raise InputError(f"unknown scenario {name!r}; choose one of {', '.join(SCENARIOS)}")
    if perturbation not in PERTURBATIONS:
        raise InputError(f"unknown perturbation {perturbation!r}; choose one of "
                         f"{', '.join(PERTURBATIONS)}")
    if not 0 <= bound < 1:
        raise InputError(f"uncertainty bound must be in [0, 1) (got {bound})")
    if perturbation == "worst-corner":
        factors = tuple(float(f) for f in worst_case_corner(bound))
    elif perturbation == "random":
        factors = tuple(float(f) for f in draw_in_box(np.random.default_rng(seed), 1, bound)[0])
    else:
        factors = (1.0,) * 6
    if name == "paper":
        reference: Reference = Circle(radius=1.0, rate=0.25)
        start = (0.2, 0.0, 0.0)
        text = "the paper's circle, 3 cycles: nominal, perturbed parameters, centre shifted"
    elif name == "figure-eight":
        reference = FigureEight(size=1.0, rate=0.25)
        start = (-0.6, 0.0, 0.0)
        text = "figure-eight (lemniscate of Gerono, 2 x 1 m), same three phases"
    else:
        reference = RoundedSquare(half_side=1.0, rate=0.25)
        start = (0.2, 0.0, 0.0)
        text = "rounded square x^4 + y^4 = 1, same three phases"
    period = reference.period
    phases = (Phase("cycle 1: nominal", 0.0, period),
              Phase("cycle 2: parameters perturbed", period, 2 * period, factors),
              Phase("cycle 3: centre shifted", 2 * period, 3 * period,
                    centre_offset=(-0.2, -0.2)))
    return Scenario(name, reference, phases, start, perturbation, text)


def with_duration(scenario: Scenario, duration: float) -> Scenario:
    """The scenario cut (or its last phase extended) to ``duration`` seconds."""
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds (got {duration})")
    phases = []
    for p in scenario.phases:
        if p.start_s >= duration:
            break
        phases.append(Phase(p.name, p.start_s, min(p.end_s, duration), p.parameter_factors,
                            p.centre_offset))
    last = phases[-1]
    phases[-1] = Phase(last.name, last.start_s, duration, last.parameter_factors,
                       last.centre_offset)
    return Scenario(scenario.name, scenario.reference, tuple(phases), scenario.start_pose,
                    scenario.perturbation, scenario.description)
