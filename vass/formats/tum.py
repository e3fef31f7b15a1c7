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
        (N,) headings (rad), written as a rotation about z; identity when None (the camera sees
        a point, not an orientation).
    z
        Height written for every row (m); 0 so that evo's distances are planar.
    """
    t = np.asarray(t, dtype=float)
    xy = np.asarray(xy, dtype=float)
    n = len(t)
    if yaw is None or not np.isfinite(yaw).all():
        qz, qw = np.zeros(n), np.ones(n)
    else:
        qz, qw = np.sin(0.5 * np.asarray(yaw)), np.cos(0.5 * np.asarray(yaw))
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
        (N,) headings (rad), or None for the identity orientation.
    z
        Height of every pose (m).
    """
    check_target(path, "write_tum")
    return write_text_atomic(tum_lines(t, xy, yaw, z), path)
