"""Real footage's effects (sim.render.realism, preset, hand-laid tape): each is in the video,
and its truth is right."""

import json
from dataclasses import replace

import av
import cv2
import numpy as np
import pandas as pd
import pytest

from calib import Calibration
from calib.camera import Camera
from calib.pose import Pose
from sim.render.dark_room import DarkRoom, render_background
from sim.render.footage import RenderOptions, render_run, truth_table
from sim.render.footprint import plane_footprint
from sim.render.frames import FrameComposer, LedEvents, LightSource
from sim.render.grid import GridScene, HandLaidTape, grid_intersections, tape_coverage
from sim.render.led import marker_light_model
from sim.render.measure import led_centroid
from sim.render.placement import crop_camera, default_camera, render_camera
from sim.render.realism import (
    CameraMotion,
    CompanionLight,
    GlossyFloor,
    ImageProcessing,
    LumaProcessor,
    Realism,
    StaticLight,
)
from sim.render.timing import VideoClock
from sim.render.truth import LedPath, read_truth
from vass.cli.main import main

BUMP_T = 1.0
BUMP_DEG = (0.2, -0.1, 0.05)  # ~1.3 px at quarter size: well above the measurement's noise
OFFSET = (-0.03, 0.025, 0.0)  # 39 mm: ~5 px at quarter size (~21 px at 2.7K)
# on the floor (z = 0), so that a glossy floor's image of each lies on it
STATIC = (StaticLight(x=-1.6, y=-0.9, z=0.0), StaticLight(x=1.5, y=0.8, z=0.0, colour="red"))


def _bumped(camera: Camera, degrees) -> Camera:
    """The camera turned about its optical centre by a rotation vector in its own frame,
    built here independently of the renderer's code."""
    turn = cv2.Rodrigues(np.radians(np.asarray(degrees, float)).reshape(3, 1))[0]
    rotation = turn @ camera.pose.rotation
    return Camera(camera.intrinsics, Pose(rotation, -rotation @ camera.pose.position))


def _luma(video):
    with av.open(str(video)) as container:
        return [np.frombuffer(f.planes[0], np.uint8).reshape(f.height, -1)[:, :f.width].copy()
                for f in container.decode(video=0)]


@pytest.fixture(scope="module")
def real_clip(make_circle_truth, tmp_path_factory):
    """2 s at quarter size, noise off (positions measured to ~0.05 px): a blinking companion,
    two static lights, a glossy floor, a bump at 1 s, sharpening."""
    run = make_circle_truth(tmp_path_factory.mktemp("real_run"), seconds=3.0)
    camera = render_camera("gopro-hero5-linear-2.7k", scale=4)
    realism = Realism(
        companions=(CompanionLight(offset=OFFSET, period=0.4, duty=0.5),),
        static_lights=STATIC, glossy=GlossyFloor(),
        motion=CameraMotion(bump_time=BUMP_T, bump_rotation=BUMP_DEG),
        processing=ImageProcessing(sharpen=0.6))
    options = RenderOptions(clock=VideoClock(offset=-0.5), room=DarkRoom(noise=False),
                            duration=2.0, realism=realism)
    out = tmp_path_factory.mktemp("real_clip") / "video.mp4"
    render_run(run, out, camera, options)
    folder = out.parent
    return {"dir": folder, "run": run, "luma": _luma(out),
            "camera": Calibration.load(folder / "camera.json").camera,
            "px": pd.read_csv(folder / "truth_px.csv"),
            "lights": pd.read_csv(folder / "truth_lights.csv"),
            "motion": pd.read_csv(folder / "camera_motion.csv"),
            "record": json.loads((folder / "render.json").read_text())}


