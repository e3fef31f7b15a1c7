"""``vass batch CAMPAIGN.csv -o OUT``: a campaign of runs on Dask, resumable, summarised."""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any

DESCRIPTION = """\
Track and align every run of a campaign at once, on Dask distributed: an embedded local cluster
shaped to the machine by default (workers x decoder threads per worker, chosen from the cores
and from how one run scales here, measured once and cached; said on a 'vass: engine:' line;
one worker runs in this process), or an existing cluster with
--scheduler (or DASK_SCHEDULER_ADDRESS) started with 'dask scheduler' and 'dask worker' on
machines that see the same files.

CAMPAIGN.csv has one row per run: name, video, log, calibration (a calib.json, or a lit grid
image or video, calibrated once per distinct file) and optionally topic, camera (the lens
profile a grid calibration starts from), marker_height (m), time_offset (s, fixes the clock
offset); every other column is a label (controller, repetition, surface, ...).  Relative paths
are from the campaign file's folder.  The whole file is checked before anything starts.

Each run's outputs go to OUT/runs/<name>/, as 'vass track' and 'vass align' write them, plus
run.json (the hash of its inputs and options).  A run that fails is recorded with its reason
and the others go on; a worker lost mid-run has its run done again elsewhere; running the same
command again skips every run whose inputs and options are unchanged, so an interrupted
campaign resumes where it stopped.  Then OUT/summary.csv (and .parquet), OUT/statistics.csv
(grouped by each label), OUT/controller_cycle.csv, OUT/figures/campaign.png and the
self-contained OUT/report.html.

Every stderr line is a 'vass:' line: progress (a plain line every tenth of the work when stderr
is not a terminal), each run's warnings and failure as it finishes.  The account of the
campaign goes to stdout.  Exit status: 0 every run ok, 1 a run failed, 2 bad input (nothing
started), 128 + the signal's number when interrupted (the runs finished are kept and listed in
OUT/summary.partial.csv)."""

