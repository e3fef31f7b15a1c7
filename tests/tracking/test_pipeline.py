"""``vass.track`` on short encoded clips: accuracy, timing, metres, flags, bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
from helpers.synthetic import MARKER_HEIGHT, Light, Scene, camera, encode, static

import vass
from vass.tracking import TRACK_COLUMNS, TrackWarning
from vass.tracking.metric import plane_jacobian
from vass_base.errors import InputError


@pytest.fixture(scope="module")
def tracked(default_clip):
    table = vass.track(default_clip.path, default_clip.scene.calibration).table
    merged = table.merge(default_clip.truth, on="frame", suffixes=("", "_true"))
    return table, merged


def test_columns_are_the_contract_and_one_row_per_frame(tracked, default_clip):
    table, _ = tracked
    assert list(table.columns[: len(TRACK_COLUMNS)]) == list(TRACK_COLUMNS)
    assert len(table) == len(default_clip.frames)
    assert table["frame"].tolist() == list(range(len(table)))
    assert np.all(np.diff(table["t"]) > 0)


def test_every_visible_frame_is_found_and_occlusions_are_missing(tracked):
    _, m = tracked
    assert (m.loc[m.visible == 1, "flag"] == "ok").all()
    assert (m.loc[m.visible == 0, "flag"] == "missing").all()
    assert m.loc[m.flag == "missing", ["u", "v", "x", "y"]].isna().all().all()


def test_never_on_the_reflection_or_the_lamp(tracked):
    _, m = tracked
    found = m[m.flag != "missing"]
    # Both static lights are > 20 px from the LED's path in every frame.
    assert np.hypot(found.u - found.u_true, found.v - found.v_true).max() < 0.5


def test_pixel_accuracy_and_its_predicted_uncertainty(tracked):
    _, m = tracked
    ok = m[m.flag == "ok"]
    error = np.hypot(ok.u - ok.u_true, ok.v - ok.v_true)
    rms = float(np.sqrt(np.mean(error ** 2)))
    predicted = float(np.sqrt(np.mean(ok.sigma_u ** 2 + ok.sigma_v ** 2)))
    # Issue 5's bar is 0.1 px RMS on full-size footage; this clip's spot (sigma 1.6 px, 1.2 DN
    # noise, crf 12) is measured at ~0.03 px.
    assert rms < 0.1
    # Honest uncertainty: the RMS error is the predicted one within a factor 2 (the white-noise
    # formula does not see compression; the 0.02 px floor stands for that).
    assert 0.5 < rms / predicted < 2.0, (rms, predicted)


def test_capture_times_follow_the_rolling_shutter_to_a_microsecond(tracked, default_clip):
    _, m = tracked
    ok = m[m.flag == "ok"]
    # The truth's t is the capture time of the LED's own row; ours uses the measured row,
    # 0.05 px off at most here: 0.05 px x 10 ms / 360 rows = 1.4 us.
    assert np.abs(ok.t - (ok.t_true + default_clip.time_shift)).max() < 2e-6
    intr = default_clip.scene.calibration.intrinsics
    expected = ok.frame_time + intr.readout_time * ok.v / intr.height + intr.exposure_time / 2
    assert np.abs(ok.t - expected).max() < 1e-9


def test_positions_in_metres_on_the_marker_plane(tracked, default_clip):
    _, m = tracked
    ok = m[m.flag == "ok"]
    truth = default_clip.scene.path(ok.t_true.to_numpy())
    error = np.hypot(ok.x - truth[:, 0], ok.y - truth[:, 1])
    # 1 px is 4.5 mm on this small camera: 0.05 px is 0.23 mm.
    assert np.sqrt(np.mean(error ** 2)) < 0.3e-3
    scale = ok.sigma_x / ok.sigma_u
    jac = plane_jacobian(default_clip.scene.calibration, ok[["u", "v"]].to_numpy(),
                         MARKER_HEIGHT)
    assert np.allclose(scale, np.hypot(jac[:, 0, 0], jac[:, 0, 1]), rtol=0.05)


def test_marker_height_moves_positions_by_the_parallax_ratio(default_clip):
    low = vass.track(default_clip.path, default_clip.scene.calibration, marker_height=0.0,
                     max_frames=20).table
    high = vass.track(default_clip.path, default_clip.scene.calibration, marker_height=0.3,
                      max_frames=20).table
    centre = default_clip.scene.calibration.camera.pose.position[:2]
    ratio = np.hypot(*(high[["x", "y"]].to_numpy() - centre).T) / \
        np.hypot(*(low[["x", "y"]].to_numpy() - centre).T)
    # Same rays, planes 3.0 and 2.7 m below the camera: 2.7/3.0 for a nadir camera; the 1 deg
    # tilt moves it by < 0.5 %.
    assert np.allclose(ratio, 0.9, rtol=0.005)


def test_gaussian_centroid_option_is_as_accurate(default_clip):
    table = vass.track(default_clip.path, default_clip.scene.calibration, method="gaussian").table
    m = table.merge(default_clip.truth, on="frame", suffixes=("", "_true"))
    ok = m[m.flag == "ok"]
    assert np.sqrt(np.mean((ok.u - ok.u_true) ** 2 + (ok.v - ok.v_true) ** 2)) < 0.1
    assert table.attrs["summary"]["centroid_method"] == "gaussian"


def test_optional_interpolation_fills_the_occlusion_and_flags_it(default_clip):
    table = vass.track(default_clip.path, default_clip.scene.calibration, interpolate_gaps=6).table
    m = table.merge(default_clip.truth, on="frame", suffixes=("", "_true"))
    filled = m[m.visible == 0]
    assert (filled.flag == "interpolated").all()
    error = np.hypot(filled.u - filled.u_true, filled.v - filled.v_true)
    # Cubic Hermite over 7 frame periods of a 35 cm circle at 0.25 m/s: the residual is the
    # fourth-order term, ~ (v dt)^4 / (384 R^3) in px: far under 0.5 px.
    assert error.max() < 0.5
    assert (filled.sigma_u >= m.loc[m.flag == "ok", "sigma_u"].min()).all()
    shorter = vass.track(default_clip.path, default_clip.scene.calibration,
                         interpolate_gaps=5).table
    assert (shorter.flag == "interpolated").sum() == 0  # a 6-frame gap is longer than 5


def test_truncated_video_keeps_the_decoded_frames_and_warns(default_clip, tmp_path):
    data = default_clip.path.read_bytes()
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    with pytest.warns(TrackWarning, match="decoding stopped after .* frames of the 90"):
        table = vass.track(cut, default_clip.scene.calibration).table
    assert 10 < len(table) < 90
    assert (table.flag == "ok").sum() >= len(table) - 6


def test_all_dark_video_is_an_input_error(tmp_path):
    frames = [np.full((360, 640), 16, np.uint8) + np.random.default_rng(k).integers(0, 3, (360,
              640), dtype=np.uint8) for k in range(12)]
    path = encode(frames, tmp_path / "dark.mp4")
    with pytest.raises(InputError, match="no LED found in any of the 12 frames"):
        vass.track(path, camera())


def test_calibration_of_another_image_size_is_an_input_error(default_clip):
    other = camera(width=1280, height=720)
    with pytest.raises(InputError, match="640x360 but the camera .* is 1280x720"):
        vass.track(default_clip.path, other)


def test_unknown_option_and_bad_values_are_refused(default_clip):
    with pytest.raises(TypeError, match="colour"):
        vass.track(default_clip.path, default_clip.scene.calibration, colour="red")
    with pytest.raises(InputError, match="marker height"):
        vass.track(default_clip.path, default_clip.scene.calibration, marker_height=-1.0)
    with pytest.raises(InputError, match="centroid method"):
        vass.track(default_clip.path, default_clip.scene.calibration, method="median")


def test_lit_frames_are_missing_with_a_warning(clip_factory):
    scene = Scene(frames=40, lights=[Light(static(320.0, 180.0), amplitude=0.0)])
    clip = clip_factory(scene, "lit")
    frames = [f.copy() for f in clip.frames]
    for k in range(30, 40):  # the lights come on
        frames[k] = np.clip(frames[k].astype(int) + 110, 0, 255).astype(np.uint8)
    path = encode(frames, clip.path.with_name("lit-on.mp4"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        table = vass.track(path, scene.calibration).table
    assert (table.flag.iloc[30:] == "missing").all()
    assert (table.flag.iloc[:30] == "ok").all()
    assert any("not dark" in str(w.message) for w in caught)


def test_track_reads_a_calibration_file(default_clip, tmp_path):
    path = default_clip.scene.calibration.save(tmp_path / "calib.json")
    table = vass.track(default_clip.path, path, max_frames=10).table
    in_memory = vass.track(default_clip.path, default_clip.scene.calibration, max_frames=10).table
    assert len(table) == 10
    # the detections do not depend on the calibration: identical; the metres are the file's
    # calibration, which JSON keeps to a double's 17 digits but which is re-derived on loading
    # (rotation matrix, pose): equal to rounding, 1e-16 m, asserted to 1e-12 m
    for column in ("frame", "t", "u", "v", "flag"):
        pd.testing.assert_series_equal(table[column], in_memory[column], check_exact=True)
    for column in ("x", "y", "sigma_x", "sigma_y"):
        np.testing.assert_allclose(table[column], in_memory[column], rtol=0, atol=1e-12)


def test_led_passing_over_a_static_light_is_flagged_never_lost_to_it(clip_factory):
    scene = Scene(frames=150, seed=5)
    on_path = scene.led_pixels(np.array([60 * 1001 / 30000]))[0]  # where the LED is at frame 60
    scene.lights = [Light(static(*on_path), amplitude=120.0, sigma=1.8)]
    clip = clip_factory(scene, "over-static")
    table = vass.track(clip.path, scene.calibration).table
    m = table.merge(clip.truth, on="frame", suffixes=("", "_true"))
    distance_to_light = np.hypot(m.u_true - on_path[0], m.v_true - on_path[1])
    far = distance_to_light > 15  # spots of 1.6-1.8 px and their wings do not touch
    assert (m.flag[far] == "ok").all()
    assert np.hypot(m.u - m.u_true, m.v - m.v_true)[far].max() < 0.2
    near = m[~far]
    assert len(near) > 4 and (near.flag != "missing").all()  # there is a spot: found, flagged
    assert (near.flag[np.hypot(near.u_true - on_path[0], near.v_true - on_path[1]) < 6]
            == "ambiguous").all()
    # What is reported near the light is the merged spot: between the LED and the light.
    offset = np.hypot(near.u - near.u_true, near.v - near.v_true)
    assert offset.max() < distance_to_light[~far].max()


class _Interrupt:
    """A recorder that presses Ctrl-C at a given frame."""

    def __init__(self, at: int) -> None:
        self.at = at

    def add(self, index, luma, spot) -> None:
        if index == self.at:
            raise KeyboardInterrupt


def test_an_interrupted_run_keeps_the_rows_done(default_clip):
    from vass.tracking import TrackingInterrupted

    with pytest.raises(TrackingInterrupted) as info:
        vass.track(default_clip.path, default_clip.scene.calibration, recorder=_Interrupt(30))
    partial = info.value.partial
    assert len(partial) == 31 and partial.attrs["summary"]["interrupted"]
    assert (partial.flag == "ok").all()


def test_a_video_filmed_with_the_lights_on_is_an_input_error(tmp_path):
    rng = np.random.default_rng(2)
    frames = [np.clip(120 + rng.normal(0, 6, (360, 640)), 0, 255).astype(np.uint8)
              for _ in range(10)]
    path = encode(frames, tmp_path / "lit.mp4")
    with pytest.raises(InputError, match="none of the 10 frames .* is dark"):
        vass.track(path, camera())
