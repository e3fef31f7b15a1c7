"""Several robots in one scene: the scene folder, the passes in its truth, and its footage
(every light where the camera puts it, coloured lights with white cores and coloured rims)."""

import json

import numpy as np
import pandas as pd
import pytest

from calib import Calibration
from sim.render.dark_room import DarkRoom, render_background
from sim.render.frames import FrameComposer, LedEvents, LightSource
from sim.render.grid import GridScene
from sim.render.led import marker_light_model
from sim.render.placement import crop_camera, default_camera
from sim.render.timing import VideoClock
from sim.render.truth import LedPath
from vass.cli.main import main
from vass_base.marker_file import read_marker_file


@pytest.fixture(scope="module")
def scene_dir(tmp_path_factory):
    """The two-robots scene, whole (75 s per robot: the passes are in cycles 1 to 3)."""
    out = tmp_path_factory.mktemp("scene") / "two"
    assert main(["simulate", "--scene", "two-robots", "-o", str(out), "--quiet"]) == 0
    return out


def test_the_scene_folder_holds_a_run_per_robot_and_the_marker(scene_dir):
    record = json.loads((scene_dir / "scene.json").read_text())
    assert record["kind"] == "vass-scene" and record["scene"] == "two-robots"
    assert record["marker"] == "marker.json"
    assert [(r["name"], r["run"], r["controller"], r["seed"]) for r in record["robots"]] == [
        ("alpha", "alpha", "host", 0), ("beta", "beta", "pid", 1)]
    for name in ("alpha", "beta"):
        assert all((scene_dir / name / f).is_file() for f in ("log.csv", "truth.csv",
                                                              "meta.json"))
    markers = read_marker_file(scene_dir / "marker.json")
    kinds = [[(li.colour, li.x, li.y, li.z) for li in r.lights] for r in markers.robots]
    assert kinds == [[("red", 0.125, 0.0, 0.3), ("blue", -0.125, 0.0, 0.3)],
                     [("green", 0.125, 0.0, 0.3), ("white", -0.125, 0.0, 0.3)]]
    assert not markers.identical_markers
    # each run's truth.csv carries its front light as the LED (vass render DIR/alpha alone)
    truth = pd.read_csv(scene_dir / "alpha" / "truth.csv")
    np.testing.assert_allclose(truth.led_x, truth.x + 0.125 * np.cos(truth.theta), atol=1e-9)


