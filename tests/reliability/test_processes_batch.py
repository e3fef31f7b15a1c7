"""What only a real process shows of ``vass batch`` (issue 18, items 5, 8, 12 and 13): a
scheduler address where something else listens, a stop signal mid-campaign, and stderr going
to a log file.  Each runs ``vass`` in a child process (``cwd=`` its workspace), with a
bounded ``timeout``: a hang fails the test instead of holding the suite."""

from __future__ import annotations

import contextlib
import http.server
import shutil
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

#: The handshake's timeout in these tests (the command's own is 10 s): a child that is still
#: running CHILD_TIMEOUT_S later has hung.
HANDSHAKE_S = 2
CHILD_TIMEOUT_S = 120

SHORT_HANDSHAKE = f"""
import sys
from vass.campaign import engine
engine.CONNECT_TIMEOUT_S = {HANDSHAKE_S}
from vass.cli.main import main
sys.exit(main(sys.argv[1:]))
"""

#: SIGTERM to itself once the first run's record is kept (mid-campaign on any machine).
TERM_AFTER_FIRST_RUN = """
import os, signal, sys
from vass.campaign import engine
original = engine._keep
def keep(out, record):
    original(out, record)
    os.kill(os.getpid(), signal.SIGTERM)
engine._keep = keep
from vass.cli.main import main
sys.exit(main(sys.argv[1:]))
"""

PROGRESS_AT_ONCE = """
import sys
import vass_base.progress as progress
progress.LINE_DELAY_S = 0.0
from vass.cli.main import main
sys.exit(main(sys.argv[1:]))
"""

#: Two rows on the world's 3 s clip (rendered 0.3 s after the log's clock: too short for the
#: offset search, so the offset is given).
GOOD = "clip/video.mp4,short/log.csv,clip/camera.json,0.3"
BAD_LOG = "clip/video.mp4,clip/camera.json,clip/camera.json,0.3"
HEADER = "name,video,log,calibration,time_offset"
FAST = ["--no-figures", "--bag", "none"]


def _vass(script: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", script, *args], cwd=cwd, capture_output=True,
                          text=True, timeout=CHILD_TIMEOUT_S)


def _workspace(world: Path, tmp_path: Path, rows: list[str]) -> Path:
    for part in ("clip", "short"):
        shutil.copytree(world / part, tmp_path / part)
    (tmp_path / "campaign.csv").write_text("\n".join([HEADER, *rows]) + "\n", encoding="utf-8")
    return tmp_path


# --- servers that are not Dask schedulers ---------------------------------------------------


@contextlib.contextmanager
def _http_server() -> Iterator[int]:
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _QuietHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield server.server_address[1]
    finally:
        server.shutdown()
        server.server_close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args: object) -> None:
        pass


@contextlib.contextmanager
def _acceptor(banner: bytes | None) -> Iterator[int]:
    """Accepts every connection and keeps it open; sends ``banner`` first if given."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen()
    held: list[socket.socket] = []

    def serve() -> None:
        while True:
            try:
                peer, _ = listener.accept()
            except OSError:  # closed at the end of the test
                return
            held.append(peer)
            if banner is not None:
                peer.sendall(banner)

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield listener.getsockname()[1]
    finally:
        listener.close()
        for peer in held:
            peer.close()


SERVERS = {"a web server": _http_server,
           "a silent acceptor": lambda: _acceptor(None),
           "a banner sender": lambda: _acceptor(b"SSH-2.0-OpenSSH_9.6p1 Ubuntu-3ubuntu13\r\n")}


@pytest.mark.parametrize("kind", list(SERVERS))
def test_a_scheduler_address_where_something_else_listens_is_one_line(world, tmp_path, kind):
    ws = _workspace(world, tmp_path, [f"r1,{GOOD}"])
    with SERVERS[kind]() as port:
        start = time.monotonic()
        result = _vass(SHORT_HANDSHAKE, "batch", "campaign.csv", "-o", "out", "--quiet",
                       "--scheduler", f"tcp://127.0.0.1:{port}", cwd=ws)
        seconds = time.monotonic() - start
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        f"vass: error: cannot reach the Dask scheduler at 'tcp://127.0.0.1:{port}' ("), lines
    # the handshake's 2 s and the interpreter's start (imports: pandas, OpenCV, PyAV, Dask:
    # ~5 s, several times that on this shared machine): well under the child's 120 s bound
    assert seconds < 60, seconds
    assert not (ws / "out" / "runs").exists()


# --- a stop signal, and stderr in a log file (embedded cluster) -----------------------------


@pytest.mark.cluster
def test_sigterm_mid_campaign_exits_143_and_says_what_was_kept(world, tmp_path):
    ws = _workspace(world, tmp_path, [f"r1,{GOOD}", f"r2,{GOOD}"])
    result = _vass(TERM_AFTER_FIRST_RUN, "batch", "campaign.csv", "-o", "out", "--workers", "1",
                   "--quiet", *FAST, cwd=ws)
    assert result.returncode == 128 + 15, result.stderr
    lines = result.stderr.strip().splitlines()
    assert all(line.startswith("vass: ") for line in lines), lines
    assert lines[-1] == ("vass: interrupted by signal 15: 1 of 2 runs are complete in "
                         "'out/runs', listed in 'out/summary.partial.csv'; no summary.csv or "
                         "report was written; the same command again does the rest"), lines
    partial = pd.read_csv(ws / "out" / "summary.partial.csv")
    assert list(partial["status"]) == ["ok"]
    assert (ws / "out" / "runs" / partial["name"][0] / "run.json").is_file()
    assert not (ws / "out" / "summary.csv").exists()


@pytest.mark.cluster
def test_stderr_in_a_log_file_is_vass_lines_and_the_summary_goes_to_stdout(world, tmp_path):
    ws = _workspace(world, tmp_path, [f"r1,{GOOD}", f"broken,{BAD_LOG}"])
    result = _vass(PROGRESS_AT_ONCE, "batch", "campaign.csv", "-o", "out", "--workers",
                   "1000", *FAST, cwd=ws)
    assert result.returncode == 1, result.stderr
    assert "\r" not in result.stderr  # no bar redraws in a file
    lines = result.stderr.strip().splitlines()
    # every line vass's: no worker's raw warning with its source line, no Dask log line
    assert all(line.startswith("vass: ") for line in lines), lines
    assert len([line for line in lines if "failed" in line]) == 1, lines
    assert any(line.startswith("vass: run 'broken' failed: ") for line in lines), lines
    from dask.system import CPU_COUNT

    workers = min(2, CPU_COUNT)  # two runs to do, and the cores as Dask counts them
    assert any(line.startswith(f"vass: warning: --workers 1000: using {workers} worker")
               for line in lines), lines
    assert any(line.startswith("vass: runs: ") for line in lines), lines  # plain progress
    assert result.stdout.startswith("vass batch: 2 runs: 1 done, 0 unchanged and skipped, "
                                    "1 failed"), result.stdout