def test_the_bump_is_recorded_at_the_first_frame_after_its_time(real_clip):
    bump = real_clip["record"]["realism"]["camera_motion"]["bump"]
    motion = real_clip["motion"]
    first = int(np.flatnonzero(motion.t.to_numpy() >= BUMP_T)[0])
    assert bump["frame"] == first and bump["time_s"] == BUMP_T
    assert bump["rotation_deg"] == list(BUMP_DEG)
    np.testing.assert_allclose(motion.loc[first:, ["rx", "ry", "rz"]].to_numpy(),
                               np.tile(np.radians(BUMP_DEG), (len(motion) - first, 1)),
                               rtol=1e-10)  # the CSV keeps 12 significant digits
    assert not motion.loc[:first - 1, ["rx", "ry", "rz"]].to_numpy().any()
    # the recorded image shift is the image centre's floor point moved by the bumped camera
    # (built here on its own, _bumped), not the renderer's own number read back
    camera = real_clip["camera"]
    width, height = camera.intrinsics.size
    centre = np.array([[0.5 * (width - 1), 0.5 * (height - 1)]])
    floor = camera.to_plane(centre, 0.0)
    expected = _bumped(camera, BUMP_DEG).project(floor)[0] - camera.project(floor)[0]
    np.testing.assert_allclose(bump["image_shift_px"], expected, atol=1e-6)
    assert (real_clip["dir"] / "grid_end.png").is_file()


def test_after_the_bump_truth_px_is_the_new_cameras_projection(real_clip):
    px, camera = real_clip["px"], real_clip["camera"]
    first = real_clip["record"]["realism"]["camera_motion"]["bump"]["frame"]
    xyz = px[["led_x", "led_y", "led_z"]].to_numpy()
    before, after = px.frame < first, px.frame >= first
    # the projection of the logged LED point at the row's time: exact up to float rounding
    np.testing.assert_allclose(camera.project(xyz[before]), px.loc[before, ["u", "v"]],
                               atol=1e-6)
    np.testing.assert_allclose(_bumped(camera, BUMP_DEG).project(xyz[after]),
                               px.loc[after, ["u", "v"]], atol=1e-6)
    # and the LED is filmed there: its measured centre within 0.15 px (noise off; H.264 at
    # quarter size moves a centroid by up to ~0.1 px in these clips), in the frames where the
    # blinking companion, 5 px away, is dark (lit, it pulls a plain centroid by ~0.4 px)
    lights = real_clip["lights"]
    dark = lights[(lights.light == "companion0") & (lights.on == 0)].frame.to_numpy()
    assert len(dark) > 10 and (dark < first).any() and (dark >= first).any()
    errors = [np.subtract(led_centroid(real_clip["luma"][n], px.u[n], px.v[n], radius=6),
                          (px.u[n], px.v[n])) for n in dark]
    assert np.nanmax(np.abs(errors)) < 0.15


def test_a_static_lights_pixel_is_its_floor_points_projection_before_and_after(real_clip):
    lights, camera = real_clip["lights"], real_clip["camera"]
    first = real_clip["record"]["realism"]["camera_motion"]["bump"]["frame"]
    moved = _bumped(camera, BUMP_DEG)
    for k, light in enumerate(STATIC):
        rows = lights[lights.light == f"static{k}"]
        assert len(rows) == len(real_clip["luma"]) and (rows.kind == "static").all()
        point = np.array([[light.x, light.y, light.z]])
        for cam, sel in ((camera, rows.frame < first), (moved, rows.frame >= first)):
            np.testing.assert_allclose(rows.loc[sel, ["u", "v"]].to_numpy(),
                                       np.repeat(cam.project(point), sel.sum(), axis=0),
                                       atol=1e-7)  # 12 significant digits of ~600 px
        # filmed where the truth says, on both sides of the bump
        for n in (first - 2, first + 2):
            row = rows[rows.frame == n].iloc[0]
            measured = led_centroid(real_clip["luma"][n], row.u, row.v, radius=5)
            assert np.hypot(*np.subtract(measured, (row.u, row.v))) < 0.15


