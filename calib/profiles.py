"""The built-in camera profiles and the readers of camera files (a built-in name, a lens
database entry, a Gyroflow profile or a calib.json).

The built-in numbers are the public Gyroflow lens profiles of the GoPro HERO5 Black (facts copied
as numbers from the profiles named beside each camera, which are in the bundled database,
``calib/lens_profiles/gopro/``, CC0).  Their read-out and exposure are the GoPro timing defaults
of :mod:`calib.gyroflow`.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from calib.camera import Intrinsics
from calib.gyroflow import (
    GOPRO_EXPOSURE_TIME,
    GOPRO_READOUT_TIME,
    intrinsics_from_gyroflow,
    measured_readout,
)
from calib.lens import LensDistortion
from calib.lens_database import entries_that_fit, entry_intrinsics, get_entry
from calib.rescale import rescale_intrinsics, same_aspect
from vass_base.errors import InputError

DEFAULT_CAMERA = "gopro-hero5-linear-2.7k"

BUILTIN_CAMERAS: dict[str, Intrinsics] = {
    # GoPro_HERO5_Black_Linear_NO-EIS_16by9.json (2704x1520, 29.97 fps, marked official)
    "gopro-hero5-linear-2.7k": Intrinsics(
        width=2704, height=1520,
        fx=1465.5676000947922, fy=1462.9438244399578,
        cx=1353.5126420086444, cy=760.2455043037606,
        distortion=LensDistortion("fisheye", (0.33484852084921646, 0.1280400118580505,
                                              0.07834979711016248, 0.02241312089222648)),
        readout_time=GOPRO_READOUT_TIME, exposure_time=GOPRO_EXPOSURE_TIME,
        name="gopro-hero5-linear-2.7k"),
    # GoPro_HERO5_Black_Linear_NO-EIS_4by3.json (2704x2028, calibrated at 59.94 fps)
    "gopro-hero5-linear-2.7k-4by3": Intrinsics(
        width=2704, height=2028,
        fx=1462.4391215762732, fy=1457.8954004668713,
        cx=1352.2650603236052, cy=1019.0944704796217,
        distortion=LensDistortion("fisheye", (0.32473881815340344, 0.19070263209738472,
                                              -0.06812018253888102, 0.11431750768797799)),
        readout_time=GOPRO_READOUT_TIME * 2028 / 1520, exposure_time=GOPRO_EXPOSURE_TIME,
        name="gopro-hero5-linear-2.7k-4by3"),
    # GoPro_HERO5_Black_Wide_NO-EIS_16by9.json (3840x2160)
    "gopro-hero5-wide-4k": Intrinsics(
        width=3840, height=2160,
        fx=1755.1525825593744, fy=1755.1486268772608,
        cx=1926.4584812102041, cy=1091.852391522525,
        distortion=LensDistortion("fisheye", (0.042618654308968426, 0.03617019320982031,
                                              -0.03379912444944031, 0.012477433401766096)),
        readout_time=GOPRO_READOUT_TIME, exposure_time=GOPRO_EXPOSURE_TIME,
        name="gopro-hero5-wide-4k"),
}


def builtin_camera(name: str) -> Intrinsics:
    """The built-in camera ``name`` (see ``BUILTIN_CAMERAS``).

    Parameters
    ----------
    name
        A built-in camera's name, e.g. ``gopro-hero5-linear-2.7k``.
    """
    try:
        return BUILTIN_CAMERAS[name]
    except KeyError:
        raise InputError(f"unknown camera {name!r}; use one of {', '.join(BUILTIN_CAMERAS)} "
                         "or the path of a Gyroflow lens profile or calib.json") from None


# Model and mode of the built-in cameras (for the entries listed when a size does not fit).
_BUILTIN_LENS = {"gopro-hero5-linear-2.7k": ("HERO5 Black", "Linear"),
                 "gopro-hero5-linear-2.7k-4by3": ("HERO5 Black", "Linear"),
                 "gopro-hero5-wide-4k": ("HERO5 Black", "Wide")}


def load_intrinsics(spec: str | Path, size: tuple[int, int] | None = None) -> Intrinsics:
    """Intrinsics from a camera name, a Gyroflow lens profile or a ``calib.json``.

    Parameters
    ----------
    spec
        A built-in name (``gopro-hero5-linear-2.7k``), an entry of the bundled lens database
        (``vass cameras`` lists them), or the path of a Gyroflow profile or a ``calib.json``.
    size
        The image size (px) the camera is for; None keeps the profile's.  Another size of the
        same aspect scales the camera matrix (:mod:`calib.rescale`) and, for a database profile,
        takes the read-out time of the profile's setting at that size when it lists one.

    Raises
    ------
    InputError
        Unknown name, unreadable file, or a size of another aspect (the message lists the
        database entries that fit that size).
    """
    intrinsics, lens = _load_spec(spec)
    if size is None or (int(size[0]), int(size[1])) == intrinsics.size:
        return intrinsics
    size = (int(size[0]), int(size[1]))
    if not same_aspect(intrinsics.size, size):
        fits = entries_that_fit(size, *lens)
        listed = ", ".join(e.name for e in fits) or "none in the database"
        raise InputError(f"camera {intrinsics.name} is {intrinsics.width}x{intrinsics.height}, "
                         f"another aspect than the {size[0]}x{size[1]} image (a different crop "
                         f"of the sensor, not a scale); entries that fit: {listed}")
    scaled = rescale_intrinsics(intrinsics, *size)
    readout = _readout_at_size(spec, size, intrinsics)
    return replace(scaled, readout_time=readout if readout is not None else scaled.readout_time,
                   name=f"{intrinsics.name} scaled to {size[0]}x{size[1]}")


def _readout_at_size(spec: str | Path, size: tuple[int, int],
                     intrinsics: Intrinsics) -> float | None:
    """The database's measured read-out of the same profile at ``size``, nearest in rate."""
    entry = get_entry(str(spec))
    if entry is None:
        return None
    from calib.lens_database import load_database

    fps = 1.0 / intrinsics.exposure_time if intrinsics.exposure_time > 0 else None
    same = [e for e in load_database() if e.file == entry.file and e.size == size]
    if not same:
        return None
    best = min(same, key=lambda e: abs((e.fps or 0) - (fps or 0)))
    return measured_readout(best.readout_ms, best.fps)


