"""Where a detection's capture time comes from: read-out and each frame's own exposure.

A detection at row v of frame k was captured, mid-exposure, at

    t = frame_time_k + readout * v / height + exposure_k / 2

(the convention of :mod:`calib.camera`).  The two camera numbers are taken, in order of
preference, from:

- read-out: the file's telemetry (SROT, HERO7 on), else the lens profile's measured
  ``frame_readout_time`` (the database entry of ``--camera auto`` or of the calibration's
  ``camera_profile``, when it is not a one-frame placeholder), else ``calib.json``'s;
- exposure: a per-frame table given by the user (``frame, exposure_s``), else the telemetry's
  per-frame SHUT, else the renderer's exposure table of this video (``b.exposure.csv`` beside
  ``b.mp4``, or ``exposure.csv`` when the folder's ``render.json`` is this video's:
  :mod:`vass.video.sidecars`), else ``calib.json``'s single value.

:func:`resolve_timing` decides, and :class:`FrameTiming` records which source each number came
from (written to the track's sidecar JSON).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from calib.calibration import Calibration
from vass_base.errors import InputError

EXPOSURE_FILE = "exposure.csv"


@dataclass(frozen=True)
class FrameTiming:
    """Read-out time and per-frame exposure, with their sources.

    Attributes
    ----------
    readout_time
        Rolling-shutter read-out, first row to the row after the last (s).
    readout_source
        Where it came from (``telemetry SROT``, ``lens profile NAME``, ``calib.json``).
    exposure_source
        Where the exposures came from (``telemetry SHUT``, ``FILE``, ``calib.json``).
    exposure_of
        ``(frame_indices, frame_times) -> exposures`` (s).
    height
        Image height (px), for the row delay.
    constant_exposure
        The one exposure of every frame (s) when it is constant, None when it varies (the
        exposures then come from ``exposure_of``).
    """

    readout_time: float
    readout_source: str
    exposure_source: str
    exposure_of: Callable[[np.ndarray, np.ndarray], np.ndarray]
    height: int
    constant_exposure: float | None = None

    def exposure(self, index: int, time: float) -> float:
        """Exposure of one frame (s)."""
        if self.constant_exposure is not None:
            return self.constant_exposure
        return float(self.exposure_of(np.array([index]), np.array([time]))[0])

    def capture_delay(self, index: int, time: float, v: float) -> float:
        """Frame ``index``'s delay to mid-exposure of row ``v`` (s); scalar, for the
        per-frame loop (plain floats: a few microseconds)."""
        row = min(max(float(v), 0.0), float(self.height))
        return self.readout_time * row / self.height + 0.5 * self.exposure(index, time)

    def row_delay(self, v: np.ndarray | float) -> np.ndarray:
        """Rolling-shutter delay of row ``v`` from the frame's timestamp (s)."""
        rows = np.clip(np.asarray(v, dtype=float), 0.0, self.height)
        return self.readout_time * rows / self.height

    def capture_times(self, frame_times: np.ndarray, v: np.ndarray) -> tuple[np.ndarray,
                                                                             np.ndarray]:
        """(capture times, exposures) of detections at rows ``v``; NaN rows at mid-frame."""
        frame_times = np.asarray(frame_times, dtype=float)
        exposures = self.exposure_of(np.arange(len(frame_times)), frame_times)
        rows = np.asarray(v, dtype=float)
        rows = np.where(np.isfinite(rows), rows, self.height / 2.0)
        return frame_times + self.row_delay(rows) + 0.5 * exposures, exposures

    def describe(self) -> dict:
        """The sources, for the track's sidecar JSON."""
        return {"readout_s": self.readout_time, "readout_source": self.readout_source,
                "exposure_source": self.exposure_source,
                "formula": "t = frame_time + readout_s * v / height + exposure_s / 2"}


def read_exposure_table(path: str | Path, frame_period: float | None = None) -> pd.DataFrame:
    """A per-frame exposure table: columns ``frame`` and ``exposure_s`` (s).

    Parameters
    ----------
    path
        The CSV.
    frame_period
        The video's frame period (s); an exposure longer than it is refused (a shutter cannot
        stay open longer than a frame).

    Raises
    ------
    InputError
        Unreadable, columns missing, exposures not positive, or longer than a frame.
    """
    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"exposure table {str(path)!r} cannot be read ({exc})") from None
    if not {"frame", "exposure_s"} <= set(table.columns):
        raise InputError(f"exposure table {str(path)!r} needs the columns frame and exposure_s "
                         f"(it has {', '.join(map(str, table.columns))})")
    exposure = table["exposure_s"].to_numpy(dtype=float)
    if not np.all(np.isfinite(exposure) & (exposure > 0)):
        raise InputError(f"exposure table {str(path)!r} holds exposures that are not positive "
                         "numbers of seconds")
    # A relative 1e-6 above the period: the renderer writes period-long exposures with 12
    # significant digits.
    if frame_period is not None and exposure.max() > frame_period * (1 + 1e-6):
        worst = int(np.argmax(exposure))
        raise InputError(f"exposure table {str(path)!r} gives frame "
                         f"{int(table['frame'].iloc[worst])} an exposure of "
                         f"{exposure[worst] * 1e3:.3f} ms, longer than a frame "
                         f"({frame_period * 1e3:.3f} ms): exposures are in seconds, at most "
                         "one frame period")
    return table


