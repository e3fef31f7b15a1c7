"""The inputs of the bad-input matrix, made once per session, and the machinery that runs a case.

``world`` is a folder of the inputs a lab has: two simulated runs of the paper's path (HOST and
PID, odometry fed back) with a camera track of each made from the simulator's truth, a short
dark-room clip of a third run rendered at quarter resolution (676x380: fast, and the tracker
sees the same kind of footage) with its camera.json and lit grid, and a full-resolution lit
grid for the calibration cases.  Each case copies the parts it needs into its own workspace,
runs one ``vass`` command in-process, and checks the exit status, the messages and the disk.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import pytest
from helpers.render_cache import CLI_RENDER, cached_folder
from helpers.sim_tracks import CLOCK_OFFSET_S, LED_OFFSET, track_from_truth


def _render_short(folder: Path) -> None:
    """The short run (``short/``), its quarter-size clip (``clip/``) and lit grid (``grid/``)."""
    import sim
    from vass.cli.main import main

    short = sim.simulate("host", duration=3.0, led_offset=LED_OFFSET, seed=1)
    sim.write_run(short, folder / "short")
    assert main(["render", str(folder / "short"), "-o", str(folder / "clip" / "video.mp4"),
                 "--scale", "4", "--duration", "3", "--clock-offset", "0.3", "--quiet"]) == 0
    assert main(["render", str(folder / "short"), "-o", str(folder / "grid" / "render.mp4"),
                 "--duration", "0.05", "--quiet"]) == 0
    for name in ("render.mp4", "truth_px.csv", "render.json"):
        (folder / "grid" / name).unlink()


@pytest.fixture(scope="session")
def world(tmp_path_factory, render_cache) -> Path:
    """The session's inputs (see the module's docstring); never written by a case."""
    import sim
    from vass.cli.main import main

    root = cached_folder(render_cache, "reliability-world", _render_short,
                         tmp_path_factory.mktemp("world") / "world", files=CLI_RENDER)
    for controller in ("host", "pid"):
        run = sim.simulate(controller, led_offset=LED_OFFSET, seed=0)
        sim.write_run(run, root / controller)
        track = track_from_truth(run.truth, CLOCK_OFFSET_S)
        track.to_csv(root / controller / "track.csv", index=False)
    short = pd.read_csv(root / "short" / "truth.csv")
    track_from_truth(short, CLOCK_OFFSET_S).to_csv(root / "short" / "track.csv", index=False)
    assert main(["track", str(root / "clip" / "video.mp4"), "--calib",
                 str(root / "clip" / "camera.json"), "-o", str(root / "clip" / "track.csv"),
                 "--quiet"]) == 0
    return root


def snapshot(folder: Path) -> dict[str, str]:
    """Relative path -> SHA-256 of every file under ``folder`` ("folder" for a folder, so
    that an empty folder a failed command leaves behind shows)."""
    out = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        if path.is_file():
            out[key] = hashlib.sha256(path.read_bytes()).hexdigest()
        elif path.is_dir():
            out[key + "/"] = "folder"
    return out


@dataclass
class Result:
    """What a command did."""

    status: int
    stdout: str
    stderr: str
    before: dict[str, str] = field(default_factory=dict)
    after: dict[str, str] = field(default_factory=dict)


@pytest.fixture
def run_matrix_case(world, tmp_path, capfd, monkeypatch):
    """``run(case) -> Result``: copy the case's inputs, run it, check every rule and its own
    expectations (``case`` has the fields of ``test_matrix.Case``)."""
    def run(case) -> Result:
        prepare(case, world, tmp_path)
        if case.patch is not None:
            case.patch(monkeypatch)
        result = run_case(case, tmp_path, capfd, monkeypatch)
        assert result.status == case.status, (result.status, result.stderr)
        check_rules(case, result)
        if case.check is not None:
            case.check(tmp_path, result)
        return result

    return run


def prepare(case, world: Path, workspace: Path) -> None:
    for part in case.uses:
        shutil.copytree(world / part, workspace / part)
        for path in (workspace / part).rglob("*"):
            path.chmod(0o755 if path.is_dir() else 0o644)
    if case.setup is not None:
        case.setup(workspace)


def run_case(case, workspace: Path, capfd, monkeypatch) -> Result:
    """Run the case's command in ``workspace`` and return what it did."""
    from vass.cli.main import main

    monkeypatch.chdir(workspace)
    before = snapshot(workspace)
    capfd.readouterr()
    try:
        status = main(case.argv)
    except SystemExit as exc:  # argparse's own usage errors
        status = int(exc.code or 0)
    out, err = capfd.readouterr()
    return Result(status, out, err, before, snapshot(workspace))


def check_rules(case, result: Result) -> None:
    """The rules every command keeps, whatever it was given."""
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert "Traceback" not in result.stderr, result.stderr
    stray = [line for line in lines if not line.startswith("vass: ")]
    assert not stray, f"stderr lines not from vass: {stray}"
    errors = [line for line in lines if line.startswith("vass: error: ")]
    if result.status == 2:
        assert len(errors) == 1, lines
        if case.message:
            assert _search(case.message, errors[0]), errors[0]
    else:
        assert not errors, errors
        if case.message:
            assert any(_search(case.message, line) for line in lines), lines
    changed = [p for p, h in result.before.items()
               if result.after.get(p) != h and p not in case.replaces]
    assert not changed, f"inputs changed or removed: {changed}"
    new = sorted(set(result.after) - set(result.before))
    expected = set(case.creates)
    for path in case.creates:  # and the folders that hold them
        parts = Path(path).parts[:-1]
        expected |= {"/".join(parts[:i]) + "/" for i in range(1, len(parts) + 1)}
    expected -= set(result.before)
    assert new == sorted(expected), f"new files {new}, expected {sorted(expected)}"
    for path in new:
        if path.endswith(".json"):  # strict JSON: no NaN or Infinity
            _strict_json((Path.cwd() / path).read_text())
    _record(case, result, errors, lines, new)


def _search(pattern: str, text: str) -> bool:
    import re

    return re.search(pattern, text) is not None


def _strict_json(text: str) -> None:
    def refuse(name: str) -> None:
        raise AssertionError(f"JSON holds {name}")

    json.loads(text, parse_constant=refuse)


def _record(case, result: Result, errors: list[str], lines: list[str],
            new: list[str]) -> None:
    """Append the case's row to $VASS_RELIABILITY_TABLE (for docs/reliability.md)."""
    target = os.environ.get("VASS_RELIABILITY_TABLE")
    if not target:
        return
    said = errors[0] if errors else next((line for line in lines
                                          if line.startswith("vass: warning")), "")
    row = {"id": case.id, "doc": case.doc, "command": "vass " + " ".join(case.argv),
           "status": result.status, "says": said, "leaves": new}
    with open(target, "a", encoding="utf-8") as handle:
        handle.write(json.dumps(row) + "\n")
