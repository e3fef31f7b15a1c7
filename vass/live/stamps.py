"""Capture times on the host's clock.

A frame's first row started exposing ``latency`` seconds before its packet arrived (the stream's
latency: the camera's encoder and sender, the network, the demuxer).  Arrivals jitter (a key
frame takes longer to send than a P frame), presentation times do not, so the host time of a
frame is its presentation time plus the smallest ``arrival - presentation`` seen so far (the
frame that came fastest), minus the latency; a detection's capture time adds its row's
rolling-shutter delay and half the exposure exactly as offline
(:meth:`vass.tracking.frame_timing.FrameTiming.capture_times`).

Published poses use the offset known when they are published; the session's ``track.csv`` uses
the session's final offset (one constant: its times are the offline track's plus that constant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class HostClock:
    """Stream time to host time.

    Parameters
    ----------
    latency
        The stream's latency (s): first row's exposure to the packet's arrival.
    offset
        The smallest arrival minus presentation time seen so far (s; infinite before the
        first packet).
    """

    latency: float
    offset: float = math.inf  # smallest arrival - presentation time (s)

    def observe(self, arrival: float, frame_time: float) -> None:
        """A frame of presentation time ``frame_time`` (s) arrived at ``arrival`` (host, s)."""
        self.offset = min(self.offset, arrival - frame_time)

    def host_time(self, stream_time):
        """Host time (s, Unix epoch) of a stream time (s; a float or an array)."""
        return stream_time + (self.offset - self.latency)
