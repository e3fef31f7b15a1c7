"""Figures of the alignment report (matplotlib figures of their own, no pyplot state, PNG).

- ``xy.png``: the camera's ground truth, the odometry and the reference in the x-y plane;
- ``errors.png``: ATE, odometry drift and tracking error (camera vs logged) against time, with
  the run's phases marked;
- ``offset_search.png``: the speed correlation over every overlap, and the spatial residual
  around the chosen offset;
- ``histograms.png``: distributions of the ATE error and of the tracking-error difference;
- ``heading.png`` (a track that measures the heading): the odometry's heading error against
  time, with its value at the end, and the RPE in rotation over each window.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from vass_base.atomic import atomic_path, ensure_writable_dir

FIGURE_NAMES = ("xy.png", "errors.png", "offset_search.png", "histograms.png")
#: The heading figure, written only for a track with a measured heading.
HEADING_FIGURE = "heading.png"
_MM = 1000.0
_COLOURS = {"camera": "#1b1b1b", "odometry": "#d95f02", "reference": "#1f78b4",
            "logged": "#d95f02", "fit": "#7570b3"}


def _figure(**kwargs: Any) -> Any:
    """A figure of its own (no pyplot: no backend switched, nothing registered globally)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def _save(fig: Any, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=130)
    return path


def _phase_marks(ax: Any, result: Any, t_zero: float) -> None:
    cycles = result.report.get("cycles") or []
    if len(cycles) <= 1:
        return
    shades = ("#f2f2f2", "#ffffff")
    for i, cycle in enumerate(cycles):
        lo, hi = cycle["start_s"] - t_zero, cycle["end_s"] - t_zero
        ax.axvspan(lo, hi, color=shades[i % 2], zorder=0)
        if i:
            ax.axvline(lo, color="0.6", lw=0.8, ls="--", zorder=1)


def _phase_labels(ax: Any, result: Any, t_zero: float) -> None:
    cycles = result.report.get("cycles") or []
    if len(cycles) <= 1:
        return
    for cycle in cycles:
        mid = 0.5 * (cycle["start_s"] + cycle["end_s"]) - t_zero
        ax.text(mid, 0.96, cycle["name"], transform=ax.get_xaxis_transform(), ha="center",
                va="top", fontsize=8, color="0.3",
                bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.7, "pad": 1.0})


def plot_xy(result: Any, path: str | os.PathLike[str]) -> Path:
    """Camera ground truth vs odometry vs reference in the camera's floor frame.

    Parameters
    ----------
    result
        What :func:`vass.align` returned.
    path
        The PNG to write (atomically).
    """
    a = result.aligned
    fig = _figure(figsize=(7.0, 6.2), layout="constrained")
    ax = fig.subplots()
    if np.isfinite(a["reference_x"]).any():
        ax.plot(a["reference_x"], a["reference_y"], color=_COLOURS["reference"], lw=1.2,
                ls="--", label="reference (log, odometry frame)")
    ax.plot(a["odometry_x"], a["odometry_y"], color=_COLOURS["odometry"], lw=1.2,
            label="odometry (log, its own frame)")
    ax.plot(a["camera_ref_x"], a["camera_ref_y"], color=_COLOURS["camera"], lw=1.0,
            label="camera ground truth (reference point)")
    ax.plot(a["camera_x"], a["camera_y"], color="0.6", lw=0.6, alpha=0.8,
            label="camera: LED as seen")
    ax.plot(a["camera_ref_x"].iloc[0], a["camera_ref_y"].iloc[0], "o", color="k", ms=5,
            label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x, camera floor frame (m)")
    ax.set_ylabel("y, camera floor frame (m)")
    drift = result.report["odometry_drift_end_m"] * _MM
    ax.set_title(f"Ground truth vs odometry: ATE {result.ate_rmse_m * _MM:.1f} mm RMS, "
                 f"drift at end {drift:.1f} mm", fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8, loc="best")
    return _save(fig, Path(path))


def plot_errors(result: Any, path: str | os.PathLike[str]) -> Path:
    """ATE, odometry drift and tracking errors against time, phases marked.

    Parameters
    ----------
    result
        What :func:`vass.align` returned.
    path
        The PNG to write (atomically).
    """
    a = result.aligned
    t_zero = float(result.log.table["t"].iloc[0])
    t = a["t_log"].to_numpy() - t_zero
    has_ref = np.isfinite(a["tracking_error_logged"]).any()
    n = 3 if has_ref else 2
    fig = _figure(figsize=(9.0, 2.4 * n + 0.6), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True)
    ax = axes[0]
    _phase_marks(ax, result, t_zero)
    ax.plot(t, a["error"] * _MM, color=_COLOURS["fit"], lw=0.8)
    ax.set_ylim(0, 1.18 * float(np.nanmax(a["error"])) * _MM)  # room for the phase names
    ax.set_ylabel("ATE error (mm)")
    ax.set_title("Log's LED path against the camera's, best-fit frame "
                 f"(RMSE {result.ate_rmse_m * _MM:.2f} mm)", fontsize=9, loc="left")
    _phase_labels(ax, result, t_zero)
    ax = axes[1]
    _phase_marks(ax, result, t_zero)
    ax.plot(t, a["drift_x"] * _MM, lw=0.8, label="x (log frame)")
    ax.plot(t, a["drift_y"] * _MM, lw=0.8, label="y (log frame)")
    ax.plot(t, a["drift"] * _MM, color="k", lw=1.0, label="|drift|")
    ax.set_ylabel("odometry drift (mm)")
    ax.set_title("Odometry minus camera, in the frame the odometry started in", fontsize=9,
                 loc="left")
    ax.legend(fontsize=8, ncol=3, loc="upper left")
    if has_ref:
        ax = axes[2]
        _phase_marks(ax, result, t_zero)
        ax.plot(t, a["tracking_error_camera"] * _MM, color=_COLOURS["camera"], lw=0.9,
                label="true (camera)")
        ax.plot(t, a["tracking_error_logged"] * _MM, color=_COLOURS["logged"], lw=0.9,
                ls="--", label="as the controller logged it")
        ax.set_ylabel("|tracking error| (mm)")
        ax.set_yscale("log")
        ax.set_title("Tracking error |p_r - p|", fontsize=9, loc="left")
        ax.legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time on the log's clock since its first row (s)")
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.5)
    return _save(fig, Path(path))


