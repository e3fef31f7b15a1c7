"""``tags.json``: the contract's example reads; each mistake is one clear refusal."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vass_base.errors import InputError
from vass_base.tag_file import read_tag_file, tag_set_from_dict, tag_set_to_dict

EXAMPLE = {"family": "tag36h11", "tags": [
    {"id": 3, "robot": "alpha", "size": 0.10, "x": 0.0, "y": 0.0, "z": 0.30, "yaw": 0.0},
    {"id": 20, "floor": [1.0, 0.5, 0.3], "size": 0.15}]}


def test_the_contract_example_reads_and_round_trips(tmp_path):
    path = tmp_path / "tags.json"
    path.write_text(json.dumps(EXAMPLE))
    tags = read_tag_file(path)
    assert tags.robots == ("alpha",)
    assert [t.id for t in tags.floor_tags] == [20]
    floor = tags.by_id()[20]
    assert (floor.x, floor.y, floor.yaw, floor.z) == (1.0, 0.5, 0.3, 0.0)
    assert tag_set_to_dict(tags) == EXAMPLE


def test_corners_follow_the_aruco_frame():
    """Top-left, top-right, bottom-right, bottom-left at (-s/2, s/2) ... (-s/2, -s/2); a floor
    tag at yaw pi/2 turns them a quarter turn counter-clockwise about its centre."""
    tags = tag_set_from_dict(EXAMPLE)
    robot = tags.by_id()[3]
    assert np.allclose(robot.corners_in_parent(), [(-0.05, 0.05), (0.05, 0.05),
                                                   (0.05, -0.05), (-0.05, -0.05)])
    turned = tag_set_from_dict({"tags": [{"id": 1, "floor": [1.0, 2.0, 1.5707963267948966],
                                          "size": 0.2}]}).tags[0]
    assert np.allclose(turned.corners_in_parent()[0], (1.0 - 0.1, 2.0 - 0.1))


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d["tags"].append(dict(d["tags"][0], robot="beta")), "names tag id 3 twice"),
    (lambda d: d["tags"][1].pop("floor"), "needs exactly one of robot"),
    (lambda d: d["tags"][0].update(size=10), "looks like centimetres"),
    (lambda d: d["tags"][0].update(size=0.005), "not a printable tag's edge"),
    (lambda d: d["tags"][0].update(floor=[0, 0, 0]), "needs exactly one of robot"),
    (lambda d: d["tags"][0].update(id=587), "not a whole number 0 to 586"),
    (lambda d: d["tags"][0].update(robot="../x"), "must be letters"),
    (lambda d: d["tags"][0].pop("z"), "needs x, y, z"),
    (lambda d: d["tags"][1].update(floor=[0, "a", 0]), "floor y must be a finite number"),
    (lambda d: d.update(tags=[]), "no 'tags' list"),
])
def test_mistakes_are_refused(edit, message):
    data = json.loads(json.dumps(EXAMPLE))
    edit(data)
    with pytest.raises(InputError, match=message):
        tag_set_from_dict(data)
