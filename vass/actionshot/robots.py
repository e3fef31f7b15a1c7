"""Action shots of a marker track: every robot in its own colour.

- :func:`draw_robot_trails` — the light trail (maximum over frames) over the lit grid, each
  robot's tracked reference point drawn in its own colour;
- :func:`draw_robot_strobe` — the same background with each robot's pose every N frames: an
  arrow from its reference point along its heading (hollow where the heading was predicted
  from one light), so the heading's course is read at a glance.

Both are in the camera's view (pixels); the robots' points and arrows are projected from the
floor frame on their lights' plane.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from calib.calibration import Calibration
from vass.actionshot.compose import (
    TRACK_COLOURS,
    ActionShotStyle,
    _crop,
    _grid_lines,
    _scale_bar,
    trail_composite,
)
from vass.tracking.flags import AMBIGUOUS, OK
from vass_base.atomic import atomic_path, check_target

#: Length of a heading arrow on the floor (m).
ARROW_LENGTH_M = 0.15


def _robot_colours(track: pd.DataFrame) -> dict[str, str]:
    names = list(dict.fromkeys(track["robot"]))
    return {name: TRACK_COLOURS[i % len(TRACK_COLOURS)] for i, name in enumerate(names)}


def _figure(image: np.ndarray, calibration: Calibration, height: float, track: pd.DataFrame,
            style: ActionShotStyle):
    from matplotlib.figure import Figure

    from vass.tracking.metric import scale_px_per_m

    px_per_m = scale_px_per_m(calibration, height)
    good = track[track["flag"].isin((OK, AMBIGUOUS))]
    extent = _crop(calibration, good[["u", "v"]].to_numpy(dtype=float), style.crop_margin,
                   px_per_m)
    aspect = (extent[2] - extent[3]) / max(extent[1] - extent[0], 1.0)
    fig = Figure(figsize=(style.width, style.width * aspect + 0.9), dpi=style.dpi)
    ax = fig.subplots()
    ax.imshow(image, interpolation="antialiased")
    if style.grid_spacing > 0:
        for line in _grid_lines(calibration, style.grid_spacing):
            ax.plot(line[:, 0], line[:, 1], color="#4fc3f7", lw=0.4, alpha=0.45)
    _scale_bar(ax, extent, style.scale_bar, px_per_m, height)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    return fig, ax, good


def _save(fig, ax, title: str, path: str | Path) -> Path:
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.6, facecolor="black",
              labelcolor="white", edgecolor="none")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", facecolor="white")
    return Path(path)


def draw_robot_trails(trail: np.ndarray, calibration: Calibration, height: float,
                      path: str | Path, track: pd.DataFrame,
                      background: np.ndarray | None = None, title: str = "light trails",
                      style: ActionShotStyle | None = None, white: float = 235.0) -> Path:
    """Write the light trail with each robot's track in its own colour (PNG, atomically).

    Parameters
    ----------
    trail
        (H, W) maximum luma over the frames.
    calibration
        The camera.
    height
        Height of the robots' lights (m): the plane of the scale bar.
    path
        Output PNG.
    track
        The marker track (``robot`` column; ``u, v`` the robots' points).
    background
        The lit grid image, or None.
    title, style, white
        As :func:`vass.actionshot.draw_light_trail`.
    """
    check_target(path, "draw_robot_trails")
    style = style or ActionShotStyle()
    fig, ax, good = _figure(trail_composite(trail, background, style.dim, white), calibration,
                            height, track, style)
    for robot, colour in _robot_colours(track).items():
        mine = good[good["robot"] == robot]
        frames = mine["frame"].to_numpy()
        uv = mine[["u", "v"]].to_numpy(dtype=float)
        breaks = np.flatnonzero(np.diff(frames) != 1) + 1
        for k, piece in enumerate(np.split(uv, breaks)):
            ax.plot(piece[:, 0], piece[:, 1], color=colour, lw=style.track_width * 1.5,
                    label=robot if k == 0 else None)
    return _save(fig, ax, title, path)


def draw_robot_strobe(trail: np.ndarray, calibration: Calibration, height: float,
                      path: str | Path, track: pd.DataFrame, every: int,
                      background: np.ndarray | None = None, title: str = "stroboscopic",
                      style: ActionShotStyle | None = None, white: float = 235.0) -> Path:
    """Write each robot's pose every ``every`` frames as heading arrows (PNG, atomically).

    Parameters
    ----------
    trail, calibration, height, path, track
        As :func:`draw_robot_trails`.
    every
        Frames between two arrows of a robot.
    background, title, style, white
        As :func:`draw_robot_trails`.
    """
    check_target(path, "draw_robot_strobe")
    style = style or ActionShotStyle()
    dim = trail_composite(np.full_like(trail, np.median(trail[::8, ::8])), background,
                          style.dim, white)
    fig, ax, good = _figure(dim, calibration, height, track, style)
    for robot, colour in _robot_colours(track).items():
        mine = good[(good["robot"] == robot) & (good["frame"] % max(every, 1) == 0)
                    & np.isfinite(good["theta"])]
        if not len(mine):
            continue
        xy = mine[["x", "y"]].to_numpy(dtype=float)
        theta = mine["theta"].to_numpy(dtype=float)
        tip = xy + ARROW_LENGTH_M * np.column_stack([np.cos(theta), np.sin(theta)])
        z = np.full((len(xy), 1), height)
        base_uv = calibration.to_pixel(np.hstack([xy, z]))
        tip_uv = calibration.to_pixel(np.hstack([tip, z]))
        measured = (mine["heading_flag"] != "predicted").to_numpy()
        for k in range(len(xy)):
            ax.annotate("", xy=tip_uv[k], xytext=base_uv[k],
                        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.2,
                                    "alpha": 1.0 if measured[k] else 0.45})
        ax.plot(base_uv[:, 0], base_uv[:, 1], "o", ms=2.5, color=colour,
                label=f"{robot} (every {every} frames; faint: heading predicted)")
    return _save(fig, ax, title, path)
