"""The bad-input matrix of recordings: telemetry, chapters, renders sharing a folder, --camera.

Issue 18's items 4, 6, 10, 14 and its share of 16, each as a case run by ``run_matrix_case``
(tests/reliability/conftest.py) with the rules every command keeps.  The GoPro inputs are made
in the case's workspace from the repository's real files (tests/data/gopro/): the HERO5 Black
recording, and a clip whose telemetry is 17 real HERO7 payloads with the real HERO7 MP4 header
(:mod:`helpers.gopro_files`: telemetry-parser reads that header as an empty first group).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from helpers.gopro_files import KARMA, PAYLOADS, mp4_with_met_track, real_payloads
from helpers.matrix import TRACK, Case, Q, in_turn, write_text

from vass.cli.main import main

QUICK = ["--scale", "4", "--duration", "0.4", *Q]


# --- inputs made in the workspace -----------------------------------------------------------


def _hero7_clip(ws: Path) -> None:
    mp4_with_met_track(ws / "GH010042.MP4", real_payloads("hero7.raw"),
                       header=(PAYLOADS / "mp4header.raw").read_bytes())


def _karma_as(*names: str):
    def setup(ws: Path) -> None:
        for name in names:
            shutil.copy(KARMA, ws / name)
    return setup


def _max_sized_second_chapter(ws: Path) -> None:
    shutil.copy(KARMA, ws / "GOPR0042.MP4")  # HERO5, 854x480
    mp4_with_met_track(ws / "GP010042.MP4", real_payloads("hero7.raw")[:2], size=(848, 480))


def _chapters_with_a_stranger(ws: Path) -> None:
    """The short run rendered in GoPro chapters, its second chapter swapped for the clip (same
    size, codec and rate: only the chapters' tags tell)."""
    assert main(["render", str(ws / "short"), "-o", str(ws / "ch" / "GH010001.MP4"),
                 "--scale", "4", "--duration", "3", "--chapter-size", "30000", *Q]) == 0
    assert (ws / "ch" / "GH030001.MP4").is_file()
    shutil.copy(ws / "clip" / "video.mp4", ws / "ch" / "GH020001.MP4")


def _a_second_video_and_the_firsts_exposures(ws: Path) -> None:
    """clip/ as the first render (video.mp4, render.json) with an exposure.csv of 1/120 s, and
    another video b.mp4 in the same folder."""
    import av

    with av.open(str(ws / "clip" / "video.mp4")) as container:
        frames = container.streams.video[0].frames
    pd.DataFrame({"frame": range(frames), "exposure_s": [1 / 120] * frames}).to_csv(
        ws / "clip" / "exposure.csv", index=False)
    shutil.copy(ws / "clip" / "video.mp4", ws / "clip" / "b.mp4")


def _exposure_table(seconds: float):
    def setup(ws: Path) -> None:
        pd.DataFrame({"frame": range(200), "exposure_s": [seconds] * 200}).to_csv(
            ws / "exposures.csv", index=False)
    return setup


# --- checks ----------------------------------------------------------------------------------


def _counts_every_value(ws: Path, result) -> None:
    assert "509 per-frame values" in result.stdout and "510 frames" in result.stdout
    assert "GoPro HERO7 Black" in result.stdout and "GoPro GoPro" not in result.stdout


def _own_exposures(ws: Path, result) -> None:
    summary = json.loads((ws / "b.json").read_text())
    assert summary["timing"]["exposure_source"] == "calib.json"


def _b_named_by_its_video(ws: Path, result) -> None:
    assert json.loads((ws / "clip" / "b.render.json").read_text())["video"] == "b.mp4"
    assert json.loads((ws / "clip" / "render.json").read_text())["video"] == "video.mp4"


def _no_lights_left(ws: Path, result) -> None:
    assert not (ws / "t" / "lights.csv").exists()
    assert "heading" not in pd.read_csv(ws / "t" / "track.csv").columns


WARP = "gopro-hero10black-super-1920x1080@29970-no-eis"
OTHER_SIZE = "gopro-hero5black-linear-2704x1520@25000-no-eis"
B_RENDER = tuple(f"clip/b.{n}" for n in ("truth_px.csv", "camera.json", "grid.png",
                                         "render.json")) + ("clip/b.mp4",)

CASES = [
    # item 4: telemetry paired by time
    Case("info: a HERO7 file whose telemetry starts with the header (empty first group)",
         ["info", "GH010042.MP4", "--single-file"], 0, uses=(), setup=_hero7_clip,
         check=_counts_every_value,
         doc="509 exposures for 510 frames, each from its own payload (before: 479, one "
             "payload late)"),
    # item 6: renders sharing a folder
    Case("render: a second render into a folder holding another's files",
         ["render", "short", "-o", "clip/b.mp4", *QUICK], 0, "named by its video",
         uses=("short", "clip"), creates=B_RENDER, check=_b_named_by_its_video,
         doc="the first render's files untouched; the second's named b.*"),
    Case("track: b.mp4 beside the first video's exposure.csv",
         [*TRACK[:1], "clip/b.mp4", *TRACK[2:], "-o", "b.csv", *Q], 0,
         "exposure.csv.*belongs to video.mp4", uses=("clip",),
         setup=_a_second_video_and_the_firsts_exposures, creates=("b.csv", "b.json"),
         check=_own_exposures, doc="not used: the calibration's exposure, with a warning"),
    # item 10: chapters that do not belong together
    Case("info: a HERO5 GOPR0042.MP4 and an 848x480 GP010042.MP4",
         ["info", "GOPR0042.MP4"], 2, "GP010042.MP4 is not a chapter .*848x480", uses=(),
         setup=_max_sized_second_chapter),
    Case("info: a byte-identical copy as the next chapter",
         ["info", "GOPR0042.MP4"], 2, "GP010042.MP4 .*copy of GOPR0042.MP4", uses=(),
         setup=_karma_as("GOPR0042.MP4", "GP010042.MP4")),
    Case("track: a foreign video of the same size as a middle chapter",
         ["track", "ch/GH010001.MP4", "--calib", "clip/camera.json", "-o", "t.csv", *Q], 2,
         "GH020001.MP4 is not a chapter of the same recording", uses=("short", "clip"),
         setup=_chapters_with_a_stranger),
    # item 14: --camera checked
    Case("track: --camera an entry the database does not have",
         [*TRACK, "--camera", "nonexistent-entry", "-o", "t.csv", *Q], 2,
         "--camera 'nonexistent-entry' is not an entry", uses=("clip",)),
    Case("track: --camera a warp (SuperView) entry",
         [*TRACK, "--camera", WARP, "-o", "t.csv", *Q], 2, "warped image", uses=("clip",)),
    Case("track: --camera an entry of another size",
         [*TRACK, "--camera", OTHER_SIZE, "-o", "t.csv", *Q], 2,
         "2704x1520 profile and the calibration is 676x380", uses=("clip",)),
    # item 16 (this area's share)
    Case("render: --exposure 1/2, longer than a frame",
         ["render", "short", "-o", "v/v.mp4", "--exposure", "1/2", *QUICK], 2,
         "longer than a frame", uses=("short",)),
    Case("render: --exposure steps of which one is longer than a frame",
         ["render", "short", "-o", "v/v.mp4", "--exposure", "0:1/120,0.2:1/10", *QUICK], 2,
         "100.000 ms, longer than a frame", uses=("short",)),
    Case("track: --exposure-file of 0.5 s exposures",
         [*TRACK, "--exposure-file", "exposures.csv", "-o", "t.csv", *Q], 2,
         "longer than a frame", uses=("clip",), setup=_exposure_table(0.5)),
    Case("cameras: --fps inf", ["cameras", "--fps", "inf"], 2, "positive number", uses=()),
    Case("cameras: --fps nan", ["cameras", "--fps", "nan"], 2, "positive number", uses=()),
    Case("track: a single-LED re-run over a marker track's track.csv and lights.csv",
         [*TRACK, "-o", "t/track.csv", *Q], 0, uses=("clip",),
         setup=in_turn(write_text("t/track.csv", "frame,t,robot,x,y,heading\n"),
                       write_text("t/lights.csv", "frame,t,robot,light,u,v,x,y,flag\n")),
         creates=("t/track.json",), replaces=("t/track.csv", "t/lights.csv"),
         check=_no_lights_left, doc="the old lights.csv removed: nothing beside the track is "
                                     "another track's"),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case, run_matrix_case):
    run_matrix_case(case)
