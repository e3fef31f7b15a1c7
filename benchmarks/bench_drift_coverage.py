"""Does the odometry drift's stated sigma cover its error?  Coverage over demo-like runs.

``vass demo --quick`` aligns 8 s runs (one LED 10 cm behind and 4 cm left of the controlled
point, odometry fed back) and reports the drift at the end with a sigma.  A sigma is a promise:
over many runs the error of the drift vector against the simulator's truth should be within
``k`` sigma as often as a Gaussian says.  The reported sigma is the RMS length of the 2-D error
(``sqrt(trace cov)``), so for a round 2-D Gaussian ``P(|e| <= sigma) = 1 - exp(-1) = 63 %`` and
``P(|e| <= 2 sigma) = 1 - exp(-4) = 98 %`` (per axis: 68 % and 95 %); the Mahalanobis form
(``e' cov^-1 e``, chi-square with 2 degrees of freedom: 39 % within 1, 86 % within 2) is printed
too.

The camera track is the simulator's true LED at each frame's capture time plus white noise (the
fast route of ``tests/helpers/sim_tracks.py``, the demo's chain without the renderer: its
rendered tracks are good to ~0.05-0.1 mm, taken here as 0.1 mm).

    python benchmarks/bench_drift_coverage.py [--runs N] [--duration S] [--noise M] [--no-walk]
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np
from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
# the project before tests/, whose sim/ folder (a namespace package) would otherwise shadow sim
# when the project is installed editable (setuptools' finder comes after the path's)
sys.path.insert(0, str(ROOT))
sys.path.append(str(ROOT / "tests"))

#: The demo's LED (m, robot frame) and its --quick duration (s): vass/demo/config.py.
DEMO_LED = (-0.10, 0.04)
QUICK_S = 8.0
CONTROLLERS = ("host", "st", "pid")
#: The alignment options that leave the odometry's walk out of the covariance.
NO_WALK = {"odometry_heading_walk_rad_per_sqrt_s": 0.0,
           "odometry_distance_walk_m_per_sqrt_s": 0.0}


def one_run(controller: str, seed: int, duration: float, noise: float, *,
            walk: bool = True) -> dict:
    """Simulate, make the camera track, align; the drift's error against the truth.  Without
    ``walk`` the odometry's random walk is left out of the covariance (the sigma as it was
    before it was added)."""
    from helpers.sim_tracks import CLOCK_OFFSET_S, track_from_truth

    import sim
    from vass import align
    from vass.alignment import AlignOptions

    run = sim.simulate(controller, duration=duration, seed=seed, led_offset=DEMO_LED)
    track = track_from_truth(run.truth, CLOCK_OFFSET_S, noise_m=noise, seed=100 + seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = align(track, run, meta=run.meta,
                       options=AlignOptions(**({} if walk else NO_WALK)))
    report = result.report
    log, truth = run.log, run.truth
    t_end = float(report["odometry_drift_end_time_s"])
    true = np.array([np.interp(t_end, log["t"], log[axis]) - np.interp(t_end, truth["t"],
                                                                       truth[axis])
                     for axis in ("x", "y")])
    error = np.asarray(report["odometry_drift_end_xy_m"]) - true
    cov = np.diag(np.square(report["odometry_drift_end_sigma_xy_m"]))
    return {"controller": controller, "seed": seed, "error_m": float(np.hypot(*error)),
            "sigma_m": float(report["odometry_drift_end_sigma_m"]),
            "mahalanobis2": float(error @ np.linalg.solve(cov, error)),
            "model": report["odometry_model"]["name"], "reliable": report["reliable"]}


def coverage(rows: list[dict]) -> dict:
    """Shares of runs within 1 and 2 sigma (length) and within Mahalanobis 1 and 2."""
    ratio = np.array([r["error_m"] / r["sigma_m"] for r in rows])
    m2 = np.array([r["mahalanobis2"] for r in rows])
    return {"runs": len(rows), "within_1_sigma": float(np.mean(ratio <= 1)),
            "within_2_sigma": float(np.mean(ratio <= 2)),
            "mahalanobis_within_1": float(np.mean(m2 <= 1)),
            "mahalanobis_within_2": float(np.mean(m2 <= 4)),
            "median_ratio": float(np.median(ratio))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4, help="seeds per controller (default 4)")
    parser.add_argument("--duration", type=float, default=QUICK_S, help="run length (s)")
    parser.add_argument("--noise", type=float, default=1e-4, help="camera noise per axis (m)")
    parser.add_argument("--quick", action="store_true",
                        help="two seeds per controller (make bench)")
    parser.add_argument("--no-walk", action="store_true",
                        help="leave the odometry's random walk out of the covariance (before)")
    args = parser.parse_args(argv)
    if args.quick:
        args.runs = 2
    rows = []
    for seed in range(args.runs):
        for controller in CONTROLLERS:
            row = one_run(controller, seed, args.duration, args.noise, walk=not args.no_walk)
            rows.append(row)
            print(f"{controller:4s} seed {seed}: drift error {1e3 * row['error_m']:6.2f} mm, "
                  f"sigma {1e3 * row['sigma_m']:5.2f} mm, ratio "
                  f"{row['error_m'] / row['sigma_m']:5.2f} ({row['model']}, reliable "
                  f"{row['reliable']})", flush=True)
    c = coverage(rows)
    print(f"coverage over {c['runs']} runs of {args.duration:g} s: "
          f"{100 * c['within_1_sigma']:.0f} % within 1 sigma (a round 2-D Gaussian: 63 %), "
          f"{100 * c['within_2_sigma']:.0f} % within 2 sigma (98 %); Mahalanobis "
          f"{100 * c['mahalanobis_within_1']:.0f} % / {100 * c['mahalanobis_within_2']:.0f} % "
          f"(39 % / 86 %); median error/sigma {c['median_ratio']:.2f}")
    emit("drift_within_1_sigma", 100 * c["within_1_sigma"], "%", baseline=63.0,
         what=f"odometry drift at the end within its stated 1 sigma, {c['runs']} runs of "
              f"{args.duration:g} s, against a round 2-D Gaussian's 63 %")
    emit("drift_within_2_sigma", 100 * c["within_2_sigma"], "%", baseline=98.0,
         what="the same within 2 sigma, against 98 %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
