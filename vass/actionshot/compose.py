"""Action shots: the camera-measured counterparts of the paper's Figs. 18-20.

Two pictures, both in the camera's own view (pixels), so that nothing but the calibration's
overlays depends on the fit:

- :func:`draw_light_trail` — the maximum of every pixel over the video (the LED's light trail)
  laid over the lit grid image (or the trail's own dark frame), with the tracked path coloured by
  phase, the reference path(s), the calibrated 20 cm grid and a scale bar;
- :func:`draw_strobe` — the LED as it was every N frames (patches of the frames pasted at their
  place) over the same background, with the times of some samples.

Blending is a "screen" of the light over the dimmed background: ``1 - (1 - b)(1 - l)``, so the
trail stays white where it saturated and the grid shows through where it did not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from calib.calibration import Calibration
from vass.actionshot.reference import ReferencePath
from vass.actionshot.trail import StrobeSample
from vass.tracking.flags import AMBIGUOUS, INTERPOLATED, OK
from vass_base.atomic import atomic_path, check_target

# Paper's Figs. 18-20: the red circle is the reference of periods 1 and 2, the blue one of 3.
REFERENCE_COLOURS = {1: "#d62728", 2: "#d62728", 3: "#1f77b4"}
TRACK_COLOURS = ("#ffd600", "#00e676", "#ff40ff", "#00e5ff", "#ff9100", "#c6ff00")
LIGHT_COLOUR = np.array([1.0, 0.93, 0.75])  # warm white


@dataclass(frozen=True)
class ActionShotStyle:
    """Look of the action shots.

    Parameters
    ----------
    dim
        Brightness of the background image (0..1).
    grid_spacing
        Spacing of the calibrated grid overlay (m); 0 hides it.
    scale_bar
        Length of the scale bar on the marker's plane (m).
    crop_margin
        Margin around the track and the reference in the picture (m on the marker's plane,
        converted at the image centre); None shows the whole frame.
    track_width
        Line width of the tracked path (points): thin, so the light trail shows beside it.
    width
        Figure width (inches).
    dpi
        Resolution of the PNG.
    """

    dim: float = 0.45
    grid_spacing: float = 0.20
    scale_bar: float = 0.5
    crop_margin: float | None = 0.35
    track_width: float = 0.7
    width: float = 11.0
    dpi: int = 150


def _normalise(image: np.ndarray | None, shape: tuple[int, int]) -> np.ndarray:
    """A background as float RGB in [0, 1] of the frame's shape (black if None)."""
    if image is None:
        return np.zeros((*shape, 3))
    image = np.asarray(image)
    if image.shape[:2] != shape:
        raise ValueError(f"background is {image.shape[1]}x{image.shape[0]}, frames are "
                         f"{shape[1]}x{shape[0]}")
    scale = 65535.0 if image.dtype == np.uint16 else (255.0 if image.dtype.kind in "ui" else 1.0)
    rgb = image.astype(float) / scale
    if rgb.ndim == 2:
        rgb = np.repeat(rgb[:, :, None], 3, axis=2)
    return np.clip(rgb[:, :, :3], 0.0, 1.0)


def _light(luma: np.ndarray, dark: float, white: float) -> np.ndarray:
    """Light above the dark level, 0..1, as a warm-white RGB layer."""
    level = np.clip((luma.astype(float) - dark) / max(white - dark, 1.0), 0.0, 1.0)
    return level[:, :, None] * LIGHT_COLOUR


def _screen(base: np.ndarray, light: np.ndarray) -> np.ndarray:
    return 1.0 - (1.0 - base) * (1.0 - light)


