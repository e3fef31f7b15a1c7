"""Whether a marker file's lights are where the video says: their spacing and their heights.

Every frame in which two lights of a robot are seen measures their distance.  Each light is
placed on the plane of the height the marker file gives it; a light that really rides at another
height lands on a ray's wrong point, and the central projection between two parallel planes is a
uniform scaling about the camera's nadir ``n`` (the point under the camera centre ``C``):
``p' = n + s (p - n)`` with ``s = (C_z - h_declared) / (C_z - h_true)``, whatever the tilt.  For
two lights ``i, j`` of true spacing ``L`` along the unit vector ``u``, with ``g = (m - n) . u`` the
offset of their midpoint ``m`` from the nadir along the pair, the measured spacing is

    d = (s_i + s_j) / 2 * L + (s_i - s_j) * g          (to first order)

so a least-squares line ``d - L_declared = a + b g`` over the frames separates what can be told
apart from what cannot:

- ``a`` (the spacing at the nadir minus the file's): a spacing typed wrong **or** both lights at
  another height than the file's (``s_i = s_j = s``: ``a = (s - 1) L``) -- the two look the same
  from above and cannot be told apart; the message gives both readings.
- ``b = s_i - s_j``: the lights' heights wrong *relative to each other* (one light 31 mm higher
  than the file says: ``b = 0.031 / 2.7 = 1.1 %``), a pattern that grows with the robot's
  distance from the nadir along its own axis.  It needs the robot to drive across the view
  (``g`` spread); when it does not, ``b``'s sigma says so.

"Beyond the noise" comes from the measurement itself: the sigma of ``a`` and ``b`` is the line
fit's, from the residuals' own scatter, inflated for their correlation from frame to frame
(lag-1 autocorrelation ``rho``: ``(1 + rho) / (1 - rho)`` fewer independent frames), plus two
systematic floors that do not average out over frames: a centroid bias of up to the tracker's
per-centre noise floor on each light (``sqrt(2) floor_px / px_per_m``; measured on rendered
footage: 0.1 mm at quarter size, below the 0.29 mm this gives), and the calibration's scale
uncertainty (its stated position error over the size of the view, times the spacing).  A
difference beyond :data:`SIGNIFICANCE` of those sigmas is a mismatch.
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
    at_nadir_m, at_nadir_sigma_m
        ``a`` of the module's docstring (the spacing at the nadir minus the file's) and its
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
    at_nadir_m: float
    at_nadir_sigma_m: float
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
                "difference_m": number(self.measured_m - self.declared_m),
                "at_nadir_difference_m": number(self.at_nadir_m),
                "at_nadir_difference_sigma_m": number(self.at_nadir_sigma_m),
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
    a, b, a_sigma, b_sigma = _line_with_sigma(g, r)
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
    return PairCheck(indices, frames, declared_m, float(np.mean(d)), float(a), a_sigma,
                     float(b), b_sigma, float(height_if_right), float(relative),
                     float(position_error), agrees)


def _line_with_sigma(g: np.ndarray, r: np.ndarray) -> tuple[float, float, float, float]:
    """``r = a + b g`` by least squares, with the sigmas of ``a`` and ``b`` from the residuals'
    scatter, inflated by their lag-1 autocorrelation (frames in a row share motion blur,
    compression and the calibration's local error).  ``b`` is NaN-sigma when ``g`` does not
    vary (a robot standing still)."""
    n = len(g)
    g_mean = float(np.mean(g))
    sxx = float(np.sum((g - g_mean) ** 2))
    if sxx <= 1e-12 * n:
        residual = r - np.mean(r)
        b, b_sigma = 0.0, float("nan")
        a = float(np.mean(r))
    else:
        b = float(np.sum((g - g_mean) * (r - np.mean(r))) / sxx)
        a = float(np.mean(r) - b * g_mean)
        residual = r - a - b * g
        b_sigma = 0.0
    s2 = float(np.sum(residual ** 2) / max(n - 2, 1))
    rho = 0.0
    if n > 3 and np.var(residual) > 0:
        rho = float(np.corrcoef(residual[:-1], residual[1:])[0, 1])
        rho = min(max(rho, 0.0), 0.95)
    inflation = (1.0 + rho) / (1.0 - rho)
    if np.isfinite(b_sigma):
        b_sigma = float(np.sqrt(s2 * inflation / sxx))
        a_var = s2 * inflation * (1.0 / n + g_mean ** 2 / sxx)
    else:
        a_var = s2 * inflation / n
    return a, b, float(np.sqrt(a_var)), b_sigma


def describe_mismatch(robot: str, check: PairCheck) -> str:
    """One line on a mismatch: what was measured, what the file says, the readings."""
    parts = [f"robot {robot!r}: its lights {check.lights[0]} and {check.lights[1]} measure "
             f"{check.measured_m:.4f} m apart over {check.frames} frames (at the camera's nadir "
             f"{1000 * check.at_nadir_m:+.1f} mm from the file, sigma "
             f"{1000 * check.at_nadir_sigma_m:.2f} mm), marker.json says {check.declared_m:.4f} m"]
    if abs(check.at_nadir_m) > SIGNIFICANCE * check.at_nadir_sigma_m:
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
