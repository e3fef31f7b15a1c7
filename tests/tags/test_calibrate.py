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


@pytest.mark.parametrize("mirror", [1.0, -1.0])
def test_a_grid_lattice_is_laid_on_its_intersections_in_the_tags_frame(mirror):
    """Intersections 0.2 m apart, turned by 0.4 rad, moved and (or not) mirrored against the
    detector's indices, 0.3 mm of noise: the lattice is put back to within the noise."""
    from vass.tags.calibrate import grid_in_tag_frame

    i, j = np.meshgrid(np.arange(8), np.arange(5))
    indices = np.column_stack([i.ravel(), j.ravel()])
    c, s = np.cos(0.4), np.sin(0.4)
    lattice = 0.2 * indices * [1.0, mirror]
    true = lattice @ np.array([[c, -s], [s, c]]).T + [0.37, -1.21]
    seen = true + np.random.default_rng(0).normal(0.0, 0.3e-3, true.shape)
    placed, rms = grid_in_tag_frame(seen, indices, 0.2)
    assert np.abs(placed - true).max() < 0.3e-3
    assert rms < 0.5e-3


def test_with_a_spacing_but_no_grid_in_view_the_tags_alone_are_used(tag_clip):
    with_grid, found = calibrate_tags(tag_clip / "floor.png", tag_clip / "tags.json",
                                      spacing=0.2)
    alone, _ = calibrate_tags(tag_clip / "floor.png", tag_clip / "tags.json")
    assert "no grid used" in found["said"] and with_grid.fit["grid"] is None
    assert with_grid.camera.pose.height == alone.camera.pose.height
