"""Independent bands of an image worked on by two threads.

The renderer's one-off set-up (the floor as each pixel sees it, the dark background's code
values and noise maps) is numpy work on bands of rows that do not depend on each other, done
before the encoder starts: on one thread it leaves the machine's other cores idle while the user
waits.  NumPy releases the GIL inside its array operations (and OpenCV inside ``remap``), so two
threads on alternate bands take most of the second core.  Each band writes only its own rows,
and the arithmetic per band is the same as on one thread: the result is bit for bit the same.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor

#: Threads at most (the set-up's arrays are a few hundred MB at 2.7K; more threads gain little
#: on the machines vass targets and would hold more bands' temporaries at once).
MAX_THREADS = 2


def band_threads() -> int:
    """Threads for the band work: the cores this process may use, at most
    :data:`MAX_THREADS`."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(MAX_THREADS, cores))


def for_each_band(work: Callable[[int], None], starts: Iterable[int],
                  done: Callable[[], None] | None = None) -> None:
    """Call ``work(v0)`` for every band start ``v0``, on :func:`band_threads` threads.

    Parameters
    ----------
    work
        Does one band, writing its rows only.
    starts
        The bands' first rows.
    done
        Called in this thread after each band (a progress bar's update).

    Raises
    ------
    Exception
        The first band's exception (the other bands are still waited for).
    """
    starts = list(starts)
    threads = band_threads()
    if threads == 1 or len(starts) < 2:
        for v0 in starts:
            work(v0)
            if done is not None:
                done()
        return
    with ThreadPoolExecutor(max_workers=threads, thread_name_prefix="vass-band") as pool:
        for future in [pool.submit(work, v0) for v0 in starts]:
            future.result()
            if done is not None:
                done()
