"""A companion declared in marker.json is known to the marker tracker from the first frame."""

from __future__ import annotations

import numpy as np
from helpers import synthetic

from vass.markers import marker_set_from_dict
from vass.tracking.marker_tracker import MarkerTracker, MarkerTrackerConfig
from vass.tracking.tracker import TrackerConfig

PX_PER_M = 222.0  # the synthetic camera's scale on the lights' plane (tests/markers)


def test_a_declared_companion_is_each_lights_companion_from_the_start():
    markers = marker_set_from_dict({"robots": [{
        "name": "a", "lights": [{"colour": "red", "x": 0.125, "y": 0.0, "z": 0.3},
                                {"colour": "blue", "x": -0.125, "y": 0.0, "z": 0.3}],
        "companions": [{"x": 0.110, "y": 0.010, "z": 0.3}]}]})
    tracker = MarkerTracker(markers, synthetic.camera(640, 360, focal=600.0), TrackerConfig(),
                            MarkerTrackerConfig(), PX_PER_M, (640, 360))
    front, rear = (light.companions for light in tracker.lights)
    near = np.hypot(0.015, 0.010) * PX_PER_M  # 4.0 px from the red light
    far = np.hypot(0.235, 0.010) * PX_PER_M
    assert front.is_companion(near) and not front.is_companion(near + 2.0)
    assert rear.is_companion(far) and not rear.is_companion(near)
