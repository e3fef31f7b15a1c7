"""The bad-input matrix of stabilised recordings (issue 20, item 5) and of ``vass calibrate
--after`` (item 4's calibrate half).

A recording whose GoPro telemetry says electronic stabilisation is on (the real HERO7 Black MP4
header: ``EISE Y``, ``EISA HS EIS``, beside real HERO7 payloads; :mod:`helpers.stabilised_files`)
is refused by ``vass track`` and ``vass calibrate`` with one line saying to film with
stabilisation off; with ``--allow-stabilised`` the results say ``reliable: false`` with the
reason, and the calibration's note is inherited by the track, the track's by the alignment.

The inputs are built once per session from the world's clip (its video packets, not
re-encoded, with the telemetry) and its full-size lit grid (a few frames of it as video).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import pytest
from helpers.matrix import Case, Q, reliable
from helpers.stabilised_files import grid_video, remux_with_met

from vass.cli.main import main

_BUILT: dict[str, Path] = {}
STAB_VIDEO = "stab/GH010042.MP4"
GRID_VIDEO = "gv/GH010043.MP4"
REFUSED = "stabilisation on.*film again with stabilisation off.*--allow-stabilised"
NOTE = "filmed with electronic stabilisation on"
# the renderer's camera, as in the world's calibration cases: the telemetry's HERO7 profile is
# another lens than the one rendered
CAMERA = ["--camera", "gopro-hero5-linear-2.7k"]


@pytest.fixture(scope="module", autouse=True)
def stabilised_inputs(world, tmp_path_factory):
    """The stabilised clip, a stabilised grid video, the clip tracked with
    --allow-stabilised and the grid video calibrated with it."""
    root = tmp_path_factory.mktemp("stabilised")
    remux_with_met(world / "clip" / "video.mp4", root / STAB_VIDEO)
    image = cv2.imread(str(world / "grid" / "grid.png"))[:, :, ::-1]
    grid_video(image, root / GRID_VIDEO)
    assert main(["track", str(root / STAB_VIDEO), "--calib", str(world / "clip" / "camera.json"),
                 "-o", str(root / "stab" / "track.csv"), "--allow-stabilised", *Q]) == 0
    assert main(["calibrate", str(root / GRID_VIDEO), "-o", str(root / "gv" / "calib.json"),
                 *CAMERA, "--no-plot", "--allow-stabilised", *Q]) == 0
    _BUILT["root"] = root
    yield root
    _BUILT.clear()


def _copy(*names: str):
    def setup(ws: Path) -> None:
        for name in names:
            (ws / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(_BUILT["root"] / name, ws / name)
    return setup


def _clip_calibration_marked_as_the_stabilised_one(ws: Path) -> None:
    """The clip's camera.json with the fields vass calibrate --allow-stabilised wrote in the
    stabilised grid video's calib.json (that one is 2704x1520, the clip 676x380)."""
    made = json.loads((_BUILT["root"] / "gv" / "calib.json").read_text())
    camera = json.loads((ws / "clip" / "camera.json").read_text())
    camera.update({k: made[k] for k in ("reliable", "reliability_notes")})
    (ws / "marked.json").write_text(json.dumps(camera))


def _unreliable_json(name: str, note: str):
    def check(ws: Path, result) -> None:
        data = json.loads((ws / name).read_text())
        assert data["reliable"] is False
        assert any(note in n for n in data["reliability_notes"]), data["reliability_notes"]
        assert any(line.startswith("vass: warning: unreliable: ") and note in line
                   for line in result.stderr.splitlines()), result.stderr
    return check


