"""The camera's ground truth as a ROS bag (ROS 1 ``.bag`` or ROS 2 folder), via ``rosbags``.

One topic, ``/vass/ground_truth`` (``nav_msgs/Odometry``): the LED's position in the camera's
floor frame (``frame_id`` ``vass_floor``), its covariance from the track's sigma, orientation
unknown (identity, with a covariance of 1e6 rad^2, as ROS does for unmeasured axes).  Stamps are
on the robot log's clock (video time mapped back through the alignment), so the bag plays next to
the robot's own recording; the transform into the log's frame is in alignment.json.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from vass_base.atomic import check_target, ensure_writable_dir
from vass_base.errors import InputError

TOPIC = "/vass/ground_truth"
FRAME_ID = "vass_floor"
CHILD_FRAME_ID = "vass_led"
UNKNOWN_VARIANCE = 1e6


@contextlib.contextmanager
def _fresh_path(target: Path) -> Iterator[Path]:
    """A path beside ``target`` that does not exist yet (rosbags creates its outputs itself);
    moved onto ``target`` on success, removed on failure."""
    folder = ensure_writable_dir(target.parent if str(target.parent) else Path("."))
    tmp = folder / f".{target.name}.{uuid.uuid4().hex[:8]}{target.suffix}"
    try:
        yield tmp
        old = None
        if target.exists():
            old = folder / f".{target.name}.old.{uuid.uuid4().hex[:8]}"
            os.replace(target, old)
        os.replace(tmp, target)
        if old is not None:
            shutil.rmtree(old) if old.is_dir() else old.unlink()
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()
        raise


def write_ground_truth_bag(aligned: pd.DataFrame, path: str | os.PathLike[str], *,
                           fmt: str = "ros2", time_offset_s: float = 0.0,
                           clock_drift_ppm: float = 0.0, log_t0: float = 0.0,
                           sigma: np.ndarray | None = None) -> Path:
    """Write the camera ground truth of an aligned table as a bag.

    Parameters
    ----------
    aligned
        The alignment's table (columns ``t``, ``camera_x``, ``camera_y``, optionally
        ``sigma_x``, ``sigma_y``).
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
        header_kwargs = {"stamp": Time(sec=stamp_ns // 1_000_000_000,
                                       nanosec=stamp_ns % 1_000_000_000),
                         "frame_id": FRAME_ID}
        if fmt == "ros1":
            header_kwargs["seq"] = i
        return Odometry(header=Header(**header_kwargs), child_frame_id=CHILD_FRAME_ID,
                        pose=PoseWithCovariance(
                            pose=Pose(position=Point(x=float(xy[i, 0]), y=float(xy[i, 1]), z=0.0),
                                      orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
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
