"""A GoPro recording's own telemetry (GPMF): camera, lens mode, per-frame exposure, ISO, read-out.

GoPro writes its telemetry as a data track (handler "GoPro MET") of GPMF payloads, about one per
second.  The payloads are parsed with telemetry-parser (the Gyroflow author's library, a Rust
wheel; ``telemetry_parser.Parser(path).telemetry()`` returns one dict per payload), and placed in
time with the MP4 sample table of that track, read with PyAV (each payload's presentation time
and duration): the n values of a per-frame stream (SHUT, ISO) in a payload that starts at t0 and
lasts d are at ``t0 + k d / n``.  A frame then takes the value of the last sample at or before
its own time (the camera writes the exposure of each frame as it is read out), within half a
sample period.

Keys read (GPMF four-character codes; telemetry-parser names the ones it knows):

- SHUT ("Exposure"): exposure time of each frame (s), HERO5 on;
- ISOG (sensor gain, ISO / 100, HERO5-6) or ISOE (ISO, HERO7 on);
- SROT: sensor read-out time (ms), HERO7 on;
- MINF: camera model; VFOV: lens mode (W, M, N, L, S, H); EISA/EISE: stabilisation;
- the firmware comes from the MP4's ``firmware`` tag.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import av
import numpy as np

from vass_base.errors import InputError

MET_HANDLER = "GoPro MET"
# GoPro's VFOV codes (GPMF documentation), as lens modes of the lens database.
FOV_MODES = {"W": "Wide", "M": "Medium", "N": "Narrow", "L": "Linear", "S": "SuperView",
             "H": "HyperView", "X": "Max SuperView"}
_TAG = {"SROT": "0x53524f54", "MINF": "0x4d494e46", "VFOV": "0x56464f56",
        "EISA": "0x45495341", "EISE": "0x45495345", "ISOG": "0x49534f47",
        "ISOE": "0x49534f45", "SHUT": "0x53485554"}


@dataclass(frozen=True)
class SampleSeries:
    """Values of one telemetry stream with their times on the video's clock.

    Attributes
    ----------
    times
        Sample times (s), ascending.
    values
        Sample values (the stream's unit: s for exposure, ISO for ISO).
    """

    times: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        # Half a sample period of slack: a frame stamped a rounding error before its sample.
        slack = 0.5 * float(np.median(np.diff(self.times))) if len(self.times) > 1 else 0.0
        object.__setattr__(self, "_slack", slack)

    def __len__(self) -> int:
        return len(self.values)

    def at(self, t: np.ndarray) -> np.ndarray:
        """The value in force at each time of ``t`` (s): the last sample at or before it, the
        first sample before the first one."""
        t = np.asarray(t, dtype=float)
        index = np.searchsorted(self.times, t + self._slack, side="right") - 1
        return self.values[np.clip(index, 0, len(self.values) - 1)]

    def range(self) -> tuple[float, float] | None:
        """(min, max) of the values, None when empty."""
        if not len(self.values):
            return None
        return float(np.min(self.values)), float(np.max(self.values))


@dataclass(frozen=True)
class Telemetry:
    """What a GoPro file's GPMF track says.

    Attributes
    ----------
    brand, model
        Camera maker and model (``GoPro``, ``HERO5 Black``), None if not recorded.
    firmware
        Camera firmware (``HD5.02.02.00.00``), None if not recorded.
    lens_mode
        Lens mode named as in the lens database (``Wide``, ``Linear``...), None if not recorded.
    fov_code
        The raw VFOV code.
    stabilised
        Electronic stabilisation on (True), off (False) or not recorded (None).
    exposure
        Per-frame exposure time (s) on the video's clock.
    iso
        ISO over time.
    readout_time
        Sensor read-out time (s) from SROT, None when the camera does not record it (HERO5-6).
    payloads
        Number of GPMF payloads read.
    """

    brand: str | None
    model: str | None
    firmware: str | None
    lens_mode: str | None
    fov_code: str | None
    stabilised: bool | None
    exposure: SampleSeries
    iso: SampleSeries
    readout_time: float | None
    payloads: int
    notes: list[str] = field(default_factory=list)


def has_gpmf(path: str | Path) -> bool:
    """True if the file holds a GoPro MET (GPMF) data track."""
    try:
        with av.open(str(path)) as container:
            return _met_stream(container) is not None
    except (av.error.FFmpegError, OSError):
        return False


def _met_stream(container: av.container.InputContainer) -> av.stream.Stream | None:
    for stream in container.streams:
        if stream.type == "data" and MET_HANDLER in (stream.metadata.get("handler_name") or ""):
            return stream
    return None


def _payload_spans(path: str, time_offset: float = 0.0) -> tuple[list[tuple[float, float]],
                                                                   str | None]:
    """(start, duration) in seconds of each GPMF payload, and the MP4's firmware tag."""
    with av.open(path) as container:
        stream = _met_stream(container)
        firmware = container.metadata.get("firmware")
        if stream is None:
            return [], firmware
        base = stream.time_base
        spans = [(float(p.pts * base) + time_offset, float(p.duration * base))
                 for p in container.demux(stream) if p.size and p.pts is not None]
    return spans, firmware


def _scalar(group: dict, tag: str) -> object:
    """A four-character tag's value anywhere in a payload (under its hex key)."""
    key = _TAG[tag]
    for entry in group.values():
        if isinstance(entry, dict) and key in entry:
            return entry[key]
    return None


def _stream_values(group: dict, name: str | None, tag: str) -> list[float]:
    """A per-frame stream's numbers in one payload: under telemetry-parser's ``name`` (its
    ``Data`` list) when it knows the stream, else under the tag's hex key."""
    entry = group.get(name) if name else None
    if isinstance(entry, dict) and isinstance(entry.get("Data"), list):
        data = entry["Data"]
    else:
        data = _scalar(group, tag)
        data = data if isinstance(data, list) else [] if data is None else [data]
    return [float(v) for v in data if isinstance(v, int | float)]


def _series(groups: list[dict], spans: list[tuple[float, float]], name: str | None, tag: str,
            scale: float = 1.0) -> SampleSeries:
    """A per-frame stream over the recording: payload k's n values spread over its span."""
    times: list[np.ndarray] = []
    values: list[np.ndarray] = []
    for group, (start, duration) in zip(groups, spans, strict=False):
        data = _stream_values(group, name, tag)
        if not data:
            continue
        n = len(data)
        times.append(start + duration * np.arange(n) / n)
        values.append(np.asarray(data, dtype=float) * scale)
    if not times:
        return SampleSeries(np.zeros(0), np.zeros(0))
    return SampleSeries(np.concatenate(times), np.concatenate(values))


def _readout(groups: list[dict]) -> float | None:
    for group in groups:
        value = _scalar(group, "SROT")
        if isinstance(value, list) and value:
            value = value[0]
        if isinstance(value, int | float) and value > 0:
            return float(value) / 1000.0  # SROT is in milliseconds
    return None


def _first_text(groups: list[dict], tag: str) -> str | None:
    for group in groups:
        value = _scalar(group, tag)
        if isinstance(value, str) and value.strip():
            return value.strip()
    return None


def read_telemetry(path: str | Path, time_offset: float = 0.0) -> Telemetry | None:
    """The GPMF telemetry of a GoPro file, None if the file has no GoPro MET track.

    Parameters
    ----------
    path
        The MP4.
    time_offset
        Added to every sample time (s): a chapter's start on the recording's clock.

    Raises
    ------
    InputError
        If the track is there but cannot be parsed.
    """
    path = str(path)
    try:
        spans, firmware = _payload_spans(path, time_offset)
    except av.error.FFmpegError as exc:
        raise InputError(f"cannot read {path!r} as an MP4 ({exc})") from None
    if not spans:
        return None
    import telemetry_parser

    try:
        parser = telemetry_parser.Parser(path)
        groups = [g for g in (parser.telemetry() or []) if isinstance(g, dict)]
        brand, model = parser.camera, parser.model
    except Exception as exc:  # the Rust parser raises plain exceptions
        raise InputError(f"the GoPro telemetry of {path!r} cannot be parsed ({exc}); the file "
                         "may be damaged") from None
    notes = []
    if len(groups) != len(spans):
        notes.append(f"{len(groups)} telemetry payloads parsed for {len(spans)} in the track")
    fov = _first_text(groups, "VFOV")
    eis = _first_text(groups, "EISA") or _first_text(groups, "EISE")
    iso = _series(groups, spans, None, "ISOE")
    if not len(iso):
        iso = _series(groups, spans, None, "ISOG", scale=100.0)
    return Telemetry(
        brand=brand or None, model=(model or _first_text(groups, "MINF")), firmware=firmware,
        lens_mode=FOV_MODES.get(fov or "", None), fov_code=fov,
        stabilised=None if eis is None else eis.upper() not in ("N", "NO", "OFF", "0"),
        exposure=_series(groups, spans, "Exposure", "SHUT"), iso=iso,
        readout_time=_readout(groups), payloads=len(groups), notes=notes)
