"""ROS bags, both ways, via ``rosbags``: robot logs read from ROS 1 ``.bag`` and ROS 2 bags
(``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped``), and the camera's ground truth written as a
bag (one topic, ``/vass/ground_truth``, ``nav_msgs/Odometry``: the LED's position -- a marker
track's reference point -- in the camera's floor frame, ``frame_id`` ``vass_floor``, its
covariance from the track's sigma; the orientation a marker track's heading as a rotation about
z with its ``sigma_theta``, or, unmeasured, the identity with a covariance of 1e6 rad^2, as ROS
does for unmeasured axes; roll and pitch are always unmeasured).  Written
stamps are on the robot log's clock (video time mapped back through the alignment), so the bag
plays next to the robot's own recording."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from vass_base.atomic import check_target, ensure_writable_dir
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
                if len(usable) > 1:
                    listing = ", ".join(f"{n} ({t})" for n, t in sorted(usable.items()))
                    raise InputError(f"bag {str(path)!r} has several pose topics ({listing}); "
                                     "choose the topic to read")
                if not usable:
                    listing = ", ".join(f"{n} ({t})" for n, t in sorted(topics.items()))
                    raise InputError(f"bag {str(path)!r} has no pose topic ({', '.join(POSE_TYPES)}"
                                     f"); its topics: {listing or 'none'}; record the robot's "
                                     "odometry or pose, or export the log as CSV")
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


TOPIC = "/vass/ground_truth"
FRAME_ID = "vass_floor"
CHILD_FRAME_ID = "vass_led"
UNKNOWN_VARIANCE = 1e6


@contextlib.contextmanager
def _fresh_path(target: Path) -> Iterator[Path]:
    """A path that does not exist yet (rosbags creates its outputs itself) with ``target``'s
    own name, inside a hidden staging folder beside it: a ROS 2 bag names its data file after
    its folder, so the bag must be written under its final name.  Moved onto ``target`` on
    success; the staging folder is removed either way."""
    folder = ensure_writable_dir(target.parent if str(target.parent) else Path("."))
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".incomplete", dir=folder))
    tmp = stage / target.name
    try:
        yield tmp
        if target.exists():
            old = stage / f"{target.name}.old"
            os.replace(target, old)
        os.replace(tmp, target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def write_ground_truth_bag(aligned: pd.DataFrame, path: str | os.PathLike[str], *,
                           fmt: str = "ros2", time_offset_s: float = 0.0,
                           clock_drift_ppm: float = 0.0, log_t0: float = 0.0,
                           sigma: np.ndarray | None = None) -> Path:
    """Write the camera ground truth of an aligned table as a bag.

    Parameters
    ----------
    aligned
        The alignment's table (columns ``t``, ``camera_x``, ``camera_y``, optionally
        ``sigma_x``, ``sigma_y`` and, from a marker track, ``camera_theta`` (rad) and
        ``camera_sigma_theta``).
    path
        ``.bag`` file (ROS 1) or bag folder (ROS 2).
    fmt
        ``"ros2"`` (sqlite3 storage) or ``"ros1"``.
    time_offset_s, clock_drift_ppm, log_t0
        The alignment's time mapping: stamps = log clock of each camera row.
    sigma
        (N, 2) position sigmas (m) overriding the table's.
    """
    check_target(path, "write_ground_truth_bag")
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if fmt not in ("ros1", "ros2"):
        raise InputError(f"unknown bag format {fmt!r}; use ros1 or ros2")
    video_t = aligned["t"].to_numpy(dtype=float)
    log_t = log_t0 + (video_t - time_offset_s - log_t0) / (1.0 + 1e-6 * clock_drift_ppm)
    xy = aligned[["camera_x", "camera_y"]].to_numpy(dtype=float)
    if sigma is None:
        if {"sigma_x", "sigma_y"} <= set(aligned.columns):
            sigma = aligned[["sigma_x", "sigma_y"]].to_numpy(dtype=float)
        else:
            sigma = np.full_like(xy, np.nan)
    yaw = aligned["camera_theta"].to_numpy(dtype=float) if "camera_theta" in aligned.columns \
        else np.full(len(xy), np.nan)
    sigma_yaw = aligned["camera_sigma_theta"].to_numpy(dtype=float) \
        if "camera_sigma_theta" in aligned.columns else np.full(len(xy), np.nan)
    store = get_typestore(Stores.ROS1_NOETIC if fmt == "ros1" else Stores.ROS2_HUMBLE)
    Odometry = store.types["nav_msgs/msg/Odometry"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    PoseWithCovariance = store.types["geometry_msgs/msg/PoseWithCovariance"]
    TwistWithCovariance = store.types["geometry_msgs/msg/TwistWithCovariance"]
    Pose = store.types["geometry_msgs/msg/Pose"]
    Point = store.types["geometry_msgs/msg/Point"]
    Quaternion = store.types["geometry_msgs/msg/Quaternion"]
    Twist = store.types["geometry_msgs/msg/Twist"]
    Vector3 = store.types["geometry_msgs/msg/Vector3"]
    zero_twist = TwistWithCovariance(twist=Twist(linear=Vector3(x=0.0, y=0.0, z=0.0),
                                                 angular=Vector3(x=0.0, y=0.0, z=0.0)),
                                     covariance=np.full(36, -1.0))

    def message(i: int, stamp_ns: int) -> object:
        cov = np.zeros(36)
        sx, sy = sigma[i]
        cov[0] = sx * sx if np.isfinite(sx) else UNKNOWN_VARIANCE
        cov[7] = sy * sy if np.isfinite(sy) else UNKNOWN_VARIANCE
        cov[14] = cov[21] = cov[28] = cov[35] = UNKNOWN_VARIANCE
        half = 0.5 * yaw[i] if np.isfinite(yaw[i]) else 0.0
        if np.isfinite(yaw[i]) and np.isfinite(sigma_yaw[i]):
            cov[35] = sigma_yaw[i] ** 2
        header_kwargs = {"stamp": Time(sec=stamp_ns // 1_000_000_000,
                                       nanosec=stamp_ns % 1_000_000_000),
                         "frame_id": FRAME_ID}
        if fmt == "ros1":
            header_kwargs["seq"] = i
        return Odometry(header=Header(**header_kwargs), child_frame_id=CHILD_FRAME_ID,
                        pose=PoseWithCovariance(
                            pose=Pose(position=Point(x=float(xy[i, 0]), y=float(xy[i, 1]), z=0.0),
                                      orientation=Quaternion(x=0.0, y=0.0,
                                                             z=float(np.sin(half)),
                                                             w=float(np.cos(half)))),
                            covariance=cov),
                        twist=zero_twist)

    stamps = np.round(log_t * 1e9).astype(np.int64)
    if (stamps < 0).any():
        stamps = stamps - stamps.min()  # bags cannot hold negative times; keep the spacing
    with _fresh_path(path) as tmp:
        if fmt == "ros1":
            from rosbags.rosbag1 import Writer as Writer1

            with Writer1(tmp) as writer:
                conn = writer.add_connection(TOPIC, "nav_msgs/msg/Odometry", typestore=store)
                for i, ns in enumerate(stamps):
                    writer.write(conn, int(ns), store.serialize_ros1(message(i, int(ns)),
                                                                     "nav_msgs/msg/Odometry"))
        else:
            from rosbags.rosbag2 import Writer as Writer2

            with Writer2(tmp, version=9) as writer:
                conn = writer.add_connection(TOPIC, "nav_msgs/msg/Odometry", typestore=store)
                for i, ns in enumerate(stamps):
                    writer.write(conn, int(ns), store.serialize_cdr(message(i, int(ns)),
                                                                    "nav_msgs/msg/Odometry"))
    return path
