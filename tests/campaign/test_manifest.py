"""CAMPAIGN.csv is checked whole before any work: every error names its line and run."""

from __future__ import annotations

import json

import pytest

from vass.campaign.manifest import read_campaign
from vass.cli.main import main
from vass_base.errors import InputError


def _campaign(tmp_path, footage, rows: list[str], header="name,video,log,calibration,controller"):
    host = footage.clips["host"]
    text = "\n".join([header, *(r.format(v=host / "footage" / "video.mp4",
                                         log=host / "run" / "log.csv",
                                         cal=host / "footage" / "camera.json") for r in rows)])
    path = tmp_path / "campaign.csv"
    path.write_text(text + "\n", encoding="utf-8")
    return path


def test_a_good_campaign_reads_with_labels_paths_and_frames(footage):
    campaign = read_campaign(footage.campaign)
    assert campaign.label_columns == ("controller", "repetition")
    assert [r.name for r in campaign.runs] == ["host-1", "host-2", "st-1", "st-2"]
    first = campaign.runs[0]
    assert first.labels == {"controller": "host", "repetition": "1"}
    assert first.video == str((footage.clips["host"] / "footage" / "video.mp4").resolve())
    assert not first.calibration_is_grid and first.marker_height == 0.30
    render = json.loads((footage.clips["host"] / "footage" / "render.json").read_text())
    assert first.frames == render["frames"]


def test_every_bad_row_is_named_in_one_message(tmp_path, footage):
    path = _campaign(tmp_path, footage, [
        "a,{v},{log},{cal},host",
        "a,{v},{log},{cal},host",                 # line 3: duplicate name
        "b,missing.mp4,{log},{cal},host",         # line 4: no such video
        "../c,{v},{log},{cal},host",              # line 5: not a folder name
    ])
    with pytest.raises(InputError) as info:
        read_campaign(path)
    message = str(info.value)
    assert "\n" not in message
    assert "line 3 (a): name 'a' is already used on line 2" in message
    assert "line 4 (b): video 'missing.mp4' not found" in message
    assert "line 5 (../c): name '../c' cannot be a folder name" in message
    assert "line 2" not in message.split("already used")[0]  # the first 'a' is fine


def test_options_are_checked(tmp_path, footage):
    path = _campaign(tmp_path, footage, ["a,{v},{log},{cal},x,-0.1,abc,cam",
                                         "b,{v},{log},{cal},x,,,"],
                     header="name,video,log,calibration,label,marker_height,time_offset,camera")
    with pytest.raises(InputError) as info:
        read_campaign(path)
    message = str(info.value)
    assert "line 2 (a): camera 'cam' is for calibrating a grid image" in message
    assert "marker_height -0.1 must be >= 0 m" in message
    assert "time_offset 'abc' is not a number" in message
    assert "line 3" not in message


def test_a_calibration_of_another_size_is_refused_before_any_work(tmp_path, footage):
    calib = json.loads((footage.clips["host"] / "footage" / "camera.json").read_text())
    calib["image_size"] = [2704, 1520]
    other = tmp_path / "other.json"
    other.write_text(json.dumps(calib))
    path = _campaign(tmp_path, footage, [f"a,{{v}},{{log}},{other},host"])
    with pytest.raises(InputError, match=r"line 2 \(a\): calibration 'other.json' is for "
                                         r"2704x1520 images but the video is 676x380"):
        read_campaign(path)


@pytest.mark.parametrize("text, expected", [
    ("", "is empty"),
    ("name,video,log\n", "lacks the column(s) calibration"),
    ("name,video,log,calibration\n", "has no run"),
    ("name,video,log,calibration,name\nx,a,b,c,d\n", "repeats the column(s) name"),
    ("name,video,log,calibration\nx,a,b\n", "line 2 has 3 fields but the header has 4"),
    ("name,video,log,calibration,seconds\nx,a,b,c,1\n", "label column(s) seconds have the name"),
])
def test_malformed_files(tmp_path, text, expected):
    path = tmp_path / "campaign.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        read_campaign(path)
    assert expected in str(info.value)


def test_the_command_line_says_one_line_and_exits_2(tmp_path, footage, capsys):
    path = _campaign(tmp_path, footage, ["a,{v},nowhere.csv,{cal},host"])
    assert main(["batch", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("vass: error: campaign ")
    assert "line 2 (a): log 'nowhere.csv' not found" in err
    assert not (tmp_path / "out" / "runs").exists()  # nothing was started


def test_an_output_holding_the_inputs_is_refused(tmp_path, footage, capsys):
    import shutil

    shutil.copytree(footage.clips["host"], tmp_path / "out" / "runs" / "x")
    base = tmp_path / "out" / "runs" / "x"
    path = tmp_path / "campaign.csv"
    path.write_text("name,video,log,calibration\n"
                    f"a,{base}/footage/video.mp4,{base}/run/log.csv,{base}/footage/camera.json\n")
    assert main(["batch", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert "is inside the campaign's output" in capsys.readouterr().err


def _marker(path, robots):
    path.write_text(json.dumps({"robots": [
        {"name": name, "lights": [{"colour": front, "x": 0.125, "y": 0.0, "z": 0.3},
                                  {"colour": "blue", "x": -0.125, "y": 0.0, "z": 0.3}]}
        for name, front in robots]}), encoding="utf-8")
    return path


def test_a_marker_column_is_checked_with_the_row(tmp_path, footage):
    one = _marker(tmp_path / "one.json", [("alpha", "red")])
    two = _marker(tmp_path / "two.json", [("alpha", "red"), ("beta", "green")])
    (tmp_path / "bad.json").write_text("{robots", encoding="utf-8")
    path = _campaign(tmp_path, footage, [
        f"a,{{v}},{{log}},{{cal}},x,{one},",
        f"b,{{v}},{{log}},{{cal}},x,{two},",      # line 3: two robots, one log
        f"c,{{v}},{{log}},{{cal}},x,{one},0.3",   # line 4: a height beside the marker
        f"d,{{v}},{{log}},{{cal}},x,{tmp_path / 'bad.json'},",  # line 5: not JSON
    ], header="name,video,log,calibration,label,marker,marker_height")
    with pytest.raises(InputError) as info:
        read_campaign(path)
    message = str(info.value)
    assert "line 2" not in message
    assert "line 3 (b): marker file 'two.json' names 2 robots (alpha, beta)" in message
    assert "line 4 (c): marker_height does not apply with a marker file" in message
    assert "line 5 (d): marker: " in message and "not valid JSON" in message
    good = _campaign(tmp_path, footage, [f"a,{{v}},{{log}},{{cal}},x,{one},"],
                     header="name,video,log,calibration,label,marker,marker_height")
    assert read_campaign(good).runs[0].marker == str(one.resolve())
