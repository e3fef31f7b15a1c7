"""What a robot log is once read: a time-sorted table on the robot's clock, and its phases.

Every reader (CSV, MATLAB, ROS bags) returns a :class:`RobotLog`, so the alignment never needs to
know where a log came from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pandas as pd

#: Columns every log must have (seconds, metres).  ``theta`` (rad) is needed for the LED's lever
#: arm and is strongly recommended; a log without it can still be aligned (see the alignment docs).
REQUIRED_COLUMNS = ("t", "x", "y")

#: The contract's log.csv columns (docs/design.md, "Files"), plus the simulator's ``phase``.
KNOWN_COLUMNS = ("t", "x", "y", "theta", "v", "omega", "v_r", "omega_r", "x_r", "y_r", "phase")


@dataclass(frozen=True)
class Phase:
    """A named part of a run (a cycle of the paper's scenario), on the robot's clock.

    Parameters
    ----------
    name
        As given in meta.json (e.g. ``"cycle 1"``).
    start_s, end_s
        Start and end on the log's clock (s).
    """

    name: str
    start_s: float
    end_s: float


@dataclass(frozen=True)
class RobotLog:
    """A robot's log, validated: strictly increasing times, finite positions.

    Parameters
    ----------
    table
        Columns ``t`` (s, robot clock), ``x``, ``y`` (m, log frame), optionally ``theta`` (rad)
        and any of ``v, omega, v_r, omega_r, x_r, y_r, phase``.
    source
        Where it was read from (a path, with the topic for bags), for messages.
    phases
        Parts of the run to report separately (empty when the log has none).
    meta
        The simulator's meta.json beside the log, when there is one (else empty).
    warnings
        What the reader repaired or noticed (e.g. dropped NaN rows), one line each.
    """

    table: pd.DataFrame
    source: str
    phases: tuple[Phase, ...] = ()
    meta: dict[str, Any] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def has_heading(self) -> bool:
        """Whether the log gives the robot's heading ``theta``."""
        return "theta" in self.table.columns

    @property
    def duration_s(self) -> float:
        """Time between the first and the last row (s)."""
        t = self.table["t"].to_numpy()
        return float(t[-1] - t[0])
