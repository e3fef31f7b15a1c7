"""The renderer's set-up done faster must give the same bytes: the floor map and the dark
background on two threads, the grid image drawn beside the video, a background and noise banks
shared between renders through one floor map (:mod:`sim.render.bands`,
:func:`sim.render.footage.shared_background`, :func:`sim.render.frames.noise_banks`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from calib.camera import Camera
from sim.render import bands
from sim.render.dark_room import DarkRoom, render_background
from sim.render.footage import RenderOptions, render_run, shared_background
from sim.render.grid import GridScene, floor_map
from sim.render.placement import default_camera, scaled_intrinsics
from sim.render.timing import VideoClock


@pytest.fixture(scope="module")
def small_camera() -> Camera:
    # a quarter of 2.7K: 380 rows, six bands of 64 (the two threads each get several)
    return _scaled(4)


def _scaled(factor: int) -> Camera:
    return default_camera(scaled_intrinsics(default_camera().intrinsics, factor))


def _one_thread(monkeypatch) -> None:
    monkeypatch.setattr(bands, "band_threads", lambda: 1)


def test_the_floor_map_on_two_threads_is_the_one_threads_bit_for_bit(small_camera, monkeypatch):
    assert bands.band_threads() >= 1
    scene = GridScene()
    two = floor_map(small_camera, scene)
    _one_thread(monkeypatch)
    one = floor_map(small_camera, scene)
    for name in ("albedo", "xy", "cos_field"):
        assert np.array_equal(getattr(two, name), getattr(one, name), equal_nan=True), name


def test_the_background_on_two_threads_is_the_one_threads_bit_for_bit(small_camera,
                                                                      monkeypatch):
    room, scene = DarkRoom(), GridScene()
    floor = floor_map(small_camera, scene)
    two = render_background(small_camera, room, scene, floor_pixels=floor)
    _one_thread(monkeypatch)
    one = render_background(small_camera, room, scene, floor_pixels=floor)
    for name in ("linear", "y", "cb", "cr", "sigma_y", "sigma_cb", "sigma_cr"):
        assert np.array_equal(getattr(two, name), getattr(one, name)), name


def test_a_shared_background_is_reused_only_for_the_same_floor_and_room(small_camera):
    options = RenderOptions()
    floor = floor_map(small_camera, options.floor)
    first = shared_background(small_camera, options, floor)
    assert shared_background(small_camera, options, floor) is first
    dark = replace(options, room=DarkRoom(ambient=0.004))
    other = shared_background(small_camera, dark, floor)
    assert other is not first
    assert np.array_equal(other.y, render_background(small_camera, dark.room, dark.floor,
                                                     floor_pixels=floor).y)
    assert shared_background(small_camera, options, floor_map(small_camera, options.floor)) \
        is not first  # another map (of maybe another camera) is never taken for this one


def test_renders_sharing_a_floor_map_write_the_files_a_lone_render_writes(tmp_path,
                                                                          make_circle_truth):
    # as the demo renders its controllers: one floor map, one background, one noise bank; the
    # files must be those of renders that share nothing
    camera = _scaled(8)
    run = make_circle_truth(tmp_path / "run", seconds=2.0)
    options = RenderOptions(clock=VideoClock(offset=-0.5), duration=0.4)
    floor = floor_map(camera, options.floor)
    shared = [render_run(run, tmp_path / f"shared{k}" / "clip.mp4", camera, options, floor=floor)
              for k in range(2)]
    from sim.render import footage, frames

    footage._LAST_BACKGROUND.clear()
    frames._LAST_BANKS.clear()
    alone = render_run(run, tmp_path / "alone" / "clip.mp4", camera, options)
    for result in shared:
        for name in ("clip.mp4", "grid.png", "truth_px.csv"):
            assert (result.video.parent / name).read_bytes() == \
                (alone.video.parent / name).read_bytes(), name


def test_the_lit_floor_is_shared_between_grid_images_and_the_robot_drawn_on_a_copy(small_camera):
    from sim.render.grid import RobotBox, lit_floor, render_grid_linear

    scene = GridScene()
    floor = floor_map(small_camera, scene)
    bare = render_grid_linear(small_camera, scene, floor)
    with_robot = render_grid_linear(small_camera, replace(scene, robot=RobotBox(0.2, 0.1, 0.5)),
                                    floor)
    assert lit_floor(floor, scene.lighting) is lit_floor(floor, scene.lighting)
    assert not np.array_equal(bare, with_robot)  # the robot is there ...
    assert np.array_equal(render_grid_linear(small_camera, scene, floor), bare)  # ... only there
    assert np.array_equal(bare, render_grid_linear(small_camera, scene))  # a fresh floor map
