"""How close the camera chain came to the simulator's truth (numerics only).

The calibration's floor frame has its origin on a grid intersection of its own choosing and its
x axis along either grid direction, while the truth is in the simulator's world frame; the two
differ by a rigid motion and nothing else.  The camera's accuracy is therefore its error after
removing only that rigid motion (no scale, no time shift: the true clock offset is used).
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def camera_vs_truth(track: pd.DataFrame, truth: pd.DataFrame, clock_offset_s: float
                    ) -> dict[str, float]:
    """Position error of a track against the true LED, after the best rigid frame change.

    Parameters
    ----------
    track
        ``track.csv`` rows (``t`` video time s, ``x, y`` m, ``flag``).
    truth
        ``truth.csv`` (``t`` robot time s, ``led_x, led_y`` m, world frame).
    clock_offset_s
        The true clock offset (video time = robot time + offset).

    Returns
    -------
    dict
        ``rms_mm``, ``max_mm``, ``median_mm`` over the ``ok`` rows, and ``rows``.
    """
    # imported here: the demo's own process leaves the analysis, and the alignment's
    # imports, to its analyst process
    from vass.alignment.geometry import fit_rigid_known_lever

    ok = track[track["flag"] == "ok"]
    t_robot = ok["t"].to_numpy(dtype=float) - clock_offset_s
    inside = (t_robot >= truth["t"].iloc[0]) & (t_robot <= truth["t"].iloc[-1])
    t_robot = t_robot[inside]
    cam = ok[["x", "y"]].to_numpy(dtype=float)[inside]
    tt = truth["t"].to_numpy(dtype=float)
    led = np.stack([np.interp(t_robot, tt, truth["led_x"].to_numpy(dtype=float)),
                    np.interp(t_robot, tt, truth["led_y"].to_numpy(dtype=float))], axis=1)
    frame = fit_rigid_known_lever(cam, led)
    error = np.hypot(*(cam - frame.apply(led)).T)
    return {"rms_mm": 1e3 * float(np.sqrt(np.mean(error**2))),
            "max_mm": 1e3 * float(error.max()), "median_mm": 1e3 * float(np.median(error)),
            "rows": int(len(error))}


def pixels_vs_truth(track: pd.DataFrame, truth_px: pd.DataFrame) -> dict[str, float]:
    """Pixel error of the ``ok`` rows against the renderer's ``truth_px.csv`` (same frames)."""
    merged = track[track["flag"] == "ok"].merge(truth_px, on="frame", suffixes=("", "_true"))
    error = np.hypot(merged["u"] - merged["u_true"], merged["v"] - merged["v_true"])
    return {"rms_px": float(np.sqrt(np.mean(error**2))), "max_px": float(error.max()),
            "rows": int(len(error))}


def detection_counts(track: pd.DataFrame, truth_px: pd.DataFrame) -> dict[str, int]:
    """Frames with the LED truly in view, and how many of those the track has ``ok``."""
    visible = set(truth_px.loc[truth_px["visible"].astype(bool), "frame"])
    ok = set(track.loc[track["flag"] == "ok", "frame"])
    return {"frames": int(len(track)), "visible": len(visible),
            "detected": len(visible & ok), "false": len(ok - visible)}
