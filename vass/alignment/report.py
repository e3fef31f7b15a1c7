"""``alignment.json`` from what the alignment found: the fit (time mapping, frames, lever arm,
model), the metrics and the offset search.  NaN stays NaN here; the file's writer
(:func:`vass_base.atomic.write_json_atomic`) turns it into null."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from vass.alignment.fit import JointFit, JointFitOptions
from vass.alignment.measure import AlignmentMetrics
from vass.alignment.odometry_model import RigidLog, SkidSteerOdometry
from vass.alignment.options import AlignOptions
from vass.alignment.time_offset import OffsetSearch
from vass.metrics import heading_error_statistics

SCHEMA = "vass-alignment"
SCHEMA_VERSION = 1


def alignment_report(metrics: AlignmentMetrics, fit: JointFit, best: JointFit,
                     log_model: RigidLog | SkidSteerOdometry, fit_opts: JointFitOptions,
                     opts: AlignOptions, selection: dict[str, float]) -> dict[str, Any]:
    """The fields of ``alignment.json`` that the fit and the metrics give (docs/design.md, "Files");
    the search, the uncertainty summary, the reliability and the inputs are added by
    :func:`vass.alignment.align_log.align_steps`."""
    uncertainty = fit.sigma
    trajectory = log_model.trajectory
    tr = best.transform
    odo = fit.transform
    ate = metrics.ate
    drift_end = metrics.drift_end_xy_m
    drift_sigma = metrics.drift_end_cov
    return {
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
        "lever_arm_m": [float(v) for v in fit.lever_arm],
        "lever_arm_fitted": "lever_x_m" in uncertainty,
        "ate_rmse_m": ate["rmse_m"], "ate_mean_m": ate["mean_m"],
        "ate_median_m": ate["median_m"], "ate_std_m": ate["std_m"], "ate_max_m": ate["max_m"],
        "rpe_rmse_m": metrics.rpe_headline["rmse_m"],
        "rpe_window": {"kind": "distance", "size_m": opts.rpe_window_m},
        "rpe": {"distance_m": metrics.rpe_distance, "time_s": metrics.rpe_time},
        "odometry_drift_end_m": float(np.hypot(*drift_end)),
        "odometry_drift_end_xy_m": [float(v) for v in drift_end],
        "odometry_drift_end_sigma_m": float(np.sqrt(np.trace(drift_sigma))),
        "odometry_drift_end_sigma_xy_m": [float(v) for v in np.sqrt(np.diag(drift_sigma))],
        "odometry_drift_end_time_s": metrics.drift_end_time_s,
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
        "cycles": metrics.cycles,
        "tracking_error": metrics.tracking_error,
        "chattering": metrics.chattering,
        "rows": metrics.rows,
        "overlap": metrics.overlap,
        "huber_threshold_m": fit.huber_threshold_m,
        "residual_autocorrelation_rows": fit.autocorrelation_time,
        **_heading_fields(metrics),
    }


def _heading_fields(metrics: AlignmentMetrics) -> dict[str, Any]:
    """With a track that measures the heading: the constant angle between the log's heading and
    the camera's, and the odometry's heading error over time and at the end (docs/design.md);
    nothing otherwise."""
    heading = metrics.heading
    if heading is None:
        return {}
    return {"heading_offset_rad": heading.offset_rad,
            "heading_offset_sigma_rad": heading.offset_sigma_rad,
            "heading_rows": {"measured": int(heading.measured.sum()),
                             "not_measured": int((~heading.measured).sum())},
            "odometry_heading_error": {**heading_error_statistics(heading.error),
                                       "end_rad": heading.end_rad,
                                       "end_sigma_rad": heading.end_sigma_rad,
                                       "frame": "log heading in the odometry's own frame minus "
                                                "the camera's (rad)"},
            "heading_ate": {**heading.best_fit,
                            "rmse_deg": float(np.degrees(heading.best_fit["rmse_rad"])),
                            "frame": "log heading in the best-fit (ATE) frame minus the "
                                     "camera's measured one (rad)"},
            "rpe_rotation": {"distance_m": heading.rpe_distance, "time_s": heading.rpe_time,
                             "definition": "log heading change minus the camera's over each "
                                           "window (rad, wrapped; measured headings)"},
            "pose_ape": {**heading.pose_ape,
                         "definition": "evo's APE of log_aligned.tum against camera.tum with no "
                                       "alignment: E = inv(camera) log; translation |t_E| (m), "
                                       "angle of R_E (rad, angle_rad), ||R_E - I|| "
                                       "(rotation_part), ||E - I|| (full)"}}


def search_summary(search: OffsetSearch | None, curve: pd.DataFrame, opts: AlignOptions,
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


def uncertainty_summary(fit: JointFit) -> dict[str, Any]:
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
