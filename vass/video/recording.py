"""What a recording is: container, streams, chapters, camera and its telemetry (``vass info``).

:func:`describe_recording` gathers it as a JSON-ready dict; :func:`recording_telemetry` joins the
telemetry of every chapter on the recording's clock; :func:`auto_camera` names the lens
database entry the telemetry points to (``--camera auto``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import av
import numpy as np

from vass.video.chapters import chapter_infos, chapter_offsets, check_chapters, find_chapters
from vass.video.source import VideoInfo
from vass.video.telemetry import SampleSeries, Telemetry, read_telemetry
from vass_base.errors import InputError


@dataclass(frozen=True)
class AutoCamera:
    """The lens database entry ``--camera auto`` takes for a recording.

    Attributes
    ----------
    entry
        The entry's name, None when the telemetry names no camera the database has.
    reason
        Why that entry (or why none).
    """

    entry: str | None
    reason: str


def recording_chapters(path: str | Path, single_file: bool = False) -> list[Path]:
    """The files of the recording ``path`` is part of (just ``path`` with ``single_file``)."""
    return [Path(path)] if single_file else find_chapters(path)


def _join(series: list[SampleSeries]) -> SampleSeries:
    kept = [s for s in series if len(s)]
    if not kept:
        return SampleSeries(np.zeros(0), np.zeros(0))
    return SampleSeries(np.concatenate([s.times for s in kept]),
                        np.concatenate([s.values for s in kept]))


def recording_telemetry(chapters: list[Path], infos: list[VideoInfo]) -> Telemetry | None:
    """The telemetry of all chapters, each chapter's samples shifted to its start."""
    offsets = chapter_offsets(infos) if len(infos) > 1 else [0.0]
    parts = [read_telemetry(p, time_offset=o) for p, o in zip(chapters, offsets, strict=True)]
    parts = [p for p in parts if p is not None]
    if not parts:
        return None
    first = parts[0]
    notes = [n for p in parts for n in p.notes]
    return Telemetry(brand=first.brand, model=first.model, firmware=first.firmware,
                     lens_mode=first.lens_mode, fov_code=first.fov_code,
                     stabilised=first.stabilised,
                     exposure=_join([p.exposure for p in parts]),
                     iso=_join([p.iso for p in parts]),
                     readout_time=next((p.readout_time for p in parts if p.readout_time), None),
                     payloads=sum(p.payloads for p in parts), notes=notes)


def auto_camera(telemetry: Telemetry | None, info: VideoInfo) -> AutoCamera:
    """The database entry for the camera, mode, size and rate a recording's telemetry gives."""
    from calib.lens_database import pick_entry

    if telemetry is None or not telemetry.model:
        return AutoCamera(None, "the file carries no GoPro telemetry naming its camera")
    entry, reason = pick_entry(telemetry.model, telemetry.lens_mode, (info.width, info.height),
                               info.fps, telemetry.stabilised)
    return AutoCamera(entry.name if entry else None, reason)


def _stream_row(stream: av.stream.Stream) -> dict[str, Any]:
    context = getattr(stream, "codec_context", None)
    row: dict[str, Any] = {
        "index": stream.index, "type": stream.type,
        "codec": getattr(context, "name", None) if context else None,
        "handler": (stream.metadata.get("handler_name") or "").strip() or None,
    }
    if stream.type == "audio" and context is not None:
        row["sample_rate_hz"] = int(context.sample_rate or 0) or None
        row["channels"] = int(getattr(context, "channels", 0) or 0) or None
    if stream.metadata.get("timecode"):
        row["timecode"] = stream.metadata["timecode"]
    return row


def _container_facts(path: Path) -> dict[str, Any]:
    with av.open(str(path)) as container:
        video = next((s for s in container.streams if s.type == "video"), None)
        profile = video.codec_context.profile if video is not None else None
        return {"format": container.format.name,
                "creation_time": container.metadata.get("creation_time"),
                "firmware": container.metadata.get("firmware"),
                "profile": profile,
                "streams": [_stream_row(s) for s in container.streams]}


def _range(series: SampleSeries) -> list[float] | None:
    r = series.range()
    return None if r is None else [r[0], r[1]]


def describe_recording(path: str | Path, single_file: bool = False) -> dict[str, Any]:
    """Everything ``vass info`` prints about a recording, as a JSON-ready dict.

    Parameters
    ----------
    path
        A video (any chapter of a chaptered GoPro recording).
    single_file
        Describe only that file, not the whole recording.

    Raises
    ------
    InputError
        Not a readable video, a chapter missing, or files that are not one recording's
        chapters (:func:`vass.video.chapters.check_chapters`).
    """
    chapters = recording_chapters(path, single_file)
    infos = chapter_infos(chapters)
    check_chapters(chapters, infos)
    first = infos[0]
    try:
        facts = _container_facts(chapters[0])
    except av.error.FFmpegError as exc:
        raise InputError(f"cannot read {str(chapters[0])!r} ({exc})") from None
    offsets = chapter_offsets(infos) if len(infos) > 1 else [0.0]
    durations = [i.duration for i in infos]
    counts = [i.frame_count for i in infos]
    telemetry_error = None
    try:
        telemetry = recording_telemetry(chapters, infos)
    except InputError as exc:
        telemetry, telemetry_error = None, str(exc)
    auto = auto_camera(telemetry, first)
    return {
        "file": str(path),
        "container": facts["format"],
        "creation_time": facts["creation_time"],
        "video": {
            "codec": first.codec, "profile": facts["profile"], "bit_depth": first.bit_depth,
            "pixel_format": first.pixel_format, "full_range": first.full_range,
            "width": first.width, "height": first.height,
            "fps": first.fps, "fps_fraction": str(first.average_rate)
            if first.average_rate else None,
            "bit_rate": first.bit_rate,
            "duration_s": float(sum(d for d in durations if d)) if all(durations) else None,
            "frames": int(sum(counts)) if all(counts) else None,
        },
        "chapters": [{"file": str(c), "start_s": o, "duration_s": i.duration,
                      "frames": i.frame_count}
                     for c, o, i in zip(chapters, offsets, infos, strict=True)],
        "streams": facts["streams"],
        "camera": None if telemetry is None else {
            "brand": telemetry.brand, "model": telemetry.model,
            "firmware": telemetry.firmware or facts["firmware"],
            "lens_mode": telemetry.lens_mode, "fov_code": telemetry.fov_code,
            "stabilised": telemetry.stabilised},
        "telemetry": None if telemetry is None else {
            "payloads": telemetry.payloads,
            "exposure_samples": len(telemetry.exposure),
            "exposure_s": _range(telemetry.exposure),
            "iso": _range(telemetry.iso),
            "readout_s": telemetry.readout_time,
            "readout_source": "SROT" if telemetry.readout_time else None,
            "notes": telemetry.notes},
        "firmware": facts["firmware"],
        "telemetry_error": telemetry_error,
        "auto_camera": {"entry": auto.entry, "reason": auto.reason},
    }
