"""A synthetic live camera: a video file streamed as MPEG-TS over UDP at its own rate.

For tests, ``vass demo --live`` and the benchmark: the file's packets are sent as they are (no
re-encoding), each at its decode time after the first, to ``udp://HOST:PORT`` from a thread.
The stream starts once the receiver's port is bound (read from ``/proc/net/udp`` on Linux;
elsewhere after ``fallback_wait_s``), so its first key frame is not lost.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import av


def udp_port_bound(port: int) -> bool | None:
    """Whether a UDP socket is bound to ``port`` on this machine; None where that cannot be
    read (no ``/proc/net/udp``)."""
    found = False
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        found = found or any(int(line.split()[1].rsplit(":", 1)[1], 16) == port
                             for line in lines if line.strip())
        if found:
            return True
    return found if Path("/proc/net/udp").exists() else None


class StreamedFile:
    """Streams ``path`` to ``udp://host:port`` at its own rate, from a daemon thread.

    Parameters
    ----------
    path
        The video file.
    port, host
        Where to send (the receiver listens on ``udp://@:PORT`` or ``udp://host:PORT``).
    stop_after
        Stop sending after this many seconds of stream (a cut); None: the whole file.
    speed
        Rate of the stream relative to the file's (0.5: each packet twice as far apart, a
        camera at half the frame rate; the timestamps are the file's).
    wait_timeout_s, fallback_wait_s
        How long to wait for the receiver's port; the pause before sending where the port
        cannot be seen.
    """

    def __init__(self, path: str | Path, port: int, *, host: str = "127.0.0.1",
                 stop_after: float | None = None, speed: float = 1.0,
                 wait_timeout_s: float = 30.0,
                 fallback_wait_s: float = 2.0) -> None:
        self.path, self.port, self.host = str(path), int(port), host
        self.stop_after, self.speed = stop_after, speed
        self.wait_timeout_s, self.fallback_wait_s = wait_timeout_s, fallback_wait_s
        self.sent = 0
        #: The longest time between two packets sent (s, wall clock) and what the thread was
        #: doing then (``reading`` the file, ``waiting`` for the packet's time, ``sending``):
        #: a receiver that says the stream stopped while this stayed short was not starved.
        self.longest_gap_s = 0.0
        self.longest_gap_in: str | None = None
        #: When the last packet of the file (or of ``stop_after``) was sent (host clock, s);
        #: None while sending, or if stopped or failed before.
        self.finished_at: float | None = None
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="vass-camera-sim", daemon=True)

    def start(self) -> StreamedFile:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)

    def join(self, timeout: float | None = None) -> None:
        self._thread.join(timeout)

    def _wait_for_receiver(self) -> None:
        deadline = time.monotonic() + self.wait_timeout_s
        while time.monotonic() < deadline and not self._stop.is_set():
            bound = udp_port_bound(self.port)
            if bound is None:
                self._stop.wait(self.fallback_wait_s)
                return
            if bound:
                return
            self._stop.wait(0.02)

    def _run(self) -> None:
        try:
            self._wait_for_receiver()
            url = f"udp://{self.host}:{self.port}?pkt_size=1316"
            with av.open(self.path) as source, av.open(url, "w", format="mpegts") as out:
                stream = source.streams.video[0]
                sink = out.add_stream_from_template(stream)
                base = float(stream.time_base)
                start: float | None = None
                last_sent = time.monotonic()
                for packet in source.demux(stream):
                    if self._stop.is_set():
                        break
                    if packet.dts is None:
                        continue
                    read = time.monotonic()
                    at = packet.dts * base
                    if start is None:
                        start = read - at / self.speed
                    if self.stop_after is not None and at >= self.stop_after:
                        break
                    delay = start + at / self.speed - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                    waited = time.monotonic()
                    packet.stream = sink
                    out.mux(packet)
                    self.sent += 1
                    sent = time.monotonic()
                    if self.sent > 1:
                        self._note_gap(last_sent, read, waited, sent)
                    last_sent = sent
                if not self._stop.is_set():
                    self.finished_at = time.time()
        except BaseException as exc:  # noqa: BLE001 - reported to the caller via .error
            self.error = exc

    def _note_gap(self, last_sent: float, read: float, waited: float, sent: float) -> None:
        """Keep the longest gap between two sends, and the phase that took most of it."""
        if sent - last_sent > self.longest_gap_s:
            phases = {"reading": read - last_sent, "waiting": waited - read,
                      "sending": sent - waited}
            self.longest_gap_s = sent - last_sent
            self.longest_gap_in = max(phases, key=phases.__getitem__)