def trail_composite(trail: np.ndarray, background: np.ndarray | None, dim: float,
                    white: float = 235.0) -> np.ndarray:
    """RGB image (H, W, 3) in [0, 1]: the light trail screened over the dimmed background.

    Parameters
    ----------
    trail
        (H, W) maximum luma over the frames.
    background
        Lit grid image (grey or RGB) of the same size, or None for black.
    dim
        Background brightness factor.
    white
        Luma of full light (235 for limited-range video).
    """
    dark = float(np.median(trail[::8, ::8]))
    return _screen(dim * _normalise(background, trail.shape), _light(trail, dark, white))


def strobe_composite(samples: Sequence[StrobeSample], shape: tuple[int, int],
                     background: np.ndarray | None, dim: float, dark: float,
                     white: float = 235.0) -> np.ndarray:
    """RGB image (H, W, 3): the LED patches every N frames screened over the background.

    Parameters
    ----------
    samples
        The LED's patches every N frames.
    shape
        (H, W) of the image (px).
    background
        The lit grid image under the patches, or None.
    dim
        Brightness of the background (0..1).
    dark
        Luma of the dark room (the patches' floor).
    white
        Luma of full light (235 for limited-range video, 255 for full range).
    """
    base = dim * _normalise(background, shape)
    for sample in samples:
        h, w = sample.patch.shape
        region = base[sample.v0:sample.v0 + h, sample.u0:sample.u0 + w]
        region[:] = _screen(region, _light(sample.patch, dark, white))
    return base


OUTSIDE_LOG_COLOUR = "#bdbdbd"  # track rows before or after the log (phase 0)


def _phase_colours(phases: np.ndarray, with_phases: bool = True) -> list[str]:
    if not with_phases:
        return [TRACK_COLOURS[0]] * len(phases)
    return [TRACK_COLOURS[(int(p) - 1) % len(TRACK_COLOURS)] if p > 0 else OUTSIDE_LOG_COLOUR
            for p in phases]


def _grid_lines(calibration: Calibration, spacing: float) -> list[np.ndarray]:
    """Pixel polylines of the floor grid lines (z = 0) that cross the image."""
    width, height = calibration.image_size
    corners = np.array([[0, 0], [width - 1, 0], [0, height - 1], [width - 1, height - 1],
                        [width / 2, 0], [width / 2, height - 1], [0, height / 2],
                        [width - 1, height / 2]], dtype=float)
    floor = calibration.to_floor(corners, 0.0)
    if not np.all(np.isfinite(floor)):
        return []
    lo, hi = floor.min(axis=0) - spacing, floor.max(axis=0) + spacing
    lines = []
    samples = np.linspace(0.0, 1.0, 80)
    for axis in (0, 1):
        other = 1 - axis
        for k in np.arange(np.ceil(lo[axis] / spacing), np.floor(hi[axis] / spacing) + 1):
            xyz = np.zeros((len(samples), 3))
            xyz[:, axis] = k * spacing
            xyz[:, other] = lo[other] + samples * (hi[other] - lo[other])
            uv = calibration.to_pixel(xyz)
            inside = (uv[:, 0] >= -1) & (uv[:, 0] <= width) & (uv[:, 1] >= -1) & \
                (uv[:, 1] <= height)
            if inside.sum() >= 2:
                lines.append(uv[inside])
    return lines


def _crop(calibration: Calibration, points: np.ndarray, margin_m: float | None,
          px_per_m: float) -> tuple[float, float, float, float]:
    width, height = calibration.image_size
    points = points[np.all(np.isfinite(points), axis=1)] if len(points) else points
    if margin_m is None or len(points) == 0:
        return (-0.5, width - 0.5, height - 0.5, -0.5)
    margin = margin_m * px_per_m
    u0, v0 = np.maximum(points.min(axis=0) - margin, [-0.5, -0.5])
    u1, v1 = np.minimum(points.max(axis=0) + margin, [width - 0.5, height - 0.5])
    return (float(u0), float(u1), float(v1), float(v0))


