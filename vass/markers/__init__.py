"""Multi-light markers: the marker file (each robot and its lights; its one reader is
:mod:`vass_base.marker_file`, shared with the renderer), a robot's pose from its lights (the one
weighted rigid fit of :mod:`vass.geometry`, with propagated sigmas), and the check of the
lights' measured spacing against the file's.  Used by the marker tracker (:mod:`vass.tracking`),
the renderer's scenes and the alignment with heading."""

from vass.markers.pose import RobotPose, pose_from_one_light, pose_track, rigid_pose
from vass_base.marker_file import (
    COLOURS,
    SIZES,
    Light,
    MarkerSet,
    RobotMarker,
    marker_set_from_dict,
    read_marker_file,
)

__all__ = ["COLOURS", "SIZES", "Light", "MarkerSet", "RobotPose", "RobotMarker",
           "marker_set_from_dict", "pose_from_one_light", "pose_track", "read_marker_file",
           "rigid_pose"]