def test_the_companion_moves_rigidly_with_the_robot_and_blinks(real_clip):
    lights = real_clip["lights"]
    rows = lights[lights.light == "companion0"].reset_index(drop=True)
    px = real_clip["px"]
    truth = read_truth(real_clip["run"])
    # its position minus the marker light's, at its own capture time, in the robot's frame
    robot_t = rows.t.to_numpy() - (-0.5)
    led = truth.led_at(robot_t)
    theta = np.interp(robot_t, truth.t, np.unwrap(truth.pose[:, 2]))
    d = rows[["x", "y", "z"]].to_numpy() - led
    forward = np.cos(theta) * d[:, 0] + np.sin(theta) * d[:, 1]
    left = -np.sin(theta) * d[:, 0] + np.cos(theta) * d[:, 1]
    np.testing.assert_allclose(np.c_[forward, left, d[:, 2]], np.tile(OFFSET, (len(rows), 1)),
                               atol=1e-9)
    # a few pixels from the marker light, as the brief's real footage has it
    gap = np.hypot(rows.u - px.u, rows.v - px.v)
    assert 2.0 < gap.min() and gap.max() < 12.0
    # blinking: lit in about half the frames; where lit it is a bright spot, where dark not
    lit, dark = rows[rows.on == 1], rows[rows.on == 0]
    assert 0.3 < len(lit) / len(rows) < 0.7 and len(dark) > 5
    luma = real_clip["luma"]

    def peak(row):
        u, v = int(round(row.u)), int(round(row.v))
        return luma[int(row.frame)][v - 1:v + 2, u - 1:u + 2].max()

    assert min(peak(r) for r in lit.itertuples()) > 120
    # dark: only the marker light's halo and the floor there (the marker is ~4 px away)
    assert max(peak(r) for r in dark.itertuples()) < 0.7 * min(peak(r) for r in lit.itertuples())


def test_the_glossy_floor_shows_a_dimmer_wider_mirror_image_that_moves(real_clip):
    lights, px, luma = real_clip["lights"], real_clip["px"], real_clip["luma"]
    mirror = lights[lights.light == "marker0.reflection"].reset_index(drop=True)
    np.testing.assert_allclose(mirror.z, -px.led_z, atol=1e-12)
    assert np.ptp(mirror.u) > 20  # it moves with the LED
    for n in (5, 40):
        row = mirror.iloc[n]
        u, v = int(round(row.u)), int(round(row.v))
        spot = luma[n][v, u]
        # brighter than the floor around it, dimmer than the LED's core
        ring = np.r_[luma[n][v - 12, u - 12:u + 13], luma[n][v + 12, u - 12:u + 13]]
        assert np.median(ring) + 8 < spot < luma[n][int(round(px.v[n])), int(round(px.u[n]))]
        measured = led_centroid(luma[n], row.u, row.v, radius=4, threshold=0.0)
        # a wide, dim spot on the tape: its centre within 0.5 px of the mirror point's pixel
        assert np.hypot(*np.subtract(measured, (row.u, row.v))) < 0.5


def _parked(xyz) -> LedPath:
    xyz = np.asarray(xyz, float)
    return LedPath(t=np.array([0.0, 100.0]), led=np.array([xyz, xyz]), pose=np.zeros((2, 3)))


@pytest.mark.parametrize("colour, channel", [("red", 0), ("green", 1), ("blue", 2)])
def test_an_unclipped_lights_core_has_the_lights_colour(colour, channel):
    camera = crop_camera(default_camera(), 1200, 600, 64, 64)
    room = DarkRoom(noise=False)
    origin, direction = camera.unproject(np.array([[32.0, 32.0]]))
    centre = origin + (0.3 - origin[2]) / direction[0, 2] * direction[0]
    background = render_background(camera, room, GridScene())

    def core_rgb(model):
        light = LightSource(_parked(centre), model, LedEvents())
        composer = FrameComposer(camera, background, room, model, light.path, VideoClock(),
                                 LedEvents(), 0, lights=(light,))
        buffer = composer.compose(0)
        yuv = cv2.cvtColor(buffer, cv2.COLOR_YUV2RGB_I420)  # BT.601 like the encoder's input
        return yuv[31:33, 31:33].reshape(-1, 3).mean(axis=0)

    unclipped = core_rgb(marker_light_model(colour, peak=0.5))
    clipped = core_rgb(marker_light_model(colour))
    # unclipped: the light's channel dominates the core by far, and is not saturated
    others = [unclipped[c] for c in range(3) if c != channel]
    assert unclipped[channel] < 250 and unclipped[channel] > 1.5 * max(others)
    # the default (weakest channel saturating) core is white: every channel near the top
    assert clipped.min() > 220


