"""Multi-light markers: the marker file (each robot and its lights) and a robot's pose from its
lights.  The foundation of pose and several-robot tracking (issue 13); the tracker, the
renderer and the alignment do not use it yet."""

from vass.markers.marker_file import (
    COLOURS,
    SIZES,
    Light,
    MarkerSet,
    RobotMarker,
    marker_set_from_dict,
    read_marker_file,
)
from vass.markers.pose import Pose, pose_from_one_light, pose_track, rigid_pose

__all__ = ["COLOURS", "SIZES", "Light", "MarkerSet", "Pose", "RobotMarker",
           "marker_set_from_dict", "pose_from_one_light", "pose_track", "read_marker_file",
           "rigid_pose"]
