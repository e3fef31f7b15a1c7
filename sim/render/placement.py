"""Where the camera hangs: the default overhead placement a lab gets by hand.

The default is a GoPro HERO5 Black (Linear, 2.7K) about 3 m above the floor, mounted by hand: a
degree and a half of tilt, and the image rotated by a few degrees against the grid, so the lines
are not parallel to the image edges (a perfectly aligned camera hides errors of a calibration that
assumes it).  It is framed on the paper's circles (radius 1 m, centres (0, 0) and (-0.2, -0.2),
start at (0.2, 0)), i.e. on the floor rectangle x in [-1.2, 1.0], y in [-1.2, 1.0], whose centre
(-0.1, -0.1) is put on the optical axis at the LED's height.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from calib.camera import Camera, Intrinsics
from calib.marker import LED_HEIGHT_M
from calib.pose import Pose
from calib.profiles import DEFAULT_CAMERA, builtin_camera
from vass_base.errors import InputError


@dataclass(frozen=True)
class CameraPlacement:
    """The camera's pose over the floor, as a person mounting it would describe it.

    Parameters
    ----------
    height
        Height of the optical centre above the floor (m).
    tilt
        Angle of the optical axis from the vertical (rad); 1.5 degrees by default, what a careful
        mount with a bubble level still leaves.
    tilt_azimuth
        Floor direction the optical axis leans towards (rad from +x).
    yaw
        Rotation of the image x axis from the floor x axis (rad); 4 degrees by default.
    aim
        Floor point (x, y) (m) that the optical axis passes through at ``aim_height``.
    aim_height
        Height (m) of the plane on which ``aim`` lies (the LED's, ~0.3 m).
    """

    height: float = 3.0
    tilt: float = float(np.radians(1.5))
    tilt_azimuth: float = float(np.radians(-120.0))
    yaw: float = float(np.radians(4.0))
    aim: tuple[float, float] = (-0.1, -0.1)
    aim_height: float = LED_HEIGHT_M

    def pose(self) -> Pose:
        """The :class:`calib.pose.Pose` of this placement."""
        # The optical axis leaves the foot of the camera towards the tilt azimuth; walk the foot
        # back so the axis meets the aim point at aim_height.
        reach = (self.height - self.aim_height) * np.tan(self.tilt)
        foot = (self.aim[0] - reach * np.cos(self.tilt_azimuth),
                self.aim[1] - reach * np.sin(self.tilt_azimuth))
        return Pose.looking_down(self.height, tilt=self.tilt, tilt_azimuth=self.tilt_azimuth,
                                 yaw=self.yaw, centre=foot)


def default_camera(intrinsics: Intrinsics | None = None,
                   placement: CameraPlacement | None = None) -> Camera:
    """The default synthetic camera: the built-in GoPro at the default :class:`CameraPlacement`.

    Parameters
    ----------
    intrinsics
        Lens and sensor; the built-in ``gopro-hero5-linear-2.7k`` if None.
    placement
        Pose over the floor; ``CameraPlacement()`` if None.
    """
    intrinsics = intrinsics if intrinsics is not None else builtin_camera(DEFAULT_CAMERA)
    placement = placement if placement is not None else CameraPlacement()
    return Camera(intrinsics, placement.pose())


def crop_camera(camera: Camera, u0: int, v0: int, width: int, height: int) -> Camera:
    """The window ``[u0, u0 + width) x [v0, v0 + height)`` of ``camera``'s image as a camera.

    Shifting the principal point by the window's corner gives every pixel of the window exactly
    the ray it has in the full image, so renders of a crop equal the crop of a full render (at a
    fraction of the cost).  The read-out time is scaled with the rows so row timing is kept.

    Parameters
    ----------
    camera
        The full camera.
    u0, v0
        Top-left corner of the window (px).
    width, height
        Size of the window (px).
    """
    intr = camera.intrinsics
    return Camera(replace(intr, width=width, height=height, cx=intr.cx - u0, cy=intr.cy - v0,
                          readout_time=intr.readout_time * height / intr.height),
                  camera.pose)


def scaled_intrinsics(intrinsics: Intrinsics, factor: int) -> Intrinsics:
    """The same lens on a sensor binned ``factor`` x ``factor`` (quick previews and tests).

    Pixel centres map as ``u' = (u + 1/2) / factor - 1/2``; the rows' timing is unchanged.

    Parameters
    ----------
    intrinsics
        The full sensor's intrinsics.
    factor
        Binning factor (a whole number >= 1).
    """
    if factor == 1:
        return intrinsics
    if factor < 1 or intrinsics.width % (2 * factor) or intrinsics.height % (2 * factor):
        raise InputError(f"cannot scale a {intrinsics.width}x{intrinsics.height} image by 1/"
                         f"{factor}: the scaled size must be whole and even")
    return replace(intrinsics, width=intrinsics.width // factor,
                   height=intrinsics.height // factor, fx=intrinsics.fx / factor,
                   fy=intrinsics.fy / factor, cx=(intrinsics.cx + 0.5) / factor - 0.5,
                   cy=(intrinsics.cy + 0.5) / factor - 0.5, skew=intrinsics.skew / factor,
                   name=f"{intrinsics.name}/{factor}")


def render_camera(camera: str | os.PathLike[str], *, height: float | None = None,
                  tilt: float | None = None, tilt_azimuth: float | None = None,
                  yaw: float | None = None, aim: tuple[float, float] | None = None,
                  scale: int = 1) -> Camera:
    """The camera a render films with: a lens, and a pose over the floor.

    Parameters
    ----------
    camera
        A built-in name, a lens database entry, a Gyroflow lens profile, or a ``calib.json`` /
        ``camera.json`` -- whose pose is used as it is unless a pose option below is given.
    height, tilt, tilt_azimuth, yaw, aim
        The placement (m, rad, rad, rad, (m, m)); None keeps :class:`CameraPlacement`'s default
        for that option (or the calibration file's whole pose when all are None).
    scale
        Render at 1/scale of the resolution (a binned sensor; see :func:`scaled_intrinsics`).

    Returns
    -------
    Camera
        Intrinsics and pose.
    """
    import json

    from calib.calibration import Calibration
    from calib.profiles import load_intrinsics

    intrinsics = load_intrinsics(camera)
    file_pose = None
    path = Path(camera)
    if path.suffix.lower() == ".json" and path.is_file():
        data = json.loads(path.read_text(encoding="utf-8"))
        if isinstance(data, dict) and "rotation" in data:
            calibrated = Calibration.load(path).camera
            intrinsics, file_pose = calibrated.intrinsics, calibrated.pose
    options = {"height": height, "tilt": tilt, "tilt_azimuth": tilt_azimuth, "yaw": yaw,
               "aim": None if aim is None else tuple(aim)}
    if file_pose is not None and all(v is None for v in options.values()):
        pose = file_pose
    else:
        pose = CameraPlacement(**{k: v for k, v in options.items() if v is not None}).pose()
    return Camera(scaled_intrinsics(intrinsics, scale), pose)
