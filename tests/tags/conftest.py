"""The tag tests' footage, rendered once per session (:mod:`helpers.tag_clips`: the ready-made
arena through the default GoPro at half size, 1 s, about 20 s to render on one core)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import tag_clips

from calib.camera import Camera


@pytest.fixture(scope="session")
def half_camera() -> Camera:
    return tag_clips.half_camera()


@pytest.fixture(scope="session")
def tag_clip(tmp_path_factory, render_cache) -> Path:
    """The clip's folder: video.mp4, truth_tags.csv, truth_pose.csv, tags.json, camera.json,
    floor.png, render.json (rendered once per run, in the render cache: the three test modules
    that use it may run on different workers)."""
    return tag_clips.tag_clip_folder(render_cache, tmp_path_factory.mktemp("tags") / "clip")


@pytest.fixture(scope="session")
def tag_track(tag_clip):
    """:func:`vass.tags.track_tags` of the clip with its true camera."""
    from vass.tags import track_tags

    return track_tags(tag_clip / "video.mp4", tag_clip / "camera.json", tag_clip / "tags.json")
