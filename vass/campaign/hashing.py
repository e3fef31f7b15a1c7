"""The per-run hash that lets a campaign resume: inputs and options, not paths.

A file's fingerprint is its size and a SHA-256 of its content: the whole content for files up to
:data:`FULL_HASH_BYTES` (logs, calibrations, grid images), and for larger ones (videos of
gigabytes, which a resume must not read in full) the first and last :data:`SAMPLE_BYTES` plus the
modification time.  A re-encoded or re-trimmed video changes its size or its ends; a file merely
copied elsewhere keeps its fingerprint, except a large one whose copy did not keep the
modification time (it is then done again, which is safe).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: Files up to this size are hashed whole (bytes).
FULL_HASH_BYTES = 64 * 1024 * 1024
#: Bytes hashed at each end of a larger file.
SAMPLE_BYTES = 1024 * 1024
#: Bumped when what a run computes changes in a way the options do not show.
ENGINE_VERSION = 1


def file_fingerprint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Size and content digest of a file, or of every file in a folder (a ROS 2 bag).

    Returns
    -------
    dict
        ``{"size": bytes, "sha256": hex}`` (``"mtime_ns"`` too for a sampled large file).
    """
    path = Path(path)
    if path.is_dir():
        digest = hashlib.sha256()
        size = 0
        for child in sorted(p for p in path.rglob("*") if p.is_file()):
            part = file_fingerprint(child)
            size += part["size"]
            digest.update(str(child.relative_to(path)).encode())
            digest.update(json.dumps(part, sort_keys=True).encode())
        return {"size": size, "sha256": digest.hexdigest()}
    stat = path.stat()
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        if stat.st_size <= FULL_HASH_BYTES:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
            return {"size": stat.st_size, "sha256": digest.hexdigest()}
        digest.update(handle.read(SAMPLE_BYTES))
        handle.seek(-SAMPLE_BYTES, os.SEEK_END)
        digest.update(handle.read(SAMPLE_BYTES))
    return {"size": stat.st_size, "sha256": digest.hexdigest(), "mtime_ns": stat.st_mtime_ns}


def run_hash(inputs: dict[str, str], run_options: dict[str, Any],
             batch_options: dict[str, Any],
             fingerprint: Callable[[str], dict[str, Any]] = file_fingerprint) -> str:
    """SHA-256 (hex) of a run's input fingerprints, its row's options and the campaign's options.

    Parameters
    ----------
    inputs
        Role -> path (``video``, ``log``, ``calibration``).
    run_options
        The row's own options (camera, marker height, topic, time offset).
    batch_options
        Options common to the campaign (tracking, alignment, figures).
    fingerprint
        The fingerprint function (a memoised :func:`file_fingerprint` when many runs share a
        calibration).
    """
    record = {"engine": ENGINE_VERSION, "vass": _package_version(),
              "inputs": {role: fingerprint(p) for role, p in sorted(inputs.items())},
              "run": run_options, "batch": batch_options}
    text = json.dumps(record, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _package_version() -> str:
    try:
        from importlib.metadata import version

        return version("vass")
    except Exception:  # running from a source tree
        return "unknown"
