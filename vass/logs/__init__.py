"""Robot log readers: the contract's ``log.csv`` (``--columns`` maps other names), MATLAB
``.mat``, ROS 1 ``.bag`` and ROS 2 bags (``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped``),
all returning a validated :class:`RobotLog` (the camera track is read in :mod:`vass.formats`).

Log times may be on any clock (epoch seconds from a bag, zero at power-on from a CSV); the
alignment finds the offset to the video's clock.
"""

from vass.logs.model import KNOWN_COLUMNS, REQUIRED_COLUMNS, Phase, RobotLog
from vass.logs.read import ANGLE_UNITS, UNITS, as_robot_log, phases_from_meta, read_log
from vass.logs.tables import parse_column_map
from vass.logs.validate import validate_log_table

__all__ = ["ANGLE_UNITS", "KNOWN_COLUMNS", "REQUIRED_COLUMNS", "Phase", "RobotLog", "UNITS",
           "as_robot_log", "parse_column_map", "phases_from_meta", "read_log",
           "validate_log_table"]
