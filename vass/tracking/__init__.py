"""LED tracking: motion model, gating and flags, timing, metric conversion, uncertainty.

:func:`track` (``vass.track``) runs the whole chain on a video and returns a
:class:`~vass.tracking.result.TrackResult` (the ``track.csv`` table, a marker track's lights,
what ``track.json`` records); the modules hold its parts as functions on arrays:

- :mod:`~vass.tracking.frame_loop` — the one frame loop and its per-frame step, for the LED and
  for marker files (``vass track``, the chunked tracker, ``vass live``);
- :mod:`~vass.tracking.light_tracker` — the one association: which spot is which light, frame
  by frame, and the flags (per light a Kalman filter, its gate and update);
- :mod:`~vass.tracking.tracker`, :mod:`~vass.tracking.marker_tracker` — its two acquisition
  policies: the single LED's (the light that moves, static lights, the steady fallback,
  companions) and a marker file's (a pattern of lights by spacing and colour);
- :mod:`~vass.tracking.track_led`, :mod:`~vass.tracking.track_markers` — the association
  behind the step for the LED and for a marker file, their rows and tables;
- :mod:`~vass.tracking.light_table` — one light's rows to times, metres and sigmas;
- :mod:`~vass.tracking.motion` — constant-velocity Kalman filter in the image;
- :mod:`~vass.tracking.timing` — capture time of a detection with one exposure for all frames;
- :mod:`~vass.tracking.frame_timing` — the read-out and each frame's own exposure, and where
  they came from (telemetry SHUT/SROT, an exposure table, the lens profile, ``calib.json``);
- :mod:`~vass.tracking.darkroom` — the "not a dark-room recording" check;
- :mod:`~vass.tracking.metric` — pixels to metres on the marker's plane, and the Jacobian;
- :mod:`~vass.tracking.uncertainty` — ``sigma_x, sigma_y`` per row;
- :mod:`~vass.tracking.interpolate` — optional gap filling, flagged ``interpolated``.
"""

from vass.formats.track_csv import TRACK_COLUMNS
from vass.tracking.flags import AMBIGUOUS, FLAGS, INTERPOLATED, MISSING, OK
from vass.tracking.result import TrackResult
from vass.tracking.track_video import (
    TrackingInterrupted,
    TrackOptions,
    TrackWarning,
    track,
)
from vass.tracking.tracker import LedTracker, TrackerConfig

__all__ = ["AMBIGUOUS", "FLAGS", "INTERPOLATED", "MISSING", "OK", "TRACK_COLUMNS",
           "LedTracker", "TrackerConfig", "TrackOptions", "TrackResult", "TrackWarning",
           "TrackingInterrupted", "track"]
