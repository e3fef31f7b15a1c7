"""Action shots: the LED's light trail and a stroboscopic composite, with overlays.

- :class:`TrailRecorder` gathers the maximum over frames and the LED every N frames while the
  video is tracked (pass it as ``recorder=`` to :func:`vass.track`);
- :func:`draw_light_trail` and :func:`draw_strobe` write the pictures (PNG, atomically), over
  the lit grid image or a dark background, with the track coloured by phase, the reference
  path(s) of a run's log (:func:`reference_from_log`, placed by :func:`read_placement`), the
  calibrated 20 cm grid and a scale bar.
"""

from vass.actionshot.background import read_background
from vass.actionshot.compose import (
    ActionShotStyle,
    draw_light_trail,
    draw_strobe,
    strobe_composite,
    trail_composite,
)
from vass.actionshot.reference import Placement, ReferencePath, read_placement, reference_from_log
from vass.actionshot.robots import draw_robot_strobe, draw_robot_trails
from vass.actionshot.trail import StrobeSample, TrailRecorder

__all__ = ["ActionShotStyle", "Placement", "ReferencePath", "StrobeSample", "TrailRecorder",
           "draw_light_trail", "draw_robot_strobe", "draw_robot_trails", "draw_strobe",
           "read_background", "read_placement", "reference_from_log", "strobe_composite",
           "trail_composite"]
