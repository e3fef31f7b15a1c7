"""Running ``vass live`` against the synthetic live camera in tests: free loopback ports, the
command as a subprocess of this worktree's code, waiting for it to listen, and a whole session
(:func:`run_live_session`, :func:`run_live_retrying`)."""

from __future__ import annotations

import json
import math
import os
import socket
import subprocess
import sys
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

from helpers.ws_client import read_json_messages
from vass.live.camera_sim import StreamedFile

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


def wait_for_tcp_listen(port: int, process: subprocess.Popen, timeout: float = 30.0, *,
                        ended_early_ok: bool = False) -> None:
    """Wait until something listens on 127.0.0.1:``port`` (vass live's Zenoh or Foxglove);
    vass live ending first fails the test (with ``ended_early_ok``, raises ``_EndedEarly``,
    its output left to read)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as sock:
            sock.settimeout(0.2)
            if sock.connect_ex(("127.0.0.1", port)) == 0:
                return
        if process.poll() is not None:
            if ended_early_ok:
                raise _EndedEarly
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


@dataclass
class LiveRun:
    """One ``vass live`` session against the synthetic camera (:func:`run_live_session`).

    Attributes
    ----------
    session
        The session folder (``-o``).
    returncode, out, err
        The command's exit status, stdout and stderr.
    samples
        What the Zenoh subscriber received: (key, encoding, payload).
    messages
        The Foxglove server's JSON messages up to its ``advertise`` (with ``foxglove``).
    camera
        The synthetic camera (its ``longest_gap_s``), None if it never started.
    duration
        ``--duration`` (s).
    camera_delay_s
        From vass live's UDP port bound to the camera's start (s; infinite if it never did).
    """

    session: Path
    returncode: int
    out: str
    err: str
    samples: list[tuple[str, str, bytes]]
    messages: list[dict]
    camera: StreamedFile | None
    duration: float = math.inf
    camera_delay_s: float = math.inf

    def explain(self) -> str:
        """vass live's stderr and the camera's longest gap (for a failed assertion)."""
        camera = self.camera
        gap = (f"; the camera's longest gap between two packets: {camera.longest_gap_s:.2f} s "
               f"({camera.longest_gap_in}), {camera.sent} sent" if camera is not None
               else "; the camera never started")
        return f"exit {self.returncode}: {self.err.strip()}{gap}"

    def harness_failed(self) -> str | None:
        """Why the run says nothing of vass live, or None.

        On this 2-core machine shared with the rest of the suite: vass live said the stream
        stopped (exit 3) and it had, because the camera (streaming from when vass live bound
        its port, as a camera streams whether or not anyone is ready) sent its whole clip
        before vass live had started up (it keeps the last group of pictures meanwhile), or
        because the camera (a thread of the tests' process) was starved of the CPU for the
        stall timeout; or, waiting for the subscriber before streaming, the camera started
        after vass live's open timeout (exit 2).  A stop with the camera neither over nor
        starved is vass live's, and fails the test."""
        from vass.live.receiver import OPEN_TIMEOUT_S, STALL_TIMEOUT_S

        camera = self.camera
        if self.returncode == 3 and "the stream stopped" in self.err and camera is not None:
            if camera.longest_gap_s >= 0.9 * STALL_TIMEOUT_S:
                return (f"the camera was starved: it sent nothing for "
                        f"{camera.longest_gap_s:.1f} s ({camera.longest_gap_in})")
            streamed = self._streamed_after_first_frame()
            if streamed is not None and streamed < self.duration:
                return (f"the camera's clip ended {streamed:.1f} s after the session's first "
                        f"frame (vass live started up slowly), short of --duration "
                        f"{self.duration:g} s")
        if (self.returncode == 2 and "did not answer within" in self.err
                and (camera is None or self.camera_delay_s >= 0.8 * OPEN_TIMEOUT_S)):
            started = ("had not started" if camera is None
                       else f"started {self.camera_delay_s:.1f} s after vass live bound its port")
            return (f"the camera {started} (waiting for the subscriber), against vass live's "
                    f"{OPEN_TIMEOUT_S:g} s open timeout")
        return None

    def _streamed_after_first_frame(self) -> float | None:
        """How long the camera went on sending after the session's first frame arrived (s);
        None if it did not finish its clip or the session has no ``latency.csv``."""
        import pandas as pd

        latency = self.session / "latency.csv"
        if self.camera is None or self.camera.finished_at is None or not latency.exists():
            return None
        arrivals = pd.read_csv(latency)["arrival"]
        return self.camera.finished_at - float(arrivals.min()) if len(arrivals) else None


def run_live_session(video: Path, session: Path, args: list[str], *,
                     speed: float = 1.0, foxglove: bool = False,
                     subscribe_first: bool = False, timeout: float = 90.0) -> LiveRun:
    """``vass live`` on ``video`` streamed over UDP by the synthetic camera, with a Zenoh
    subscriber on its endpoint (and, with ``foxglove``, the Foxglove server's first messages
    read).

    Parameters
    ----------
    video
        The clip the camera streams (at ``speed`` times its rate).
    session
        ``-o``.
    args
        The rest of the command line (``--calib``, the tracking options, ``--duration`` ...);
        the source, ``-o``, ``--zenoh`` (and ``--foxglove``) are added.
    subscribe_first
        Connect the subscriber before the camera streams: every pose is received, and the
        clip is not spent while vass live starts up (its servers come up just before it takes
        packets); the camera must then start within vass live's open timeout.  Else the camera
        streams as soon as vass live listens on its UDP port (as a camera does, whether or not
        anyone is ready; vass live keeps its last group of pictures) and the subscriber
        connects meanwhile.
    """
    udp, zport = free_port(socket.SOCK_DGRAM), free_port()
    fport = free_port() if foxglove else None
    endpoint = f"tcp/127.0.0.1:{zport}"
    words = [f"udp://127.0.0.1:{udp}", *args, "-o", str(session), "--zenoh", endpoint]
    if fport is not None:
        words += ["--foxglove", str(fport)]
    process = start_live(words)
    camera = subscriber = None
    messages: list[dict] = []
    delay = math.inf
    try:
        wait_for_udp_bind(udp, process)
        bound = time.monotonic()
        if not subscribe_first:
            camera = StreamedFile(video, udp, speed=speed).start()
            delay = time.monotonic() - bound
        if _listening(zport, process):
            subscriber = ZenohSubscriber(endpoint)
            try:
                subscriber.wait_connected()
            except AssertionError:
                # not within 5 s (a loaded machine): streaming now would lose the poses the
                # test compares; vass live then says the source did not answer (exit 2), which
                # harness_failed counts as the harness's
                if subscribe_first:
                    out, err = process.communicate(timeout=timeout)
                    return LiveRun(session, process.returncode, out, err, [], [], None)
                raise
            if camera is None:
                camera = StreamedFile(video, udp, speed=speed).start()
                delay = time.monotonic() - bound
            if fport is not None and _listening(fport, process):
                messages = read_json_messages("127.0.0.1", fport, until_ops={"advertise"},
                                              timeout=5)
        out, err = process.communicate(timeout=timeout)
    finally:
        if process.poll() is None:
            process.kill()
        if camera is not None:
            camera.stop()
        if subscriber is not None:
            subscriber.close()
    duration = float(args[args.index("--duration") + 1]) if "--duration" in args else math.inf
    return LiveRun(session, process.returncode, out, err,
                   subscriber.samples if subscriber is not None else [], messages, camera,
                   duration, delay)


def run_live_retrying(video: Path, folder: Path, args: list[str], **kwargs) -> LiveRun:
    """:func:`run_live_session` in ``folder/session``, once more in ``folder/again`` when the
    first run failed for the harness's reason (:meth:`LiveRun.harness_failed`), not
    vass live's."""
    run = run_live_session(video, folder / "session", args, **kwargs)
    why = run.harness_failed()
    if why is not None:
        warnings.warn(f"vass live run again: {why}", stacklevel=2)
        run = run_live_session(video, folder / "again", args, **kwargs)
    return run


def _listening(port: int, process: subprocess.Popen) -> bool:
    """Wait for vass live to listen on ``port``; False if it ended first (its stderr says
    why, which the caller reads from the run)."""
    try:
        wait_for_tcp_listen(port, process, ended_early_ok=True)
    except _EndedEarly:
        return False
    return True


class _EndedEarly(Exception):
    """vass live ended while it was waited for."""
