"""Benchmark of ``vass batch``: a campaign on Dask against the same runs one after another.

Footage: four runs of the paper's scenario (HOST, ST, PID, HOST with another seed) filmed at the
full 2.7K by the synthetic GoPro, 5, 10, 15 and 20 s long (1,500 frames in all), calibrated by
the renderer's true camera.json (the calibration is not what is measured here).  Rendered once
into ``$VASS_BENCH_DIR`` (default ``/tmp/vass-bench-batch``) and reused by later runs.

Printed, each against a baseline timed in the same run:

1. speed-up of a campaign on an embedded cluster of 2 workers over the same four runs tracked
   and aligned one after another in one process, as a user would with ``vass track`` and
   ``vass align`` (decoder threads on; figures and ROS bag on, as in the campaign);
2. the engine's overhead per run: a 1-worker campaign against the same work done one after
   another in one process with the same settings (one decoder thread), cluster start, hashing,
   summary and report included;
3. each run's peak worker memory (resident) against its video length;
4. the time of a second invocation of the finished campaign (``vass batch`` as a command, and
   ``vass.batch`` in a running interpreter).

The machine is shared: the load average is printed before and after.

Run: ``.venv/bin/python benchmarks/bench_batch.py [--quick]`` (``--quick``: the first two runs,
once each)
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
from results import emit  # benchmarks/results.py: the RESULT lines

#: (name, controller, seed, seconds of video)
RUNS = (("host-5s", "host", 0, 5.0), ("st-10s", "st", 0, 10.0), ("pid-15s", "pid", 0, 15.0),
        ("host-20s", "host", 1, 20.0))
BENCH_DIR = Path(os.environ.get("VASS_BENCH_DIR", "/tmp/vass-bench-batch"))
REPEATS = int(os.environ.get("VASS_BENCH_REPEATS", "2"))


def film(folder: Path, controller: str, seed: int, seconds: float) -> Path:
    """Simulate and render one run at 2.7K (skipped when already there)."""
    import sim
    from sim.render.footage import RenderOptions, render_run
    from sim.render.placement import default_camera
    from sim.render.timing import VideoClock

    if (folder / "footage" / "render.json").is_file():
        return folder
    run = sim.simulate(controller, "paper", duration=seconds, seed=seed)
    sim.write_run(run, folder / "run")
    options = RenderOptions(seed=seed, clock=VideoClock(offset=0.0), duration=seconds)
    render_run(folder / "run", folder / "footage" / "video.mp4", default_camera(), options)
    return folder


def campaign_file(path: Path, folders: dict[str, Path]) -> Path:
    lines = ["name,video,log,calibration,controller,video_s"]
    for name, controller, _, seconds in RUNS:
        f = folders[name]
        lines.append(f"{name},{f}/footage/video.mp4,{f}/run/log.csv,{f}/footage/camera.json,"
                     f"{controller},{seconds:g}")
    path.write_text("\n".join(lines) + "\n")
    return path


def one_after_another(folders: dict[str, Path], out: Path, threads: bool
                      ) -> tuple[float, dict[str, float]]:
    """Track and align every run in this process, one after the other: wall time (s) and each
    run's CPU time (s, all threads)."""
    from vass.alignment.align_log import align_files
    from vass.formats.track_csv import write_track_csv
    from vass.tracking.track_video import track

    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    cpu: dict[str, float] = {}
    for name, *_ in RUNS:
        cpu_start = time.process_time()
        folder = folders[name]
        run_out = out / name
        run_out.mkdir(parents=True)
        table = track(folder / "footage" / "video.mp4", folder / "footage" / "camera.json",
                      threads=threads).table
        write_track_csv(table, run_out / "track.csv")
        align_files(run_out / "track.csv", folder / "run" / "log.csv", run_out)
        cpu[name] = time.process_time() - cpu_start
    return time.perf_counter() - start, cpu


def campaign(path: Path, out: Path, workers: int) -> tuple[float, pd.DataFrame]:
    import vass

    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    summary = vass.batch(path, out, workers=workers, threads_per_worker=1).summary
    seconds = time.perf_counter() - start
    bad = summary[summary["status"] != "ok"]
    if len(bad):
        raise SystemExit(f"campaign runs failed: {bad[['name', 'reason']].to_dict('records')}")
    return seconds, summary


