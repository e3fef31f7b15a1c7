"""Reader of ROS logs: ROS 1 ``.bag`` and ROS 2 bags (a bag folder, ``.db3`` or ``.mcap``) via
``rosbags``, taking ``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped`` or
``geometry_msgs/PoseWithCovarianceStamped`` messages from one topic.

Times are the messages' header stamps (the robot's clock at the measurement, usually epoch
seconds); the bag's receive time is used only when a topic's stamps are all zero.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from vass_base.errors import InputError

#: Message types that carry a planar pose, in rosbags' normalised names.
POSE_TYPES = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped",
              "geometry_msgs/msg/PoseWithCovarianceStamped")

BAG_SUFFIXES = (".bag", ".db3", ".mcap")


def is_bag(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` looks like a ROS bag (a bag file, or a ROS 2 bag folder).

    Parameters
    ----------
    path
        A file or folder.
    """
    path = Path(path)
    return path.suffix in BAG_SUFFIXES or (path.is_dir() and (path / "metadata.yaml").exists())


def yaw_from_quaternion(qx: np.ndarray, qy: np.ndarray, qz: np.ndarray, qw: np.ndarray
                        ) -> np.ndarray:
    """Heading (rad) of a rotation given as a unit quaternion (z-y-x yaw).

    Parameters
    ----------
    qx, qy, qz, qw
        (N,) components of unit quaternions.
    """
    return np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def read_bag_table(path: str | os.PathLike[str], topic: str | None = None
                   ) -> tuple[pd.DataFrame, str, list[str]]:
    """Read the planar pose (and twist) of one topic of a bag.

    Parameters
    ----------
    path
        ROS 1 ``.bag``, ROS 2 bag folder, or a ROS 2 ``.db3`` / ``.mcap`` storage file.
    topic
        Topic to read; when None, the only topic with a pose type is taken.

    Returns
    -------
    table, topic, warnings
        Columns ``t`` (s), ``x, y`` (m), ``theta`` (rad) and, for Odometry, ``v`` (m/s) and
        ``omega`` (rad/s) from the twist (in the child frame, so ``v`` is the forward speed);
        the topic read; what was noticed.

    Raises
    ------
    InputError
        If the bag cannot be opened, the topic is not in it, or it has no pose topic.
    """
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if not path.exists():
        raise InputError(f"bag {str(path)!r} does not exist; check the path")
    store = Stores.ROS1_NOETIC if path.suffix == ".bag" else Stores.ROS2_HUMBLE
    warnings: list[str] = []
    try:
        with AnyReader([path], default_typestore=get_typestore(store)) as reader:
            topics = {name: info.msgtype for name, info in reader.topics.items()}
            usable = {name: typ for name, typ in topics.items() if typ in POSE_TYPES}
            if topic is None:
                if len(usable) != 1:
                    listing = ", ".join(f"{n} ({t})" for n, t in sorted(usable.items())) or "none"
                    what = "several pose topics" if usable else "no pose topic"
                    raise InputError(f"bag {str(path)!r} has {what} (pose topics: {listing}); "
                                     "choose the topic to read")
                topic = next(iter(usable))
            if topic not in topics:
                listing = ", ".join(sorted(usable)) or "none"
                raise InputError(f"topic {topic!r} is not in bag {str(path)!r} (its pose topics: "
                                 f"{listing}); choose one of those")
            if topic not in usable:
                raise InputError(f"topic {topic!r} in bag {str(path)!r} is {topics[topic]}, not "
                                 f"one of {', '.join(POSE_TYPES)}; choose another topic")
            connections = [c for c in reader.connections if c.topic == topic]
            rows = []
            for connection, bag_ns, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, connection.msgtype)
                rows.append(_pose_row(msg, bag_ns))
    except (AnyReaderError, KeyError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"cannot read bag {str(path)!r}: {exc}; check that it is a complete "
                         "ROS 1 .bag or ROS 2 bag") from None
    columns = ["stamp_ns", "bag_ns", "x", "y", "theta", "v", "omega"]
    table = pd.DataFrame(rows, columns=columns)
    if len(table) == 0:
        return pd.DataFrame(columns=["t", "x", "y", "theta"]), topic, warnings
    stamps = table["stamp_ns"].to_numpy(dtype=np.int64)
    if (stamps == 0).all():
        warnings.append(f"bag {str(path)!r} topic {topic}: header stamps are all zero; using the "
                        "bag's receive times instead")
        stamps = table["bag_ns"].to_numpy(dtype=np.int64)
    # integer nanoseconds to seconds without losing the sub-microsecond part of epoch stamps
    table["t"] = (stamps // 1_000_000_000).astype(float) + (stamps % 1_000_000_000) * 1e-9
    table = table.drop(columns=["stamp_ns", "bag_ns"])
    if table["v"].isna().all():
        table = table.drop(columns=["v", "omega"])
    return table[["t", *[c for c in table.columns if c != "t"]]], topic, warnings


def _pose_row(msg: object, bag_ns: int) -> tuple[int, int, float, float, float, float, float]:
    header = msg.header  # type: ignore[attr-defined]
    stamp = int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    pose = msg.pose  # type: ignore[attr-defined]
    if hasattr(pose, "pose"):  # Odometry and PoseWithCovarianceStamped wrap a covariance
        pose = pose.pose
    q = pose.orientation
    theta = float(yaw_from_quaternion(np.float64(q.x), np.float64(q.y), np.float64(q.z),
                                      np.float64(q.w)))
    v = omega = float("nan")
    twist = getattr(msg, "twist", None)
    if twist is not None:
        v, omega = float(twist.twist.linear.x), float(twist.twist.angular.z)
    return stamp, int(bag_ns), float(pose.position.x), float(pose.position.y), theta, v, omega
