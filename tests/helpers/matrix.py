"""The bad-input matrix's case type and the setups and checks its files share.

Each file ``tests/reliability/test_matrix*.py`` lists ``Case`` rows; ``run_matrix_case`` in
``tests/reliability/conftest.py`` runs one and checks the rules every command keeps.
"""

from __future__ import annotations

import errno
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd


@dataclass
class Case:
    """One row of the matrix (see ``run_matrix_case`` in conftest.py for how it is checked)."""

    id: str
    argv: list[str]
    status: int
    message: str | None = None
    creates: tuple[str, ...] = ()
    uses: tuple[str, ...] = ("host",)
    setup: Callable[[Path], None] | None = None
    check: Callable[[Path, object], None] | None = None
    patch: Callable[[object], None] | None = None
    replaces: tuple[str, ...] = ()
    doc: str = ""


def edit_csv(source: str, target: str, edit: Callable[[pd.DataFrame], pd.DataFrame],
              **to_csv) -> Callable[[Path], None]:
    def setup(ws: Path) -> None:
        edit(pd.read_csv(ws / source)).to_csv(ws / target, index=False, **to_csv)
    return setup


def write_text(name: str, text: str) -> Callable[[Path], None]:
    def setup(ws: Path) -> None:
        (ws / name).parent.mkdir(parents=True, exist_ok=True)
        (ws / name).write_text(text)
    return setup


def copy_file(source: str, target: str) -> Callable[[Path], None]:
    def setup(ws: Path) -> None:
        (ws / target).parent.mkdir(parents=True, exist_ok=True)
        (ws / target).write_bytes((ws / source).read_bytes())
    return setup


def in_turn(*steps: Callable[[Path], None]) -> Callable[[Path], None]:
    def setup(ws: Path) -> None:
        for step in steps:
            step(ws)
    return setup


def full_disk(target: str, name: str) -> Callable[[object], None]:
    """Make writes of ``name`` fail as on a full disk (ENOSPC), after part of the output."""
    def patch(monkeypatch) -> None:
        import importlib

        module, attribute = target.rsplit(".", 1)
        owner = importlib.import_module(module)
        original = getattr(owner, attribute)

        def failing(*args, **kwargs):
            path = next((a for a in (*args, *kwargs.values()) if isinstance(a, (str, Path))),
                        None)
            if path is not None and name in str(path):
                raise OSError(errno.ENOSPC, "No space left on device", str(path))
            return original(*args, **kwargs)

        monkeypatch.setattr(owner, attribute, failing)
    return patch


def read_report(ws: Path, folder: str = "rep") -> dict:
    return json.loads((ws / folder / "alignment.json").read_text())


def reliable(expected: bool, note: str | None = None):
    def check(ws: Path, result) -> None:
        report = read_report(ws)
        assert report["reliable"] is expected, report["reliability_notes"]
        if note:
            assert any(note in n for n in report["reliability_notes"]), \
                report["reliability_notes"]
    return check


TRACK = ["track", "clip/video.mp4", "--calib", "clip/camera.json"]
ALIGN = ["align", "host/track.csv", "host/log.csv", "--no-figures", "--bag", "none"]
CALIBRATE = ["calibrate", "grid/grid.png"]
#: The files of a report folder written with --no-figures and --bag none.
REPORT = ("rep/alignment.json", "rep/aligned.csv", "rep/camera.tum", "rep/log_aligned.tum")
Q = ["--quiet"]
#: A two-light marker file, and the same with the heights typed in cm.
MARKER = json.dumps({"robots": [{"name": "alpha", "lights": [
    {"colour": "red", "x": 0.125, "y": 0.0, "z": 0.3},
    {"colour": "blue", "x": -0.125, "y": 0.0, "z": 0.3}]}]})
MARKER_CM = MARKER.replace('"z": 0.3', '"z": 30')
