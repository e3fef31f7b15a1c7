"""marker.json: what a tracker can rely on, and one-line refusals of what it cannot use."""

from __future__ import annotations

import json

import pytest

from vass.markers import marker_set_from_dict, read_marker_file
from vass_base.errors import InputError

TWO_ROBOTS = {"robots": [
    {"name": "alpha", "lights": [{"colour": "red", "x": 0.12, "y": 0.0, "z": 0.30},
                                 {"colour": "blue", "x": -0.13, "y": 0.0, "z": 0.30}]},
    {"name": "beta", "lights": [{"size": "large", "x": 0.10, "y": 0.0, "z": 0.35},
                                {"size": "small", "x": -0.10, "y": 0.02, "z": 0.25}]}]}


def test_the_contracts_example_reads(tmp_path):
    path = tmp_path / "marker.json"
    path.write_text(json.dumps(TWO_ROBOTS))
    markers = read_marker_file(path)
    assert [r.name for r in markers.robots] == ["alpha", "beta"]
    alpha = markers.robots[0]
    assert alpha.has_heading and alpha.lights[0].colour == "red" and alpha.lights[1].x == -0.13
    assert markers.robots[1].lights[1].kind == "small light"
    assert not markers.identical_markers


def test_identical_markers_are_recognised():
    same = {"robots": [{"name": n, "lights": TWO_ROBOTS["robots"][0]["lights"]}
                       for n in ("alpha", "beta")]}
    assert marker_set_from_dict(same).identical_markers


def _robot(**light_changes):
    lights = [dict(light) for light in TWO_ROBOTS["robots"][0]["lights"]]
    lights[0].update(light_changes)
    lights[0] = {k: v for k, v in lights[0].items() if v is not None}
    return {"robots": [{"name": "alpha", "lights": lights}]}


@pytest.mark.parametrize("data, message", [
    ({}, "no 'robots' list"),
    ({"robots": []}, "no 'robots' list"),
    ({"robots": [{"lights": []}]}, "has no name"),
    ({"robots": [{"name": "a", "lights": []}]}, "has no lights"),
    ({"robots": [{"name": "a", "lights": [{"colour": "red", "x": 0, "y": 0, "z": 0.3}]},
                 {"name": "a", "lights": [{"colour": "red", "x": 0, "y": 0, "z": 0.3}]}]},
     "two robots are named 'a'"),
    (_robot(colour="purple"), "colour 'purple' is not one of"),
    (_robot(size="large"), "exactly one of colour"),
    (_robot(colour=None), "exactly one of colour"),
    (_robot(z=30.0), "not a height above the floor"),
    (_robot(x=float("nan")), "finite"),
    (_robot(x="front"), "needs numbers x, y, z"),
    (_robot(colour="blue"), "two blue lights"),
    (_robot(x=-0.12), "cm apart"),
])
def test_what_a_tracker_cannot_use_is_refused_in_one_line(data, message):
    with pytest.raises(InputError, match=message) as info:
        marker_set_from_dict(data)
    assert "\n" not in str(info.value)


def test_unreadable_files_are_one_line_errors(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_marker_file(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text("{robots: [")
    with pytest.raises(InputError, match="not valid JSON"):
        read_marker_file(tmp_path / "bad.json")


def test_declared_companions_are_read_checked_and_written_back():
    from vass_base.marker_file import marker_set_to_dict

    robot = {"name": "a", "lights": [{"colour": "red", "x": 0.1, "y": 0.0, "z": 0.3},
                                     {"colour": "blue", "x": -0.1, "y": 0.0, "z": 0.3}],
             "companions": [{"x": -0.115, "y": 0.01, "z": 0.3, "colour": "blue"}]}
    markers = marker_set_from_dict({"robots": [robot]})
    assert markers.robots[0].companions == ((-0.115, 0.01, 0.3),)
    back = marker_set_to_dict(markers)
    assert back["robots"][0]["companions"] == [{"x": -0.115, "y": 0.01, "z": 0.3}]
    # A file without companions writes none back (as before).
    del robot["companions"]
    assert "companions" not in marker_set_to_dict(marker_set_from_dict({"robots": [robot]}))[
        "robots"][0]
    for bad, message in (({"x": 0.0, "y": 0.0}, "x, y, z"), ("led", "not an object"),
                         ({"x": 0, "y": 0, "z": 30}, "height"),
                         ({"x": 0, "y": 0, "z": 0.3, "colour": "pink"}, "colour")):
        with pytest.raises(InputError, match=message):
            marker_set_from_dict({"robots": [{**robot, "companions": [bad]}]})
    with pytest.raises(InputError, match="list"):
        marker_set_from_dict({"robots": [{**robot, "companions": {"x": 0}}]})
