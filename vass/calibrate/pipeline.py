"""``vass calibrate``'s work: read the lit grid, calibrate, write ``calib.json`` and the figure."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from calib.calibration import Calibration
from calib.grid import DEFAULT_ORIGIN, DetectionConfig, FitConfig, GridCalibration, calibrate_image
from calib.profiles import DEFAULT_CAMERA, load_intrinsics
from vass.calibrate.frames import DEFAULT_MAX_FRAMES, LitImage, load_lit_image
from vass_base.atomic import ensure_writable_dir
from vass_base.errors import InputError


def resolve_camera(camera: str | Path | None, source: str | Path,
                   single_file: bool = False) -> tuple[str, str | None]:
    """The camera to start from, and why when it was chosen from the telemetry.

    ``"auto"``, or no camera for a video that carries GoPro telemetry, takes the lens database
    entry the telemetry names (:func:`vass.video.recording.auto_camera`); no camera otherwise
    takes :data:`calib.profiles.DEFAULT_CAMERA`.

    Raises
    ------
    InputError
        ``"auto"`` for a file whose telemetry names no camera of the database.
    """
    if camera is not None and str(camera) != "auto":
        return str(camera), None
    from vass.calibrate.frames import is_image_file
    from vass.video.telemetry import has_gpmf

    if is_image_file(source) or not has_gpmf(source):
        if camera == "auto":
            raise InputError(f"--camera auto needs a video with GoPro telemetry; {source} has "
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
            raise InputError(f"--camera auto found no lens profile for {source}: {auto.reason}; "
                             "name the camera (vass cameras lists the database)")
        return DEFAULT_CAMERA, f"telemetry gave no database entry ({auto.reason}); default used"
    return auto.entry, f"--camera auto: {auto.entry} ({auto.reason})"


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


def default_figure_path(output: str | Path) -> Path:
    """``calib.json`` -> ``calib.png`` beside it."""
    output = Path(output)
    return output.with_suffix(".png") if output.suffix else output.with_name(output.name + ".png")


def calibrate_file(source: str | Path, output: str | Path, spacing: float = 0.20,
                   camera: str | Path | None = None, figure: str | Path | None = "auto",
                   frame: int | None = None, max_frames: int = DEFAULT_MAX_FRAMES,
                   origin: str = DEFAULT_ORIGIN, fit: FitConfig | None = None,
                   detection: DetectionConfig | None = None,
                   progress: bool = False, single_file: bool = False) -> CalibrateOutcome:
    """Calibrate from an image or a video of the lit grid and write the results.

    Parameters
    ----------
    source
        Image file or video.
    output
        ``calib.json`` to write (atomically; nothing is written if the calibration fails).
    spacing
        Grid spacing (m).
    camera
        Starting camera: ``"auto"`` (from the video's GoPro telemetry), a lens database entry,
        a built-in name, a Gyroflow lens profile or a calib.json, at any size of the same
        aspect; None for auto with telemetry, else the default profile (recorded in
        ``calib.json`` as assumed, not given).
    figure
        Diagnostic PNG: ``"auto"`` for ``output`` with a ``.png`` suffix, a path, or None.
    frame, max_frames
        Video only: one chosen frame, or at most this many lit frames averaged.
    origin
        Floor-frame origin (see :mod:`calib.grid.floor_frame`).
    fit, detection
        Options of the fit and of the detection.
    progress
        Progress bar while scanning a video.
    single_file
        Video only: read that file, not every chapter of its GoPro recording.
    """
    output = Path(output)
    if output.exists() and output.is_dir():
        raise InputError(f"output {str(output)!r} is a folder; give the calib.json file to write")
    ensure_writable_dir(output.parent if str(output.parent) else Path("."))
    camera_given = camera is not None and camera != "auto"
    lit = load_lit_image(source, frame=frame, max_frames=max_frames, progress=progress,
                         single_file=single_file)
    size = (int(lit.image.shape[1]), int(lit.image.shape[0]))
    camera, auto_reason = resolve_camera(camera, source, single_file)
    intrinsics = load_intrinsics(camera, size=size)
    name = Path(source).name
    result = calibrate_image(lit.image, intrinsics, spacing, detection=detection, fit=fit,
                             origin=origin, what=name)
    calibration = result.calibration
    calibration.fit["source"] = lit.describe()
    calibration.fit["camera_profile"] = str(camera)
    calibration.fit["camera_profile_given"] = camera_given
    if auto_reason is not None:
        calibration.fit["camera_auto"] = auto_reason
    figure_path = None
    if figure is not None:
        from vass.calibrate.figure import plot_calibration

        figure_path = default_figure_path(output) if figure == "auto" else Path(figure)
        title = f"{name}: grid calibration ({intrinsics.name}, spacing {spacing:g} m)"
        plot_calibration(result, lit.image, figure_path, title=title)
    calibration.save(output)
    return CalibrateOutcome(result=result, lit=lit, output=output, figure=figure_path)
