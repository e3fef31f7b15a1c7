"""Fit a camera to the floor grid: robust least squares over all intersections, with statistics.

Model
-----
Each intersection (i, j) lies on the floor at ``((i, j) - origin) * spacing``; the camera
projects it to a distorted pixel.  The parameters are the pose (rotation vector, translation)
and the intrinsics listed in :attr:`FitConfig.refine` (by default all of them: fx, fy, cx, cy
and every distortion coefficient); the others stay at the starting camera's values.  The
residuals are

- reprojection errors in pixels, divided by their common scatter (estimated from the data),
  under a robust loss in a first pass; intersections beyond :data:`OUTLIER_SIGMAS` scatters
  are then rejected and the fit repeated with plain least squares (so the covariance is the
  textbook one);
- Gaussian priors that say how far a unit may be from its profile: fx, fy within
  :attr:`FitConfig.focal_prior` (relative), cx, cy within :attr:`FitConfig.centre_prior` (px),
  and each distortion coefficient within what moves the image corners by
  :attr:`FitConfig.distortion_prior_px`;
- optionally the measured camera height (``--camera-height``), with its uncertainty.

What the grid constrains, and what it cannot
--------------------------------------------
One view of a plane: the straight lines over the whole image fix the distortion's shape
(plumb-line constraint) and the square cells fix the aspect ratio.  The principal point and
the camera's horizontal position trade off exactly for a pinhole looking straight down (both
shift the image); the lens's departure from a pinhole and the tilt separate them.  The focal
length and the camera height trade off exactly for a pinhole looking straight down (f and h
scaled together give the same image); only that same departure from a pinhole, a few pixels
at the corners of a GoPro Linear image, and the tilt break the tie, so the focal length is
only as well known as the *shape* of the lens's distortion.  The published HERO5 Linear
profiles of the same lens disagree on that shape by up to 8 px over the 16:9 field (2.7 px
after a 0.36 % focal-length change), with coefficients tens of such pixels apart, so the
distortion is refined, not trusted: each coefficient under a wide prior (10 px at the image
corner) that only tames the combinations no intersection sees.  A unit on the other
profile's curve, 3 m up, came out 16 % too high with k2-k4 held and 6 % too low under a 2 px
prior; under the wide prior the height is right to 0.1 %, the fit reports the focal length
and height as uncertain as they are, and ``--camera-height`` (1 cm) fixes them
(``benchmarks/bench_calibrate.py``).

The coupling is measured, not assumed: the covariance of the fit gives the standard deviation
of the height and of positions on the plane at :attr:`FitConfig.check_height` (0.3 m, the
LED's), and a warning says when that exceeds the project's 1 mm target.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np
from scipy.optimize import least_squares

from calib.camera import Camera, Intrinsics
from calib.lens import LensDistortion
from calib.marker import LED_HEIGHT_M
from calib.pose import Pose
from vass_base.errors import InputError

DISTORTION_NAMES = {"fisheye": ("k1", "k2", "k3", "k4"),
                    "radtan": ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
                    "none": ()}
# Reject intersections whose reprojection error exceeds this many scatters (per coordinate):
# for Gaussian errors a 2-D residual is beyond 4 sigma with probability exp(-8) = 3e-4, so
# among ~400 good intersections this rejects none by chance.
OUTLIER_SIGMAS = 4.0
# ... but never for less than this (px): below it a "residual" is the fit's own model error.
MIN_OUTLIER_PX = 0.15
# Robust loss scale (px) of the first pass: good intersections are within a few tenths of a
# pixel even through a wrong starting lens, wrong ones (a cable edge) by a pixel or more.
ROBUST_SCALE_PX = 0.5

WARN_FEW_POINTS = 50
WARN_RMS_PX = 0.5
WARN_COVERAGE = 0.5
TARGET_ERROR_MM = 1.0
HEIGHT_RANGE_M = (0.3, 30.0)


@dataclass(frozen=True)
class FitConfig:
    """Options of :func:`fit_camera`.

    Parameters
    ----------
    refine
        Intrinsic parameters to refine (names: fx, fy, cx, cy and the distortion model's
        coefficients, e.g. k1..k4 for fisheye); None for all of them.
    camera_height
        Measured height of the camera's optical centre above the floor (m), or None.
    camera_height_sigma
        Standard uncertainty of that measurement (m); 1 cm for a tape measure.
    focal_prior
        Relative standard deviation of fx and fy about the starting camera's: how far a unit
        may be from its profile (1.5 %, half again the 1 % the project's test units differ by).
    centre_prior
        Standard deviation of cx and cy about the starting camera's (px).
    distortion_prior_px
        Standard deviation of each distortion coefficient, expressed as how far it moves the
        image's corner (px); 10 px, wider than the published HERO5 Linear profiles' disagreement
        (<= 8 px), so that the grid, not the profile, fixes the distortion's shape.
    check_height
        Height (m) of the plane on which the predicted position error is reported (the LED's).
    error_bound_mm
        Predicted RMS error on that plane (mm) above which the fit warns (default: the project's
        1 mm target); below it no warning is given, however nadir the view.
    """

    refine: tuple[str, ...] | None = None
    camera_height: float | None = None
    camera_height_sigma: float = 0.01
    focal_prior: float = 0.015
    centre_prior: float = 15.0
    distortion_prior_px: float = 10.0
    check_height: float = LED_HEIGHT_M
    error_bound_mm: float = TARGET_ERROR_MM

    def __post_init__(self) -> None:
        if self.refine is not None:
            object.__setattr__(self, "refine", tuple(self.refine))
        if self.camera_height is not None and not (np.isfinite(self.camera_height)
                                                   and self.camera_height > 0):
            raise InputError(f"the camera height must be a positive distance above the floor "
                             f"(m), got {self.camera_height}")
        for name in ("camera_height_sigma", "focal_prior", "centre_prior",
                     "distortion_prior_px", "error_bound_mm"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"{name} must be positive, got {value}")
        if not (np.isfinite(self.check_height) and 0.0 <= self.check_height < 10.0):
            raise InputError(f"check_height must be a height >= 0 m above the floor (and below "
                             f"the camera), got {self.check_height}")


@dataclass(frozen=True)
class CameraFit:
    """A fitted camera and how well the grid determined it.

    Attributes
    ----------
    camera
        The fitted camera (floor frame as the lattice gave it).
    floor_points : (N, 3) array
        Floor positions of the intersections (m).
    uv : (N, 2) array
        Measured pixels of the intersections.
    residuals : (N, 2) array
        Projection minus measurement (px), for all intersections.
    inliers : (N,) bool array
        Intersections used in the final fit.
    refined : tuple of str
        Intrinsic parameters that were refined.
    scatter_px : float
        Estimated standard deviation of one coordinate of a measured intersection (px).
    covariance : (P, P) array
        Covariance of the parameter vector (see :attr:`parameter_names`).
    parameter_names : tuple of str
        rx, ry, rz (rotation vector, rad), tx, ty, tz (m), then the refined intrinsics.
    spacing : float
        The grid's spacing the floor points are in (m; 0 when not given).
    stats : dict
        JSON-ready statistics (what ``calib.json``'s ``fit`` holds).
    warnings : list of str
        What is weak about this fit.
    """

    camera: Camera
    floor_points: np.ndarray
    uv: np.ndarray
    residuals: np.ndarray
    inliers: np.ndarray
    refined: tuple[str, ...]
    scatter_px: float
    covariance: np.ndarray
    parameter_names: tuple[str, ...]
    spacing: float = 0.0
    stats: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


# -- parameter vector <-> camera -------------------------------------------------------------

def default_refined(intrinsics: Intrinsics) -> tuple[str, ...]:
    """fx, fy, cx, cy and all the distortion model's coefficients (each under its prior)."""
    return ("fx", "fy", "cx", "cy") + DISTORTION_NAMES[intrinsics.distortion.model]


def _check_refine(intrinsics: Intrinsics, refine: tuple[str, ...]) -> tuple[str, ...]:
    allowed = ("fx", "fy", "cx", "cy") + DISTORTION_NAMES[intrinsics.distortion.model]
    unknown = [name for name in refine if name not in allowed]
    if unknown:
        raise InputError(f"cannot refine {', '.join(unknown)} of a "
                         f"{intrinsics.distortion.model} camera; choose from {', '.join(allowed)}")
    return tuple(name for name in allowed if name in refine)


def _intrinsic_values(intrinsics: Intrinsics) -> dict[str, float]:
    values = {"fx": intrinsics.fx, "fy": intrinsics.fy, "cx": intrinsics.cx, "cy": intrinsics.cy}
    names = DISTORTION_NAMES[intrinsics.distortion.model]
    values.update(dict(zip(names, intrinsics.distortion.coefficients, strict=False)))
    return values


class _Model:
    """Maps the parameter vector to a camera (pose + refined intrinsics over a base)."""

    def __init__(self, base: Intrinsics, refined: tuple[str, ...]) -> None:
        self.base = base
        self.refined = refined
        self.names = ("rx", "ry", "rz", "tx", "ty", "tz") + refined
        self._dist_names = DISTORTION_NAMES[base.distortion.model]
        self._base_values = _intrinsic_values(base)

    def vector(self, camera: Camera) -> np.ndarray:
        rvec, _ = cv2.Rodrigues(camera.pose.rotation)
        values = _intrinsic_values(camera.intrinsics)
        return np.concatenate([rvec.ravel(), camera.pose.translation,
                               [values[name] for name in self.refined]])

    def project(self, p: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, float]:
        """Pixels of floor ``points`` and the camera height for parameters ``p`` (the hot path
        of the fit: no validating dataclasses, the camera model's own lens formulas)."""
        rotation, _ = cv2.Rodrigues(np.asarray(p[:3], dtype=float))
        values = dict(self._base_values)
        values.update(zip(self.refined, p[6:], strict=True))
        rays = points @ rotation.T + p[3:6]
        lens = LensDistortion(self.base.distortion.model,
                              tuple(values[name] for name in self._dist_names))
        xd = lens.distort(rays)
        uv = np.empty_like(xd)
        uv[:, 0] = values["fx"] * xd[:, 0] + self.base.skew * xd[:, 1] + values["cx"]
        uv[:, 1] = values["fy"] * xd[:, 1] + values["cy"]
        height = float(-(rotation[:, 2] @ p[3:6]))
        return uv, height

    def camera(self, p: np.ndarray) -> Camera:
        rotation, _ = cv2.Rodrigues(np.asarray(p[:3], dtype=float))
        values = _intrinsic_values(self.base)
        values.update(dict(zip(self.refined, p[6:], strict=True)))
        coefficients = tuple(values[name] for name in self._dist_names)
        intrinsics = replace(self.base, fx=values["fx"], fy=values["fy"], cx=values["cx"],
                             cy=values["cy"],
                             distortion=LensDistortion(self.base.distortion.model, coefficients))
        return Camera(intrinsics, Pose(rotation, p[3:6]))


# -- starting pose --------------------------------------------------------------------------

def initial_pose(intrinsics: Intrinsics, floor_points: np.ndarray, uv: np.ndarray) -> Pose:
    """Pose from the planar points by OpenCV's IPPE on undistorted normalised coordinates."""
    rays = intrinsics.pixels_to_rays(uv)
    ok, rvec, tvec = cv2.solvePnP(floor_points.astype(np.float64),
                                  rays[:, :2].astype(np.float64).reshape(-1, 1, 2),
                                  np.eye(3), None, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        raise InputError("could not find a camera pose from the grid intersections")
    rotation, _ = cv2.Rodrigues(rvec)
    return Pose(rotation, tvec.ravel())


# -- the fit --------------------------------------------------------------------------------

def _soft_l1_points(n_points: int, scale: float):
    """Loss for least_squares: soft-L1 of scale ``scale`` on the first ``n_points`` residuals,
    plain squares on the rest (the priors)."""
    c2 = scale * scale

    def loss(z: np.ndarray) -> np.ndarray:
        out = np.empty((3, len(z)))
        out[0], out[1], out[2] = z, 1.0, 0.0
        zp = z[:n_points] / c2
        root = np.sqrt(1.0 + zp)
        out[0, :n_points] = 2.0 * c2 * (root - 1.0)
        out[1, :n_points] = 1.0 / root
        out[2, :n_points] = -0.5 / (c2 * root ** 3)
        return out

    return loss


def _residual_function(model: _Model, floor_points: np.ndarray, uv: np.ndarray,
                       scatter: float, priors: list[tuple[int, float, float]],
                       height: tuple[float, float] | None):
    def residuals(p: np.ndarray) -> np.ndarray:
        proj, camera_height = model.project(p, floor_points)
        r = ((proj - uv) / scatter).ravel()
        extra = [(p[k] - mean) / sigma for k, mean, sigma in priors]
        if height is not None:
            extra.append((camera_height - height[0]) / height[1])
        out = np.concatenate([r, extra])
        return np.where(np.isfinite(out), out, 1e6)

    return residuals


def _corner_sensitivity(intrinsics: Intrinsics, name: str) -> float:
    """How far (px) a unit change of distortion coefficient ``name`` moves the image corners
    (the largest over the four corners)."""
    corners = np.array([[0.0, 0.0], [intrinsics.width - 1, 0.0], [0.0, intrinsics.height - 1],
                        [intrinsics.width - 1, intrinsics.height - 1]])
    rays = intrinsics.pixels_to_rays(corners)
    names = DISTORTION_NAMES[intrinsics.distortion.model]
    k = names.index(name)
    h = 1e-6
    coeffs = list(intrinsics.distortion.coefficients)
    coeffs[k] += h
    moved = replace(intrinsics, distortion=LensDistortion(intrinsics.distortion.model,
                                                          tuple(coeffs)))
    shift = np.linalg.norm(moved.rays_to_pixels(rays) - corners, axis=1) / h
    return float(np.max(shift[np.isfinite(shift)])) if np.any(np.isfinite(shift)) else 0.0


def _priors(model: _Model, base: Intrinsics, config: FitConfig) -> list[tuple[int, float, float]]:
    priors = []
    values = _intrinsic_values(base)
    for k, name in enumerate(model.names):
        if name in ("fx", "fy"):
            priors.append((k, values[name], config.focal_prior * values[name]))
        elif name in ("cx", "cy"):
            priors.append((k, values[name], config.centre_prior))
        elif name in DISTORTION_NAMES[base.distortion.model]:
            sensitivity = _corner_sensitivity(base, name)
            if sensitivity > 0:
                priors.append((k, values[name], config.distortion_prior_px / sensitivity))
    return priors


def _covariance(jac: np.ndarray) -> np.ndarray:
    """(J^T J)^-1 computed on unit-norm columns (the parameters span radians, metres and
    thousands of pixels, so the unscaled normal matrix loses the small directions)."""
    norms = np.linalg.norm(jac, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    scaled = jac / norms
    inverse = np.linalg.pinv(scaled.T @ scaled, rcond=1e-12, hermitian=True)
    return inverse / np.outer(norms, norms)


def fit_camera(indices: np.ndarray, uv: np.ndarray, spacing: float, intrinsics: Intrinsics,
               config: FitConfig | None = None, origin: tuple[int, int] = (0, 0)) -> CameraFit:
    """Fit pose and intrinsics to the grid intersections.

    Parameters
    ----------
    indices : (N, 2) int array
        Lattice index of each intersection (oriented, see :mod:`calib.grid.lattice`).
    uv : (N, 2) array
        Measured distorted pixel of each intersection.
    spacing
        Grid spacing (m).
    intrinsics
        Starting camera (a profile); its image size is kept.
    config
        Options (:class:`FitConfig`).
    origin
        Lattice index of the floor frame's origin.

    Returns
    -------
    CameraFit
    """
    config = config or FitConfig()
    indices = np.asarray(indices, dtype=int).reshape(-1, 2)
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    if len(indices) < 8:
        raise InputError(f"only {len(indices)} grid intersections found; at least 8 are needed "
                         "to fit a camera (show more of the grid)")
    floor = np.column_stack([(indices - np.asarray(origin)) * spacing,
                             np.zeros(len(indices))]).astype(float)
    return fit_camera_to_points(floor, uv, intrinsics, config, spacing=spacing)


@dataclass(frozen=True)
class PointLabels:
    """How :func:`fit_camera_to_points` names its points and their scale in messages (the
    grid's wording by default; the tag calibration gives its own).

    Parameters
    ----------
    points
        What the points are (``"grid intersections"``).
    few_points
        Fewest points below which the fit warns.
    coverage
        What covers the view, in the coverage warning (``"the grid covers"``).
    scale
        What sets the scale (``"grid spacing"``).
    """

    points: str = "grid intersections"
    few_points: int = WARN_FEW_POINTS
    coverage: str = "the grid covers"
    scale: str = "grid spacing"


def fit_camera_to_points(floor: np.ndarray, uv: np.ndarray, intrinsics: Intrinsics,
                         config: FitConfig | None = None, *, spacing: float = 0.0,
                         labels: PointLabels = PointLabels()) -> CameraFit:
    """:func:`fit_camera` on points of known floor-frame position (N, 3) (m), e.g. floor
    tags' corners; the same passes, priors and statistics."""
    config = config or FitConfig()
    floor = np.asarray(floor, dtype=float).reshape(-1, 3)
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    if len(floor) < 8:
        raise InputError(f"only {len(floor)} {labels.points} found; at least 8 are needed "
                         "to fit a camera")
    refined = _check_refine(intrinsics, config.refine if config.refine is not None
                            else default_refined(intrinsics))
    pose0 = initial_pose(intrinsics, floor, uv)
    if pose0.height <= 0:
        raise InputError(f"the {labels.points} are seen from below the floor: the image looks "
                         "mirrored (flipped); give the camera's original frames")
    model = _Model(intrinsics, refined)
    p0 = model.vector(Camera(intrinsics, pose0))
    priors = _priors(model, intrinsics, config)
    height = None
    if config.camera_height is not None:  # both positive: FitConfig checks them
        height = (float(config.camera_height), float(config.camera_height_sigma))

    # Pass 1: robust, residuals in pixels.
    fun = _residual_function(model, floor, uv, 1.0, priors, height)
    # (LSMR rather than the SVD of the Jacobian: this pass only has to find the outliers; the
    # plain passes below converge to the optimum.)
    first = least_squares(fun, p0, loss=_soft_l1_points(2 * len(uv), ROBUST_SCALE_PX),
                          x_scale="jac", method="trf", tr_solver="lsmr", max_nfev=200)
    residuals = model.camera(first.x).project(floor) - uv
    norm = np.linalg.norm(residuals, axis=1)
    scatter = max(1.4826 * float(np.median(np.abs(residuals))), 1e-3)
    inliers = norm < max(OUTLIER_SIGMAS * scatter, MIN_OUTLIER_PX)
    p = first.x
    # Pass 2 (twice: the scatter estimate from pass 1 is robust, the second is the final one).
    for _ in range(2):
        if inliers.sum() < 8:
            raise InputError(f"the {labels.points} do not fit one camera (fewer than 8 "
                             f"agree); check the starting camera and the {labels.scale}")
        n_free = len(p)
        dof = max(2 * int(inliers.sum()) - n_free, 1)
        fun = _residual_function(model, floor[inliers], uv[inliers], scatter, priors, height)
        # Levenberg-Marquardt (MINPACK, QR) for the plain passes: the trust-region solver's
        # SVD of the Jacobian is slow under BLAS threads on a busy machine.
        second = least_squares(fun, p, method="lm", max_nfev=400)
        p = second.x
        residuals = model.camera(p).project(floor) - uv
        scatter = max(float(np.sqrt(np.sum(residuals[inliers] ** 2) / dof)), 1e-4)
        norm = np.linalg.norm(residuals, axis=1)
        inliers = norm < max(OUTLIER_SIGMAS * scatter, MIN_OUTLIER_PX)
    # Final covariance with the final scatter.
    fun = _residual_function(model, floor[inliers], uv[inliers], scatter, priors, height)
    final = least_squares(fun, p, method="lm", jac="3-point", max_nfev=100)
    p = final.x
    covariance = _covariance(final.jac)
    camera = model.camera(p)
    residuals = camera.project(floor) - uv
    fit = CameraFit(camera=camera, floor_points=floor, uv=uv, residuals=residuals,
                    inliers=inliers, refined=refined, scatter_px=scatter,
                    covariance=covariance, parameter_names=model.names, spacing=spacing)
    _add_statistics(fit, model, p, intrinsics, config, priors, labels)
    return fit


# -- statistics -----------------------------------------------------------------------------

def _derived_jacobian(model: _Model, p: np.ndarray, func) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian (M, P) of the quantities ``func(camera)`` (M-vector) with respect to the fit's
    parameters ``p``, by forward differences, and their values (M,); a covariance ``C`` of
    ``p`` propagates to ``grad @ C @ grad.T``."""
    base = np.atleast_1d(np.asarray(func(model.camera(p)), dtype=float))
    grad = np.zeros((len(base), len(p)))
    for k in range(len(p)):
        h = 1e-6 * max(1.0, abs(p[k]))
        q = p.copy()
        q[k] += h
        grad[:, k] = (np.atleast_1d(func(model.camera(q))) - base) / h
    return grad, base


def predicted_position_error(model: _Model, p: np.ndarray, covariance: np.ndarray,
                             uv: np.ndarray, height: float) -> float:
    """RMS (m) over the pixels ``uv`` of the predicted error of ``to_plane(uv, height)``."""
    grad, _ = _derived_jacobian(model, p, lambda cam: cam.to_plane(uv, height)[:, :2].ravel())
    per_coordinate = np.einsum("ij,jk,ik->i", grad, covariance, grad)
    return float(np.sqrt(np.mean(per_coordinate.reshape(-1, 2).sum(axis=1))))


def covered_fraction(uv: np.ndarray, size: tuple[int, int]) -> float:
    """Fraction of the image area inside the convex hull of ``uv``."""
    if len(uv) < 3:
        return 0.0
    hull = cv2.convexHull(uv.astype(np.float32))
    return float(cv2.contourArea(hull)) / float(size[0] * size[1])


def _add_statistics(fit: CameraFit, model: _Model, p: np.ndarray, base: Intrinsics,
                    config: FitConfig, priors: list[tuple[int, float, float]],
                    labels: PointLabels = PointLabels()) -> None:
    camera = fit.camera
    inl = fit.inliers
    res = fit.residuals[inl]
    norm = np.linalg.norm(res, axis=1)
    on_floor = camera.to_plane(fit.uv[inl], 0.0)[:, :2] - fit.floor_points[inl, :2]
    floor_err = np.linalg.norm(on_floor, axis=1) * 1000.0
    cov = fit.covariance
    sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    names = model.names

    def pose_quantities(cam: Camera) -> np.ndarray:
        return np.array([cam.pose.height, cam.pose.position[0], cam.pose.position[1],
                         cam.pose.tilt, cam.pose.yaw])

    grad, _ = _derived_jacobian(model, p, pose_quantities)
    pose_cov = grad @ cov @ grad.T
    pose_sig = np.sqrt(np.clip(np.diag(pose_cov), 0, None))
    uncertainties = {f"{name}_px" if name in ("fx", "fy", "cx", "cy") else name: float(sig[k])
                     for k, name in enumerate(names) if k >= 6}
    uncertainties.update({"camera_height_m": float(pose_sig[0]), "camera_x_m": float(pose_sig[1]),
                          "camera_y_m": float(pose_sig[2]), "tilt_rad": float(pose_sig[3]),
                          "yaw_rad": float(pose_sig[4])})
    # Correlation of the focal length with the height: the near-nadir weakness.
    corr = None
    if "fx" in names:
        k = names.index("fx")
        cross = grad[0] @ cov[:, k]
        denom = pose_sig[0] * sig[k]
        corr = float(cross / denom) if denom > 0 else None
    # How much of each prior-held parameter the grid determined: posterior / prior sigma.
    held = {}
    for k, _, sigma in priors:
        held[names[k]] = float(sig[k] / sigma)
    err_floor = predicted_position_error(model, p, cov, fit.uv[inl], 0.0)
    err_plane = predicted_position_error(model, p, cov, fit.uv[inl], config.check_height)
    coverage = covered_fraction(fit.uv[inl], camera.intrinsics.size)
    height = camera.pose.height
    warnings = fit.warnings
    n = int(inl.sum())
    if not HEIGHT_RANGE_M[0] <= height <= HEIGHT_RANGE_M[1]:
        if labels.scale != "grid spacing":
            raise InputError(f"with the {labels.scale} the camera would be {height:.3g} m "
                             "above the floor; check them (metres)")
        raise InputError(f"with a grid spacing of {fit.spacing:.3g} m the camera would be "
                         f"{height:.3g} m above the floor; the spacing does not match the grid "
                         "(give it in metres, e.g. 0.20)")
    if config.camera_height is not None:
        _check_height_agreement(fit, config, base, height, float(pose_sig[0]))
    if n < labels.few_points:
        warnings.append(f"only {n} {labels.points} were used (fewer than {labels.few_points}); "
                        "show more of the grid" if labels.points == "grid intersections" else
                        f"only {n} {labels.points} were used (fewer than {labels.few_points})")
    rms_px = float(np.sqrt(np.mean(norm ** 2)))
    if rms_px > WARN_RMS_PX:
        warnings.append(f"reprojection RMS is {rms_px:.2f} px (over {WARN_RMS_PX} px): the lens "
                        "profile may not fit this camera or the grid is not flat")
    if coverage < WARN_COVERAGE:
        warnings.append(f"{labels.coverage} only {100 * coverage:.0f} % of the image; "
                        "positions outside it rely on the lens profile")
    if 1000 * err_plane > config.error_bound_mm:
        hint = ("measure the camera height to 1 cm and give it (camera_height)"
                if config.camera_height is None else "measure the camera height more precisely")
        coupled = (f" (focal length and height correlated at {corr:+.2f})"
                   if corr is not None and abs(corr) > 0.9 else "")
        warnings.append(f"this view cannot separate the focal length from the camera height"
                        f"{coupled}: height {height:.3f} +- {100 * pose_sig[0]:.1f} cm, so "
                        f"positions {config.check_height:g} m above the floor are uncertain by "
                        f"{1000 * err_plane:.1f} mm RMS (bound {config.error_bound_mm:g} mm); "
                        f"{hint}")
    fit.stats.update({
        "rms_px": rms_px,
        "max_px": float(norm.max()),
        "rms_mm": float(np.sqrt(np.mean(floor_err ** 2))),
        "max_mm": float(floor_err.max()),
        "n_points": n,
        "n_rejected": int((~inl).sum()),
        "refined": ["pose"] + list(fit.refined),
        "fixed": [name for name in ("fx", "fy", "cx", "cy")
                  + DISTORTION_NAMES[base.distortion.model] if name not in fit.refined],
        "warnings": warnings,
        "scatter_px": fit.scatter_px,
        "uncertainties": uncertainties,
        "posterior_to_prior_sigma": held,
        "focal_height_correlation": corr,
        "predicted_error_mm": {"floor_rms": 1000 * err_floor, "plane_rms": 1000 * err_plane,
                               "plane_height_m": config.check_height},
        "coverage_fraction": coverage,
        "camera_height_measured_m": config.camera_height,
        "camera_height_sigma_m": config.camera_height_sigma if config.camera_height else None,
        "priors": {"focal_relative_sigma": config.focal_prior,
                   "centre_sigma_px": config.centre_prior,
                   "distortion_corner_sigma_px": config.distortion_prior_px},
    })


def _check_height_agreement(fit: CameraFit, config: FitConfig, base: Intrinsics, height: float,
                            sigma: float) -> None:
    """The measured height enters the fit as a prior.  If the grid had to pull the focal length
    far from the profile, or the height far from the measurement, to meet it, the spacing (or
    the height) is wrong: the image scale f s / h fixes s once f and h are known."""
    measured = float(config.camera_height)
    ratio = fit.camera.intrinsics.fx / base.fx
    offset = height - measured
    combined = float(np.hypot(sigma, config.camera_height_sigma))
    if abs(ratio - 1.0) > 5 * config.focal_prior or abs(offset) > max(5 * combined,
                                                                       0.05 * measured):
        implied = fit.spacing * ratio * measured / height
        raise InputError(f"the grid spacing {fit.spacing:.3g} m does not match the camera height "
                         f"{measured:.3g} m: with the camera profile's focal length the grid's "
                         f"cells are {implied:.3g} m; check the spacing and the camera height")
    if abs(offset) > 3 * combined:
        fit.warnings.append(f"the fitted camera height {height:.3f} m differs from the measured "
                            f"{measured:.3f} m by {100 * offset:+.1f} cm (more than 3 sigma)")
