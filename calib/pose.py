"""The camera's pose over the floor.

Frames
------
- Floor frame: right-handed, z up, x along a grid line, origin on the floor (metres).
- Camera frame: OpenCV's, x right in the image, y down the image, z along the optical axis.

A :class:`Pose` holds ``rotation`` R and ``translation`` t with ``X_camera = R @ X_floor + t``
(the rotation and translation of the floor frame in the camera frame, as OpenCV's ``solvePnP``
returns them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vass_base.errors import InputError

# A camera looking straight down, image x along floor x: camera y = -floor y, camera z = -floor z.
_NADIR = np.diag([1.0, -1.0, -1.0])


def rotation_about_axis(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix for a right-handed rotation of ``angle`` (rad) about unit ``axis``."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    kx, ky, kz = axis
    skew = np.array([[0.0, -kz, ky], [kz, 0.0, -kx], [-ky, kx, 0.0]])
    return np.eye(3) + np.sin(angle) * skew + (1.0 - np.cos(angle)) * (skew @ skew)


@dataclass(frozen=True)
class Pose:
    """A camera's pose: the floor frame in the camera frame, ``X_camera = R X_floor + t`` (a
    robot's pose is :class:`vass.markers.pose.RobotPose`).

    Parameters
    ----------
    rotation
        R, (3, 3).
    translation
        t, (3,) m.
    """

    rotation: np.ndarray
    translation: np.ndarray

    def __post_init__(self) -> None:
        rotation = np.asarray(self.rotation, dtype=float).reshape(3, 3)
        translation = np.asarray(self.translation, dtype=float).reshape(3)
        if not (np.all(np.isfinite(rotation)) and np.all(np.isfinite(translation))):
            raise InputError("camera pose must be finite numbers")
        if (np.abs(rotation @ rotation.T - np.eye(3)).max() > 1e-6
                or abs(np.linalg.det(rotation) - 1.0) > 1e-6):
            raise InputError("camera rotation is not a rotation matrix (orthonormal, det +1)")
        object.__setattr__(self, "rotation", rotation)
        object.__setattr__(self, "translation", translation)

    @classmethod
    def looking_down(cls, height: float, tilt: float = 0.0, tilt_azimuth: float = 0.0,
                     yaw: float = 0.0, centre: tuple[float, float] = (0.0, 0.0)) -> Pose:
        """A camera at ``height`` above the floor point ``centre``, looking (nearly) straight down.

        Parameters
        ----------
        height
            Height of the optical centre above the floor (m), > 0.
        tilt
            Angle of the optical axis from the vertical (rad).
        tilt_azimuth
            Direction, in the floor frame, towards which the optical axis leans (rad from +x).
        yaw
            Rotation of the image about the vertical (rad): 0 puts image x along floor x.
        centre
            Floor position (x, y) of the optical centre's foot (m).
        """
        if not height > 0:
            raise InputError(f"camera height must be positive, got {height}")
        yaw_rotation = rotation_about_axis(np.array([0.0, 0.0, 1.0]), yaw)
        # Leaning the optical axis towards azimuth a means rotating about the horizontal axis
        # perpendicular to a: (sin a, -cos a, 0) turns -z towards (cos a, sin a, 0).
        lean_axis = np.array([np.sin(tilt_azimuth), -np.cos(tilt_azimuth), 0.0])
        tilt_rotation = rotation_about_axis(lean_axis, tilt) if tilt else np.eye(3)
        camera_to_floor = tilt_rotation @ yaw_rotation @ _NADIR.T
        rotation = camera_to_floor.T
        position = np.array([centre[0], centre[1], height], dtype=float)
        return cls(rotation=rotation, translation=-rotation @ position)

    @property
    def position(self) -> np.ndarray:
        """The optical centre in the floor frame (m)."""
        return -self.rotation.T @ self.translation

    @property
    def height(self) -> float:
        """Height of the optical centre above the floor (m)."""
        return float(self.position[2])

    @property
    def tilt(self) -> float:
        """Angle between the optical axis and the downward vertical (rad)."""
        axis_in_floor = self.rotation.T @ np.array([0.0, 0.0, 1.0])
        return float(np.arccos(np.clip(-axis_in_floor[2], -1.0, 1.0)))

    @property
    def yaw(self) -> float:
        """Angle of the image x axis, projected on the floor, from floor x (rad)."""
        image_x_in_floor = self.rotation.T @ np.array([1.0, 0.0, 0.0])
        return float(np.arctan2(image_x_in_floor[1], image_x_in_floor[0]))

    def floor_to_camera(self, xyz: np.ndarray) -> np.ndarray:
        """Floor-frame points (N, 3) in the camera frame (N, 3)."""
        return np.asarray(xyz, dtype=float).reshape(-1, 3) @ self.rotation.T + self.translation
