"""Synthetic clips shared by the tracking and action-shot tests (rendered and encoded once per
session): fixtures, made visible to a folder's tests by its ``conftest.py`` importing them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from helpers.synthetic import Light, Scene, encode, render, static

FIRST_PTS = 30030  # 1.001 s in 1/30000 s: a stream that does not start at zero


@dataclass
class Clip:
    """An encoded synthetic clip with its scene and truth."""

    path: Path
    scene: Scene
    frames: list[np.ndarray]
    truth: pd.DataFrame  # frame, frame_time, t, u, v, visible (times from the scene's zero)
    time_shift: float  # video time of the scene's t = 0 (s)


@pytest.fixture(scope="session")
def default_clip(tmp_path_factory) -> Clip:
    """90 frames: the LED on a circle at 0.25 m/s, a bright static light 35 px off its path,
    a dim static lamp, a 6-frame occlusion; audio and data streams, first PTS 1.001 s."""
    scene = Scene(frames=90, lights=[Light(static(420.0, 150.0), amplitude=150.0),
                                     Light(static(200.0, 100.0), amplitude=60.0)],
                  occluded=[(40, 46)], seed=3)
    frames, truth = render(scene)
    path = encode(frames, tmp_path_factory.mktemp("clips") / "default.mp4",
                  first_pts=FIRST_PTS, audio=True, data=True)
    return Clip(path, scene, frames, truth, FIRST_PTS / 30000)


@pytest.fixture(scope="session")
def clip_factory(tmp_path_factory):
    """Render and encode a scene: ``make(scene, name, **encode_options) -> Clip``."""
    folder = tmp_path_factory.mktemp("more-clips")

    def make(scene: Scene, name: str, **options) -> Clip:
        frames, truth = render(scene)
        first = options.get("first_pts", 0)
        path = encode(frames, folder / f"{name}.mp4", frame_times=options.pop("frame_times",
                                                                             scene.times()),
                      **options)
        return Clip(path, scene, frames, truth, first / 30000)

    return make
