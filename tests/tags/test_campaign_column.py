"""The ``tags`` column of CAMPAIGN.csv: a run tracked by its robot's tags (docs/tags.md).  The
rows are checked with the file, before any work: the tags file must be readable and name the
run's one robot, and the LED route's marker columns do not go with it."""

from __future__ import annotations

import json

import pytest

from vass.campaign.manifest import read_campaign
from vass_base.errors import InputError


def _tags(path, robots):
    tags = [{"id": 3 + k, "robot": name, "size": 0.10, "x": 0.0, "y": 0.0, "z": 0.30,
             "yaw": 0.0} for k, name in enumerate(robots)]
    tags.append({"id": 20, "floor": [0.0, 0.0, 0.0], "size": 0.15})
    path.write_text(json.dumps({"family": "tag36h11", "tags": tags}), encoding="utf-8")
    return path


def _campaign(tmp_path, rows):
    for name in ("video.mp4", "log.csv", "calib.json"):
        (tmp_path / name).write_bytes(b"")
    path = tmp_path / "CAMPAIGN.csv"
    path.write_text("\n".join(["name,video,log,calibration,tags,marker_height", *rows]) + "\n",
                    encoding="utf-8")
    return path


def test_a_tags_column_is_carried_to_the_run(tmp_path):
    one = _tags(tmp_path / "alpha.json", ["alpha"])
    path = _campaign(tmp_path, ["a,video.mp4,log.csv,calib.json,alpha.json,",
                                "b,video.mp4,log.csv,calib.json,,"])
    first, second = read_campaign(path, probe_videos=False).runs
    assert first.tags == str(one.resolve())
    assert second.tags is None


def test_a_tags_column_is_checked_with_the_row(tmp_path):
    _tags(tmp_path / "two.json", ["alpha", "beta"])
    _tags(tmp_path / "one.json", ["alpha"])
    (tmp_path / "bad.json").write_text("{", encoding="utf-8")
    path = _campaign(tmp_path, ["a,video.mp4,log.csv,calib.json,two.json,",
                                "b,video.mp4,log.csv,calib.json,one.json,0.3",
                                "c,video.mp4,log.csv,calib.json,bad.json,",
                                "d,video.mp4,log.csv,calib.json,none.json,"])
    with pytest.raises(InputError) as info:
        read_campaign(path, probe_videos=False)
    message = str(info.value)
    assert "line 2 (a): tags file 'two.json' names 2 robots (alpha, beta)" in message
    assert "line 3 (b): marker_height does not apply with a tags file" in message
    assert "line 4 (c): tags: " in message
    assert "line 5 (d): tags 'none.json' not found" in message