def _draw(path: str | Path, image: np.ndarray, calibration: Calibration, marker_height: float,
          track: pd.DataFrame | None, reference: ReferencePath | None, title: str,
          style: ActionShotStyle, annotate: pd.DataFrame | None = None) -> Path:
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from vass.tracking.metric import scale_px_per_m

    px_per_m = scale_px_per_m(calibration, marker_height)
    points = [np.zeros((0, 2))]
    good = None
    if track is not None and len(track):
        good = track[track["flag"].isin((OK, AMBIGUOUS, INTERPOLATED))]
        points.append(good[["u", "v"]].to_numpy(dtype=float))
    ref_uv = None
    if reference is not None:
        xyz = np.concatenate([reference.xy, np.full((len(reference.xy), 1), marker_height)],
                             axis=1)
        ref_uv = calibration.to_pixel(xyz)
        points.append(ref_uv)
    extent = _crop(calibration, np.concatenate(points), style.crop_margin, px_per_m)
    aspect = (extent[2] - extent[3]) / max(extent[1] - extent[0], 1.0)
    fig = Figure(figsize=(style.width, style.width * aspect + 0.9), dpi=style.dpi)
    ax = fig.subplots()
    ax.imshow(image, interpolation="antialiased")
    handles = []
    if style.grid_spacing > 0:
        for line in _grid_lines(calibration, style.grid_spacing):
            ax.plot(line[:, 0], line[:, 1], color="#4fc3f7", lw=0.4, alpha=0.45)
        handles.append(Line2D([], [], color="#4fc3f7", lw=0.8,
                              label=f"calibrated {style.grid_spacing * 100:.0f} cm grid (floor)"))
    if reference is not None and ref_uv is not None:
        for phase in np.unique(reference.phase):
            sel = reference.phase == phase
            colour = REFERENCE_COLOURS.get(int(phase), "#9467bd")
            ax.plot(ref_uv[sel, 0], ref_uv[sel, 1], color=colour, lw=1.4, ls="--", alpha=0.95)
        by_colour: dict[str, list[int]] = {}
        for phase in np.unique(reference.phase):
            by_colour.setdefault(REFERENCE_COLOURS.get(int(phase), "#9467bd"), []).append(
                int(phase))
        for colour, phases in by_colour.items():
            names = ", ".join(str(p) for p in phases if p > 0)
            label = (f"reference, phase{'s' if len(phases) > 1 else ''} {names}" if names
                     else "reference")
            handles.append(Line2D([], [], color=colour, lw=1.4, ls="--", label=label))
    if good is not None and len(good):
        uv = good[["u", "v"]].to_numpy(dtype=float)
        with_phases = reference is not None
        if with_phases:
            log_time = good["t"].to_numpy(dtype=float) - reference.placement.time_offset
            phases = reference.phase_at(log_time)
        else:
            phases = np.zeros(len(uv), dtype=int)
        # Do not draw a segment across a gap of missing frames.
        frames = good["frame"].to_numpy()
        joined = np.diff(frames) == 1
        segments = np.stack([uv[:-1], uv[1:]], axis=1)[joined]
        colours = np.array(_phase_colours(phases[:-1], with_phases), dtype=object)[joined]
        ax.add_collection(LineCollection(segments, colors=list(colours),
                                         linewidths=style.track_width, alpha=0.9))
        for phase in np.unique(phases):
            if not with_phases:
                label = "camera track"
            elif phase > 0:
                label = f"camera track, phase {int(phase)}"
            else:
                label = "camera track, outside the log"
            handles.append(Line2D([], [], color=_phase_colours(np.array([phase]),
                                                               with_phases)[0],
                                  lw=1.2, label=label))
        missing = int((track["flag"] == "missing").sum())
        if missing:
            handles.append(Line2D([], [], color="none", label=f"{missing} frames missing "
                                  "(gaps not drawn)"))
    if annotate is not None:
        for _, row in annotate.iterrows():
            ax.annotate(f"{row['t']:.0f} s", (row["u"], row["v"]), xytext=(6, -6),
                        textcoords="offset points", color="white", fontsize=7)
    _scale_bar(ax, extent, style.scale_bar, px_per_m, marker_height)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    caption = title
    if reference is not None:
        caption += f"\nreference: {reference.placement.source}"
    ax.set_title(caption, fontsize=10)
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.6,
                  facecolor="black", labelcolor="white", edgecolor="none")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        # zlib level 1, not PIL's 6: a third of the encoding time for a full-frame image, the
        # same pixels in a ~20 % larger file
        fig.savefig(tmp, format="png", facecolor="white", pil_kwargs={"compress_level": 1})
    return Path(path)


