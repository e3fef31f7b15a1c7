"""The bad-input matrix's physics cases: a marker file that disagrees with the robots, headings
off by pi, and figures nobody can use.

The inputs are a two-robot scene of their own (``vass simulate --scene two-robots``, 8 s,
rendered at quarter size: alpha red/blue and beta green/white lights 0.25 m apart, 0.30 m
high), made once per session by this module's ``world`` (it replaces conftest's for these
cases): the scene's runs, the clip with its camera.json, and two tracks of it -- with the right
marker file and with front and back lights exchanged.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers.matrix import Case, Q, edit_csv, read_report, reliable, write_text

#: Seconds of the scene: enough for the tracker's acquisition and the alignment's start
#: window (1 s), short enough for a session fixture.
SCENE_S = 8.0


def _marker(spacing: float = 0.25, heights: tuple[float, float] = (0.30, 0.30),
            exchanged: bool = False) -> str:
    """The scene's marker.json with the given spacing and heights (front, rear)."""
    front, rear = (-1, 1) if exchanged else (1, -1)

    def robot(name: str, colours: tuple[str, str]) -> dict:
        return {"name": name, "lights": [
            {"colour": colours[0], "x": front * spacing / 2, "y": 0.0, "z": heights[0]},
            {"colour": colours[1], "x": rear * spacing / 2, "y": 0.0, "z": heights[1]}]}
    return json.dumps({"robots": [robot("alpha", ("red", "blue")),
                                  robot("beta", ("green", "white"))]})


@pytest.fixture(scope="session")
def world(tmp_path_factory) -> Path:
    """The scene, its quarter-size clip and two tracks of it (see the module's docstring)."""
    from vass.cli.main import main

    root = tmp_path_factory.mktemp("physics_world")
    assert main(["simulate", "--scene", "two-robots", "--duration", str(SCENE_S), "-o",
                 str(root / "scene"), "--quiet"]) == 0
    assert main(["render", str(root / "scene"), "--scale", "4", "--duration", str(SCENE_S),
                 "-o", str(root / "clip" / "video.mp4"), "--quiet"]) == 0
    for name, text in (("right", _marker()), ("swap", _marker(exchanged=True))):
        (root / name).mkdir()
        (root / name / "marker.json").write_text(text)
        assert main(["track", str(root / "clip" / "video.mp4"), "--calib",
                     str(root / "clip" / "camera.json"), "--marker",
                     str(root / name / "marker.json"), "-o", str(root / name / "track.csv"),
                     "--quiet"]) == 0
    return root


TRACK_SCENE = ["track", "clip/video.mp4", "--calib", "clip/camera.json"]
ALIGN_ALPHA = ["--robot", "alpha", "--no-figures", "--bag", "none", "-o", "rep", *Q]
TRACK_FILES = ("t.csv", "t.lights.csv", "t.json")
REPORT = ("rep/alignment.json", "rep/aligned.csv", "rep/camera.tum", "rep/log_aligned.tum")


def _checks(ws: Path) -> dict:
    return json.loads((ws / "t.json").read_text())["marker_check"]


def _mismatch_marked(measured: float, declared: float):
    """Every robot's check disagrees, says what was measured against what was declared, and
    none of its rows is left ``ok``."""
    def check(ws: Path, result) -> None:
        track = pd.read_csv(ws / "t.csv")
        for robot, pairs in _checks(ws).items():
            pair = pairs[0]
            assert pair["agrees"] is False, pair
            # the lights are truly 0.25 m apart; 1 mm covers the tracker's bias (0.1 mm measured)
            assert pair["measured_m"] == pytest.approx(measured, abs=1e-3)
            assert pair["declared_m"] == pytest.approx(declared, abs=1e-9)
            assert not (track.loc[track["robot"] == robot, "flag"] == "ok").any()
    return check


def _height_read(common: float | None = None, relative: float | None = None):
    """The height reading of the check: the common height the spacing implies, or the lights'
    relative height error from the parallax slope (m)."""
    def check(ws: Path, result) -> None:
        track = pd.read_csv(ws / "t.csv")
        assert not (track["flag"] == "ok").any()
        for pairs in _checks(ws).values():
            pair = pairs[0]
            assert pair["agrees"] is False, pair
            if common is not None:
                # the spacing pins the height to (3 m - h) * 0.3 mm / 0.25 m ~ 3 mm per 0.3 mm
                # of its sigma; 10 mm is three of those
                assert pair["height_if_spacing_right_m"] == pytest.approx(common, abs=0.010)
            if relative is not None:
                # the slope's sigma is ~1e-3 on these circles (2.7 mm of height); 8 mm is ~3
                assert pair["relative_height_error_m"] == pytest.approx(relative, abs=0.008)
    return check


def _right_marker_agrees(ws: Path, result) -> None:
    for pairs in _checks(ws).values():
        assert pairs[0]["agrees"] is True, pairs[0]
        assert pairs[0]["measured_m"] == pytest.approx(0.25, abs=1e-3)
    track = pd.read_csv(ws / "t.csv")
    assert (track["flag"] == "ok").mean() > 0.95


