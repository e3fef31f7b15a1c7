"""Shared fixtures of the calibration tests: grids rendered once per session through known
cameras, and their calibrations (each made once, reused by every test that needs it)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from helpers.grid_setups import GOPRO, setups, small_camera

from calib import Calibration
from calib.grid import FitConfig, calibrate_image
from sim.render import GridScene, render_grid_image


class _Rendered:
    """Lazy cache: ``rendered[name] -> (camera, scene, image)`` for the named set-up."""

    def __init__(self) -> None:
        self._setups = setups()
        self._cache: dict[str, tuple] = {}

    def __getitem__(self, name: str):
        if name not in self._cache:
            camera, scene = self._setups[name]
            self._cache[name] = (camera, scene, render_grid_image(camera, scene))
        return self._cache[name]

    def names(self) -> list[str]:
        return list(self._setups)


@pytest.fixture(scope="session")
def rendered() -> _Rendered:
    return _Rendered()


class _Calibrated:
    """Lazy cache: ``calibrated[name, height_offset]`` -> calibration of that set-up, given the
    camera height measured ``height_offset`` m off the truth (None: no height given)."""

    def __init__(self, rendered: _Rendered) -> None:
        self.rendered = rendered
        self._cache: dict[tuple, object] = {}

    def __getitem__(self, key):
        name, offset = key
        if key not in self._cache:
            camera, scene, image = self.rendered[name]
            config = FitConfig() if offset is None else FitConfig(
                camera_height=camera.pose.height + offset)
            self._cache[key] = calibrate_image(image, GOPRO, scene.spacing, fit=config)
        return self._cache[key]


@pytest.fixture(scope="session")
def calibrated(rendered) -> _Calibrated:
    return _Calibrated(rendered)


@pytest.fixture(scope="session")
def small_grid():
    """A 960x720 window of the default camera (yaw 17 deg) over the default grid, rendered once:
    (camera, scene, image)."""
    camera = small_camera()
    scene = GridScene(seed=5)
    return camera, scene, render_grid_image(camera, scene)


@pytest.fixture(scope="session")
def small_profile(tmp_path_factory, small_grid) -> Path:
    """The small window's camera as a camera file for ``--camera`` (a calib.json)."""
    camera, _, _ = small_grid
    path = tmp_path_factory.mktemp("profiles") / "small_camera.json"
    Calibration(camera=camera).save(path)
    return path


@pytest.fixture(scope="session")
def small_grid_png(tmp_path_factory, small_grid) -> Path:
    _, _, image = small_grid
    path = tmp_path_factory.mktemp("images") / "small_grid.png"
    cv2.imwrite(str(path), np.ascontiguousarray(image[:, :, ::-1]))
    return path
