"""Benchmark of ``vass align``: speed and accuracy on the paper's 75 s scenario.

The issue's figure: a full 75 s run (7,540 log rows at 100 Hz, 2,260 camera rows at 29.97 fps)
aligned, offset search included, in at most 2 s.  Printed as ratios to baselines timed in the
same run: the run's own duration (real time), and evo's Umeyama SE(2) alignment of the same
rows *with the time offset already known* -- the part of the job evo can do, which is what a
user had before.  Accuracy against the simulator's truth is printed too (offset, lever arm,
ATE, odometry drift, true tracking error per cycle).

The camera track is the simulator's true LED at each frame's capture time plus 0.5 mm of noise
(the tracker's figure); the tracker's own accuracy is benchmarked in bench_track.py.

Run: ``.venv/bin/python benchmarks/bench_align.py``
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np
import pandas as pd
from results import emit  # benchmarks/results.py: the RESULT lines

CLOCK_OFFSET_S = 2.345
LED_OFFSET = (0.05, 0.02)
FPS = 30000 / 1001
NOISE_M = 0.5e-3
BUDGET_S = 2.0
REPEATS = 3


def camera_track(truth: pd.DataFrame, seed: int = 3) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    frames = np.arange(int((truth["t"].iloc[-1] + CLOCK_OFFSET_S) * FPS))
    video_t = frames / FPS + 0.004
    robot_t = video_t - CLOCK_OFFSET_S
    inside = (robot_t >= 0) & (robot_t <= truth["t"].iloc[-1])
    x = np.interp(robot_t, truth["t"], truth["led_x"]) + rng.normal(0, NOISE_M, len(frames))
    y = np.interp(robot_t, truth["t"], truth["led_y"]) + rng.normal(0, NOISE_M, len(frames))
    keep = inside
    return pd.DataFrame({"frame": frames[keep], "t": video_t[keep], "x": x[keep], "y": y[keep],
                         "flag": "ok", "sigma_x": NOISE_M, "sigma_y": NOISE_M})


def evo_baseline(track: pd.DataFrame, log: pd.DataFrame) -> float:
    """Seconds for evo's Umeyama SE(2) on the same rows, time offset known (best of 3)."""
    from evo.core.trajectory import PoseTrajectory3D

    t = track["t"].to_numpy() - CLOCK_OFFSET_S
    n = len(t)
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    ref_xyz = np.column_stack([track["x"], track["y"], np.zeros(n)])
    est_xyz = np.column_stack([np.interp(t, log["t"], log["x"]), np.interp(t, log["t"], log["y"]),
                               np.zeros(n)])
    best = np.inf
    for _ in range(3):
        ref = PoseTrajectory3D(ref_xyz.copy(), quat.copy(), t.copy())
        est = PoseTrajectory3D(est_xyz.copy(), quat.copy(), t.copy())
        start = time.perf_counter()
        est.align(ref)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    import sim
    from vass.alignment import align
    from vass.alignment.validation import against_truth

    print("bench_align: vass align on the paper's scenario (HOST), camera track = truth + "
          f"{NOISE_M * 1e3:.1f} mm noise, clock offset {CLOCK_OFFSET_S} s; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (timings scale with it)")
    align(camera_track(sim.simulate("host", duration=10.0, led_offset=LED_OFFSET).truth),
          sim.simulate("host", duration=10.0, led_offset=LED_OFFSET))  # warm the imports
    for feedback in ("truth", "odometry"):
        run = sim.simulate("host", feedback=feedback, led_offset=LED_OFFSET, seed=0)
        track = camera_track(run.truth)
        times = []
        for _ in range(REPEATS):
            start = time.perf_counter()
            result = align(track, run)
            times.append(time.perf_counter() - start)
        elapsed = statistics.median(times)
        duration = float(run.log["t"].iloc[-1] - run.log["t"].iloc[0])
        evo_s = evo_baseline(track, run.log)
        check = against_truth(result, run.truth, clock_offset_s=CLOCK_OFFSET_S,
                              led_offset_m=LED_OFFSET)
        print(f"\n[{feedback}-fed run] {len(run.log)} log rows, {len(track)} camera rows, "
              f"{duration:.1f} s; odometry model chosen: "
              f"{result.report['odometry_model']['name']}")
        print(f"  align (search + fit + metrics): {elapsed:.3f} s (median of {REPEATS})  "
              f"= {elapsed / BUDGET_S:.2f} x the {BUDGET_S:.0f} s budget, "
              f"{duration / elapsed:.0f} x faster than real time, "
              f"{elapsed / evo_s:.0f} x evo's Umeyama with the offset given "
              f"({evo_s * 1e3:.2f} ms)")
        print(f"  time offset error {check['time_offset_error_ms']:+.3f} ms "
              f"(reported sigma {result.report['time_offset_sigma_s'] * 1e3:.3f} ms; "
              "target 2 ms)")
        print(f"  lever arm error   {check['lever_arm_error_mm']:.2f} mm (target 2 mm)")
        emit(f"align_seconds_{feedback}", elapsed, "s", baseline=BUDGET_S,
             what=f"vass align of a {duration:.0f} s run ({feedback}-fed), offset search "
                  f"included, against its {BUDGET_S:g} s budget (ratio <= 1)")
        emit(f"align_offset_error_{feedback}", abs(check["time_offset_error_ms"]), "ms",
             baseline=2.0, what="clock offset recovered from motion, error against the 2 ms "
                                "target")
        print(f"  ATE RMSE          {result.ate_rmse_m * 1e3:.2f} mm "
              f"(camera noise alone: {NOISE_M * np.sqrt(2) * 1e3:.2f} mm)")
        d = check["drift_end_mm"]
        print(f"  odometry drift    reported {d['reported']:.2f} mm, true {d['true']:.2f} mm, "
              f"error of the vector {d['error']:.2f} mm (reported sigma "
              f"{result.report['odometry_drift_end_sigma_m'] * 1e3:.2f} mm; target 2 mm)")
        print("  tracking error RMS per cycle (mm):  true   camera   logged")
        for c in check["cycles"]:
            print(f"    {c['name'][:30]:30s} {c['true_rms_mm']:7.2f} {c['camera_rms_mm']:8.2f} "
                  f"{c['logged_rms_mm']:8.2f}")
    sweep()