CASES = [
    Case("track: a GoPro video whose telemetry says HyperSmooth is on",
         ["track", STAB_VIDEO, "--calib", "clip/camera.json", "-o", "t.csv", *Q], 2, REFUSED,
         uses=("clip",), setup=_copy(STAB_VIDEO),
         doc="the real HERO7 header's EISE Y / EISA HS EIS: each frame warped"),
    Case("track: the same with --allow-stabilised",
         ["track", STAB_VIDEO, "--calib", "clip/camera.json", "-o", "t.csv",
          "--allow-stabilised", *Q], 0, NOTE, uses=("clip",), setup=_copy(STAB_VIDEO),
         creates=("t.csv", "t.json"), check=_unreliable_json("t.json", NOTE),
         doc="tracked; track.json says reliable: false with the reason"),
    Case("calibrate: a grid video whose telemetry says HyperSmooth is on",
         ["calibrate", GRID_VIDEO, "-o", "calib.json", *CAMERA, *Q], 2, REFUSED, uses=(),
         setup=_copy(GRID_VIDEO)),
    Case("calibrate: the same with --allow-stabilised",
         ["calibrate", GRID_VIDEO, "-o", "calib.json", *CAMERA, "--no-plot",
          "--allow-stabilised", *Q], 0, NOTE, uses=(), setup=_copy(GRID_VIDEO),
         creates=("calib.json",), check=_unreliable_json("calib.json", NOTE),
         doc="calib.json says reliable: false with the reason"),
    Case("track: a steady video with a calibration made from a stabilised one",
         ["track", "clip/video.mp4", "--calib", "marked.json", "-o", "t.csv", *Q], 0,
         "the calibration: .*" + NOTE, uses=("clip",),
         setup=_clip_calibration_marked_as_the_stabilised_one, creates=("t.csv", "t.json"),
         check=_unreliable_json("t.json", "the calibration: "),
         doc="the calibration's note inherited by track.json"),
    Case("align: a track made from a stabilised video",
         ["align", "stab/track.csv", "short/log.csv", "--no-figures", "--bag", "none",
          "--time-offset", "0.3", "-o", "rep", *Q], 0, "the track: .*" + NOTE,
         uses=("short",), setup=_copy("stab/track.csv", "stab/track.json"),
         creates=("rep/alignment.json", "rep/aligned.csv", "rep/camera.tum",
                  "rep/log_aligned.tum"),
         check=reliable(False, "the track: " + Path(STAB_VIDEO).name),
         doc="track.json's note carried into alignment.json"),
]


def _unmoved(ws: Path, result) -> None:
    motion = json.loads((ws / "calib.json").read_text())["camera_motion"]
    # the same pixels fitted twice by the same deterministic fit: the same pose
    assert motion["rotation_mrad"] < 1e-6 and motion["significant"] is False
    assert "camera moved" not in result.stderr


AFTER = ["calibrate", "grid/grid.png", "-o", "calib.json", *CAMERA, "--no-plot", *Q]
CASES += [
    Case("calibrate: --after a file that is not there", [*AFTER, "--after", "nothere.png"], 2,
         "--after 'nothere.png' is not a file", uses=("grid",)),
    Case("calibrate: --after and --after-last", [*AFTER, "--after", "grid/grid.png",
                                                 "--after-last"], 2, "give one of them",
         uses=("grid",)),
    Case("calibrate: --after-last on an image", [*AFTER, "--after-last"], 2,
         "--after-last takes the last lit frames of a video", uses=("grid",)),
    Case("calibrate: --after a grid of another size",
         [*AFTER, "--after", "clip/grid.png"], 2, "--after grid grid.png is 676x380 and the "
         "calibration's is 2704x1520", uses=("grid", "clip"),
         doc="refused after the first grid's fit, nothing written"),
    Case("calibrate: --after a grid video with HyperSmooth on",
         [*AFTER, "--after", GRID_VIDEO], 2, REFUSED, uses=("grid",), setup=_copy(GRID_VIDEO)),
    Case("calibrate: --after the same grid (camera unmoved)",
         [*AFTER, "--after", "grid/grid.png"], 0, uses=("grid",), creates=("calib.json",),
         check=_unmoved,
         doc="camera_motion in calib.json: 0 mrad, not significant, no warning"),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case, run_matrix_case):
    run_matrix_case(case)
