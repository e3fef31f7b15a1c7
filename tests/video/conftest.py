"""Shared fixtures of the recording tests: the real GoPro file and a small chaptered clip."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.keyframes import encode_with_keyframes, write_circle_truth
from helpers.synthetic import Scene, camera, render

KARMA = Path(__file__).resolve().parents[1] / "data" / "gopro" / "hero5-black-karma.mp4"


@pytest.fixture(scope="session")
def karma() -> Path:
    """The real HERO5 Black recording (tests/data/gopro/SOURCES.txt)."""
    assert KARMA.is_file(), "tests/data/gopro/hero5-black-karma.mp4 is part of the repository"
    return KARMA


@pytest.fixture(scope="session")
def led_clip(tmp_path_factory):
    """60 frames of the LED on a circle (640x360, dark room), keyframe every 10 frames."""
    scene = Scene(frames=60, seed=5)
    frames, truth = render(scene)
    path = encode_with_keyframes(frames, tmp_path_factory.mktemp("one") / "video.mp4")
    return path, scene, truth


@pytest.fixture(scope="session")
def synthetic_camera():
    return camera


@pytest.fixture(scope="session")
def stepped_render(tmp_path_factory):
    """2.4 s of renderer footage (the default GoPro binned 4x, 676x380) whose exposure steps
    4x, 1/120 s -> 1/30 s, at 1.2 s; returns the video's folder."""
    from sim.render.dark_room import DarkRoom
    from sim.render.exposure import parse_exposure
    from sim.render.footage import RenderOptions, render_run
    from sim.render.placement import default_camera, scaled_intrinsics
    from sim.render.timing import VideoClock

    run = write_circle_truth(tmp_path_factory.mktemp("circle"))
    base = default_camera()
    camera = type(base)(scaled_intrinsics(base.intrinsics, 4), base.pose)
    out = tmp_path_factory.mktemp("stepped") / "video.mp4"
    options = RenderOptions(clock=VideoClock(offset=-0.5), room=DarkRoom(noise=True),
                            duration=2.4, exposure=parse_exposure("0:1/120,1.2:1/30"))
    render_run(run, out, camera, options)
    return out.parent
