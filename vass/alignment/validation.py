"""The alignment against a simulator's truth: how far each figure it reports is from the real
one.  For the demo's accuracy table and the benchmark; it needs ``truth.csv``, so it is for
synthetic runs only."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from vass.alignment.geometry import fit_rigid_known_lever


def against_truth(result: Any, truth: pd.DataFrame, *, clock_offset_s: float | None = None,
                  led_offset_m: tuple[float, float] | None = None) -> dict[str, Any]:
    """Compare an :class:`~vass.alignment.align_log.AlignmentResult` with the simulator's truth.

    The log must be on the simulator's clock (as ``log.csv`` is) and in its world frame, which
    is the frame the odometry started in.

    Parameters
    ----------
    result
        The alignment of a camera track with the run's log.
    truth
        The run's ``truth.csv`` (``t, x, y, led_x, led_y``; robot clock, world frame).
    clock_offset_s
        The true offset (video = robot time + offset; ``render.json``'s ``clock_offset_s``).
    led_offset_m
        The LED's true offset from the controlled point (``meta.json``'s ``led.offset_m``).

    Returns
    -------
    dict
        ``time_offset_error_ms``; ``lever_arm_error_mm``; ``camera_vs_truth_rms_mm`` (the
        track's LED against the true LED at the same instants after the best rigid fit: the
        camera's own accuracy, whatever frame it is in); ``drift_end_mm``
        reported, true and the error of the reported vector; per cycle the true tracking error
        (reference minus true position), the camera's measure of it and the controller's logged
        one (RMS, mm).
    """
    report = result.report
    aligned = result.aligned
    log = result.log.table
    t = aligned["t_log"].to_numpy()
    tt = truth["t"].to_numpy(dtype=float)

    def at(column: str, times: np.ndarray) -> np.ndarray:
        return np.interp(times, tt, truth[column].to_numpy(dtype=float))

    out: dict[str, Any] = {}
    if clock_offset_s is not None:
        out["time_offset_error_ms"] = 1e3 * (result.time_offset_s - clock_offset_s)
    if led_offset_m is not None:
        error = np.asarray(result.lever_arm_m) - np.asarray(led_offset_m)
        out["lever_arm_error_mm"] = 1e3 * float(np.hypot(*error))
    # the camera's own accuracy: its LED against the true LED at the same instants (the true
    # clock offset when given), after the best rigid fit -- independent of the alignment's frame
    t_true = aligned["t"].to_numpy() - clock_offset_s if clock_offset_s is not None else t
    led = np.stack([at("led_x", t_true), at("led_y", t_true)], axis=1)
    cam = aligned[["camera_x", "camera_y"]].to_numpy()
    fit = fit_rigid_known_lever(cam, led)
    out["camera_vs_truth_rms_mm"] = 1e3 * float(np.sqrt(np.mean(np.sum((cam - fit.apply(led)) ** 2,
                                                                         axis=1))))
    t_end = np.array([float(report["odometry_drift_end_time_s"])])
    true_drift = np.array([np.interp(t_end, log["t"], log["x"])[0] - at("x", t_end)[0],
                           np.interp(t_end, log["t"], log["y"])[0] - at("y", t_end)[0]])
    est = np.asarray(report["odometry_drift_end_xy_m"])
    out["drift_end_mm"] = {"reported": 1e3 * float(np.hypot(*est)),
                           "true": 1e3 * float(np.hypot(*true_drift)),
                           "error": 1e3 * float(np.hypot(*(est - true_drift)))}
    cycles = []
    if {"x_r", "y_r"} <= set(log.columns):
        for cycle in report["cycles"]:
            sel = (aligned["phase"] == cycle["name"]).to_numpy()
            if sel.sum() < 3 or not cycle.get("tracking_error"):
                continue
            ts = t[sel]
            ref = np.stack([np.interp(ts, log["t"], log["x_r"]),
                            np.interp(ts, log["t"], log["y_r"])], axis=1)
            true_pos = np.stack([at("x", ts), at("y", ts)], axis=1)
            true_rms = float(np.sqrt(np.mean(np.sum((ref - true_pos) ** 2, axis=1))))
            te = cycle["tracking_error"]
            cycles.append({"name": cycle["name"], "true_rms_mm": 1e3 * true_rms,
                           "camera_rms_mm": 1e3 * te["camera"]["rmse_m"],
                           "logged_rms_mm": 1e3 * te["logged"]["rmse_m"]})
    out["cycles"] = cycles
    return out
