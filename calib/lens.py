"""Lens distortion models, as OpenCV defines them.

Both models map a ray direction in the camera frame (x right, y down, z forward) to *distorted
normalised coordinates* ``(xd, yd)``; the intrinsic matrix then gives pixels.  The inverse maps
distorted normalised coordinates back to undistorted pinhole coordinates ``(x/z, y/z)``.

- ``fisheye`` (``cv2.fisheye``, the Gyroflow profiles): with ``theta`` the angle of the ray from the
  optical axis, ``theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)`` and the
  distorted point lies at radius ``theta_d`` in the ray's azimuth.
- ``radtan`` (OpenCV's standard model): ``k1, k2, p1, p2[, k3[, k4, k5, k6]]`` radial (rational) and
  tangential terms applied to the pinhole coordinates.
- ``none``: a pinhole camera.

The inverses are solved by Newton's method to 1e-14 in normalised units (about 1e-11 px), so
project/unproject round trips are exact for all practical purposes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vass_base.errors import InputError

MODELS = ("fisheye", "radtan", "none")
_NEWTON_TOL = 1e-14
_NEWTON_MAX_ITER = 60


@dataclass(frozen=True)
class LensDistortion:
    """A distortion model and its coefficients (dimensionless).

    Parameters
    ----------
    model
        ``"fisheye"`` (k1..k4), ``"radtan"`` (k1, k2, p1, p2[, k3[, k4, k5, k6]]) or ``"none"``.
    coefficients
        In OpenCV's order for the model.
    """

    model: str = "none"
    coefficients: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise InputError(f"unknown lens model {self.model!r}; use one of {', '.join(MODELS)}")
        coeffs = tuple(float(c) for c in self.coefficients)
        allowed = {"fisheye": (4,), "radtan": (4, 5, 8), "none": (0,)}[self.model]
        if len(coeffs) not in allowed:
            raise InputError(f"the {self.model} lens model takes {' or '.join(map(str, allowed))} "
                             f"coefficients, got {len(coeffs)}")
        if not np.all(np.isfinite(coeffs)):
            raise InputError("lens distortion coefficients must be finite numbers")
        object.__setattr__(self, "coefficients", coeffs)

    # -- forward ---------------------------------------------------------------------------
    def distort(self, rays: np.ndarray) -> np.ndarray:
        """Distorted normalised coordinates of ray directions.

        Parameters
        ----------
        rays : (N, 3) array
            Directions in the camera frame; only rays with ``z > 0`` are in front of the camera.

        Returns
        -------
        (N, 2) array
            Distorted normalised coordinates; NaN for rays that do not point forward.
        """
        rays = np.asarray(rays, dtype=float).reshape(-1, 3)
        x, y, z = rays[:, 0], rays[:, 1], rays[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            front = z > 0
            if self.model == "fisheye":
                rxy = np.hypot(x, y)
                theta = np.arctan2(rxy, z)
                theta_d = theta * _fisheye_poly(theta * theta, self.coefficients)
                scale = np.where(rxy > 0, theta_d / np.where(rxy > 0, rxy, 1.0), 1.0 / z)
                out = np.stack([x * scale, y * scale], axis=1)
            else:
                out = _radtan_forward(np.stack([x / z, y / z], axis=1), self.coefficients)
        out[~front] = np.nan
        return out

    # -- inverse ---------------------------------------------------------------------------
    def undistort(self, distorted: np.ndarray) -> np.ndarray:
        """Undistorted pinhole coordinates ``(x/z, y/z)`` of distorted normalised coordinates.

        Parameters
        ----------
        distorted : (N, 2) array
            Distorted normalised coordinates.

        Returns
        -------
        (N, 2) array
            Pinhole coordinates of the ray; the ray direction is ``(x, y, 1)``.
        """
        distorted = np.asarray(distorted, dtype=float).reshape(-1, 2)
        if self.model == "none":
            return distorted.copy()
        if self.model == "fisheye":
            return _fisheye_inverse(distorted, self.coefficients)
        return _radtan_inverse(distorted, self.coefficients)

    def to_dict(self) -> dict:
        return {"model": self.model, "coefficients": list(self.coefficients)}


def _fisheye_poly(theta2: np.ndarray, k: tuple[float, ...]) -> np.ndarray:
    k1, k2, k3, k4 = k
    return 1.0 + theta2 * (k1 + theta2 * (k2 + theta2 * (k3 + theta2 * k4)))


def _fisheye_inverse(distorted: np.ndarray, k: tuple[float, ...]) -> np.ndarray:
    k1, k2, k3, k4 = k
    theta_d = np.hypot(distorted[:, 0], distorted[:, 1])
    theta = theta_d.copy()
    for _ in range(_NEWTON_MAX_ITER):
        t2 = theta * theta
        f = theta * _fisheye_poly(t2, k) - theta_d
        df = 1.0 + t2 * (3 * k1 + t2 * (5 * k2 + t2 * (7 * k3 + t2 * 9 * k4)))
        step = f / df
        theta = theta - step
        if np.all(np.abs(step) < _NEWTON_TOL):
            break
    with np.errstate(divide="ignore", invalid="ignore"):
        valid = (theta >= 0) & (theta < np.pi / 2)
        scale = np.where(theta_d > 0, np.tan(theta) / np.where(theta_d > 0, theta_d, 1.0), 1.0)
    out = distorted * scale[:, None]
    out[~valid] = np.nan
    return out


def _radtan_terms(k: tuple[float, ...]) -> tuple[float, ...]:
    k1, k2, p1, p2 = k[:4]
    k3 = k[4] if len(k) > 4 else 0.0
    k4, k5, k6 = k[5:8] if len(k) > 5 else (0.0, 0.0, 0.0)
    return k1, k2, p1, p2, k3, k4, k5, k6


def _radtan_forward(xy: np.ndarray, k: tuple[float, ...]) -> np.ndarray:
    if not k:
        return xy.copy()
    k1, k2, p1, p2, k3, k4, k5, k6 = _radtan_terms(k)
    x, y = xy[:, 0], xy[:, 1]
    r2 = x * x + y * y
    radial = (1 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1 + r2 * (k4 + r2 * (k5 + r2 * k6)))
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.stack([xd, yd], axis=1)


def _radtan_inverse(distorted: np.ndarray, k: tuple[float, ...]) -> np.ndarray:
    # Newton's method with a central-difference Jacobian (2x2 per point, solved in closed form).
    xy = distorted.copy()
    h = 1e-7
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    for _ in range(_NEWTON_MAX_ITER):
        res = _radtan_forward(xy, k) - distorted
        if np.all(np.abs(res) < _NEWTON_TOL):
            break
        jx = (_radtan_forward(xy + ex, k) - _radtan_forward(xy - ex, k)) / (2 * h)
        jy = (_radtan_forward(xy + ey, k) - _radtan_forward(xy - ey, k)) / (2 * h)
        a, b, c, d = jx[:, 0], jy[:, 0], jx[:, 1], jy[:, 1]
        det = a * d - b * c
        xy = xy - np.stack([(d * res[:, 0] - b * res[:, 1]) / det,
                            (-c * res[:, 0] + a * res[:, 1]) / det], axis=1)
    return xy
