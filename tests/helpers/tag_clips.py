"""The tag tests' footage: the ready-made arena (:mod:`sim.render.tag_arena`: two robots with a
10 cm tag 0.3 m up, at 0.2 m/s, six 15 cm floor tags) through the default GoPro at half size
(1352x760), 1 s at 29.97 fps, 1/120 s exposure; rendered once per run in the render cache
(tests/tags and tests/live use it)."""

from __future__ import annotations

from pathlib import Path

from calib.camera import Camera
from helpers.render_cache import cached_folder
from sim.render.placement import default_camera, scaled_intrinsics
from sim.render.tag_arena import arena_robots, arena_tags
from sim.render.tag_scene import TagRenderOptions, render_tag_footage

CLIP_SECONDS = 1.0


def half_camera() -> Camera:
    """The default GoPro at half size."""
    camera = default_camera()
    return Camera(scaled_intrinsics(camera.intrinsics, 2), camera.pose)


def _render_tag_clip(folder: Path) -> None:
    render_tag_footage(arena_robots(CLIP_SECONDS + 1.0), arena_tags(), half_camera(),
                       folder / "video.mp4", TagRenderOptions(duration=CLIP_SECONDS))


def tag_clip_folder(render_cache: Path, private: Path) -> Path:
    """The clip's folder (a private copy at ``private``): video.mp4, truth_tags.csv,
    truth_pose.csv, tags.json, camera.json, floor.png, render.json."""
    return cached_folder(render_cache, "tags-arena", _render_tag_clip, private)
