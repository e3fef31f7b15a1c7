"""The bad-input matrix of the tag route (issue 23): ``tags.json`` mistakes, tags asked of a
video that shows none, and options of the LED route given with ``--tags``.

The cases use the session's dark-room ``clip`` (an LED, no tag) and lit ``grid`` (tape, no
tag): the tags file is read and checked before any frame, and a video without tags is the
case to refuse.
"""

from __future__ import annotations

import json

import pytest
from helpers.matrix import CALIBRATE, TRACK, Case, Q, write_text

#: A valid tags file: one robot tag and two floor tags.
TAGS = {"family": "tag36h11", "tags": [
    {"id": 3, "robot": "alpha", "size": 0.10, "x": 0.0, "y": 0.0, "z": 0.30, "yaw": 0.0},
    {"id": 20, "floor": [0.0, 0.0, 0.0], "size": 0.15},
    {"id": 21, "floor": [1.0, 0.0, 0.0], "size": 0.15}]}


def _tags(edit) -> str:
    data = json.loads(json.dumps(TAGS))
    edit(data)
    return json.dumps(data)


def _twice(data: dict) -> None:
    data["tags"].append({"id": 3, "robot": "beta", "size": 0.10, "x": 0.0, "y": 0.0,
                         "z": 0.30})


def _no_floor_place(data: dict) -> None:
    del data["tags"][1]["floor"]


def _cm(data: dict) -> None:
    data["tags"][0]["size"] = 10


def _floor_short(data: dict) -> None:
    data["tags"][1]["floor"] = [0.0, 0.0]


def _height_cm(data: dict) -> None:
    data["tags"][0]["z"] = 30


def _only_floor(data: dict) -> None:
    data["tags"] = data["tags"][1:]


def _family(data: dict) -> None:
    data["family"] = "tag25h9"


TRACK_TAGS = [*TRACK, "-o", "t.csv", "--tags", "tags.json", *Q]

CASES = [
    Case("track --tags: an id named twice", TRACK_TAGS, 2, "names tag id 3 twice",
         uses=("clip",), setup=write_text("tags.json", _tags(_twice))),
    Case("track --tags: a floor tag without coordinates", TRACK_TAGS, 2,
         "needs exactly one of robot .* or floor", uses=("clip",),
         setup=write_text("tags.json", _tags(_no_floor_place))),
    Case("track --tags: floor [x, y] without yaw", TRACK_TAGS, 2,
         r"floor must be \[x, y, yaw\]", uses=("clip",),
         setup=write_text("tags.json", _tags(_floor_short))),
    Case("track --tags: a size in cm", TRACK_TAGS, 2, "size 10 looks like centimetres",
         uses=("clip",), setup=write_text("tags.json", _tags(_cm))),
    Case("track --tags: a height in cm", TRACK_TAGS, 2, "z = 30 m is not a height",
         uses=("clip",), setup=write_text("tags.json", _tags(_height_cm))),
    Case("track --tags: only floor tags", TRACK_TAGS, 2, "names no robot's tag",
         uses=("clip",), setup=write_text("tags.json", _tags(_only_floor))),
    Case("track --tags: a family vass does not detect", TRACK_TAGS, 2,
         "family 'tag25h9' is not one vass detects", uses=("clip",),
         setup=write_text("tags.json", _tags(_family))),
    Case("track --tags: not JSON", TRACK_TAGS, 2, "not valid JSON", uses=("clip",),
         setup=write_text("tags.json", "{tags: 3")),
    Case("track --tags: a video where no named tag is ever seen", TRACK_TAGS, 2,
         r"no tag of the tags file \(ids 3, 20, 21\) was seen in the first .* s", uses=("clip",),
         setup=write_text("tags.json", json.dumps(TAGS))),
    Case("track --tags with --marker", [*TRACK_TAGS, "--marker", "m.json"], 2,
         "--marker is for tracking lights", uses=("clip",),
         setup=write_text("tags.json", json.dumps(TAGS))),
    Case("track --tags: -o is the tags file", [*TRACK, "-o", "tags.json", "--tags", "tags.json",
                                               *Q], 2, "destroy an input", uses=("clip",),
         setup=write_text("tags.json", json.dumps(TAGS))),
    Case("calibrate --tags: an image without floor tags",
         [*CALIBRATE, "--tags", "tags.json", "-o", "c.json", *Q], 2,
         "0 floor tag.* found .* at least 2 floor tags", uses=("grid",),
         setup=write_text("tags.json", json.dumps(TAGS))),
    Case("calibrate --tags: one floor tag in the file",
         [*CALIBRATE, "--tags", "tags.json", "-o", "c.json", *Q], 2,
         "has 1 floor tag.* needs at least 2", uses=("grid",),
         setup=write_text("tags.json", _tags(lambda d: d["tags"].pop()))),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case, run_matrix_case):
    run_matrix_case(case)
