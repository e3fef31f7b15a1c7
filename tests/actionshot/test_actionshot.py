"""Action shots: the trail is the maximum over frames, the overlays sit where they belong."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pandas as pd
import pytest

import vass
from vass.actionshot import (
    Placement,
    TrailRecorder,
    draw_light_trail,
    draw_strobe,
    read_placement,
    reference_from_log,
    trail_composite,
)
from vass.actionshot.compose import _grid_lines
from vass_base.errors import InputError


@pytest.fixture(scope="module")
def recorded(default_clip):
    recorder = TrailRecorder(strobe_every=10, patch_radius=12)
    table = vass.track(default_clip.path, default_clip.scene.calibration, recorder=recorder).table
    return recorder, table


def test_trail_is_the_pixelwise_maximum_of_the_decoded_frames(recorded, default_clip):
    recorder, _ = recorded
    from vass.video import open_video

    with open_video(default_clip.path) as source:
        expected = None
        for frame in source.frames():
            expected = frame.luma.copy() if expected is None else np.maximum(expected,
                                                                            frame.luma)
    assert recorder.frames == 90
    assert np.array_equal(recorder.trail, expected)


def test_strobe_samples_are_patches_around_the_led_every_n_frames(recorded, default_clip):
    recorder, table = recorded
    indices = [s.index for s in recorder.samples]
    visible = set(default_clip.truth.frame[default_clip.truth.visible == 1])
    # Frames decided only in retrospect (before the LED has moved 3 cm, here frame 0) have no
    # sample: their patch was not kept while they were decoded.
    assert indices == [k for k in range(10, 90, 10) if k in visible]
    for sample in recorder.samples:
        row = table.iloc[sample.index]
        assert sample.patch.shape == (25, 25)
        peak = np.unravel_index(np.argmax(sample.patch), sample.patch.shape)
        assert abs(sample.u0 + peak[1] - row.u) <= 2 and abs(sample.v0 + peak[0] - row.v) <= 2


def test_composite_keeps_the_background_dim_and_the_light_bright():
    trail = np.full((40, 60), 16, np.uint8)
    trail[20, 30] = 235
    background = np.full((40, 60), 200, np.uint8)
    image = trail_composite(trail, background, dim=0.5, white=235.0)
    assert image.shape == (40, 60, 3)
    assert np.allclose(image[0, 0], 0.5 * 200 / 255)  # no light: the dimmed background
    assert np.all(image[20, 30] > 0.99 * np.array([1.0, 0.93, 0.75]))  # full light: near white


def test_grid_overlay_passes_through_the_lattice_points(default_clip):
    calib = default_clip.scene.calibration
    lines = _grid_lines(calib, 0.2)
    assert len(lines) > 6
    lattice = calib.to_pixel(np.array([[0.2 * i, 0.2 * j, 0.0] for i in range(-2, 3)
                                       for j in range(-1, 2)]))
    for point in lattice:
        distance = min(np.min(np.hypot(*(line - point).T)) for line in lines)
        # Lines are sampled at 80 points across the view (~12 px apart): the nearest sample of
        # a line through the point is within half a spacing.
        assert distance < 7.0


def test_reference_is_placed_by_the_alignment_and_the_lever_arm(tmp_path):
    t = np.linspace(0, 2 * np.pi, 200)
    log = pd.DataFrame({"t": t, "x_r": np.cos(t), "y_r": np.sin(t), "phase": 1})
    alignment = tmp_path / "alignment.json"
    alignment.write_text(json.dumps({"rotation_rad": np.pi / 2, "translation_m": [0.4, -0.2],
                                     "scale": 1.0, "time_offset_s": 2.5}))
    meta = tmp_path / "meta.json"
    meta.write_text(json.dumps({"led": {"offset_m": [0.1, 0.0], "height_m": 0.3}}))
    placement = read_placement(alignment, meta)
    assert placement.time_offset == 2.5 and placement.lever_arm == (0.1, 0.0)
    reference = reference_from_log(log, placement)
    # Counter-clockwise circle: heading = angle + 90 deg, so a 0.1 m forward lever arm on the
    # circle's tangent; rotated by 90 deg and shifted.
    k = 50
    point = np.array([np.cos(t[k]), np.sin(t[k])]) + 0.1 * np.array([-np.sin(t[k]),
                                                                       np.cos(t[k])])
    expected = np.array([0.4, -0.2]) + np.array([-point[1], point[0]])
    assert np.allclose(reference.xy[k], expected, atol=2e-3)
    assert reference.phase_at(np.array([1.0, 100.0])).tolist() == [1, 0]
    plain = reference_from_log(log, Placement())
    assert np.allclose(plain.xy, log[["x_r", "y_r"]].to_numpy())


def test_bad_reference_inputs_are_clear_errors(tmp_path):
    with pytest.raises(InputError, match="no column x_r"):
        reference_from_log(pd.DataFrame({"t": [0.0], "x": [1.0]}), Placement())
    with pytest.raises(InputError, match="does not exist"):
        read_placement(tmp_path / "none.json")


def test_pictures_are_written_with_the_frame_aspect(recorded, default_clip, tmp_path):
    recorder, table = recorded
    calib = default_clip.scene.calibration
    t = default_clip.truth.t.to_numpy()
    xy = default_clip.scene.path(t)
    reference = reference_from_log(pd.DataFrame({"t": t, "x_r": xy[:, 0], "y_r": xy[:, 1],
                                                 "phase": np.where(t < 1.5, 1, 3)}),
                                   Placement(time_offset=default_clip.time_shift))
    shot = draw_light_trail(recorder.trail, calib, 0.3, tmp_path / "trail.png", table,
                            reference=reference)
    strobe = draw_strobe(recorder.samples, recorder.trail, calib, 0.3, tmp_path / "strobe.png",
                         table, reference=reference)
    for path in (shot, strobe):
        image = cv2.imread(str(path))
        assert image is not None and image.shape[0] > 500 and image.shape[1] > 1000
    assert not list(tmp_path.glob(".*"))  # no temporary files left behind