def test_the_paths_cross_and_the_robots_pass_without_touching(scene_dir):
    record = json.loads((scene_dir / "scene.json").read_text())
    (pair,) = record["closest_approach"]
    a = pd.read_csv(scene_dir / "alpha" / "truth.csv")
    b = pd.read_csv(scene_dir / "beta" / "truth.csv")
    # recomputed here from the truth: lights at +-0.125 m along each heading
    la = [np.stack([a.x + k * np.cos(a.theta), a.y + k * np.sin(a.theta)], 1)
          for k in (0.125, -0.125)]
    lb = [np.stack([b.x + k * np.cos(b.theta), b.y + k * np.sin(b.theta)], 1)
          for k in (0.125, -0.125)]
    least = np.min([np.linalg.norm(p - q, axis=1) for p in la for q in lb], axis=0)
    assert least.min() == pytest.approx(pair["light_distance_m"], abs=0.002)  # 10 ms sampling
    assert pair["body_gap_m"] > 0.02 and not pair["collides"]
    # one pass per cycle, in cycles 1, 2 and 3, at most half a metre between lights
    assert len(pair["passes"]) == 3 and pair["light_distance_m"] < 0.5
    assert [int(p["t_s"] // (8 * np.pi)) for p in pair["passes"]] == [0, 1, 2]
    # the paths cross: beta's reference runs inside and outside alpha's circle
    rb = np.hypot(b.x, b.y)
    assert (rb < 0.95).any() and (rb > 1.05).any()


def test_both_robots_stay_in_the_default_cameras_view(scene_dir):
    camera = default_camera()
    width, height = camera.intrinsics.size
    for name in ("alpha", "beta"):
        t = pd.read_csv(scene_dir / name / "truth.csv").iloc[::50]
        for k in (0.125, -0.125):
            xyz = np.stack([t.x + k * np.cos(t.theta), t.y + k * np.sin(t.theta),
                            np.full(len(t), 0.3)], 1)
            uv = camera.project(xyz)
            assert uv[:, 0].min() > 40 and uv[:, 0].max() < width - 40
            assert uv[:, 1].min() > 40 and uv[:, 1].max() < height - 40


def test_scene_footage_has_truth_per_light_and_pose_per_robot(scene_dir, tmp_path):
    out = tmp_path / "video.mp4"
    assert main(["render", str(scene_dir), "-o", str(out), "--scale", "4", "--duration", "0.3",
                 "--quiet"]) == 0
    for name in ("video.mp4", "truth_px.csv", "truth_pose.csv", "marker.json", "camera.json",
                 "grid.png", "render.json"):
        assert (tmp_path / name).is_file(), name
    px = pd.read_csv(tmp_path / "truth_px.csv")
    pose = pd.read_csv(tmp_path / "truth_pose.csv")
    assert list(px.columns) == ["frame", "t", "robot", "light", "u", "v", "visible", "robot_t",
                                "led_x", "led_y", "led_z"]
    frames = px.frame.max() + 1
    assert len(px) == 4 * frames and len(pose) == 2 * frames
    camera = Calibration.load(tmp_path / "camera.json").camera
    # every light where the camera projects it, at its own capture time
    np.testing.assert_allclose(camera.project(px[["led_x", "led_y", "led_z"]].to_numpy()),
                               px[["u", "v"]].to_numpy(), atol=1e-6)
    for robot in ("alpha", "beta"):
        truth = pd.read_csv(scene_dir / robot / "truth.csv")
        for light, k in ((0, 0.125), (1, -0.125)):
            rows = px[(px.robot == robot) & (px.light == light)]
            th = np.interp(rows.robot_t, truth.t, np.unwrap(truth.theta))
            np.testing.assert_allclose(rows.led_x, np.interp(rows.robot_t, truth.t, truth.x)
                                       + k * np.cos(th), atol=1e-6)
            np.testing.assert_allclose(rows.led_y, np.interp(rows.robot_t, truth.t, truth.y)
                                       + k * np.sin(th), atol=1e-6)
            # the light's row sets its time: t - frame time = read-out delay of v + exposure/2
            intr = camera.intrinsics
            delay = rows.t - rows.frame * 1001 / 30000
            np.testing.assert_allclose(delay, intr.rolling_shutter_delay(rows.v.to_numpy())
                                       + intr.exposure_time / 2, atol=1e-5)
        mean_t = px[px.robot == robot].groupby("frame").t.mean().to_numpy()
        np.testing.assert_allclose(pose[pose.robot == robot].t, mean_t, atol=1e-12)
    assert json.loads((tmp_path / "marker.json").read_text()) == json.loads(
        (scene_dir / "marker.json").read_text())


def _parked(xyz) -> LedPath:
    xyz = np.asarray(xyz, float)
    return LedPath(t=np.array([0.0, 100.0]), led=np.array([xyz, xyz]), pose=np.zeros((2, 3)))


@pytest.fixture(scope="module")
def coloured_frame():
    """Four still lights, red, green, blue, white, 0.3 m apart in a noise-free window."""
    camera = crop_camera(default_camera(), 1024, 560, 512, 256)
    room = DarkRoom(noise=False)
    origin, direction = camera.unproject(np.array([[256.0, 128.0]]))
    centre = origin + (0.3 - origin[2]) / direction[0, 2] * direction[0]
    colours = ("red", "green", "blue", "white")
    lights = tuple(LightSource(_parked((centre[0] + 0.15 * (i - 1.5), centre[1], 0.3)),
                               marker_light_model(c), LedEvents())
                   for i, c in enumerate(colours))
    background = render_background(camera, room, GridScene())
    composer = FrameComposer(camera, background, room, lights[0].model, lights[0].path,
                             VideoClock(), LedEvents(), 0, lights=lights)
    buffer = composer.compose(0)
    h, w = 256, 512
    y = buffer[:h].astype(float)
    cb = buffer[h:h + h // 4].reshape(h // 2, w // 2).astype(float)
    cr = buffer[h + h // 4:].reshape(h // 2, w // 2).astype(float)
    uv = camera.project(np.array([src.path.led[0] for src in lights]))
    return dict(zip(colours, uv, strict=True)), y, cb, cr, background


@pytest.mark.parametrize("colour, sign_cb, sign_cr", [("red", None, 1), ("blue", 1, None),
                                                      ("green", -1, -1), ("white", 0, 0)])
def test_a_coloured_light_has_a_white_core_and_its_colour_around_it(coloured_frame, colour,
                                                                    sign_cb, sign_cr):
    uv, y, cb, cr, background = coloured_frame
    u, v = uv[colour]
    # the core clips in all three channels: Y' at the top of the video range
    core = y[int(round(v)) - 1:int(round(v)) + 2, int(round(u)) - 1:int(round(u)) + 2]
    assert core.min() >= 234
    # a ring of 2-4 chroma samples (4-8 px) around the core carries the light's colour
    cv, cu = np.mgrid[0:cb.shape[0], 0:cb.shape[1]]
    r = np.hypot(2 * cu + 0.5 - u, 2 * cv + 0.5 - v)
    ring = (r > 4) & (r < 8)
    dcb = cb[ring].mean() - background.cb[ring].mean()
    dcr = cr[ring].mean() - background.cr[ring].mean()
    for delta, sign in ((dcb, sign_cb), (dcr, sign_cr)):
        if sign == 0:
            assert abs(delta) < 1.0  # white: neutral within a code value
        elif sign is not None:
            assert np.sign(delta) == sign and abs(delta) > 3, (colour, dcb, dcr)
    if colour == "red":
        assert cr[ring].mean() > 128
    if colour == "blue":
        assert cb[ring].mean() > 128


def test_overlapping_lights_sum_their_light_before_the_transfer_curve():
    camera = crop_camera(default_camera(), 1224, 632, 128, 128)
    room = DarkRoom(noise=False)
    background = render_background(camera, room, GridScene())
    origin, direction = camera.unproject(np.array([[64.0, 64.0]]))
    p = origin + (0.3 - origin[2]) / direction[0, 2] * direction[0]
    red = LightSource(_parked((p[0], p[1], 0.3)), marker_light_model("red"))
    blue = LightSource(_parked((p[0] + 0.01, p[1], 0.3)), marker_light_model("blue"))

    def frame(*lights):
        return FrameComposer(camera, background, room, lights[0].model, lights[0].path,
                             VideoClock(), LedEvents(), 0, lights=lights).compose(0)

    both = frame(red, blue).astype(int)
    # 1 cm apart (5 px), their halos overlap: the pair is not either light alone, and it is
    # brighter than each alone where the halos meet (light adds before the curve)
    alone_red, alone_blue = frame(red).astype(int), frame(blue).astype(int)
    assert (both[:128] >= np.maximum(alone_red[:128], alone_blue[:128]) - 1).all()
    assert (both[:128] > np.maximum(alone_red[:128], alone_blue[:128])).sum() > 100


def test_the_twins_scene_has_the_same_runs_with_identical_markers(tmp_path):
    out = tmp_path / "twins"
    assert main(["simulate", "--scene", "two-robots-twins", "--duration", "2", "-o", str(out),
                 "--quiet"]) == 0
    markers = read_marker_file(out / "marker.json")
    assert markers.identical_markers
    assert [[li.colour for li in r.lights] for r in markers.robots] == [["red", "blue"]] * 2
    record = json.loads((out / "scene.json").read_text())
    assert record["scene"] == "two-robots-twins" and record["identical_markers"]
    # a robot's run folder of a scene renders alone, as any run (its front light as the LED)
    video = tmp_path / "alone" / "video.mp4"
    assert main(["render", str(out / "beta"), "-o", str(video), "--scale", "4",
                 "--clock-offset", "0", "--duration", "0.2", "--quiet"]) == 0
    alone = pd.read_csv(video.parent / "truth_px.csv")
    # single-run columns; 5 frames end their exposure within 0.2 s
    assert list(alone.columns) == ["frame", "t", "u", "v", "visible", "robot_t", "led_x",
                                   "led_y", "led_z"] and len(alone) == 5


def test_options_a_scene_sets_itself_are_refused(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["simulate", "--scene", "two-robots", "--controller", "st", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--controller" in err[0] and err[0].startswith("vass: error: ")
    assert not out.exists()


def test_a_large_light_is_a_wider_spot_with_four_times_the_flux():
    from sim.render.led import led_patch

    camera = default_camera()
    origin, direction = camera.unproject(np.array([[1352.0, 760.0]]))
    p = origin + (0.3 - origin[2]) / direction[0, 2] * direction[0]

    def patch(model):
        return led_patch(camera, lambda t: np.broadcast_to(p, (*np.shape(t), 3)), 0.0, model,
                         lambda t: np.ones(np.shape(t)))

    small, large = patch(marker_light_model(size="small")), patch(marker_light_model(
        size="large"))
    assert large.light.sum() / small.light.sum() == pytest.approx(4.0, rel=1e-6)
    # the 20 mm diffuser's image is wider: second moment of the core (bloom is 6 % of flux)
    def spread(light):
        v, u = np.mgrid[0:light.shape[0], 0:light.shape[1]]
        core = np.where(light > 0.05 * light.max(), light, 0.0)
        cu = (core * u).sum() / core.sum()
        return (core * (u - cu) ** 2).sum() / core.sum()

    assert spread(large.light) > 2.0 * spread(small.light)


def test_a_scenes_realism_gives_each_robot_its_companion_and_unclipped_lights(scene_dir,
                                                                            tmp_path):
    out = tmp_path / "real" / "video.mp4"
    assert main(["render", str(scene_dir), "-o", str(out), "--scale", "4", "--duration", "0.4",
                 "--realism", "--quiet"]) == 0
    record = json.loads((tmp_path / "real" / "render.json").read_text())
    # --realism's led_peak: every light's strongest channel peaks at 0.6 (unclipped colour)
    for light in record["scene"]["lights"]:
        assert light["brightness"] * max(light["colour"]) == pytest.approx(0.6)
    lights = pd.read_csv(tmp_path / "real" / "truth_lights.csv")
    px = pd.read_csv(tmp_path / "real" / "truth_px.csv")
    pose = pd.read_csv(tmp_path / "real" / "truth_pose.csv")
    for robot in ("alpha", "beta"):
        comp = lights[(lights.robot == robot) & (lights.kind == "companion")].reset_index()
        front = px[(px.robot == robot) & (px.light == 0)].reset_index()
        th = pose[pose.robot == robot].theta.to_numpy()
        d = comp[["x", "y"]].to_numpy() - front[["led_x", "led_y"]].to_numpy()
        # (-15, 10) mm in the robot's frame from its first light; the two capture times
        # differ by the rows between them (< 1 ms: < 0.1 mm at the robots' speeds)
        forward = np.cos(th) * d[:, 0] + np.sin(th) * d[:, 1]
        left = -np.sin(th) * d[:, 0] + np.cos(th) * d[:, 1]
        np.testing.assert_allclose(forward, -0.015, atol=2e-4)
        np.testing.assert_allclose(left, 0.010, atol=2e-4)
    assert set(lights.kind) == {"companion", "static", "reflection"}
