"""``vass track`` on the command line: outputs, one-line errors, status codes, atomic files."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd
import pytest
from helpers.cli import run_vass
from helpers.synthetic import camera, encode

from vass.cli.main import main
from vass.tracking import TRACK_COLUMNS


@pytest.fixture(scope="module")
def calib_file(default_clip, tmp_path_factory):
    return default_clip.scene.calibration.save(tmp_path_factory.mktemp("cal") / "calib.json")


def _error_line(stderr: str) -> str:
    lines = [line for line in stderr.strip().splitlines() if line]
    assert len(lines) == 1, stderr
    assert lines[0].startswith("vass: error: ") and "Traceback" not in stderr
    return lines[0]


def test_track_writes_the_csv_action_shots_and_tum(default_clip, calib_file, tmp_path, capsys):
    out = tmp_path / "track.csv"
    t = default_clip.truth.t.to_numpy()
    xy = default_clip.scene.path(t)
    log = tmp_path / "log.csv"
    pd.DataFrame({"t": t, "x_r": xy[:, 0], "y_r": xy[:, 1], "phase": 1}).to_csv(log,
                                                                                index=False)
    status = main(["track", str(default_clip.path), "--calib", str(calib_file), "-o", str(out),
                   "--action-shot", str(tmp_path / "shot.png"), "--strobe",
                   str(tmp_path / "strobe.png"), "--strobe-every", "15", "--log", str(log),
                   "--clock-offset", str(default_clip.time_shift), "--tum",
                   str(tmp_path / "track.tum")])
    assert status == 0
    table = pd.read_csv(out)
    assert list(table.columns[: len(TRACK_COLUMNS)]) == list(TRACK_COLUMNS)
    assert len(table) == 90 and set(table.flag) == {"ok", "missing"}
    assert table.loc[table.flag == "missing", "x"].isna().all()
    tum = np.loadtxt(tmp_path / "track.tum")
    assert tum.shape == ((table.flag == "ok").sum(), 8)
    assert np.allclose(tum[:, 1:3], table.loc[table.flag == "ok", ["x", "y"]], atol=1e-6)
    for name in ("shot.png", "strobe.png"):
        assert cv2.imread(str(tmp_path / name)) is not None
    summary = capsys.readouterr().out  # summaries go to stdout, messages to stderr
    assert "84 ok, 6 missing" in summary


def test_help_explains_the_outputs(capfd):
    # in-process; tests/reliability/test_processes.py runs the real command as a subprocess
    result = run_vass(capfd, "track", "--help")
    assert result.returncode == 0
    for words in ("rolling-shutter", "--marker-height", "--action-shot", "--strobe",
                  "--alignment", "missing, ambiguous"):
        assert words in result.stdout


def test_not_a_video_is_status_2_and_writes_nothing(calib_file, tmp_path, capsys):
    fake = tmp_path / "video.mp4"
    fake.write_text("not a video\n")
    out = tmp_path / "track.csv"
    assert main(["track", str(fake), "--calib", str(calib_file), "-o", str(out)]) == 2
    assert "cannot read" in _error_line(capsys.readouterr().err)
    assert not out.exists() and not list(tmp_path.glob(".track*"))


def test_all_dark_video_is_status_2_and_keeps_an_old_csv(tmp_path, capsys):
    frames = [np.full((360, 640), 16, np.uint8) for _ in range(8)]
    dark = encode(frames, tmp_path / "dark.mp4")
    calib = camera().save(tmp_path / "calib.json")
    out = tmp_path / "track.csv"
    out.write_text("an earlier result\n")
    assert main(["track", str(dark), "--calib", str(calib), "-o", str(out), "--quiet"]) == 2
    assert "no LED found" in _error_line(capsys.readouterr().err)
    assert out.read_text() == "an earlier result\n"  # untouched: nothing half-written


def test_calibration_of_another_size_is_status_2(default_clip, tmp_path, capsys):
    calib = camera(width=1280, height=720).save(tmp_path / "big.json")
    status = main(["track", str(default_clip.path), "--calib", str(calib), "-o",
                   str(tmp_path / "t.csv"), "--quiet"])
    assert status == 2
    assert "1280x720" in _error_line(capsys.readouterr().err)


def test_missing_calibration_is_status_2(default_clip, tmp_path, capsys):
    status = main(["track", str(default_clip.path), "--calib", str(tmp_path / "none.json"),
                   "-o", str(tmp_path / "t.csv")])
    assert status == 2
    assert "vass calibrate" in _error_line(capsys.readouterr().err)


def test_truncated_video_warns_and_keeps_what_was_tracked(default_clip, calib_file, tmp_path,
                                                          capsys):
    import json

    data = default_clip.path.read_bytes()
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(data[: len(data) // 2])
    out = tmp_path / "track.csv"
    # exit status 3: finished, with frames lost (a script can tell it from a complete run)
    assert main(["track", str(cut), "--calib", str(calib_file), "-o", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert err.startswith("vass: warning: ") and "decoding stopped after" in err
    table = pd.read_csv(out)
    assert 0 < len(table) < 90
    described = json.loads((tmp_path / "track.json").read_text())
    assert described["status"] == "frames_lost"
    assert described["frames_lost"] == 90 - len(table)


def test_bad_option_values_are_one_line_errors(default_clip, calib_file, tmp_path, capsys):
    base = ["track", str(default_clip.path), "--calib", str(calib_file), "-o",
            str(tmp_path / "t.csv")]
    assert main([*base, "--strobe-every", "0"]) == 2
    assert "--strobe-every" in _error_line(capsys.readouterr().err)
    assert main([*base, "--alignment", "a.json"]) == 2
    assert "give --log" in _error_line(capsys.readouterr().err)
    with pytest.raises(SystemExit) as exit_info:  # argparse's own check exits
        main([*base, "--centroid", "median"])
    assert exit_info.value.code == 2
    assert "invalid choice" in _error_line(capsys.readouterr().err)


def test_ctrl_c_writes_the_rows_done_and_exits_130(default_clip, calib_file, tmp_path,
                                                   monkeypatch, capsys):
    from vass.actionshot import TrailRecorder

    original = TrailRecorder.add

    def add(self, index, luma, spot):
        if index == 25:
            raise KeyboardInterrupt
        original(self, index, luma, spot)

    monkeypatch.setattr(TrailRecorder, "add", add)
    out = tmp_path / "track.csv"
    status = main(["track", str(default_clip.path), "--calib", str(calib_file), "-o", str(out),
                   "--action-shot", str(tmp_path / "shot.png"), "--quiet"])
    assert status == 130
    assert "interrupted" in capsys.readouterr().err
    # the rows done go to a name that cannot pass for the complete track
    assert not out.exists()
    assert len(pd.read_csv(tmp_path / "track.partial.csv")) == 26
    assert not (tmp_path / "shot.png").exists()


@pytest.mark.parametrize("flag", [None, "--no-background"])
def test_a_grid_png_beside_the_video_is_used_visibly_or_refused(default_clip, calib_file,
                                                                tmp_path, capsys, flag):
    import shutil

    video = tmp_path / "video.mp4"
    shutil.copy(default_clip.path, video)
    width, height = default_clip.scene.calibration.image_size
    cv2.imwrite(str(tmp_path / "grid.png"), np.full((height, width), 200, np.uint8))
    status = main(["track", str(video), "--calib", str(calib_file), "-o",
                   str(tmp_path / "track.csv"), "--action-shot", str(tmp_path / "shot.png"),
                   *([flag] if flag else [])])
    assert status == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if "grid.png" in line]
    # a note, not a warning: nothing is wrong (and --quiet hides it)
    expected = [] if flag else [f"vass: note: {str(tmp_path / 'grid.png')!r} beside the video "
                                "is drawn under the action shots (--background chooses another, "
                                "--no-background none)"]
    assert lines == expected
