"""Progress that suits where it goes: a live bar on a terminal, plain lines in a log file.

A tqdm bar redraws itself many times a second; sent to a file or a job scheduler's log it leaves
kilobytes of carriage returns.  :func:`progress_bar` gives the bar only when stderr is a
terminal, and otherwise a line such as ``vass track: 40% (932/2330 frame)`` at every tenth of
the work or every 30 s, whichever comes first, and nothing for work that ends within 5 s.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

#: Seconds between two plain progress lines at most.
LINE_INTERVAL_S = 30.0
#: Fraction of the work between two plain progress lines at most.
LINE_FRACTION = 0.1
#: Work shorter than this (s) prints no plain line at all: the contract shows progress on work
#: longer than a few seconds, and a short command's stderr keeps only its one-line messages.
LINE_DELAY_S = 5.0


class LineProgress:
    """A tqdm-like counter that prints a plain line every ~10 % or ~30 s.

    Parameters
    ----------
    total
        Units of work expected (None: unknown; lines then come every ``LINE_INTERVAL_S``).
    desc
        What is counted, at the start of each line.
    unit
        Name of one unit.
    file
        Where the lines go.
    initial
        Units already done when the work starts (a resumed job's).
    """

    def __init__(self, total: int | None, desc: str, unit: str, file: TextIO,
                 initial: int = 0) -> None:
        self.total = total
        self.desc = desc
        self.unit = unit
        self.file = file
        self.n = initial
        self._start = self._last_time = time.monotonic()
        self._last_n = initial

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.monotonic()
        step = (self.total or 0) * LINE_FRACTION
        if now - self._start < LINE_DELAY_S:
            return
        if (step and self.n - self._last_n >= step) or now - self._last_time >= LINE_INTERVAL_S:
            self._emit()
            self._last_time, self._last_n = now, self.n

    def set_postfix_str(self, text: str) -> None:  # tqdm's API; plain lines show no postfix
        del text

    def set_description(self, desc: str) -> None:
        self.desc = desc

    def _emit(self) -> None:
        units = self.unit if self.unit.endswith("s") else f"{self.unit}s"
        share = f"{100 * self.n / self.total:.0f}% ({self.n}/{self.total} {units})" \
            if self.total else f"{self.n} {units}"
        # every line vass prints on stderr is a "vass:" line, progress included
        label = self.desc if self.desc.startswith("vass:") else f"vass: {self.desc}"
        print(f"{label}: {share}", file=self.file, flush=True)

    def close(self) -> None:
        pass

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class _Silent(LineProgress):
    def update(self, n: int = 1) -> None:
        self.n += n


def progress_bar(total: int | None, desc: str, unit: str = "it", *, enabled: bool = True,
                 file: TextIO | None = None, initial: int = 0, **tqdm_options: Any) -> Any:
    """A progress counter with tqdm's ``update``/``close``/``set_postfix_str`` interface.

    Parameters
    ----------
    total
        Units of work expected (None if unknown).
    desc
        Label (e.g. ``"vass track"``).
    unit
        Name of one unit (e.g. ``"frame"``).
    enabled
        False: count silently (``--quiet``).
    file
        Stream (default: stderr).
    initial
        Units already done (a resumed job's): counted, not shown as progress made now.
    **tqdm_options
        Passed to tqdm when a bar is drawn.
    """
    stream = file if file is not None else sys.stderr
    if not enabled:
        return _Silent(total, desc, unit, stream, initial)
    isatty = getattr(stream, "isatty", None)
    if isatty is not None and isatty():
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit=unit, file=stream, initial=initial,
                    **tqdm_options)
    return LineProgress(total, desc, unit, stream, initial)
