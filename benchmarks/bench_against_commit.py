"""Tracking speed of this checkout against an earlier commit, on the same file, alternating.

On a shared machine a bare-decode ratio moves with the load (0.76x to 1.10x between runs of
``bench_recordings.py``); comparing the tracker with its own earlier version, run for run in
alternation, cancels most of that: each pair sees about the same load.  The earlier commit's
``calib``, ``vass``, ``vass_base`` and ``sim`` are exported with ``git archive`` into a
temporary folder and imported from there in a subprocess; this checkout is imported from the
repository.  Prints each pair's frames/s and the median ratio (this / earlier).

Run: ``.venv/bin/python benchmarks/bench_against_commit.py [COMMIT [VIDEO CALIB]] [--pairs 9]``
(default: HEAD~1 on a 4 s 2.7K clip rendered for it).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
CHILD = """
import sys, time
import vass
from calib.calibration import Calibration
calibration = Calibration.load(sys.argv[2])
start = time.perf_counter()
table = vass.track(sys.argv[1], calibration)
table = getattr(table, "table", table)  # a TrackResult since issue 19, a DataFrame before
print(len(table) / (time.perf_counter() - start))
"""


def frames_per_second(source: Path, video: str, calib: str) -> float:
    """One ``vass.track`` of the file with the packages under ``source``, in a subprocess."""
    out = subprocess.run([sys.executable, "-c", CHILD, video, calib], check=True,
                         capture_output=True, text=True, cwd=tempfile.gettempdir(),
                         env={"PYTHONPATH": str(source), "PATH": "/usr/bin:/bin"})
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("commit", nargs="?", default="HEAD~1",
                        help="the earlier commit (e.g. the branch point; default HEAD~1)")
    parser.add_argument("video", nargs="?", help="default: a 4 s 2.7K clip rendered here")
    parser.add_argument("calib", nargs="?")
    parser.add_argument("--pairs", type=int, default=9)
    parser.add_argument("--quick", action="store_true", help="3 pairs")
    args = parser.parse_args()
    if args.quick:
        args.pairs = min(args.pairs, 3)
    with tempfile.TemporaryDirectory() as tmp:
        if args.video is None:
            sys.path.insert(0, str(ROOT))
            from vass.campaign.shape import render_clip

            video, calib = render_clip(Path(tmp), seconds=4.0)
            args.video, args.calib = str(video), str(calib)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.commit, "calib",
                                  "vass", "vass_base", "sim"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        ratios = []
        for k in range(args.pairs):
            order = [(ROOT, "this"), (Path(tmp), "earlier")]
            if k % 2:
                order.reverse()
            speeds = {name: frames_per_second(src, args.video, args.calib) for src, name in order}
            ratios.append(speeds["this"] / speeds["earlier"])
            print(f"pair {k + 1}: this {speeds['this']:.1f}, earlier {speeds['earlier']:.1f} "
                  f"frames/s, ratio {ratios[-1]:.2f}", flush=True)
    print(f"median ratio this / {args.commit}: {statistics.median(ratios):.2f} over "
          f"{len(ratios)} pairs (min {min(ratios):.2f}, max {max(ratios):.2f})")
    emit("track_vs_earlier_commit", statistics.median(ratios), "x",
         ratio=statistics.median(ratios),
         what=f"vass.track speed of this checkout against {args.commit} on the same file, "
              f"median of {len(ratios)} alternating pairs (>= 1: no regression)")


if __name__ == "__main__":
    main()
