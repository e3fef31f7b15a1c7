"""Suite-wide fixtures and scheduling.

``render_cache``: the folder of footage that fixtures render once and keep (see
``tests/helpers/render_cache.py``): the pytest cache's ``vass-renders`` folder, shared by the
xdist workers and kept between runs.  ``VASS_RENDER_CACHE=off`` (or ``-p no:cacheprovider``)
keeps it to the run: the workers of one run still share it, nothing outlives the run.

Scheduling under ``pytest -n N --dist loadgroup --no-loadscope-reorder`` (``make test``):
every test is in an xdist group, its module's, so a module's fixtures are made on one worker
only; the modules that share costly session fixtures (tests/campaign's campaign on an embedded
cluster and its runs one by one) are one group.  The groups known to be long are sent
first, so that no worker is left with a long one at the end.

The engine's measured scaling is seeded, not measured: ``vass batch`` and ``vass track
--workers`` choose their shape from a measurement of this machine (:mod:`vass.campaign.shape`,
half a minute the first time).  The tests give them a cached measurement instead, one in which
two single-threaded workers beat a two-threaded decoder (the shape the campaign and chunking
tests exercise); the choice itself is tested in ``tests/campaign/test_shape.py``.  A
``VASS_ENGINE_CACHE`` or ``VASS_ENGINE_SHAPE`` already set is left as it is.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from helpers.render_cache import CACHE_NAME

#: Modules that share costly session fixtures (tests/campaign/conftest.py's campaign on an
#: embedded cluster and its runs one by one, tests/demo/conftest.py's quick demo): one xdist
#: group each, so that those are made once.
#: (A cheap session fixture used by modules of different groups is made once per worker:
#: tests/reliability's world costs the second worker about 4 CPU s, tests/alignment's odometry
#: run about 2 s, less than what one group of them would cost the balance.)
SHARED = {"campaign/test_batch_local.py": "tests/campaign/shared",
          "campaign/test_batch_cluster.py": "tests/campaign/shared",
          "campaign/test_batch_split.py": "tests/campaign/shared",
          "campaign/test_report_browser.py": "tests/campaign/shared",
          "demo/test_demo.py": "tests/demo/quick",
          "demo/test_demo_overlap.py": "tests/demo/quick"}
#: The longest groups (from ``--durations`` and the tests' CPU time; a minute or more on 2
#: cores), longest first: they start first.  The groups not listed follow in pytest's order.
#: CPU seconds measured per group (a per-test getrusage of the worker and its children):
#: the demo's repeats ~158, campaign ~130, the quick demo (HOST and ST) ~92, the scene demo
#: ~54, the notebook ~48, the grid campaign ~37, the marker campaign ~24.
LONG_GROUPS = ("tests/demo/test_demo_repeats.py", "tests/campaign/shared",
               "tests/demo/quick", "tests/demo/test_scene_demo.py",
               "tests/demo/test_notebook.py", "tests/campaign/test_grid_calibration.py",
               "tests/campaign/test_batch_marker.py", "tests/reliability/test_matrix.py",
               "tests/tracking/test_end_to_end.py", "tests/tracking/test_camera_motion.py",
               "tests/grid_calibration/test_accuracy.py", "tests/render/test_long_clip.py",
               "tests/markers/test_marker_tracking.py")


@pytest.fixture(scope="session")
def render_cache(request, tmp_path_factory) -> Path:
    """The folder of kept renders (see the module's docstring)."""
    cache = getattr(request.config, "cache", None)
    if cache is not None and os.environ.get("VASS_RENDER_CACHE", "on") != "off":
        return cache.mkdir(CACHE_NAME)
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # the run's folder, common to its workers
    folder = base / CACHE_NAME
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _group(item: pytest.Item, tests: Path) -> str:
    path = Path(item.path)
    try:
        name = path.relative_to(tests).as_posix()
    except ValueError:
        return str(path)
    return SHARED.get(name, f"tests/{name}")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """On an xdist worker: the groups, long ones first (a run without xdist keeps pytest's
    order and marks nothing)."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return
    tests = Path(__file__).resolve().parent
    groups = {id(item): _group(item, tests) for item in items}
    rank = {name: k for k, name in enumerate(LONG_GROUPS)}
    # a stable sort: the order within a group, and of the groups not listed, is pytest's
    items.sort(key=lambda item: rank.get(groups[id(item)], len(rank)))
    for item in items:
        item.add_marker(pytest.mark.xdist_group(groups[id(item)]))


@pytest.fixture(autouse=True)
def sigint_as_found(request):
    """A test that leaves Ctrl-C's handler changed (ignored, say) would change every later
    test in its worker and the children they start: say which, and put it back."""
    import signal
    import warnings

    before = signal.getsignal(signal.SIGINT)
    yield
    after = signal.getsignal(signal.SIGINT)
    if after is not before:
        warnings.warn(f"{request.node.nodeid} left SIGINT's handler {after!r} (was {before!r}); "
                      "restored", pytest.PytestWarning, stacklevel=1)
        signal.signal(signal.SIGINT, before)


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
