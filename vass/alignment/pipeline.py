"""Align a camera track with a robot log, and measure the log against it.

:func:`align` is the contract's ``vass.align(track, log, **options)``: it finds the time
mapping (coarse speed correlation over every overlap, then a joint robust fit), the planar
transform between the log's frame and the camera's floor frame and the LED's lever arm, and
computes the metrics of ``alignment.json``.  :func:`align_files` does the same from files and
writes the report folder (alignment.json, aligned.csv, camera.tum, log_aligned.tum, a ROS bag of
the camera ground truth, figures), each file atomically.

Two frames are reported for the log.  The *best-fit* frame (``rotation_rad``,
``translation_m``) minimises the residual over the whole overlap, as evo's alignment does; the
ATE and RPE use it.  The *odometry* frame is the one the odometry started in, fixed from the
first ``anchor_distance_m`` of travel; the drift (log minus truth, growing from zero) and the
true tracking error (the reference lives in that frame) use it.  With a log fed back by the true
pose the two agree.
"""

from __future__ import annotations

import os
import sys
import warnings as _warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from vass.alignment.drift import drift_jacobian
from vass.alignment.fit import FitOptions, JointFit, fit_joint, linear_fit_at, log_times
from vass.alignment.geometry import rotate
from vass.alignment.interpolation import LogTrajectory
from vass.alignment.odometry_model import RigidLog, SkidSteerOdometry
from vass.alignment.options import AlignOptions
from vass.alignment.time_offset import OffsetSearch, search_offset, speed_profile
from vass.logs import RobotLog, as_robot_log, read_track
from vass.metrics import (
    chattering,
    compare_tracking,
    end_value,
    error_statistics,
    rpe_statistics,
    travelled_distance,
)
from vass_base.errors import InputError, VassWarning


class AlignmentWarning(VassWarning):
    """Something the user should know about an alignment that was nevertheless made (also in
    ``alignment.json``'s ``warnings`` and :attr:`AlignmentResult.warnings`)."""


SCHEMA = "vass-alignment"
SCHEMA_VERSION = 1
#: Least rows in the overlap for an alignment to mean anything.
MIN_ROWS = 10
#: The camera's noise per axis when the track gives no sigma (m): the tracker's typical figure.
DEFAULT_NOISE_M = 5e-4
#: Scales of the log's lengths that mean a unit mistake, and the unit to name.
_UNIT_SCALES = {"mm": 1e-3, "cm": 1e-2}
#: Relative scale error above which an SE(2) alignment warns that lengths disagree.
SCALE_WARNING = 0.05
#: Huber weight below which a row counts as an outlier in the report: its residual is more than
#: twice the threshold, ~3.6 robust sigmas (the Huber fit down-weights any row beyond 1.3).
OUTLIER_WEIGHT = 0.5
#: Commands and measured speeds whose chattering is reported when the log has them.
CHATTER_COLUMNS = ("v_r", "omega_r", "v", "omega")


@dataclass(frozen=True)
class AlignmentResult:
    """What :func:`align` found.  Attribute names follow ``alignment.json`` (DESIGN section 4).

    Parameters
    ----------
    time_offset_s
        Add to log time to get video time (s).
    clock_drift_ppm
        Video clock rate minus log clock rate (ppm; 0 unless estimated).
    rotation_rad, translation_m, scale
        Best-fit transform, log frame -> camera floor frame: ``q = T + s R p``.
    lever_arm_m
        LED offset from the log's reference point, robot frame (m).
    ate_rmse_m, ate_max_m, rpe_rmse_m
        Headline errors of the log's LED path against the camera's (m).
    odometry_drift_end_m
        |log - truth| at the end of the overlap, in the odometry's own frame (m).
    cycles
        Per-phase statistics (one entry per phase of the run, or one for the whole run).
    report
        The whole of alignment.json.
    aligned
        One row per camera row used: both paths, errors, drift, tracking errors.
    search
        The coarse offset search (None when the offset was given).
    spatial_curve
        RMS residual of the closed-form fit against the log's start time on the video clock.
    warnings
        What the user should know (units, lever arm not observable, dropped rows, ...).
    """

    time_offset_s: float
    clock_drift_ppm: float
    rotation_rad: float
    translation_m: tuple[float, float]
    scale: float
    lever_arm_m: tuple[float, float]
    ate_rmse_m: float
    ate_max_m: float
    rpe_rmse_m: float
    odometry_drift_end_m: float
    cycles: list[dict[str, Any]]
    report: dict[str, Any]
    aligned: pd.DataFrame
    search: OffsetSearch | None
    spatial_curve: pd.DataFrame
    log: RobotLog = field(repr=False)
    warnings: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """alignment.json as a dict (plain JSON types)."""
        return self.report


