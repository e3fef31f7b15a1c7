"""TUM trajectory text (``t x y z qx qy qz qw``), which evo and most SLAM tools read."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from vass_base.atomic import check_target, write_text_atomic


def tum_lines(t: np.ndarray, xy: np.ndarray, yaw: np.ndarray | None = None,
              z: float = 0.0) -> str:
    """TUM text for planar positions.

    Parameters
    ----------
    t
        (N,) times (s).
    xy
        (N, 2) positions (m).
    yaw
        (N,) headings (rad), written as a rotation about z; the identity when None (a single
        LED: the camera sees a point, not an orientation) and in rows where it is NaN.
    z
        Height written for every row (m); 0 so that evo's distances are planar.
    """
    t = np.asarray(t, dtype=float)
    xy = np.asarray(xy, dtype=float)
    n = len(t)
    half = np.zeros(n) if yaw is None else 0.5 * np.asarray(yaw, dtype=float)
    half = np.where(np.isfinite(half), half, 0.0)
    qz, qw = np.sin(half), np.cos(half)
    table = np.column_stack([t, xy[:, 0], xy[:, 1], np.full(n, z), np.zeros(n), np.zeros(n),
                             qz, qw])
    body = "\n".join(" ".join(f"{v:.9f}" for v in row) for row in table)
    return "# timestamp x y z q_x q_y q_z q_w\n" + body + "\n"


def write_tum(t: np.ndarray, xy: np.ndarray, path: str | os.PathLike[str],
              yaw: np.ndarray | None = None, z: float = 0.0) -> Path:
    """Write a TUM trajectory file atomically (see :func:`tum_lines`).

    Parameters
    ----------
    t
        (N,) times (s).
    xy
        (N, 2) positions (m).
    path
        The file to write.
    yaw
        (N,) headings (rad), or None for the identity orientation (also in NaN rows).
    z
        Height of every pose (m).
    """
    check_target(path, "write_tum")
    return write_text_atomic(tum_lines(t, xy, yaw, z), path)
