"""Synthetic overhead footage with exact ground truth (see ``docs/renderer.md``).

- :func:`render_run` — a run's ``truth.csv`` to ``video.mp4`` plus ``truth_px.csv``,
  ``camera.json``, ``grid.png`` and ``render.json`` (what ``vass render`` does);
  :class:`RenderOptions` gathers the LED (:class:`LedModel`), the dark room (:class:`DarkRoom`),
  what happens to the LED (:class:`LedEvents`), the floor (:class:`GridScene`), the clock
  (:class:`VideoClock`) and the encoder (:class:`EncoderSettings`).
- :func:`render_grid_image` / :func:`grid_intersections` — the lit floor grid through a known
  camera and the true pixels of its visible lattice intersections.
- :func:`default_camera` — the built-in GoPro at the default lab placement;
  :func:`crop_camera`, :func:`scaled_intrinsics` for cheap windows and previews.
- :class:`Realism` (``RenderOptions.realism``) -- real footage's effects, each with its truth
  (:mod:`sim.render.realism`): :class:`CompanionLight`, :class:`StaticLight`,
  :class:`GlossyFloor`, :class:`CameraMotion`, :class:`ImageProcessing`; hand-laid tape is
  :class:`HandLaidTape` (``GridScene.hand_laid``); :func:`realistic_options` is ``--realism``.
- :func:`frame_truth` — where the LED truly is in each frame (the row/time fixed point);
  :func:`led_centroid` — a reference brightness-weighted centre on decoded frames.
"""

from sim.render.dark_room import DarkRoom, SecondLight, StaticReflection
from sim.render.encoder import EncoderSettings
from sim.render.footage import DEFAULT_CLOCK_OFFSET, RenderOptions, RenderResult, render_run
from sim.render.frames import LedEvents
from sim.render.grid import (
    Cable,
    GridScene,
    HandLaidTape,
    Lighting,
    Occluder,
    grid_intersections,
    render_grid_image,
    render_grid_linear,
)
from sim.render.led import LedModel
from sim.render.measure import led_centroid
from sim.render.placement import CameraPlacement, crop_camera, default_camera, scaled_intrinsics
from sim.render.preset import realistic_options
from sim.render.realism import (
    CameraMotion,
    CompanionLight,
    GlossyFloor,
    ImageProcessing,
    Realism,
    StaticLight,
)
from sim.render.robot_body import RobotBox
from sim.render.timing import VideoClock, parse_frame_rate
from sim.render.truth import LedPath, frame_truth, read_truth

__all__ = ["DEFAULT_CLOCK_OFFSET", "Cable", "CameraMotion", "CameraPlacement", "CompanionLight",
           "DarkRoom", "EncoderSettings", "GlossyFloor", "GridScene", "HandLaidTape",
           "ImageProcessing", "LedEvents", "LedModel", "LedPath", "Lighting", "Occluder",
           "Realism", "RenderOptions", "RenderResult", "RobotBox", "SecondLight",
           "StaticLight", "StaticReflection", "realistic_options",
           "VideoClock", "crop_camera", "default_camera", "frame_truth", "grid_intersections",
           "led_centroid", "parse_frame_rate", "read_truth", "render_grid_image",
           "render_grid_linear", "render_run", "scaled_intrinsics"]
