"""Which time offset and which log model: the coarse offset search, the unit check, the
candidate models of the log and the choice between them (BIC), and the spatial residual around
the chosen offset (for the figure).  Steps of :func:`vass.alignment.align_log.align`."""

from __future__ import annotations

import numpy as np
import pandas as pd

from vass.alignment.fit import JointFit, JointFitOptions, linear_fit_at, log_times
from vass.alignment.interpolation import LogTrajectory
from vass.alignment.odometry_model import RigidLog, SkidSteerOdometry
from vass.alignment.options import AlignOptions
from vass.alignment.time_offset import OffsetSearch, search_offset, speed_profile
from vass.logs import RobotLog
from vass_base.errors import InputError

#: Least rows in the overlap for an alignment to mean anything.
MIN_ROWS = 10
#: Scales of the log's lengths that mean a unit mistake, and the unit to name.
_UNIT_SCALES = {"mm": 1e-3, "cm": 1e-2}
#: Relative scale error above which an SE(2) alignment warns that lengths disagree.
SCALE_WARNING = 0.05


def search_log_start(cam_t: np.ndarray, cam_xy: np.ndarray, trajectory: LogTrajectory,
                     weights: np.ndarray, fit_opts: JointFitOptions, opts: AlignOptions
                     ) -> tuple[OffsetSearch, float]:
    """Coarse speed correlation, then the candidate with the smallest spatial residual."""
    step = opts.search_step_s
    cam_gap = max(5.0 * float(np.median(np.diff(cam_t))), 0.25)
    camera = speed_profile(cam_t, cam_xy, step=step, smoothing_s=opts.smoothing_s,
                           max_gap_s=cam_gap)
    logp = speed_profile(trajectory.t, trajectory.xy, step=step, smoothing_s=opts.smoothing_s,
                         max_gap_s=trajectory.max_gap_s)
    cam_span = float(cam_t[-1] - cam_t[0])
    shorter = min(cam_span, trajectory.duration)
    min_overlap = opts.min_overlap_s if opts.min_overlap_s is not None \
        else max(2.0, 0.5 * shorter)
    if np.nanstd(camera.speed) < 1e-4 or np.nanstd(logp.speed) < 1e-4 * 1e-3:
        who = "camera track" if np.nanstd(camera.speed) < 1e-4 else "log"
        raise InputError(f"the {who} shows no change of speed to match; the time offset cannot "
                         "be found from the motion: give it (time_offset_s)")
    search = search_offset(camera, logp, min_overlap_s=min_overlap)
    if not search.candidates:
        raise InputError(f"the log ({trajectory.duration:.1f} s) and the video track "
                         f"({cam_span:.1f} s) cannot overlap by the {min_overlap:.1f} s the search "
                         "needs; check that they record the same run (or lower the minimum "
                         "overlap, or give the time offset)")
    best_r = search.candidates[0][1]
    if best_r < opts.min_correlation:
        raise InputError(f"the log's motion matches the video's nowhere: the best speed "
                         f"correlation is r = {best_r:.2f} (at least {opts.min_correlation} "
                         "expected); check that the log and the video record the same run and "
                         "overlap in time, or give the time offset")
    scored = []
    for start, r in search.candidates:
        if r < opts.min_correlation:
            continue
        covered = trajectory.covered(log_times(cam_t, start, 0.0), margin=0.05)
        if covered.sum() < MIN_ROWS:
            continue
        _, _, resid = linear_fit_at(cam_t[covered], cam_xy[covered], weights[covered],
                                    trajectory, start, fit_opts)
        scored.append((float(np.median(np.hypot(*resid.T))), start))
    if not scored:
        raise InputError("no candidate time offset leaves 10 camera rows inside the log; the "
                         "log and the video hardly overlap")
    return search, min(scored)[1]


def candidate_models(trajectory: LogTrajectory, robot_log: RobotLog, opts: AlignOptions,
                     warnings: list[str]) -> list[RigidLog | SkidSteerOdometry]:
    """The log models to fit: the one asked for, or for ``auto`` both (``skid`` needs
    headings; :class:`AlignOptions` has checked the name)."""
    models: list[RigidLog | SkidSteerOdometry] = []
    if opts.odometry_model in ("auto", "rigid"):
        models.append(RigidLog(trajectory))
    if opts.odometry_model in ("auto", "skid"):
        if trajectory.heading is None:
            warnings.append("without headings the odometry's errors cannot be modelled; the "
                            "log is taken as rigid")
            if not models:
                models.append(RigidLog(trajectory))
        else:
            offset = opts.odometry_point_offset_m
            if offset is None:
                model = robot_log.meta.get("model")
                nominal = model.get("nominal") if isinstance(model, dict) else None
                d = nominal.get("d") if isinstance(nominal, dict) else None
                offset = float(d) if isinstance(d, (int, float)) and np.isfinite(d) else 0.0
            models.append(SkidSteerOdometry(
                trajectory, float(offset), opts.heading_knot_s, opts.heading_walk_rad_per_sqrt_s,
                odometry_heading_walk_rad_per_sqrt_s=opts.odometry_heading_walk_rad_per_sqrt_s,
                odometry_distance_walk_m_per_sqrt_s=opts.odometry_distance_walk_m_per_sqrt_s))
    return models


