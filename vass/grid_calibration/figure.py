"""The calibration's diagnostic figure: what was found, how well it fits, where it holds.

Top: the lit image (dimmed) with the intersections used (dots) and rejected (crosses), the
residual vectors magnified so that the larger ones span a good part of a cell, the region the
grid covers (the convex hull of the intersections used) and the floor frame's axes at its
origin.  Bottom: the residual vectors in pixels (all at one origin, with the RMS circle), the
residual size against the distance from the principal point (a lens error grows outwards), and
the numbers and warnings of the fit.  Below: where the tape is not straight (each line's
intersections against a straight line after undistortion, :mod:`.straightness`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from calib.grid import GridCalibration
from calib.grid.fit import covered_fraction
from calib.marker import LED_HEIGHT_M
from vass_base.atomic import atomic_path


def _nice_magnification(residual_norms: np.ndarray, cell_px: float) -> float:
    """A round factor that draws the 95th-percentile residual about 0.4 of a cell long."""
    if residual_norms.size == 0:
        return 1.0
    typical = float(np.percentile(residual_norms, 95))
    if typical <= 0:
        return 1.0
    raw = 0.4 * cell_px / typical
    exponent = np.floor(np.log10(raw))
    for step in (5.0, 2.0, 1.0):
        value = step * 10 ** exponent
        if value <= raw:
            return float(value)
    return float(10 ** exponent)


def plot_calibration(result: GridCalibration, image: np.ndarray, path: str | Path,
                     title: str = "") -> Path:
    """Write the diagnostic PNG of a calibration.

    Parameters
    ----------
    result
        The calibration (detection, fit, statistics).
    image : (H, W) or (H, W, 3) array
        The lit image it was made from.
    path
        PNG to write (atomically).
    title
        Shown above the image (e.g. the source file's name).
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    fit = result.fit
    stats = result.calibration.fit or {}
    det = result.detection
    width, height = det.image_size
    step = max(1, int(round(max(width, height) / 1600)))
    pixels = np.asarray(image)
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(pixels.dtype, 1.0)
    shown = pixels[::step, ::step].astype(np.float32) / np.float32(scale)
    if shown.ndim == 3:
        shown = shown[:, :, :3]

    fig = Figure(figsize=(16, 20.5), dpi=100)
    grid = fig.add_gridspec(3, 3, height_ratios=[2.6, 1.0, 2.6], hspace=0.2, wspace=0.28,
                            left=0.05, right=0.98, top=0.97, bottom=0.03)
    ax = fig.add_subplot(grid[0, :])
    ax.imshow(np.clip(0.2 + 0.55 * shown, 0, 1), cmap="gray", vmin=0, vmax=1,
              extent=(-0.5, width - 0.5, height - 0.5, -0.5), interpolation="antialiased")
    inl = fit.inliers
    uv = fit.uv
    res = fit.residuals
    norms = np.linalg.norm(res[inl], axis=1)
    gain = _nice_magnification(norms, det.cell_px)
    if inl.sum() >= 3:
        import cv2

        hull = cv2.convexHull(uv[inl].astype(np.float32)).reshape(-1, 2)
        covered = 100 * covered_fraction(uv[inl], (width, height))
        ax.add_patch(Polygon(hull, closed=True, facecolor=(0.2, 0.6, 1.0, 0.10),
                             edgecolor=(0.2, 0.6, 1.0, 0.9), linewidth=1.5,
                             label=f"covered region ({covered:.0f} % of the image)"))
    ax.plot(uv[inl, 0], uv[inl, 1], ".", color="#2ca02c", markersize=3.5,
            label=f"intersections used ({int(inl.sum())})")
    if (~inl).any():
        ax.plot(uv[~inl, 0], uv[~inl, 1], "x", color="#d62728", markersize=7, mew=1.5,
                label=f"rejected ({int((~inl).sum())})")
    ax.quiver(uv[:, 0], uv[:, 1], res[:, 0], res[:, 1], angles="xy", scale_units="xy",
              scale=1.0 / gain, color=np.where(inl[:, None], [[0.85, 0.2, 0.1]],
                                               [[0.6, 0.0, 0.6]]),
              width=0.0012, headwidth=3.5, label=f"residual (projected - measured) x {gain:g}")
    _draw_axes(ax, result)
    ax.set_xlim(-0.5, width - 0.5)
    ax.set_ylim(height - 0.5, -0.5)
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    ax.set_title(title or "grid calibration")
    ax.legend(loc="upper right", fontsize=9, framealpha=0.85)

    ax2 = fig.add_subplot(grid[1, 0])
    ax2.scatter(res[inl, 0], res[inl, 1], s=6, color="#1f77b4", label="used")
    if (~inl).any():
        ax2.scatter(res[~inl, 0], res[~inl, 1], s=16, marker="x", color="#d62728",
                    label="rejected")
    rms = float(stats.get("rms_px", np.sqrt(np.mean(norms ** 2)) if norms.size else 0.0))
    circle = np.linspace(0, 2 * np.pi, 200)
    ax2.plot(rms * np.cos(circle), rms * np.sin(circle), "k--", linewidth=1,
             label=f"RMS {rms:.3f} px")
    lim = max(3 * rms, float(np.percentile(norms, 99)) * 1.2 if norms.size else 0.1, 1e-3)
    ax2.set_xlim(-lim, lim)
    ax2.set_ylim(lim, -lim)
    ax2.set_aspect("equal")
    ax2.set_xlabel("residual u (px)")
    ax2.set_ylabel("residual v (px)")
    ax2.set_title("residuals")
    ax2.legend(fontsize=8, loc="upper right")

    ax3 = fig.add_subplot(grid[1, 1])
    intr = fit.camera.intrinsics
    radius = np.hypot(uv[:, 0] - intr.cx, uv[:, 1] - intr.cy)
    ax3.plot(radius[inl], np.linalg.norm(res[inl], axis=1), ".", color="#1f77b4", markersize=4)
    if (~inl).any():
        ax3.plot(radius[~inl], np.linalg.norm(res[~inl], axis=1), "x", color="#d62728")
        ax3.set_yscale("log")
    ax3.set_xlabel("distance from the principal point (px)")
    ax3.set_ylabel("|residual| (px)")
    ax3.set_title("residual against image radius")
    ax3.grid(alpha=0.3)

    ax4 = fig.add_subplot(grid[1, 2])
    ax4.axis("off")
    ax4.text(0.0, 1.0, _summary(result), va="top", ha="left", family="monospace", fontsize=8.5,
             transform=ax4.transAxes, wrap=True)
    _draw_straightness(fig.add_subplot(grid[2, :]), result, shown, det.cell_px)
    path = Path(path)
    with atomic_path(path) as tmp:
        # zlib level 1 (PIL's default is 6): the full-frame panel encodes in a third of the
        # time, the same pixels in a ~20 % larger file
        fig.savefig(tmp, format="png", pil_kwargs={"compress_level": 1})
    return path


def _draw_straightness(ax, result: GridCalibration, shown: np.ndarray, cell_px: float) -> None:
    """Where the tape is not straight (:mod:`vass.grid_calibration.straightness`): each line's
    straight fit (undistorted, drawn back through the lens) and its intersections' departures
    from it, magnified, coloured by the line's RMS departure in mm; the worst lines named."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    from vass.grid_calibration.straightness import tape_straightness

    fit = result.fit
    width, height = result.detection.image_size
    intr = fit.camera.intrinsics
    spacing = result.calibration.grid_spacing or 0.2
    inl = fit.inliers
    lines = tape_straightness(intr, fit.uv[inl], fit.floor_points[inl], spacing)
    ax.imshow(np.clip(0.15 + 0.45 * shown, 0, 1), cmap="gray", vmin=0, vmax=1,
              extent=(-0.5, width - 0.5, height - 0.5, -0.5), interpolation="antialiased")
    ax.set_xlim(-0.5, width - 0.5)
    ax.set_ylim(height - 0.5, -0.5)
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    if not lines:
        ax.set_title("tape straightness: no line with 4 intersections or more")
        return
    departures = np.concatenate([np.abs(line.residual_px) for line in lines])
    gain = _nice_magnification(departures, cell_px)
    worst = max(line.rms_mm for line in lines)
    norm = Normalize(0.0, max(worst, 0.1))
    cmap = colormaps["plasma"]
    for line in lines:
        colour = cmap(norm(line.rms_mm))
        t = np.linspace(0.0, 1.0, 60)[:, None]
        ends = line.ends
        straight = ends[0] + t * (ends[1] - ends[0])
        drawn = intr.rays_to_pixels(np.column_stack([straight, np.ones(len(straight))]))
        ax.plot(drawn[:, 0], drawn[:, 1], "-", color=colour, linewidth=0.8, alpha=0.7)
        # each point's foot on the straight line, and its departure from it magnified
        direction = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])
        rays = intr.pixels_to_rays(line.uv)[:, :2]
        feet = ends[0] + np.outer((rays - ends[0]) @ direction, direction)
        feet_px = intr.rays_to_pixels(np.column_stack([feet, np.ones(len(feet))]))
        shifted = feet_px + gain * (line.uv - feet_px)
        ax.plot(shifted[:, 0], shifted[:, 1], "o-", color=colour, markersize=2.5,
                linewidth=1.2)
    for line in sorted(lines, key=lambda item: -item.max_mm)[:3]:
        k = int(np.argmax(np.abs(line.residual_mm)))
        ax.annotate(f"{line.family} = {line.coordinate:+.2f} m: {line.max_mm:.1f} mm",
                    xy=line.uv[k], xytext=(8, 8), textcoords="offset points", fontsize=9,
                    color="white", bbox={"facecolor": "black", "alpha": 0.6, "pad": 2})
    bar = ScalarMappable(norm=norm, cmap=cmap)
    ax.figure.colorbar(bar, ax=ax, fraction=0.025, pad=0.01,
                       label="line's RMS departure from straight (mm on the floor)")
    ax.set_title(f"tape straightness: each line's intersections against a straight line "
                 f"after undistortion, departures x {gain:g} (worst RMS {worst:.2f} mm)")


def _draw_axes(ax, result: GridCalibration) -> None:
    """The floor frame's x (red) and y (green) axes, three cells long, at its origin."""
    cal = result.calibration
    spacing = cal.grid_spacing or 0.2
    length = 3 * spacing
    pts = np.array([[0.0, 0.0, 0.0], [length, 0.0, 0.0], [0.0, length, 0.0]])
    uv = cal.to_pixel(pts)
    if not np.all(np.isfinite(uv)):
        return
    o = uv[0]
    for end, colour, name in ((uv[1], "#e41a1c", "x"), (uv[2], "#4daf4a", "y")):
        ax.annotate("", xy=end, xytext=o,
                    arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2.5})
        ax.text(end[0], end[1], f" +{name}", color=colour, fontsize=12, fontweight="bold",
                va="center")
    ax.plot(*o, "o", color="white", markeredgecolor="black", markersize=7)


