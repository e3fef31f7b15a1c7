"""The ``vass`` command line: one subcommand per module of this package.

Each subcommand module defines ``register(subparsers)`` (build its parser, cheap imports only) and
``run(args) -> int``.  This module owns what they share: ``--quiet`` and ``--debug``, the rule
that bad input is one line on stderr, ``vass: error: <what is wrong and what to do>``, with exit
status 2 and no traceback (unless ``--debug``), warnings as one line ``vass: warning: ...``, and
SIGTERM and SIGHUP handled as Ctrl-C (a job scheduler's stop or a closed ssh session keeps what
an interrupted command had done, as Ctrl-C does).

Exit statuses: 0 done; 2 bad input (nothing written); 3 done with data lost (e.g. a truncated
video: the output holds what could be read, and says how much was lost); 128 + the signal's
number when interrupted (130 for Ctrl-C), the partial result kept under a ``.partial`` name.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import importlib
import os
import signal
import sys
import warnings
from collections.abc import Iterator, Sequence

from vass_base.errors import InputError

SUBCOMMANDS = ("simulate", "render", "calibrate", "track", "align", "demo", "batch", "cameras",
               "info", "live")
EXIT_INPUT_ERROR = 2
#: Finished, but some of the input could not be used (a truncated video): the output says how
#: much was lost.  Scripts test for it; ``--strict`` makes it an error instead.
EXIT_DATA_LOST = 3
#: Signals that stop a command the way Ctrl-C does.
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP")
                     if hasattr(signal, name))


class Stopped(KeyboardInterrupt):
    """A stop signal (SIGTERM, SIGHUP) raised as Ctrl-C is, so the same clean-up runs."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"stopped by signal {signum}")
        self.signum = signum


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


class _VersionAction(argparse.Action):
    """``--version``: argparse's own, but the version is looked up when asked for
    (``importlib.metadata`` is not imported by every command)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS,
                 default: str = argparse.SUPPRESS,
                 help: str = "show program's version number and exit") -> None:
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0,
                         help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(f"vass {_version()}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineErrorParser(
        prog="vass",
        description="Overhead-camera ground truth for planar robots: simulate a skid-steered robot "
                    "under HOST, ST or PID control, render synthetic GoPro footage of it, "
                    "calibrate a camera from a floor grid, track an LED in the video and align "
                    "the track with the robot's own log.",
        epilog="Run 'vass COMMAND --help' for the options of each command.")
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineErrorParser)
    sub.required = True
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"vass.cli.{name}")
        sub_parser = module.register(sub)
        add_common_options(sub_parser)
        sub_parser.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``vass`` command; returns the exit status (see the module's docstring)."""
    if argv is None:  # the process is the command (the ``vass`` script, ``python -m``)
        atexit.register(_exit_without_collecting)
    # OpenCV's and FFmpeg's own log lines ([ WARN:0@...]) are not ours to show
    os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")
    _quiet_libraries()
    words = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in words
    try:
        with _stop_signals_as_interrupt(), _one_line_warnings(debug, quiet="--quiet" in words):
            parser = build_parser()
            args = parser.parse_args(argv)
            return int(args._run(args) or 0)
    except InputError as exc:
        if debug:
            raise
        print(f"vass: error: {exc}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except KeyboardInterrupt as exc:
        if debug:
            raise
        signum = exc.signum if isinstance(exc, Stopped) else int(signal.SIGINT)
        print("vass: interrupted" + (f" by signal {signum}" if isinstance(exc, Stopped) else "")
              + "; nothing complete was written", file=sys.stderr)
        return 128 + signum
    except OSError as exc:  # a full disk, a folder that vanished: the user's to fix, not a bug
        if debug:
            raise
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"vass: error: {exc.strerror or exc}{where}: free space, fix the permissions or "
              "choose another output location", file=sys.stderr)
        return EXIT_INPUT_ERROR


def _quiet_libraries() -> None:
    """Silence the log lines OpenCV and FFmpeg write straight to stderr (an OpenCV already
    imported has read OPENCV_LOG_LEVEL; set its level directly)."""
    cv2 = sys.modules.get("cv2")
    if cv2 is not None:
        with contextlib.suppress(AttributeError):
            cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    av = sys.modules.get("av")
    if av is not None:
        with contextlib.suppress(AttributeError):
            av.logging.set_level(av.logging.ERROR)


@contextlib.contextmanager
def _stop_signals_as_interrupt() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`Stopped` (a KeyboardInterrupt) while the block runs."""
    def stop(signum: int, frame: object) -> None:
        raise Stopped(signum)

    previous = {}
    for signum in STOP_SIGNALS:
        with contextlib.suppress(ValueError, OSError):  # not the main thread: leave them be
            previous[signum] = signal.signal(signum, stop)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextlib.contextmanager
def _one_line_warnings(debug: bool, quiet: bool = False) -> Iterator[None]:
    """Python warnings as ``vass: warning: <message>``, one line each; a file read because it
    lay beside an input as ``vass: note: ...`` (not with ``--quiet``); numerical RuntimeWarnings
    (an empty mean on a short phase, say) only with ``--debug``."""
    from vass_base.errors import SidecarFileWarning, VassWarning

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = " ".join(str(message).split())
        note = issubclass(category, SidecarFileWarning)
        if note and quiet:
            return
        print(f"vass: {'note' if note else 'warning'}: {text}", file=file or sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = show
        warnings.simplefilter("always", VassWarning)  # each said, however often a run repeats
        if not debug:
            warnings.simplefilter("ignore", RuntimeWarning)
        yield


def _exit_without_collecting() -> None:
    """Leave the garbage collector out of the interpreter's shutdown.

    A command's last act is its process's exit, and Python's shutdown would sweep every
    object the libraries made at import (pandas alone: tenths of a second); the operating
    system frees the memory anyway.  Registered first, so it runs after every other exit
    handler (files, temporary folders and threads are closed by those and by their ``with``
    blocks, not by the collector); objects without cycles are still freed and finalised.
    """
    import gc

    gc.freeze()


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("vass")
    except Exception:  # not installed (running from a source tree)
        return "unknown"


if __name__ == "__main__":
    sys.exit(main())