def _summary_carries_the_note(ws: Path, result) -> None:
    """The campaign summary's row of this report says unreliable, with the reason."""
    from vass.campaign.summary import headline

    row = headline(read_report(ws))
    assert row["reliable"] is False
    assert "differ by" in row["reliability_notes"]


def _theta_plus(offset: float):
    def edit(log: pd.DataFrame) -> pd.DataFrame:
        return log.assign(theta=log["theta"] + offset)
    return edit


CASES = [
    Case("track: the right marker file on the two-robot scene",
         [*TRACK_SCENE, "--marker", "m.json", "-o", "t.csv", *Q], 0,
         creates=TRACK_FILES, uses=("clip",), setup=write_text("m.json", _marker()),
         check=_right_marker_agrees,
         doc="the lights' measured spacing agrees with the file's (track.json marker_check)"),
    Case("track: marker lights 2 cm further apart than the robots'",
         [*TRACK_SCENE, "--marker", "m.json", "-o", "t.csv", *Q], 0,
         r"measure 0\.25\d\d m apart .* marker\.json says 0\.2700 m",
         creates=TRACK_FILES, uses=("clip",), setup=write_text("m.json", _marker(0.27)),
         check=_mismatch_marked(0.25, 0.27),
         doc="warned with measured vs declared; the robots' rows flagged ambiguous"),
    Case("track: marker lights 31 mm higher than the robots'",
         [*TRACK_SCENE, "--marker", "m.json", "-o", "t.csv", *Q], 0,
         r"ride at 0\.30\d m",
         creates=TRACK_FILES, uses=("clip",),
         setup=write_text("m.json", _marker(heights=(0.331, 0.331))),
         check=_height_read(common=0.30),
         doc="a height error shows as a spacing scale error: warned, with the height it implies"),
    Case("track: one light 31 mm higher in the marker file than on the robot",
         [*TRACK_SCENE, "--marker", "m.json", "-o", "t.csv", *Q], 0,
         r"light 0 sat 3\d mm lower",
         creates=TRACK_FILES, uses=("clip",),
         setup=write_text("m.json", _marker(heights=(0.331, 0.30))),
         check=_height_read(relative=-0.031),
         doc="the parallax pattern across the view gives the lights' relative height error"),
    Case("align: front and back lights exchanged in the marker file",
         ["align", "swap/track.csv", "scene/alpha/log.csv", *ALIGN_ALPHA], 0,
         r"unreliable: the log's heading and the marker's differ by -?180 deg",
         creates=REPORT, uses=("scene", "swap"),
         check=reliable(False, "differ by"),
         doc="alignment.json reliable false with the note; printed as unreliable"),
    Case("align: a log whose theta is offset by pi",
         ["align", "right/track.csv", "pi.csv", *ALIGN_ALPHA], 0,
         r"unreliable: the log's heading and the marker's differ by -?180 deg",
         creates=REPORT, uses=("scene", "right"),
         setup=edit_csv("scene/alpha/log.csv", "pi.csv", _theta_plus(np.pi)),
         check=reliable(False, "differ by"), doc="alignment.json reliable false with the note"),
    Case("align: a log whose theta is offset by pi/2",
         ["align", "right/track.csv", "half.csv", *ALIGN_ALPHA], 0,
         r"unreliable: the log's heading and the marker's differ by -?90 deg",
         creates=REPORT, uses=("scene", "right"),
         setup=edit_csv("scene/alpha/log.csv", "half.csv", _theta_plus(np.pi / 2)),
         check=_summary_carries_the_note,
         doc="reliable false with the note, in the campaign summary's row too"),
    Case("align: the right marker track and log",
         ["align", "right/track.csv", "scene/alpha/log.csv", *ALIGN_ALPHA], 0,
         creates=REPORT, uses=("scene", "right"), check=reliable(True),
         doc="no heading note when the headings agree"),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case, run_matrix_case):
    run_matrix_case(case)


def test_a_fit_that_matched_nothing_is_refused_without_its_figure():
    """"LED paths differ by 278746 mm RMS": an RMS beyond the camera path's own spread is not a
    distance anyone can use (the fit matched nothing); the refusal says so, with no number.
    Within the spread the figure stays (it can be weighed against the spread)."""
    from vass.alignment.align_log import _check_match
    from vass.alignment.options import AlignOptions
    from vass_base.errors import InputError

    opts = AlignOptions()
    with pytest.raises(InputError) as absurd:
        _check_match(278.746, 0.537, opts)
    assert "matched nothing" in str(absurd.value)
    assert not any(ch.isdigit() for ch in str(absurd.value)), str(absurd.value)
    with pytest.raises(InputError, match=r"differ by 198 mm RMS over a path of 537 mm"):
        _check_match(0.198, 0.537, opts)
    with pytest.raises(InputError, match="matched nothing"):
        _check_match(float("nan"), 0.537, opts)
    _check_match(0.010, 0.537, opts)  # a right log: no refusal
