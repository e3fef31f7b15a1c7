"""``calib.json``: a camera fitted to (or, for synthetic footage, known over) the floor grid.

Schema (version 1; all lengths in metres, angles in radians, times in seconds)::

    schema_version             1
    kind                       "vass-calibration"
    camera_model               name of the profile the fit started from
    image_size                 [width, height] (px)
    intrinsic_matrix           3x3 K (px)
    distortion                 {"model": "fisheye" | "radtan" | "none", "coefficients": [...]}
    rolling_shutter_readout_s  first row to the row after the last
    exposure_s                 exposure of each row
    rotation                   3x3 R of the floor frame in the camera frame (X_cam = R X + t)
    rotation_vector_rad        the same rotation as a Rodrigues vector
    translation_m              t, the floor origin in the camera frame
    camera_height_m            height of the optical centre above the floor (derived, informative)
    grid_spacing_m             spacing of the floor grid the fit used (null for a true camera)
    fit                        statistics of the fit (null for a true camera): rms_px, max_px,
                               rms_mm, max_mm, n_points, n_rejected, refined, warnings, ...

The floor frame is right-handed with z up, x along a grid line, origin at a lattice point.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from calib.camera import Camera, Intrinsics
from calib.pose import Pose
from vass_base.atomic import write_json_atomic
from vass_base.errors import InputError
from vass_base.json_input import is_number, parse_json

SCHEMA_VERSION = 1
KIND = "vass-calibration"

#: Widest image side a calibration may have (px): 16K video is 15360 px wide.
MAX_IMAGE_SIDE_PX = 65536
#: Focal length bounds as a multiple of the longer image side: a 220-degree fisheye has
#: f = 0.26 side (equidistant), a 1-degree telephoto 57 side; outside [0.05, 200] the number
#: is a unit mistake or a diverged fit.
FOCAL_RANGE_SIDES = (0.05, 200.0)
#: Largest angle between the optical axis and the ray through the image's centre (degrees): 0
#: for a whole sensor's image, up to ~50 for a small window cut from a corner of a wide lens's
#: (sim.render.crop_camera); at 90 the image would look sideways.
MAX_OFF_AXIS_DEG = 85.0
#: Largest magnitude of a distortion coefficient: fits of real lenses (GoPro fisheye, OpenCV's
#: rational model) stay within tens; beyond this the polynomial is a diverged fit (and 1e308
#: overflows it).
MAX_DISTORTION_COEFFICIENT = 1000.0
#: Longest read-out and exposure (s): both fit in one frame period, and a dark-room video runs
#: at 1 fps or more.
MAX_TIMING_S = 1.0
#: Farthest the camera may be from the floor frame's origin, along any axis (m): a lab's
#: overhead camera is metres away; beyond 100 m a length was typed in mm.
MAX_CAMERA_DISTANCE_M = 100.0
#: Widest floor grid spacing (m).
MAX_GRID_SPACING_M = 10.0


@dataclass(frozen=True)
class Calibration:
    """A camera over the floor, with how it was obtained.

    Parameters
    ----------
    camera
        Intrinsics, distortion, timing and pose.
    grid_spacing
        Spacing of the floor grid used for the fit (m); None for a camera known by construction.
    fit
        Fit statistics (see module docs); None for a camera known by construction.
    extra
        Further JSON-serialisable fields kept on load and written on save.
    """

    camera: Camera
    grid_spacing: float | None = None
    fit: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    # -- the contract's mapping --------------------------------------------------------------
    def to_floor(self, uv: np.ndarray, height: float | np.ndarray = 0.0) -> np.ndarray:
        """Floor-frame (x, y) in metres, shape (N, 2), of distorted pixels ``uv`` (N, 2).

        Parameters
        ----------
        uv
            (N, 2) distorted pixel coordinates (px).
        height
            Height (m) of the plane the points lie on, e.g. the LED's above the floor (scalar or
            one per point); the pixel's ray is intersected with that plane, so parallax is
            accounted for.
        """
        return self.camera.to_plane(uv, height)[:, :2]

    def to_pixel(self, xyz: np.ndarray) -> np.ndarray:
        """Distorted pixels (N, 2) of floor-frame points.

        Parameters
        ----------
        xyz
            (N, 3) floor-frame points (m), or (N, 2) points on the floor.
        """
        xyz = np.asarray(xyz, dtype=float)
        xyz = xyz.reshape(-1, xyz.shape[-1]) if xyz.ndim else xyz.reshape(1, -1)
        if xyz.shape[1] == 2:
            xyz = np.concatenate([xyz, np.zeros((len(xyz), 1))], axis=1)
        if xyz.shape[1] != 3:
            raise InputError(f"to_pixel takes (N, 2) or (N, 3) points, got shape {xyz.shape}")
        return self.camera.project(xyz)

    # -- conveniences ----------------------------------------------------------------------
    @property
    def intrinsics(self) -> Intrinsics:
        return self.camera.intrinsics

    @property
    def image_size(self) -> tuple[int, int]:
        return self.camera.intrinsics.size

    # -- files -----------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        intr = self.camera.intrinsics
        pose = self.camera.pose
        rvec, _ = cv2.Rodrigues(pose.rotation)
        data = {
            "schema_version": SCHEMA_VERSION,
            "kind": KIND,
            "camera_model": intr.name,
            "image_size": [intr.width, intr.height],
            "intrinsic_matrix": intr.matrix.tolist(),
            "distortion": intr.distortion.to_dict(),
            "rolling_shutter_readout_s": intr.readout_time,
            "exposure_s": intr.exposure_time,
            "rotation": pose.rotation.tolist(),
            "rotation_vector_rad": rvec.ravel().tolist(),
            "translation_m": pose.translation.tolist(),
            "camera_height_m": pose.height,
            "grid_spacing_m": self.grid_spacing,
            "fit": self.fit,
        }
        for key, value in self.extra.items():
            data.setdefault(key, value)
        return data

    def save(self, path: str | Path) -> Path:
        """Write ``calib.json`` atomically."""
        return write_json_atomic(self.to_dict(), path)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "calibration") -> Calibration:
        if not isinstance(data, dict) or data.get("kind", KIND) != KIND:
            raise InputError(f"{source} is not a vass calibration file (no kind {KIND!r})")
        version = data.get("schema_version")
        if version != SCHEMA_VERSION or isinstance(version, bool):
            raise InputError(f"{source} has schema version {version!r}; this vass reads version "
                             f"{SCHEMA_VERSION}: calibrate again with this version")
        check_calibration_numbers(data, source)
        try:
            intrinsics = Intrinsics.from_dict({**data, "name": data.get("camera_model", "custom")})
            pose = Pose(np.asarray(data["rotation"], dtype=float),
                        np.asarray(data["translation_m"], dtype=float))
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            if isinstance(exc, InputError):
                raise InputError(f"{source}: {exc}") from None
            raise InputError(f"{source} is a malformed calibration (bad or missing {exc}); "
                             "run vass calibrate again") from None
        known = {"schema_version", "kind", "camera_model", "image_size", "intrinsic_matrix",
                 "distortion", "rolling_shutter_readout_s", "exposure_s", "rotation",
                 "rotation_vector_rad", "translation_m", "camera_height_m", "grid_spacing_m",
                 "fit"}
        spacing = data.get("grid_spacing_m")
        _check_pose(pose, source)
        return cls(camera=Camera(intrinsics, pose),
                   grid_spacing=None if spacing is None else float(spacing),
                   fit=data.get("fit"),
                   extra={k: v for k, v in data.items() if k not in known})

    @classmethod
    def load(cls, path: str | Path) -> Calibration:
        """Read a ``calib.json`` (or a renderer's ``camera.json``, the same schema).

        Parameters
        ----------
        path
            The file.
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputError(f"calibration file {str(path)!r} does not exist; "
                             "make one with vass calibrate") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot read calibration file {str(path)!r}: {exc}") from None
        source = f"calibration file {str(path)!r}"
        return cls.from_dict(parse_json(text, source), source=source)


def _numbers(value: Any, shape: tuple[int, ...], what: str, source: str) -> np.ndarray:
    """``value`` as a float array of ``shape``, every entry a finite JSON number (not
    ``true``, not text); else :class:`InputError`."""
    def flat(item: Any, depth: int) -> list[Any]:
        if depth == len(shape):
            return [item]
        if not isinstance(item, (list, tuple, np.ndarray)) or len(item) != shape[depth]:
            raise InputError(f"{source}: {what} must be "
                             + " x ".join(str(n) for n in shape) + " numbers")
        return [x for sub in item for x in flat(sub, depth + 1)]

    items = flat(value, 0)
    if not all(is_number(x) for x in items):
        raise InputError(f"{source}: {what} must hold numbers (not true/false or text)")
    array = np.asarray(items, dtype=float).reshape(shape)
    if not np.all(np.isfinite(array)):
        raise InputError(f"{source}: {what} must be finite numbers")
    return array


def _optional_number(data: dict[str, Any], key: str, source: str, low: float, high: float,
                     unit: str) -> None:
    value = data.get(key)
    if value is None:
        return
    if not is_number(value) or not low <= float(value) <= high:
        raise InputError(f"{source}: {key} = {json.dumps(value)[:30]} is not a number from "
                         f"{low:g} to {high:g} {unit}")


def check_calibration_numbers(data: dict[str, Any], source: str) -> None:
    """Refuse a ``calib.json`` number that no camera has: not a JSON number (``true``, text),
    not finite, or outside the physical bounds of this module's constants (focal length,
    principal point inside the image, distortion, read-out and exposure, grid spacing; the
    pose is checked by :func:`_check_pose`).

    Parameters
    ----------
    data
        The parsed file.
    source
        The file, for messages.

    Raises
    ------
    InputError
        Naming the field and the range it must be in.
    """
    size = data.get("image_size")
    if isinstance(size, (list, tuple)):
        _numbers(size, (2,), "image_size", source)
    if "intrinsic_matrix" not in data:
        return  # reported as missing when the intrinsics are read
    k = _numbers(data["intrinsic_matrix"], (3, 3), "intrinsic_matrix", source)
    if k[1, 0] != 0.0 or k[2, 0] != 0.0 or k[2, 1] != 0.0 or k[2, 2] != 1.0:
        raise InputError(f"{source}: intrinsic_matrix must be [[fx, s, cx], [0, fy, cy], "
                         "[0, 0, 1]]")
    from calib.camera import image_size_of

    try:
        width, height = image_size_of(size)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    if max(width, height) > MAX_IMAGE_SIDE_PX:
        raise InputError(f"{source}: image_size {width}x{height} is larger than any video "
                         f"(at most {MAX_IMAGE_SIDE_PX} px a side)")
    side = max(width, height)
    low, high = (f * side for f in FOCAL_RANGE_SIDES)
    for name, value in (("fx", k[0, 0]), ("fy", k[1, 1])):
        if not low <= value <= high:
            raise InputError(f"{source}: focal length {name} = {value:g} px is not a lens's for "
                             f"{width}x{height} images ({low:.0f} to {high:.0f} px); "
                             "calibrate again")
    off_axis = math.degrees(math.atan(math.hypot((k[0, 2] - width / 2) / k[0, 0],
                                                 (k[1, 2] - height / 2) / k[1, 1])))
    if off_axis > MAX_OFF_AXIS_DEG:
        raise InputError(f"{source}: principal point ({k[0, 2]:g}, {k[1, 2]:g}) px puts the "
                         f"{width}x{height} image {off_axis:.1f} degrees off the optical axis "
                         f"(at most {MAX_OFF_AXIS_DEG:g}); calibrate again")
    if abs(k[0, 1]) > 0.1 * k[0, 0]:
        raise InputError(f"{source}: skew {k[0, 1]:g} px is not a real sensor's (0 for any "
                         "modern one)")
    distortion = data.get("distortion")
    if isinstance(distortion, dict) and distortion.get("coefficients") is not None:
        coefficients = distortion["coefficients"]
        if not isinstance(coefficients, list):
            raise InputError(f"{source}: distortion coefficients must be a list of numbers")
        values = _numbers(coefficients, (len(coefficients),), "distortion coefficients", source)
        if values.size and np.abs(values).max() > MAX_DISTORTION_COEFFICIENT:
            raise InputError(f"{source}: a distortion coefficient of {np.abs(values).max():g} "
                             f"is beyond any lens (at most {MAX_DISTORTION_COEFFICIENT:g}); "
                             "calibrate again")
    for key in ("rolling_shutter_readout_s", "exposure_s"):
        _optional_number(data, key, source, 0.0, MAX_TIMING_S, "s")
    _optional_number(data, "grid_spacing_m", source, 1e-3, MAX_GRID_SPACING_M, "m")
    for key, shape in (("rotation", (3, 3)), ("translation_m", (3,)),
                       ("rotation_vector_rad", (3,))):
        if data.get(key) is not None:
            _numbers(data[key], shape, key, source)


def _check_pose(pose: Pose, source: str) -> None:
    """The camera above the floor and within :data:`MAX_CAMERA_DISTANCE_M` of its origin."""
    position = pose.position
    if np.abs(position).max() > MAX_CAMERA_DISTANCE_M:
        raise InputError(f"{source}: the camera is at ({position[0]:.3g}, {position[1]:.3g}, "
                         f"{position[2]:.3g}) m, more than {MAX_CAMERA_DISTANCE_M:g} m from the "
                         "floor's origin (translation_m in mm?); calibrate again")
    if not pose.height > 0.0:
        raise InputError(f"{source}: the camera is {pose.height:.3g} m above the floor; it "
                         "must look down from above it (z up): calibrate again")
