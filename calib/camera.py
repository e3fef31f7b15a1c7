"""The camera model: intrinsics, lens distortion, rolling-shutter timing and pose over the floor.

``Camera.project`` maps floor-frame points to distorted pixels; ``Camera.unproject`` maps pixels
to rays; ``Camera.to_plane`` intersects those rays with the horizontal plane at any height (the
LED's, not only the floor's: a floor homography alone is ~11 % wrong in scale at 0.3 m from 3 m).

Pixel convention: OpenCV's, the centre of the top-left pixel is (0, 0), u to the right, v down.

Timing convention (shared by the renderer and the tracker): a frame's timestamp is the moment its
first row (v = 0) starts exposing; row v starts ``readout_time * v / height`` later and exposes for
``exposure_time``.  The capture time of a point seen at row v, mid-exposure, is therefore
``frame_time + rolling_shutter_delay(v) + exposure_time / 2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from calib.lens import LensDistortion
from calib.pose import Pose
from vass_base.errors import InputError


@dataclass(frozen=True)
class Intrinsics:
    """What the camera is, independent of where it stands.

    Parameters
    ----------
    width, height
        Image size (px).
    fx, fy, cx, cy
        Focal lengths and principal point (px).
    distortion
        Lens distortion model and coefficients.
    readout_time
        Rolling-shutter read-out time, first row to the row after the last (s); 0 for a global
        shutter.
    exposure_time
        Exposure of each row (s).
    name
        A label (e.g. the built-in profile's name).
    skew
        Skew term of the intrinsic matrix (px); 0 for any modern sensor.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: LensDistortion = field(default_factory=LensDistortion)
    readout_time: float = 0.0
    exposure_time: float = 0.0
    name: str = "custom"
    skew: float = 0.0

    def __post_init__(self) -> None:
        if not (int(self.width) > 0 and int(self.height) > 0):
            raise InputError(f"image size must be positive, got {self.width}x{self.height}")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        if not (self.fx > 0 and self.fy > 0):
            raise InputError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")
        if not (np.isfinite(self.cx) and np.isfinite(self.cy)):
            raise InputError("principal point must be finite")
        if not (self.readout_time >= 0 and self.exposure_time >= 0):
            raise InputError("rolling-shutter read-out and exposure times must be >= 0 s")

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 intrinsic matrix K (px)."""
        return np.array([[self.fx, self.skew, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return (self.width, self.height)

    def rays_to_pixels(self, rays: np.ndarray) -> np.ndarray:
        """Distorted pixel coordinates (N, 2) of camera-frame ray directions (N, 3)."""
        xd = self.distortion.distort(rays)
        u = self.fx * xd[:, 0] + self.skew * xd[:, 1] + self.cx
        v = self.fy * xd[:, 1] + self.cy
        return np.stack([u, v], axis=1)

    def pixels_to_rays(self, uv: np.ndarray) -> np.ndarray:
        """Camera-frame ray directions (N, 3), with z = 1, of distorted pixels (N, 2)."""
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        yd = (uv[:, 1] - self.cy) / self.fy
        xd = (uv[:, 0] - self.cx - self.skew * yd) / self.fx
        xy = self.distortion.undistort(np.stack([xd, yd], axis=1))
        return np.concatenate([xy, np.ones((len(xy), 1))], axis=1)

    def rolling_shutter_delay(self, v: np.ndarray | float) -> np.ndarray:
        """Time from the frame's timestamp to the start of row ``v``'s exposure (s)."""
        rows = np.clip(np.asarray(v, dtype=float), 0.0, self.height)
        return self.readout_time * rows / self.height

    def capture_delay(self, v: np.ndarray | float) -> np.ndarray:
        """Time from the frame's timestamp to mid-exposure of row ``v`` (s)."""
        return self.rolling_shutter_delay(v) + 0.5 * self.exposure_time

    def check_image_size(self, width: int, height: int, what: str = "the image") -> None:
        """Raise :class:`InputError` unless ``(width, height)`` is this camera's image size."""
        if (int(width), int(height)) != (self.width, self.height):
            raise InputError(f"{what} is {width}x{height} but the camera ({self.name}) is "
                             f"{self.width}x{self.height}; use a camera profile or calibration "
                             "made for this resolution")

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "image_size": [self.width, self.height],
            "intrinsic_matrix": self.matrix.tolist(),
            "distortion": self.distortion.to_dict(),
            "rolling_shutter_readout_s": self.readout_time,
            "exposure_s": self.exposure_time,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Intrinsics:
        k = np.asarray(data["intrinsic_matrix"], dtype=float)
        distortion = data.get("distortion", {"model": "none", "coefficients": []})
        width, height = image_size_of(data["image_size"])
        return cls(width=width, height=height,
                   fx=float(k[0, 0]), fy=float(k[1, 1]), cx=float(k[0, 2]), cy=float(k[1, 2]),
                   skew=float(k[0, 1]),
                   distortion=LensDistortion(distortion["model"],
                                             tuple(distortion.get("coefficients", ()))),
                   readout_time=float(data.get("rolling_shutter_readout_s", 0.0)),
                   exposure_time=float(data.get("exposure_s", 0.0)),
                   name=str(data.get("name", "custom")))



def image_size_of(value: object) -> tuple[int, int]:
    """``[width, height]`` of a calibration file as two positive integers (px).

    A ``"2704x1520"`` string, which other tools write, is read as such; anything else that is
    not two whole positive numbers is refused (a string is not indexed character by character).
    """
    if isinstance(value, str):
        parts = value.lower().replace("×", "x").split("x")
    elif isinstance(value, (list, tuple)):
        parts = list(value)
    else:
        parts = []
    try:
        numbers = [float(p) for p in parts]
    except (TypeError, ValueError):
        numbers = []
    if len(numbers) != 2 or not all(n > 0 and float(n).is_integer() for n in numbers):
        raise InputError(f"image_size {value!r} is not [width, height] in whole pixels")
    return int(numbers[0]), int(numbers[1])

@dataclass(frozen=True)
class Camera:
    """A camera of known intrinsics at a known pose over the floor.

    Parameters
    ----------
    intrinsics
        Focal lengths, principal point, distortion and read-out (px, s).
    pose
        The floor frame in the camera frame (:class:`~calib.pose.Pose`).
    """

    intrinsics: Intrinsics
    pose: Pose

    def project(self, xyz: np.ndarray) -> np.ndarray:
        """Distorted pixels (N, 2) of floor-frame points (N, 3) in metres; NaN behind the camera."""
        return self.intrinsics.rays_to_pixels(self.pose.floor_to_camera(xyz))

    def unproject(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rays through distorted pixels, in the floor frame.

        Returns
        -------
        origin : (3,) array
            The optical centre (m).
        directions : (N, 3) array
            Unit ray directions.
        """
        rays = self.intrinsics.pixels_to_rays(uv)
        directions = rays @ self.pose.rotation  # R^T applied to each row
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        return self.pose.position, directions

    def to_plane(self, uv: np.ndarray, height: float | np.ndarray = 0.0) -> np.ndarray:
        """Floor-frame points (N, 3) where the rays through pixels ``uv`` meet the plane z = height.

        Parameters
        ----------
        uv : (N, 2) array
            Distorted pixel coordinates.
        height : float or (N,) array
            Height of the plane above the floor (m), e.g. the LED's.

        Returns
        -------
        (N, 3) array
            NaN where a ray does not reach the plane in front of the camera.
        """
        origin, directions = self.unproject(uv)
        height = np.broadcast_to(np.asarray(height, dtype=float), (len(directions),))
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = (height - origin[2]) / directions[:, 2]
        scale = np.where(scale > 0, scale, np.nan)
        return origin + directions * scale[:, None]

