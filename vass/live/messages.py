"""Poses as ROS 2 messages, CDR-encoded with rosbags' type store (no ROS installation).

Every pose is a ``geometry_msgs/msg/PoseStamped`` in the floor frame (``frame_id`` ``floor``: x
along a grid line, z up, m), stamped with its capture time on the host's clock; an LED alone has
the identity orientation, a robot its heading as a rotation about z.
"""

from __future__ import annotations

import math
from functools import lru_cache

#: ``frame_id`` of every pose: the calibration's floor frame.
FRAME_ID = "floor"
POSE_TYPE = "geometry_msgs/msg/PoseStamped"


@lru_cache(maxsize=1)
def typestore():
    """The ROS 2 Humble type store (the message definitions ROS 2 systems share)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def pose_stamped(stamp: float, x: float, y: float, z: float, yaw: float | None):
    """A ``PoseStamped`` message object.

    Parameters
    ----------
    stamp
        Capture time, host clock (s, Unix epoch).
    x, y, z
        Position in the floor frame (m).
    yaw
        Heading about z (rad); None: identity orientation.
    """
    store = typestore()
    types = store.types
    sec = math.floor(stamp)
    nanosec = min(int(round((stamp - sec) * 1e9)), 999_999_999)
    half = 0.5 * yaw if yaw is not None and math.isfinite(yaw) else 0.0
    return types[POSE_TYPE](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=int(sec), nanosec=nanosec),
            frame_id=FRAME_ID),
        pose=types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z)),
            orientation=types["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=math.sin(half), w=math.cos(half))))


def pose_cdr(stamp: float, x: float, y: float, z: float, yaw: float | None) -> bytes:
    """:func:`pose_stamped` serialised as ROS 2 CDR (what a ROS 2 subscriber receives)."""
    message = pose_stamped(stamp, x, y, z, yaw)
    return bytes(typestore().serialize_cdr(message, POSE_TYPE))


def decode_pose(data: bytes):
    """A CDR ``PoseStamped`` back as a message object (for tests and tools)."""
    return typestore().deserialize_cdr(bytes(data), POSE_TYPE)
