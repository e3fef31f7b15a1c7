"""``live.mcap``: the poses as a ROS 2 bag in MCAP storage, written with rosbags' rosbag2 writer.

One topic per robot, ``/vass/<robot>/pose`` (``geometry_msgs/msg/PoseStamped``, CDR), each message
logged at its publication time and stamped with its capture time (host clock).  The bag is
written in a hidden folder of the session and its ``.mcap`` file moved to ``live.mcap`` when the
session is finalised (rosbags, Foxglove and ``ros2 bag`` read a bare MCAP file).
"""

from __future__ import annotations

import shutil
from pathlib import Path

from vass.live.messages import POSE_TYPE, typestore

MCAP_NAME = "live.mcap"


def pose_topic(robot: str) -> str:
    """The bag's and Foxglove's topic of a robot's poses."""
    return f"/vass/{robot}/pose"


class McapRecorder:
    """The bag of the session's poses.

    Parameters
    ----------
    folder
        The session folder.
    robots
        The robots' names (``led`` for the LED alone).
    """

    def __init__(self, folder: Path, robots: list[str]) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = Path(folder) / MCAP_NAME
        self._bag = Path(folder) / ".live.recording"
        shutil.rmtree(self._bag, ignore_errors=True)
        self._writer = Writer(self._bag, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections = {robot: self._writer.add_connection(
            pose_topic(robot), POSE_TYPE, typestore=typestore()) for robot in robots}
        self.messages = 0

    def pose(self, robot: str, log_time_ns: int, cdr: bytes) -> None:
        """Write one CDR pose logged at ``log_time_ns`` (ns, Unix epoch)."""
        self._writer.write(self._connections[robot], int(log_time_ns), cdr)
        self.messages += 1

    def close(self) -> Path:
        """Finish the bag and move its MCAP file to ``live.mcap``."""
        self._writer.close()
        (mcap,) = self._bag.glob("*.mcap")
        mcap.replace(self.path)
        shutil.rmtree(self._bag, ignore_errors=True)
        return self.path

    def discard(self) -> None:
        """Remove the unfinished bag."""
        try:
            self._writer.close()
        except Exception:  # noqa: BLE001 - a bag that never got a message; removed below
            pass
        shutil.rmtree(self._bag, ignore_errors=True)
