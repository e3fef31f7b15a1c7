"""The robot world: a Pioneer P3-AT skid-steer model under HOST, ST and PID tracking control,
the paper's scenario, odometry, the simulation loop, and the renderer of synthetic overhead
footage (which uses :mod:`calib`'s camera model, so footage and calibration share one geometry).

Entry points: :func:`simulate` (one run), :func:`write_run` / :func:`read_run` (run folders),
:func:`run_monte_carlo` (a batch of robots with parameters drawn in the uncertainty box).  They
are the real functions, with their signatures and docstrings, imported when first used (PEP 562)
so that ``import sim`` is cheap.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = ["SimulationResult", "read_run", "run_monte_carlo", "simulate", "write_run"]

#: Where each entry point lives.
_EXPORTS = {
    "SimulationResult": "sim.result", "read_run": "sim.io", "run_monte_carlo": "sim.montecarlo",
    "simulate": "sim.api", "write_run": "sim.io",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
