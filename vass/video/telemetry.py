"""A GoPro recording's own telemetry (GPMF): camera, lens mode, per-frame exposure, ISO, read-out.

GoPro writes its telemetry as a data track (handler "GoPro MET") of GPMF payloads, about one per
second.  Each sample of that track is read with PyAV together with its presentation time and
duration, and its bytes are decoded on their own (:mod:`vass.video.gpmf`): the n values of a
per-frame stream (SHUT, ISO, SROT) in a payload that starts at t0 and lasts d are at
``t0 + k d / n``.  Values are thus paired with the time of the very sample that carried them,
never by counting payloads: HERO7-and-later and MAX files carry a header of global settings that
telemetry-parser returns as an extra first group with no per-frame values, and pairing by
position put every payload one payload late.  A frame takes the value of the last sample at or
before its own time (the camera writes the exposure of each frame as it is read out), within
half a sample period.

The camera's settings (model, lens mode, stabilisation), which GoPro also writes in the MP4
header, come from telemetry-parser (``telemetry_parser.Parser(path)``, the Gyroflow author's
Rust wheel), else from the payloads.

Keys read (GPMF four-character codes):

- SHUT ("Exposure"): exposure time of each frame (s), HERO5 on;
- ISOG (sensor gain, ISO / 100, HERO5-6) or ISOE (ISO, HERO7 on);
- SROT: sensor read-out time (ms), HERO7 on;
- MINF (else the payloads' DVNM; HERO5 writes "Camera" there): camera model;
- VFOV: lens mode (W, M, N, L, S, H); EISA/EISE: stabilisation;
- the firmware comes from the MP4's ``firmware`` tag.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import av
import numpy as np

from vass.video.gpmf import GpmfError, Payload, decode_payload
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
    notes
        What could not be read (payloads that are not GPMF), as sentences.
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


#: ``av.open`` options for reading a file's streams and tags only: FFmpeg's stream probe then
#: decodes no frame (an MP4's probe otherwise decodes its first few frames, ~0.2 s at 2.7K, once
#: for every open before tracking starts).
STREAMS_ONLY = {"skip_frame": "all"}


def has_gpmf(path: str | Path) -> bool:
    """True if the file holds a GoPro MET (GPMF) data track."""
    try:
        with av.open(str(path), options=STREAMS_ONLY) as container:
            return _met_stream(container) is not None
    except (av.error.FFmpegError, OSError):
        return False


def _met_stream(container: av.container.InputContainer) -> av.stream.Stream | None:
    for stream in container.streams:
        if stream.type == "data" and MET_HANDLER in (stream.metadata.get("handler_name") or ""):
            return stream
    return None


@dataclass(frozen=True)
class _Packet:
    """One MET sample: its span on the video's clock and what its GPMF says."""

    start: float
    duration: float
    payload: Payload | None


def _met_packets(path: str, time_offset: float = 0.0) -> tuple[list[_Packet], str | None, int]:
    """Each MET sample of the file decoded on its own, with its presentation time and duration
    (s), the MP4's firmware tag, and how many samples are not GPMF."""
    packets, broken = [], 0
    with av.open(path, options=STREAMS_ONLY) as container:
        stream = _met_stream(container)
        firmware = container.metadata.get("firmware")
        if stream is None:
            return [], firmware, 0
        base = stream.time_base
        for p in container.demux(stream):
            if not p.size or p.pts is None:
                continue
            try:
                payload = decode_payload(bytes(p))
            except GpmfError:
                payload, broken = None, broken + 1
            packets.append(_Packet(float(p.pts * base) + time_offset,
                                   float((p.duration or 0) * base), payload))
    return packets, firmware, broken


