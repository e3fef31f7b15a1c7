"""Paper-style figures (PNG; matplotlib Figure objects, no pyplot state): errors, positions,
x-y plane, commands.

Figs. 3-16 of the paper compare two controllers at a time (ST vs PID, HOST vs ST) on e1, e2, x, y,
the x-y plane, v_r and omega_r, with the three cycles visible.  :func:`comparison_figure` draws all
seven panels for any set of runs on one page, phases marked (cycle 2 shaded, boundaries dashed);
:func:`monte_carlo_figure` summarises a batch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vass_base.atomic import atomic_path

COLOURS = {"host": "#1b9e77", "st": "#d95f02", "pid": "#7570b3"}
LABELS = {"host": "HOST", "st": "ST", "pid": "PID"}


def _mark_phases(ax, phases: list[dict]) -> None:
    for i, p in enumerate(phases):
        if i == 1:
            ax.axvspan(p["start_s"], p["end_s"], color="0.92", zorder=0)
        if i > 0:
            ax.axvline(p["start_s"], color="0.5", lw=0.8, ls="--", zorder=1)


def comparison_figure(results: dict, path: str | Path, title: str | None = None,
                      zoom_error: float | None = 0.05) -> Path:
    """Seven panels (e1, e2, x, y, x-y plane, v_r, omega_r) for the runs in ``results``.

    Parameters
    ----------
    results : dict name -> SimulationResult
        Runs on the same scenario (drawn in insertion order; the first is on top).
    path : output PNG.
    title : str, optional
        Figure title (default: the controllers and the scenario).
    zoom_error : float or None
        If set, the error panels' y range is +-zoom_error m (the start's 0.8 m error is clipped,
        with an inset of the whole range), so the steady-state behaviour is readable.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14, 13), dpi=110)
    grid = fig.add_gridspec(4, 2, height_ratios=[1, 1, 1, 1.25], hspace=0.38, wspace=0.18,
                            top=0.95)
    axes = {
        "e1": fig.add_subplot(grid[0, 0]), "e2": fig.add_subplot(grid[0, 1]),
        "x": fig.add_subplot(grid[1, 0]), "y": fig.add_subplot(grid[1, 1]),
        "v_r": fig.add_subplot(grid[2, 0]), "omega_r": fig.add_subplot(grid[2, 1]),
        "xy": fig.add_subplot(grid[3, 0]), "text": fig.add_subplot(grid[3, 1]),
    }
    first = next(iter(results.values()))
    phases = first.meta["phases"]
    order = list(results.items())[::-1]
    for name, res in order:
        log = res.log
        col = COLOURS.get(name, None)
        lab = LABELS.get(name, name)
        t = log["t"].to_numpy()
        axes["e1"].plot(t, log["e1"], color=col, lw=0.9, label=lab)
        axes["e2"].plot(t, log["e2"], color=col, lw=0.9, label=lab)
        axes["x"].plot(t, log["x"], color=col, lw=0.9, label=lab)
        axes["y"].plot(t, log["y"], color=col, lw=0.9, label=lab)
        axes["v_r"].plot(t, log["v_r"], color=col, lw=0.6, label=lab)
        axes["omega_r"].plot(t, np.degrees(log["omega_r"]), color=col, lw=0.6, label=lab)
        axes["xy"].plot(log["x"], log["y"], color=col, lw=0.8, label=f"{lab} (log)")
    t = first.log["t"].to_numpy()
    axes["x"].plot(t, first.log["x_r"], color="k", lw=0.8, ls=":", label="reference")
    axes["y"].plot(t, first.log["y_r"], color="k", lw=0.8, ls=":", label="reference")
    for i in range(len(phases)):
        sel = (first.log["phase"] == i + 1).to_numpy()
        axes["xy"].plot(first.log["x_r"][sel], first.log["y_r"][sel], color="k", ls=":",
                        lw=1.0, label="reference" if i == 0 else None)
    axes["xy"].plot(*first.log[["x", "y"]].iloc[0], "ko", ms=4, label="start")
    axes["xy"].set_aspect("equal", adjustable="datalim")
    for key, ylabel in (("e1", "e1 = x - x_r (m)"), ("e2", "e2 = y - y_r (m)"), ("x", "x (m)"),
                        ("y", "y (m)"), ("v_r", "v_r (m/s)"), ("omega_r", "omega_r (deg/s)")):
        ax = axes[key]
        _mark_phases(ax, phases)
        ax.set_ylabel(ylabel)
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        ax.set_xlim(t[0], t[-1])
    if zoom_error:
        for key in ("e1", "e2"):
            axes[key].set_ylim(-zoom_error, zoom_error)
            axes[key].text(0.01, 0.04, f"y clipped to +-{zoom_error * 100:.0f} cm (start: 0.8 m)",
                           transform=axes[key].transAxes, fontsize=7, color="0.3")
    axes["omega_r"].set_ylim(*_robust_limits(
        [np.degrees(r.log["omega_r"].to_numpy()) for r in results.values()]))
    axes["v_r"].set_ylim(*_robust_limits([r.log["v_r"].to_numpy() for r in results.values()]))
    axes["xy"].set_xlabel("x (m)")
    axes["xy"].set_ylabel("y (m)")
    axes["xy"].grid(alpha=0.3)
    axes["xy"].legend(fontsize=7, loc="upper right")
    axes["e1"].legend(fontsize=8, loc="upper right")
    axes["text"].axis("off")
    axes["text"].text(0.0, 1.0, _caption(results), va="top", family="monospace", fontsize=8)
    names = " vs ".join(LABELS.get(n, n) for n in results)
    fig.suptitle(title or f"{names} - {first.meta['scenario']['name']} scenario "
                 "(controller's view; cycle 2 shaded: parameters perturbed; cycle 3: centre "
                 "shifted)", fontsize=11)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight")
    return Path(path)


