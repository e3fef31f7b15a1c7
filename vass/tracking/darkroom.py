"""Is this a dark-room recording?  Checked before anything that would fail less clearly.

A frame is "lit" when its dark level (the upper envelope of its background) is above
``DetectionConfig.max_dark_level`` of the luma range (:func:`vass.detection.frame_levels`).  A
recording whose first :data:`DARK_CHECK_FRAMES` frames (one second at 30 fps) are all lit is not
what ``vass track`` reads, and saying so is more useful than a size or calibration mismatch.
"""

from __future__ import annotations

from pathlib import Path

from vass.detection import DetectionConfig, frame_levels
from vass.video import VideoSource
from vass_base.errors import InputError

DARK_CHECK_FRAMES = 30


def not_dark_message(path: str | Path, frames: int, every: bool = False) -> str:
    """The one-line error for a recording that is not filmed in the dark."""
    which = f"none of the {frames} frames of the video" if every else \
        f"none of the first {frames} frames of the video"
    return (f"{str(path)!r} is not a dark-room recording: {which} is dark (a lit scene, or "
            "the lights on); vass track needs the run filmed in the dark with the LED the only "
            "bright thing (film the lit floor grid separately for vass calibrate)")


def lit_fraction(path: str | Path, config: DetectionConfig, frames: int = DARK_CHECK_FRAMES,
                 stream: int | None = None) -> tuple[int, int]:
    """(lit frames, frames looked at) among the first ``frames`` of a video."""
    lit = seen = 0
    with VideoSource(path, stream=stream, threads=False) as source:
        info = source.info
        for frame in source.frames():
            levels = frame_levels(frame.luma, config, info.luma_max, info.full_range)
            lit += int(levels.lit)
            seen += 1
            if seen >= frames:
                break
    return lit, seen


def check_dark_room(path: str | Path, config: DetectionConfig, stream: int | None = None) -> None:
    """Raise :class:`InputError` if the first frames of ``path`` are all lit."""
    lit, seen = lit_fraction(path, config, stream=stream)
    if seen and lit == seen:
        raise InputError(not_dark_message(path, seen))
