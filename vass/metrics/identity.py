"""How well a marker track follows each robot's truth: pose errors and identity swaps.

Used against the renderer's ``truth_pose.csv`` (one row per frame per robot: ``frame, robot, t,
x, y, theta``, the true pose at the mean of the robot's lights' capture times, which is the
track's ``t``).

An **identity swap** is a frame in which a track's robot is nearer another robot's true
position than its own (both tracked): the two tracks traded robots.  Swaps are counted as
events (entries into the swapped state), and the frames spent swapped are counted too.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from vass.geometry import rotate, weighted_rigid_fit, wrap_angle


def truth_in_track_frame(track: pd.DataFrame, truth: pd.DataFrame,
                         names: dict[str, str] | None = None) -> pd.DataFrame:
    """The truth moved into the track's floor frame by the rigid motion that fits all robots'
    ok positions best (one motion for all: one camera).

    A calibration's floor frame has its origin on a grid intersection of its choosing and its
    x axis along either grid line; the truth is in the simulator's world frame.  The two differ
    by a rotation and a translation only (no scale, no time shift).
    """
    names = names or {}
    pairs = []
    for robot, rows in track[track["flag"] == "ok"].groupby("robot", sort=False):
        own = truth[truth["robot"] == names.get(robot, robot)]
        pairs.append(rows.merge(own, on="frame", suffixes=("", "_true")))
    merged = pd.concat(pairs, ignore_index=True)
    frame = weighted_rigid_fit(merged[["x_true", "y_true"]].to_numpy(dtype=float),
                               merged[["x", "y"]].to_numpy(dtype=float))
    moved = truth.copy()
    moved[["x", "y"]] = frame.translation + rotate(frame.angle,
                                                   truth[["x", "y"]].to_numpy(dtype=float))
    moved["theta"] = truth["theta"].to_numpy(dtype=float) + frame.angle
    return moved


def robot_pose_errors(track: pd.DataFrame, truth: pd.DataFrame,
                names: dict[str, str] | None = None) -> dict[str, dict[str, Any]]:
    """Each robot's position and heading error against its truth (both in one frame: see
    :func:`truth_in_track_frame`).

    Parameters
    ----------
    track
        A marker track (``frame, robot, x, y, theta, flag, heading_flag``).
    truth
        ``truth_pose.csv``: ``frame, robot, t, x, y, theta``.
    names
        Track robot -> truth robot (identical markers, where the tracker's names are arbitrary
        and the logs told them apart); default the same names.

    Returns
    -------
    dict
        Per track robot: ``position_rms_m``, ``position_max_m`` (rows flagged ok),
        ``heading_rms_rad``, ``heading_max_rad`` (measured headings), ``frames``,
        ``heading_frames``, ``sigma_theta_median_rad``, ``time_offset_max_s``.
    """
    names = names or {}
    out = {}
    for robot, rows in track.groupby("robot", sort=False):
        own = truth[truth["robot"] == names.get(robot, robot)]
        merged = rows.merge(own, on="frame", suffixes=("", "_true"))
        ok = merged[merged["flag"] == "ok"]
        measured = ok[ok["heading_flag"].isin(("ok", "swap_repaired"))]
        position = np.hypot(ok["x"] - ok["x_true"], ok["y"] - ok["y_true"])
        heading = wrap_angle(measured["theta"] - measured["theta_true"])
        out[str(robot)] = {
            "frames": int(len(ok)), "heading_frames": int(len(measured)),
            "position_rms_m": _rms(position), "position_max_m": _max(position),
            "heading_rms_rad": _rms(heading), "heading_max_rad": _max(np.abs(heading)),
            "sigma_theta_median_rad": float(np.median(measured["sigma_theta"]))
            if len(measured) else None,
            "time_offset_max_s": _max(np.abs(ok["t"] - ok["t_true"])) if "t_true" in ok else None,
        }
    return out


def identity_swaps(track: pd.DataFrame, truth: pd.DataFrame,
                   names: dict[str, str] | None = None) -> dict[str, int]:
    """Identity swaps of a several-robot track against the truth.

    Parameters
    ----------
    track, truth, names
        As :func:`robot_pose_errors`.

    Returns
    -------
    dict
        ``swap_events`` (entries into a swapped state, over all robots), ``swapped_frames``
        (robot-frames nearer another robot's truth) and ``compared_frames``.
    """
    names = names or {}
    truth_x = truth.pivot(index="frame", columns="robot", values="x")
    truth_y = truth.pivot(index="frame", columns="robot", values="y")
    events = swapped_total = compared = 0
    for robot, rows in track.groupby("robot", sort=False):
        own = names.get(robot, robot)
        ok = rows[rows["flag"] == "ok"]
        frames = ok["frame"].to_numpy()
        frames = frames[np.isin(frames, truth_x.index)]
        if not len(frames) or own not in truth_x.columns:
            continue
        xy = ok.set_index("frame").loc[frames, ["x", "y"]].to_numpy()
        distance = {name: np.hypot(xy[:, 0] - truth_x.loc[frames, name].to_numpy(),
                                   xy[:, 1] - truth_y.loc[frames, name].to_numpy())
                    for name in truth_x.columns}
        others = [d for name, d in distance.items() if name != own]
        if not others:
            continue
        swapped = np.min(others, axis=0) < distance[own]
        compared += len(frames)
        swapped_total += int(swapped.sum())
        events += int(np.sum(np.diff(np.concatenate([[False], swapped]).astype(int)) == 1))
    return {"swap_events": events, "swapped_frames": swapped_total,
            "compared_frames": compared}


def _rms(values: pd.Series | np.ndarray) -> float | None:
    values = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(values ** 2))) if len(values) else None


def _max(values: pd.Series | np.ndarray) -> float | None:
    values = np.asarray(values, dtype=float)
    return float(np.max(values)) if len(values) else None
