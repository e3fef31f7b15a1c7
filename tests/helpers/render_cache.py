"""Fixture footage made once and kept: across the test modules of a session, across the xdist
workers of a run, and across runs (under the pytest cache, ``.pytest_cache/d/vass-renders``).

An entry is a folder built by a fixture's ``build(folder)`` function.  Its key is a SHA-256 of
everything its bytes can depend on: the source of the packages that simulate and render
(``vass_base``, ``calib``, ``sim``: any edit there makes a new entry), the ``vass`` files a
builder names (e.g. the CLI module it calls), the source of the builder's module, its arguments,
and the
versions of the libraries that encode (PyAV bundles FFmpeg and x264) and compute (NumPy,
SciPy, OpenCV).  A changed renderer therefore never feeds a test a stale clip.

Only footage is cached: what a test checks (tracking, alignment, calibration of the footage)
is computed in the test session from it, so a broken tracker still fails its tests, and a
changed renderer makes new footage.  On a fresh clone the cache is empty and every entry is
made once in the run (the workers share it); the renderer's own tests (tests/render) render
in the session and do not use it.

Two processes asking for one entry at once: the first takes a lock (``mkdir`` is atomic) and
builds into a private temporary folder that it renames into place (``rename`` is atomic too);
the other waits for the rename.  A lock whose owner died (its pid is gone) is taken over.
Each caller gets a private copy of the entry, so a test that writes beside its footage cannot
change what another test sees.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

#: The packages whose code decides what a render holds.
RENDER_PACKAGES = ("vass_base", "calib", "sim")
#: The ``vass`` files behind ``vass simulate`` and ``vass render`` (for builders that call them).
CLI_RENDER = ("vass/cli/main.py", "vass/cli/render.py", "vass/cli/simulate.py")
#: The name of the pytest cache folder (``config.cache.mkdir``).
CACHE_NAME = "vass-renders"
#: Written last into a built entry: what it was made from (for a reader of the cache).
RECIPE = ".recipe.json"
#: A lock without an owner file older than this is left over from a crash (s).
ORPHAN_LOCK_S = 60.0
#: How often a waiting process looks again (s).
POLL_S = 0.2

_ROOT = Path(__file__).resolve().parents[2]


def source_digest(packages: tuple[str, ...] = RENDER_PACKAGES,
                  files: tuple[str, ...] = ()) -> str:
    """SHA-256 of the source of ``packages`` and of ``files`` (paths from the repository
    root): every ``.py``, ``.json`` and ``.txt`` file, its relative path and its bytes."""
    digest = hashlib.sha256()
    paths = []
    for package in packages:
        paths += [p for p in (_ROOT / package).rglob("*")
                  if p.suffix in (".py", ".json", ".txt") and "__pycache__" not in p.parts]
    paths += [_ROOT / name for name in files]
    for path in sorted(paths):
        digest.update(str(path.relative_to(_ROOT)).encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def _library_versions() -> dict[str, str]:
    import av
    import cv2
    import numpy
    import pandas
    import scipy

    return {"av": av.__version__, "ffmpeg": str(av.library_versions.get("libavcodec")),
            "cv2": cv2.__version__, "numpy": numpy.__version__, "pandas": pandas.__version__,
            "scipy": scipy.__version__}


def entry_key(name: str, build: Callable[..., object], args: dict, *,
              files: tuple[str, ...] = ()) -> str:
    """The key of an entry: ``name``, the render source, ``files``, the source of ``build``'s
    module (its constants included), ``args`` (JSON-able) and the library versions."""
    recipe = {"name": name, "source": source_digest(files=files),
              "build": Path(inspect.getsourcefile(build)).read_text(), "args": args,
              "libraries": _library_versions()}
    text = json.dumps(recipe, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def cached_folder(cache: Path | None, name: str, build: Callable[..., object], into: Path,
                  *, args: dict | None = None, files: tuple[str, ...] = ()) -> Path:
    """A private copy, at ``into`` (must not exist), of the folder ``build(folder, **args)``
    makes.

    Parameters
    ----------
    cache
        Folder of the entries (``None``: no cache, ``build`` runs into ``into``).
    name
        The entry's name (a fixture's name; part of the key and of the folder name).
    build
        ``build(folder, **args)`` fills the empty ``folder``; must depend only on ``args``,
        its module, the render packages and ``files``.
    into
        Where the copy goes.
    args
        The build's keyword arguments (JSON-able), part of the key.
    files
        More source files (from the repository root) the build depends on.

    Returns
    -------
    Path
        ``into``.
    """
    args = dict(args or {})
    if cache is None:
        into.mkdir(parents=True)
        build(into, **args)
        return into
    entry = cache / f"{name}-{entry_key(name, build, args, files=files)}"
    _build_once(entry, lambda folder: build(folder, **args),
                {"name": name, "args": args, "files": list(files)})
    shutil.copytree(entry, into, ignore=shutil.ignore_patterns(RECIPE))
    return into


def _build_once(entry: Path, build: Callable[[Path], None], recipe: dict) -> None:
    lock = entry.with_name(entry.name + ".lock")
    while not entry.is_dir():
        try:
            lock.mkdir()
        except FileExistsError:
            if _abandoned(lock):
                shutil.rmtree(lock, ignore_errors=True)
            else:
                time.sleep(POLL_S)
            continue
        try:
            (lock / "owner").write_text(str(os.getpid()))
            if not entry.is_dir():  # built while we were taking the lock
                _build(entry, build, recipe)
        finally:
            shutil.rmtree(lock, ignore_errors=True)


def _build(entry: Path, build: Callable[[Path], None], recipe: dict) -> None:
    work = entry.with_name(f".{entry.name}.building-{os.getpid()}")
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    try:
        build(work)
        (work / RECIPE).write_text(json.dumps(recipe, indent=1, default=str))
        os.rename(work, entry)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    _forget_older(entry)


def _abandoned(lock: Path) -> bool:
    """Whether the lock's owner is gone (or never wrote its pid and is long gone)."""
    try:
        pid = int((lock / "owner").read_text())
    except (OSError, ValueError):
        try:
            return time.time() - lock.stat().st_mtime > ORPHAN_LOCK_S
        except FileNotFoundError:
            return False  # released meanwhile
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


def _forget_older(entry: Path) -> None:
    """Remove the other entries of the same name (made from older sources), so that the cache
    holds one copy of each fixture."""
    name = entry.name.rsplit("-", 1)[0]
    for other in entry.parent.glob(f"{name}-*"):
        if other != entry and other.is_dir() and other.name.rsplit("-", 1)[0] == name \
                and not other.name.endswith(".lock"):
            shutil.rmtree(other, ignore_errors=True)
