"""The tag tests' footage, rendered once per session: the ready-made arena
(:mod:`sim.render.tag_arena`: two robots with a 10 cm tag 0.3 m up, at 0.2 m/s, six 15 cm floor
tags) through the default GoPro at half size (1352x760), 1 s at 29.97 fps, 1/120 s exposure
(about 20 s to render on one core)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.render_cache import cached_folder

from calib.camera import Camera
from sim.render.placement import default_camera, scaled_intrinsics
from sim.render.tag_arena import arena_robots, arena_tags
from sim.render.tag_scene import TagRenderOptions, render_tag_footage

CLIP_SECONDS = 1.0


def _half_camera() -> Camera:
    camera = default_camera()
    return Camera(scaled_intrinsics(camera.intrinsics, 2), camera.pose)


@pytest.fixture(scope="session")
def half_camera() -> Camera:
    return _half_camera()


def _render_tag_clip(folder: Path) -> None:
    render_tag_footage(arena_robots(CLIP_SECONDS + 1.0), arena_tags(), _half_camera(),
                       folder / "video.mp4", TagRenderOptions(duration=CLIP_SECONDS))


@pytest.fixture(scope="session")
def tag_clip(tmp_path_factory, render_cache) -> Path:
    """The clip's folder: video.mp4, truth_tags.csv, truth_pose.csv, tags.json, camera.json,
    floor.png, render.json (rendered once per run, in the render cache: the three test modules
    that use it may run on different workers)."""
    return cached_folder(render_cache, "tags-arena", _render_tag_clip,
                         tmp_path_factory.mktemp("tags") / "clip")


@pytest.fixture(scope="session")
def tag_track(tag_clip):
    """:func:`vass.tags.track_tags` of the clip with its true camera."""
    from vass.tags import track_tags

    return track_tags(tag_clip / "video.mp4", tag_clip / "camera.json", tag_clip / "tags.json")
