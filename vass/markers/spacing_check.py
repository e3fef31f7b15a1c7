"""Whether a marker file's lights are where the video says: their spacing and their heights.

Every frame in which two lights of a robot are seen measures their distance.  Each light is
placed on the plane of the height the marker file gives it; a light that really rides at another
height lands on a ray's wrong point, and the central projection between two parallel planes is a
uniform scaling about the camera's nadir ``n`` (the point under the camera centre ``C``):
``p' = n + s (p - n)`` with ``s = (C_z - h_declared) / (C_z - h_true)``, whatever the tilt.  For
two lights ``i, j`` of true spacing ``L`` along the unit vector ``u``, with ``g = (m - n) . u`` the
offset of their midpoint ``m`` from the nadir along the pair, the measured spacing is

    d = (s_i + s_j) / 2 * L + (s_i - s_j) * g          (to first order)

so the mean ``a`` of ``d - L_declared`` over the frames and the slope ``b`` of a least-squares
line of it against ``g`` separate what can be told apart from what cannot:

- ``a`` (the measured spacing minus the file's): a spacing typed wrong **or** both lights at
  another height than the file's (``s_i = s_j = s``: ``a = (s - 1) L``) -- the two look the same
  from above and cannot be told apart; the message gives both readings.  (One light's height
  wrong shows here too, by half.)
- ``b = s_i - s_j``: the lights' heights wrong *relative to each other* (one light 31 mm higher
  than the file says: ``b = 0.031 / 2.7 = 1.1 %``), a pattern that grows with the robot's
  distance from the nadir along its own axis.  It needs the robot to drive across the view
  (``g`` spread); when it does not, ``b``'s sigma says so.

"Beyond the noise" comes from the measurement itself: the sigmas of ``a`` (a mean) and ``b`` (a
line's slope) come from the frames' own scatter about them, inflated for their correlation from
frame to frame (lag-1 autocorrelation ``rho``: ``(1 + rho) / (1 - rho)`` fewer independent
frames), plus two systematic floors that do not average out over frames: a centroid bias of up
to the tracker's per-centre noise floor on each light (``sqrt(2) floor_px / px_per_m``; measured
on rendered footage: 0.1 mm at quarter size, below the 0.29 mm this gives), and the
calibration's scale uncertainty (its stated position error over the size of the view, times the
spacing). A difference beyond :data:`SIGNIFICANCE` of those sigmas is a mismatch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Sigmas beyond which the measured spacing (or its parallax slope) disagrees with the file.
#: Hundreds of frames enter each figure, so the statistic is close to Gaussian; 5 sigma keeps
#: a false alarm rarer than one in a million robots while a 2 cm spacing error (~70 sigma at
#: quarter size) or a 31 mm height error (~10 sigma at quarter size) is far beyond it.
SIGNIFICANCE = 5.0
#: Fewest frames with both lights measured for a verdict (a line over fewer says little).
MIN_FRAMES = 30


@dataclass(frozen=True)
class PairCheck:
    """One pair of a robot's lights: measured against declared.

    Attributes
    ----------
    lights
        The two lights' indices in the robot's marker entry.
    frames
        Frames in which both were measured (flag ok).
    declared_m
        Their distance in the marker file (m).
    measured_m
        Their mean measured distance (m).
    difference_m, difference_sigma_m
        ``a`` of the module's docstring (the mean measured spacing minus the file's) and its
        sigma (m).
    slope, slope_sigma
        ``b`` (dimensionless: m of spacing per m of offset from the nadir) and its sigma; NaN
        sigma when the robot never moved across the view.
    height_if_spacing_right_m
        The common height both lights would need for the spacing in the file to be right (m).
    relative_height_error_m
        Light ``i``'s height error minus light ``j``'s that the slope implies (m).
    position_error_max_m
        How far the robot's positions would be off at the furthest frame from the nadir if the
        spacing is right and the height is not (m).
    agrees
        No mismatch beyond :data:`SIGNIFICANCE` sigmas (None: too few frames to tell).
    """

    lights: tuple[int, int]
    frames: int
    declared_m: float
    measured_m: float
    difference_m: float
    difference_sigma_m: float
    slope: float
    slope_sigma: float
    height_if_spacing_right_m: float
    relative_height_error_m: float
    position_error_max_m: float
    agrees: bool | None

    def to_json(self) -> dict:
        """The check as plain JSON types (null for NaN)."""
        def number(value: float) -> float | None:
            return float(value) if np.isfinite(value) else None
        return {"lights": list(self.lights), "frames": self.frames,
                "declared_m": number(self.declared_m), "measured_m": number(self.measured_m),
                "difference_m": number(self.difference_m),
                "difference_sigma_m": number(self.difference_sigma_m),
                "parallax_slope": number(self.slope),
                "parallax_slope_sigma": number(self.slope_sigma),
                "height_if_spacing_right_m": number(self.height_if_spacing_right_m),
                "relative_height_error_m": number(self.relative_height_error_m),
                "position_error_max_m": number(self.position_error_max_m),
                "agrees": self.agrees}


def check_pair(xy_i: np.ndarray, xy_j: np.ndarray, declared_m: float, heights: tuple[float, float],
               camera_xyz: np.ndarray, *, centroid_bias_m: float, scale_sigma: float,
               indices: tuple[int, int] = (0, 1)) -> PairCheck:
    """Measured against declared spacing of two lights (see the module's docstring).

    Parameters
    ----------
    xy_i, xy_j
        (T, 2) the two lights' floor positions on their declared planes in the frames where
        both were measured, brought to one instant (m).
    declared_m
        Their distance in the marker file (m).
    heights
        Their declared heights (m).
    camera_xyz
        (3,) the camera centre in the floor frame (m).
    centroid_bias_m
        Systematic error a light's centre may carry on its plane (m, per light).
    scale_sigma
        The calibration's relative scale uncertainty (dimensionless).
    indices
        The lights' indices in the robot's marker entry.
    """
    xy_i = np.asarray(xy_i, dtype=float)
    xy_j = np.asarray(xy_j, dtype=float)
    keep = np.all(np.isfinite(xy_i), axis=1) & np.all(np.isfinite(xy_j), axis=1)
    xy_i, xy_j = xy_i[keep], xy_j[keep]
    frames = len(xy_i)
    nan = float("nan")
    if frames < MIN_FRAMES:
        measured = float(np.mean(np.hypot(*(xy_i - xy_j).T))) if frames else nan
        return PairCheck(indices, frames, declared_m, measured, nan, nan, nan, nan, nan, nan,
                         nan, None)
    vector = xy_i - xy_j
    d = np.hypot(vector[:, 0], vector[:, 1])
    u = vector / d[:, None]
    nadir = np.asarray(camera_xyz[:2], dtype=float)
    g = np.sum(((xy_i + xy_j) / 2.0 - nadir) * u, axis=1)
    r = d - declared_m
    a, a_sigma = _mean_with_sigma(r)
    b, b_sigma = _slope_with_sigma(g, r)
    # floors that do not average out: a bias of each centre, the calibration's scale
    bias = np.sqrt(2.0) * centroid_bias_m
    a_sigma = float(np.sqrt(a_sigma ** 2 + bias ** 2 + (scale_sigma * declared_m) ** 2))
    spread = float(np.std(g))
    if spread > 0 and np.isfinite(b_sigma):
        view = max(float(np.max(np.abs(g))), spread)
        b_sigma = float(np.sqrt(b_sigma ** 2 + (bias / spread) ** 2
                                + (scale_sigma * declared_m / view) ** 2))
    else:
        b_sigma = nan
    camera_z = float(camera_xyz[2])
    mean_height = float(np.mean(heights))
    scale = 1.0 + a / declared_m
    height_if_right = camera_z - (camera_z - mean_height) / scale
    relative = b * (camera_z - mean_height)
    furthest = float(np.max(np.hypot(*((xy_i + xy_j) / 2.0 - nadir).T)))
    position_error = abs(scale - 1.0) / scale * furthest
    agrees = bool(abs(a) <= SIGNIFICANCE * a_sigma
                  and (not np.isfinite(b_sigma) or abs(b) <= SIGNIFICANCE * b_sigma))
    return PairCheck(indices, frames, declared_m, float(np.mean(d)), a, a_sigma,
                     float(b), b_sigma, float(height_if_right), float(relative),
                     float(position_error), agrees)


def _inflation(residual: np.ndarray) -> float:
    """``(1 + rho) / (1 - rho)``, rho the lag-1 autocorrelation of ``residual`` (clipped to
    0..0.95): frames in a row share motion blur, compression and the calibration's local
    error, and count as fewer independent ones."""
    if len(residual) <= 3 or np.var(residual) <= 0:
        return 1.0
    rho = float(np.corrcoef(residual[:-1], residual[1:])[0, 1])
    rho = min(max(rho, 0.0), 0.95)
    return (1.0 + rho) / (1.0 - rho)


def _mean_with_sigma(r: np.ndarray) -> tuple[float, float]:
    """The mean of ``r`` and its sigma from the scatter, inflated for correlation."""
    mean = float(np.mean(r))
    residual = r - mean
    var = float(np.sum(residual ** 2) / max(len(r) - 1, 1))
    return mean, float(np.sqrt(var * _inflation(residual) / len(r)))


def _slope_with_sigma(g: np.ndarray, r: np.ndarray) -> tuple[float, float]:
    """The least-squares slope of ``r`` against ``g`` and its sigma (inflated for correlation);
    sigma NaN when ``g`` hardly varies (a robot standing still)."""
    n = len(g)
    centred = g - np.mean(g)
    sxx = float(np.sum(centred ** 2))
    if sxx <= 1e-12 * n:
        return 0.0, float("nan")
    b = float(np.sum(centred * (r - np.mean(r))) / sxx)
    residual = r - np.mean(r) - b * centred
    s2 = float(np.sum(residual ** 2) / max(n - 2, 1))
    return b, float(np.sqrt(s2 * _inflation(residual) / sxx))


def describe_mismatch(robot: str, check: PairCheck) -> str:
    """One line on a mismatch: what was measured, what the file says, the readings."""
    parts = [f"robot {robot!r}: its lights {check.lights[0]} and {check.lights[1]} measure "
             f"{check.measured_m:.4f} m apart over {check.frames} frames "
             f"({1000 * check.difference_m:+.1f} mm, sigma {1000 * check.difference_sigma_m:.2f} "
             f"mm), marker.json says {check.declared_m:.4f} m"]
    if abs(check.difference_m) > SIGNIFICANCE * check.difference_sigma_m:
        parts.append(f"either the spacing in marker.json is wrong, or the lights ride at "
                     f"{check.height_if_spacing_right_m:.3f} m, not the file's height (then "
                     f"positions are off by up to {1000 * check.position_error_max_m:.0f} mm)")
    if np.isfinite(check.slope_sigma) and abs(check.slope) > SIGNIFICANCE * check.slope_sigma:
        side = "higher" if check.relative_height_error_m > 0 else "lower"
        parts.append(f"the spacing changes across the view as if light {check.lights[0]} sat "
                     f"{1000 * abs(check.relative_height_error_m):.0f} mm {side}, relative to "
                     f"light {check.lights[1]}, than the file's heights say")
    return "; ".join(parts) + ": correct marker.json and track again (its rows are flagged "\
        "ambiguous)"
