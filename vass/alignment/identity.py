"""Which robot is which, from their own logs: for robots whose markers look alike.

Each robot the camera tracked is aligned with each log, and the joint fit's robust residual in
units of the camera's noise is the cost (:mod:`vass.alignment.reliability`: about 1 for the
right log, tens for another run of the same path).  The assignment minimising the total cost
(Hungarian method) is kept; its margin is, over the robots, the smallest ratio of the next
best log's cost to the assigned one's.  A margin below :data:`MIN_MARGIN` means two logs
describe a robot about equally well, and the assignment is refused rather than guessed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from vass.alignment.options import AlignOptions
from vass.formats.track_csv import read_track, robots_in_track
from vass_base.errors import InputError

#: Least ratio of the runner-up's cost to the assigned one's for an assignment to stand: the
#: right log leaves ~1x the camera's noise and another run of the same path ~20x, so 2 is far
#: from both; two logs within a factor 2 cannot be told apart by their fit.
MIN_MARGIN = 2.0


@dataclass(frozen=True)
class LogAssignment:
    """Robots matched to logs.

    Attributes
    ----------
    pairs
        Track robot -> log name.
    cost
        Residual ratio of every (track robot, log) alignment (rows: robots, columns: logs;
        inf where the log does not match the video at all).
    margin
        The smallest runner-up / assigned cost ratio over the robots (inf with one log).
    results
        The alignment of each assigned pair, by log name.
    relabelled
        Track robot -> log name, for each robot that was given a log named after another
        robot of the track (and the markers are not look-alikes): the logs' labels were the
        wrong way round, and the motion re-paired them.
    """

    pairs: dict[str, str]
    cost: pd.DataFrame
    margin: float
    results: dict[str, Any]
    relabelled: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """``assignment.json``: the pairs, the cost matrix and the margin (null for inf)."""
        from vass_base.atomic import json_safe

        return json_safe({"pairs": self.pairs, "margin": self.margin,
                          "min_margin": MIN_MARGIN, "relabelled": self.relabelled,
                          "cost": {robot: dict(row) for robot, row in self.cost.iterrows()},
                          "cost_meaning": "the joint fit's robust residual over the camera's "
                                          "noise (about 1: the right log)"})


def assign_logs(track: Any, logs: Mapping[str, Any], *, look_alike: bool | None = None,
                topic: str | None = None, columns: dict[str, str] | str | None = None,
                units: str = "m", angle_units: str = "auto", meta: Any = None,
                options: AlignOptions | None = None) -> LogAssignment:
    """Match each robot of a track to the log that describes its motion.

    Parameters
    ----------
    track
        ``track.csv`` path or DataFrame with a ``robot`` column (or one robot).
    logs
        Log name -> log (anything :func:`vass.align` takes); at least as many logs as robots,
        each a different log.
    look_alike
        Whether the robots carry look-alike markers (``track.json``'s
        ``marker.identical_markers``), so that the track's names are the tracker's guesses;
        None when unknown.  Unless True, a robot given the log named after another robot of
        the track is said (a :class:`~vass_base.errors.VassWarning` and a note in that
        alignment's report: ``warnings`` and ``assignment``).
    topic, columns, units, angle_units, meta
        How to read the logs (as for :func:`vass.align`; the same for every log).
    options
        The alignment's settings (:class:`~vass.alignment.options.AlignOptions`, the same
        for every pair; None: the defaults).

    Returns
    -------
    LogAssignment
        The pairs, the cost matrix, the margin and the alignments.

    Raises
    ------
    InputError
        Fewer logs than robots, one log given twice, a robot no log matches, or an ambiguous
        assignment (margin below :data:`MIN_MARGIN`).
    """
    from scipy.optimize import linear_sum_assignment

    from vass.alignment.align_log import align

    _check_distinct(logs)
    table = track if isinstance(track, pd.DataFrame) else pd.read_csv(track)
    robots = robots_in_track(table) or [None]
    if len(logs) < len(robots):
        raise InputError(f"the track holds {len(robots)} robots but {len(logs)} logs were "
                         "given; give one NAME=LOG per robot")
    names = list(logs)
    cost = np.full((len(robots), len(names)), np.inf)
    results: dict[tuple[int, int], Any] = {}
    for i, robot in enumerate(robots):
        rows = read_track(table, robot=robot)
        for j, name in enumerate(names):
            try:
                result = align(rows, logs[name], topic=topic, columns=columns, units=units,
                               angle_units=angle_units, meta=meta, options=options)
            except InputError:
                continue  # no match at all: infinite cost
            report = result.report
            cost[i, j] = report["fit_residual_sigma_m"] / report["camera_noise_m"]
            results[i, j] = result
    labels = [robot or "the LED" for robot in robots]
    for i, label in enumerate(labels):
        if not np.isfinite(cost[i]).any():
            raise InputError(f"no log matches the motion of {label}; check that the logs are "
                             "of this video's run")
    finite = np.where(np.isfinite(cost), cost, 1e12)
    rows_i, cols_j = linear_sum_assignment(finite)
    pairs = {labels[i]: names[j] for i, j in zip(rows_i, cols_j, strict=True)}
    margin = _margin(cost, rows_i, cols_j)
    table_cost = pd.DataFrame(cost, index=labels, columns=names)
    if margin < MIN_MARGIN:
        raise InputError(f"the logs cannot be told apart: the runner-up fits only "
                         f"{margin:.2f}x worse than the assigned log (at least {MIN_MARGIN:g}x "
                         "needed); give each robot's log by name, or markers of different "
                         "colours")
    assigned = {names[j]: results[i, j] for i, j in zip(rows_i, cols_j, strict=True)}
    relabelled = {} if look_alike else _relabelled(pairs)
    for robot, name in pairs.items():
        assigned[name].report["assignment"] = {"robot": robot, "log_name": name,
                                               "relabelled": robot in relabelled}
    for robot, name in relabelled.items():
        _note_relabelled(assigned[name], robot, name)
    return LogAssignment(pairs=pairs, cost=table_cost, margin=margin, results=assigned,
                         relabelled=relabelled)


def _check_distinct(logs: Mapping[str, Any]) -> None:
    """Refuse one log file given under two names (it would fit both robots equally)."""
    import os

    from vass_base.paths import same_file

    paths = [(name, log) for name, log in logs.items() if isinstance(log, (str, os.PathLike))]
    for i, (name_a, path_a) in enumerate(paths):
        for name_b, path_b in paths[i + 1:]:
            if same_file(path_a, path_b):
                raise InputError(f"{name_a} and {name_b} are the same log {str(path_b)!r} "
                                 "given twice; give each robot its own log")


def _relabelled(pairs: dict[str, str]) -> dict[str, str]:
    """Robots given a log that is named after another robot of the track."""
    robots = set(pairs)
    return {robot: name for robot, name in pairs.items()
            if name != robot and name in robots}


def _note_relabelled(result: Any, robot: str, name: str) -> None:
    """Say, on stderr and in the alignment's report, that ``robot`` took the log ``name``."""
    import warnings

    from vass_base.errors import VassWarning

    text = (f"the log named {name} fits robot {robot}'s motion, not robot {name}'s: the logs' "
            f"labels were the wrong way round and have been re-paired (the report {name}/ is "
            f"robot {robot}'s); check the labels")
    warnings.warn(text, VassWarning, stacklevel=3)
    result.report.setdefault("warnings", []).append(text)
    result.report["assignment"]["note"] = text


def _margin(cost: np.ndarray, rows_i: np.ndarray, cols_j: np.ndarray) -> float:
    """Smallest ratio, over the assigned robots, of the next best log's cost to the assigned
    one's (inf when a robot has no other log that matches)."""
    worst = math.inf
    for i, j in zip(rows_i, cols_j, strict=True):
        others = np.delete(cost[i], j)
        if others.size and np.isfinite(others).any():
            worst = min(worst, float(np.min(others) / cost[i, j]))
    return worst
