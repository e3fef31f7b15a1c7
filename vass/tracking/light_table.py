"""One light's rows, from its per-frame spots to times, metres and uncertainties: the one table
writer behind the single LED's ``track.csv`` and a marker file's ``lights.csv``.

Vectorised over the frames of one light (a marker file's lights each at their own height):

1. the spots' centres and photometry as columns (NaN where no spot was taken);
2. each centre's sigma: the detection's, with ``pixel_sigma_floor`` added in quadrature;
3. capture times, rolling shutter and mid-exposure (:meth:`FrameTiming.capture_times`);
4. for the single LED, the rows whose exposure an occlusion cut short
   (:mod:`vass.tracking.exposure`) and the optional gap filling
   (:mod:`vass.tracking.interpolate`);
5. metres on the light's plane and their sigmas: the centre's noise through the plane's Jacobian
   (``pixel_sigma``, per axis) and the calibration's error (``calibration_sigma``) in quadrature.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from calib.calibration import Calibration
from vass.tracking.exposure import flag_partial_exposures_by_setting
from vass.tracking.frame_timing import FrameTiming
from vass.tracking.interpolate import interpolate_gaps as fill_gaps
from vass.tracking.metric import plane_jacobian, to_metres
from vass.tracking.uncertainty import calibration_sigma, position_sigma

#: A spot's photometry, as columns of the single LED's track.
PHOTOMETRY = ("flux", "peak", "area", "saturated", "radius", "background")


def spot_column(spots: Sequence[Any], name: str) -> np.ndarray:
    """Attribute ``name`` of every spot (NaN for None), float."""
    return np.array([getattr(s, name) if s is not None else np.nan for s in spots], dtype=float)


def measure_light(spots: Sequence[Any], flags: Sequence[str], frame_time: np.ndarray,
                  calib: Calibration, timing: FrameTiming, height: float,
                  pixel_sigma_floor: float, *, partial_exposures: bool = False,
                  interpolate_gaps: int = 0) -> dict[str, np.ndarray]:
    """One light's columns over the frames (see module docs).

    Parameters
    ----------
    spots
        (N,) the :class:`~vass.detection.Spot` taken as the light in each frame, or None.
    flags
        (N,) each frame's flag (``ok``, ``ambiguous``, ``missing``).
    frame_time
        (N,) the frames' presentation times (s).
    calib
        The camera.
    timing
        The frames' read-out and exposures.
    height
        The light's plane above the floor (m).
    pixel_sigma_floor
        Noise of a centre the detection's sigma does not see (px, per axis).
    partial_exposures
        Flag the rows whose exposure an occlusion cut short (the single LED).
    interpolate_gaps
        Fill gaps of at most this many frames between ``ok`` rows (0: none).

    Returns
    -------
    dict
        ``t, exposure`` (s), ``u, v, sigma_u, sigma_v`` (px), ``x, y, sigma_x, sigma_y`` (m),
        ``flag`` (object), ``pixel_sigma`` (m, per axis: the centre's noise alone),
        ``calibration_sigma`` (m, per axis) and the :data:`PHOTOMETRY` columns, each (N,).
    """
    n = len(flags)
    frame_time = np.asarray(frame_time, dtype=float)
    flag = np.asarray(flags, dtype=object)
    columns = {name: spot_column(spots, name) for name in ("u", "v", "sigma_u", "sigma_v",
                                                           *PHOTOMETRY)}
    uv = np.stack([columns["u"], columns["v"]], axis=1) if n else np.zeros((0, 2))
    sigma_uv = np.sqrt(np.stack([columns["sigma_u"], columns["sigma_v"]], axis=1) ** 2
                       + pixel_sigma_floor ** 2) if n else np.zeros((0, 2))
    t, exposure = timing.capture_times(frame_time, uv[:, 1])
    if partial_exposures:
        flag = flag_partial_exposures_by_setting(flag, columns["flux"], exposure)
    if interpolate_gaps > 0:
        # Each frame's mid-exposure offset goes into its "frame time", the row delay is left.
        t, uv, sigma_uv, flag = fill_gaps(frame_time + 0.5 * exposure, t, uv, sigma_uv, flag,
                                          interpolate_gaps, timing.row_delay)
    xy = to_metres(calib, uv, height)
    common = calibration_sigma(calib, height)
    sigma_x, sigma_y, pixel_sigma = (np.full(n, np.nan) for _ in range(3))
    finite = np.all(np.isfinite(uv), axis=1)
    if finite.any():
        jac = plane_jacobian(calib, uv[finite], height)
        su, sv = sigma_uv[finite, 0], sigma_uv[finite, 1]
        sigma_x[finite], sigma_y[finite] = position_sigma(jac, su, sv, common)
        pixel_x, pixel_y = position_sigma(jac, su, sv)
        pixel_sigma[finite] = np.hypot(pixel_x, pixel_y) / np.sqrt(2)
    return {"t": t, "exposure": exposure, "u": uv[:, 0], "v": uv[:, 1], "x": xy[:, 0],
            "y": xy[:, 1], "flag": flag, "sigma_x": sigma_x, "sigma_y": sigma_y,
            "sigma_u": sigma_uv[:, 0], "sigma_v": sigma_uv[:, 1], "pixel_sigma": pixel_sigma,
            "calibration_sigma": np.full(n, common),
            **{name: columns[name] for name in PHOTOMETRY}}
