"""Atomic file output: write to a temporary file beside the target, then rename.

A reader (or a crash) never sees a half-written file: either the old file is still there or the
new one is complete.  Lives in ``vass_base``, below ``calib``, ``sim`` and ``vass`` in the package
graph, so every package uses the one implementation.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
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
    """Write ``data`` as indented JSON to ``target`` atomically."""
    check_target(target, "write_json_atomic")
    return write_text_atomic(json.dumps(data, indent=2, default=_json_default) + "\n", target)


def check_target(target: Any, function: str) -> None:
    """TypeError unless ``target`` is a path: the writers take the data first and the file
    second, and a call in the other order is refused rather than writing to a wrong name."""
    if not isinstance(target, (str, os.PathLike)):
        raise TypeError(f"{function}: the file to write comes after the data (got a "
                        f"{type(target).__name__} where the path goes)")


def _json_default(value: Any) -> Any:
    # numpy scalars and arrays appear in results all the time; write them as plain JSON.
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
