"""The renderer's files beside a video, taken only when they are that video's.

Several renders can share a folder (:mod:`vass_base.render_files`): the first one's files have the
plain names (``exposure.csv``, ``grid.png``...), each later one's are named by its video
(``b.exposure.csv``).  For a video ``b.mp4`` a sidecar ``NAME`` is, in order:

- ``b.NAME`` beside it (named by its video);
- ``NAME`` beside it, when the folder's ``render.json`` names ``b.mp4`` (as its video or one of
  its chapters) and the size it records is the file's; when it names another video, or the
  size differs, the file is not used and a warning says why;
- ``NAME`` beside it when there is no ``render.json`` at all (a folder of an older vass, or
  files the user put there): the caller checks what it can (an exposure table's frame count).
"""

from __future__ import annotations

import warnings
from pathlib import Path

from vass_base.errors import VassWarning
from vass_base.render_files import RECORD, read_record, record_videos, stem_names


class ForeignSidecarWarning(VassWarning):
    """A file beside a video belongs to another video and was not used."""


def _recorded_size(record: dict, name: str) -> int | None:
    if record.get("video") == name:
        return record.get("video_bytes")
    chapters = list(record.get("chapters") or [])
    sizes = list(record.get("chapter_bytes") or [])
    if name in chapters and len(sizes) == len(chapters):
        return sizes[chapters.index(name)]
    return None


def find_sidecar(video: str | Path, name: str) -> Path | None:
    """The sidecar ``name`` of ``video`` by the rule of the module, None if it has none.

    Warns (:class:`ForeignSidecarWarning`) when a file of that name lies beside the video but
    belongs to another.
    """
    video = Path(video)
    own = stem_names(video).get(name, video.with_name(f"{video.stem}.{name}"))
    if own.is_file():
        return own
    plain = video.with_name(name)
    if not plain.is_file():
        return None
    record = read_record(video.with_name(RECORD))
    if record is None:
        return plain
    if video.name not in record_videos(record):
        owner = record.get("video") or "another video"
        warnings.warn(f"{str(plain)!r} belongs to {owner} (its {RECORD} says so), not to "
                      f"{video.name}: not used", ForeignSidecarWarning, stacklevel=2)
        return None
    size = _recorded_size(record, video.name)
    if size is not None and video.is_file() and size != video.stat().st_size:
        warnings.warn(f"{str(plain)!r} was written for a {video.name} of {size} bytes, this one "
                      f"has {video.stat().st_size}: the video was replaced since, so the file "
                      "is not used", ForeignSidecarWarning, stacklevel=2)
        return None
    return plain
