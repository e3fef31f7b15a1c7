"""Rendering speed: is ``vass render`` encode-bound at 2.7K?

Measured side by side in one run, on the default camera and options (noise on, 60 Mbit/s x264
ultrafast), for an LED circling at 0.25 m/s:

- **encode only**: N frames, rendered beforehand and held in memory (16 distinct frames in
  turn; x264 looks back only 1-3 frames, so the cycle does not make them cheaper to encode),
  fed to the same encoder settings;
- **render + encode**: the same N frames composed on the fly and encoded, as ``vass render``;
- **compose only**: the per-frame work alone (noise, LED neighbourhood, 4:2:0 planes);
- **naive compose**: what the per-frame work would cost done the direct way (fresh Gaussian
  noise for all 3 x 4 M samples in linear RGB, the LED added, the whole frame through the
  transfer curve and RGB -> Y'CbCr), for a few frames.

Prints frames per second and the ratios; the issue's target is render / encode >= 0.8.  The
two timed runs alternate (encode, render, encode, render, ...) so a load change on the shared
machine hits both; the median ratio is reported.

Accuracy of the truth (``--accuracy``, on by default): 1 s clips of the same circle, noise-free
and with the default noise, decoded; the LED's brightness-weighted centre
(:func:`sim.render.measure.led_centroid`) against ``truth_px`` (the row's own mid-exposure),
and, as the baseline, against a global-shutter truth (the LED at the frame's timestamp plus
half the exposure), to show what the rolling-shutter fixed point is worth.  The issue's bounds:
0.05 px noise-free, 0.3 px median with noise.

Run: ``.venv/bin/python benchmarks/bench_render.py [--frames N] [--repeats R] [--quick]``

Also timed (``--command-seconds``, default 10): ``vass render`` as a command on a run of that
length, against the encoder alone on as many frames, in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from results import emit  # benchmarks/results.py: the RESULT lines

from sim.render.dark_room import render_background
from sim.render.encoder import open_h264, yuv420p_frame
from sim.render.footage import RenderOptions, compose_and_encode, effective_camera
from sim.render.frames import FrameComposer
from sim.render.led import led_patch
from sim.render.placement import default_camera
from sim.render.truth import LedPath
from sim.render.yuv import rgb_to_ycbcr, subsample, transfer


def circle_path(seconds: float = 30.0) -> LedPath:
    t = np.arange(0.0, seconds, 0.001)
    x, y, theta = np.cos(0.25 * t), np.sin(0.25 * t), 0.25 * t + np.pi / 2
    led = np.stack([x + 0.1 * np.cos(theta), y + 0.1 * np.sin(theta), np.full_like(t, 0.3)],
                   axis=1)
    return LedPath(t=t, led=led, pose=np.stack([x, y, theta], axis=1))


def encode(buffers, frames: int, path: Path, camera, options) -> float:
    """Encoding alone: frames made beforehand (``VideoFrame`` objects, pts set as written)."""
    w, h = camera.intrinsics.size
    ready = [yuv420p_frame(b) for b in buffers]
    start = time.perf_counter()
    with open_h264(path, w, h, options.clock.fps, options.encoder) as writer:
        for n in range(frames):
            writer.write_frame(ready[n % len(ready)])
    return frames / (time.perf_counter() - start)


def render_encode(composer: FrameComposer, frames: int, path: Path, camera, options) -> float:
    """What ``vass render`` does per frame: :func:`sim.render.footage.compose_and_encode`."""
    w, h = camera.intrinsics.size
    start = time.perf_counter()
    with open_h264(path, w, h, options.clock.fps, options.encoder) as writer:
        compose_and_encode(composer, writer, frames)
    return frames / (time.perf_counter() - start)


def naive_frame(composer: FrameComposer, n: int, rng: np.random.Generator) -> np.ndarray:
    bg = composer.background
    room = composer.room
    linear = bg.linear.astype(np.float32)
    patch = led_patch(composer.camera, composer.led_at, float(composer.clock.frame_time(n)),
                      composer.led, composer.flux_at)
    if patch is not None:
        ph, pw = patch.light.shape
        linear[patch.v0:patch.v0 + ph, patch.u0:patch.u0 + pw] += patch.light[..., None]
    sigma = np.sqrt(np.maximum(linear, 0) * room.full_well + room.read_noise**2) / room.full_well
    linear += sigma * rng.standard_normal(linear.shape, dtype=np.float32)
    y, cb, cr = rgb_to_ycbcr(transfer(linear))
    planes = [y, subsample(cb), subsample(cr)]
    return np.concatenate([np.clip(np.rint(p), 0, 255).astype(np.uint8).reshape(-1, y.shape[1])
                           for p in planes])


def accuracy(camera, path: LedPath, seconds: float = 1.0) -> None:
    import av

    from sim.render.dark_room import DarkRoom
    from sim.render.footage import render_video
    from sim.render.measure import led_centroid
    from sim.render.timing import VideoClock
    from sim.render.truth import frame_truth

    for label, noise in (("noise-free", False), ("default noise", True)):
        options = RenderOptions(clock=VideoClock(offset=-0.5), room=DarkRoom(noise=noise),
                                duration=seconds)
        with tempfile.TemporaryDirectory() as tmp:
            video = Path(tmp) / "clip.mp4"
            result = render_video(path, camera, video, options)
            truth = frame_truth(camera, path, options.clock, np.arange(result.frames))
            with av.open(str(video)) as container:
                luma = [np.frombuffer(f.planes[0], np.uint8).reshape(f.height, -1)[:, :f.width]
                        .copy() for f in container.decode(video=0)]
        intr = camera.intrinsics
        naive_t = options.clock.frame_time(np.arange(result.frames)) + 0.5 * intr.exposure_time
        naive = camera.project(path.led_at(options.clock.to_robot(naive_t)))
        ours, base = [], []
        for n, y in enumerate(luma):
            c = np.array(led_centroid(y, truth.u[n], truth.v[n]))
            ours.append(np.hypot(*(c - truth[["u", "v"]].to_numpy()[n])))
            base.append(np.hypot(*(c - naive[n])))
        ours, base = np.array(ours), np.array(base)
        print(f"{label:14s}: centroid - truth_px  median {np.median(ours):.4f} px, "
              f"max {ours.max():.4f} px ({len(ours)} frames, {result.bitrate / 1e6:.1f} Mbit/s)")
        print(f"{'':14s}  centroid - global-shutter truth  median {np.median(base):.3f} px "
              f"(ratio to ours {np.median(base) / np.median(ours):.0f}x)")


def whole_command(seconds: float, buffers, camera, options) -> tuple[float, float]:
    """``vass render`` as a command (a ``seconds`` run of the paper's HOST scenario at 2.7K,
    start-up, floor, grid image and sidecars included) and the encoder alone on as many
    frames: both in frames per second."""
    import subprocess
    import sys

    vass = [sys.executable, "-m", "vass.cli.main"]
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        subprocess.run([*vass, "simulate", "-o", str(run), "--duration", f"{seconds + 3:g}",
                        "--quiet"], check=True)
        start = time.perf_counter()
        subprocess.run([*vass, "render", str(run), "-o", str(Path(tmp) / "clip.mp4"),
                        "--duration", f"{seconds:g}", "--quiet"], check=True)
        command_s = time.perf_counter() - start
        import pandas as pd

        frames = len(pd.read_csv(Path(tmp) / "truth_px.csv"))
        encode_fps = encode(buffers, frames, Path(tmp) / "enc.mp4", camera, options)
    return frames / command_s, encode_fps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=45, help="frames per timed run")
    parser.add_argument("--repeats", type=int, default=3, help="alternating timed runs each")
    parser.add_argument("--no-accuracy", dest="accuracy", action="store_false",
                        help="skip the accuracy clips")
    parser.add_argument("--command-seconds", type=float, default=10.0,
                        help="seconds of video of the whole-command run (0: none)")
    parser.add_argument("--quick", action="store_true",
                        help="2 alternating runs, a 5 s whole-command run, no accuracy clips")
    args = parser.parse_args()
    if args.quick:
        args.repeats, args.accuracy = min(args.repeats, 2), False
        args.command_seconds = min(args.command_seconds, 5.0)

    options = RenderOptions()
    camera = effective_camera(default_camera(), options.clock)
    w, h = camera.intrinsics.size
    path = circle_path()
    t0 = time.perf_counter()
    background = render_background(camera, options.room, options.floor)
    composer = FrameComposer(camera, background, options.room, options.led, path, options.clock,
                             options.events, options.seed)
    setup = time.perf_counter() - t0
    buffers = [composer.compose(n).copy() for n in range(16)]

    start = time.perf_counter()
    for n in range(args.frames):
        composer.compose(n)
    compose_fps = args.frames / (time.perf_counter() - start)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    naive_n = 5
    for n in range(naive_n):
        naive_frame(composer, n, rng)
    naive_fps = naive_n / (time.perf_counter() - start)

    enc, ren = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            enc.append(encode(buffers, args.frames, Path(tmp) / "enc.mp4", camera, options))
            ren.append(render_encode(composer, args.frames, Path(tmp) / "ren.mp4", camera,
                                     options))
        size = (Path(tmp) / "ren.mp4").stat().st_size
    bitrate = 8 * size / (args.frames * options.clock.period)
    ratios = [r / e for r, e in zip(ren, enc, strict=True)]
    print(f"image {w}x{h}, {args.frames} frames x {args.repeats} alternating runs, "
          f"x264 {options.encoder.preset}, {options.encoder.maxrate / 1e6:.0f} Mbit/s target")
    print(f"one-off background + noise fields: {setup:.1f} s")
    print(f"encode only      : {statistics.median(enc):6.2f} frames/s  (runs: "
          f"{', '.join(f'{x:.2f}' for x in enc)})")
    print(f"render + encode  : {statistics.median(ren):6.2f} frames/s  (runs: "
          f"{', '.join(f'{x:.2f}' for x in ren)})")
    print(f"compose only     : {compose_fps:6.1f} frames/s")
    print(f"naive compose    : {naive_fps:6.2f} frames/s  (fresh RGB noise, whole-frame "
          "conversion)")
    print(f"achieved bitrate : {bitrate / 1e6:.1f} Mbit/s")
    print(f"render/encode throughput ratio: median {statistics.median(ratios):.3f} "
          f"(runs: {', '.join(f'{x:.3f}' for x in ratios)}; target >= 0.8)")
    print(f"compose speed-up over naive: {compose_fps / naive_fps:.1f}x")
    print(f"real time at {float(options.clock.fps):.2f} fps: "
          f"{statistics.median(ren) / float(options.clock.fps):.2f}x")
    emit("render_vs_encode", statistics.median(ratios), "x",
         baseline=statistics.median(enc), ratio=statistics.median(ratios),
         what=f"compose + encode of {args.frames} 2.7K frames against encoding them alone "
              "(baseline, frames/s; steady state)")
    if args.command_seconds > 0:
        command_fps, encode_fps = whole_command(args.command_seconds, buffers, camera, options)
        print(f"vass render, whole command, {args.command_seconds:g} s: {command_fps:6.2f} "
              f"frames/s; encoding as many frames alone {encode_fps:6.2f} frames/s: "
              f"{command_fps / encode_fps:.3f}x (target >= 0.9)")
        emit("render_command_vs_encode", command_fps / encode_fps, "x", baseline=encode_fps,
             ratio=command_fps / encode_fps,
             what=f"vass render as a command ({args.command_seconds:g} s 2.7K run, start-up "
                  "and sidecars included) against encoding as many frames alone (baseline, "
                  "frames/s; target >= 0.9x)")
    if args.accuracy:
        accuracy(camera, path)


if __name__ == "__main__":
    main()