def _sidecar_table(video: str | Path, frames: int | None,
                   frame_period: float | None) -> tuple[Path, pd.DataFrame] | None:
    """The renderer's exposure table of this video (:func:`vass.video.sidecars.find_sidecar`),
    None without one or when its frames are not the video's (warned)."""
    import warnings

    from vass.video.sidecars import ForeignSidecarWarning, find_sidecar

    path = find_sidecar(video, EXPOSURE_FILE)
    if path is None:
        return None
    table = read_exposure_table(path, frame_period=frame_period)
    rows = len(table)
    if frames is not None and rows != frames:
        warnings.warn(f"{str(path)!r} has {rows} frames' exposures and the video {frames} "
                      "frames: it is another video's and is not used", ForeignSidecarWarning,
                      stacklevel=3)
        return None
    return path, table


def _table_lookup(table: pd.DataFrame, name: str) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    frames = table["frame"].to_numpy(dtype=np.int64)
    values = table["exposure_s"].to_numpy(dtype=float)
    lookup = np.full(int(frames.max()) + 1 if len(frames) else 0, np.nan)
    lookup[frames] = values

    def exposure_of(index: np.ndarray, _times: np.ndarray) -> np.ndarray:
        index = np.asarray(index, dtype=np.int64)
        out = np.full(len(index), np.nan)
        inside = index < len(lookup)
        out[inside] = lookup[index[inside]]
        if np.isnan(out).any():
            raise InputError(f"exposure table {name} has no row for frame "
                             f"{int(index[np.isnan(out)][0])}; give one row per frame")
        return out

    return exposure_of


def _profile_readout(spec: str | None, size: tuple[int, int]) -> tuple[float, str] | None:
    """A database entry's measured read-out (s), None for placeholders, other cameras, or an
    entry of another size (whose read-out is another sensor mode's; ``calib.json`` then holds
    the one :func:`calib.profiles.load_intrinsics` took for the calibration's size)."""
    if not spec:
        return None
    from calib.gyroflow import measured_readout
    from calib.lens_database import get_entry

    entry = get_entry(str(spec))
    if entry is None or entry.size != tuple(size):
        return None
    value = measured_readout(entry.readout_ms, entry.fps)
    return None if value is None else (value, f"lens profile {entry.name}")


def resolve_timing(calibration: Calibration, video: str | Path, telemetry=None,
                   exposure_file: str | Path | None = None,
                   profile: str | None = None, frames: int | None = None,
                   frame_period: float | None = None) -> FrameTiming:
    """The read-out and exposures a track uses, by the preferences of the module docs.

    Parameters
    ----------
    calibration
        The calibration (its read-out and exposure are the last resort).
    video
        The video (a renderer's ``exposure.csv`` beside it is used).
    telemetry
        The recording's :class:`vass.video.telemetry.Telemetry`, or None.
    exposure_file
        A per-frame exposure table the user gave.
    profile
        The lens database entry the camera is known to be (``--camera auto``'s); default: the
        calibration's ``camera_profile``.
    frames
        The recording's frame count, when known: a renderer's exposure table beside the video
        with another count is not this video's and is not used (with a warning).
    frame_period
        The video's frame period (s), when known: a table with a longer exposure is refused.
    """
    intr = calibration.intrinsics
    if telemetry is not None and telemetry.readout_time:
        readout, readout_source = float(telemetry.readout_time), "telemetry SROT"
        if profile:
            import warnings

            from vass_base.errors import VassWarning

            warnings.warn(f"--camera {profile} is not used: the telemetry's SROT gives the "
                          f"read-out ({readout * 1e3:.3f} ms)", VassWarning, stacklevel=2)
    else:
        spec = profile or (calibration.fit or {}).get("camera_profile")
        found = _profile_readout(spec, intr.size)
        readout, readout_source = found if found else (intr.readout_time, "calib.json")
    if exposure_file is not None:
        table = read_exposure_table(exposure_file, frame_period=frame_period)
        exposure_of, source = _table_lookup(table, str(exposure_file)), \
            str(exposure_file)
    elif telemetry is not None and len(telemetry.exposure):
        series = telemetry.exposure
        exposure_of, source = (lambda _i, t: series.at(t)), "telemetry SHUT"
    elif (beside := _sidecar_table(video, frames, frame_period)) is not None:
        path, table = beside
        exposure_of, source = _table_lookup(table, str(path)), str(path)
    else:
        value = intr.exposure_time
        exposure_of, source = (lambda i, _t: np.full(len(i), value)), "calib.json"
        return FrameTiming(readout_time=readout, readout_source=readout_source,
                           exposure_source=source, exposure_of=exposure_of,
                           height=intr.height, constant_exposure=float(value))
    return FrameTiming(readout_time=readout, readout_source=readout_source,
                       exposure_source=source, exposure_of=exposure_of, height=intr.height)
