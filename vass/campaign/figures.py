"""Campaign figures: per-group box plots with every run drawn over them (strip plots).

One figure, ``OUT/figures/campaign.png``, with a panel per headline metric: the true (camera)
tracking-error RMS of cycle 2 (the paper's perturbed cycle), the odometry drift at the end of
the run and the ATE, each in mm, grouped by the campaign's primary label (``controller`` when
there is one).  A metric no run has (e.g. cycle 2 in runs shorter than a cycle) gets a panel
that says so rather than an empty axis.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from vass_base.atomic import atomic_path

#: (column, panel title); values are in m and drawn in mm.
PANELS = (("cycle2_true_rmse_m", "tracking error RMS, cycle 2 (camera)"),
          ("odometry_drift_end_m", "odometry drift at the end"),
          ("ate_rmse_m", "ATE RMSE (log vs camera)"))
MM = 1000.0


def campaign_figure(summary: pd.DataFrame, by: str | None, path: str | os.PathLike[str]
                    ) -> Path:
    """Draw the box and strip plots of :data:`PANELS` grouped by ``by`` into ``path`` (PNG).

    Parameters
    ----------
    summary
        The summary table; only ``ok`` runs are drawn.
    by
        The label column to group by; None puts every run in one group.
    path
        The PNG to write (atomically).
    """
    from matplotlib.figure import Figure

    ok = summary[summary["status"] == "ok"]
    groups = sorted(ok[by].astype(str).unique()) if by else ["all runs"]
    fig = Figure(figsize=(4.2 * len(PANELS), 3.8), layout="constrained")
    axes = fig.subplots(1, len(PANELS))
    rng = np.random.default_rng(0)  # jitter of the strip points only
    for ax, (column, title) in zip(axes, PANELS, strict=True):
        ax.set_title(title, fontsize=10)
        data = [_values(ok, column, by, g) for g in groups]
        if not any(len(d) for d in data):
            ax.text(0.5, 0.5, f"no run has {column}", ha="center", va="center",
                    transform=ax.transAxes, fontsize=9, color="0.4")
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        positions = np.arange(1, len(groups) + 1)
        kept = [(p, d) for p, d in zip(positions, data, strict=True) if len(d)]
        ax.boxplot([d for _, d in kept], positions=[p for p, _ in kept], widths=0.5,
                   showfliers=False, medianprops={"color": "C1"})
        for p, d in kept:
            ax.plot(p + rng.uniform(-0.12, 0.12, len(d)), d, "o", ms=4, alpha=0.7,
                    color="C0", zorder=3)
        ax.set_xticks(positions, groups, rotation=20 if len(groups) > 4 else 0)
        ax.set_ylabel("mm")
        ax.grid(axis="y", alpha=0.3)
    if by:
        fig.suptitle(f"{len(ok)} runs by {by}", fontsize=11)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return Path(path)


def _values(ok: pd.DataFrame, column: str, by: str | None, group: str) -> np.ndarray:
    if column not in ok:
        return np.array([])
    part = ok if by is None else ok[ok[by].astype(str) == group]
    values = pd.to_numeric(part[column], errors="coerce").to_numpy(dtype=float) * MM
    return values[np.isfinite(values)]
