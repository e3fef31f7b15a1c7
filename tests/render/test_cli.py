"""``vass render``: a small render end to end, and bad input as one line with status 2."""

import json
from pathlib import Path

import numpy as np
import pytest

from calib import Calibration
from sim.render import footage
from sim.render.frames import FrameComposer
from vass.cli.main import main

LENS = Path(__file__).resolve().parents[1] / "data" / "lens"  # HERO5 profiles, SOURCES.txt
QUICK = ["--scale", "4", "--duration", "0.4", "--quiet"]


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vass: error: "), err
    return err[0]


def test_quick_render_writes_the_video_and_its_truth(circle_run, tmp_path, capsys):
    out = tmp_path / "out" / "video.mp4"
    assert main(["render", str(circle_run), "-o", str(out), "--clock-offset", "0.25", *QUICK]) == 0
    for name in ("video.mp4", "truth_px.csv", "camera.json", "grid.png", "render.json"):
        assert (out.parent / name).is_file()
    record = json.loads((out.parent / "render.json").read_text())
    assert record["clock_offset_s"] == 0.25 and record["image_size"] == [676, 380]
    assert record["frames"] == 11  # 0.4 s of 30000/1001 fps, every row exposed in time
    assert record["options"]["encoder"]["maxrate"] == 60_000_000 // 16  # bits per pixel kept
    assert record["command_line"]["scale"] == 4
    # nothing but the outputs is left beside them (no temporary files)
    assert sorted(p.name for p in out.parent.iterdir()) == sorted(
        ["video.mp4", "truth_px.csv", "camera.json", "grid.png", "render.json"])


def test_a_gyroflow_profile_is_taken_as_it_comes_and_camera_json_round_trips(
        circle_run, tmp_path):
    profile = LENS / "GoPro_HERO5_Black_Linear_NO-EIS_16by9.json"
    out = tmp_path / "a" / "video.mp4"
    assert main(["render", str(circle_run), "--camera", str(profile), "-o", str(out),
                 *QUICK]) == 0
    first = Calibration.load(out.parent / "camera.json")
    k = json.loads(profile.read_text())["fisheye_params"]["camera_matrix"]
    assert first.intrinsics.fx == pytest.approx(k[0][0] / 4)
    assert first.intrinsics.cx == pytest.approx((k[0][2] + 0.5) / 4 - 0.5)
    # a camera.json as --camera keeps its pose (and here its 1/4 scale is applied again, so
    # give it at scale 1)
    again = tmp_path / "b" / "video.mp4"
    assert main(["render", str(circle_run), "--camera", str(out.parent / "camera.json"),
                 "--duration", "0.2", "--quiet", "-o", str(again)]) == 0
    second = Calibration.load(again.parent / "camera.json")
    assert np.allclose(second.camera.pose.rotation, first.camera.pose.rotation)
    assert second.image_size == first.image_size


@pytest.mark.parametrize("case", ["no-folder", "no-truth", "bad-columns", "bad-camera-json",
                                  "not-a-camera", "unwritable", "not-mp4", "bad-occlusion",
                                  "bad-fps"])
def test_bad_input_is_one_line_status_2_and_writes_nothing(case, circle_run, tmp_path, capsys):
    run, camera = str(circle_run), "gopro-hero5-linear-2.7k"
    out = tmp_path / "out" / "video.mp4"
    extra = []
    if case == "no-folder":
        run = str(tmp_path / "missing")
    elif case == "no-truth":
        (tmp_path / "empty").mkdir()
        run = str(tmp_path / "empty")
    elif case == "bad-columns":
        (tmp_path / "cols").mkdir()
        (tmp_path / "cols" / "truth.csv").write_text("t,x,y\n0,0,0\n1,0,0\n")
        run = str(tmp_path / "cols")
    elif case == "bad-camera-json":
        (tmp_path / "cam.json").write_text("{not json")
        camera = str(tmp_path / "cam.json")
    elif case == "not-a-camera":
        (tmp_path / "cam.json").write_text('{"hello": 1}')
        camera = str(tmp_path / "cam.json")
    elif case == "unwritable":
        (tmp_path / "file").write_text("a file, not a folder")
        out = tmp_path / "file" / "video.mp4"
    elif case == "not-mp4":
        out = tmp_path / "out" / "video.avi"
    elif case == "bad-occlusion":
        extra = ["--occlude", "five:six"]
    elif case == "bad-fps":
        extra = ["--fps", "fast"]
    code = main(["render", run, "--camera", camera, "-o", str(out), *extra, *QUICK])
    assert code == 2
    message = _one_line_error(capsys)
    assert "Traceback" not in message
    assert not out.exists()
    if out.parent.is_dir():
        assert not any(out.parent.iterdir())


def test_a_render_that_fails_midway_leaves_no_half_written_video(circle_run, tmp_path,
                                                                 monkeypatch, gopro_camera):
    original = FrameComposer.compose_planes

    def failing(self, frame, *planes):
        if frame == 3:  # on the composing thread: the error must reach the caller
            raise RuntimeError("disk on fire")
        original(self, frame, *planes)

    monkeypatch.setattr(FrameComposer, "compose_planes", failing)
    from sim.render.placement import crop_camera

    camera = crop_camera(gopro_camera, 1000, 500, 320, 240)
    out = tmp_path / "x" / "video.mp4"
    with pytest.raises(RuntimeError, match="disk on fire"):
        footage.render_run(circle_run, out, camera,
                           footage.RenderOptions(duration=1.0))
    assert not any(out.parent.iterdir())  # neither the video nor its temporary file
