"""Rendering speed of a scene (two robots, four coloured lights) against a single-LED run.

The two-robots scene is simulated (``--seconds`` of it, 12 by default), then, at 2.7K with the
default camera and options, the same ``--frames`` frames are rendered alternately from the
scene folder (``sim.render.scene_footage.render_scene``) and from alpha's run folder alone
(``sim.render.footage.render_run``, one white LED), ``--repeats`` times each; the floor map is
computed once and shared, so only composition and encoding are timed (``RenderResult.seconds``).
Prints both frame rates (median) and their ratio.

Run: ``.venv/bin/python benchmarks/bench_scene_render.py [--frames N] [--repeats R]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from results import emit  # noqa: E402 - benchmarks/results.py: the RESULT lines

from sim.render.footage import RenderOptions, render_run  # noqa: E402
from sim.render.grid import floor_map  # noqa: E402
from sim.render.placement import default_camera  # noqa: E402
from sim.render.scene_footage import render_scene  # noqa: E402
from sim.render.timing import VideoClock  # noqa: E402
from sim.scene import make_scene, simulate_scene, write_scene  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=12.0)
    parser.add_argument("--quick", action="store_true", help="40 frames, 2 repeats")
    args = parser.parse_args()
    if args.quick:
        args.frames, args.repeats = min(args.frames, 40), min(args.repeats, 2)
    camera = default_camera()
    clock = VideoClock(offset=-5.0)  # footage from robot time 5 s: both robots moving
    options = RenderOptions(clock=clock, duration=args.frames * clock.period + 1e-6)
    with tempfile.TemporaryDirectory() as tmp:
        folder = write_scene(simulate_scene(make_scene("two-robots"), duration=args.seconds),
                             Path(tmp) / "scene")
        floor = floor_map(camera, options.floor)
        rates = {"single": [], "scene": []}
        for _ in range(args.repeats):
            single = render_run(folder / "alpha", Path(tmp) / "single" / "video.mp4", camera,
                                options, floor=floor)
            rates["single"].append(single.frames / single.seconds)
            scene = render_scene(folder, Path(tmp) / "scene_video" / "video.mp4", camera,
                                 options, floor=floor)
            rates["scene"].append(scene.frames / scene.seconds)
    single, scene = (statistics.median(rates[k]) for k in ("single", "scene"))
    ratios = [b / a for a, b in zip(rates["single"], rates["scene"], strict=True)]
    print(f"2.7K, {args.frames} frames, {args.repeats} alternating repeats")
    for label, key, value in (("single LED run", "single", single),
                              ("two-robot scene", "scene", scene)):
        each = ", ".join(f"{r:.1f}" for r in rates[key])
        print(f"{label:17s}: {value:6.1f} frames/s  ({each})")
    print(f"scene / single   : {statistics.median(ratios):.2f}x (median of pairs; "
          f"{min(ratios):.2f}-{max(ratios):.2f})")
    emit("scene_render_vs_single", statistics.median(ratios), "x", baseline=single,
         ratio=statistics.median(ratios),
         what="rendering the two-robot scene (four lights) against a single-LED run (baseline, "
              "frames/s), 2.7K")


if __name__ == "__main__":
    main()
