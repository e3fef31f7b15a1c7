"""Running ``vass live`` against the synthetic live camera in tests: free loopback ports, the
command as a subprocess of this worktree's code, and waiting for it to listen."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    """A port free on 127.0.0.1 now (TCP or, with SOCK_DGRAM, UDP)."""
    with socket.socket(socket.AF_INET, kind) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def start_live(args: list[str]) -> subprocess.Popen:
    """``vass live ARGS`` in a subprocess running this worktree's code."""
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-m", "vass.cli.main", "live", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_udp_bind(port: int, process: subprocess.Popen, timeout: float = 30.0) -> None:
    """Wait until ``vass live`` has bound its UDP port (its publishers are up by then)."""
    from vass.live.camera_sim import udp_port_bound

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if udp_port_bound(port):
            return
        if process.poll() is not None:
            raise AssertionError(f"vass live ended early: {process.communicate()}")
        time.sleep(0.02)
    raise AssertionError("vass live did not open its UDP port")


def wait_for_tcp_listen(port: int, process: subprocess.Popen, timeout: float = 30.0) -> None:
    """Wait until something listens on 127.0.0.1:``port`` (vass live's Zenoh or Foxglove)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as sock:
            sock.settimeout(0.2)
            if sock.connect_ex(("127.0.0.1", port)) == 0:
                return
        if process.poll() is not None:
            raise AssertionError(f"vass live ended early: {process.communicate()}")
        time.sleep(0.02)
    raise AssertionError(f"nothing listens on port {port}")


class ZenohSubscriber:
    """A Zenoh peer connected to vass live's endpoint, keeping every sample of ``vass/**``."""

    def __init__(self, endpoint: str) -> None:
        import zenoh

        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("connect/endpoints", json.dumps([endpoint]))
        config.insert_json5("scouting/multicast/enabled", "false")
        self.session = zenoh.open(config)
        self.samples: list[tuple[str, str, bytes]] = []
        self._lock = threading.Lock()
        self.subscriber = self.session.declare_subscriber("vass/**", self._keep)

    def _keep(self, sample) -> None:
        with self._lock:
            self.samples.append((str(sample.key_expr), str(sample.encoding),
                                 sample.payload.to_bytes()))

    def wait_connected(self, timeout: float = 5.0) -> None:
        deadline = time.monotonic() + timeout
        while not list(self.session.info.peers_zid()):
            assert time.monotonic() < deadline, "the Zenoh subscriber did not connect"
            time.sleep(0.01)

    def close(self) -> None:
        self.subscriber.undeclare()
        self.session.close()