def plot_offset_search(result: Any, path: str | os.PathLike[str]) -> Path:
    """The coarse correlation over every overlap and the spatial residual near the optimum.

    Parameters
    ----------
    result
        What :func:`vass.align` returned.
    path
        The PNG to write (atomically).
    """
    t0 = float(result.log.table["t"].iloc[0])
    offset = result.time_offset_s
    sigma = result.report.get("time_offset_sigma_s", 0.0)
    search = result.search
    fig = _figure(figsize=(9.0, 6.4 if search is not None else 3.4), layout="constrained")
    grid = fig.add_gridspec(2 if search is not None else 1, 2)
    if search is not None:
        ax = fig.add_subplot(grid[0, :])
        x = search.log_start_video_s - t0
        ax.plot(x, search.correlation, color="0.25", lw=0.8)
        for i, (s, r) in enumerate(search.candidates):
            ax.plot(s - t0, r, "o", ms=5, color="C1" if i else "C3",
                    label="best speed match" if i == 0 else ("other candidates" if i == 1
                                                             else None))
        ax.axvline(offset, color="C0", lw=1.0, ls="--", label=f"estimate {offset:.4f} s")
        ax.set_xlabel("time offset, video minus log clock (s)")
        ax.set_ylabel("speed correlation r")
        ax.set_title("Coarse search: speed profiles correlated over every possible overlap",
                     fontsize=9, loc="left")
        ax.legend(fontsize=8, loc="lower left")
        ax.grid(True, lw=0.4, alpha=0.5)
    row = 1 if search is not None else 0
    curve = result.spatial_curve
    dx = (curve["log_start_video_s"].to_numpy() - result.report["log_start_video_s"]) * 1e3
    rms = curve["rms_m"].to_numpy() * _MM
    zoom = max(10.0 * sigma * 1e3, 5.0)
    for col, (title, half) in enumerate((("Refinement: residual vs offset (transform and lever "
                                          "arm re-fitted)", None),
                                         (f"near the optimum (+-{zoom:.0f} ms)", zoom))):
        ax = fig.add_subplot(grid[row, col])
        sel = np.ones(len(dx), dtype=bool) if half is None else np.abs(dx) <= half
        if sel.sum() >= 2:
            ax.plot(dx[sel], rms[sel], ".-", color="0.2", lw=1.0, ms=3)
        if sigma > 0:
            ax.axvspan(-sigma * 1e3, sigma * 1e3, color="C0", alpha=0.2,
                       label=f"1 sigma = {sigma * 1e3:.2f} ms")
        ax.axvline(0.0, color="C0", lw=1.0, ls="--", label="estimate")
        ax.set_xlabel("offset minus estimate (ms)")
        ax.set_ylabel("RMS residual (mm)")
        ax.set_title(title, fontsize=9, loc="left")
        ax.grid(True, lw=0.4, alpha=0.5)
        if col == 1:
            ax.legend(fontsize=8, loc="upper center")
    return _save(fig, Path(path))