#: The steps of :func:`align`, in order (the progress bar's).
ALIGN_STEPS = ("read", "search", "fit", "metrics")


def align(track: Any, log: Any, *, topic: str | None = None,
          columns: dict[str, str] | str | None = None, units: str = "m",
          meta: Any = None, progress: bool = False, **options: Any) -> AlignmentResult:
    """Align a camera track with a robot log (the contract's ``vass.align``).

    Parameters
    ----------
    track
        ``track.csv`` path or DataFrame (columns of track.csv; ``t`` on the video clock).
    log
        Log path (csv, mat, bag), DataFrame, simulator result or :class:`RobotLog`.
    topic, columns, units, meta
        How to read the log (see :func:`vass.logs.read_log`).
    progress
        Show a progress bar of the steps on stderr (when it is a terminal).
    **options
        Fields of :class:`vass.alignment.options.AlignOptions`.

    Raises
    ------
    InputError
        Unreadable inputs, no overlap, no match between the motions, a unit mistake.
    """
    with _step_bar(ALIGN_STEPS, progress) as step:
        return align_steps(track, log, step, topic=topic, columns=columns, units=units,
                           meta=meta, **options)


@contextmanager
def _step_bar(steps: tuple[str, ...], progress: bool) -> Iterator[Callable[[str], None]]:
    """A progress bar over named steps; yields the function to call as each step starts."""
    from tqdm import tqdm

    # disable=None: no bar when stderr is not a terminal (a pipe or a log file keeps only the
    # one-line messages)
    with tqdm(total=len(steps), desc="align", unit="step", disable=None if progress else True,
              file=sys.stderr, leave=False) as bar:
        def step(name: str) -> None:
            bar.set_postfix_str(name)
            if name != steps[0]:
                bar.update(1)

        yield step
        bar.update(1)


