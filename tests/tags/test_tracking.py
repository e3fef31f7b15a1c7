"""Tag tracking on the session's rendered arena (half size: 4 mm per pixel on the tags'
plane, a 10 cm tag about 25 px across)."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

from vass.tags import track_tags
from vass_base.tag_file import read_tag_file, tag_set_from_dict, tag_set_to_dict


def _errors(table: pd.DataFrame, truth: pd.DataFrame, robot: str) -> tuple[np.ndarray, ...]:
    rows = table[(table["robot"] == robot) & (table["flag"] == "ok")]
    true = truth[truth["robot"] == robot].set_index("frame").loc[rows["frame"]]
    t = rows["t"].to_numpy()
    ex = rows["x"].to_numpy() - np.interp(t, true["t"], true["x"])
    ey = rows["y"].to_numpy() - np.interp(t, true["t"], true["y"])
    et = rows["theta"].to_numpy() - np.interp(t, true["t"], true["theta"])
    return ex, ey, (et + np.pi) % (2 * np.pi) - np.pi, rows


def test_both_robots_in_every_frame_and_no_wrong_id(tag_clip, tag_track):
    table, tags = tag_track.table, tag_track.tags
    frames = table["frame"].nunique()
    assert frames == 30
    for robot in ("alpha", "beta"):
        assert (table.loc[table["robot"] == robot, "flag"] == "ok").all()
    named = {t.id for t in read_tag_file(tag_clip / "tags.json").tags}
    assert set(tags["tag"]) <= named  # nothing read as an id the scene does not hold
    assert set(tags.loc[tags["flag"] == "ok", "tag"]) == {3, 4}
    assert set(tags.loc[tags["flag"] == "floor", "tag"]) <= set(range(20, 26))


def test_pose_against_truth(tag_clip, tag_track):
    """Half size, 4 mm per pixel: the corners' ~0.15 px scatter gives ~0.3 mm per axis; 1 mm
    RMS fails if the corners were off by the AprilTag quad fit's 0.43 px (1.7 mm here).  The
    heading of one 25 px tag is noisy (a few mrad); its error must be what its sigma says
    (within 3x)."""
    truth = pd.read_csv(tag_clip / "truth_pose.csv")
    for robot in ("alpha", "beta"):
        ex, ey, et, rows = _errors(tag_track.table, truth, robot)
        assert np.sqrt(np.mean(ex ** 2 + ey ** 2)) < 1.0e-3
        assert abs(ex.mean()) < 0.6e-3 and abs(ey.mean()) < 0.6e-3
        assert np.sqrt(np.mean(et ** 2)) < 3.0 * rows["sigma_theta"].median()
        assert np.sqrt(np.mean(ex ** 2)) < 3.0 * rows["sigma_x"].median()


def test_row_time_is_the_corners_capture_time(tag_clip, tag_track):
    """The robot's row time is the mean of its corners' rows' mid-exposure (the truth's),
    within 0.1 ms (a few rows)."""
    truth = pd.read_csv(tag_clip / "truth_pose.csv")
    for robot in ("alpha", "beta"):
        rows = tag_track.table[tag_track.table["robot"] == robot]
        true = truth[truth["robot"] == robot].set_index("frame").loc[rows["frame"]]
        assert np.max(np.abs(rows["t"].to_numpy() - true["t"].to_numpy())) < 1e-4


@pytest.mark.parametrize(("field", "value"), [("size", 0.12), ("z", 0.0)])
def test_a_tag_not_as_the_file_says_is_never_a_pose(tag_clip, field, value):
    """A 10 cm tag said to be 12 cm, or on the floor instead of 0.3 m up (11 % larger on the
    floor plane from 3 m): its corners fail the size check, so alpha has no pose at all."""
    data = tag_set_to_dict(read_tag_file(tag_clip / "tags.json"))
    data["tags"][0][field] = value
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = track_tags(tag_clip / "video.mp4", tag_clip / "camera.json",
                            tag_set_from_dict(data), max_frames=5)
    alpha = result.table[result.table["robot"] == "alpha"]
    assert (alpha["flag"] == "missing").all()
    assert (result.tags.loc[result.tags["tag"] == 3, "flag"] == "implausible").all()
    assert any("'alpha' of the tags file was never seen" in str(w.message) for w in caught)
    assert (result.table.loc[result.table["robot"] == "beta", "flag"] == "ok").all()
