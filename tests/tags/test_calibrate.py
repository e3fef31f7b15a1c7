"""Calibration from the floor tags of the session's arena."""

from __future__ import annotations

import numpy as np
import pytest

from calib.calibration import Calibration
from vass.tags.calibrate import calibrate_tags
from vass_base.errors import InputError
from vass_base.tag_file import read_tag_file, tag_set_from_dict, tag_set_to_dict


def _plane_errors(calibration: Calibration, truth: Calibration, height: float) -> np.ndarray:
    """Errors (m) of the calibration's floor positions on the plane ``height`` over the
    floor rectangle the tags span (no realignment: the tags define the floor frame)."""
    x, y = np.meshgrid(np.linspace(-1.0, 0.8, 10), np.linspace(-1.0, 0.8, 10))
    xyz = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, height)])
    uv = truth.to_pixel(xyz)
    return np.linalg.norm(calibration.to_floor(uv, height) - xyz[:, :2], axis=1)


def test_pose_from_the_floor_tags(tag_clip):
    """With the lens known (the true camera's intrinsics), the pose from the floor tags puts
    the floor and the tags' plane 0.3 m up within 1.5 mm RMS at half size (corners' 0.2 px
    scatter on 4 mm pixels, 20 corners)."""
    truth = Calibration.load(tag_clip / "camera.json")
    from calib.grid import FitConfig

    calibration, found = calibrate_tags(tag_clip / "floor.png", tag_clip / "tags.json",
                                        camera=str(tag_clip / "camera.json"),
                                        fit=FitConfig(refine=()))
    assert len(found["used"]) >= 5
    for height in (0.0, 0.3):
        assert np.sqrt(np.mean(_plane_errors(calibration, truth, height) ** 2)) < 1.5e-3
    assert calibration.fit["tags"]["used"] == sorted(calibration.fit["tags"]["used"])


def test_two_tags_fix_the_pose_only(tag_clip):
    data = tag_set_to_dict(read_tag_file(tag_clip / "tags.json"))
    data["tags"] = [t for t in data["tags"] if t["id"] in (3, 20, 22)]
    calibration, found = calibrate_tags(tag_clip / "floor.png", tag_set_from_dict(data),
                                        camera=str(tag_clip / "camera.json"))
    assert "the pose only" in found["said"]
    assert calibration.fit["refined"] == ["pose"]
    truth = Calibration.load(tag_clip / "camera.json")
    assert abs(calibration.camera.pose.height - truth.camera.pose.height) < 0.02


def test_one_floor_tag_is_refused(tag_clip):
    data = tag_set_to_dict(read_tag_file(tag_clip / "tags.json"))
    data["tags"] = [t for t in data["tags"] if t["id"] in (3, 20)]
    with pytest.raises(InputError, match="at least 2"):
        calibrate_tags(tag_clip / "floor.png", tag_set_from_dict(data))
