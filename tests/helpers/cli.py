"""``vass ARGS`` run in the test's own process, its exit status and what it printed.

A subprocess pays the interpreter's start and the imports (about 1.5 s) for each call; the
tests that check what a command says and leaves behind run it here instead.  Each command
keeps at least one test that runs the real ``vass`` as a subprocess (its exit status as the
shell sees it, its entry point).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Completed:
    """What ``vass ARGS`` did, as :class:`subprocess.CompletedProcess` names it."""

    returncode: int
    stdout: str
    stderr: str


def run_vass(capfd, *args) -> Completed:
    """Run ``vass ARGS`` in-process, with ``capfd`` (pytest's fixture) capturing its output."""
    from vass.cli.main import main

    capfd.readouterr()  # what the test printed before is not the command's
    try:
        status = main([str(a) for a in args])
    except SystemExit as exc:  # argparse's --help and usage errors
        status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    out, err = capfd.readouterr()
    return Completed(int(status), out, err)
