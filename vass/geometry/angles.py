"""Angles."""

from __future__ import annotations

import numpy as np


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into [-pi, pi).

    Parameters
    ----------
    angle
        Angles (rad), a scalar or any shape.

    Returns
    -------
    ndarray
        The same shape, float (a 0-d array for a scalar: ``float(...)`` it where a number is
        wanted).
    """
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
