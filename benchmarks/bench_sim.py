"""Simulator speed: one paper run (75.4 s simulated) and a Monte Carlo batch of 1000 robots.

Figures are printed as ratios to baselines measured in the same process: the simulated time
(real-time factor) and the single run's cost (batch speed-up per run).  Every time is the best of
several repeats (the machine may be shared: the load average is printed with the figures).
Run: ``.venv/bin/python benchmarks/bench_sim.py [--repeats 5] [--batch 1000]``.
"""

from __future__ import annotations

import argparse
import math
import os
import time

from results import emit  # benchmarks/results.py: the RESULT lines

from sim import simulate
from sim.api import build_config
from sim.control import make_controller
from sim.loop import run_batch
from sim.montecarlo import run_monte_carlo
from sim.scenario import make_scenario


def best_of(fn, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--batch", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=5, help="repeats of each single run")
    parser.add_argument("--batch-repeats", type=int, default=2, help="repeats of the batch")
    parser.add_argument("--quick", action="store_true",
                        help="2 repeats of each single run, the batch once")
    args = parser.parse_args()
    if args.quick:
        args.repeats, args.batch_repeats = min(args.repeats, 2), 1
    scen = make_scenario("paper")
    config = build_config()
    print(f"paper run: {scen.duration:.1f} s simulated, "
          f"{math.ceil(scen.duration / 0.01)} control steps, 1 ms plant grid; best of "
          f"{args.repeats} repeats; load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")
    single = {}
    t_host = math.nan
    for name in ("host", "st", "pid"):
        ctrl = make_controller(name)
        simulate(name)  # warm-up (first-call imports)
        t_api = best_of(lambda c=name: simulate(c), args.repeats)
        single[name] = best_of(lambda c=ctrl: run_batch(c, scen, config, n=1), args.repeats)
        t_host = t_api if name == "host" else t_host
        print(f"  {name:4s} one run through sim.simulate (DataFrames, metadata): {t_api:.3f} s "
              f"wall, {scen.duration / t_api:.0f}x faster than real time; the loop alone "
              f"(1 kHz truth kept) {single[name]:.3f} s")
    for name in ("st",):
        batch = best_of(lambda c=name: run_monte_carlo(c, args.batch, batch_size=args.batch),
                        args.batch_repeats)
        per_run = batch / args.batch
        print(f"Monte Carlo {name}: {args.batch} robots in one batch (per-run metrics included) "
              f"{batch:.1f} s (best of {args.batch_repeats}), {per_run * 1e3:.1f} ms per run = "
              f"{single[name] / per_run:.0f}x cheaper than a single run's loop (target >= 50x)")
        emit("sim_monte_carlo_per_run", single[name] / per_run, "x",
               baseline=single[name], ratio=single[name] / per_run,
               what=f"Monte Carlo ST, batch of {args.batch}: a single run's loop time (the "
                    "baseline, s) over the batch's per-run time (target >= 50x)")
    emit("sim_one_run", t_host, "s", what="one 75 s paper run (HOST) through sim.simulate, "
           "wall (target well under 1 s)")


if __name__ == "__main__":
    main()
