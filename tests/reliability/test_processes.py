"""What only a real process shows: stop signals, an interrupt during start-up, progress lines in
a log file.  Each runs ``vass`` in a child process whose tracker sends the signal to itself at
frame 25, so the signal lands mid-run on any machine, however loaded."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

SIGNAL_AT_FRAME = """
import os, signal, sys
from vass.tracking import tracker
original = tracker.LedTracker.step
def step(self, index, *args, **kwargs):
    if index == 25:
        os.kill(os.getpid(), getattr(signal, {name!r}))
    return original(self, index, *args, **kwargs)
tracker.LedTracker.step = step
from vass.cli.main import main
sys.exit(main(sys.argv[1:]))
"""

INTERRUPT_AT_STARTUP = """
import os, signal, sys
import vass.cli.main as cli
def build_parser():
    os.kill(os.getpid(), signal.SIGINT)
cli.build_parser = build_parser
sys.exit(cli.main(sys.argv[1:]))
"""

PROGRESS_AT_ONCE = """
import sys
import vass_base.progress as progress
progress.LINE_DELAY_S = 0.0
from vass.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


def _as_from_a_terminal() -> None:
    """The child starts as from an interactive shell: Ctrl-C (SIGINT) at its default, whatever
    this worker's disposition (a child inherits an ignored SIGINT, as a shell's background job
    does, and then never sees Ctrl-C)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _vass(script: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", script, *args], cwd=cwd, capture_output=True,
                          text=True, timeout=120, preexec_fn=_as_from_a_terminal)


@pytest.mark.parametrize("name, status", [("SIGTERM", 143), ("SIGHUP", 129), ("SIGINT", 130)])
def test_a_stop_signal_keeps_the_rows_done_under_the_partial_name(world, tmp_path, monkeypatch,
                                                                  name, status):
    shutil.copytree(world / "clip", tmp_path / "clip")
    complete = (tmp_path / "clip" / "track.csv").read_bytes()
    result = _vass(SIGNAL_AT_FRAME.format(name=name), "track", "clip/video.mp4", "--calib",
                   "clip/camera.json", "-o", "clip/track.csv", "--quiet", cwd=tmp_path)
    assert result.returncode == status, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vass: interrupted: "), lines
    # the earlier complete track is untouched; the rows done are under a name that cannot
    # pass for it, described as partial
    assert (tmp_path / "clip" / "track.csv").read_bytes() == complete
    partial = pd.read_csv(tmp_path / "clip" / "track.partial.csv")
    assert 25 <= len(partial) <= 26
    described = json.loads((tmp_path / "clip" / "track.partial.json").read_text())
    assert described["status"] == "partial"
    # and vass align refuses it
    from vass.cli.main import main

    monkeypatch.chdir(tmp_path)  # restored after the test
    assert main(["align", "clip/track.partial.csv", "clip/track.csv", "-o", "rep",
                 "--quiet"]) == 2
    assert not (tmp_path / "rep").exists()


def test_an_interrupt_during_start_up_is_one_line(tmp_path):
    result = _vass(INTERRUPT_AT_STARTUP, "track", "v.mp4", "--calib", "c.json", "-o", "t.csv",
                   cwd=tmp_path)
    assert result.returncode == 130
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == ["vass: interrupted; nothing complete was "
                                                  "written"]


def test_progress_in_a_log_file_is_a_line_every_tenth(world, tmp_path):
    shutil.copytree(world / "clip", tmp_path / "clip")
    result = _vass(PROGRESS_AT_ONCE, "track", "clip/video.mp4", "--calib", "clip/camera.json",
                   "-o", "t.csv", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "\r" not in result.stderr  # no bar redraws in a file
    said = result.stderr.strip().splitlines()
    # the clip has no static light: the one warning is that the camera could not be checked
    lines = [line for line in said if not line.startswith("vass: warning: ")]
    assert [line for line in said if line not in lines] == [
        "vass: warning: the camera could not be checked for motion during the run: no static "
        "light was in view (place a small LED at two corners of the arena: docs/filming.md)"]
    assert 5 <= len(lines) <= 11, lines
    assert all(line.startswith("vass: tracking: ") for line in lines), lines
    assert "vass track: " in result.stdout  # the summary goes to stdout


def test_line_progress_counts_tenths(capsys, monkeypatch):
    import vass_base.progress as progress

    monkeypatch.setattr(progress, "LINE_DELAY_S", 0.0)
    bar = progress.progress_bar(200, "work", "frame", file=sys.stderr)
    for _ in range(200):
        bar.update(1)
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0] == "vass: work: 10% (20/200 frames)"
    assert lines[-1] == "vass: work: 100% (200/200 frames)"
    assert len(lines) == 10


def test_signals_are_restored_after_a_command(tmp_path):
    from vass.cli.main import main

    before = signal.getsignal(signal.SIGTERM)
    main(["simulate", "--controller", "host", "--duration", "0", "-o", str(tmp_path / "r")])
    assert signal.getsignal(signal.SIGTERM) is before