def _summary(result: GridCalibration) -> str:
    stats = result.calibration.fit or {}
    cam = result.fit.camera
    unc = stats.get("uncertainties", {})
    pred = stats.get("predicted_error_mm", {})
    lines = [
        f"intersections  {stats.get('n_points', 0)} used, {stats.get('n_rejected', 0)} rejected",
        f"reprojection   RMS {stats.get('rms_px', 0):.3f} px, max {stats.get('max_px', 0):.3f} px",
        f"on the floor   RMS {stats.get('rms_mm', 0):.3f} mm, max {stats.get('max_mm', 0):.3f} mm",
        f"camera height  {cam.pose.height:.4f} m +- {100 * unc.get('camera_height_m', 0):.2f} cm",
        f"tilt           {np.degrees(cam.pose.tilt):.2f} deg",
        f"fx, fy         {cam.intrinsics.fx:.1f}, {cam.intrinsics.fy:.1f} px "
        f"(+- {unc.get('fx_px', 0):.1f})",
        f"cx, cy         {cam.intrinsics.cx:.1f}, {cam.intrinsics.cy:.1f} px "
        f"(+- {unc.get('cx_px', 0):.1f}, {unc.get('cy_px', 0):.1f})",
        f"refined        {', '.join(stats.get('refined', []))}",
        f"predicted err  {pred.get('floor_rms', 0):.3f} mm floor, "
        f"{pred.get('plane_rms', 0):.3f} mm at {pred.get('plane_height_m', LED_HEIGHT_M):g} m",
    ]
    if stats.get("camera_height_measured_m") is not None:
        lines.append(f"measured h     {stats['camera_height_measured_m']:.3f} m "
                     f"+- {100 * stats['camera_height_sigma_m']:.1f} cm (used in the fit)")
    motion = result.calibration.extra.get("camera_motion")
    if motion:  # vass calibrate --after: the camera's motion to the second grid
        lines += [f"camera motion  {motion['rotation_mrad']:.3f} mrad, up to "
                  f"{motion['image_px']['max']:.2f} px (second grid)",
                  f"               up to {motion['led_plane_mm']['max']:.2f} mm at "
                  f"{motion['plane_height_m']:g} m, noise {motion['noise_mm']:.3f} mm"]
    warnings = stats.get("warnings", [])
    lines.append("")
    lines.append("warnings:" if warnings else "no warnings")
    import textwrap

    for text in warnings:
        lines.extend(textwrap.wrap(text, 60, initial_indent="- ", subsequent_indent="  "))
    return "\n".join(lines)
