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
  vass demo --quick -o q/   # the first 8 s of each run, under 2 minutes
  vass demo --quick --repeats 3 -o camp/   # 3 seeds per controller as a campaign (vass batch):
                                           # camp/campaign/report.html and grouped statistics
  vass demo --scene two-robots -o two/     # two robots with two-light markers in one video:
                                           # heading, identity, two/scene_report.md
  vass demo --live -o live/                # a run streamed to this machine, tracked live"""


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("demo", help="the whole chain for HOST, ST and PID: one report",
                                   description=DESCRIPTION, epilog=EPILOG,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--output", default="demo-output", metavar="DIR",
                        help="report folder (default: demo-output)")
    parser.add_argument("--realism", action="store_true",
                        help="film the runs as real footage is (vass render --realism: a status "
                             "light beside the LED, a glossy floor, static lights, a camera "
                             "bump, sharpening, noise reduction, vignetting, hand-laid tape) and "
                             "report the same accuracy tables on it")
    parser.add_argument("--quick", action="store_true",
                        help="shorter runs (the first 8 s), same chain")
    parser.add_argument("--controllers", default="host,st,pid", metavar="LIST",
                        help="comma-separated controllers (default: host,st,pid)")
    parser.add_argument("--seed", type=int, default=0, help="noise seed (default: 0)")
    parser.add_argument("--scene", choices=("two-robots", "two-robots-twins", "tags"),
                        default=None,
                        help="instead of the three controllers: several robots with two-light "
                             "markers in one video (vass simulate --scene), tracked with their "
                             "marker file, told apart by their logs, aligned with heading; "
                             "DIR/scene_report.md (twins: identical markers; tags: the "
                             "two-robot scene in a lit room with AprilTags, calibrated from "
                             "floor tags, 20 s by default, docs/tags.md)")
    parser.add_argument("--live", action="store_true",
                        help="instead: a short HOST run rendered at quarter size, streamed to "
                             "this machine over UDP and tracked live by vass live; prints the "
                             "status lines and the final accuracy (DIR/live_demo.json)")
    campaign = parser.add_argument_group("as a campaign")
    campaign.add_argument("--repeats", type=int, default=None, metavar="K",
                          help="run K seeds per controller (seed, seed+1, ...) as a campaign "
                               "through vass batch, filmed and tracked on Dask workers; "
                               "reports the statistics grouped by controller")
    campaign.add_argument("--scheduler", metavar="ADDRESS", default=None,
                          help="with --repeats: an existing Dask scheduler (default: "
                               "DASK_SCHEDULER_ADDRESS, else an embedded local cluster)")
    campaign.add_argument("--workers", type=int, default=None, metavar="N",
                          help="with --repeats: worker processes of the embedded cluster "
                               "(default: one per core)")
    return parser


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from vass.demo.config import DemoConfig, quick
    from vass.demo.run import print_line, run_demo
    from vass_base.errors import InputError

    # the controllers are checked once, by DemoConfig
    controllers = tuple(c for c in args.controllers.split(",") if c.strip())
    config = replace(DemoConfig(), controllers=controllers, seed=args.seed,
                     realism=args.realism)
    if args.quick:
        config = quick(config)
    if args.realism and (args.live or args.scene is not None or args.repeats is not None):
        raise InputError("--realism applies to the three controllers' demo; it takes neither "
                         "--live, --scene nor --repeats")
    if args.live:
        return _live(args)
    if args.scene is not None:
        return _scene(args)
    if args.repeats is not None:
        return _campaign(args, config)
    if args.scheduler is not None or args.workers is not None:
        raise InputError("--scheduler and --workers apply to a campaign; add --repeats K")
    outcome = run_demo(args.output, config, progress=not args.quiet,
                       say=None if args.quiet else print_line)
    if not args.quiet:
        print_line(f"vass demo: report in {outcome.folder / 'report.md'} "
                   f"({outcome.seconds:.0f} s)")
    return 0


def _live(args: argparse.Namespace) -> int:
    """``--live``: stream a short run to this machine and track it live."""
    import sys

    from vass.demo.live import run_live_demo, summary_lines
    from vass.demo.run import print_line
    from vass_base.errors import InputError

    if args.scene is not None or args.repeats is not None or args.controllers != "host,st,pid":
        raise InputError("--live runs its own short HOST run; it takes neither --scene, "
                         "--repeats nor --controllers")
    numbers = run_live_demo(args.output, seed=args.seed,
                            say=(lambda line: None) if args.quiet else print_line,
                            status=None if args.quiet else sys.stdout)
    for line in summary_lines(numbers):
        print(line)
    return 0


def _scene(args: argparse.Namespace) -> int:
    """``--scene NAME``: several robots in one video; print where the report is."""
    from vass.demo.run import print_line
    from vass.demo.scene import run_scene_demo
    from vass_base.errors import InputError

    if args.repeats is not None or args.controllers != "host,st,pid":
        raise InputError("--scene runs the scene's own robots; it takes neither --repeats nor "
                         "--controllers")
    if args.scene == "tags":
        from vass.demo.tag_scene import run_tag_scene_demo

        outcome = run_tag_scene_demo(args.output, quick=args.quick, seed=args.seed,
                                     progress=not args.quiet,
                                     say=None if args.quiet else print_line)
    else:
        outcome = run_scene_demo(args.output, args.scene, quick=args.quick, seed=args.seed,
                                 progress=not args.quiet, say=None if args.quiet else print_line)
    if not args.quiet:
        for line in (outcome.folder / "scene_report.md").read_text().splitlines():
            if line.startswith("|") or line.startswith("Identity") or \
                    line.startswith("Tracking") or line.startswith("Assignment"):
                print(line)
        print_line(f"vass demo: report in {outcome.folder / 'scene_report.md'} "
                   f"({outcome.seconds['total']:.0f} s)")
    return 0


def _campaign(args: argparse.Namespace, config) -> int:
    """``--repeats K``: the demo as a campaign; print the grouped statistics."""
    from vass.demo.repeats import run_demo_campaign, statistics_lines
    from vass.demo.run import print_line

    say = None if args.quiet else print_line
    result = run_demo_campaign(args.output, config, args.repeats, scheduler=args.scheduler,
                               workers=args.workers, progress=not args.quiet, say=say)
    failed = result.failures
    if not args.quiet:
        for line in statistics_lines(result.summary):
            print(line)
        print_line(f"vass demo: campaign report in {args.output}/campaign/report.html")
    for _, row in failed.iterrows():
        print_line(f"vass: run {row['name']!r} failed: {row['reason']}")
    return 1 if len(failed) else 0
