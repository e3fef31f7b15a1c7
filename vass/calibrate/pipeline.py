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
                   progress: bool = False) -> CalibrateOutcome:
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
        Starting camera: a built-in name, a Gyroflow lens profile or a calib.json; None for
        the default profile (recorded in ``calib.json`` as assumed, not given).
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
    """
    output = Path(output)
    if output.exists() and output.is_dir():
        raise InputError(f"output {str(output)!r} is a folder; give the calib.json file to write")
    ensure_writable_dir(output.parent if str(output.parent) else Path("."))
    camera_given = camera is not None
    camera = DEFAULT_CAMERA if camera is None else camera
    intrinsics = load_intrinsics(camera)
    lit = load_lit_image(source, frame=frame, max_frames=max_frames, progress=progress)
    name = Path(source).name
    result = calibrate_image(lit.image, intrinsics, spacing, detection=detection, fit=fit,
                             origin=origin, what=name)
    calibration = result.calibration
    calibration.fit["source"] = lit.describe()
    calibration.fit["camera_profile"] = str(camera)
    calibration.fit["camera_profile_given"] = camera_given
    figure_path = None
    if figure is not None:
        from vass.calibrate.figure import plot_calibration

        figure_path = default_figure_path(output) if figure == "auto" else Path(figure)
        title = f"{name}: grid calibration ({intrinsics.name}, spacing {spacing:g} m)"
        plot_calibration(result, lit.image, figure_path, title=title)
    calibration.save(output)
    return CalibrateOutcome(result=result, lit=lit, output=output, figure=figure_path)