def align_steps(track: Any, log: Any, step: Callable[[str], None], *, topic: str | None = None,
                columns: dict[str, str] | str | None = None, units: str = "m",
                meta: Any = None, **options: Any) -> AlignmentResult:
    """:func:`align`, calling ``step(name)`` as each of :data:`ALIGN_STEPS` starts (for a
    caller's own progress display).

    Parameters
    ----------
    track, log
        As for :func:`align`.
    step
        Called with the name of each step as it starts.
    topic, columns, units, meta
        How to read the log (see :func:`vass.logs.read_log`).
    **options
        Fields of :class:`vass.alignment.options.AlignOptions`.
    """
    opts = AlignOptions.from_kwargs(options)
    step("read")
    table = read_track(track)
    robot_log = as_robot_log(log, topic=topic, columns=columns, units=units, meta=meta)
    warnings = list(robot_log.warnings)
    data = robot_log.table
    heading = data["theta"].to_numpy() if robot_log.has_heading else None
    trajectory = LogTrajectory.from_arrays(data["t"].to_numpy(), data[["x", "y"]].to_numpy(),
                                           heading)
    if heading is None:
        warnings.append("the log has no heading (theta): the LED's lever arm cannot be "
                        "estimated and is taken as zero")

    usable = table["usable"].to_numpy()
    rows = np.flatnonzero(usable)
    cam_t = table["t"].to_numpy(dtype=float)[rows]
    cam_xy = table[["x", "y"]].to_numpy(dtype=float)[rows]
    sig = np.nanmean(table[["sigma_x", "sigma_y"]].to_numpy(dtype=float)[rows], axis=1)
    if np.isfinite(sig).all() and (sig > 0).all():
        weights = np.median(sig) / sig
        noise_scale = float(np.median(sig))
    else:
        weights = np.ones(len(rows))
        noise_scale = DEFAULT_NOISE_M

    step("search")
    search: OffsetSearch | None = None
    fit_opts = FitOptions(fit_drift=opts.fit_drift, fit_scale=opts.fit_scale,
                          fit_lever=opts.estimate_lever_arm and opts.lever_arm is None,
                          lever_arm=opts.lever_arm or (0.0, 0.0),
                          fit_time=opts.time_offset_s is None, robust=opts.robust)
    if opts.time_offset_s is not None:
        start = float(opts.time_offset_s) + trajectory.t0
        covered = trajectory.covered(log_times(cam_t, start, 0.0))
        if covered.sum() < MIN_ROWS:
            raise InputError(
                f"with the time offset fixed at {opts.time_offset_s:g} s the log (its clock "
                f"{trajectory.t0:.3f}..{trajectory.t0 + trajectory.duration:.3f} s, video "
                f"{start:.3f}..{start + trajectory.duration:.3f} s) does not overlap the track "
                f"(video {cam_t[0]:.3f}..{cam_t[-1]:.3f} s); check the offset and that both "
                "record the same run")
    else:
        search, start = _search(cam_t, cam_xy, trajectory, weights, fit_opts, opts)
        covered = trajectory.covered(log_times(cam_t, start, 0.0), margin=0.05)

    _check_units(cam_t[covered], cam_xy[covered], weights[covered], trajectory, start, fit_opts,
                 opts, warnings)
    if fit_opts.fit_lever and trajectory.heading is None:
        fit_opts = FitOptions(**{**fit_opts.__dict__, "fit_lever": False})
    if fit_opts.fit_lever:
        _, theta = trajectory.at(log_times(cam_t[covered], start, 0.0))
        if np.ptp(theta) < opts.min_heading_span_rad:
            warnings.append(f"the robot turns by only {np.degrees(np.ptp(theta)):.0f} deg in the "
                            "overlap, too little to tell the LED's lever arm from a translation; "
                            "it is taken as zero (give it: lever_arm)")
            fit_opts = FitOptions(**{**fit_opts.__dict__, "fit_lever": False})

    step("fit")
    candidates = _log_models(trajectory, robot_log, opts, warnings)
    fits = [fit_joint(cam_t[covered], cam_xy[covered], weights[covered], model, start,
                      fit_opts, noise_scale_m=noise_scale) for model in candidates]
    selection = _bic(fits)
    chosen = int(np.argmin(list(selection.values())))
    log_model, fit = candidates[chosen], fits[chosen]
    # the rows used are those the final time mapping puts inside the log
    tau_all = log_times(cam_t, fit.log_start_video_s, fit.drift_ppm)
    final = trajectory.covered(tau_all)
    if final.sum() < MIN_ROWS:
        raise InputError("after alignment fewer than 10 camera rows fall inside the log; the "
                         "log and the video hardly overlap")
    # the best rigid fit of the log as recorded, for the ATE (evo's question), with the time
    # mapping and lever arm of the joint fit
    if isinstance(log_model, RigidLog):
        best = fit
    else:
        best = fit_joint(cam_t[final], cam_xy[final], weights[final], RigidLog(trajectory),
                         fit.log_start_video_s,
                         FitOptions(fit_scale=fit_opts.fit_scale, fit_lever=False,
                                    lever_arm=tuple(fit.lever_arm), fit_time=False,
                                    robust=fit_opts.robust),
                         drift_ppm=fit.drift_ppm)
    curve = _spatial_curve(cam_t, cam_xy, weights, log_model, fit, fit_opts, opts)

    step("metrics")
    report, aligned = _measure(table, rows[final], cam_t[final], cam_xy[final],
                               tau_all[final], robot_log, log_model, fit, best, fit_opts, opts,
                               warnings, selection)
    report["offset_search"] = _search_summary(search, curve, opts, fit)
    report["uncertainty"] = _uncertainty(fit)
    report["warnings"] = list(dict.fromkeys(warnings))
    report["inputs"] = {"track": str(track) if not isinstance(track, pd.DataFrame)
                        else "DataFrame", "log": robot_log.source,
                        "options": _jsonable(opts.__dict__)}
    report = _jsonable(report)
    ate = report["ate_rmse_m"]
    spread = float(np.sqrt(np.mean(np.sum((cam_xy[final] - cam_xy[final].mean(axis=0)) ** 2,
                                          axis=1))))
    if spread > 0 and ate > opts.max_relative_residual * spread:
        raise InputError(f"the log does not match the video: after the best alignment the LED "
                         f"paths differ by {ate * 1000:.0f} mm RMS over a path of "
                         f"{spread * 1000:.0f} mm RMS spread; check that both record the same "
                         "run and that they overlap in time (or give the time offset)")
    for text in report["warnings"]:  # the one warning channel; the report keeps them too
        _warnings.warn(text, AlignmentWarning, stacklevel=3)
    return AlignmentResult(
        time_offset_s=report["time_offset_s"], clock_drift_ppm=report["clock_drift_ppm"],
        rotation_rad=report["rotation_rad"], translation_m=tuple(report["translation_m"]),
        scale=report["scale"], lever_arm_m=tuple(report["lever_arm_m"]),
        ate_rmse_m=report["ate_rmse_m"], ate_max_m=report["ate_max_m"],
        rpe_rmse_m=report["rpe_rmse_m"], odometry_drift_end_m=report["odometry_drift_end_m"],
        cycles=report["cycles"], report=report, aligned=aligned, search=search,
        spatial_curve=curve, log=robot_log, warnings=tuple(report["warnings"]))


