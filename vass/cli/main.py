"""The ``vass`` command line: one subcommand per module of this package.

Each subcommand module defines ``register(subparsers)`` (build its parser, cheap imports only) and
``run(args) -> int``.  This module owns what they share: ``--quiet`` and ``--debug``, and the rule
that bad input is one line on stderr, ``vass: error: <what is wrong and what to do>``, with exit
status 2 and no traceback (unless ``--debug``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from vass_base.errors import InputError

SUBCOMMANDS = ("simulate", "render", "calibrate", "track", "align", "demo", "batch")
EXIT_INPUT_ERROR = 2


class OneLineErrorParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are the contract's one line, exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        hint = f" (see {self.prog} --help)"
        self.exit(EXIT_INPUT_ERROR, f"vass: error: {message}{hint}\n")


def add_common_options(parser: argparse.ArgumentParser) -> None:
    """``--quiet`` and ``--debug``, which every subcommand takes."""
    parser.add_argument("--quiet", action="store_true", help="no progress bars or summaries")
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback on errors")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineErrorParser(
        prog="vass",
        description="Overhead-camera ground truth for planar robots: simulate a skid-steered robot "
                    "under HOST, ST or PID control, render synthetic GoPro footage of it, "
                    "calibrate a camera from a floor grid, track an LED in the video and align "
                    "the track with the robot's own log.",
        epilog="Run 'vass COMMAND --help' for the options of each command.")
    parser.add_argument("--version", action="version", version=f"vass {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineErrorParser)
    sub.required = True
    for name in SUBCOMMANDS:
        try:
            module = importlib.import_module(f"vass.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"vass.cli.{name}":
                raise
            continue  # a command not built yet in this checkout
        sub_parser = module.register(sub)
        add_common_options(sub_parser)
        sub_parser.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        if getattr(args, "debug", False):
            raise
        print(f"vass: error: {exc}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except KeyboardInterrupt:
        print("vass: interrupted", file=sys.stderr)
        return 130


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("vass")
    except Exception:  # not installed (running from a source tree)
        return "unknown"


if __name__ == "__main__":
    sys.exit(main())