def _scale_bar(ax, extent, length_m: float, px_per_m: float, height: float) -> None:
    if not length_m > 0:
        return
    length = length_m * px_per_m
    u0 = extent[0] + 0.04 * (extent[1] - extent[0])
    v0 = extent[2] - 0.05 * (extent[2] - extent[3])
    ax.plot([u0, u0 + length], [v0, v0], color="white", lw=3, solid_capstyle="butt")
    ax.text(u0 + length / 2, v0 - 0.015 * (extent[2] - extent[3]),
            f"{length_m * 100:.0f} cm at {height:.2f} m", color="white", ha="center",
            va="bottom", fontsize=8)


def draw_light_trail(trail: np.ndarray, calibration: Calibration, marker_height: float,
                     path: str | Path, track: pd.DataFrame | None = None,
                     background: np.ndarray | None = None,
                     reference: ReferencePath | None = None, title: str = "light trail",
                     style: ActionShotStyle | None = None, white: float = 235.0) -> Path:
    """Write the light-trail action shot as a PNG (atomically).

    Parameters
    ----------
    trail
        (H, W) maximum luma over the frames (:class:`~vass.actionshot.trail.TrailRecorder`).
    calibration
        The camera (for the grid, the scale bar and the reference's pixels).
    marker_height
        The LED's height (m): the plane of the reference and the scale bar.
    path
        Output PNG.
    track
        The track table (``track.csv``), drawn coloured by phase.
    background
        The lit grid image (e.g. the renderer's ``grid.png``), or None.
    reference
        The run's reference path (:func:`~vass.actionshot.reference.reference_from_log`).
    title
        Figure title.
    style
        Look (:class:`ActionShotStyle`).
    white
        Luma of full light (235 for limited-range video, 255 for full range).
    """
    check_target(path, "draw_light_trail")
    style = style or ActionShotStyle()
    image = trail_composite(trail, background, style.dim, white)
    return _draw(path, image, calibration, marker_height, track, reference, title, style)


def draw_strobe(samples: Sequence[StrobeSample], trail: np.ndarray, calibration: Calibration,
                marker_height: float, path: str | Path,
                track: pd.DataFrame | None = None, background: np.ndarray | None = None,
                reference: ReferencePath | None = None, title: str = "stroboscopic",
                style: ActionShotStyle | None = None, white: float = 235.0,
                label_every: int = 10) -> Path:
    """Write the stroboscopic action shot as a PNG (atomically).

    Parameters
    ----------
    samples
        The LED's patches every N frames (:class:`~vass.actionshot.trail.TrailRecorder`).
    trail
        (H, W) maximum luma over the frames (its median is the dark level).
    calibration, marker_height, path, track, background, reference, title, style, white
        As for :func:`draw_light_trail`.
    label_every
        Write the time of every this-many-th sample (0: none).
    """
    check_target(path, "draw_strobe")
    style = style or ActionShotStyle()
    dark = float(np.median(trail[::8, ::8]))
    image = strobe_composite(samples, trail.shape, background, style.dim, dark, white)
    annotate = None
    if track is not None and samples and label_every > 0:
        indices = [s.index for s in samples][::label_every]
        annotate = track[track["frame"].isin(indices) & track["u"].notna()]
    return _draw(path, image, calibration, marker_height, track, reference, title, style,
                 annotate=annotate)
