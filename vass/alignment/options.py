"""Settings of the alignment, with their defaults and why."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from vass.alignment.odometry_model import ODOMETRY_MODELS
from vass_base.errors import InputError

#: Shortest overlap the offset search may be asked to consider (s): over less than a second the
#: robot's speed hardly changes (0.2 m/s^2 at most), and any offset matches.
MIN_OVERLAP_S = 1.0


@dataclass(frozen=True)
class AlignOptions:
    """How :func:`vass.alignment.align_log.align` aligns a track with a log.

    Parameters
    ----------
    time_offset_s
        Fix the offset (video time = log time + offset, s) instead of searching for it.
    fit_drift
        Also estimate a clock drift (ppm).  Off by default: a GoPro's and a robot's crystals
        differ by ~10-50 ppm, 0.8-4 ms over a 75 s run, so for short runs the offset alone is
        within the 2 ms target; turn it on for long runs.
    fit_scale
        Sim(2) instead of SE(2) (a log whose lengths are off by a factor, e.g. a wrong wheel
        radius).
    lever_arm
        Fix the LED's offset from the log's reference point, robot frame (m); default: estimate
        it (when the log has headings and the robot turns by at least ``min_heading_span_rad``).
    estimate_lever_arm
        Estimate the lever arm at all (False: use ``lever_arm`` or zero).
    robust
        Huber pass after least squares (outliers such as reflections get bounded influence).
    search_step_s
        Grid step of the coarse offset search (s); the peak is refined below it.
    smoothing_s
        Gaussian smoothing of both speed profiles (s): the camera's ~0.5 mm noise differentiated
        at 30 fps is ~20 mm/s of speed noise; 0.15 s brings it to ~1 mm/s while keeping the
        0.2 m/s^2 accelerations (a 0.15 s blur shifts no peak, it is applied to both profiles).
    min_overlap_s
        Shortest overlap the search considers (s); default half the shorter recording, at least
        2 s (short overlaps correlate by chance).
    min_correlation
        Best speed correlation below which the log is declared not to match the video.
    max_relative_residual
        ATE RMSE over the RMS spread of the camera path above which the log is declared not to
        be the same run (odometry drift of a few per cent of the path stays far below).
    min_heading_span_rad
        Least heading change over the fitted rows for the lever arm to be estimated (rad); a
        robot driving straight cannot tell a lever arm from a translation.
    odometry_model
        ``skid``: the log is wheel odometry of a skid-steered base, whose distance scale,
        yaw-rate scale, lateral slip and heading random walk are estimated with the rest (see
        :mod:`vass.alignment.odometry_model`); ``rigid``: the log is taken as it is (motion
        capture, a truth-fed log); ``auto`` (default): fit both and keep the one with the lower
        Bayesian information criterion -- on a log without drift the skid model's 19 extra
        parameters only fit noise, and cost ~1 mm of spurious drift.
    odometry_point_offset_m
        Distance from the point the odometry integrates (the no-slip point) forward to the log's
        point (m); default: the ``d`` of the simulator's meta.json, else 0.
    heading_knot_s
        Spacing of the skid model's heading random-walk knots (s; 0: none).  Over 5 s a heading
        random walk of ~1 mrad/sqrt(s) departs from a straight line by ~1 mrad, ~1 mm over the
        metre or so the robot covers; shorter knots would start to absorb the speed changes
        that fix the time offset.
    heading_walk_rad_per_sqrt_s
        Scale of the prior on the knots (rad/sqrt(s)): weak on purpose (a few times the
        ~1 mrad/sqrt(s) that wheel micro-slip of a twentieth of a millimetre per 10 ms gives).
    measured_heading_knot_s
        With a measured heading (a marker track), the spacing of the heading knots (s) in the
        fit that uses it.  Each second of frames measures the heading to ~0.4 mrad (2.3 mrad per
        frame at 29.97 fps), about what a ~1.2 mrad/sqrt(s) walk departs from a straight line
        over a second (q sqrt(T / 6) = 0.5 mrad): finer knots would fit noise, coarser ones
        leave the walk's bends to the positions, which are precise enough (0.3 mm) to pull the
        frame the odometry started in by mrad to absorb them.
    distance_knot_s
        With a measured heading (a marker track), spacing of the skid model's knots of the
        distance random walk (s; 0: none), as the heading's (1 s by default).  The wheels'
        micro-slip that makes the heading walk makes the distance walk too (their mean where
        the heading's is their difference, ~0.35 mm/sqrt(s) for 0.05 mm per wheel per 10 ms);
        left out, the few millimetres it adds up to over a run bend the fitted path, and
        through it the frame the odometry started in.
        Along the path it is a time shift: with positions alone it would trade against the time
        offset, so it is only modelled where the heading is measured.
    distance_walk_m_per_sqrt_s
        Scale of the prior on the distance knots' steps (m/sqrt(s)): weak on purpose, as the
        heading's is (a few times the 0.35 mm/sqrt(s) above).
    odometry_heading_walk_rad_per_sqrt_s, odometry_distance_walk_m_per_sqrt_s
        How fast wheel odometry's heading and distance random-walk (rad/sqrt(s), m/sqrt(s)):
        the process noise the skid model's knots follow only in part, carried into the fit's
        covariance (and so into every sigma it reports; see
        :func:`vass.alignment.fit.odometry_walk_covariance`).  Without it an 8 s run's drift
        sigma was 0.9 mm for errors of 2-5 mm: a walk between knots bends the fitted frame, and
        the fit's noise-only covariance did not know.  Defaults: the micro-slip of a P3-AT's
        wheels as the simulator models it (0.05 mm per wheel per 10 ms: 1.2 mrad/sqrt(s) and
        0.35 mm/sqrt(s), see ``sim/sensors.py``); set them for another robot (0: none).
    rpe_distances_m, rpe_times_s
        Windows of the relative error (m of travel, s).
    rpe_window_m
        Window of the headline ``rpe_rmse_m`` (m of travel).
    chattering_cutoff_hz
        Cut-off of the chattering's high-frequency power share (Hz).
    drift_end_window_s
        Window of the straight-line fit that gives the drift at the end (s).
    curve_halfwidth_s
        Half-width of the spatial-residual curve around the offset, for the figure (s).
    """

    time_offset_s: float | None = None
    fit_drift: bool = False
    fit_scale: bool = False
    lever_arm: tuple[float, float] | None = None
    estimate_lever_arm: bool = True
    robust: bool = True
    search_step_s: float = 0.01
    smoothing_s: float = 0.15
    min_overlap_s: float | None = None
    min_correlation: float = 0.5
    max_relative_residual: float = 0.25
    min_heading_span_rad: float = 0.5
    odometry_model: str = "auto"
    odometry_point_offset_m: float | None = None
    heading_knot_s: float = 5.0
    heading_walk_rad_per_sqrt_s: float = 3e-3
    measured_heading_knot_s: float = 1.0
    distance_knot_s: float = 1.0
    distance_walk_m_per_sqrt_s: float = 1e-3
    odometry_heading_walk_rad_per_sqrt_s: float = 1.2e-3
    odometry_distance_walk_m_per_sqrt_s: float = 0.35e-3
    rpe_distances_m: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0)
    rpe_times_s: tuple[float, ...] = (1.0, 5.0, 10.0)
    rpe_window_m: float = 1.0
    chattering_cutoff_hz: float = 5.0
    drift_end_window_s: float = 1.0
    curve_halfwidth_s: float = 0.25

    def __post_init__(self) -> None:
        if self.lever_arm is not None:
            try:
                arm = tuple(float(v) for v in self.lever_arm)
            except (TypeError, ValueError):
                arm = ()
            if len(arm) != 2 or not all(math.isfinite(v) for v in arm):
                raise InputError("the lever arm is two finite numbers, x and y in the robot "
                                 f"frame (m), not {self.lever_arm!r}")
            object.__setattr__(self, "lever_arm", arm)
        for name in ("search_step_s", "smoothing_s", "rpe_window_m", "chattering_cutoff_hz",
                     "drift_end_window_s", "curve_halfwidth_s", "heading_walk_rad_per_sqrt_s",
                     "max_relative_residual", "distance_walk_m_per_sqrt_s"):
            _check_positive(name, getattr(self, name))
        for name in ("heading_knot_s", "min_heading_span_rad", "distance_knot_s",
                     "measured_heading_knot_s", "odometry_heading_walk_rad_per_sqrt_s",
                     "odometry_distance_walk_m_per_sqrt_s"):
            _check_positive(name, getattr(self, name), allow_zero=True)
        if self.min_overlap_s is not None and not (
                isinstance(self.min_overlap_s, (int, float)) and math.isfinite(self.min_overlap_s)
                and self.min_overlap_s >= MIN_OVERLAP_S):
            raise InputError(f"the shortest overlap must be at least {MIN_OVERLAP_S:g} s (a "
                             "shorter one matches speeds by chance), not "
                             f"{self.min_overlap_s}")
        if self.odometry_point_offset_m is not None and not math.isfinite(
                self.odometry_point_offset_m):
            raise InputError(f"odometry_point_offset_m must be a finite distance (m), not "
                             f"{self.odometry_point_offset_m}")
        if self.time_offset_s is not None and not math.isfinite(self.time_offset_s):
            raise InputError(f"time_offset_s must be a finite number of seconds, not "
                             f"{self.time_offset_s}")
        if not -1.0 <= self.min_correlation <= 1.0:
            raise InputError(f"min_correlation is a correlation coefficient in [-1, 1], not "
                             f"{self.min_correlation}")
        if self.odometry_model not in ODOMETRY_MODELS:
            raise InputError(f"unknown odometry model {self.odometry_model!r}; use one of "
                             f"{', '.join(ODOMETRY_MODELS)}")
        for name in ("rpe_distances_m", "rpe_times_s"):
            values = tuple(float(v) for v in getattr(self, name))
            for value in values:
                _check_positive(name, value)
            object.__setattr__(self, name, values)

    @classmethod
    def from_kwargs(cls, options: dict[str, Any]) -> AlignOptions:
        """Build from keyword options, naming any that is unknown (``TypeError``, as Python
        does for an unknown keyword)."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise TypeError(f"unknown alignment option(s) {', '.join(unknown)}; known: "
                            f"{', '.join(sorted(known))}")
        return cls(**options)


def _check_positive(name: str, value: float, allow_zero: bool = False) -> None:
    """InputError unless ``value`` is a finite number > 0 (>= 0 with ``allow_zero``)."""
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (
        value >= 0 if allow_zero else value > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "positive"
        raise InputError(f"alignment option {name} must be {bound}, not {value!r}")
