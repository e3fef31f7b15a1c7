"""Align a camera track with a robot log, and measure the log against it.

:func:`align` is the contract's ``vass.align(track, log, ...)``: it finds the time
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

import dataclasses
import os
import warnings as _warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from vass.alignment.fit import JointFitOptions, fit_joint, log_times
from vass.alignment.interpolation import LogTrajectory
from vass.alignment.measure import DEFAULT_NOISE_M, measure
from vass.alignment.odometry_model import RigidLog, SkidSteerOdometry
from vass.alignment.options import AlignOptions
from vass.alignment.reliability import ReliabilityInputs, assess, robust_sigma
from vass.alignment.report import alignment_report, search_summary, uncertainty_summary
from vass.alignment.selection import (
    MIN_ROWS,
    bic_by_model,
    candidate_models,
    check_length_units,
    search_log_start,
    spatial_residual_curve,
)
from vass.alignment.time_offset import OffsetSearch
from vass.formats.track_csv import has_heading, measured_heading_rows, read_track
from vass.logs import RobotLog, as_robot_log
from vass.logs.heading_units import heading_consistency
from vass_base.errors import InputError, VassWarning


class AlignmentWarning(VassWarning):
    """Something the user should know about an alignment that was nevertheless made (also in
    ``alignment.json``'s ``warnings`` and :attr:`AlignmentResult.warnings`)."""


#: The bag of the camera's ground truth, by format.
BAG_NAMES = {"ros2": "camera_ground_truth", "ros1": "camera_ground_truth.bag"}
#: Every entry a report folder may hold; a new report replaces them all (a figure of an earlier
#: run is not left beside new numbers).
REPORT_ENTRIES = ("alignment.json", "aligned.csv", "camera.tum", "log_aligned.tum",
                  *BAG_NAMES.values(), "xy.png", "errors.png", "offset_search.png",
                  "histograms.png", "heading.png")


@dataclass(frozen=True)
class AlignmentResult:
    """What :func:`align` found.  Attribute names follow ``alignment.json`` (docs/design.md).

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
    log
        The robot log as read (:class:`~vass.logs.RobotLog`: its table in m, rad, s).
    warnings
        What the user should know (units, lever arm not observable, dropped rows, ...).
    reliable, reliability_notes
        Whether the result can be trusted, and if not, why (see
        :mod:`vass.alignment.reliability`).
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
    reliable: bool = True
    reliability_notes: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """alignment.json as a dict of plain JSON types (null where a metric cannot be
        computed; :attr:`report` keeps NaN there)."""
        from vass_base.atomic import json_safe

        return json_safe(self.report)

    def write(self, out_dir: str | os.PathLike[str], *, figures: bool = True,
              bag_format: str | None = "ros2") -> Path:
        """Write the report folder as ``vass align`` does (:func:`write_alignment_report`:
        ``alignment.json``, ``aligned.csv``, the TUM files, the bag, the figures), whole or
        not at all.

        Parameters
        ----------
        out_dir
            Report folder (created if needed).
        figures
            Draw the figures.
        bag_format
            ``"ros2"``, ``"ros1"`` or None.
        """
        return write_alignment_report(self, out_dir, figures=figures, bag_format=bag_format)


#: Keywords of :func:`align` that say how to read the log and the track (not the fit's).
LOG_KEYWORDS = ("topic", "columns", "units", "angle_units", "meta", "robot")

#: The steps of :func:`align`, in order (the progress bar's).
ALIGN_STEPS = ("read", "search", "fit", "metrics")


def align(track: Any, log: Any, *, topic: str | None = None,
          columns: dict[str, str] | str | None = None, units: str = "m",
          angle_units: str = "auto", meta: Any = None, robot: str | None = None,
          options: AlignOptions | None = None, time_offset_s: float | None = None,
          fit_drift: bool | None = None, fit_scale: bool | None = None,
          lever_arm: tuple[float, float] | None = None, odometry_model: str | None = None,
          robust: bool | None = None, progress: bool = False) -> AlignmentResult:
    """Align a camera track with a robot log (the contract's ``vass.align``).

    Parameters
    ----------
    track
        What :func:`vass.track` returned (a :class:`~vass.tracking.result.TrackResult`), or a
        ``track.csv`` path or DataFrame (columns of track.csv; ``t`` on the video clock).
    log
        Log path (csv, mat, bag), DataFrame, simulator result or :class:`RobotLog`.
    topic, columns, units, angle_units, meta
        How to read the log (see :func:`vass.logs.read_log`).
    robot
        For a track of several robots (a marker file's ``robot`` column): the robot whose rows
        to align; None for a track of one robot.
    options
        Every alignment setting (:class:`~vass.alignment.options.AlignOptions`); the five
        below, when given, replace its own.  None: the defaults.
    time_offset_s
        Fix the offset (video time = log time + offset, s) instead of searching for it; None:
        ``options``' (searched by default).
    fit_drift
        Also estimate a clock drift (ppm); None: ``options``' (off by default).
    fit_scale
        Sim(2) instead of SE(2); None: ``options``' (off by default).
    lever_arm
        Fix the LED's offset from the log's point, robot frame (m); None: ``options``'
        (estimated by default).
    odometry_model
        ``"skid"``, ``"rigid"`` or ``"auto"``; None: ``options``' (``"auto"`` by default).
    robust
        Huber pass after least squares; None: ``options``' (on by default).
    progress
        Show a progress bar of the steps on stderr (when it is a terminal).

    Returns
    -------
    AlignmentResult
        The fields of ``alignment.json``; ``.write(folder)`` writes the report folder of
        ``vass align``.

    Raises
    ------
    InputError
        Unreadable inputs, no overlap, no match between the motions, a unit mistake, bad
        options.

    Notes
    -----
    A marker track (``theta``: the robot's heading) gives ``x, y`` at the log's own point: the
    lever arm is zero by construction and is not estimated (unless ``lever_arm`` is given), and
    the headings it measured (``heading_flag`` ok or swap_repaired, with their
    ``sigma_theta``) enter the fit.
    """
    opts = resolved_options(options, time_offset_s=time_offset_s, fit_drift=fit_drift,
                            fit_scale=fit_scale, lever_arm=lever_arm,
                            odometry_model=odometry_model, robust=robust)
    with _step_bar(ALIGN_STEPS, progress) as step:
        return align_steps(track, log, step, topic=topic, columns=columns, units=units,
                           angle_units=angle_units, meta=meta, robot=robot, options=opts)


def resolved_options(options: AlignOptions | None, **values: Any) -> AlignOptions:
    """``options`` (default: :class:`AlignOptions`'s defaults) with the ``values`` given (not
    None) in place of its own."""
    given = {name: value for name, value in values.items() if value is not None}
    base = options if options is not None else AlignOptions()
    if not isinstance(base, AlignOptions):
        raise TypeError(f"options must be an AlignOptions, not {type(base).__name__}")
    return dataclasses.replace(base, **given) if given else base


@contextmanager
def _step_bar(steps: tuple[str, ...], progress: bool) -> Iterator[Callable[[str], None]]:
    """A progress display over named steps (a bar on a terminal, plain lines in a log file);
    yields the function to call as each step starts."""
    from vass_base.progress import progress_bar

    with progress_bar(len(steps), "align", "step", enabled=progress, leave=False) as bar:
        def step(name: str) -> None:
            bar.set_postfix_str(name)
            if name != steps[0]:
                bar.update(1)

        yield step
        bar.update(1)


def align_steps(track: Any, log: Any, step: Callable[[str], None], *, topic: str | None = None,
                columns: dict[str, str] | str | None = None, units: str = "m",
                angle_units: str = "auto", meta: Any = None, robot: str | None = None,
                options: AlignOptions | None = None) -> AlignmentResult:
    """:func:`align`, calling ``step(name)`` as each of :data:`ALIGN_STEPS` starts (for a
    caller's own progress display).

    Parameters
    ----------
    track, log
        As for :func:`align`.
    step
        Called with the name of each step as it starts.
    topic, columns, units, angle_units, meta
        How to read the log (see :func:`vass.logs.read_log`).
    robot
        The robot of a track of several (see :func:`align`).
    options
        The alignment's settings (None: the defaults).
    """
    opts = resolved_options(options)
    step("read")
    table = read_track(getattr(track, "table", track), robot=robot)  # a TrackResult's table
    marker_track = has_heading(table)
    robot_log = as_robot_log(log, topic=topic, columns=columns, units=units, meta=meta,
                             angle_units=angle_units)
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
    # a marker track's x, y is the log's own point: no lever arm to estimate (a free one would
    # only trade against the translation and the heading model)
    fit_opts = JointFitOptions(fit_drift=opts.fit_drift, fit_scale=opts.fit_scale,
                               fit_lever=(opts.estimate_lever_arm and opts.lever_arm is None
                                          and not marker_track),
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
        search, start = search_log_start(cam_t, cam_xy, trajectory, weights, fit_opts, opts)
        covered = trajectory.covered(log_times(cam_t, start, 0.0), margin=0.05)

    length_scale = check_length_units(cam_t[covered], cam_xy[covered], weights[covered], trajectory,
                                start, fit_opts, opts, warnings)
    if fit_opts.fit_lever and trajectory.heading is None:
        fit_opts = JointFitOptions(**{**fit_opts.__dict__, "fit_lever": False})
    if fit_opts.fit_lever:  # (never for a marker track)
        _, theta = trajectory.at(log_times(cam_t[covered], start, 0.0))
        if np.ptp(theta) < opts.min_heading_span_rad:
            warnings.append(f"the robot turns by only {np.degrees(np.ptp(theta)):.0f} deg in the "
                            "overlap, too little to tell the LED's lever arm from a translation; "
                            "it is taken as zero (give it: lever_arm)")
            fit_opts = JointFitOptions(**{**fit_opts.__dict__, "fit_lever": False})

    step("fit")
    candidates = candidate_models(trajectory, robot_log, opts, warnings)
    fits = [fit_joint(cam_t[covered], cam_xy[covered], weights[covered], model, start,
                      fit_opts, noise_scale_m=noise_scale) for model in candidates]
    selection = bic_by_model(fits)
    chosen = int(np.argmin(list(selection.values())))
    log_model, fit = candidates[chosen], fits[chosen]
    measured = measured_heading(table, rows, covered)
    start_heading_offset = float("nan")
    if measured is not None and trajectory.heading is not None:
        agrees, offset = heading_agrees(fit, log_model, cam_t[covered], *measured,
                                        opts.drift_end_window_s)
        start_heading_offset = offset
        if agrees:  # the marker's heading pins the odometry's frame and its heading model
            log_model = with_measured_heading(log_model, opts)
            fit = fit_joint(cam_t[covered], cam_xy[covered], weights[covered], log_model, start,
                            fit_opts, noise_scale_m=noise_scale, camera_theta=measured[0],
                            theta_sigma=measured[1])
        else:
            warnings.append(f"the log's heading and the marker's differ by "
                            f"{1000 * offset:.0f} mrad where the odometry has not drifted yet "
                            "(a marker mounted turned, or another heading convention): the "
                            "measured heading is not used to place the odometry's frame")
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
                         JointFitOptions(fit_scale=fit_opts.fit_scale, fit_lever=False,
                                    lever_arm=tuple(fit.lever_arm), fit_time=False,
                                    robust=fit_opts.robust),
                         drift_ppm=fit.drift_ppm)
    curve = spatial_residual_curve(cam_t, cam_xy, weights, log_model, fit, fit_opts, opts)

    step("metrics")
    metrics = measure(table, rows[final], cam_t[final], cam_xy[final], tau_all[final],
                      robot_log, log_model, fit, best, fit_opts, opts, warnings)
    report = alignment_report(metrics, fit, best, log_model, fit_opts, opts, selection)
    report["offset_search"] = search_summary(search, curve, opts, fit)
    report["uncertainty"] = uncertainty_summary(fit)
    residual_sigma = robust_sigma(fit.residuals)
    reliable, notes = assess(ReliabilityInputs(
        correlation=search.candidates[0][1] if search is not None else None,
        residual_sigma_m=residual_sigma, camera_noise_m=noise_scale,
        offset_sigma_s=fit.sigma.get("log_start_video_s", 0.0),
        frame_period_s=float(np.median(np.diff(table["t"].to_numpy(dtype=float)))),
        scale=length_scale, scale_fitted=fit_opts.fit_scale,
        heading_consistency=heading_consistency(data["t"].to_numpy(float),
                                                data[["x", "y"]].to_numpy(float),
                                                data["theta"].to_numpy(float))
        if robot_log.has_heading else float("nan"),
        outlier_share=metrics.rows["outliers"] / max(metrics.rows["used"], 1),
        heading_offset_rad=start_heading_offset))
    report["reliable"] = reliable
    report["reliability_notes"] = notes
    report["fit_residual_sigma_m"] = residual_sigma
    report["camera_noise_m"] = noise_scale
    report["warnings"] = list(dict.fromkeys(warnings))
    report["inputs"] = {"track": str(track) if not isinstance(track, pd.DataFrame)
                        else "DataFrame", "log": robot_log.source, "options": opts.__dict__}
    ate = metrics.ate["rmse_m"]
    spread = float(np.sqrt(np.mean(np.sum((cam_xy[final] - cam_xy[final].mean(axis=0)) ** 2,
                                          axis=1))))
    _check_match(ate, spread, opts)
    for text in report["warnings"]:  # the one warning channel; the report keeps them too
        _warnings.warn(text, AlignmentWarning, stacklevel=3)
    return AlignmentResult(
        time_offset_s=report["time_offset_s"], clock_drift_ppm=report["clock_drift_ppm"],
        rotation_rad=report["rotation_rad"], translation_m=tuple(report["translation_m"]),
        scale=report["scale"], lever_arm_m=tuple(report["lever_arm_m"]),
        ate_rmse_m=ate, ate_max_m=metrics.ate["max_m"],
        rpe_rmse_m=metrics.rpe_headline["rmse_m"],
        odometry_drift_end_m=metrics.drift_end_m, cycles=metrics.cycles, report=report,
        aligned=metrics.aligned, search=search, spatial_curve=curve, log=robot_log,
        warnings=tuple(report["warnings"]), reliable=reliable, reliability_notes=tuple(notes))


def _check_match(ate: float, spread: float, opts: AlignOptions) -> None:
    """Refuse a log whose best alignment leaves its path far from the camera's.

    Within the path's own spread the distance is a figure a user can weigh ("198 mm RMS over
    537 mm"); beyond it the fit has matched nothing -- a log of another run or robot, a log
    whose clock or columns are not what they seem, a fit that ran off -- and its RMS (hundreds
    of metres, once) says nothing but that: the message says so instead of the number.
    """
    if spread > 0 and not (np.isfinite(ate) and ate <= opts.max_relative_residual * spread):
        if np.isfinite(ate) and ate <= spread:
            raise InputError(f"the log does not match the video: after the best alignment the "
                             f"LED paths differ by {ate * 1000:.0f} mm RMS over a path of "
                             f"{spread * 1000:.0f} mm RMS spread; check that both record the "
                             "same run and that they overlap in time (or give the time offset)")
        raise InputError("the log does not match the video: no alignment brings the log's path "
                         "onto the camera's (the best one leaves them further apart than the "
                         "camera's path is wide, so the fit matched nothing); check that both "
                         "record the same run and robot, that the log's columns and clock are "
                         "what they seem, and that they overlap in time (or give the time "
                         "offset)")


def align_files(track_csv: str | os.PathLike[str], log_path: Any, out_dir: str | os.PathLike[str],
                *, topic: str | None = None, columns: dict[str, str] | str | None = None,
                units: str = "m", angle_units: str = "auto", meta: Any = None,
                robot: str | None = None, options: AlignOptions | None = None,
                figures: bool = True, bag_format: str | None = "ros2",
                progress: bool = False) -> AlignmentResult:
    """Align ``track_csv`` with the log and write the report folder.

    Writes ``alignment.json``, ``aligned.csv``, ``camera.tum``, ``log_aligned.tum``, the camera
    ground truth as a ROS bag (``camera_ground_truth/`` for ROS 2, ``camera_ground_truth.bag``
    for ROS 1, none when ``bag_format`` is None) and, with ``figures``, the PNGs of
    :mod:`vass.figures`.  The folder is complete and consistent or not there: it is built
    aside and moved into place when every file is written, replacing every report entry of an
    earlier run (see :data:`REPORT_ENTRIES`; the user's other files in it are left alone).  An
    output that would overwrite an input is refused before any work.

    Parameters
    ----------
    track_csv, log_path
        Inputs, as for :func:`align`.
    out_dir
        Report folder (created if needed).
    topic, columns, units, angle_units, meta, robot
        As for :func:`align`.
    options
        The alignment's settings (:class:`AlignOptions`; None: the defaults).
    figures
        Draw the figures.
    bag_format
        ``"ros2"``, ``"ros1"`` or None.
    progress
        Show a progress bar of the steps on stderr (when it is a terminal).
    """
    from vass_base.paths import check_outputs, files_inside, same_file

    if bag_format not in (None, "ros1", "ros2"):
        raise InputError(f"unknown bag format {bag_format!r}; use ros2, ros1 or none")
    inputs = {"the track": None if isinstance(track_csv, pd.DataFrame) else track_csv,
              "the log": log_path if isinstance(log_path, (str, os.PathLike)) else None,
              "the meta file": meta if isinstance(meta, (str, os.PathLike)) else None}
    check_outputs(inputs, files_inside(out_dir, REPORT_ENTRIES))
    for role, path in inputs.items():
        if path is not None and same_file(path, out_dir):
            raise InputError(f"the report folder {str(out_dir)!r} is {role}; choose another "
                             "output folder")
    steps = ALIGN_STEPS + ("export",) + (("figures",) if figures else ())
    with _step_bar(steps, progress) as step:
        result = align_steps(track_csv, log_path, step, topic=topic, columns=columns,
                             units=units, angle_units=angle_units, meta=meta, robot=robot,
                             options=options)
        from vass.alignment.upstream import with_track_reliability

        result = with_track_reliability(result, track_csv)
        write_alignment_report(result, out_dir, figures=figures, bag_format=bag_format, step=step)
    return result


def write_alignment_report(result: AlignmentResult, out_dir: str | os.PathLike[str], *,
                 figures: bool = True, bag_format: str | None = "ros2",
                 step: Callable[[str], None] | None = None) -> Path:
    """Write an alignment's report folder (see :func:`align_files`), whole or not at all.

    Parameters
    ----------
    result
        What :func:`align` returned.
    out_dir
        Report folder (created if needed).
    figures
        Draw the figures.
    bag_format
        ``"ros2"``, ``"ros1"`` or None.
    step
        Called with ``"export"`` and ``"figures"`` as they start (for a progress display).
    """
    from vass.formats import write_aligned_csv, write_ground_truth_bag, write_tum
    from vass_base.atomic import staged_folder, write_json_atomic

    if bag_format not in (None, "ros1", "ros2"):
        raise InputError(f"unknown bag format {bag_format!r}; use ros2, ros1 or none")
    step = step or (lambda name: None)
    step("export")
    aligned = result.aligned
    # the folder is built aside and moved into place whole: a failure (a full disk, Ctrl-C)
    # leaves the previous report as it was, or no folder, never a mix of the two
    with staged_folder(out_dir, REPORT_ENTRIES) as out:
        write_json_atomic(result.report, out / "alignment.json")
        write_aligned_csv(aligned, out / "aligned.csv")
        # a marker track's heading is the camera's orientation (identity for a single LED)
        write_tum(aligned["t"].to_numpy(), aligned[["camera_x", "camera_y"]].to_numpy(),
                  out / "camera.tum", yaw=aligned["camera_theta"].to_numpy()
                  if "camera_theta" in aligned.columns else None)
        write_tum(aligned["t"].to_numpy(), aligned[["log_led_x", "log_led_y"]].to_numpy(),
                  out / "log_aligned.tum", yaw=aligned["log_heading"].to_numpy())
        if bag_format is not None:
            write_ground_truth_bag(aligned, out / BAG_NAMES[bag_format], fmt=bag_format,
                                   time_offset_s=result.time_offset_s,
                                   clock_drift_ppm=result.clock_drift_ppm,
                                   log_t0=result.log.table["t"].iloc[0])
        if figures:
            step("figures")
            from vass.figures import write_alignment_figures

            write_alignment_figures(result, out)
    return Path(out_dir)


#: Heading disagreement at the start (rad) beyond which the marker's heading is not trusted to
#: be the robot's, as a multiple of its standard deviation.
HEADING_AGREEMENT_SIGMAS = 3.0


def measured_heading(table: pd.DataFrame, rows: np.ndarray, covered: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray] | None:
    """The camera's measured heading and its sigma (rad) of the covered rows, when the track
    measures one (a two-light marker; only ``heading_flag`` ok or swap_repaired, see
    :func:`vass.formats.track_csv.measured_heading_rows`); None otherwise.

    Parameters
    ----------
    table
        The track (``read_track``'s table).
    rows
        Indices of its usable rows.
    covered
        Which of those the log covers.
    """
    theta, sigma = measured_heading_rows(table)
    theta, sigma = theta[rows][covered], sigma[rows][covered]
    if not np.isfinite(theta).any():
        return None
    return theta, sigma


def with_measured_heading(log_model: RigidLog | SkidSteerOdometry, opts: AlignOptions
                          ) -> RigidLog | SkidSteerOdometry:
    """The skid model for a fit with a measured heading: heading knots every
    ``opts.measured_heading_knot_s`` and the distance random walk's every
    ``opts.distance_knot_s`` (see :class:`AlignOptions`); the rigid model as it is."""
    if not isinstance(log_model, SkidSteerOdometry):
        return log_model
    return dataclasses.replace(log_model, heading_knot_s=opts.measured_heading_knot_s,
                               distance_knot_s=opts.distance_knot_s,
                               distance_walk_m_per_sqrt_s=opts.distance_walk_m_per_sqrt_s)


def heading_agrees(fit: Any, log_model: Any, video_t: np.ndarray, camera_theta: np.ndarray,
                   theta_sigma: np.ndarray, window_s: float) -> tuple[bool, float]:
    """Whether the marker's heading agrees with the log's, placed by a fit of positions alone,
    where the odometry has not drifted yet (the first ``window_s`` of the overlap), within
    :data:`HEADING_AGREEMENT_SIGMAS` of its sigma; and the difference there (rad).

    Parameters
    ----------
    fit, log_model
        The positions-only joint fit and the log model it chose.
    video_t
        (N,) the rows' video times (s).
    camera_theta, theta_sigma
        (N,) the camera's heading and its sigma (rad).
    window_s
        Length of the start window (s).
    """
    from vass.metrics import heading_offset

    tau = log_times(video_t, fit.log_start_video_s, fit.drift_ppm)
    state = log_model.evaluate(tau, np.array(list(fit.odometry_parameters.values())))
    start = np.isfinite(camera_theta) & (video_t <= video_t[np.isfinite(camera_theta)][0]
                                         + window_s)
    if start.sum() < 3 or state.theta is None:
        return False, float("nan")
    offset = heading_offset(camera_theta[start], state.theta[start] + fit.transform.rotation)
    noise = float(np.nanmedian(theta_sigma[start])) if np.isfinite(theta_sigma).any() else 0.0
    sigma = float(np.hypot(noise / np.sqrt(start.sum()), fit.sigma.get("rotation_rad", 0.0)))
    return abs(offset) <= HEADING_AGREEMENT_SIGMAS * max(sigma, 1e-6), offset


__all__ = ["ALIGN_STEPS", "AlignmentResult", "AlignmentWarning", "align", "align_files",
           "align_steps", "heading_agrees", "measured_heading", "write_alignment_report"]