def _robust_limits(series: list[np.ndarray]) -> tuple[float, float]:
    data = np.concatenate(series)
    lo, hi = np.percentile(data, [0.5, 99.5])
    pad = 0.15 * (hi - lo + 1e-9)
    return float(lo - pad), float(hi + pad)


def _caption(results: dict) -> str:
    from sim.metrics import run_metrics

    rows = ["metric (controller's view)        " + "".join(f"{LABELS.get(n, n):>9s}"
                                                            for n in results)]
    mets = {n: run_metrics(r) for n, r in results.items()}
    spec = [("settling cycle 1 (s)", "settle_log_s_1", 1.0, "{:9.2f}"),
            ("settling after shift (s)", "settle_log_s_3", 1.0, "{:9.2f}"),
            ("RMS cycle 2 after 5 s (mm)", "rms_cycle2_log_m", 1e3, "{:9.2f}"),
            ("RMS cycle 2, truth (mm)", "rms_cycle2_true_m", 1e3, "{:9.1f}"),
            ("TV v_r cycle 1 (mm/s per s)", "tv_v_1", 1e3, "{:9.1f}"),
            ("TV omega_r cycle 1 (deg/s per s)", "tv_w_1", 57.29578, "{:9.1f}"),
            ("v_r power > 5 Hz, cycle 1 (%)", "hf_v_1", 100.0, "{:9.1f}"),
            ("odometry drift at end (mm)", "odometry_drift_end_m", 1e3, "{:9.1f}")]
    for label, key, scale, fmt in spec:
        rows.append(f"{label:34s}" + "".join(fmt.format(mets[n].get(key, float("nan")) * scale)
                                              for n in results))
    rows.append("")
    rows.append("settling: error < 1 cm held 2 s, from the phase start")
    rows.append("TV: total variation of the command per second, second half")
    rows.append("of the cycle; truth RMS includes the odometry drift")
    return "\n".join(rows)


def monte_carlo_figure(table, path: str | Path, controller: str) -> Path:
    """Histograms of a Monte Carlo batch's per-run metrics.

    Parameters
    ----------
    table : DataFrame
        One row per run, the columns of ``runs.csv`` (a missing column leaves its panel empty).
    path : output PNG.
    controller : str
        The controller's name (colour and title).
    """
    from matplotlib.figure import Figure

    panels = [("rms_cycle2_log_m", 1e3, "RMS error, cycle 2 after 5 s (mm)"),
              ("settle_log_s_1", 1.0, "settling time, cycle 1 (s)"),
              ("settle_log_s_3", 1.0, "settling after the centre shift (s)"),
              ("tv_v_1", 1e3, "TV of v_r, cycle 1 (mm/s per s)"),
              ("odometry_drift_end_m", 1e3, "odometry drift at the end (mm)"),
              ("rms_cycle2_true_m", 1e3, "true RMS error, cycle 2 (mm)")]
    fig = Figure(figsize=(14, 7.5), dpi=110)
    axes = fig.subplots(2, 3)
    col = COLOURS.get(controller, "C0")
    for ax, (key, scale, label) in zip(axes.ravel(), panels, strict=True):
        if key not in table:
            ax.set_title(label + " (not in this run)", fontsize=9)
            continue
        data = table[key].to_numpy() * scale
        finite = data[np.isfinite(data)]
        if len(finite):
            ax.hist(finite, bins=40, color=col, alpha=0.85)
            ax.axvline(np.median(finite), color="k", lw=1, label=f"median {np.median(finite):.3g}")
            ax.legend(fontsize=8)
        missing = len(data) - len(finite)
        ax.set_title(label + (f"  ({missing} runs never settled)" if missing else ""), fontsize=9)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Monte Carlo, {LABELS.get(controller, controller)}: {len(table)} runs, cycle-2 "
                 "parameters uniform in the +-20 % box, independent sensor noise", fontsize=11)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return Path(path)
