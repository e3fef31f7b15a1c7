"""``vass calibrate IMAGE_OR_VIDEO --tags tags.json``: the camera from the floor tags alone.

The image (or a video's lit frames, averaged, as for a grid) is searched for the floor tags of
``tags.json``; each trusted detection (bits and decision margin, :mod:`vass.tags.detect`)
gives four corners of known floor position, and :func:`calib.tags.fit_camera_to_tags` fits
the camera in the tags' floor frame.  Robot tags and ids the file does not name are ignored
(and counted).  A floor tag whose corners do not fit the camera the others agree on is
rejected by the fit's outlier pass (a tag moved since it was measured).

**A grid and tags together.**  Given the grid's spacing, the image is searched for a taped grid
as well (:func:`calib.grid.detect.detect_grid`).  If there is one, the tags alone fix a
first camera (the pose, and the pinhole as :func:`calib.tags.fit_camera_to_tags` says); its
map puts every grid intersection on the floor, the lattice (spacing times its indices, either
handedness) is laid on those by a rigid fit (:func:`grid_in_tag_frame`), and the camera is
fitted again to the tags' corners and the intersections at their lattice places together:
the tags give the floor frame, the grid covers the image and so fixes the distortion.  A
lattice that does not lie within a quarter of its spacing of the intersections is refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from calib.calibration import Calibration
from calib.grid import FitConfig
from calib.marker import LED_HEIGHT_M
from calib.profiles import load_intrinsics
from calib.tags import MIN_POSE_TAGS, fit_camera_to_tags, tag_corner_points
from vass.tags.detect import TagDetector
from vass_base.atomic import ensure_writable_dir
from vass_base.errors import InputError
from vass_base.tag_file import TagSet, read_tag_file, tag_set_to_dict


@dataclass
class TagCalibrationOutcome:
    """What :func:`calibrate_from_tags_file` made.

    Attributes
    ----------
    calibration
        The camera fitted to the floor tags.
    output
        The ``calib.json`` written (None when none was asked for).
    figure
        The diagnostic figure written (None when none was drawn).
    lines
        The summary lines to print.
    """

    calibration: Calibration
    output: Path | None
    figure: Path | None
    lines: list[str] = field(default_factory=list)


def _gray_uint8(image: np.ndarray) -> np.ndarray:
    import cv2

    if image.ndim == 3:
        image = cv2.cvtColor(np.ascontiguousarray(image[..., :3]), cv2.COLOR_RGB2GRAY)
    if image.dtype != np.uint8:
        scale = 255.0 if float(np.nanmax(image)) <= 1.0 else 1.0
        image = np.clip(np.rint(image * scale), 0, 255).astype(np.uint8)
    return np.ascontiguousarray(image)


def grid_in_tag_frame(floor_xy: np.ndarray, indices: np.ndarray, spacing: float
                      ) -> tuple[np.ndarray, float]:
    """The lattice's places in the floor frame: ``spacing`` times ``indices`` (N, 2), turned
    and moved (and mirrored if that fits better: the grid's indices have no handedness of the
    floor's) onto ``floor_xy`` (N, 2, m) by least squares.

    Returns
    -------
    (N, 2) array, float
        The intersections' lattice places (m) and their RMS distance from ``floor_xy`` (m).
    """
    from calib.grid.accuracy import rigid_alignment_2d

    best = None
    for mirror in (1.0, -1.0):
        lattice = spacing * np.asarray(indices, dtype=float) * [1.0, mirror]
        rotation, shift = rigid_alignment_2d(lattice, floor_xy)
        placed = lattice @ rotation.T + shift
        rms = float(np.sqrt(np.mean(np.sum((placed - floor_xy) ** 2, axis=1))))
        if best is None or rms < best[1]:
            best = (placed, rms)
    return best


def _with_grid(gray: np.ndarray, spacing: float, first: Calibration, intrinsics,
               points: np.ndarray, uv: np.ndarray, fit: FitConfig | None):
    """The joint fit of the tags' corners and a grid's intersections (see the module), or
    None (and why) when the image shows no grid."""
    from calib.grid.detect import detect_grid
    from calib.grid.fit import fit_camera_to_points
    from calib.tags import LABELS

    try:
        grid = detect_grid(gray, intrinsics)
    except InputError as exc:
        return None, f"no grid used ({exc})"
    floor_xy = first.to_floor(grid.uv, 0.0)
    placed, rms = grid_in_tag_frame(floor_xy, grid.indices, spacing)
    if not rms <= 0.25 * spacing:
        raise InputError(f"the grid's {len(grid.uv)} intersections do not lie on a lattice of "
                         f"{spacing:g} m where the floor tags put them (RMS {1e3 * rms:.0f} "
                         "mm off); check --spacing and the tags' measured places, or calibrate "
                         "from one of the two")
    all_points = np.concatenate([points, np.column_stack([placed, np.zeros(len(placed))])])
    all_uv = np.concatenate([uv, grid.uv])
    result = fit_camera_to_points(all_points, all_uv, intrinsics, fit or FitConfig(),
                                  spacing=spacing, labels=LABELS)
    said = (f"and a grid of {spacing:g} m: {len(grid.uv)} intersections laid on its lattice "
            f"in the tags' floor frame ({1e3 * rms:.1f} mm RMS from where the tags alone put "
            "them), fitted together with the tags' corners")
    return (result, {"intersections": int(len(grid.uv)), "spacing_m": spacing,
                     "lattice_rms_mm": round(1e3 * rms, 3)}), said


def calibrate_tags(source: str | Path | np.ndarray, tags: TagSet | str | Path, *,
                   camera: str | Path | None = None, frame: int | None = None,
                   fit: FitConfig | None = None, spacing: float | None = None
                   ) -> tuple[Calibration, dict]:
    """The camera from the floor tags, writing nothing.

    Parameters
    ----------
    source
        An image file, a video (its lit frames averaged, or ``frame``), or the image (array).
    tags
        ``tags.json`` or a :class:`TagSet` with at least two floor tags.
    camera
        The lens profile to start from (as ``vass calibrate --camera``).
    frame
        Video only: this frame instead of the lit frames averaged.
    fit
        The fit's options (as for a grid).
    spacing
        A taped grid's spacing (m): use the grid too if the image shows one (see the
        module); None: the tags alone.

    Returns
    -------
    Calibration, dict
        The calibration (its ``fit`` holds the statistics) and what was detected.
    """
    from vass.grid_calibration.calibrate_grid import resolve_camera
    from vass.grid_calibration.frames import LitImage, load_lit_image

    tag_set = tags if isinstance(tags, TagSet) else read_tag_file(tags)
    floor = {t.id: t for t in tag_set.floor_tags}
    if len(floor) < MIN_POSE_TAGS:
        raise InputError(f"the tags file has {len(floor)} floor tag(s); a calibration from "
                         f"tags needs at least {MIN_POSE_TAGS} (each with floor: [x, y, yaw])")
    if isinstance(source, np.ndarray):
        lit = LitImage(image=source, source="array", kind="array")
        camera_name, auto = str(camera or "gopro-hero5-linear-2.7k"), None
    else:
        lit = load_lit_image(source, frame=frame)
        camera_name, auto = resolve_camera(camera, source)
    gray = _gray_uint8(lit.image)
    size = (gray.shape[1], gray.shape[0])
    intrinsics = load_intrinsics(camera_name, size=size)
    detector = TagDetector(tag_set.family)
    found = detector.detect(gray)
    used, ignored, untrusted = [], [], []
    for det in found:
        tag = floor.get(det.id)
        if tag is None:
            ignored.append(det.id)
        elif not det.trusted:
            untrusted.append(det.id)
        else:
            used.append((tag, det))
    if len(used) < MIN_POSE_TAGS:
        seen = ", ".join(str(d.id) for d in found) or "none"
        raise InputError(f"{len(used)} floor tag(s) of the tags file found in "
                         f"{lit.source} (tags seen: {seen}); the camera's pose needs at least "
                         f"{MIN_POSE_TAGS} floor tags in view, its intrinsics 4 or more spread "
                         "over the image")
    used.sort(key=lambda pair: pair[0].id)
    points = tag_corner_points([tag.corners_in_parent() for tag, _ in used])
    uv = np.concatenate([det.corners for _, det in used])
    result, said = fit_camera_to_tags(points, uv, intrinsics, fit)
    grid_record = None
    if spacing is not None:
        joint, grid_said = _with_grid(gray, spacing, Calibration(camera=result.camera),
                                      intrinsics, points, uv, fit)
        said = f"{said}; {grid_said}"
        if joint is not None:
            result, grid_record = joint
    stats = dict(result.stats)
    stats.update({
        "method": "floor tags (AprilTag 36h11 corners)",
        "what_the_tags_determined": said,
        "floor_frame": {"origin": "the tags file's floor frame",
                        "axes": "as the floor tags' [x, y, yaw] give it"},
        "tags": {"used": [tag.id for tag, _ in used], "not_floor_tags": sorted(ignored),
                 "bits_uncertain": sorted(untrusted)},
        "grid": grid_record,
        "source": lit.describe(), "camera_profile": camera_name,
        "camera_profile_given": camera is not None and str(camera) != "auto",
    })
    if auto is not None:
        stats["camera_auto"] = auto
    corners = [[int(tag.id), k, round(float(u), 4), round(float(v), 4), bool(ok)]
               for (tag, _), block in zip(used, np.split(np.arange(len(uv)), len(used)),
                                          strict=True)
               for k, (u, v), ok in zip(range(4), uv[block], result.inliers[block],
                                        strict=True)]
    calibration = Calibration(camera=result.camera, grid_spacing=None, fit=stats,
                              extra={"floor_tags": tag_set_to_dict(TagSet(
                                  tag_set.family, tuple(t for t, _ in used))),
                                     "tag_corners": {"columns": ["id", "corner", "u", "v",
                                                                 "used"], "rows": corners}})
    return calibration, {"result": result, "used": used, "image": gray, "said": said}


def calibrate_from_tags_file(source: str | Path, tags: str | Path, output: str | Path, *,
                             camera: str | None = None, frame: int | None = None,
                             camera_height: float | None = None,
                             camera_height_sigma: float = 0.01,
                             check_height: float = LED_HEIGHT_M, error_bound_mm: float = 1.0,
                             refine: str | None = None, spacing: float | None = None,
                             figure: str | Path | None = "auto") -> TagCalibrationOutcome:
    """:func:`calibrate_tags`, then ``calib.json`` (atomically) and the residual figure."""
    from vass.grid_calibration.calibrate_grid import default_figure_path
    from vass_base.paths import check_outputs

    output = Path(output)
    if output.is_dir():
        raise InputError(f"output {str(output)!r} is a folder; give the calib.json file to write")
    figure_path = None if figure is None else (default_figure_path(output) if figure == "auto"
                                               else Path(figure))
    check_outputs({"the image or video": source, "--tags": tags},
                  {"-o": output, "the diagnostic figure": figure_path})
    ensure_writable_dir(output.parent if str(output.parent) else Path("."))
    names = None
    if refine is not None:
        text = refine.strip().lower()
        names = () if text in ("", "none", "pose") else tuple(
            n.strip() for n in text.split(",") if n.strip())
    config = FitConfig(refine=names, camera_height=camera_height,
                       camera_height_sigma=camera_height_sigma, check_height=check_height,
                       error_bound_mm=error_bound_mm)
    calibration, found = calibrate_tags(source, tags, camera=camera, frame=frame, fit=config,
                                        spacing=spacing)
    if figure_path is not None:
        plot_tag_residuals(found["image"], found["result"], figure_path,
                           title=f"{Path(source).name}: calibration from floor tags")
    calibration.save(output)
    stats = calibration.fit or {}
    cam = calibration.camera
    lines = [f"{output}: {len(found['used'])} floor tags ({stats['n_points']} corners, "
             f"{stats['n_rejected']} rejected); reprojection RMS {stats['rms_px']:.3f} px, "
             f"{stats['rms_mm']:.3f} mm on the floor",
             f"{found['said']}",
             f"camera {cam.pose.height:.3f} m above the floor, tilt "
             f"{np.degrees(cam.pose.tilt):.2f} deg; predicted error "
             f"{stats['predicted_error_mm']['plane_rms']:.2f} mm RMS at "
             f"{stats['predicted_error_mm']['plane_height_m']:g} m"]
    if figure_path is not None:
        lines.append(f"figure: {figure_path}")
    return TagCalibrationOutcome(calibration, output, figure_path, lines)


def plot_tag_residuals(image: np.ndarray, fit, path: Path, title: str) -> Path:
    """The image with each used corner and its reprojection residual (magnified).  Drawn on
    a :class:`matplotlib.figure.Figure` of its own: no pyplot, no backend change (a notebook's
    backend and open figures stay as they were)."""
    from matplotlib.figure import Figure

    from vass_base.atomic import atomic_path

    residual = fit.residuals
    norm = np.linalg.norm(residual, axis=1)
    gain = 100.0 / max(float(np.max(norm)), 1e-3) if len(norm) else 1.0
    gain = float(10 ** np.floor(np.log10(gain)))
    fig = Figure(figsize=(10, 10 * image.shape[0] / image.shape[1]), dpi=120)
    ax = fig.subplots()
    ax.imshow(image, cmap="gray", vmin=0, vmax=255)
    ok = fit.inliers
    ax.quiver(fit.uv[:, 0], fit.uv[:, 1], residual[:, 0] * gain, residual[:, 1] * gain,
              color=np.where(ok, "tab:orange", "tab:red").tolist(), angles="xy",
              scale_units="xy", scale=1.0, width=0.002)
    ax.scatter(fit.uv[:, 0], fit.uv[:, 1], s=6, c="tab:cyan")
    ax.set_title(f"{title}\nresiduals x{gain:g} (RMS {np.sqrt(np.mean(norm[ok] ** 2)):.3f} px; "
                 "red: rejected)", fontsize=9)
    ax.set_axis_off()
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path
