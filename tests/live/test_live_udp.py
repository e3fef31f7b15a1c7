"""A UDP source's receive buffer and its lost datagrams.

The cause of ``vass live``'s 2.7K track differing from ``vass track`` of its recording (up to
0.023 px, flags apart): a frame's datagrams come in a burst (a 2.7K key frame at 60 Mbit/s is
1.47 MB, ~1120 datagrams of 1316 bytes); FFmpeg's default socket buffer (384 KiB) holds ~340,
so when the reader was off the core the kernel dropped the rest; the damaged frames (kept so in
``video.ts``) were concealed differently by the live decoder (slice threads) and the offline one
(frame threads).
"""

from __future__ import annotations

import os
import socket
import time

import pytest

from vass.live.camera_sim import udp_port_bound
from vass.live.receiver import LiveReceiver
from vass.live.udp_loss import rmem_max, udp_drops, udp_port

DATAGRAM = 1316  # bytes: 7 MPEG-TS packets, what a camera (and the synthetic one) sends
KEY_FRAME_BYTES = 1_472_611  # the largest key frame of the renderer's 2.7K HOST footage


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _fill(receiver: socket.socket, count: int) -> int:
    """Send ``count`` datagrams to an unread socket; return how many it kept."""
    port = receiver.getsockname()[1]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        for _ in range(count):
            sender.sendto(b"\0" * DATAGRAM, ("127.0.0.1", port))
    receiver.setblocking(False)
    kept = 0
    while True:
        try:
            receiver.recv(2 * DATAGRAM)
        except BlockingIOError:
            return kept
        kept += 1


def _socket_buffer_of(port: int) -> int | None:
    """SO_RCVBUF of this process's UDP socket bound to ``port`` (FFmpeg's, found by its fd)."""
    for fd in os.listdir("/proc/self/fd"):
        try:
            if not os.readlink(f"/proc/self/fd/{fd}").startswith("socket:"):
                continue
            sock = socket.fromfd(int(fd), socket.AF_INET, socket.SOCK_DGRAM)
        except OSError:
            continue
        with sock:
            try:
                if sock.getsockopt(socket.SOL_SOCKET, socket.SO_TYPE) != socket.SOCK_DGRAM \
                        or sock.getsockname()[1] != port:
                    continue
            except (OSError, IndexError, TypeError):
                continue
            return sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
    return None


def test_udp_drops_counts_what_a_full_socket_buffer_lost():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as receiver:
        receiver.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 64 * 1024)
        receiver.bind(("127.0.0.1", 0))
        port = receiver.getsockname()[1]
        assert udp_drops(port) == 0
        kept = _fill(receiver, 500)
        assert 0 < kept < 500
        assert udp_drops(port) == 500 - kept
    assert udp_drops(port) is None  # closed: no socket of ours on that port
    assert udp_port("udp://@:8554") == 8554
    assert udp_port("udp://127.0.0.1:5000?pkt_size=1316") == 5000
    assert udp_port("rtsp://camera/live") is None


@pytest.mark.skipif(not os.path.exists("/proc/self/fd"), reason="reads /proc (Linux)")
def test_a_udp_source_holds_a_2_7k_key_frame_in_its_socket_buffer():
    needed = -(-KEY_FRAME_BYTES // DATAGRAM)  # datagrams of one key frame
    cap = rmem_max()
    if cap is not None and _held(cap, 2 * needed) < needed:
        pytest.skip(f"net.core.rmem_max ({cap} bytes) caps any socket below a key frame")
    port = _free_udp_port()
    receiver = LiveReceiver(f"udp://127.0.0.1:{port}", open_timeout=2.0).start()
    try:
        deadline = time.monotonic() + 5.0
        while not udp_port_bound(port):
            assert time.monotonic() < deadline, "the receiver did not open its socket"
            time.sleep(0.01)
        size = _socket_buffer_of(port)
    finally:
        receiver.close()
    assert size is not None
    # a socket with the same buffer (Linux reports twice what was asked), filled unread
    assert _held(size // 2, 2 * needed) >= needed, (
        f"the receiver's socket ({size} bytes of buffer) holds fewer datagrams than the "
        f"{needed} of a 2.7K key frame")


def _held(buffer_bytes: int, count: int) -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, buffer_bytes)
        probe.bind(("127.0.0.1", 0))
        return _fill(probe, count)
