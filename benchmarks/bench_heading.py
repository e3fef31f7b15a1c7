"""The odometry's drift and heading error at the end of a run, recovered with and without a
measured heading, against the simulator's truth.

Nine runs (HOST, ST, PID x seeds 0-2, odometry fed back), each aligned from camera tracks made
from the simulator's truth (``tests/helpers/sim_tracks.py``):

- ``led``: one LED 54 mm from the log's point, 0.5 mm per axis (the lever arm is estimated);
- ``marker 2.3 mrad``: a two-light marker, lights 0.25 m apart, each measured to 0.41 mm per
  axis: 2.3 mrad of heading noise per frame, 0.29 mm on the reference point;
- ``marker 0.5 mrad``: the tracker's target for the heading, lights measured to 0.088 mm;
- ``marker 0.2 mrad``: what the marker tracker measures on rendered 2.7K footage (lights to
  0.035 mm).

Per run and track: the end drift's error (mm, |reported - true| of the vector) and its reported
sigma; with a heading, the odometry's heading error at the end against the truth (mrad, with the
reported sigma) and the error of the odometry frame's rotation (the synthetic camera's floor
frame is the simulator's world, the frame the odometry started in: its true rotation is 0).
Then medians, maxima and counts within the issue's targets (2 mm, 1 mrad).

Run: ``python benchmarks/bench_heading.py [--quick]`` (about 3 minutes on one core; ``--quick``:
one seed, a third of it).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # before tests/, whose sim/ folder would otherwise shadow sim
sys.path.append(str(ROOT / "tests"))

from helpers.sim_tracks import (  # noqa: E402
    CLOCK_OFFSET_S,
    LED_OFFSET,
    MARKER_BASELINE_M,
    marker_track_from_truth,
    track_from_truth,
)
from results import emit  # noqa: E402 - benchmarks/results.py: the RESULT lines

import sim  # noqa: E402
from vass.alignment import align  # noqa: E402
from vass.alignment.validation import against_truth  # noqa: E402
from vass.metrics import wrap_angle  # noqa: E402

#: Heading noise per frame of the marker cases (rad): 2.3 mrad (lights to 0.41 mm), the issue's
#: 0.5 mrad target, and 0.2 mrad, what the marker tracker measured on rendered 2.7K footage
#: (0.16-0.20 mrad RMS against the truth, ``benchmarks/bench_markers.py``).
HEADING_NOISES_RAD = (2.3e-3, 0.5e-3, 0.2e-3)
DRIFT_TARGET_MM = 2.0
HEADING_TARGET_MRAD = 1.0


def true_heading_error_end(run, t_end: float) -> float:
    """The odometry's true heading error (log minus truth, rad) at log time ``t_end``."""
    log, truth = run.log, run.truth
    return float(wrap_angle(np.interp(t_end, log["t"], log["theta"])
                            - np.interp(t_end, truth["t"], np.unwrap(truth["theta"]))))


def tracks(run, seed: int) -> dict:
    """The camera tracks of one run, by label."""
    out = {"led": (track_from_truth(run.truth, CLOCK_OFFSET_S, seed=seed + 10), LED_OFFSET)}
    for noise in HEADING_NOISES_RAD:
        light = noise * MARKER_BASELINE_M / np.sqrt(2.0)
        out[f"marker {1000 * noise:.1f} mrad"] = (
            marker_track_from_truth(run.truth, CLOCK_OFFSET_S, light_noise_m=light,
                                    seed=seed + 20), None)
    return out


def measure(run, track, led_offset) -> dict:
    """The figures of one alignment against the truth."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = align(track, run)
    report = result.report
    check = against_truth(result, run.truth, clock_offset_s=CLOCK_OFFSET_S,
                          led_offset_m=led_offset)
    out = {"drift_mm": check["drift_end_mm"]["error"],
           "drift_sigma_mm": 1000 * report["odometry_drift_end_sigma_m"],
           "offset_ms": check["time_offset_error_ms"]}
    if "odometry_heading_error" in report:
        heading = report["odometry_heading_error"]
        t_end = float(result.aligned["t_log"].iloc[-1])
        out["heading_mrad"] = 1000 * abs(heading["end_rad"] - true_heading_error_end(run, t_end))
        out["heading_sigma_mrad"] = 1000 * heading["end_sigma_rad"]
        out["frame_mrad"] = 1000 * report["odometry_frame"]["rotation_rad"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="simulator seed 0 only: 3 runs instead of 9")
    seeds = (0,) if parser.parse_args().quick else (0, 1, 2)
    figures: dict[str, list[dict]] = {}
    for controller in ("host", "st", "pid"):
        for seed in seeds:
            run = sim.simulate(controller, led_offset=LED_OFFSET, seed=seed)
            for label, (track, led) in tracks(run, seed).items():
                m = measure(run, track, led)
                figures.setdefault(label, []).append(m)
                line = (f"{controller:4s} seed {seed} {label:16s} drift error "
                        f"{m['drift_mm']:5.2f} mm (sigma {m['drift_sigma_mm']:4.2f}), "
                        f"offset {m['offset_ms']:+5.2f} ms")
                if "heading_mrad" in m:
                    line += (f", heading error at the end {m['heading_mrad']:4.2f} mrad "
                             f"(sigma {m['heading_sigma_mrad']:4.2f}), frame rotation "
                             f"{m['frame_mrad']:+5.2f} mrad")
                print(line, flush=True)
    print()
    for label, rows in figures.items():
        drift = np.array([r["drift_mm"] for r in rows])
        offset = np.abs([r["offset_ms"] for r in rows])
        line = (f"{label:16s} end drift error median {np.median(drift):.2f} mm, max "
                f"{drift.max():.2f} mm, within {DRIFT_TARGET_MM:g} mm "
                f"{int(np.sum(drift < DRIFT_TARGET_MM))}/{len(drift)}; |offset| max "
                f"{offset.max():.2f} ms")
        if "heading_mrad" in rows[0]:
            heading = np.array([r["heading_mrad"] for r in rows])
            frame = np.abs([r["frame_mrad"] for r in rows])
            line += (f"; heading error at the end median {np.median(heading):.2f} mrad, max "
                     f"{heading.max():.2f}, within {HEADING_TARGET_MRAD:g} mrad "
                     f"{int(np.sum(heading < HEADING_TARGET_MRAD))}/{len(heading)}; |frame "
                     f"rotation| max {frame.max():.2f} mrad")
        print(line)
        emit(f"heading_drift_mm_{_slug(label)}", float(np.median(drift)), "mm",
             baseline=DRIFT_TARGET_MM,
             what=f"odometry end drift recovered by vass align, {label}, median error over "
                  f"{len(drift)} runs ({int(np.sum(drift < DRIFT_TARGET_MM))} within the "
                  f"{DRIFT_TARGET_MM:g} mm target)")


def _slug(label: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in label.lower()).strip("_")


if __name__ == "__main__":
    main()
