"""Rows whose exposure was cut short: the LED hidden for part of it (an occlusion's edges).

A row's time is mid-exposure (docs/design.md), and the centroid of a motion-blurred spot is the
position at that time only if the LED shone for the whole exposure.  Where an occlusion starts
or ends inside a frame's exposure, the spot is the visible part of the streak, and its centre
is off along the motion by up to half the blur (several pixels at 0.25 m/s with a 360-degree
shutter: 4.5 px).  Such a spot holds less light than its neighbours, so after tracking:

- a detection next to a missing row (the edge of a gap) is ``ambiguous`` if it holds less than
  ``edge_ratio`` (0.95) of the median light of the ``window`` detections on its other side;
- any detection holding less than ``drop_ratio`` (0.7) of the median light of its ``window``
  neighbours on both sides is ``ambiguous`` (an occlusion shorter than a frame).

The thresholds come from the LED's own steadiness, measured on the renderer's HOST footage
(``docs/tracking.md``): frame to frame its light changes by 1.0 % RMS (distance, lens and
emitter cosines), and over 2328 frames the smallest ratio to the next five frames' median was
0.949.  Because the core is clipped, the light falls more slowly than the exposure: a frame
exposed for 76 % of its time held 84 % of the light.  A cut too short to show (under ~7 % of
the exposure) moves the centre by under ~0.3 px and stays ``ok``; see ``docs/tracking.md``.
"""

from __future__ import annotations

import numpy as np

from vass.tracking.flags import AMBIGUOUS, MISSING, OK


def flag_partial_exposures(flags: np.ndarray, flux: np.ndarray, edge_ratio: float = 0.95,
                           drop_ratio: float = 0.7, window: int = 5) -> np.ndarray:
    """Flags with rows of cut-short exposure turned ``ambiguous`` (see module docs).

    Parameters
    ----------
    flags
        (N,) flags per frame.
    flux
        (N,) light of each row's spot (any unit), NaN where none.
    edge_ratio, drop_ratio
        Least ratio of a row's light to its neighbours' median, at a gap's edge and anywhere.
    window
        Neighbouring ``ok`` rows on each side that make the reference.

    Returns
    -------
    (N,) array
        A copy of ``flags``.
    """
    flags = np.asarray(flags, dtype=object).copy()
    flux = np.asarray(flux, dtype=float)
    ok = np.flatnonzero(flags == OK)
    position = {int(row): k for k, row in enumerate(ok)}
    n = len(flags)
    doubtful = []
    for row in ok:
        k = position[int(row)]
        before = ok[max(0, k - window):k]
        after = ok[k + 1:k + 1 + window]
        # Neighbours count only if they are next to this row, not across a gap.
        before = before[before >= row - window]
        after = after[after <= row + window]
        gap_before = row > 0 and flags[row - 1] == MISSING
        gap_after = row + 1 < n and flags[row + 1] == MISSING
        if gap_before != gap_after:  # the edge of a gap: compare with the side that shines
            side = after if gap_before else before
            if len(side) >= 2 and flux[row] < edge_ratio * np.median(flux[side]):
                doubtful.append(row)
                continue
        both = np.concatenate([before, after])
        if len(both) >= 2 and flux[row] < drop_ratio * np.median(flux[both]):
            doubtful.append(row)
    flags[doubtful] = AMBIGUOUS
    return flags


def flag_partial_exposures_by_setting(flags: np.ndarray, flux: np.ndarray,
                                      exposures: np.ndarray, tolerance: float = 0.01
                                      ) -> np.ndarray:
    """:func:`flag_partial_exposures` within each run of frames of one exposure setting.

    When the camera changes its exposure (auto exposure in a dark room), the LED's light
    changes with it, by less than the exposure's ratio because the core is clipped (4x the
    exposure gave 1.9x the light on the renderer's footage), so neither the raw light nor the
    light per second compares across the change.  Each row is compared with neighbours exposed
    alike (relative difference under ``tolerance``) only.
    """
    flags = np.asarray(flags, dtype=object).copy()
    exposures = np.asarray(exposures, dtype=float)
    if len(flags) == 0:
        return flags
    change = np.abs(np.diff(exposures)) > tolerance * np.maximum(exposures[:-1], 1e-12)
    bounds = np.concatenate([[0], np.flatnonzero(change) + 1, [len(flags)]])
    for start, end in zip(bounds[:-1], bounds[1:], strict=True):
        flags[start:end] = flag_partial_exposures(flags[start:end], flux[start:end])
    return flags
