"""``vass demo [-o DIR] [--quick]``: the whole chain on the paper's scenario, one report."""

from __future__ import annotations

import argparse

DESCRIPTION = """\
Simulate HOST, ST and PID on the paper's scenario, film each run with the synthetic GoPro,
calibrate the camera from the lit grid, track the LED, align the track with the robot's log,
and write one report: DIR/report.md (accuracy tables and figures), DIR/accuracy.csv,
DIR/demo.json, DIR/summary.png, and per controller everything the chain wrote (run/, footage/,
track.csv, align/, action_shot.png).  Every figure in the report is measured against the
simulator's truth, which the chain never sees."""

EPILOG = """\
examples:
  vass demo                 # full runs (75.4 s each), about 9 minutes on 2 cores
  vass demo --quick -o q/   # the first 8 s of each run, under 2 minutes"""


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("demo", help="the whole chain for HOST, ST and PID: one report",
                                   description=DESCRIPTION, epilog=EPILOG,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--output", default="demo-output", metavar="DIR",
                        help="report folder (default: demo-output)")
    parser.add_argument("--quick", action="store_true",
                        help="shorter runs (the first 8 s), same chain")
    parser.add_argument("--controllers", default="host,st,pid", metavar="LIST",
                        help="comma-separated controllers (default: host,st,pid)")
    parser.add_argument("--seed", type=int, default=0, help="noise seed (default: 0)")
    return parser


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from vass.demo.config import DemoConfig, quick
    from vass.demo.run import print_line, run_demo

    # the controllers are checked once, by DemoConfig
    controllers = tuple(c for c in args.controllers.split(",") if c.strip())
    config = replace(DemoConfig(), controllers=controllers, seed=args.seed)
    if args.quick:
        config = quick(config)
    outcome = run_demo(args.output, config, progress=not args.quiet,
                       say=None if args.quiet else print_line)
    if not args.quiet:
        print_line(f"vass demo: report in {outcome.folder / 'report.md'} "
                   f"({outcome.seconds:.0f} s)")
    return 0