def _series(packets: list[_Packet], tag: str, scale: float = 1.0) -> SampleSeries:
    """A per-frame stream over the recording: the n values of ``tag`` in the sample that
    starts at t0 and lasts d are at ``t0 + k d / n``.  Each sample's values come from its own
    bytes, so a sample without the stream (a header, another device) shifts nothing."""
    times: list[np.ndarray] = []
    values: list[np.ndarray] = []
    for k, packet in enumerate(packets):
        data = packet.payload.numbers.get(tag) if packet.payload else None
        if not data:
            continue
        n = len(data)
        duration = packet.duration
        if duration <= 0 and k + 1 < len(packets):  # no duration in the sample table
            duration = max(packets[k + 1].start - packet.start, 0.0)
        at = packet.start + duration * np.arange(n) / n
        value = np.asarray(data, dtype=float) * scale
        kept = np.isfinite(value)  # a damaged value is left out, its neighbours keep their time
        times.append(at[kept])
        values.append(value[kept])
    if not times:
        return SampleSeries(np.zeros(0), np.zeros(0))
    return SampleSeries(np.concatenate(times), np.concatenate(values))


def _readout(packets: list[_Packet]) -> float | None:
    """The median SROT (s) over the recording, None without one (SROT is in ms)."""
    values = [v for p in packets if p.payload for v in p.payload.numbers.get("SROT", [])
              if np.isfinite(v) and v > 0]
    return float(np.median(values)) / 1000.0 if values else None


def _scalar(group: dict, tag: str) -> object:
    """A four-character tag's value anywhere in a telemetry-parser group (its hex key)."""
    key = _TAG[tag]
    for entry in group.values():
        if isinstance(entry, dict) and key in entry:
            return entry[key]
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
        packets, firmware, broken = _met_packets(path, time_offset)
    except av.error.FFmpegError as exc:
        raise InputError(f"cannot read {path!r} as an MP4 ({exc})") from None
    if not packets:
        return None
    import telemetry_parser

    try:
        with _quiet_stderr():
            parser = telemetry_parser.Parser(path)
            groups = [g for g in (parser.telemetry() or []) if isinstance(g, dict)]
        brand, model = parser.camera, parser.model
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as exc:  # noqa: BLE001 - a Rust panic is a BaseException
        raise InputError(f"the GoPro telemetry of {path!r} cannot be parsed "
                         f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__}); "
                         "the file may be damaged") from None
    notes = []
    if broken:
        notes.append(f"{broken} of {len(packets)} telemetry payloads are not GPMF and were "
                     "skipped")
    texts = [p.payload.texts for p in packets if p.payload]
    fov = _first_text(groups, "VFOV") or _payload_text(texts, "VFOV")
    eis = (_first_text(groups, "EISA") or _first_text(groups, "EISE")
           or _payload_text(texts, "EISA") or _payload_text(texts, "EISE"))
    iso = _series(packets, "ISOE")
    if not len(iso):
        iso = _series(packets, "ISOG", scale=100.0)  # ISOG is the gain, ISO / 100
    device = _payload_text(texts, "DVNM")
    brand, model = camera_name(brand, model or _first_text(groups, "MINF")
                               or _payload_text(texts, "MINF")
                               or (device if device and device != "Camera" else None))
    return Telemetry(
        brand=brand, model=model, firmware=firmware,
        lens_mode=FOV_MODES.get(fov or "", None), fov_code=fov,
        stabilised=None if eis is None else eis.upper() not in ("N", "NO", "OFF", "0"),
        exposure=_series(packets, "SHUT"), iso=iso,
        readout_time=_readout(packets), payloads=len(packets), notes=notes)


@contextlib.contextmanager
def _quiet_stderr():
    """Standard error (file descriptor 2) sent to nowhere: a Rust panic in telemetry-parser
    prints its backtrace there, and every line vass prints on stderr starts ``vass:``."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _payload_text(texts: list[dict[str, str]], key: str) -> str | None:
    return next((t[key] for t in texts if t.get(key)), None)


def camera_name(brand: str | None, model: str | None) -> tuple[str | None, str | None]:
    """(brand, model) with the brand not repeated in the model: telemetry-parser names a MAX
    ``GoPro`` / ``GoPro Max``, which would print as "GoPro GoPro Max"."""
    brand = (brand or "").strip() or None
    model = (model or "").strip() or None
    if brand and model and model.lower().startswith(brand.lower() + " "):
        model = model[len(brand) + 1:].strip() or model
    return brand, model
