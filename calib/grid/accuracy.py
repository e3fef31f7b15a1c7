"""Accuracy of a calibration against a known camera (synthetic footage, or a surveyed set-up).

The metric error of ``to_floor`` is measured on floor points after removing only the choice
of the floor frame: one rotation about z and one translation in the floor plane, fitted by
least squares on the floor (z = 0) and then applied unchanged to the plane above it, since a
calibration has one floor frame for all heights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.calibration import Calibration
from calib.camera import Camera
from calib.marker import LED_HEIGHT_M
from calib.planar import rotation_matrices, weighted_rigid_fit


def rigid_alignment_2d(source: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R (2x2, det +1) and translation t minimising ``|R source + t - target|^2``
    (the one rigid fit, :func:`calib.planar.weighted_rigid_fit`, with equal weights)."""
    fit = weighted_rigid_fit(source, target)
    return rotation_matrices(fit.angle), fit.translation


@dataclass(frozen=True)
class Accuracy:
    """Metric errors of a calibration (m), after removing the floor frame's origin and yaw.

    Attributes
    ----------
    floor_rms, floor_max
        Error of ``to_floor(uv, 0)`` on the floor points.
    plane_rms, plane_max
        Error of ``to_floor(uv, plane_height)`` on the same points raised to that height.
    plane_height
        Height of the raised plane (m).
    n_points
        Points inside the image.
    yaw
        Rotation removed (rad).
    """

    floor_rms: float
    floor_max: float
    plane_rms: float
    plane_max: float
    plane_height: float
    n_points: int
    yaw: float


def accuracy_against_camera(calibration: Calibration, true_camera: Camera, floor_xy: np.ndarray,
                            plane_height: float = LED_HEIGHT_M) -> Accuracy:
    """Errors of ``calibration`` on floor points seen through the true camera.

    Parameters
    ----------
    calibration
        The calibration under test.
    true_camera
        The camera that made the image, in the true floor frame.
    floor_xy : (N, 2) array
        True floor points (m), e.g. the grid's lattice points; those outside the image are
        dropped.
    plane_height
        Height of the second plane (m), the LED's.
    """
    floor_xy = np.asarray(floor_xy, dtype=float).reshape(-1, 2)
    width, height = true_camera.intrinsics.size
    on_floor = np.column_stack([floor_xy, np.zeros(len(floor_xy))])
    raised = np.column_stack([floor_xy, np.full(len(floor_xy), plane_height)])
    uv0 = true_camera.project(on_floor)
    uvh = true_camera.project(raised)
    inside = np.ones(len(floor_xy), dtype=bool)
    for uv in (uv0, uvh):
        inside &= (np.all(np.isfinite(uv), axis=1) & (uv[:, 0] >= 0) & (uv[:, 1] >= 0)
                   & (uv[:, 0] <= width - 1) & (uv[:, 1] <= height - 1))
    xy, uv0, uvh = floor_xy[inside], uv0[inside], uvh[inside]
    measured0 = calibration.to_floor(uv0, 0.0)
    rotation, translation = rigid_alignment_2d(measured0, xy)
    err0 = np.linalg.norm(measured0 @ rotation.T + translation - xy, axis=1)
    measuredh = calibration.to_floor(uvh, plane_height)
    errh = np.linalg.norm(measuredh @ rotation.T + translation - xy, axis=1)
    return Accuracy(floor_rms=float(np.sqrt(np.mean(err0 ** 2))), floor_max=float(err0.max()),
                    plane_rms=float(np.sqrt(np.mean(errh ** 2))), plane_max=float(errh.max()),
                    plane_height=float(plane_height), n_points=int(inside.sum()),
                    yaw=float(np.arctan2(rotation[1, 0], rotation[0, 0])))
