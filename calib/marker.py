"""The default plane of the robot's marker: the height of its LED above the floor.

One named value for every default that means "the LED's plane": the simulator's LED, the
tracker's marker plane, the renderer's aim point, and the plane on which a calibration reports
its predicted position error.  docs/design.md: the LED rides about 0.3 m above the floor, and
rays must be intersected with that plane (a floor homography alone is ~11 % wrong in scale).
"""

from __future__ import annotations

#: Height of the robot's LED above the floor (m), the default wherever a marker's plane is needed.
LED_HEIGHT_M = 0.30
