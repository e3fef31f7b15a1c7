"""The status line: once a second, frames per second, frames skipped and dropped, latency.

On a terminal the line is rewritten in place; otherwise (a log, a pipe) each is a plain line.
The same numbers go to ``vass/status`` and Foxglove's ``/vass/status``.
"""

from __future__ import annotations

import sys
from collections import deque
from typing import TextIO

import numpy as np

#: Seconds between two status lines.
STATUS_PERIOD_S = 1.0


class StatusLine:
    """Counts and the status line.

    Parameters
    ----------
    stream
        Where the lines go (stdout); None: nowhere (``--quiet``).
    """

    def __init__(self, stream: TextIO | None = sys.stdout) -> None:
        self.stream = stream
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self.frames_in = 0
        self._last: float | None = None
        self._window: deque[tuple[float, float]] = deque()  # (arrival, latency) of the second
        self._frames_at_last = 0

    def frame(self, arrival: float, latency: float | None) -> None:
        """Count one frame in, and its arrival-to-publication latency (s) if it was tracked."""
        self.frames_in += 1
        if latency is not None:
            self._window.append((arrival, latency))

    def due(self, now: float) -> bool:
        """Whether a status is due at ``now`` (host clock, s)."""
        if self._last is None:
            self._last = now
            return False
        return now - self._last >= STATUS_PERIOD_S

    def status(self, now: float, *, skipped: int, dropped: int, elapsed: float) -> dict:
        """The numbers of the last second (and the session's counts); resets the window."""
        span = max(now - (self._last or now), 1e-9)
        latencies = np.array([lat for _, lat in self._window]) * 1e3
        fps = (self.frames_in - self._frames_at_last) / span
        self._window.clear()
        self._last, self._frames_at_last = now, self.frames_in
        return {"time": now, "elapsed_s": elapsed, "frames_in": self.frames_in,
                "fps": fps, "skipped": skipped, "dropped": dropped,
                "latency_ms_median": float(np.median(latencies)) if len(latencies) else None,
                "latency_ms_max": float(latencies.max()) if len(latencies) else None}

    def show(self, status: dict) -> None:
        """Write the line."""
        if self.stream is None:
            return
        median, worst = status["latency_ms_median"], status["latency_ms_max"]
        latency = (f"latency {median:5.1f} ms (max {worst:5.1f})" if median is not None
                   else "latency    -")
        line = (f"live {status['elapsed_s']:6.1f} s  {status['fps']:5.2f} fps  "
                f"in {status['frames_in']}  skipped {status['skipped']}  "
                f"dropped {status['dropped']}  {latency}")
        if self.tty:
            self.stream.write("\r" + line + "\x1b[K")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """End the rewritten line (terminal)."""
        if self.stream is not None and self.tty:
            self.stream.write("\n")
            self.stream.flush()
