"""The odometry's drift at the end of a run recovered with and without a measured heading.

Nine runs (HOST, ST, PID x seeds 0-2, odometry fed back), each aligned from a camera track made
from the simulator's truth (0.5 mm per axis) without a heading, and with one (2.3 mrad per frame:
two lights 0.25 m apart measured to 0.4 mm).  Prints the drift error against the truth and the
reported sigma of each, then the medians.  Run: ``python benchmarks/bench_heading.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # before tests/, whose sim/ folder would otherwise shadow sim
sys.path.append(str(ROOT / "tests"))

from helpers.sim_tracks import (  # noqa: E402
    CLOCK_OFFSET_S,
    LED_OFFSET,
    track_from_truth,
    with_measured_heading,
)

import sim  # noqa: E402
from vass.alignment import align  # noqa: E402
from vass.alignment.validation import against_truth  # noqa: E402

#: The camera's heading noise (rad).
HEADING_NOISE_RAD = 2.3e-3


def main() -> None:
    errors = {"without": [], "with": []}
    for controller in ("host", "st", "pid"):
        for seed in (0, 1, 2):
            run = sim.simulate(controller, led_offset=LED_OFFSET, seed=seed)
            track = track_from_truth(run.truth, CLOCK_OFFSET_S, seed=seed + 10)
            line = f"{controller:4s} seed {seed}:"
            heading = with_measured_heading(track, run.truth, CLOCK_OFFSET_S,
                                            noise_rad=HEADING_NOISE_RAD, seed=seed + 20)
            for label, tr in (("without", track), ("with", heading)):
                result = align(tr, run)
                check = against_truth(result, run.truth, clock_offset_s=CLOCK_OFFSET_S,
                                      led_offset_m=LED_OFFSET)
                error = check["drift_end_mm"]["error"]
                sigma = 1000 * result.report["odometry_drift_end_sigma_m"]
                errors[label].append(error)
                line += f"  {label} heading {error:5.2f} mm (sigma {sigma:4.2f})"
            print(line, flush=True)
    for label, values in errors.items():
        v = np.array(values)
        print(f"{label:7s} heading: median {np.median(v):.2f} mm, max {v.max():.2f} mm, "
              f"within 2 mm {int(np.sum(v < 2))}/9")


if __name__ == "__main__":
    main()
