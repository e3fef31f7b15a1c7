"""Datagrams of a UDP stream lost before they were read (Linux: ``/proc/net/udp``).

A camera sends each frame as a burst of datagrams (a 2.7K key frame is ~1100 of 1316 bytes);
when the socket's receive buffer cannot hold the burst while FFmpeg's reader is off the core,
the kernel drops the rest and counts them on the socket (the ``drops`` column of
``/proc/net/udp``).  The frame is then damaged, in the recording too, and H.264 decoders
conceal the damage in ways that depend on their threading: such a frame is not the same
picture for ``vass live`` (slice threads) and ``vass track`` (frame threads).
"""

from __future__ import annotations

import os
from pathlib import Path
from urllib.parse import urlsplit

_TABLES = ("/proc/net/udp", "/proc/net/udp6")
_RMEM_MAX = Path("/proc/sys/net/core/rmem_max")


def udp_port(source: str) -> int | None:
    """The local port of a ``udp://`` source (``udp://@:8554``, ``udp://127.0.0.1:5000``)."""
    if not source.startswith("udp:"):
        return None
    try:
        return urlsplit(source).port
    except ValueError:
        return None


def _own_socket_inodes() -> set[str]:
    inodes = set()
    try:
        fds = os.listdir("/proc/self/fd")
    except OSError:
        return inodes
    for fd in fds:
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[len("socket:["):-1])
    return inodes


def udp_drops(port: int) -> int | None:
    """Datagrams the kernel dropped on this process's UDP sockets bound to ``port`` (their
    receive buffer was full), since they were opened; None where that cannot be read."""
    own = _own_socket_inodes()
    total, found = 0, False
    for table in _TABLES:
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) < 13 or fields[9] not in own:
                continue
            if int(fields[1].rsplit(":", 1)[1], 16) == port:
                total += int(fields[12])
                found = True
    return total if found else None


def rmem_max() -> int | None:
    """The system's cap on a socket's receive buffer (bytes, ``net.core.rmem_max``), or None."""
    try:
        return int(_RMEM_MAX.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None
