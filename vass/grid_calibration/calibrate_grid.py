"""Calibration from the lit floor grid: :func:`calibrate` (``vass.calibrate``, writes nothing) and
:func:`calibrate_file` (``vass calibrate``: the same, then ``calib.json`` and the figure)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calib.calibration import Calibration
from calib.camera import Intrinsics
from calib.grid import (
    DEFAULT_ORIGIN,
    FitConfig,
    GridCalibration,
    GridDetectionConfig,
    calibrate_image,
)
from calib.marker import LED_HEIGHT_M
from calib.profiles import DEFAULT_CAMERA, load_intrinsics
from vass.grid_calibration.frames import DEFAULT_MAX_FRAMES, LitImage, load_lit_image
from vass_base.atomic import ensure_writable_dir
from vass_base.errors import InputError


@dataclass(frozen=True)
class CalibrateOutcome:
    """What :func:`calibrate_file` made.

    Attributes
    ----------
    result
        The calibration with its detection and fit.
    lit
        The image it came from.
    output
        The ``calib.json`` written.
    figure
        The diagnostic PNG written, or None.
    """

    result: GridCalibration
    lit: LitImage
    output: Path
    figure: Path | None

    @property
    def calibration(self) -> Calibration:
        return self.result.calibration


def resolve_camera(camera: str | Path | None, source: str | Path,
                   single_file: bool = False) -> tuple[str, str | None]:
    """The camera to start from, and why when it was chosen from the telemetry.

    ``"auto"``, or no camera for a video that carries GoPro telemetry, takes the lens database
    entry the telemetry names (:func:`vass.video.recording.auto_camera`); no camera otherwise
    takes :data:`calib.profiles.DEFAULT_CAMERA`.

    Parameters
    ----------
    camera
        What was asked for: None, ``"auto"``, or a name or file (returned as it is).
    source
        The image or video of the grid.
    single_file
        Video only: read that file, not every chapter of its GoPro recording.

    Raises
    ------
    InputError
        ``"auto"`` for a file whose telemetry names no camera of the database.
    """
    if camera is not None and str(camera) != "auto":
        return str(camera), None
    from vass.grid_calibration.frames import is_image_file
    from vass.video.telemetry import has_gpmf

    if is_image_file(source) or not has_gpmf(source):
        if camera == "auto":
            raise InputError(f"camera 'auto' needs a video with GoPro telemetry; {source} has "
                             "none: name the camera (vass cameras lists the database)")
        return DEFAULT_CAMERA, None
    from vass.video import VideoSource
    from vass.video.recording import auto_camera, recording_chapters, recording_telemetry

    chapters = recording_chapters(source, single_file)
    infos = []
    for chapter in chapters:
        with VideoSource(chapter, threads=False) as video:
            infos.append(video.info)
    auto = auto_camera(recording_telemetry(chapters, infos), infos[0])
    if auto.entry is None:
        if camera == "auto":
            raise InputError(f"camera 'auto' found no lens profile for {source}: {auto.reason}; "
                             "name the camera (vass cameras lists the database)")
        return DEFAULT_CAMERA, f"telemetry gave no database entry ({auto.reason}); default used"
    return auto.entry, f"camera auto: {auto.entry} ({auto.reason})"


#: The diagnostic figure's default name: ``calib.json`` -> ``calib.residuals.png`` beside it.  A
#: plain ``.png`` would be the grid photo itself for ``vass calibrate grid.png -o grid.json``.
FIGURE_SUFFIX = ".residuals.png"


def default_figure_path(output: str | Path) -> Path:
    """``calib.json`` -> ``calib.residuals.png`` beside it (see ``FIGURE_SUFFIX``)."""
    output = Path(output)
    stem = output.stem if output.suffix else output.name
    return output.with_name(stem + FIGURE_SUFFIX)


def calibrate(image_or_video: str | Path | np.ndarray, *, spacing: float = 0.20,
              camera: str | Path | Intrinsics | None = None, camera_height: float | None = None,
              camera_height_sigma: float = 0.01, refine: Sequence[str] | None = None,
              check_height: float = LED_HEIGHT_M, origin: str = DEFAULT_ORIGIN,
              frame: int | None = None, max_frames: int = DEFAULT_MAX_FRAMES,
              detection: GridDetectionConfig | None = None, progress: bool = False) -> Calibration:
    """Calibrate the camera from the lit floor grid, writing nothing (the contract's
    ``vass.calibrate``).

    Parameters
    ----------
    image_or_video
        An image file of the lit grid, a video whose lit frames show it, or the image itself
        ((H, W) or (H, W, 3) array, RGB).
    spacing
        Grid spacing (m).
    camera
        Starting camera: a built-in name, a Gyroflow lens profile, a calib.json or an
        :class:`~calib.camera.Intrinsics`; None for the default profile (recorded in the
        calibration's statistics as assumed, not given).
    camera_height
        Measured height of the lens above the floor (m), which pins the focal length where a
        view from straight above cannot; None to leave it to the grid.
    camera_height_sigma
        Uncertainty of ``camera_height`` (m).
    refine
        Intrinsics to refine (``fx, fy, cx, cy`` and the lens model's coefficients); None for
        all, ``()`` for the pose only.
    check_height
        Height of the plane on which the predicted position error is reported (m).
    origin
        Floor-frame origin (see :mod:`calib.grid.floor_frame`).
    frame
        Video only: use this frame (0-based) instead of searching for the lit ones.
    max_frames
        Video only: average at most this many lit frames.
    detection
        Options of the grid detection.
    progress
        Progress bar while scanning a video.

    Returns
    -------
    Calibration
        The camera (``fit`` holds the statistics and warnings; ``save`` writes ``calib.json``).

    Raises
    ------
    InputError
        An unreadable input, a grid that cannot be found or fitted, an option out of range.
    """
    fit = FitConfig(refine=None if refine is None else tuple(refine),
                    camera_height=camera_height, camera_height_sigma=camera_height_sigma,
                    check_height=check_height)
    result, _, _ = calibrate_source(image_or_video, spacing, camera, fit=fit, origin=origin,
                                    frame=frame, max_frames=max_frames, detection=detection,
                                    progress=progress)
    return result.calibration


def calibrate_source(source: str | Path | np.ndarray, spacing: float = 0.20,
                     camera: str | Path | Intrinsics | None = None, *,
                     fit: FitConfig | None = None, origin: str = DEFAULT_ORIGIN,
                     frame: int | None = None, max_frames: int = DEFAULT_MAX_FRAMES,
                     detection: GridDetectionConfig | None = None, progress: bool = False,
                     single_file: bool = False
                     ) -> tuple[GridCalibration, LitImage, Intrinsics]:
    """The work of :func:`calibrate` with the fit's options as a :class:`FitConfig`; returns the
    calibration with its detection and fit, the lit image and the starting intrinsics.

    Parameters
    ----------
    source, spacing, camera, origin, frame, max_frames, detection, progress
        As for :func:`calibrate` (``camera="auto"``: from a video's GoPro telemetry, see
        :func:`resolve_camera`; the profile is scaled to the image's size when its aspect
        allows).
    fit
        Options of the fit.
    single_file
        Video only: read that file, not every chapter of its GoPro recording.
    """
    camera_given = camera is not None and str(camera) != "auto"
    if isinstance(source, np.ndarray):
        if frame is not None:
            raise InputError("a frame number applies to videos; the input is an image")
        lit = LitImage(image=source, source="array", kind="array")
        name = "the image"
    else:
        lit = load_lit_image(source, frame=frame, max_frames=max_frames, progress=progress,
                             single_file=single_file)
        name = Path(source).name
    size = (int(lit.image.shape[1]), int(lit.image.shape[0]))
    auto_reason = None
    if isinstance(camera, Intrinsics):
        intrinsics, camera_name = camera, camera.name
    else:
        if isinstance(source, np.ndarray):
            if camera is not None and str(camera) == "auto":
                raise InputError("camera 'auto' needs a video with GoPro telemetry; the input "
                                 "is an image: name the camera")
            camera_name = str(DEFAULT_CAMERA if camera is None else camera)
        else:
            camera_name, auto_reason = resolve_camera(camera, source, single_file)
        intrinsics = load_intrinsics(camera_name, size=size)
    result = calibrate_image(lit.image, intrinsics, spacing, detection=detection, fit=fit,
                             origin=origin, what=name)
    stats = result.calibration.fit
    stats["source"] = lit.describe()
    stats["camera_profile"] = camera_name
    stats["camera_profile_given"] = camera_given
    if auto_reason is not None:
        stats["camera_auto"] = auto_reason
    return result, lit, intrinsics


def calibrate_file(source: str | Path, output: str | Path, spacing: float = 0.20,
                   camera: str | Path | None = None, figure: str | Path | None = "auto",
                   frame: int | None = None, max_frames: int = DEFAULT_MAX_FRAMES,
                   origin: str = DEFAULT_ORIGIN, fit: FitConfig | None = None,
                   detection: GridDetectionConfig | None = None,
                   progress: bool = False, single_file: bool = False,
                   extra: dict | None = None,
                   after: str | Path | None = None,
                   after_last: bool = False) -> CalibrateOutcome:
    """Calibrate from an image or a video of the lit grid and write the results
    (:func:`calibrate_source`, then ``calib.json`` and the figure).

    Parameters
    ----------
    source
        Image file or video.
    output
        ``calib.json`` to write (atomically; nothing is written if the calibration fails).
    spacing
        Grid spacing (m).
    camera
        Starting camera: a built-in name, a Gyroflow lens profile or a calib.json; None for
        the default profile (recorded in ``calib.json`` as assumed, not given).
    figure
        Diagnostic PNG: ``"auto"`` for ``output`` with a ``.png`` suffix, a path, or None.
    frame
        Video only: use this frame (0-based) instead of searching for the lit ones.
    max_frames
        Video only: average at most this many lit frames.
    origin
        Floor-frame origin (see :mod:`calib.grid.floor_frame`).
    fit
        Options of the fit.
    detection
        Options of the detection.
    progress
        Progress bar while scanning a video.
    single_file
        Video only: read that file, not every chapter of its GoPro recording.
    extra
        Further top-level fields of ``calib.json`` (``reliable``, ``reliability_notes``,
        ``camera_motion``), kept by :class:`calib.Calibration` on load.
    after
        A second image or video of the grid (filmed after the runs): how far the camera moved
        between the two goes to ``calib.json``'s ``camera_motion``, and to its warnings when
        above the noise (:mod:`vass.grid_calibration.motion`).
    after_last
        Video only: the same, with the video's last run of lit frames as the second grid
        (the calibration is made from its first run).
    """
    output = Path(output)
    if output.exists() and output.is_dir():
        raise InputError(f"output {str(output)!r} is a folder; give the calib.json file to write")
    ensure_writable_dir(output.parent if str(output.parent) else Path("."))
    result, lit, intrinsics = calibrate_source(source, spacing, camera, fit=fit, origin=origin,
                                               frame=frame, max_frames=max_frames,
                                               detection=detection, progress=progress,
                                               single_file=single_file)
    if after is not None or after_last:
        later = _after_grid(source, after, lit, max_frames=max_frames, progress=progress,
                            single_file=single_file)
        result.calibration.extra["camera_motion"] = _motion(result, lit, later,
                                                            spacing=spacing, fit=fit)
    figure_path = None
    if figure is not None:
        from vass.grid_calibration.figure import plot_calibration

        figure_path = default_figure_path(output) if figure == "auto" else Path(figure)
        title = f"{Path(source).name}: grid calibration ({intrinsics.name}, spacing {spacing:g} m)"
        plot_calibration(result, lit.image, figure_path, title=title)
    result.calibration.extra.update(extra or {})
    result.calibration.save(output)
    return CalibrateOutcome(result=result, lit=lit, output=output, figure=figure_path)


def _after_grid(source: str | Path, after: str | Path | None, lit: LitImage, *,
                max_frames: int, progress: bool, single_file: bool) -> LitImage:
    """The second grid: ``after`` (image or video), else the source video's last lit run."""
    from vass.grid_calibration.frames import pick_lit_frames

    if after is not None:
        return load_lit_image(after, max_frames=max_frames, progress=progress,
                              single_file=single_file)
    if lit.kind != "video":
        raise InputError("--after-last takes the last lit frames of a video; the grid is an "
                         "image: give the second grid with --after IMAGE")
    later = pick_lit_frames(source, max_frames=max_frames, progress=progress,
                            single_file=single_file, last_run=True)
    if later.lit_runs < 2:
        raise InputError(f"{Path(source).name} has one run of lit frames (frames "
                         f"{lit.frames[0]}-{lit.frames[-1]}), so its first and last are the "
                         "same: film the grid again with the lights on after the runs, or give "
                         "that grid with --after")
    return later


def _motion(result: GridCalibration, lit: LitImage, later: LitImage, *, spacing: float,
            fit: FitConfig | None) -> dict:
    """``camera_motion`` between the calibration's grid and the ``later`` one; a significant
    motion's warning is added to the calibration's warnings."""
    from vass.grid_calibration.motion import camera_motion, fit_pose, motion_warning

    size = result.calibration.image_size
    later_size = (int(later.image.shape[1]), int(later.image.shape[0]))
    if later_size != size:
        raise InputError(f"the --after grid {Path(later.source).name} is {later_size[0]}x"
                         f"{later_size[1]} and the calibration's is {size[0]}x{size[1]}: give "
                         "a frame of the same camera in the same mode")
    height = fit.check_height if fit is not None else LED_HEIGHT_M
    poses = [fit_pose(image.image, result.calibration, image.describe(), spacing=spacing,
                      height=height, what=Path(image.source).name) for image in (lit, later)]
    motion = camera_motion(*poses, height)
    warning = motion_warning(motion)
    if warning is not None:
        result.calibration.fit.setdefault("warnings", []).append(warning)
    return motion
