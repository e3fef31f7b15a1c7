"""Benchmark of ``vass batch``'s default engine shape against the same runs one after another.

Footage: three runs of the paper's scenario (HOST, ST, PID) filmed at the full 2.7K, 10 s each
(``--quick``: two runs of 5 s), calibrated by the renderer's true camera.json.  Rendered once
into ``$VASS_BENCH_DIR`` (default ``/tmp/vass-bench-shape``) and reused.

Timed in the same run, alternately (loop, batch, loop, batch) so that a load change on a shared
machine hits both, as commands a user types:

- **loop**: ``vass track`` then ``vass align`` for each run, one after another (decoder threads
  on, figures on);
- **batch**: ``vass batch`` with its default shape (workers x decoder threads, chosen from the
  cores and the machine's measured scaling; its ``vass: engine:`` line is printed).  The
  scaling measurement is made (and cached) before the timed runs.

- **batch, 1 worker**: ``vass batch --workers 1`` (its decoder gets the spare cores, two on
  2 cores), timed only where the default shape is not already one worker (else the default's
  figures are the 1-worker figures).

Printed: the times and the ratio loop / batch (the issue's target: >= 1.0 on 2 cores), the
best of the repeats of each, and the **1-worker overhead per run**: (1-worker campaign - loop)
/ runs, in seconds and in per cent of the loop's time per run, i.e. 100 (T_1worker - T_loop) /
T_loop (target <= 5 %; both sides are commands that pay their interpreter's start and
imports, as a user's loop does).  Also the CPU seconds of each (this process's waited-for
children, all their threads: ``RUSAGE_CHILDREN``), where the campaign's extra work shows
whatever the load.

Run: ``.venv/bin/python benchmarks/bench_batch_shape.py [--quick] [--repeats R]``
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from results import emit  # noqa: E402

BENCH_DIR = Path(os.environ.get("VASS_BENCH_DIR", "/tmp/vass-bench-shape"))
#: The command as a user runs it (the script beside this interpreter), else the module.
_SCRIPT = Path(sys.executable).with_name("vass")
VASS = ([str(_SCRIPT)] if _SCRIPT.exists()
        else [sys.executable, "-m", "vass.cli.main"])


def film(folder: Path, controller: str, seconds: float) -> Path:
    """Simulate and render one run at 2.7K (skipped when already there)."""
    import sim
    from sim.render.footage import RenderOptions, render_run
    from sim.render.placement import default_camera
    from sim.render.timing import VideoClock

    if (folder / "footage" / "render.json").is_file():
        return folder
    run = sim.simulate(controller, "paper", duration=seconds)
    sim.write_run(run, folder / "run")
    options = RenderOptions(clock=VideoClock(offset=0.0), duration=seconds)
    render_run(folder / "run", folder / "footage" / "video.mp4", default_camera(), options)
    return folder


def children_cpu_s() -> float:
    """CPU seconds (user + system) of this process's finished children so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def loop(folders: list[Path], out: Path) -> float:
    """``vass track`` + ``vass align`` per run, one after another (s)."""
    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    for folder in folders:
        run_out = out / folder.name
        subprocess.run([*VASS, "track", str(folder / "footage" / "video.mp4"), "--calib",
                        str(folder / "footage" / "camera.json"), "-o",
                        str(run_out / "track.csv"), "--quiet"], check=True)
        subprocess.run([*VASS, "align", str(run_out / "track.csv"), str(folder / "run" /
                        "log.csv"), "-o", str(run_out), "--quiet"], check=True)
    return time.perf_counter() - start


def batch(campaign: Path, out: Path, *extra: str) -> tuple[float, str]:
    """``vass batch`` with its default shape or ``extra`` options (s), and its ``vass:
    engine:`` line."""
    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    done = subprocess.run([*VASS, "batch", str(campaign), "-o", str(out), *extra], check=True,
                          capture_output=True, text=True)
    seconds = time.perf_counter() - start
    shape = next((line for line in done.stderr.splitlines()
                  if line.startswith("vass: engine:")), "vass: engine: (not said)")
    return seconds, shape


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="two runs of 5 s")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    runs = (("host", 5.0), ("st", 5.0)) if args.quick else (("host", 10.0), ("st", 10.0),
                                                             ("pid", 10.0))
    print(f"load average before: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    folders = [film(BENCH_DIR / f"{c}-{s:g}s", c, s) for c, s in runs]
    campaign = BENCH_DIR / f"campaign-{len(runs)}.csv"
    campaign.write_text("name,video,log,calibration\n" + "".join(
        f"{f.name},{f}/footage/video.mp4,{f}/run/log.csv,{f}/footage/camera.json\n"
        for f in folders))
    from vass.campaign.engine import machine_cores
    from vass.campaign.shape import SHAPE_ENV, engine_shape, machine_scaling

    if not os.environ.get(SHAPE_ENV):
        machine_scaling(machine_cores())  # measured (once) before anything is timed
    default_one = engine_shape(tasks=len(runs), quiet=True).workers == 1
    times: dict[str, list[float]] = {"loop": [], "batch": [], "one": []}
    cpus: dict[str, list[float]] = {"loop": [], "batch": [], "one": []}
    shape = one_shape = ""

    def timed(kind: str, what, *args) -> str:
        cpu = children_cpu_s()
        result = what(*args)
        seconds, line = result if isinstance(result, tuple) else (result, "")
        times[kind].append(seconds)
        cpus[kind].append(children_cpu_s() - cpu)
        return line

    for _ in range(max(1, args.repeats)):
        timed("loop", loop, folders, BENCH_DIR / "out-loop")
        shape = timed("batch", batch, campaign, BENCH_DIR / "out-batch")
        if not default_one:
            one_shape = timed("one", batch, campaign, BENCH_DIR / "out-one", "--workers", "1")
    if default_one:
        times["one"], cpus["one"], one_shape = times["batch"], cpus["batch"], shape
    best = {kind: min(seconds) for kind, seconds in times.items()}
    n = len(runs)
    overhead = 100.0 * (best["one"] - best["loop"]) / best["loop"]

    def tries(kind: str) -> str:
        return (f"{best[kind]:6.1f} s  (each try: {', '.join(f'{s:.1f}' for s in times[kind])};"
                f" CPU {', '.join(f'{c:.1f}' for c in cpus[kind])} s)")

    print(shape)
    print(f"{n} runs of {runs[0][1]:g} s at 2.7K")
    print(f"vass track + vass align, one after another: {tries('loop')}")
    print(f"vass batch, default shape:                   {tries('batch')}")
    if not default_one:
        print(one_shape)
        print(f"vass batch --workers 1:                      {tries('one')}")
    print(f"1-worker overhead per run: {(best['one'] - best['loop']) / n:+.2f} s = "
          f"{overhead:+.1f} % of the loop's time per run (target <= 5 %)"
          + (" (the default shape is one worker)" if default_one else ""))
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    emit("batch_vs_loop", best["loop"] / best["batch"], "x", ratio=best["loop"] / best["batch"],
         what=f"vass batch (default shape) speed against vass track + vass align one after "
              f"another, {n} runs of {runs[0][1]:g} s 2.7K (target >= 1.0)")
    emit("batch_1_worker_overhead_per_run", overhead, "%", baseline=best["loop"],
         what="(vass batch --workers 1 - the loop of vass track + vass align commands) / runs, "
              "in % of the loop's time per run (target <= 5 %)")


if __name__ == "__main__":
    main()
