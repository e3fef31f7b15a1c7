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

Printed: both times and the ratio loop / batch (the issue's target: >= 1.0 on 2 cores), the
best of the repeats of each.

Run: ``.venv/bin/python benchmarks/bench_batch_shape.py [--quick] [--repeats R]``
"""

from __future__ import annotations

import argparse
import os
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


def batch(campaign: Path, out: Path) -> tuple[float, str]:
    """``vass batch`` with its default shape (s), and its ``vass: engine:`` line."""
    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    done = subprocess.run([*VASS, "batch", str(campaign), "-o", str(out)], check=True,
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
    from vass.campaign.shape import SHAPE_ENV, machine_scaling

    if not os.environ.get(SHAPE_ENV):
        machine_scaling(machine_cores())  # measured (once) before anything is timed
    loops, batches, shape = [], [], ""
    for _ in range(max(1, args.repeats)):
        loops.append(loop(folders, BENCH_DIR / "out-loop"))
        seconds, shape = batch(campaign, BENCH_DIR / "out-batch")
        batches.append(seconds)
    best_loop, best_batch = min(loops), min(batches)
    print(shape)
    print(f"{len(runs)} runs of {runs[0][1]:g} s at 2.7K")
    print(f"vass track + vass align, one after another: {best_loop:6.1f} s  (each try: "
          f"{', '.join(f'{s:.1f}' for s in loops)})")
    print(f"vass batch, default shape:                   {best_batch:6.1f} s  (each try: "
          f"{', '.join(f'{s:.1f}' for s in batches)})")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    emit("batch_vs_loop", best_loop / best_batch, "x", ratio=best_loop / best_batch,
           what=f"vass batch (default shape) speed against vass track + vass align one after "
                f"another, {len(runs)} runs of {runs[0][1]:g} s 2.7K (target >= 1.0)")


if __name__ == "__main__":
    main()