EPILOG = """\
examples:
  vass batch campaign.csv -o results/
  vass batch campaign.csv -o results/ --workers 2
  vass batch campaign.csv -o results/ --scheduler tcp://10.0.0.5:8786

campaign.csv:
  name,video,log,calibration,controller,repetition
  host-1,videos/GOPR0042.MP4,logs/host-1.csv,grid/calib.json,host,1
  st-1,videos/GOPR0043.MP4,logs/st-1.bag,grid/GOPR0040.MP4,st,1"""


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``batch`` subcommand (cheap imports only)."""
    parser = subparsers.add_parser(
        "batch", help="a campaign of runs on Dask: summary, statistics, report.html",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("campaign", metavar="CAMPAIGN.csv", help="one row per run")
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="campaign output folder (created if needed)")
    engine = parser.add_argument_group("Dask")
    engine.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="an existing Dask scheduler, e.g. tcp://HOST:8786, checked "
                             "(handshake and identity) within 10 s (default: "
                             "DASK_SCHEDULER_ADDRESS, else an embedded local cluster)")
    engine.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes of the embedded cluster (default: chosen from "
                             "the cores and how tracking scales on this machine, measured once "
                             "and cached; VASS_ENGINE_SHAPE=WxT sets it; at most one per core "
                             "and per run or chunk to do, with a warning)")
    engine.add_argument("--threads-per-worker", type=int, default=None, metavar="T",
                        help="decoder threads of each run on the embedded cluster (default: "
                             "chosen with --workers' default)")
    engine.add_argument("--split-minutes", type=float, default=None, metavar="M",
                        help="track a run whose video is longer than M minutes in chunks of at "
                             "most M minutes on several workers, stitched into the one-pass "
                             "track (default: 10; 0: never split)")
    engine.add_argument("--retry-failed", action="store_true",
                        help="run again the runs that failed with unchanged inputs (default: "
                             "their recorded failure stands; a run whose worker died is always "
                             "retried)")
    runs = parser.add_argument_group("every run")
    runs.add_argument("--threshold", type=float, default=None, metavar="DN",
                      help="fixed luma threshold for tracking (default: from each frame)")
    runs.add_argument("--centroid", choices=("bandpass", "weighted", "gaussian"),
                      default=None, help="sub-pixel centre (default: bandpass)")
    runs.add_argument("--max-speed", type=float, default=None, metavar="M/S",
                      help="fastest the LED can move (default: 2.5)")
    runs.add_argument("--interpolate-gaps", type=int, default=None, metavar="N",
                      help="fill tracking gaps of at most N frames (default: 0)")
    runs.add_argument("--clock-drift", action="store_true",
                      help="also estimate each run's clock drift (ppm)")
    runs.add_argument("--odometry-model", choices=("auto", "skid", "rigid"), default=None,
                      help="how each log may drift (default: auto)")
    runs.add_argument("--bag", choices=("ros2", "ros1", "none"), default="ros2",
                      help="format of each run's camera ground-truth bag (default: ros2)")
    runs.add_argument("--no-figures", action="store_true",
                      help="no per-run alignment figures (faster; the report shows none)")
    return parser


def _track_options(args: argparse.Namespace) -> dict[str, Any]:
    options = {"threshold": args.threshold, "method": args.centroid,
               "max_speed": args.max_speed, "interpolate_gaps": args.interpolate_gaps}
    return {k: v for k, v in options.items() if v is not None}


def _align_options(args: argparse.Namespace) -> dict[str, Any]:
    options: dict[str, Any] = {}
    if args.clock_drift:
        options["fit_drift"] = True
    if args.odometry_model is not None:
        options["odometry_model"] = args.odometry_model
    return options


def _check_args(args: argparse.Namespace) -> None:
    from vass_base.errors import InputError

    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1 (got {args.workers})")
    if args.threads_per_worker is not None and args.threads_per_worker < 1:
        raise InputError(f"--threads-per-worker must be at least 1 (got "
                         f"{args.threads_per_worker})")
    if args.interpolate_gaps is not None and args.interpolate_gaps < 0:
        raise InputError("--interpolate-gaps must be >= 0")
    if args.max_speed is not None and not args.max_speed > 0:
        raise InputError("--max-speed must be > 0 m/s")


def run(args: argparse.Namespace) -> int:
    """Run the campaign.  On stdout: the one-line account of what was done, skipped and failed
    (unless ``--quiet``).  On stderr, every line a ``vass:`` line: progress, each run's
    warnings and failure as it finishes (and the failures recorded by an earlier invocation,
    once each); when interrupted, what was kept, with exit status 128 + the signal's number."""
    from vass.campaign.engine import failure_line
    from vass.campaign.run_batch import CampaignInterrupted, batch

    _check_args(args)
    try:
        result = batch(args.campaign, args.output, scheduler=args.scheduler, workers=args.workers,
                      threads_per_worker=args.threads_per_worker,
                      track_options=_track_options(args), align_options=_align_options(args),
                      figures=not args.no_figures,
                      bag_format=None if args.bag == "none" else args.bag,
                      progress=not args.quiet, retry_failed=args.retry_failed,
                      **({} if args.split_minutes is None
                         else {"split_minutes": args.split_minutes}))
    except CampaignInterrupted as stop:
        how = "" if stop.signum == signal.SIGINT else f" by signal {stop.signum}"
        print(f"vass: interrupted{how}: {stop.kept}", file=sys.stderr)
        return 128 + stop.signum
    failed = result.failures
    for _, row in failed.iterrows():  # those of this invocation were said as they failed
        if row["name"] in result.skipped_names:
            print(failure_line(dict(row), earlier=True), file=sys.stderr)
    if not args.quiet:
        print(f"vass batch: {len(result.summary)} runs: {result.done} done, "
              f"{result.skipped} unchanged and skipped, {len(failed)} failed "
              f"({result.seconds:.1f} s) -> {args.output}/summary.csv, "
              "statistics.csv, report.html")
    return 1 if len(failed) else 0
