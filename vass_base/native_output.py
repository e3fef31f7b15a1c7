"""Keep what C libraries print on stderr out of the command line's one-line messages.

libpng prints ``libpng error: Read Error`` on a truncated PNG before OpenCV returns None, and
FFmpeg and OpenCV have their own log lines.  Python cannot catch them: they are written to file
descriptor 2 directly.  :func:`native_stderr_captured` points descriptor 2 at a temporary file
for the length of a call and hands back what was written, so that the caller can turn a failure
into the usual ``vass: error: ...`` line (and show the library's words with ``--debug``).
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator


class CapturedText:
    """What a block wrote to descriptor 2 (``text``, filled in when the block ends)."""

    def __init__(self) -> None:
        self.text = ""


@contextlib.contextmanager
def native_stderr_captured() -> Iterator[CapturedText]:
    """Capture everything written to file descriptor 2 inside the block.

    Python's own ``sys.stderr`` is flushed first so nothing of ours is lost; when descriptor 2
    cannot be duplicated (an embedded interpreter), the block runs uncaptured.
    """
    captured = CapturedText()
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield captured
        return
    with tempfile.TemporaryFile(mode="w+b") as sink:
        try:
            os.dup2(sink.fileno(), 2)
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.text = sink.read().decode("utf-8", "replace")
