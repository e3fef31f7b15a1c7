"""``vass cameras [--model M] [--mode MODE] [--size WxH] [--fps F]``: the bundled lens database."""

from __future__ import annotations

import argparse

DESCRIPTION = """\
List the entries of the bundled GoPro lens database (the GoPro folder of the public Gyroflow
lens-profile database, CC0): one entry per camera model, lens mode, resolution and frame rate
a profile was calibrated at or lists as compatible.  Any entry name can be given to --camera
(vass calibrate, vass render); at another resolution of the same aspect its camera matrix is
scaled.  Filters combine; --model matches part of the model name (hero5 matches HERO5 Black and
HERO5 Session), --mode is exact (Wide does not match Max Wide)."""

EPILOG = """\
examples:
  vass cameras --model "HERO5 Black" --mode Linear
  vass cameras --model hero10 --mode wide --size 3840x2160 --fps 59.94
  vass cameras --json > lenses.json

Entries marked 'warp' need GoPro's SuperView/HyperView digital lens, which vass's camera model
does not include: they are listed but refused by --camera."""


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "cameras", help="list the bundled GoPro lens profiles (for --camera)",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", default=None, metavar="M",
                        help="camera model, or part of it (e.g. 'HERO5 Black', hero11)")
    parser.add_argument("--mode", default=None, metavar="MODE",
                        help="lens mode: Linear, Wide, Narrow, Medium, SuperView, Max Wide, ...")
    parser.add_argument("--size", default=None, metavar="WxH", help="resolution, e.g. 2704x1520")
    parser.add_argument("--fps", type=float, default=None, metavar="F",
                        help="frame rate (frames/s), e.g. 29.97")
    parser.add_argument("--json", action="store_true", help="print the entries as JSON")
    return parser


def parse_size(text: str) -> tuple[int, int]:
    """``"2704x1520"`` -> ``(2704, 1520)``; InputError on anything else."""
    from vass_base.errors import InputError

    parts = text.lower().replace("*", "x").split("x")
    try:
        width, height = (int(p) for p in parts)
    except ValueError:
        raise InputError(f"--size must be WIDTHxHEIGHT in pixels (e.g. 2704x1520), got {text!r}"
                         ) from None
    if width <= 0 or height <= 0:
        raise InputError(f"--size must be positive, got {text!r}")
    return width, height


def run(args: argparse.Namespace) -> int:
    import json
    import math
    from dataclasses import asdict

    from calib.lens_database import find_entries
    from vass_base.errors import InputError

    size = parse_size(args.size) if args.size else None
    if args.fps is not None and not (math.isfinite(args.fps) and args.fps > 0):
        raise InputError(f"--fps must be a positive number of frames per second (e.g. 29.97), "
                         f"got {args.fps}")
    entries = find_entries(model=args.model, mode=args.mode, size=size, fps=args.fps)
    if args.json:
        print_lines([json.dumps([asdict(e) for e in entries], indent=1)])
        return 0
    if not entries:
        raise InputError("no lens database entry matches these filters; loosen them (vass "
                         "cameras --model M lists a model's modes and sizes)")
    lines = []
    for e in entries:
        fps = f"{e.fps:7.3f}" if e.fps else "      ?"
        flags = ("calibrated " if e.calibrated else "") + ("warp" if e.digital_lens else "")
        lines.append(f"{e.name:58s} {e.model:18s} {e.mode or '?':10s} "
                     f"{e.width:>5d}x{e.height:<5d} {fps} fps {e.note:8s} {flags}".rstrip())
    if not args.quiet:
        lines.append(f"{len(entries)} entries")
    print_lines(lines)
    return 0


def print_lines(lines: list[str]) -> None:
    """Print to stdout; a reader that stops early (``| head``) is not an error."""
    import os
    import sys

    try:
        print("\n".join(lines))
        sys.stdout.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
