"""Trajectory metrics on arrays: ATE statistics, relative error over distance and time windows,
odometry drift, tracking error camera vs logged, chattering of commands.

No I/O; the alignment pipeline composes them into alignment.json.
"""

from vass.metrics.ate import error_statistics
from vass.metrics.drift import drift_series, end_value
from vass.metrics.heading import (
    heading_error_statistics,
    heading_offset,
    pose_error_statistics,
    pose_errors,
    relative_rotation_errors,
    rotation_rpe_statistics,
    wrap_angle,
)
from vass.metrics.rpe import relative_errors, rpe_statistics, travelled_distance, window_pairs
from vass.metrics.tracking import compare_tracking, tracking_errors
from vass_base.chattering import chattering, high_frequency_share, total_variation_rate

__all__ = ["chattering", "compare_tracking", "drift_series", "end_value", "error_statistics",
           "heading_error_statistics", "heading_offset", "high_frequency_share",
           "pose_error_statistics", "pose_errors", "relative_errors",
           "relative_rotation_errors", "rotation_rpe_statistics", "rpe_statistics",
           "total_variation_rate",
           "tracking_errors", "travelled_distance", "window_pairs", "wrap_angle"]
