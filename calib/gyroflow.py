"""Gyroflow lens profiles (JSON, as Gyroflow exports them) read into :class:`Intrinsics`, and the
timing a GoPro profile leaves unsaid.

The built-in cameras (:mod:`calib.profiles`) and the bundled lens database
(:mod:`calib.lens_database`) both read profiles through :func:`intrinsics_from_gyroflow`; this
module imports neither.  Two timing values are ours:

- **Rolling-shutter read-out, 15 ms** (``GOPRO_READOUT_TIME``).  The HERO5 Black profiles'
  ``frame_readout_time`` of 33.37 ms equals one frame period at 29.97 fps, a placeholder rather
  than a measurement (a sensor cannot read for the whole period and still leave time for the
  blanking interval).  No measured figure for the HERO5 Black's 2.7K 16:9 mode is published; the
  4:3 60 fps profile's 8.34 ms is also half a period (nominal).  15 ms lies in the 10-20 ms range
  reported for 30p action-camera modes, and the tracker reads the value from ``calib.json``, so a
  measured one replaces it without code changes.
- **Exposure, one frame period (1001/30000 s)** (``GOPRO_EXPOSURE_TIME``).  In a dark room the
  GoPro's auto exposure opens the shutter to its maximum, a 360-degree shutter angle (GoPro Labs'
  documentation of the maximum-shutter-angle control describes this low-light behaviour).
"""

from __future__ import annotations

from calib.camera import Intrinsics
from calib.lens import LensDistortion
from vass_base.errors import InputError

GOPRO_READOUT_TIME = 0.015
GOPRO_EXPOSURE_TIME = 1001 / 30000


def measured_readout(readout_ms: float | None, fps: float | None) -> float | None:
    """A profile's ``frame_readout_time`` in seconds, or None when it is a placeholder.

    The database often writes one frame period, or half of one, instead of a measurement (a
    sensor cannot read for the whole period and leave time for blanking); within 2 % of either
    the value is taken as a placeholder, as is anything not strictly inside one period.
    """
    if readout_ms is None or not fps or fps <= 0:
        return None
    ratio = float(readout_ms) * fps / 1000.0
    if abs(ratio - 1) < 0.02 or abs(ratio - 0.5) < 0.02 or not 0 < ratio < 1:
        return None
    return float(readout_ms) / 1000.0


def intrinsics_from_gyroflow(data: dict, name: str = "gyroflow") -> Intrinsics:
    """Intrinsics from a parsed Gyroflow lens-profile JSON.

    Takes the OpenCV fisheye parameters when ``use_opencv_fisheye`` is set (or only they are
    filled), else the OpenCV standard (radtan) ones.  A ``frame_readout_time`` within 2 % of a
    whole or half frame period is a placeholder in these profiles and is replaced by the
    default read-out (see module docs).
    """
    try:
        size = (int(data["calib_dimension"]["w"]), int(data["calib_dimension"]["h"]))
        fisheye = data.get("fisheye_params") or {}
        standard = data.get("calib_params") or {}
        use_fisheye = bool(data.get("use_opencv_fisheye", bool(fisheye.get("camera_matrix"))))
        params = fisheye if use_fisheye else standard
        k = params["camera_matrix"]
        coeffs = tuple(float(c) for c in params["distortion_coeffs"])
        model = "fisheye" if use_fisheye else "radtan"
        if not use_fisheye and len(coeffs) not in (4, 5, 8):
            coeffs = (coeffs + (0.0,) * 5)[:5]
        fps = float(data.get("fps") or 0.0)
        readout_ms = data.get("frame_readout_time")
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InputError(f"lens profile {name!r} is not a Gyroflow profile with OpenCV parameters "
                         f"(missing or malformed {exc}); export it again from Gyroflow") from None
    measured = measured_readout(readout_ms, fps)
    readout = measured if measured is not None else GOPRO_READOUT_TIME
    exposure = 1.0 / fps if fps > 0 else GOPRO_EXPOSURE_TIME
    return Intrinsics(width=size[0], height=size[1], fx=float(k[0][0]), fy=float(k[1][1]),
                      cx=float(k[0][2]), cy=float(k[1][2]),
                      distortion=LensDistortion(model, coeffs), readout_time=readout,
                      exposure_time=exposure, name=str(data.get("identifier") or name))
