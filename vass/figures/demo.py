"""The demo's summary figure: for each controller, the path the camera saw and the three views
of its tracking error (the truth, the camera's measure, the controller's own log)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from vass_base.atomic import atomic_path

COLOURS = {"true": "black", "camera": "tab:orange", "logged": "tab:blue",
           "reference": "0.55", "odometry": "tab:blue"}


def tracking_error_series(aligned: pd.DataFrame, log: pd.DataFrame, truth: pd.DataFrame
                          ) -> pd.DataFrame:
    """Tracking-error magnitudes (m) on the camera's rows: true, camera-measured and logged.

    ``aligned`` is ``vass align``'s ``aligned.csv`` (``t_log``, ``reference_x/y`` and
    ``camera_ref_x/y`` in the camera frame); ``log`` the run's ``log.csv`` (``x, y, x_r, y_r``);
    ``truth`` its ``truth.csv`` (``x, y``).  The true and logged errors are frame-independent
    (both points in one frame), the camera's is in the camera frame.
    """
    t = aligned["t_log"].to_numpy(dtype=float)

    def at(table: pd.DataFrame, column: str) -> np.ndarray:
        return np.interp(t, table["t"].to_numpy(dtype=float), table[column].to_numpy(dtype=float))

    ref = np.stack([at(log, "x_r"), at(log, "y_r")], axis=1)
    true = np.hypot(*(ref - np.stack([at(truth, "x"), at(truth, "y")], axis=1)).T)
    logged = np.hypot(*(ref - np.stack([at(log, "x"), at(log, "y")], axis=1)).T)
    camera = np.hypot(aligned["reference_x"] - aligned["camera_ref_x"],
                      aligned["reference_y"] - aligned["camera_ref_y"]).to_numpy()
    return pd.DataFrame({"t": t, "true": true, "camera": camera, "logged": logged})


def plot_demo_summary(runs: list[dict[str, Any]], path: str | os.PathLike[str]) -> Path:
    """Write the summary PNG.

    Parameters
    ----------
    runs
        One dict per controller: ``name``, ``aligned`` (DataFrame), ``errors`` (the output of
        :func:`tracking_error_series`), ``phases`` (list of ``{"name", "start_s", "end_s"}``).
    path
        Output PNG (written atomically).
    """
    from matplotlib.figure import Figure

    n = len(runs)
    fig = Figure(figsize=(5.2 * n, 9.0))
    axes = fig.subplots(2, n, squeeze=False, gridspec_kw={"height_ratios": [1.15, 1.0]})
    for col, run in enumerate(runs):
        aligned, errors = run["aligned"], run["errors"]
        ax = axes[0, col]
        ax.plot(aligned["reference_x"], aligned["reference_y"], color=COLOURS["reference"],
                lw=1.0, ls="--", label="reference")
        ax.plot(aligned["odometry_x"], aligned["odometry_y"], color=COLOURS["odometry"], lw=0.9,
                label="odometry (log)")
        ax.plot(aligned["camera_ref_x"], aligned["camera_ref_y"], color=COLOURS["camera"],
                lw=1.1, label="camera")
        ax.set_aspect("equal")
        ax.set_title(f"{run['name'].upper()}: path in the camera's floor frame")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)

        ax = axes[1, col]
        for key, label in (("true", "true (simulator)"), ("camera", "camera (vass)"),
                           ("logged", "controller's log")):
            ax.plot(errors["t"], 1e3 * errors[key], color=COLOURS[key], lw=0.9, label=label)
        for phase in run.get("phases", [])[1:]:
            ax.axvline(phase["start_s"], color="0.6", lw=0.8, ls=":")
        ax.set_yscale("log")
        ax.set_ylim(0.1, 2000)
        ax.set_xlabel("robot time (s)")
        ax.set_ylabel("tracking error |reference - position| (mm)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle("vass demo: what the camera saw, and how far the controller's own view was "
                 "from it (dotted: cycle boundaries)")
    fig.tight_layout()
    target = Path(path)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, dpi=110)
    return target