def test_stabilisation_warps_are_recorded_and_truth_follows_each_frame(make_circle_truth,
                                                                       tmp_path):
    run = make_circle_truth(tmp_path / "run", seconds=4.0)
    camera = render_camera("gopro-hero5-linear-2.7k", scale=4)
    motion = CameraMotion(jitter=0.05, jitter_roll=0.1, seed=3)
    options = RenderOptions(clock=VideoClock(offset=-0.5), realism=Realism(motion=motion))
    from sim.render.footage import moving_cameras
    from sim.render.realism import motion_table

    frames = 90
    table = truth_table(camera, read_truth(run), options, frames)
    cameras, rot, shift = moving_cameras(camera, options, frames)
    index = np.arange(frames)
    per_frame = motion_table(camera, cameras, rot, shift, index,
                             options.clock.frame_time(index))
    # each frame's own rotation, drawn independently: sample standard deviation within 35 %
    # of the set one (90 draws: its relative standard error is 1/sqrt(180) = 7.5 %)
    sd = np.degrees(per_frame[["rx", "ry", "rz"]].to_numpy().std(axis=0))
    np.testing.assert_allclose(sd, [0.05, 0.05, 0.1], rtol=0.35)
    for n in (0, 17, 89):
        cam = _bumped(camera, np.degrees(per_frame.loc[n, ["rx", "ry", "rz"]].to_numpy(float)))
        xyz = table.loc[n, ["led_x", "led_y", "led_z"]].to_numpy(float)[None]
        np.testing.assert_allclose(cam.project(xyz)[0], table.loc[n, ["u", "v"]].to_numpy(
            float), atol=1e-6)
    # a pose per frame that is not the last one's
    assert (np.abs(np.diff(per_frame.du)) > 0.01).mean() > 0.9


def test_sharpening_overshoots_edges_and_denoising_quiets_still_pixels_only():
    rng = np.random.default_rng(0)
    edge = np.full((40, 40), 40, np.uint8)
    edge[:, 20:] = 120
    sharp = edge.copy()
    LumaProcessor(ImageProcessing(sharpen=0.6))(0, sharp)
    assert sharp[:, 20].max() > 120 + 5 and sharp[:, 19].min() < 40 - 5  # halos of an USM
    assert (sharp[:, :15] == 40).all() and (sharp[:, 25:] == 120).all()  # flat areas kept
    tnr = LumaProcessor(ImageProcessing(denoise=0.4, denoise_threshold=8.0))
    outputs = []
    for n in range(60):
        frame = np.clip(np.rint(60 + 1.5 * rng.standard_normal((64, 64))), 0, 255).astype(
            np.uint8)
        if n == 59:
            frame[30:34, 30:34] = 200  # a light arrives: it is not blended with the past
        tnr(n, frame)
        outputs.append(frame)
    # a first-order recursive blend of share a leaves sqrt((1 - a) / (1 + a)) of the noise:
    # 0.65 for a = 0.4 (rounding to code values adds ~0.29 in quadrature)
    ratio = np.std(np.array(outputs[20:59], float)) / 1.5
    assert 0.55 < ratio < 0.8
    assert (outputs[59][30:34, 30:34] == 200).all()


