"""What the track's own description (track.json) says against its use: an alignment of an
unreliable track is unreliable too.

``vass track`` writes ``reliable: false`` and ``reliability_notes`` in track.json when the
video was filmed with stabilisation on (``--allow-stabilised``) or its calibration is marked
unreliable (:mod:`vass.video.stabilisation`); :func:`with_track_reliability` carries those
notes into the alignment's ``reliable`` and ``reliability_notes``.
"""

from __future__ import annotations

import dataclasses
import json
import os

from vass.alignment.align_log import AlignmentResult


def track_notes(track_csv: str | os.PathLike[str]) -> list[str]:
    """The reliability notes of the track's track.json, each prefixed ``the track:``; empty
    when the track is reliable or has no readable description."""
    from vass.formats.track_csv import sidecar_path
    from vass.video.stabilisation import inherited_notes

    try:
        described = json.loads(sidecar_path(track_csv).read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return []
    return inherited_notes(described, "the track")


def with_track_reliability(result: AlignmentResult, track_csv: object) -> AlignmentResult:
    """``result`` marked unreliable with the track's notes (unchanged when the track is
    reliable, or given as a table rather than a file).

    Parameters
    ----------
    result
        An alignment.
    track_csv
        The track it was made from: a path (its track.json is read) or a DataFrame.
    """
    if not isinstance(track_csv, (str, os.PathLike)):
        return result
    notes = track_notes(track_csv)
    if not notes:
        return result
    merged = list(dict.fromkeys(list(result.reliability_notes) + notes))
    result.report["reliable"] = False
    result.report["reliability_notes"] = merged
    return dataclasses.replace(result, reliable=False, reliability_notes=tuple(merged))
