"""Tracking speed and accuracy (issue 5), on the renderer's 2.7K GoPro-like footage.

Speed, side by side in one run on the same file, the same PyAV decoder and threads:

- **bare luma decode**: decode every frame and take its Y plane (``frame.planes[0]`` viewed with
  its stride), nothing else: the baseline;
- **track**: ``vass.track`` on the same file (dark level, windowed search, centroid, tracker,
  metres, uncertainty);
- the two alternate (decode, track, decode, track, ...) so a load change on the shared machine
  hits both; the median of the per-pair ratios is reported (target >= 0.9);
- for the record: a decode through ``to_ndarray(format="gray")`` (why the tracker views the
  plane instead) and tracking with the action-shot recorder on.

Peak memory: ``vass.track`` in a fresh process on the first third and on all of the frames
(resident set's high-water mark, ``VmHWM``), against a bare decode in a fresh process: flat in
the video's length means the two tracking figures agree.

Accuracy, when the footage's ``truth_px.csv`` (and the run's ``truth.csv``) are at hand:

- pixel error against ``truth_px.csv`` on the frames with the LED in view, for the band-pass
  centre (the default), the weighted centroid, the Gaussian fit, and ``trackpy.locate`` (the
  field's usual tool) on the same frames (each given a window of the frame around the true
  position, and its best of a few diameters);
- capture-time error against ``truth_px.csv``'s ``t``;
- position error against ``truth.csv`` interpolated at the track's ``t`` minus the render's clock
  offset, with the renderer's true camera and with ``vass calibrate``'s calibration (whose floor
  frame may differ from the world's by a lattice translation and a multiple of 90 degrees: only
  that is removed);
- flags: visible frames found, occluded frames missing, frames on a distractor, and the RMS of the
  position errors in units of the rows' ``sigma_x, sigma_y`` (1 = honest uncertainty).

The whole command (``--command``): ``vass track VIDEO --calib C -o DIR/track.csv --quiet`` in a
fresh process, timed from its launch to its exit (imports, the checks before the first frame,
tracking, writing the files, the interpreter's shutdown), alternating with the bare decode above
(in this process, from ``av.open`` to the last frame); the median of the per-pair ratios
decode / command is reported (target >= 0.9), with the command's start-up (launch to the
first frame), finish (last frame to ``main`` returning) and exit (to the process's end).

Run::

    .venv/bin/python benchmarks/bench_track.py                       # renders 12 s of HOST
    .venv/bin/python benchmarks/bench_track.py RENDER/video.mp4 --calib calib.json
    .venv/bin/python benchmarks/bench_track.py RENDER/video.mp4 --calib calib.json --command

Without a video it simulates the HOST paper run and renders its first ``--seconds`` at full
2.7K with the reflection and the second light (``vass render``), then calibrates from its
``grid.png`` (``vass calibrate``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import av
import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from results import emit  # noqa: E402 - benchmarks/results.py: the RESULT lines

import vass  # noqa: E402
from calib.calibration import Calibration  # noqa: E402
from vass.actionshot import TrailRecorder  # noqa: E402
from vass.tracking.metric import to_metres  # noqa: E402


def decode_luma(path: Path, gray: bool = False, frames: int | None = None) -> float:
    """Frames per second of a bare decode that takes each frame's luma (view or grey copy)."""
    start = time.perf_counter()
    n = 0
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        for frame in container.decode(stream):
            if frames is not None and n >= frames:
                break
            if gray:
                luma = frame.to_ndarray(format="gray")
            else:
                plane = frame.planes[0]
                luma = np.frombuffer(plane, np.uint8).reshape(frame.height, plane.line_size)
            _ = luma[0, 0]
            n += 1
    return n / (time.perf_counter() - start)


class _FramesInMemory:
    """Stands in for a VideoSource over frames decoded beforehand (for the per-frame cost)."""

    def __init__(self, info, frames) -> None:
        self.info, self._frames = info, frames

    def frames(self):
        return iter(self._frames)