def sweep() -> None:
    """Accuracy on odometry-fed runs of the three controllers over three simulator seeds (the
    seed draws the wheel jitter, i.e. the odometry's random walk)."""
    import sim
    from vass.alignment import align
    from vass.alignment.validation import against_truth

    print("\n[odometry-fed runs, three controllers x simulator seeds 0-2]")
    print("  controller seed  offset err (ms)  lever err (mm)  drift true (mm)  drift err (mm)"
          "  drift sigma (mm)")
    errors, sigmas = [], []
    for controller in ("host", "st", "pid"):
        for seed in (0, 1, 2):
            run = sim.simulate(controller, feedback="odometry", led_offset=LED_OFFSET, seed=seed)
            result = align(camera_track(run.truth), run)
            check = against_truth(result, run.truth, clock_offset_s=CLOCK_OFFSET_S,
                                  led_offset_m=LED_OFFSET)
            d = check["drift_end_mm"]
            sigma = result.report["odometry_drift_end_sigma_m"] * 1e3
            errors.append(d["error"])
            sigmas.append(sigma)
            print(f"  {controller:10s} {seed:4d} {check['time_offset_error_ms']:+15.3f} "
                  f"{check['lever_arm_error_mm']:15.2f} {d['true']:16.1f} {d['error']:15.2f} "
                  f"{sigma:17.2f}")
    errors = np.asarray(errors)
    print(f"  drift error: median {np.median(errors):.2f} mm, max {errors.max():.2f} mm, "
          f"{np.mean(errors < 2.0) * 100:.0f} % of runs within 2 mm; RMS error / mean sigma = "
          f"{np.sqrt(np.mean(errors ** 2)) / np.mean(sigmas):.2f}")
    emit("align_drift_error_median", float(np.median(errors)), "mm", baseline=2.0,
         what=f"odometry end drift recovered, median error over {len(errors)} odometry-fed "
              "runs, against the 2 mm target")


if __name__ == "__main__":
    main()
