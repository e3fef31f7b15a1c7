"""Camera motion during a run (vass.tracking.camera_motion): a bump found from the static lights,
its size, the positions after it corrected; a still camera left alone; no static light said once.

The rendered clips are quarter size (676 x 380): the LED's positions there are within ~0.23 mm
RMS of the truth on a still camera (measured: 0.225 mm before the bump), so the 0.3 mm target
of positions after a corrected bump is reachable at this size, and what the correction leaves
is measured on top of that noise.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
from helpers.render_cache import CLI_RENDER, cached_folder

from calib.calibration import Calibration
from calib.camera import Camera
from calib.pose import Pose
from calib.profiles import load_intrinsics
from vass.tracking.camera_motion import (
    StaticLightConfig,
    StaticSeries,
    check_camera,
    find_steps,
    fit_rotation,
    pair_noise_px,
    rotation_between,
    undo_rotation,
)

BUMP_T = 4.0
BUMP_DEG = "0.04,-0.02,0"  # --realism's knock: ~0.3 px at quarter size, ~2 mm on the LED's plane
STATIC = ["--static-light=-2.3,-1.2", "--static-light=2.0,1.0"]
SECONDS = "8"
HEIGHT = 0.3  # the simulated LED's height (sim's default, m)
# a fast sag (0.1 deg in 20 s: ~0.7 px at quarter size), so that 20 s of render show it
SAG_DEG_PER_MIN = "0.3,-0.1,0"


# -- the numerics, on synthetic rays -------------------------------------------------------

def _intrinsics():
    return load_intrinsics("gopro-hero5-linear-2.7k")


def _rotation(mrad):
    return cv2.Rodrigues(np.asarray(mrad, float).reshape(3, 1) / 1e3)[0]


def _turned(intrinsics, uv, rotation):
    """Where pixels go when the camera turns by ``rotation`` (rays r -> R r)."""
    return intrinsics.rays_to_pixels(intrinsics.pixels_to_rays(uv) @ rotation.T)


def test_two_lights_determine_the_rotation_and_undoing_it_restores_any_pixel():
    k = _intrinsics()
    truth = _rotation([0.7, -0.35, 0.2])
    lights = np.array([[150.0, 200.0], [2500.0, 1350.0]])
    rotation, residual = fit_rotation(k, lights, _turned(k, lights, truth))
    assert np.allclose(rotation, truth, atol=1e-9)
    assert residual.max() < 1e-6
    # any pixel, whatever its depth: the turn of the rays is all there is
    grid = np.stack(np.meshgrid(np.linspace(0, 2703, 7), np.linspace(0, 1519, 5)), -1)
    grid = grid.reshape(-1, 2)
    back = undo_rotation(k, _turned(k, grid, truth), rotation)
    assert np.abs(back - grid).max() < 1e-6


def test_the_rotation_from_noisy_lights_is_as_good_as_their_noise():
    rng = np.random.default_rng(4)
    k = _intrinsics()
    truth = _rotation([0.7, -0.35, 0.0])
    lights = np.array([[150.0, 200.0], [2500.0, 1350.0], [200.0, 1300.0]])
    moved = _turned(k, lights, truth) + rng.normal(0, 0.01, lights.shape)
    rotation, residual = fit_rotation(k, lights, moved)
    # a 0.01 px error over ~1500 px of lever arm is ~7 microradians
    angle = np.linalg.norm(cv2.Rodrigues(rotation @ truth.T)[0])
    assert angle < 3e-5
    assert residual.max() < 0.05


def test_kabsch_needs_two_directions_and_refuses_a_reflection():
    a = np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]])
    r = _rotation([1.0, 2.0, 3.0])
    fitted = rotation_between(a, a @ r.T)
    assert np.allclose(fitted, r, atol=1e-9) and np.isclose(np.linalg.det(fitted), 1.0)


def _series(frames, positions_fn, lights, noise=0.01, seed=0):
    rng = np.random.default_rng(seed)
    base = np.array(lights, float)
    out = np.stack([positions_fn(f, base) for f in range(frames)])
    return StaticSeries(np.arange(frames), out + rng.normal(0, noise, out.shape))


def _calibration():
    k = _intrinsics()
    # looking straight down from 3 m
    rotation = np.diag([1.0, -1.0, -1.0])
    return Calibration(Camera(k, Pose(rotation, -rotation @ np.array([0.0, 0.0, 3.0]))))


def test_a_step_in_two_lights_is_one_bump_found_at_its_frame_and_corrected():
    calib = _calibration()
    k = calib.intrinsics
    truth = _rotation([0.7, -0.35, 0.0])
    lights = [[150.0, 200.0], [2500.0, 1350.0]]

    def at(f, base):
        return _turned(k, base, truth) if f >= 200 else base

    series = _series(400, at, lights)
    result = check_camera(series, np.arange(400) / 29.97, calib, HEIGHT, fps=29.97)
    assert [e.frame for e in result.events] == [200]
    event = result.events[0]
    assert event.corrected and event.lights == 2
    moved = np.linalg.norm(_turned(k, np.array(lights), truth) - lights, axis=1)
    assert event.image_motion_px == pytest.approx(np.sqrt(np.mean(moved ** 2)), abs=0.01)
    back = result.correct(np.array([199, 200]), np.array(lights[:1] * 2) + [[0, 0], [0, 0]], k)
    assert np.allclose(back[0], lights[0])  # before it: untouched
    fixed = result.correct(np.array([300]), _turned(k, np.array(lights[:1]), truth), k)
    assert np.abs(fixed - lights[0]).max() < 0.01


def test_a_still_camera_and_pure_noise_give_no_event():
    calib = _calibration()
    series = _series(3000, lambda f, base: base, [[150.0, 200.0], [2500.0, 1350.0]])
    assert check_camera(series, np.arange(3000) / 29.97, calib, HEIGHT).events == ()


def test_one_light_reports_the_step_in_px_but_cannot_correct_it():
    calib = _calibration()
    series = _series(300, lambda f, base: base + (0.5 if f >= 150 else 0.0), [[800.0, 600.0]])
    result = check_camera(series, np.arange(300) / 29.97, calib, HEIGHT)
    (event,) = result.events
    assert not event.corrected and "two" in event.note
    assert event.image_motion_px == pytest.approx(0.5 * np.sqrt(2), abs=0.02)
    assert not result.corrects


def test_one_light_of_three_moved_by_hand_is_not_one_rotation():
    calib = _calibration()

    def at(f, base):
        out = base.copy()
        if f >= 150:
            out[1] += 1.0  # only this one
        return out

    series = _series(300, at, [[150.0, 200.0], [2500.0, 1350.0], [200.0, 1300.0]])
    (event,) = check_camera(series, np.arange(300) / 29.97, calib, HEIGHT).events
    assert not event.corrected and "one rotation" in event.note


def test_no_static_light_is_unchecked_and_null():
    result = check_camera(StaticSeries(np.arange(10), np.zeros((10, 0, 2))), np.arange(10.0),
                          _calibration(), HEIGHT)
    assert not result.checked and result.record() is None


def test_the_steps_threshold_follows_the_series_own_scatter():
    # correlated noise (a random walk of 0.05 px steps, then smoothed) scatters the window
    # medians far more than white noise of the same frame-to-frame size: no step from it
    rng = np.random.default_rng(2)
    walk = np.cumsum(rng.normal(0, 0.01, (3000, 2, 2)), axis=0)
    walk -= np.convolve(np.ones(300) / 300, walk[:, 0, 0], "same")[:, None, None]
    assert find_steps(walk, 15, StaticLightConfig()) == []


def test_pair_noise_ignores_a_common_rotation_per_frame():
    k = _intrinsics()
    rng = np.random.default_rng(5)
    lights = np.array([[150.0, 200.0], [2500.0, 1350.0], [300.0, 1200.0]])
    frames = [_turned(k, lights, _rotation(rng.normal(0, 0.3, 3))) for _ in range(200)]
    positions = np.stack(frames) + rng.normal(0, 0.01, (200, 3, 2))
    # warps of ~0.5 px per frame, centroid noise 0.01 px: the angles see the noise only
    assert pair_noise_px(k, positions) == pytest.approx(0.01, rel=0.3)


# -- rendered footage ---------------------------------------------------------------------
# A fresh cache renders 64 s of quarter-size footage (five clips) and a two-robot scene before
# the first of these tests: ~3 min on an idle 2-core machine, more under load.
rendered = pytest.mark.timeout(900)


def _render_clips(folder: Path) -> None:
    """A 22 s run and five quarter-size clips of it: static lights with a bump at 4 s (8 s),
    static lights on a still camera (20 s), no static light (8 s), static lights with
    stabilisation (8 s), static lights under a sagging mount (20 s)."""
    import sim
    from vass.cli.main import main

    run = sim.simulate("host", duration=22.0, seed=3)
    sim.write_run(run, folder / "run")
    base = ["render", str(folder / "run"), "--scale", "4", "--clock-offset", "0.3", "--quiet"]
    clips = {"bump": ["--duration", SECONDS, *STATIC, "--bump", str(BUMP_T), "--bump-rotation",
                      BUMP_DEG],
             "still": ["--duration", "20", *STATIC], "none": ["--duration", SECONDS],
             "stabilised": ["--duration", SECONDS, *STATIC, "--stabilised"],
             "sag": ["--duration", "20", *STATIC, "--sag", SAG_DEG_PER_MIN]}
    for name, extra in clips.items():
        assert main(base + ["-o", str(folder / name / "video.mp4"), *extra]) == 0


@pytest.fixture(scope="module")
def clips(render_cache, tmp_path_factory) -> Path:
    return cached_folder(render_cache, "camera-motion-clips", _render_clips,
                         tmp_path_factory.mktemp("camera-motion") / "clips", files=CLI_RENDER)


def _track(folder: Path):
    import vass

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = vass.track(folder / "video.mp4", folder / "camera.json", marker_height=HEIGHT)
    # the result's camera_motion is track.json's (the summary the table carries)
    assert result.camera_motion == result.info.get("camera_motion")
    return result.table, [str(w.message) for w in caught]


def _errors_mm(table, clips: Path, folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """Each ok row's distance from the LED's true position (mm), and its frame."""
    offset = json.loads((folder / "render.json").read_text())["clock_offset_s"]
    truth = pd.read_csv(clips / "run" / "truth.csv")
    ok = table[table["flag"] == "ok"]
    t = ok["t"].to_numpy() - offset
    x, y = np.interp(t, truth["t"], truth["led_x"]), np.interp(t, truth["t"], truth["led_y"])
    return 1e3 * np.hypot(ok["x"] - x, ok["y"] - y), ok["frame"].to_numpy()


@pytest.fixture(scope="module")
def bumped(clips):
    return (clips / "bump", *_track(clips / "bump"))


@rendered
def test_the_bump_is_found_within_a_second_with_the_size_the_truth_says(bumped):
    folder, table, said = bumped
    events = table.attrs["summary"]["camera_motion"]
    assert len(events) == 1
    event = events[0]
    motion = pd.read_csv(folder / "camera_motion.csv")
    frame = int(motion.index[motion["rx"] != 0][0])  # the renderer's first bumped frame
    assert abs(event["time_s"] - BUMP_T) < 1.0
    assert event["frame"] == frame  # in fact to the frame: the render bumps between frames
    lights = pd.read_csv(folder / "truth_lights.csv")
    static = lights[lights["kind"] == "static"]
    before = static[static["frame"] == frame - 1][["u", "v"]].to_numpy()
    after = static[static["frame"] == frame][["u", "v"]].to_numpy()
    truth_px = np.sqrt(np.mean(np.sum((after - before) ** 2, axis=1)))
    # the medians of ~120 frames of each light carry ~0.001 px of noise; what remains is the
    # centroid's bias changing with the light's sub-pixel phase (0.028 px bound per centre,
    # the tracker's pixel_sigma_floor), in each of the two levels
    assert event["image_motion_px"] == pytest.approx(truth_px, abs=2 * 0.028)
    assert event["corrected"] and event["static_lights"] == 2
    assert event["plane_motion_mm"] > 1.0  # the knock is worth correcting
    assert sum("the camera moved at" in s for s in said) == 1


@rendered
def test_positions_after_the_bump_are_corrected_to_the_target(bumped, clips):
    folder, table, _ = bumped
    error, frames = _errors_mm(table, clips, folder)
    frame = table.attrs["summary"]["camera_motion"][0]["frame"]
    before, after = error[frames < frame], error[frames >= frame]
    rms = lambda e: float(np.sqrt(np.mean(e ** 2)))  # noqa: E731
    assert rms(before) < 0.3
    assert rms(after) < 0.3
    # the same rows uncorrected are off by the knock's ~2 mm (the test can fail)
    summary = table.attrs["summary"]["camera_motion"][0]
    calib = Calibration.load(folder / "camera.json")
    rotation = cv2.Rodrigues(np.array(summary["rotation_mrad"]) / 1e3)[0]
    ok = table[(table["flag"] == "ok") & (table["frame"] >= frame)]
    raw = undo_rotation(calib.intrinsics, ok[["u", "v"]].to_numpy(), rotation.T)
    offset = json.loads((folder / "render.json").read_text())["clock_offset_s"]
    truth = pd.read_csv(clips / "run" / "truth.csv")
    t = ok["t"].to_numpy() - offset
    xy = calib.to_floor(raw, HEIGHT)
    wrong = 1e3 * np.hypot(xy[:, 0] - np.interp(t, truth["t"], truth["led_x"]),
                           xy[:, 1] - np.interp(t, truth["t"], truth["led_y"]))
    assert rms(wrong) > 1.0


@rendered
def test_a_still_camera_is_checked_and_left_alone(clips):
    # 20 s: long enough for the drift test too (it needs 10 s between steps)
    table, said = _track(clips / "still")
    summary = table.attrs["summary"]
    assert summary["camera_motion"] == []
    assert len(summary["camera_check"]["static_lights"]) == 2
    assert summary["camera_check"]["stabilised"] is False
    assert not any("camera" in s for s in said)
    assert summary.get("reliable", True) is True


@rendered
def test_a_sagging_mount_is_reported_as_a_drift_and_not_corrected(clips):
    folder = clips / "sag"
    table, said = _track(folder)
    (event,) = table.attrs["summary"]["camera_motion"]
    assert event["kind"] == "drift" and not event["corrected"]
    lights = pd.read_csv(folder / "truth_lights.csv")
    static = lights[lights["kind"] == "static"]
    first = static[static["frame"] == 0][["u", "v"]].to_numpy()
    last = static[static["frame"] == static["frame"].max()][["u", "v"]].to_numpy()
    truth_px = np.sqrt(np.mean(np.sum((last - first) ** 2, axis=1)))
    # the line through 20 bins of medians: its slope to ~1 %; the stretch it is read over is
    # the first to the last frame's time, as the truth's
    assert event["image_motion_px"] == pytest.approx(truth_px, rel=0.05)
    assert sum("the camera drifted" in s for s in said) == 1
    assert table.attrs["summary"]["camera_check"]["corrected_detections"] == 0


@rendered
def test_without_a_static_light_the_camera_could_not_be_checked_said_once(clips):
    table, said = _track(clips / "none")
    assert table.attrs["summary"]["camera_motion"] is None
    assert sum("could not be checked" in s for s in said) == 1


@rendered
def test_vass_track_writes_camera_motion_and_refuses_a_jittering_video(clips, tmp_path,
                                                                       capsys):
    from vass.cli.main import main

    folder = clips / "bump"
    out = tmp_path / "track.csv"
    assert main(["track", str(folder / "video.mp4"), "--calib", str(folder / "camera.json"),
                 "-o", str(out), "--quiet"]) == 0
    record = json.loads(out.with_suffix(".json").read_text())
    assert len(record["camera_motion"]) == 1 and record["camera_motion"][0]["corrected"]
    lines = capsys.readouterr().err.strip().splitlines()
    assert sum(line.startswith("vass: warning: the camera moved at") for line in lines) == 1

    shaky = clips / "stabilised"
    refused = tmp_path / "refused.csv"
    assert main(["track", str(shaky / "video.mp4"), "--calib", str(shaky / "camera.json"),
                 "-o", str(refused), "--quiet"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vass: error: the static lights jitter")
    assert "--allow-stabilised" in lines[0] and not refused.exists()
    assert main(["track", str(shaky / "video.mp4"), "--calib", str(shaky / "camera.json"),
                 "-o", str(refused), "--quiet", "--allow-stabilised"]) == 0
    record = json.loads(refused.with_suffix(".json").read_text())
    assert record["reliable"] is False
    assert any("jitter" in note for note in record["reliability_notes"])


def _render_scene(folder: Path) -> None:
    """Two robots with two-light markers, 8 s at quarter size, static lights, a bump at 4 s."""
    from vass.cli.main import main

    assert main(["simulate", "--scene", "two-robots", "--duration", SECONDS, "-o",
                 str(folder / "scene"), "--quiet"]) == 0
    assert main(["render", str(folder / "scene"), "-o", str(folder / "clip" / "video.mp4"),
                 "--scale", "4", *STATIC, "--bump", str(BUMP_T), "--bump-rotation", BUMP_DEG,
                 "--quiet"]) == 0


@rendered
def test_a_marker_tracks_lights_and_poses_are_corrected_after_the_bump(render_cache,
                                                                       tmp_path_factory):
    import vass

    root = cached_folder(render_cache, "camera-motion-scene", _render_scene,
                         tmp_path_factory.mktemp("camera-motion-scene") / "scene",
                         files=CLI_RENDER)
    folder = root / "clip"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = vass.track(folder / "video.mp4", folder / "camera.json",
                            marker=folder / "marker.json")
    table, lights = result.table, result.lights
    (event,) = table.attrs["summary"]["camera_motion"]
    assert event["corrected"] and abs(event["time_s"] - BUMP_T) < 1.0
    assert event["plane_motion_mm"] > 1.0
    truth = pd.read_csv(folder / "truth_pose.csv")
    rows = table.merge(truth, on=["frame", "robot"], suffixes=("", "_true"))
    rows = rows[rows["flag"] == "ok"]
    error = 1e3 * np.hypot(rows["x"] - rows["x_true"], rows["y"] - rows["y_true"])
    for robot in ("alpha", "beta"):
        for part in (rows["frame"] < event["frame"], rows["frame"] >= event["frame"]):
            mine = error[(rows["robot"] == robot) & part]
            # measured: 0.10-0.18 mm; the uncorrected knock alone is ~2 mm
            assert len(mine) > 50 and np.sqrt(np.mean(mine ** 2)) < 0.3, robot
    # lights.csv holds the corrected pixels the poses were fitted to
    after = lights[(lights["frame"] >= event["frame"]) & (lights["flag"] == "ok")]
    calib = Calibration.load(folder / "camera.json")
    xy = calib.to_floor(after[["u", "v"]].to_numpy(), after["height"].to_numpy())
    assert np.allclose(xy, after[["x", "y"]].to_numpy(), atol=1e-9)


@rendered
def test_a_track_in_chunks_finds_and_corrects_the_bump_as_one_pass_does(bumped):
    from vass.tracking.chunked import ChunkOptions, track_chunked

    folder, one, _ = bumped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chunks = track_chunked(folder / "video.mp4", folder / "camera.json",
                               chunks=ChunkOptions(chunk_seconds=3.0, warmup_seconds=2.0,
                                                   snapshot_seconds=1.0),
                               marker_height=HEIGHT)
    assert len(chunks.attrs["summary"]["chunks"]) == 3  # the bump at 4 s is in the second
    (event,) = chunks.attrs["summary"]["camera_motion"]
    (single,) = one.attrs["summary"]["camera_motion"]
    assert event["frame"] == single["frame"] and event["corrected"]
    assert sum("the camera moved at" in str(w.message) for w in caught) == 1
    # each chunk found its lights at its own first survey, so the levels are medians of
    # slightly different frames: ~0.001 px apart, 0.01 mm on the LED's plane
    ok = (one["flag"] == "ok") & (chunks["flag"] == "ok")
    assert (one["flag"] == chunks["flag"]).all()
    assert np.abs(one.loc[ok, ["x", "y"]] - chunks.loc[ok, ["x", "y"]]).to_numpy().max() < 2e-5