def test_hand_laid_tape_lies_on_its_true_centre_line_and_the_truth_follows_it():
    hand = HandLaidTape(seed=4, gaps_per_m=0.0, dirt=0.0)
    scene = GridScene(noise=False, hand_laid=hand)
    camera = default_camera()
    # the crossings' truth is the true tape crossing: ~1 mm from the lattice (offset and
    # wiggle of 0.8 mm each: 1.1 mm RMS per axis)
    indices, uv = grid_intersections(camera, scene)
    ideal = camera.project(scene.lattice_points(indices))
    floor = camera.to_plane(uv, 0.0)[:, :2] - scene.lattice_points(indices)[:, :2]
    rms = np.sqrt(np.mean(floor ** 2))
    assert 0.0006 < rms < 0.002
    assert np.abs(uv - ideal).max() > 0.1
    # along one row, the tape's box-filtered coverage is centred on the true centre line
    i, j = 2, 1
    cu, cv = camera.project(scene.lattice_points(np.array([[i, j]])))[0]
    u0, v0 = int(cu) - 15, int(cv) + 20  # just below the crossing: only line x = i s
    fp = plane_footprint(camera, u0, v0, 30, 1)
    cover = tape_coverage(fp, scene)[0]
    g = scene.floor_to_grid(fp.xy[0])
    measured = (cover * g[:, 0]).sum() / cover.sum()
    params = hand.lines(0, scene.line_indices()[0], scene.extent[2:])
    k = i - scene.line_indices()[0][0]
    expected = i * scene.spacing + hand.centre(params, np.array([k]), np.array([g[:, 1].mean()]))[0]
    # a symmetric band's coverage-weighted centre is its centre line (the line's tilt across
    # 30 px changes it by < 1e-5 m)
    assert abs(measured - expected) < 2e-5
    assert abs(expected - i * scene.spacing) > 1e-4  # and that is not the lattice's line


def test_hand_laid_gaps_dirt_and_the_preset_floor_render(tmp_path):
    from sim.render.preset import realistic_floor

    camera = render_camera("gopro-hero5-linear-2.7k", scale=4)
    plain = GridScene()
    floor = realistic_floor(plain, seed=2)
    assert floor.hand_laid is not None and len(floor.occluders) == 4
    indices, _ = grid_intersections(camera, floor)
    straight, _ = grid_intersections(camera, plain)
    # the chair and any gap hide some crossings, the rest stay
    assert 0.8 * len(straight) < len(indices) < len(straight)
    from sim.render.grid import render_grid_linear

    lit = render_grid_linear(camera, replace(floor, noise=False))
    base = render_grid_linear(camera, replace(plain, noise=False))
    assert np.abs(lit - base).mean() > 0.005  # uneven light, dirt, chair: a different photo


def test_vass_render_realism_writes_the_truth_files(make_circle_truth, tmp_path, capsys):
    run = make_circle_truth(tmp_path / "run", seconds=2.5)
    out = tmp_path / "r" / "video.mp4"
    assert main(["render", str(run), "-o", str(out), "--scale", "4", "--duration", "1.0",
                 "--realism", "--quiet"]) == 0
    record = json.loads((out.parent / "render.json").read_text())
    realism = record["realism"]
    frames = record["frames"]
    assert realism["camera_motion"]["bump"]["frame"] == int(np.ceil(0.4 * frames - 1e-9))
    kinds = pd.read_csv(out.parent / "truth_lights.csv").kind.value_counts().to_dict()
    assert kinds == {"reflection": 4 * frames, "static": 2 * frames, "companion": frames}
    assert record["options"]["led_peak"] == 0.6
    assert record["options"]["floor"]["hand_laid"] is not None
    # a re-render without them removes their stale files
    assert main(["render", str(run), "-o", str(out), "--scale", "4", "--duration", "0.2",
                 "--quiet"]) == 0
    assert not (out.parent / "truth_lights.csv").exists()
    assert not (out.parent / "camera_motion.csv").exists()
    capsys.readouterr()


