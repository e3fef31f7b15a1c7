"""A pytest plugin that writes each test's CPU time, for keeping ``LONG_GROUPS`` current.

``--durations`` gives wall time, which on a shared machine is mostly other people's load; CPU
time (this process's and its waited children's: renderers, ``vass`` subprocesses, Dask
workers) is the test's own work.  Usage::

    CPU_PROFILE=cpu.tsv python -m pytest -n 2 --dist loadgroup --no-loadscope-reorder \\
        -p helpers.cpu_profile

appends one line per test (set-up and teardown included) to ``cpu.tsv``: node id, CPU s, wall
s, xdist worker.  Summed by file::

    awk -F'\\t' '{split($1,a,"::"); c[a[1]]+=$2} END {for (f in c) print c[f], f}' cpu.tsv \\
        | sort -rn | head
"""

from __future__ import annotations

import os
import resource
import time

import pytest


def _cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    target = os.environ.get("CPU_PROFILE")
    cpu, wall = _cpu_seconds(), time.perf_counter()
    yield
    if target:
        with open(target, "a", encoding="utf-8") as out:
            out.write(f"{item.nodeid}\t{_cpu_seconds() - cpu:.2f}\t"
                      f"{time.perf_counter() - wall:.2f}\t"
                      f"{os.environ.get('PYTEST_XDIST_WORKER', '-')}\n")