def bic_by_model(fits: list[JointFit]) -> dict[str, float]:
    """Bayesian information criterion of each fit, ``n ln(RSS / n) + p ln n``, on the rows that
    every fit counts as inliers (so an outlier one model down-weights does not decide)."""
    inlier = np.all([f.robust_weights >= 1.0 for f in fits], axis=0)
    if inlier.sum() < MIN_ROWS:
        inlier = np.ones(len(fits[0].robust_weights), dtype=bool)
    n = 2 * int(inlier.sum())
    out = {}
    for f in fits:
        rss = float(np.sum(f.residuals[inlier] ** 2))
        name = "skid" if f.odometry_parameters else "rigid"
        out[name] = n * np.log(max(rss, 1e-300) / n) + len(f.parameter_names) * np.log(n)
    return out


def check_length_units(cam_t: np.ndarray, cam_xy: np.ndarray, weights: np.ndarray,
                       trajectory: LogTrajectory, start: float, fit_opts: JointFitOptions,
                       opts: AlignOptions, warnings: list[str]) -> float:
    """Say so when the log's lengths are in the wrong unit (from the Sim(2) scale); returns
    the scale (camera length / log length)."""
    sim_opts = JointFitOptions(**{**fit_opts.__dict__, "fit_scale": True})
    transform, _, _ = linear_fit_at(cam_t, cam_xy, weights, trajectory, start, sim_opts)
    scale = transform.scale
    for unit, value in _UNIT_SCALES.items():
        if 0.5 * value < scale < 2.0 * value:
            raise InputError(f"the log's positions look like {unit}, not metres: its path is "
                             f"{1 / scale:.0f} times longer than the camera's; convert them to "
                             f"metres or give their unit ({unit})")
        if 0.5 / value < scale < 2.0 / value:
            raise InputError(f"the log's path is {scale:.0f} times shorter than the camera's "
                             f"once read as {unit}: its positions are in metres already; leave "
                             "the unit at m")
    if not opts.fit_scale and abs(scale - 1.0) > SCALE_WARNING:
        warnings.append(f"the log's lengths are {1 / scale:.3f} times the camera's (wheel radius "
                        "or unit?); SE(2) keeps them as they are, fitting the scale (fit_scale) "
                        "would fit the factor")
    return float(scale)


def spatial_residual_curve(cam_t: np.ndarray, cam_xy: np.ndarray, weights: np.ndarray,
                           log_model: RigidLog | SkidSteerOdometry, fit: JointFit,
                           fit_opts: JointFitOptions, opts: AlignOptions) -> pd.DataFrame:
    """RMS residual against the log's start on the video clock, on one fixed set of rows around
    the estimate: at each offset the transform and lever arm are re-fitted in closed form, the
    odometry model's parameters are held at their estimate."""
    half = opts.curve_halfwidth_s
    centre = fit.log_start_video_s
    rows = log_model.trajectory.covered(log_times(cam_t, centre, fit.drift_ppm),
                                        margin=half + 0.01)
    if rows.sum() < MIN_ROWS:
        return pd.DataFrame({"log_start_video_s": [], "rms_m": []})
    k = np.array(list(fit.odometry_parameters.values()))
    if isinstance(log_model, SkidSteerOdometry):
        xy, theta = log_model.corrected_rows(k)
        trajectory = LogTrajectory.from_arrays(log_model.trajectory.t + log_model.trajectory.t0,
                                               xy, theta)
    else:
        trajectory = log_model.trajectory
    starts = centre + half * np.linspace(-1.0, 1.0, 41) ** 3  # dense near the optimum
    rms = []
    for s in starts:
        _, _, resid = linear_fit_at(cam_t[rows], cam_xy[rows], weights[rows], trajectory,
                                    float(s), fit_opts, fit.drift_ppm)
        rms.append(float(np.sqrt(np.mean(np.sum(resid ** 2, axis=1)))))
    return pd.DataFrame({"log_start_video_s": starts, "rms_m": rms})
