"""Whether an alignment can be trusted, and if not, why.

Every ``alignment.json`` carries ``reliable`` and ``reliability_notes``.  The checks look for what
a plausible but wrong input leaves behind even when the fit converges: the log of another run of
the same path, a heading in the wrong unit, lengths in the wrong unit, too little overlap.  Each
threshold sits far from what a right log gives and is explained where it is defined.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Speed correlation below which the motions match only roughly.  Not a sharp test: wheel
#: odometry's speed is not the true speed (slip, the skid-steer's yaw under-read), so the right
#: log's correlation ranges from 0.89 (the demo's full HOST run) to 0.999, and the log of
#: another run of the same path can reach 0.90 -- the residual and offset tests below are what
#: tell those apart.  Below 0.7 half of the speed variance is unexplained: a note, between the
#: right logs seen and the 0.5 below which the alignment refuses.
MIN_RELIABLE_CORRELATION = 0.7
#: Robust residual of the joint fit, in units of the camera's stated noise, above which the log
#: does not describe the motion the camera saw.  The right log leaves the camera's noise (ratio
#: ~1; the tracker's stated sigma is conservative, so usually below 1); the log of another run of
#: the same path leaves the difference between two runs, centimetres, ~20x.
MAX_RESIDUAL_RATIO = 5.0
#: Residual (m) below which the ratio test is not applied: a camera claiming 0.05 mm of noise is
#: not failed for a 0.3 mm residual that is still far below any physical disagreement.
RESIDUAL_FLOOR_M = 1e-3
#: Time-offset uncertainty, in frame periods, above which the offset is not pinned down.  The
#: right log gives ~0.05 frame periods (1.5 ms at 29.97 fps).
MAX_OFFSET_SIGMA_FRAMES = 1.0
#: Relative length disagreement beyond which the log's scale is suspect (SE(2) only).
MAX_SCALE_ERROR = 0.05
#: Agreement of heading and direction of motion (see vass.logs.heading_units) below which the
#: heading does not describe the robot.
MIN_HEADING_CONSISTENCY = 0.5
#: Share of rows the robust fit down-weights as outliers beyond which it has lost its majority
#: (a robust fit breaks down at a half).  Not lower: the residuals of a right log are not
#: Gaussian (what the odometry model leaves is smooth and heavy-tailed), and on the demo's
#: rendered runs 12-18 % of the rows sit beyond the Huber threshold of a 0.1 mm robust scale.
MAX_OUTLIER_SHARE = 0.5
#: Difference (rad) between the log's heading and a marker's measured one, where the odometry
#: has not drifted yet, beyond which the two do not describe the same direction: 5 degrees.  A
#: marker placed by hand on a robot's centre line is off by ~1 degree (5 mm sideways over a
#: 0.25 m baseline: 20 mrad), and the odometry's heading walk over the first second is ~1 mrad;
#: lights exchanged in marker.json, a log whose theta is offset by pi or pi/2 (another
#: convention), or a marker mounted turned are 90-180 degrees off.
MAX_HEADING_OFFSET_RAD = float(np.radians(5.0))


@dataclass(frozen=True)
class ReliabilityInputs:
    """What the checks look at (each may be NaN or None when it does not apply).

    Parameters
    ----------
    correlation
        Peak speed correlation of the offset search (None when the offset was given).
    residual_sigma_m
        Robust standard deviation of the joint fit's residuals per axis (m).
    camera_noise_m
        The camera track's stated noise per axis (median of sigma_x, sigma_y; m).
    offset_sigma_s
        One-sigma uncertainty of the time offset (s; 0 when fixed).
    frame_period_s
        The track's median time step (s).
    scale
        Log length / camera length factor (the Sim(2) check's).
    scale_fitted
        Whether the scale is part of the transform (then a scale far from 1 is not a note).
    heading_consistency
        Agreement of the log's heading with its direction of motion (NaN: not measurable).
    outlier_share
        Share of rows down-weighted as outliers.
    heading_offset_rad
        The log's heading minus a marker's measured one where the odometry has not drifted
        yet (rad, wrapped to [-pi, pi); NaN without a measured heading).
    """

    correlation: float | None
    residual_sigma_m: float
    camera_noise_m: float
    offset_sigma_s: float
    frame_period_s: float
    scale: float
    scale_fitted: bool
    heading_consistency: float
    outlier_share: float
    heading_offset_rad: float = float("nan")


def assess(inputs: ReliabilityInputs) -> tuple[bool, list[str]]:
    """``(reliable, notes)``: reliable when no check raised a note."""
    notes: list[str] = []
    r = inputs.correlation
    if r is not None and np.isfinite(r) and r < MIN_RELIABLE_CORRELATION:
        notes.append(f"weak speed correlation between log and video (r = {r:.3f}, below "
                     f"{MIN_RELIABLE_CORRELATION}): the motions match only roughly")
    noise = inputs.camera_noise_m
    resid = inputs.residual_sigma_m
    if (np.isfinite(resid) and np.isfinite(noise) and noise > 0
            and resid > max(MAX_RESIDUAL_RATIO * noise, RESIDUAL_FLOOR_M)):
        notes.append(f"the joint fit leaves {resid * 1000:.1f} mm of residual, {resid / noise:.0f} "
                     f"times the camera's noise ({noise * 1000:.2f} mm): the log does not "
                     "describe the motion the camera saw (the log of another run?)")
    period = inputs.frame_period_s
    if (np.isfinite(inputs.offset_sigma_s) and np.isfinite(period) and period > 0
            and inputs.offset_sigma_s > MAX_OFFSET_SIGMA_FRAMES * period):
        notes.append(f"the time offset is uncertain by {inputs.offset_sigma_s * 1000:.1f} ms, "
                     f"more than a frame period ({period * 1000:.1f} ms)")
    if not inputs.scale_fitted and np.isfinite(inputs.scale) \
            and abs(inputs.scale - 1.0) > MAX_SCALE_ERROR:
        notes.append(f"the log's lengths are {1 / inputs.scale:.3f} times the camera's (unit, "
                     "wheel radius?)")
    h = inputs.heading_consistency
    if np.isfinite(h) and h < MIN_HEADING_CONSISTENCY:
        notes.append(f"the log's heading does not follow its direction of motion (agreement "
                     f"{h:.2f} of 1): wrong unit, wrong column, or another robot's")
    if np.isfinite(inputs.outlier_share) and inputs.outlier_share > MAX_OUTLIER_SHARE:
        notes.append(f"{100 * inputs.outlier_share:.0f} % of the camera rows are outliers to the "
                     "fit")
    offset = inputs.heading_offset_rad
    if np.isfinite(offset) and abs(offset) > MAX_HEADING_OFFSET_RAD:
        notes.append(f"the log's heading and the marker's differ by {np.degrees(offset):.0f} deg "
                     f"({1000 * offset:.0f} mrad) where the odometry has not drifted yet "
                     "(front and back lights exchanged in marker.json, a log whose theta is "
                     "offset by pi or pi/2, or a marker mounted turned): the heading errors "
                     "are not the odometry's")
    return not notes, notes


def robust_sigma(residuals: np.ndarray) -> float:
    """Per-axis standard deviation from the median absolute deviation of (N, 2) residuals (m),
    pooled over both axes (1.4826 MAD is sigma for Gaussian noise, and ignores outliers)."""
    r = np.asarray(residuals, dtype=float)
    r = r[np.all(np.isfinite(r), axis=1)]
    if len(r) == 0:
        return float("nan")
    centred = r - np.median(r, axis=0)
    return float(1.4826 * np.median(np.abs(centred)))
