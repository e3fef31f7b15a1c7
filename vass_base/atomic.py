"""Atomic file output: write to a temporary file beside the target, then rename.

A reader (or a crash) never sees a half-written file: either the old file is still there or the
new one is complete.  Lives in ``vass_base``, below ``calib``, ``sim`` and ``vass`` in the package
graph, so every package uses the one implementation.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from vass_base.errors import InputError


def ensure_writable_dir(directory: str | os.PathLike[str]) -> Path:
    """Create ``directory`` (and parents) if needed and check that files can be written there.

    Raises
    ------
    InputError
        If the folder cannot be created or is not writable.
    """
    path = Path(directory)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder {str(path)!r}: {exc.strerror or exc}; "
                         "choose a writable location with -o") from None
    if not path.is_dir():
        raise InputError(f"output path {str(path)!r} exists and is not a folder; choose another -o")
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(f"output folder {str(path)!r} is not writable; choose another -o")
    return path


def check_writable_location(target: str | os.PathLike[str]) -> None:
    """Check, creating nothing, that ``target`` could be written: its nearest existing ancestor
    is a writable folder (the folders in between are made when the file is written).

    Raises
    ------
    InputError
        If an ancestor is a file or the folder is not writable.
    """
    folder = Path(target).parent if str(Path(target).parent) else Path(".")
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise InputError(f"cannot write {str(target)!r}: {str(folder)!r} is a file, not a "
                         "folder; choose another output path")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"cannot write {str(target)!r}: folder {str(folder)!r} is not "
                         "writable; choose another output path")


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike[str], suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; on success rename it onto ``target``.

    On an exception the temporary file is removed and ``target`` is left as it was.

    Parameters
    ----------
    target
        The final file.
    suffix
        Suffix of the temporary file (default: the target's, so that writers that pick a format
        from the extension, such as matplotlib or PyAV, still work).
    """
    target = Path(target)
    folder = target.parent if str(target.parent) else Path(".")
    ensure_writable_dir(folder)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.",
                                    suffix=suffix or target.suffix or ".tmp", dir=folder)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        # mkstemp creates the file 0600; give the result the permissions a plain open() would.
        if tmp.exists():
            os.chmod(tmp, 0o666 & ~_current_umask())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(text: str, target: str | os.PathLike[str]) -> Path:
    """Write ``text`` to ``target`` atomically (UTF-8).

    Every writer of the three packages takes what to write first and where second.
    """
    check_target(target, "write_text_atomic")
    if isinstance(text, os.PathLike):
        raise TypeError("write_text_atomic(text, target): the text comes first, the file second")
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(target)


def write_json_atomic(data: Any, target: str | os.PathLike[str]) -> Path:
    """Write ``data`` as indented JSON to ``target`` atomically.

    Non-finite numbers (NaN, infinities: a metric that cannot be computed) are written as
    ``null``: they are not JSON, and strict readers refuse a file that holds them.
    """
    check_target(target, "write_json_atomic")
    text = json.dumps(json_safe(data), indent=2, default=_json_default, allow_nan=False)
    return write_text_atomic(text + "\n", target)


def check_target(target: Any, function: str) -> None:
    """TypeError unless ``target`` is a path: the writers take the data first and the file
    second, and a call in the other order is refused rather than writing to a wrong name."""
    if not isinstance(target, (str, os.PathLike)):
        raise TypeError(f"{function}: the file to write comes after the data (got a "
                        f"{type(target).__name__} where the path goes)")


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float (also inside numpy arrays) replaced by None."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return json_safe(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def partial_path(target: str | os.PathLike[str]) -> Path:
    """Where an interrupted job keeps what it had done: ``track.csv`` -> ``track.partial.csv``.

    The name cannot pass for the complete result, and :func:`is_partial_path` recognises it.
    """
    target = Path(target)
    return target.with_name(f"{target.stem}{PARTIAL_TAG}{target.suffix}")


def is_partial_path(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is named as a partial result (see :func:`partial_path`)."""
    return PARTIAL_TAG in Path(path).name


#: What marks a partial result's name.
PARTIAL_TAG = ".partial"


def _json_default(value: Any) -> Any:
    # numpy scalars and arrays appear in results all the time; write them as plain JSON.
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


@contextlib.contextmanager
def staged_folder(target: str | os.PathLike[str], owned: Iterable[str]) -> Iterator[Path]:
    """Build a report folder beside ``target`` and move it into place only when it is complete.

    Yields an empty staging folder (a hidden name beside ``target``).  When the block finishes,
    every entry written there replaces the entry of the same name in ``target`` (created if
    needed), and the entries of ``owned`` that this run did not write are removed from
    ``target``, so no stale figure of an earlier run sits beside new numbers.  Other files in
    ``target`` (the user's own) are left alone.  When the block fails, the staging folder is
    removed and ``target`` is as it was (or, if it did not exist, still does not).

    Parameters
    ----------
    target
        The report folder.
    owned
        Names of the entries a complete report may hold (files or folders).
    """
    target = Path(target)
    parent = target.parent if str(target.parent) else Path(".")
    if target.exists() and not target.is_dir():
        raise InputError(f"output path {str(target)!r} exists and is not a folder; choose "
                         "another -o")
    ensure_writable_dir(parent)
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".incomplete", dir=parent))
    try:
        yield stage
        ensure_writable_dir(target)
        written = {entry.name for entry in stage.iterdir()}
        for name in set(owned) | written:  # this run's entries replace, stale ones go
            _remove(target / name)
        for name in written:
            os.replace(stage / name, target / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


@contextlib.contextmanager
def removed_if_left_empty(directory: str | os.PathLike[str]) -> Iterator[Path]:
    """Create ``directory`` for the block's outputs; if the block fails and leaves it empty,
    remove it again (a failed command leaves no empty folder behind)."""
    path = Path(directory)
    existed = path.exists()
    folder = ensure_writable_dir(path)
    try:
        yield folder
    except BaseException:
        if not existed:
            with contextlib.suppress(OSError):
                folder.rmdir()  # only succeeds when empty
        raise
