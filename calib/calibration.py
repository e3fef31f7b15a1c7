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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from calib.camera import Camera, Intrinsics
from calib.pose import Pose
from vass_base.atomic import write_json_atomic
from vass_base.errors import InputError

SCHEMA_VERSION = 1
KIND = "vass-calibration"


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
        if version != SCHEMA_VERSION:
            raise InputError(f"{source} has schema version {version!r}; this vass reads version "
                             f"{SCHEMA_VERSION}: calibrate again with this version")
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
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"calibration file {str(path)!r} is not valid JSON "
                             f"(line {exc.lineno}: {exc.msg})") from None
        return cls.from_dict(data, source=f"calibration file {str(path)!r}")