def per_frame_work_ms(path: Path, calibration: Calibration, frames: int,
                      start: int = 0) -> tuple[float, int]:
    """Milliseconds of tracking work per frame with the decoding taken out: the tracker's loop
    over frames ``start .. start + frames`` decoded into memory beforehand (one thread, as in a
    real run).  Returns the figure and the number of whole-frame searches made."""
    from vass.tracking.frame_loop import new_counts, run_frame_loop
    from vass.tracking.frame_timing import resolve_timing
    from vass.tracking.metric import scale_px_per_m
    from vass.tracking.track_led import LedRows, led_step
    from vass.tracking.track_video import TrackOptions
    from vass.tracking.tracker import LedTracker
    from vass.video import LumaFrame, open_video

    with open_video(path) as source:
        info = source.info
        kept = []
        for frame in source.frames():
            if frame.index < start:
                continue
            kept.append(LumaFrame(frame.index - start, frame.time, frame.luma.copy()))
            if len(kept) >= frames:
                break
    opts = TrackOptions()
    tracker = LedTracker(opts.tracker, scale_px_per_m(calibration, opts.marker_height),
                         (info.width, info.height))
    counts = new_counts()
    begin = time.process_time()
    timing = resolve_timing(calibration, path)
    step = led_step(info, timing, opts, tracker, LedRows(), counts)
    run_frame_loop(_FramesInMemory(info, kept), step)
    return 1e3 * (time.process_time() - begin) / len(kept), counts["full_frame_searches"]


def track_fps(path: Path, calibration: Calibration, **options) -> tuple[float, pd.DataFrame]:
    start = time.perf_counter()
    table = vass.track(path, calibration, **options).table
    return len(table) / (time.perf_counter() - start), table


_MEMORY_CHILD = """
import sys
sys.path.insert(0, {root!r})
mode, path, calib, frames = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
if mode == "decode":
    import av, numpy as np
    with av.open(path) as c:
        s = c.streams.video[0]; s.thread_type = "AUTO"
        for k, f in enumerate(c.decode(s)):
            p = f.planes[0]; np.frombuffer(p, np.uint8)[0]
            if k + 1 >= frames: break
else:
    import vass
    vass.track(path, calib, max_frames=frames)
# VmHWM is this process image's own high-water mark; ru_maxrss would also count the parent's
# pages copied at fork, before exec.
print(next(int(line.split()[1]) for line in open("/proc/self/status") if line.startswith("VmHWM")))
"""


def peak_memory_mb(mode: str, path: Path, calib: Path, frames: int) -> float:
    code = _MEMORY_CHILD.format(root=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code, mode, str(path), str(calib), str(frames)],
                         capture_output=True, text=True, check=True)
    return int(out.stdout.strip().splitlines()[-1]) / 1024.0


#: ``vass track`` as its script runs it (``vass.cli.main.main`` on ``sys.argv``), with the times
#: (wall, and the process's CPU) of its first and last frame noted (a generator around the frame
#: loop's frames) and written to the file named by the first argument when ``main`` returns.
_COMMAND_CHILD = """
import sys, time, json
marks = {}
def note(name, first=False):
    if not (first and name in marks):
        marks[name] = (time.time(), time.process_time())
import vass.tracking.frame_loop as loop
frames_up_to = loop.frames_up_to
def noted(frames, max_frames):
    for frame in frames_up_to(frames, max_frames):
        note("first_frame", first=True)
        yield frame
        note("last_frame")
loop.frames_up_to = noted
from vass.cli.main import main
out, sys.argv = sys.argv[1], ["vass"] + sys.argv[2:]
try:
    status = main()
finally:
    note("main_returned")
    open(out, "w").write(json.dumps(marks))
sys.exit(status)
"""