def main() -> None:
    import argparse
    import warnings

    global RUNS, REPEATS
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="the 5 s and 10 s runs only, each measurement once")
    if parser.parse_args().quick:
        RUNS, REPEATS = RUNS[:2], 1

    warnings.simplefilter("ignore")  # the alignment's notes on short runs are not the point
    BENCH_DIR.mkdir(parents=True, exist_ok=True)
    print(f"load average before: {os.getloadavg()[0]:.2f} (2 cores)")
    t0 = time.perf_counter()
    folders = {name: film(BENCH_DIR / "footage" / name, c, seed, s) for name, c, seed, s in RUNS}
    print(f"footage ready in {time.perf_counter() - t0:.0f} s: {BENCH_DIR / 'footage'}")
    frames = {name: len(pd.read_csv(folders[name] / "footage" / "truth_px.csv"))
              for name, *_ in RUNS}
    path = campaign_file(BENCH_DIR / "campaign.csv", folders)

    # interleaved and repeated, best of REPEATS each: the machine is shared, and the best of
    # several is the figure least disturbed by other work
    serial = two = serial_1 = one = float("inf")
    inside_one = 0.0
    cpu_serial_1: dict[str, float] = {}
    for _ in range(REPEATS):
        serial = min(serial, one_after_another(folders, BENCH_DIR / "serial", threads=True)[0])
        seconds, summary = campaign(path, BENCH_DIR / "out-2", workers=2)
        two = min(two, seconds)
        seconds, cpu = one_after_another(folders, BENCH_DIR / "serial-1", threads=False)
        if seconds < serial_1:
            serial_1, cpu_serial_1 = seconds, cpu
        seconds, summary_1 = campaign(path, BENCH_DIR / "out-1", workers=1)
        if seconds < one:
            one, inside_one = seconds, float(summary_1["seconds"].sum())

    n = len(RUNS)
    total_frames = sum(frames.values())
    print(f"\n{n} runs, {total_frames} frames of 2704x1520 video "
          f"({sum(s for *_, s in RUNS):.0f} s)")
    print(f"one after another, one process (decoder threads on): {serial:6.1f} s")
    print(f"campaign, 2 workers (embedded cluster):              {two:6.1f} s   "
          f"speed-up {serial / two:.2f}x (target >= 1.7x)")
    print(f"one after another, one decoder thread:               {serial_1:6.1f} s")
    print(f"campaign, 1 worker:                                  {one:6.1f} s   "
          f"engine overhead {(one - serial_1) / n:+.2f} s per run = "
          f"{100 * (one - serial_1) / serial_1:+.1f} % (target <= 5 %)")
    emit("batch_2_workers_vs_serial", serial / two, "x", baseline=serial, ratio=serial / two,
         what=f"campaign of {n} 2.7K runs on 2 single-threaded workers, speed against the "
              "same runs one after another in one process (baseline, s)")
    emit("batch_1_worker_overhead", 100 * (one - serial_1) / serial_1, "%", baseline=serial_1,
         what="a 1-worker campaign's time over the same work one after another with one "
              "decoder thread (target <= 5 %)")
    print(f"  of the 1-worker campaign's {one:.1f} s, the runs' own work (track + align, timed "
          f"inside the tasks) took {inside_one:.1f} s: engine time outside the runs "
          f"{(one - inside_one) / n:.2f} s per run = {100 * (one - inside_one) / one:.1f} %")
    print("\nper run (2-worker campaign): video s, frames, wall s, CPU s (in one process, one "
          "decoder thread: CPU s), peak worker RSS")
    table = summary.set_index("name")
    for name, _, _, seconds in RUNS:
        print(f"  {name:9s} {seconds:5.0f} s {frames[name]:6d} frames "
              f"{table.loc[name, 'seconds']:6.1f} s {table.loc[name, 'cpu_seconds']:6.1f} s "
              f"({cpu_serial_1[name]:5.1f} s) {table.loc[name, 'peak_rss_mb']:7.0f} MiB")
    worker_cpu = float(table["cpu_seconds"].sum())
    print(f"  CPU of the runs in the workers / in one process: "
          f"{worker_cpu / sum(cpu_serial_1.values()):.2f} (1 = the engine adds no work to a run)")
    print(f"  wall / CPU of the runs in the workers: "
          f"{float(table['seconds'].sum()) / worker_cpu:.2f}")
    peaks = table["peak_rss_mb"].astype(float)
    if "host-20s" in peaks.index:  # not among --quick's runs
        print(f"  peak RSS, 20 s run / 5 s run: "
              f"{peaks['host-20s'] / peaks['host-5s']:.2f} (flat = 1; video 4x longer)")

    vass_cmd = str(Path(sys.executable).with_name("vass"))
    start = time.perf_counter()
    subprocess.run([vass_cmd, "batch", str(path), "-o", str(BENCH_DIR / "out-2"), "--quiet"],
                   check=True)
    command = time.perf_counter() - start
    import vass

    start = time.perf_counter()
    again = vass.batch(path, BENCH_DIR / "out-2", workers=2)
    inside = time.perf_counter() - start
    assert again.skipped == n
    print(f"\nresume of the finished campaign: {command:.2f} s as a command (interpreter start "
          f"and imports included), {inside:.2f} s inside Python (target <= 5 s)")
    emit("batch_resume_s", command, "s", baseline=5.0,
         what="vass batch of a finished campaign as a command (nothing to do), against 5 s")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
