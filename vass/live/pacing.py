"""Staying live when processing is slower than the stream: skip, never queue up.

Two rules, both counted (``track.json`` and ``vass/status``) and neither touching the recording,
which keeps every packet:

- a decoded frame is *tracked* unless a newer packet is already waiting and the frame arrived
  more than ``max_lag_s`` ago (then it is *skipped*: its row is ``missing``): the lag never
  exceeds ``max_lag_s`` plus one frame's processing, and a moment's stall (another process
  taking the core, the first frames' full-frame searches) is caught up, not paid in frames;
- except at the start: the packets that arrived while the session was set up (and FFmpeg's probe
  of the stream) are caught up, not skipped, until the queue is first empty or for at most
  ``startup_s``;
- when even decoding falls behind (a packet older than ``resync_s`` when its turn comes), it is
  not decoded (*dropped*), nor are the packets after it up to a key frame that is itself no
  older than ``resync_s``: decoding resumes at the live edge, and a decoder slower than the
  stream decodes the first frames of each group of pictures, as many as it can.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class LagPolicy:
    """The skipping rules (see module docs).

    Parameters
    ----------
    period
        The stream's frame period (s).
    max_lag_s
        Age (s) beyond which a frame with a newer one waiting is skipped; default three frame
        periods (0.1 s at 29.97 fps).
    resync_s
        Backlog (s) beyond which packets are dropped up to the next key frame.
    startup_s
        Longest catch-up of the start-up backlog (s): the packets since the stream's last key
        frame before the session was ready (:meth:`vass.live.receiver.LiveReceiver.begin`):
        a group of pictures (0.5 s for the renderer's, about 1 s for a camera's), or all of the
        start-up (2-3 s on a loaded 2-core machine) for a stream whose key frames are rarer.

    Attributes
    ----------
    tracked, skipped, dropped
        Frames tracked, frames skipped for a newer one, packets dropped to a key frame.
    """

    period: float
    max_lag_s: float | None = None
    resync_s: float = 0.5
    startup_s: float = 5.0
    tracked: int = 0
    skipped: int = 0
    dropped: int = 0
    _resyncing: bool = False
    _started: float | None = None  # host time of the first frame
    _caught_up: bool = False

    def __post_init__(self) -> None:
        if self.max_lag_s is None:
            self.max_lag_s = 3.0 * self.period

    def track_frame(self, now: float, arrival: float, waiting: int) -> bool:
        """Whether to track a decoded frame that arrived at ``arrival`` (host clock, s) when
        ``waiting`` packets are queued behind it at ``now``."""
        if waiting == 0:
            self._caught_up = True
        if waiting > 0 and now - arrival > self.max_lag_s and not self._starting(now):
            self.skipped += 1
            return False
        self.tracked += 1
        return True

    def _starting(self, now: float) -> bool:
        """Still catching up the start-up backlog."""
        if self._started is None:
            self._started = now
        return not self._caught_up and now - self._started < self.startup_s

    def decode_packet(self, now: float, arrival: float, is_key: bool) -> bool:
        """Whether to decode a packet that arrived at ``arrival``: False for a packet older than
        ``resync_s`` and, after one, until a key frame no older than that."""
        too_old = now - arrival > self.resync_s and not self._starting(now)
        if too_old or (self._resyncing and not is_key):
            self._resyncing = True
            self.dropped += 1
            return False
        self._resyncing = False
        return True