def command_seconds(video: Path, calib: Path, folder: Path) -> dict[str, float]:
    """Wall times (s) of one ``vass track`` command in a fresh process: ``total`` (launch to
    exit), ``startup`` (launch to the first frame), ``frames`` (first to last frame),
    ``finish`` (last frame to ``main`` returning: the table, the files) and ``exit`` (to the
    process's end); and the process's CPU seconds (all its threads) in the same spans
    (``cpu_startup``, ...: what a loaded machine's waiting leaves out)."""
    marks_path = folder / "marks.json"
    argv = ["track", str(video), "--calib", str(calib), "-o", str(folder / "track.csv"),
            "--quiet"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    cpu_before = _children_cpu()
    start = time.time()
    subprocess.run([sys.executable, "-c", _COMMAND_CHILD, str(marks_path), *argv], env=env,
                   check=True)
    end, cpu = time.time(), _children_cpu() - cpu_before
    (w1, c1), (w2, c2), (w3, c3) = (json.loads(marks_path.read_text())[k] for k in
                                    ("first_frame", "last_frame", "main_returned"))
    return {"total": end - start, "startup": w1 - start, "frames": w2 - w1, "finish": w3 - w2,
            "exit": end - w3, "cpu_startup": c1, "cpu_frames": c2 - c1, "cpu_finish": c3 - c2,
            "cpu_exit": cpu - c3}


def _children_cpu() -> float:
    """CPU seconds (user and system) of this process's finished children."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def command_part(video: Path, calib: Path, repeats: int, folder: Path) -> None:
    """The whole ``vass track`` command against the bare decode, alternating."""
    print(f"\n== the whole command against a bare decode (load average "
          f"{os.getloadavg()[0]:.1f})")
    decode_s, decode_cpu, runs = [], [], []
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        decode_luma(video)
        decode_s.append(time.perf_counter() - start)
        decode_cpu.append(time.process_time() - cpu)
        runs.append(command_seconds(video, calib, folder))
        print("decode {:.2f} s ({:.2f} s CPU); vass track {}".format(
            decode_s[-1], decode_cpu[-1], ", ".join(f"{k} {v:.2f} s"
                                                    for k, v in runs[-1].items())), flush=True)
    ratios = [d / r["total"] for d, r in zip(decode_s, runs, strict=True)]
    median = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    print(f"decode / command: median {statistics.median(ratios):.3f} (runs "
          f"{', '.join(f'{x:.3f}' for x in ratios)}; target >= 0.9); medians: start-up "
          f"{median['startup']:.2f} s, finish {median['finish']:.2f} s, exit "
          f"{median['exit']:.2f} s; load average {os.getloadavg()[0]:.1f} at the end")
    emit("track_command_vs_decode", statistics.median(ratios), "x",
         baseline=statistics.median(decode_s), ratio=statistics.median(ratios),
         what="the whole vass track command (fresh process, launch to exit) against a bare "
              "threaded luma decode of the same file (baseline, s); target >= 0.9x")
    emit("track_command_fixed_s", median["startup"] + median["finish"] + median["exit"], "s",
         what="vass track's start-up (launch to the first frame) and finish (last frame to "
              "exit), medians; target < 1 s")
    fixed_cpu = median["cpu_startup"] + median["cpu_finish"] + median["cpu_exit"]
    print(f"CPU seconds: start-up {median['cpu_startup']:.2f}, frames {median['cpu_frames']:.2f} "
          f"(bare decode {statistics.median(decode_cpu):.2f}), finish "
          f"{median['cpu_finish']:.2f}, exit {median['cpu_exit']:.2f}")
    emit("track_command_fixed_cpu_s", fixed_cpu, "s",
         what="CPU seconds of vass track's start-up and finish (one thread each: near their "
              "wall time on an idle machine), medians")


def trackpy_errors(path: Path, truth: pd.DataFrame, frames: list[int], diameter: int,
                   half: int = 32) -> np.ndarray:
    """trackpy.locate on a window around the true position of each of ``frames``."""
    import trackpy

    trackpy.quiet()
    wanted = set(frames)
    rows = truth.set_index("frame")
    errors = []
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        for k, frame in enumerate(container.decode(stream)):
            if k not in wanted:
                continue
            plane = frame.planes[0]
            luma = np.frombuffer(plane, np.uint8).reshape(frame.height, plane.line_size)
            u, v = rows.loc[k, "u"], rows.loc[k, "v"]
            u0, v0 = max(0, int(u) - half), max(0, int(v) - half)
            crop = np.ascontiguousarray(luma[v0:int(v) + half, u0:int(u) + half]).astype(float)
            found = trackpy.locate(crop, diameter, preprocess=True, characterize=False)
            if len(found) == 0:
                errors.append(np.nan)
                continue
            d = np.hypot(found["x"] + u0 - u, found["y"] + v0 - v)
            errors.append(float(d.min()))
    return np.array(errors)


def trackpy_whole_frame_seconds(path: Path, index: int) -> float:
    """Seconds trackpy.locate (d = 15) takes on one whole frame."""
    import trackpy

    trackpy.quiet()
    with av.open(str(path)) as container:
        for k, frame in enumerate(container.decode(video=0)):
            if k == index:
                luma = frame.to_ndarray()[: frame.height].astype(float)
                break
    start = time.perf_counter()
    trackpy.locate(luma, 15, minmass=2000, characterize=False)
    return time.perf_counter() - start


def lattice_aligned(xy: np.ndarray, truth_xy: np.ndarray, spacing: float) -> np.ndarray:
    """``xy`` rotated by the multiple of 90 degrees and shifted by the lattice vector that
    bring it closest to ``truth_xy``: the freedom a grid calibration has in placing its floor
    frame, and nothing else."""
    best, best_rms = xy, np.inf
    for k in range(4):
        c, s = np.cos(k * np.pi / 2), np.sin(k * np.pi / 2)
        rotated = xy @ np.array([[c, s], [-s, c]])
        offset = np.nanmedian(truth_xy - rotated, axis=0)
        shift = np.round(offset / spacing) * spacing
        moved = rotated + shift
        rms = np.sqrt(np.nanmean(np.sum((moved - truth_xy) ** 2, axis=1)))
        if rms < best_rms:
            best, best_rms = moved, rms
    return best


def _stats(values: np.ndarray, scale: float = 1.0) -> str:
    v = np.asarray(values, dtype=float) * scale
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return "n/a"
    return (f"RMS {np.sqrt(np.mean(v ** 2)):.4f}, p99 {np.percentile(v, 99):.4f}, "
            f"max {v.max():.4f} (n = {len(v)})")


def render_footage(folder: Path, seconds: float) -> tuple[Path, Path]:
    """Simulate the HOST paper run, render its first seconds at 2.7K and calibrate."""
    vass_cli = [sys.executable, "-m", "vass.cli.main"]
    run = folder / "run"
    subprocess.run([*vass_cli, "simulate", "--controller", "host", "-o", str(run), "--quiet"],
                   check=True)
    video = folder / "render" / "video.mp4"
    print(f"rendering {seconds:.0f} s of 2.7K footage (slow: the renderer is encode-bound) ...",
          flush=True)
    subprocess.run([*vass_cli, "render", str(run), "--duration", str(seconds), "--reflection",
                    "--second-light", "-o", str(video), "--quiet"], check=True)
    calib = folder / "calib.json"
    subprocess.run([*vass_cli, "calibrate", str(video.parent / "grid.png"), "-o", str(calib),
                    "--quiet", "--no-plot"], check=True)
    return video, calib


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("video", nargs="?", help="footage (default: render some)")
    parser.add_argument("--calib", help="calibration (default: calib.json beside the video's "
                                        "folder, else the renderer's camera.json)")
    parser.add_argument("--seconds", type=float, default=12.0,
                        help="seconds of footage to render when no video is given")
    parser.add_argument("--repeats", type=int, default=3, help="alternating speed runs")
    parser.add_argument("--trackpy-every", type=int, default=5,
                        help="compare trackpy on every N-th visible frame")
    parser.add_argument("--max-frames", type=int, default=None,
                        help="use only the first N frames (all parts)")
    parser.add_argument("--speed-only", action="store_true",
                        help="measure speed only (no memory, no accuracy)")
    parser.add_argument("--command", action="store_true",
                        help="time the whole vass track command (a fresh process) against the "
                             "bare decode, and nothing else")
    parser.add_argument("--quick", action="store_true",
                        help="6 s of footage, 2 speed runs, trackpy on every 15th frame, no "
                             "memory part")
    args = parser.parse_args()
    if args.quick:
        args.seconds, args.repeats = min(args.seconds, 6.0), min(args.repeats, 2)
        args.trackpy_every = max(args.trackpy_every, 15)

    with tempfile.TemporaryDirectory() as tmp:
        if args.video is None:
            video, calib_path = render_footage(Path(tmp), args.seconds)
        else:
            video = Path(args.video)
            calib_path = Path(args.calib) if args.calib else None
            if calib_path is None:
                for candidate in (video.parent.parent / "calib.json", video.parent / "calib.json",
                                  video.parent / "camera.json"):
                    if candidate.is_file():
                        calib_path = candidate
                        break
        calibration = Calibration.load(calib_path)
        info_frames = None
        with av.open(str(video)) as container:
            s = container.streams.video[0]
            info_frames = s.frames
            size = (s.codec_context.width, s.codec_context.height)
            seconds = float(s.duration * s.time_base) if s.duration else None
        bitrate = 8 * video.stat().st_size / seconds / 1e6 if seconds else float("nan")
        print(f"footage: {video} ({size[0]}x{size[1]}, {info_frames} frames, "
              f"{bitrate:.1f} Mbit/s); calibration: {calib_path}")

        if args.command:
            command_part(video, calib_path, args.repeats, Path(tmp))
            return

        # -- speed ---------------------------------------------------------------------
        decode_runs, track_runs, table = [], [], None
        limit = args.max_frames
        for _ in range(args.repeats):
            decode_runs.append(decode_luma(video, frames=limit))
            fps, table = track_fps(video, calibration, max_frames=limit)
            track_runs.append(fps)
        ratios = [t / d for t, d in zip(track_runs, decode_runs, strict=True)]
        gray_fps = decode_luma(video, gray=True, frames=limit)
        recorder = TrailRecorder(strobe_every=30)
        shot_fps, _ = track_fps(video, calibration, recorder=recorder, max_frames=limit)
        median_decode = statistics.median(decode_runs)
        print("\n== speed (frames/s; decoder threads AUTO on both)")
        print(f"bare luma decode : {median_decode:7.1f}  (runs "
              f"{', '.join(f'{x:.1f}' for x in decode_runs)})")
        print(f"vass.track       : {statistics.median(track_runs):7.1f}  (runs "
              f"{', '.join(f'{x:.1f}' for x in track_runs)})")
        print(f"track / decode   : median {statistics.median(ratios):.3f} (runs "
              f"{', '.join(f'{x:.3f}' for x in ratios)}; target >= 0.9)")
        emit("track_vs_decode", statistics.median(ratios), "x", baseline=median_decode,
             ratio=statistics.median(ratios),
             what="vass.track of 2.7K footage (one LED) against a bare threaded luma decode "
                  "(baseline, frames/s; target >= 0.9x)")
        print(f"with action shots: {shot_fps:7.1f}  ({shot_fps / median_decode:.3f} x decode)")
        print(f"decode via to_ndarray(gray): {gray_fps:.1f} ({gray_fps / median_decode:.3f} x "
              "the plane view)")
        summary = table.attrs["summary"]
        print(f"whole-frame searches: {summary['full_frame_searches']} of {summary['frames']} "
              "frames")
        span = min(len(table), 300)
        for first, what in ((0, "from the start (acquisition: the LED stands still)"),
                            (len(table) - span, "later, while tracking")):
            work, searches = per_frame_work_ms(video, calibration, span, first)
            print(f"tracking work per frame, decoding taken out, {span} frames {what}: "
                  f"{work:.2f} ms CPU ({searches} whole-frame searches; "
                  f"{work * median_decode / 10:.1f} % of a frame at {median_decode:.0f} "
                  "frames/s)")

        if args.speed_only:
            return

        # -- memory (not in --quick: three fresh processes) ----------------------------
        n = len(table)
        if not args.quick:
            third = max(n // 3, 30)
            decode_mb = peak_memory_mb("decode", video, calib_path, n)
            short_mb = peak_memory_mb("track", video, calib_path, third)
            long_mb = peak_memory_mb("track", video, calib_path, n)
            print("\n== peak memory (resident high-water mark, fresh process)")
            print(f"bare decode, {n} frames : {decode_mb:7.1f} MB")
            print(f"track, {third} frames      : {short_mb:7.1f} MB")
            print(f"track, {n} frames     : {long_mb:7.1f} MB  ({long_mb / short_mb:.3f} x "
                  "the short run: flat in length)")

        # -- accuracy ------------------------------------------------------------------
        truth_px_path = video.parent / "truth_px.csv"
        if not truth_px_path.is_file():
            print("\n(no truth_px.csv beside the video: accuracy not measured)")
            return
        truth_px = pd.read_csv(truth_px_path)
        m = table.merge(truth_px, on="frame", suffixes=("", "_true"))
        visible = m.visible == 1
        ok = visible & (m.flag == "ok")
        err_px = np.hypot(m.u - m.u_true, m.v - m.v_true)
        print("\n== detection and flags")
        print(f"frames with the LED in view: {int(visible.sum())}; found ok "
              f"{int(ok.sum())}, ambiguous {int((visible & (m.flag == 'ambiguous')).sum())}, "
              f"missing {int((visible & (m.flag == 'missing')).sum())}")
        print(f"frames without it (occluded / out of view): {int((~visible).sum())}; flagged "
              f"missing {int((~visible & (m.flag == 'missing')).sum())}")
        print(f"frames reported > 3 px from the LED (on a distractor): "
              f"{int(((m.flag != 'missing') & (err_px > 3)).sum())}")

        print("\n== pixel error against truth_px.csv (px), ok rows")
        print(f"vass band-pass (default): {_stats(err_px[ok])}")
        for method, label in (("weighted", "vass weighted centroid "), ("gaussian",
                                                                        "vass Gaussian fit      ")):
            _, other = track_fps(video, calibration, method=method, max_frames=limit)
            mo = other.merge(truth_px, on="frame", suffixes=("", "_true"))
            oko = (mo.visible == 1) & (mo.flag == "ok")
            print(f"{label}: {_stats(np.hypot(mo.u - mo.u_true, mo.v - mo.v_true)[oko])}")
        frames = m.frame[ok].tolist()[:: args.trackpy_every]
        best_trackpy = np.inf
        for diameter in (7, 11, 15):
            tp = trackpy_errors(video, truth_px, frames, diameter)
            print(f"trackpy.locate d={diameter:2d}   : {_stats(tp)}"
                  f"  ({int(np.isnan(tp).sum())} frames not found)")
            best_trackpy = min(best_trackpy, float(np.sqrt(np.nanmean(np.square(tp)))))
        ours_same = err_px[m.frame.isin(frames)]
        print(f"vass on those frames   : {_stats(ours_same)}")
        emit("led_centre_px", float(np.sqrt(np.mean(np.square(ours_same)))), "px",
             baseline=best_trackpy,
             what=f"LED centre against the renderer's truth, RMS over {len(frames)} frames, "
                  "against trackpy.locate's best diameter handed a window at the true position")
        print("(trackpy is given a 64 px window around the true position; vass finds the LED "
              "itself)")
        whole = trackpy_whole_frame_seconds(video, frames[0])
        print(f"trackpy.locate d=15 on a whole frame: {whole:.2f} s "
              f"({1 / whole:.2f} frames/s, against {statistics.median(track_runs):.1f} for "
              "vass.track)")

        print("\n== capture time against truth_px.csv t (ms), ok rows")
        print(f"|t - t_true|: {_stats(np.abs(m.t - m.t_true)[ok], 1e3)}")

        render = json.loads((video.parent / "render.json").read_text())
        run = Path(render.get("run", ""))
        run_truth = next((folder / "truth.csv" for folder in (run, video.parent / run,
                                                              video.parent.parent / run)
                          if (folder / "truth.csv").is_file()), run / "truth.csv")
        if not run_truth.is_file():
            print("(the run's truth.csv is not at hand: metric accuracy not measured)")
            return
        truth = pd.read_csv(run_truth)
        drift = 1e-6 * float(render.get("clock_drift_ppm", 0.0))
        robot_t = (m.t - float(render["clock_offset_s"])) / (1.0 + drift)
        truth_xy = np.stack([np.interp(robot_t, truth.t, truth.led_x),
                             np.interp(robot_t, truth.t, truth.led_y)], axis=1)
        height = float(np.median(truth.led_z))
        print(f"\n== position error against truth.csv (mm), ok rows, LED at {height:.3f} m")
        camera = Calibration.load(video.parent / "camera.json")
        xy_true_cam = to_metres(camera, m[["u", "v"]].to_numpy(), height)
        e_cam = np.hypot(*(xy_true_cam - truth_xy).T)
        print(f"with the true camera       : {_stats(e_cam[ok], 1e3)}")
        spacing = calibration.grid_spacing or 0.2
        xy_cal = lattice_aligned(m[["x", "y"]].to_numpy(), truth_xy, spacing)
        e_cal = np.hypot(*(xy_cal - truth_xy).T)
        print(f"with {calib_path.name:22s}: {_stats(e_cal[ok], 1e3)}")
        d = xy_cal - truth_xy
        z = np.concatenate([d[ok, 0] / m.sigma_x[ok], d[ok, 1] / m.sigma_y[ok]])
        print(f"error / sigma, RMS over x and y: {np.sqrt(np.mean(z ** 2)):.2f} "
              "(1 = the stated uncertainty is right)")


if __name__ == "__main__":
    main()
