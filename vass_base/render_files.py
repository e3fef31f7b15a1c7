"""The files a render writes beside its video, and which video they belong to.

A render writes ``truth_px.csv``, ``camera.json``, ``grid.png``, ``render.json`` and, as asked,
``exposure.csv``, ``truth_pose.csv``, ``marker.json``, ``truth_lights.csv``,
``camera_motion.csv`` and ``grid_end.png`` beside its video.  ``render.json``
names the video (``video``, its ``video_bytes`` and, once cut, its ``chapters``), so every file
beside it can be traced to its video.

Names: a render into a folder that holds no render's files, or the files of a render of the
same video (a re-render), uses the plain names above, as before.  A render into a folder that
already holds another video's render (its ``render.json`` names another video), or a file of
one of those names that no ``render.json`` vouches for, names its files by its video:
``b.mp4`` writes ``b.truth_px.csv``, ``b.camera.json``, ``b.render.json``...  A render thus never
overwrites another render's files, and a re-render removes its own stale ``exposure.csv``.

The renderer writes these files and the tracker reads them, so the rules live in the base
package (standard library only), as the marker file's reader does.
"""

from __future__ import annotations

import json
from pathlib import Path

RECORD = "render.json"
#: The container comment that tags each chapter of a render with its recording (JSON follows):
#: vass checks that chapters read together are of one render, in order and complete.
RENDER_TAG = "vass render chapter "
SIDECARS = ("truth_px.csv", "truth_pose.csv", "camera.json", "grid.png", "exposure.csv",
            "marker.json", "truth_lights.csv", "camera_motion.csv", "grid_end.png", RECORD)


def record_videos(record: dict) -> set[str]:
    """The file names a ``render.json`` record vouches for: its video and its chapters."""
    names = {str(record.get("video") or "")} | {str(c) for c in record.get("chapters") or ()}
    return {n for n in names if n}


def read_record(path: Path) -> dict | None:
    """A ``render.json``'s content, None when absent; ``{}`` when it is not a render's."""
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return {}
    return record if isinstance(record, dict) and record.get("kind") == "vass-render" else {}


def stem_names(video: Path) -> dict[str, Path]:
    """The sidecar paths named by the video (``b.truth_px.csv`` for ``b.mp4``)."""
    return {name: video.with_name(f"{video.stem}.{name}") for name in SIDECARS}


def plain_names(video: Path) -> dict[str, Path]:
    """The sidecar paths under their plain names, beside the video."""
    return {name: video.with_name(name) for name in SIDECARS}


def sidecar_paths(video: str | Path, inputs: tuple[Path, ...] = ()) -> dict[str, Path]:
    """Where a render of ``video`` writes each sidecar (see the module's rule on names).

    Parameters
    ----------
    video
        The video being rendered.
    inputs
        The render's own input files (a scene's ``marker.json`` in the output folder): not
        another render's files.
    """
    video = Path(video)
    plain = plain_names(video)
    record = read_record(plain[RECORD])
    if record is not None:
        mine = video.name in record_videos(record)
    else:  # no render here yet: the plain names are free unless a file holds one
        own = {Path(p).resolve() for p in inputs}
        mine = not any(p.exists() and p.resolve() not in own for p in plain.values())
    return plain if mine else stem_names(video)