def align_files(track_csv: str | os.PathLike[str], log_path: Any, out_dir: str | os.PathLike[str],
                *, figures: bool = True, bag_format: str | None = "ros2", progress: bool = False,
                **options: Any) -> AlignmentResult:
    """Align ``track_csv`` with the log and write the report folder.

    Writes ``alignment.json``, ``aligned.csv``, ``camera.tum``, ``log_aligned.tum``, the camera
    ground truth as a ROS bag (``camera_ground_truth/`` for ROS 2, ``camera_ground_truth.bag``
    for ROS 1, none when ``bag_format`` is None) and, with ``figures``, the PNGs of
    :mod:`vass.figures`.  Each file is written atomically; a failure leaves the files already
    written complete and nothing half-written.

    Parameters
    ----------
    track_csv, log_path
        Inputs, as for :func:`align`.
    out_dir
        Report folder (created if needed).
    figures
        Draw the figures.
    bag_format
        ``"ros2"``, ``"ros1"`` or None.
    progress
        Show a progress bar of the steps on stderr (when it is a terminal).
    **options
        Options of :func:`align` (log reading and :class:`AlignOptions`).
    """
    from vass.export import write_aligned_csv, write_ground_truth_bag, write_tum
    from vass_base.atomic import ensure_writable_dir, write_json_atomic

    out = ensure_writable_dir(out_dir)
    if bag_format not in (None, "ros1", "ros2"):
        raise InputError(f"unknown bag format {bag_format!r}; use ros2, ros1 or none")
    steps = ALIGN_STEPS + ("export",) + (("figures",) if figures else ())
    with _step_bar(steps, progress) as step:
        result = align_steps(track_csv, log_path, step, **options)
        step("export")
        aligned = result.aligned
        write_json_atomic(result.report, out / "alignment.json")
        write_aligned_csv(aligned, out / "aligned.csv")
        write_tum(aligned["t"].to_numpy(), aligned[["camera_x", "camera_y"]].to_numpy(),
                  out / "camera.tum")
        write_tum(aligned["t"].to_numpy(), aligned[["log_led_x", "log_led_y"]].to_numpy(),
                  out / "log_aligned.tum", yaw=aligned["log_heading"].to_numpy())
        if bag_format is not None:
            name = "camera_ground_truth.bag" if bag_format == "ros1" else "camera_ground_truth"
            write_ground_truth_bag(aligned, out / name, fmt=bag_format,
                                   time_offset_s=result.time_offset_s,
                                   clock_drift_ppm=result.clock_drift_ppm,
                                   log_t0=result.log.table["t"].iloc[0])
        if figures:
            step("figures")
            from vass.figures import write_alignment_figures

            write_alignment_figures(result, out)
    return result