def _load_spec(spec: str | Path) -> tuple[Intrinsics, tuple[str | None, str | None]]:
    """The camera ``spec`` names at its own size, with its (model, mode) when known."""
    spec_str = str(spec)
    if spec_str in BUILTIN_CAMERAS:
        return BUILTIN_CAMERAS[spec_str], _BUILTIN_LENS.get(spec_str, (None, None))
    entry = get_entry(spec_str)
    if entry is not None:
        return entry_intrinsics(entry, GOPRO_READOUT_TIME), (entry.model, entry.mode)
    path = Path(spec_str)
    if not path.exists():
        if path.suffix.lower() != ".json":
            raise InputError(f"unknown camera {spec_str!r}; use a built-in name "
                             f"({', '.join(BUILTIN_CAMERAS)}), an entry of the lens database "
                             "('vass cameras' lists them) or the path of a Gyroflow lens "
                             "profile or calib.json")
        raise InputError(f"camera file {spec_str!r} does not exist")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"camera file {spec_str!r} is not readable JSON ({exc}); "
                         "give a Gyroflow lens profile, a calib.json or a built-in camera name"
                         ) from None
    if not isinstance(data, dict):
        raise InputError(f"camera file {spec_str!r} does not hold a JSON object")
    if "calib_dimension" in data:
        return intrinsics_from_gyroflow(data, name=path.stem), (
            data.get("camera_model") or None, data.get("lens_model") or None)
    if "intrinsic_matrix" in data:
        try:
            return Intrinsics.from_dict({**data, "name": data.get("camera_model", path.stem)}), (
                None, None)
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise InputError(f"camera file {spec_str!r} is a malformed calibration ({exc})"
                             ) from None
    raise InputError(f"camera file {spec_str!r} is neither a Gyroflow lens profile nor a "
                     "calib.json")
