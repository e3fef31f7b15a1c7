"""A worker plugin that imports a campaign run's modules as the worker starts.

A fresh worker's first run would otherwise import OpenCV, PyAV, SciPy, matplotlib and rosbags
inside its task (a couple of seconds), after the client had prepared the campaign and submitted
it.  Started as the worker starts, on a daemon thread of its own, the imports overlap what the
client still does meanwhile (its own imports and checks, the plan of the campaign); a task that
needs a module before the thread is done waits on Python's import lock for it and never imports
it twice.  A module-level class, so that the nanny can pickle it into the worker process.
"""

from __future__ import annotations

import contextlib
import importlib
import threading
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin


class PreloadPlugin(WorkerPlugin):
    """Imports ``modules`` on a daemon thread of each worker it is set up on; a module that
    cannot be imported is left to the task that needs it (which then says why)."""

    idempotent = True
    name = "vass-preload"

    def __init__(self, modules: tuple[str, ...]) -> None:
        self.modules = tuple(modules)

    def setup(self, worker: Any) -> None:
        threading.Thread(target=self._load, name="vass-preload", daemon=True).start()

    def _load(self) -> None:
        for name in self.modules:
            with contextlib.suppress(Exception):
                importlib.import_module(name)