# ---------------------------------------------------------------------------------------------
# steps


def _search(cam_t: np.ndarray, cam_xy: np.ndarray, trajectory: LogTrajectory,
            weights: np.ndarray, fit_opts: FitOptions, opts: AlignOptions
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


def _log_models(trajectory: LogTrajectory, robot_log: RobotLog, opts: AlignOptions,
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
                nominal = (robot_log.meta.get("model") or {}).get("nominal") or {}
                offset = float(nominal.get("d", 0.0))
            models.append(SkidSteerOdometry(trajectory, float(offset), opts.heading_knot_s,
                                            opts.heading_walk_rad_per_sqrt_s))
    return models


def _bic(fits: list[JointFit]) -> dict[str, float]:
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


def _check_units(cam_t: np.ndarray, cam_xy: np.ndarray, weights: np.ndarray,
                 trajectory: LogTrajectory, start: float, fit_opts: FitOptions,
                 opts: AlignOptions, warnings: list[str]) -> None:
    """Say so when the log's lengths are in the wrong unit (from the Sim(2) scale)."""
    sim_opts = FitOptions(**{**fit_opts.__dict__, "fit_scale": True})
    transform, _, _ = linear_fit_at(cam_t, cam_xy, weights, trajectory, start, sim_opts)
    scale = transform.scale
    for unit, value in _UNIT_SCALES.items():
        if 0.5 * value < scale < 2.0 * value:
            raise InputError(f"the log's positions look like {unit}, not metres: its path is "
                             f"{1 / scale:.0f} times longer than the camera's; convert them to "
                             f"metres or give their unit ({unit})")
    if not opts.fit_scale and abs(scale - 1.0) > SCALE_WARNING:
        warnings.append(f"the log's lengths are {1 / scale:.3f} times the camera's (wheel radius "
                        "or unit?); SE(2) keeps them as they are, fitting the scale (fit_scale) "
                        "would fit the factor")


def _spatial_curve(cam_t: np.ndarray, cam_xy: np.ndarray, weights: np.ndarray,
                   log_model: RigidLog | SkidSteerOdometry, fit: JointFit, fit_opts: FitOptions,
                   opts: AlignOptions) -> pd.DataFrame:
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


def _measure(table: pd.DataFrame, rows: np.ndarray, t: np.ndarray, c: np.ndarray,
             tau: np.ndarray, robot_log: RobotLog, log_model: RigidLog | SkidSteerOdometry,
             fit: JointFit, best: JointFit, fit_opts: FitOptions, opts: AlignOptions,
             warnings: list[str], selection: dict[str, float]
             ) -> tuple[dict[str, Any], pd.DataFrame]:
    """All metrics on the final rows; returns alignment.json (without the search) and the
    aligned table."""
    data = robot_log.table
    trajectory = log_model.trajectory
    tr = best.transform
    arm = fit.lever_arm
    p, theta = trajectory.at(tau)
    led_log = tr.scale * p + (rotate(theta, np.broadcast_to(arm, p.shape))
                              if theta is not None else 0.0)
    q = tr.translation + rotate(tr.rotation, led_log)  # the log's LED, best-fit frame
    ate_err = c - q
    ate = error_statistics(ate_err)
    weights_used = _robust_weights_on(best, t, c, q)

    # the odometry's own frame, from the joint fit of the corrected log (for the rigid model,
    # the best-fit frame); the corrected heading is the best estimate of the true one
    odo = fit.transform
    state = log_model.evaluate(tau, np.array(list(fit.odometry_parameters.values())))
    heading_cam = None if state.theta is None else state.theta + odo.rotation
    cam_ref = c - (rotate(heading_cam, np.broadcast_to(arm, c.shape))
                   if heading_cam is not None else 0.0)  # the camera's reference point
    odo_ref = odo.apply(p)
    drift_cam = odo_ref - cam_ref
    drift_log = rotate(-odo.rotation, drift_cam)  # in the log's frame, metres
    log_clock = trajectory.t0 + tau
    drift_end = end_value(log_clock, drift_log, opts.drift_end_window_s)
    drift_sigma = _drift_end_sigma(fit, t[-1], c[-1], log_clock, opts.drift_end_window_s,
                                   float(np.nanmedian(table["sigma_x"])) if
                                   np.isfinite(table["sigma_x"]).any() else DEFAULT_NOISE_M)

    cols = {name: np.interp(tau, trajectory.t, data[name].to_numpy(dtype=float))
            for name in ("x_r", "y_r") if name in data.columns}
    has_ref = len(cols) == 2
    if has_ref:
        ref_log = np.stack([cols["x_r"], cols["y_r"]], axis=1)
        ref_cam = odo.apply(ref_log)
        err_true = rotate(-odo.rotation, ref_cam - cam_ref)  # log frame, m
        err_logged = tr.scale * (ref_log - p)
    else:
        ref_cam = np.full_like(c, np.nan)
        err_true = err_logged = np.full_like(c, np.nan)

    phases = _phase_windows(robot_log, log_clock, warnings)
    phase_of = np.full(len(t), "", dtype=object)
    for name, lo, hi in phases:
        phase_of[(log_clock >= lo) & (log_clock < hi)] = name

    rpe_dist = rpe_statistics(c, q, travelled_distance(c), opts.rpe_distances_m)
    rpe_time = rpe_statistics(c, q, t, opts.rpe_times_s)
    headline = rpe_statistics(c, q, travelled_distance(c), (opts.rpe_window_m,))[0]

    cycles = []
    log_t = data["t"].to_numpy(dtype=float)
    for name, lo, hi in phases:
        sel = (log_clock >= lo) & (log_clock < hi)
        entry: dict[str, Any] = {"name": name, "start_s": lo, "end_s": hi, "rows": int(sel.sum())}
        if sel.sum() >= 3:
            entry["ate"] = error_statistics(ate_err[sel])
            entry["ate_rmse_m"] = entry["ate"]["rmse_m"]
            end = end_value(log_clock[sel], drift_log[sel], opts.drift_end_window_s)
            entry["odometry_drift_end_m"] = float(np.hypot(*end))
            entry["odometry_drift_end_xy_m"] = [float(v) for v in end]
            if has_ref:
                entry["tracking_error"] = compare_tracking(err_true[sel], err_logged[sel])
        in_log = (log_t >= lo) & (log_t < hi)
        entry["chattering"] = {col: chattering(log_t[in_log], data[col].to_numpy()[in_log],
                                               opts.chattering_cutoff_hz)
                               for col in CHATTER_COLUMNS if col in data.columns}
        cycles.append(entry)

    uncertainty = fit.sigma
    report: dict[str, Any] = {
        "schema": SCHEMA, "schema_version": SCHEMA_VERSION,
        "time_offset_s": float(fit.log_start_video_s - trajectory.t0),
        "time_offset_sigma_s": uncertainty.get("log_start_video_s", 0.0),
        "time_offset_fixed": not fit_opts.fit_time,
        "log_start_video_s": float(fit.log_start_video_s),
        "clock_drift_ppm": float(fit.drift_ppm),
        "clock_drift_fitted": "clock_drift_ppm" in uncertainty,
        "clock_drift_reference_s": float(trajectory.t0),
        "transform": "Sim(2)" if fit_opts.fit_scale else "SE(2)",
        "transform_convention": "camera = T + scale * R(rotation) * log (log frame -> camera "
                                "floor frame); LED = p + R(theta) * lever_arm",
        "rotation_rad": float(tr.rotation),
        "translation_m": [float(v) for v in tr.translation],
        "scale": float(tr.scale),
        "lever_arm_m": [float(v) for v in arm],
        "lever_arm_fitted": "lever_x_m" in uncertainty,
        "ate_rmse_m": ate["rmse_m"], "ate_mean_m": ate["mean_m"],
        "ate_median_m": ate["median_m"], "ate_std_m": ate["std_m"], "ate_max_m": ate["max_m"],
        "rpe_rmse_m": headline["rmse_m"],
        "rpe_window": {"kind": "distance", "size_m": opts.rpe_window_m},
        "rpe": {"distance_m": rpe_dist, "time_s": rpe_time},
        "odometry_drift_end_m": float(np.hypot(*drift_end)),
        "odometry_drift_end_xy_m": [float(v) for v in drift_end],
        "odometry_drift_end_sigma_m": float(np.sqrt(np.trace(drift_sigma))),
        "odometry_drift_end_sigma_xy_m": [float(v) for v in np.sqrt(np.diag(drift_sigma))],
        "odometry_drift_end_time_s": float(log_clock[-1]),
        "odometry_drift_frame": "log frame (m): log position minus the camera's, growing from "
                                "zero at the start of the overlap",
        "odometry_frame": {
            "rotation_rad": float(odo.rotation),
            "translation_m": [float(v) for v in odo.translation],
            "scale": float(odo.scale),
            "note": "the frame the odometry started in (its first row), from the joint fit of "
                    "the log corrected by the odometry model",
        },
        "odometry_model": {
            "name": "rigid" if isinstance(log_model, RigidLog) else "skid",
            "selection_bic": selection,
            "parameters": fit.odometry_parameters,
            "sigma": {k: fit.sigma.get(k, 0.0) for k in fit.odometry_parameters},
            "point_offset_m": float(getattr(log_model, "point_offset_m", 0.0)),
        },
        "cycles": cycles,
        "tracking_error": compare_tracking(err_true, err_logged) if has_ref else None,
        "chattering": {col: chattering(log_t, data[col].to_numpy(), opts.chattering_cutoff_hz)
                       for col in CHATTER_COLUMNS if col in data.columns},
        "rows": {"track": int(len(table)), "track_usable": int(table["usable"].sum()),
                 "used": int(len(t)), "outliers": int((weights_used < OUTLIER_WEIGHT).sum()),
                 "log": int(len(data))},
        "overlap": {"video_start_s": float(t[0]), "video_end_s": float(t[-1]),
                    "log_start_s": float(log_clock[0]), "log_end_s": float(log_clock[-1]),
                    "duration_s": float(t[-1] - t[0])},
        "huber_threshold_m": fit.huber_threshold_m,
        "residual_autocorrelation_rows": fit.autocorrelation_time,
    }
    heading = np.full(len(t), np.nan) if theta is None else tr.apply_heading(theta)
    aligned = pd.DataFrame({
        "frame": table["frame"].to_numpy()[rows], "t": t, "t_log": log_clock,
        "phase": phase_of, "camera_x": c[:, 0], "camera_y": c[:, 1],
        "log_led_x": q[:, 0], "log_led_y": q[:, 1], "log_heading": heading,
        "error_x": ate_err[:, 0], "error_y": ate_err[:, 1], "error": np.hypot(*ate_err.T),
        "robust_weight": weights_used,
        "sigma_x": table["sigma_x"].to_numpy(dtype=float)[rows],
        "sigma_y": table["sigma_y"].to_numpy(dtype=float)[rows],
        "camera_ref_x": cam_ref[:, 0], "camera_ref_y": cam_ref[:, 1],
        "odometry_x": odo_ref[:, 0], "odometry_y": odo_ref[:, 1],
        "drift_x": drift_log[:, 0], "drift_y": drift_log[:, 1],
        "drift": np.hypot(*drift_log.T),
        "reference_x": ref_cam[:, 0], "reference_y": ref_cam[:, 1],
        "tracking_error_camera_x": err_true[:, 0], "tracking_error_camera_y": err_true[:, 1],
        "tracking_error_camera": np.hypot(*err_true.T),
        "tracking_error_logged_x": err_logged[:, 0], "tracking_error_logged_y": err_logged[:, 1],
        "tracking_error_logged": np.hypot(*err_logged.T),
    })
    return report, aligned


def _drift_end_sigma(fit: JointFit, video_t_end: float, camera_end: np.ndarray,
                     log_clock: np.ndarray, window_s: float, noise_m: float) -> np.ndarray:
    """Covariance (2, 2) of the drift at the end, in the log's frame (m^2): the fit's
    covariance propagated to the last row (:func:`vass.alignment.drift.drift_jacobian`), plus
    the camera noise left by the straight-line fit over the last window.
    """
    g = drift_jacobian(fit.model, fit.x, video_t_end, camera_end)
    cov = g @ np.nan_to_num(fit.covariance) @ g.T
    rows = int(np.sum(log_clock >= log_clock[-1] - window_s))
    # intercept of a straight line at the window's end: variance 4 sigma^2 / n
    cov += np.eye(2) * (4.0 * noise_m ** 2 / max(rows, 1))
    return cov


def _robust_weights_on(fit: JointFit, t: np.ndarray, c: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Huber weight of each final row (1 for inliers), from its residual and the threshold."""
    if not np.isfinite(fit.huber_threshold_m):
        return np.ones(len(t))
    r = np.abs(c - q).max(axis=1)
    return np.minimum(1.0, fit.huber_threshold_m / np.maximum(r, 1e-300))


def _phase_windows(robot_log: RobotLog, log_clock: np.ndarray, warnings: list[str]
                   ) -> list[tuple[str, float, float]]:
    """Phases on the log's clock: the run's, or the whole overlap as one.

    Phases are on the log's clock; when none of them meets the log's span (a log re-stamped
    with an epoch clock, say) they are taken as relative to the log's first row.
    """
    if not robot_log.phases:
        return [("run", float(log_clock[0]), float(log_clock[-1]) + 1e-9)]
    t = robot_log.table["t"].to_numpy(dtype=float)
    shift = 0.0
    if all(ph.end_s <= t[0] or ph.start_s >= t[-1] for ph in robot_log.phases):
        shift = float(t[0])
        warnings.append("the phases in meta.json do not meet the log's clock; they are taken as "
                        "relative to the log's first row")
    out = []
    for i, ph in enumerate(robot_log.phases):
        last = i == len(robot_log.phases) - 1
        out.append((ph.name, ph.start_s + shift, ph.end_s + shift + (1e-9 if last else 0.0)))
    return out


def _search_summary(search: OffsetSearch | None, curve: pd.DataFrame, opts: AlignOptions,
                    fit: JointFit) -> dict[str, Any]:
    out: dict[str, Any] = {"method": "fixed" if search is None else
                           "speed cross-correlation over every overlap, then joint robust fit",
                           "step_s": opts.search_step_s, "smoothing_s": opts.smoothing_s}
    if search is not None:
        out["candidates"] = [{"log_start_video_s": s, "correlation": r}
                             for s, r in search.candidates]
        out["correlation_peak"] = search.candidates[0][1]
    if len(curve):
        i = int(np.argmin(curve["rms_m"].to_numpy()))
        out["spatial_minimum_log_start_video_s"] = float(curve["log_start_video_s"].iloc[i])
        out["spatial_minimum_rms_m"] = float(curve["rms_m"].iloc[i])
        out["spatial_minimum_minus_estimate_s"] = float(curve["log_start_video_s"].iloc[i]
                                                        - fit.log_start_video_s)
    return out


def _uncertainty(fit: JointFit) -> dict[str, Any]:
    s = fit.sigma
    out: dict[str, Any] = {
        "method": "Gauss-Newton covariance of the robust fit, inflated by the residuals' "
                  "integrated autocorrelation time (1 sigma)",
        "time_offset_s": s.get("log_start_video_s", 0.0),
        "clock_drift_ppm": s.get("clock_drift_ppm", 0.0),
        "rotation_rad": s["rotation_rad"],
        "translation_m": [s["tx_m"], s["ty_m"]],
        "scale": s.get("scale", 0.0),
        "lever_arm_m": [s.get("lever_x_m", 0.0), s.get("lever_y_m", 0.0)],
        "autocorrelation_time_rows": fit.autocorrelation_time,
    }
    return out


def _jsonable(value: Any) -> Any:
    """Plain JSON types; a non-finite number (a metric undefined on too short a phase) becomes
    null, since NaN is not JSON and strict readers refuse it."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if np.isfinite(value) else None
    return value


__all__ = ["ALIGN_STEPS", "AlignmentResult", "AlignmentWarning", "align", "align_files",
           "align_steps"]