def plot_histograms(result: Any, path: str | os.PathLike[str]) -> Path:
    """Histograms of the ATE error and of the camera-minus-logged tracking error.

    Parameters
    ----------
    result
        What :func:`vass.align` returned.
    path
        The PNG to write (atomically).
    """
    a = result.aligned
    diff = np.hypot(a["tracking_error_camera_x"] - a["tracking_error_logged_x"],
                    a["tracking_error_camera_y"] - a["tracking_error_logged_y"]).to_numpy()
    has_ref = np.isfinite(diff).any()
    fig = _figure(figsize=(11.0 if has_ref else 8.0, 3.4), layout="constrained")
    axes = fig.subplots(1, 3 if has_ref else 2)
    ax = axes[0]
    ax.hist(a["error"] * _MM, bins=50, color=_COLOURS["fit"], alpha=0.85)
    ax.axvline(result.ate_rmse_m * _MM, color="k", ls="--", lw=1.0,
               label=f"RMSE {result.ate_rmse_m * _MM:.2f} mm")
    ax.set_xlabel("|ATE error| (mm)")
    ax.set_ylabel("camera rows")
    ax.set_title("log against camera, best-fit frame", fontsize=9)
    ax.legend(fontsize=8)
    ax = axes[1]
    for col, label in (("error_x", "x"), ("error_y", "y")):
        ax.hist(a[col] * _MM, bins=60, histtype="step", lw=1.2, label=label)
    ax.set_xlabel("ATE error per axis (mm)")
    ax.set_title("residuals per axis", fontsize=9)
    ax.legend(fontsize=8)
    if has_ref:
        ax = axes[2]
        ax.hist(diff * _MM, bins=50, color=_COLOURS["odometry"], alpha=0.85)
        ax.set_xlabel("|true - logged tracking error| (mm)")
        ax.set_title("how wrong the controller's own error was", fontsize=9)
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.5)
    return _save(fig, Path(path))


def plot_heading(result: Any, path: str | os.PathLike[str]) -> Path:
    """The odometry's heading error (its heading in its own frame minus the camera's measured
    one) against time, phases marked, with the value at the end and its sigma; below, the RPE
    in rotation over each distance and time window.

    Parameters
    ----------
    result
        What :func:`vass.align` returned, from a track with a measured heading.
    path
        The PNG to write (atomically).
    """
    a = result.aligned
    report = result.report
    t_zero = float(result.log.table["t"].iloc[0])
    t = a["t_log"].to_numpy() - t_zero
    error = a["odometry_heading_error"].to_numpy() * _MM
    fig = _figure(figsize=(9.0, 6.0), layout="constrained")
    top, bottom = fig.subplots(2, 1, height_ratios=(3, 2))
    _phase_marks(top, result, t_zero)
    top.plot(t, error, color=_COLOURS["odometry"], lw=0.6, label="per frame (measured rows)")
    he = report["odometry_heading_error"]
    end, sigma = he["end_rad"] * _MM, he["end_sigma_rad"] * _MM
    if np.isfinite(end):
        top.errorbar([t[np.isfinite(error)][-1]], [end], yerr=[sigma], fmt="o", color="k",
                     ms=4, capsize=3, label=f"at the end: {end:.1f} +- {sigma:.1f} mrad")
    top.axhline(0.0, color="0.5", lw=0.6)
    _phase_labels(top, result, t_zero)
    top.set_xlabel("log time (s)")
    top.set_ylabel("heading error (mrad)")
    top.set_title("Odometry's heading minus the camera's, in the frame the odometry started in",
                  fontsize=9, loc="left")
    top.legend(fontsize=8, loc="lower left")
    top.grid(True, lw=0.4, alpha=0.5)
    windows = [(f"{w['window']:g} m", w) for w in report["rpe_rotation"]["distance_m"]] + \
        [(f"{w['window']:g} s", w) for w in report["rpe_rotation"]["time_s"]]
    rmse = [w["rmse_rad"] * _MM if w["rmse_rad"] is not None else np.nan for _, w in windows]
    bottom.bar(range(len(windows)), rmse, color=_COLOURS["fit"])
    bottom.set_xticks(range(len(windows)), [name for name, _ in windows])
    bottom.set_ylabel("RMS (mrad)")
    bottom.set_xlabel("window (travel or time)")
    bottom.set_title("RPE in rotation: the log's heading change minus the camera's over each "
                     "window", fontsize=9, loc="left")
    bottom.grid(True, axis="y", lw=0.4, alpha=0.5)
    return _save(fig, Path(path))


def write_alignment_figures(result: Any, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the four figures of :data:`FIGURE_NAMES` into ``out_dir``, and ``heading.png``
    when the track measured the heading.

    Parameters
    ----------
    result
        What :func:`vass.align` returned.
    out_dir
        Folder to write into (made if missing).
    """
    out = ensure_writable_dir(out_dir)
    written = [plot_xy(result, out / "xy.png"), plot_errors(result, out / "errors.png"),
               plot_offset_search(result, out / "offset_search.png"),
               plot_histograms(result, out / "histograms.png")]
    if "odometry_heading_error" in result.report:
        written.append(plot_heading(result, out / HEADING_FIGURE))
    return written
