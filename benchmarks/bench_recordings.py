"""Benchmark of real-recording features (issue 12): codecs and rates, a stepping exposure,
chapters.  Every figure comes with a baseline measured in the same run.

1. Tracking accuracy and speed on renderer footage (2.7K, the HERO5 Linear profile) in H.264
   and HEVC at 29.97 and 59.94 fps: the LED centre against ``truth_px.csv`` (px RMS), the
   position against the true LED (mm RMS, through the true camera), the capture time's largest
   error, and frames/s of ``vass.track`` as a ratio to a bare luma decode of the same file
   (alternating runs; the issue asks >= 0.9x).
2. Capture times with a 4x exposure step (1/120 s -> 1/30 s at 2 s, as auto exposure does):
   largest error with each frame's own exposure (the renderer's exposure.csv, the synthetic
   SHUT) against the same track timed with the calibration's single exposure (the baseline).
3. Chapters: the H.264 29.97 footage cut into three GoPro-named chapters; the largest
   difference of every track column against the single file's track.

Run: ``.venv/bin/python benchmarks/bench_recordings.py [--seconds 4]`` (renders five clips,
two in HEVC: a few minutes on two cores).
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_track import decode_luma  # noqa: E402
from results import emit  # noqa: E402 - benchmarks/results.py: the RESULT lines

import vass  # noqa: E402
from calib.calibration import Calibration  # noqa: E402
from calib.profiles import load_intrinsics  # noqa: E402
from sim.render.chapters import split_into_chapters  # noqa: E402
from sim.render.encoder import EncoderSettings  # noqa: E402
from sim.render.exposure import parse_exposure  # noqa: E402
from sim.render.footage import RenderOptions, render_run  # noqa: E402
from sim.render.placement import default_camera  # noqa: E402
from sim.render.timing import VideoClock, parse_frame_rate  # noqa: E402

ENTRIES = {"29.97": "gopro-hero5black-linear-2704x1520@29970-no-eis",
           "59.94": "gopro-hero5black-linear-2704x1520@59940-no-eis"}


def _circle_truth(folder: Path, seconds: float) -> Path:
    spec = importlib.util.spec_from_file_location("video_conftest",
                                                  ROOT / "tests" / "video" / "conftest.py")
    sys.path.append(str(ROOT / "tests"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.write_circle_truth(folder, seconds=seconds + 1.0)


def render(run: Path, out: Path, rate: str, codec: str, seconds: float,
           exposure: str | None = None) -> Path:
    base = default_camera()
    camera = type(base)(load_intrinsics(ENTRIES[rate]), base.pose)
    options = RenderOptions(clock=VideoClock(fps=parse_frame_rate(rate), offset=-0.5),
                            encoder=EncoderSettings(codec=codec), duration=seconds,
                            exposure=parse_exposure(exposure) if exposure else None)
    started = time.perf_counter()
    result = render_run(run, out, camera, options)
    print(f"  rendered {out.parent.name}: {result.frames} frames in "
          f"{time.perf_counter() - started:.0f} s", flush=True)
    return out


def accuracy(table: pd.DataFrame, truth: pd.DataFrame) -> dict:
    ok = (table["flag"] == "ok").to_numpy() & truth["visible"].to_numpy(bool)
    du = np.hypot(table["u"] - truth["u"], table["v"] - truth["v"])[ok]
    dxy = np.hypot(table["x"] - truth["led_x"], table["y"] - truth["led_y"])[ok]
    dt = np.abs(table["t"] - truth["t"])[ok]
    return {"ok": int(ok.sum()), "rows": len(table), "px": float(np.sqrt(np.mean(du ** 2))),
            "mm": 1e3 * float(np.sqrt(np.mean(dxy ** 2))), "dt_us": 1e6 * float(dt.max())}


def speed(video: Path, calibration: Calibration, repeats: int) -> tuple[float, float]:
    decode, track = [], []
    for _ in range(repeats):
        decode.append(decode_luma(video))
        start = time.perf_counter()
        table = vass.track(video, calibration).table
        track.append(len(table) / (time.perf_counter() - start))
    ratios = [t / d for t, d in zip(track, decode, strict=True)]
    return statistics.median(decode), statistics.median(ratios)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="seconds per clip")
    parser.add_argument("--repeats", type=int, default=3, help="alternating speed runs")
    parser.add_argument("--cases", default="h264-29.97,hevc-29.97,h264-59.94,hevc-59.94",
                        help="comma-separated codec-rate cases of part 1")
    parser.add_argument("--part1-only", action="store_true", help="skip parts 2 and 3")
    parser.add_argument("--quick", action="store_true",
                        help="H.264 at 59.94 only (the case nearest its bound), 2 speed "
                             "runs, no chapters part")
    args = parser.parse_args()
    if args.quick:
        args.cases, args.repeats = "h264-59.94", min(args.repeats, 2)
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run = _circle_truth(tmp / "run", args.seconds)
        print("== 1. codecs and rates (2.7K, HERO5 Linear entries)")
        clips = {}
        for name in cases:
            kind, rate = name.split("-")
            codec = "libx265" if kind == "hevc" else "libx264"
            clips[name] = render(run, tmp / name / "video.mp4", rate, codec, args.seconds)
        for name, video in clips.items():
            calibration = Calibration.load(video.parent / "camera.json")
            truth = pd.read_csv(video.parent / "truth_px.csv")
            acc = accuracy(vass.track(video, calibration).table, truth)
            decode_fps, ratio = speed(video, calibration, args.repeats)
            print(f"{name:11s} {acc['ok']}/{acc['rows']} ok, centre {acc['px']:.4f} px RMS, "
                  f"position {acc['mm']:.3f} mm RMS, capture time max error "
                  f"{acc['dt_us']:.1f} us; bare decode {decode_fps:.1f} frames/s, "
                  f"tracking {ratio:.2f} x decode", flush=True)
            emit(f"track_vs_decode_{name.replace('.', '_').replace('-', '_')}", ratio, "x",
                 ratio=ratio, what=f"vass track of a {args.seconds:g} s 2.7K {name} clip, speed "
                                   f"against a bare decode ({decode_fps:.1f} frames/s; target "
                                   ">= 0.9x)")

        if args.part1_only:
            return
        print("\n== 2. capture times through a 4x exposure step (1/120 s -> 1/30 s at 2 s)")
        video = render(run, tmp / "stepped" / "video.mp4", "29.97", "libx264", args.seconds,
                       exposure="0:1/120,2:1/30")
        calibration = Calibration.load(video.parent / "camera.json")
        truth = pd.read_csv(video.parent / "truth_px.csv")
        table = vass.track(video, calibration).table
        own = accuracy(table, truth)
        nominal_file = tmp / "nominal.csv"
        pd.DataFrame({"frame": np.arange(len(truth)),
                      "exposure_s": calibration.intrinsics.exposure_time}).to_csv(
            nominal_file, index=False)
        nominal = accuracy(vass.track(video, calibration,
                                      exposure_file=str(nominal_file)).table, truth)
        print(f"each frame's exposure : {own['ok']}/{own['rows']} ok, capture time max error "
              f"{own['dt_us']:.1f} us, position {own['mm']:.3f} mm RMS")
        print(f"calib.json's exposure : capture time max error {nominal['dt_us'] / 1e3:.2f} ms "
              f"(baseline; {nominal['dt_us'] / max(own['dt_us'], 1e-3):.0f} x larger)")
        emit("capture_time_exposure_step_us", own["dt_us"], "us", baseline=nominal["dt_us"],
             what="capture time through a 4x exposure step, max error, against one nominal "
                  "exposure (baseline; target 100 us)")

        if args.quick:
            return
        print("\n== 3. chapters (H.264 29.97 footage in three GoPro-named chapters)")
        single = clips.get("h264-29.97") or render(run, tmp / "h264-29.97" / "video.mp4",
                                                   "29.97", "libx264", args.seconds)
        folder = tmp / "chapters"
        folder.mkdir()
        chapters = split_into_chapters(single, single.stat().st_size // 3 + 1, family="GH",
                                       recording=42, out_dir=folder)
        calibration = Calibration.load(single.parent / "camera.json")
        one = vass.track(single, calibration).table
        joined = vass.track(chapters[0], calibration).table
        columns = ["t", "u", "v", "x", "y", "sigma_x", "sigma_y"]
        worst = max(float(np.nanmax(np.abs(joined[c].to_numpy() - one[c].to_numpy())))
                    for c in columns)
        same_flags = bool((joined["flag"] == one["flag"]).all())
        print(f"{', '.join(p.name for p in chapters)}: {len(joined)} rows vs {len(one)}; "
              f"largest difference over {', '.join(columns)}: {worst:.2e}; flags equal: "
              f"{same_flags}")


if __name__ == "__main__":
    main()