@pytest.mark.parametrize("argv, words", [
    (["--companion", "12"], "--companion takes 2 or 3"),
    (["--bump", "1", "--bump-rotation", "0.1,0"], "--bump-rotation takes 3"),
    (["--stabilised", "0"], "--stabilised takes a positive"),
    (["--companion", "0,12", "--companion-blink", "0.5:0"], "duty"),
    (["--glossy", "2"], "reflectance"),
])
def test_bad_realism_options_are_one_error_line(make_circle_truth, tmp_path, capsys, argv,
                                                words):
    run = make_circle_truth(tmp_path / "run", seconds=1.0)
    out = tmp_path / "r" / "video.mp4"
    assert main(["render", str(run), "-o", str(out), "--scale", "4", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vass: error:") and words in err[0], err
    assert not out.exists()


@pytest.mark.parametrize("motion", [
    CameraMotion(sag_rate=(0.6, 0.0, -0.3)),
    CameraMotion(bump_time=0.5, bump_rotation=(0.0, 0.0, 0.0), bump_shift=(0.004, -0.002, 0.0)),
])
def test_a_sag_and_a_shifted_bump_are_followed_by_the_truth(make_circle_truth, tmp_path, motion):
    from sim.render.footage import moving_cameras

    run = make_circle_truth(tmp_path / "run", seconds=3.0)
    camera = render_camera("gopro-hero5-linear-2.7k", scale=4)
    options = RenderOptions(clock=VideoClock(offset=-0.5), realism=Realism(motion=motion))
    frames = 60
    table = truth_table(camera, read_truth(run), options, frames)
    cameras, rot, shift = moving_cameras(camera, options, frames)
    times = options.clock.frame_time(np.arange(frames))
    if any(motion.sag_rate):
        # a steady rate: the rotation grows linearly with the frame's time
        np.testing.assert_allclose(rot, np.radians(motion.sag_rate)[None] * times[:, None] / 60,
                                   rtol=1e-12, atol=1e-15)
    for n in (0, frames // 2, frames - 1):
        turn = cv2.Rodrigues(rot[n].reshape(3, 1))[0]
        rotation = turn @ camera.pose.rotation
        position = camera.pose.position + shift[n]
        cam = Camera(camera.intrinsics, Pose(rotation, -rotation @ position))
        xyz = table.loc[n, ["led_x", "led_y", "led_z"]].to_numpy(float)[None]
        np.testing.assert_allclose(cam.project(xyz)[0], table.loc[n, ["u", "v"]].to_numpy(
            float), atol=1e-6)
    if motion.bump_time is not None:
        after = times >= motion.bump_time
        np.testing.assert_allclose(shift[after], np.tile(motion.bump_shift, (after.sum(), 1)))
        assert not shift[~after].any()


def test_vignetting_dims_a_light_by_the_cosine_power():
    from sim.render.led import LedModel, led_patch

    camera = default_camera()
    w, h = camera.intrinsics.size
    origin, direction = camera.unproject(np.array([[0.9 * w, 0.85 * h]]))
    xyz = origin + (0.3 - origin[2]) / direction[0, 2] * direction[0]
    rel = xyz - camera.pose.position
    cos_field = float(rel @ camera.pose.rotation[2] / np.linalg.norm(rel))

    def flux(p):
        patch = led_patch(camera, lambda t: np.broadcast_to(xyz, (*np.shape(t), 3)), 0.0,
                          LedModel(vignetting=p), lambda t: np.ones(np.shape(t)))
        return patch.light.sum()

    # the extra fall-off of cos^2 over cos^1 is one more cosine of the field angle (a still
    # light: every sample of the flux has one more factor cos, the same at each sample)
    assert cos_field < 0.85
    assert flux(2.0) / flux(1.0) == pytest.approx(cos_field, rel=1e-6)


def test_an_occlusion_of_the_marker_light_hides_its_companion_too(make_circle_truth, tmp_path):
    from sim.render.realism import extra_lights

    main_light = LightSource(read_truth(make_circle_truth(tmp_path / "run", seconds=1.0)),
                             marker_light_model(), LedEvents(occlusions=((0.2, 0.4),)))
    (companion,) = extra_lights(Realism(companions=(CompanionLight(period=0.5),)),
                                [("", 0, main_light)], marker_light_model(), 1465.0)
    t = np.array([0.1, 0.3, 0.3])
    assert companion.source.events.hidden(t).tolist() == [False, True, True]
    assert companion.source.events.blink_period == 0.5
