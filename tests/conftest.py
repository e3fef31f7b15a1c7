"""Suite-wide set-up: the engine's measured scaling is seeded, not measured.

``vass batch`` and ``vass track --workers`` choose their shape from a measurement of this
machine (:mod:`vass.campaign.shape`, half a minute the first time).  The tests give them a
cached measurement instead, one in which two single-threaded workers beat a two-threaded
decoder (the shape the campaign and chunking tests exercise); the choice itself is tested in
``tests/batch/test_shape.py``.  A ``VASS_ENGINE_CACHE`` or ``VASS_ENGINE_SHAPE`` already set
is left as it is.
"""

from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def seeded_engine_scaling(tmp_path_factory):
    from vass.campaign.engine import machine_cores
    from vass.campaign.shape import CACHE_ENV, SHAPE_ENV, Scaling, write_cache

    if os.environ.get(CACHE_ENV) or os.environ.get(SHAPE_ENV):
        yield
        return
    os.environ[CACHE_ENV] = str(tmp_path_factory.mktemp("engine") / "engine.json")
    write_cache(Scaling(cores=machine_cores(), one_thread_s=2.0, two_threads_s=1.6,
                        two_workers_s=2.2))
    try:
        yield
    finally:
        os.environ.pop(CACHE_ENV, None)
