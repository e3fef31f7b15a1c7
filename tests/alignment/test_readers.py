"""Log readers: CSV (with --columns, units, meta.json phases), MATLAB, ROS 1/2 bags, and the bad
inputs the issue lists, each a one-line InputError naming the cause."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy.io import savemat

from vass.formats.track_csv import read_track
from vass.logs import parse_column_map, read_log
from vass_base.errors import InputError, SidecarFileWarning

EPOCH = 1_700_000_000.0  # a plausible ROS stamp (2023), in seconds


def small_log(n: int = 200, t0: float = 0.0) -> pd.DataFrame:
    """A robot on the unit circle at 0.25 rad/s, 100 Hz, its clock starting at ``t0``."""
    t = 0.01 * np.arange(n)
    return pd.DataFrame({"t": t0 + t, "x": np.cos(0.25 * t), "y": np.sin(0.25 * t),
                         "theta": 0.25 * t + np.pi / 2, "v": 0.25, "omega": 0.25})


def one_line(exc: pytest.ExceptionInfo) -> str:
    message = str(exc.value)
    assert "\n" not in message
    return message


# --- CSV ---------------------------------------------------------------------------------------

def test_csv_with_contract_columns_and_meta_phases(tmp_path):
    small_log().to_csv(tmp_path / "log.csv", index=False)
    (tmp_path / "meta.json").write_text(json.dumps(
        {"phases": [{"name": "cycle 1", "start_s": 0.0, "end_s": 1.0},
                    {"name": "cycle 2", "start_s": 1.0, "end_s": 2.0}]}))
    with pytest.warns(SidecarFileWarning, match="meta.json' beside the log is read"):
        log = read_log(tmp_path / "log.csv")
    assert list(log.table.columns[:4]) == ["t", "x", "y", "theta"]
    assert len(log.table) == 200 and log.has_heading
    assert [p.name for p in log.phases] == ["cycle 1", "cycle 2"]


def test_the_meta_json_beside_the_log_can_be_refused_or_named(tmp_path):
    small_log().to_csv(tmp_path / "log.csv", index=False)
    (tmp_path / "meta.json").write_text(json.dumps(
        {"phases": [{"name": "cycle 1", "start_s": 0.0, "end_s": 1.0}]}))
    with warnings.catch_warnings():
        warnings.simplefilter("error", SidecarFileWarning)
        assert read_log(tmp_path / "log.csv", meta=False).phases == ()
        named = read_log(tmp_path / "log.csv", meta=tmp_path / "meta.json")
    assert [p.name for p in named.phases] == ["cycle 1"]


def test_columns_map_other_names_and_units_scale_lengths(tmp_path):
    raw = small_log().rename(columns={"t": "stamp", "x": "px", "y": "py", "theta": "yaw"})
    raw[["px", "py"]] *= 1000.0
    raw.to_csv(tmp_path / "odo.csv", index=False)
    log = read_log(tmp_path / "odo.csv", columns="t=stamp,x=px,y=py,theta=yaw", units="mm")
    np.testing.assert_allclose(log.table["x"], small_log()["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(log.table["theta"], small_log()["theta"])


def test_parse_column_map_rejects_bad_pairs():
    assert parse_column_map("t=a, x=b") == {"t": "a", "x": "b"}
    with pytest.raises(InputError, match="NAME=COLUMN"):
        parse_column_map("t:a")
    with pytest.raises(InputError, match="not one of"):
        parse_column_map("time=a")


@pytest.mark.parametrize("content, cause", [
    ("", "is empty"),
    ("t,x,y,theta\n", "header but no rows"),
])
def test_empty_and_header_only_logs(tmp_path, content, cause):
    (tmp_path / "log.csv").write_text(content)
    with pytest.raises(InputError, match=cause) as exc:
        read_log(tmp_path / "log.csv")
    one_line(exc)


def test_unsorted_times_are_refused_with_the_row(tmp_path):
    log = small_log()
    log.loc[[50, 51], "t"] = log.loc[[51, 50], "t"].to_numpy()
    log.to_csv(tmp_path / "log.csv", index=False)
    with pytest.raises(InputError, match=r"not sorted \(row 52") as exc:
        read_log(tmp_path / "log.csv")
    assert "sort the log" in one_line(exc)


def test_duplicate_times_are_refused(tmp_path):
    log = small_log()
    log.loc[80, "t"] = log.loc[79, "t"]
    log.to_csv(tmp_path / "log.csv", index=False)
    with pytest.raises(InputError, match="1 duplicate times") as exc:
        read_log(tmp_path / "log.csv")
    one_line(exc)


def test_a_few_nan_rows_are_dropped_with_a_warning(tmp_path):
    log = small_log()
    log.loc[[10, 11, 120], "x"] = np.nan
    log.to_csv(tmp_path / "log.csv", index=False)
    read = read_log(tmp_path / "log.csv")
    assert len(read.table) == 197
    assert any("dropped 3 rows with NaN" in w for w in read.warnings)


def test_mostly_nan_log_is_refused(tmp_path):
    log = small_log()
    log.loc[10:, "y"] = np.nan
    log.to_csv(tmp_path / "log.csv", index=False)
    with pytest.raises(InputError, match="NaN") as exc:
        read_log(tmp_path / "log.csv")
    one_line(exc)


def test_missing_column_names_the_fix(tmp_path):
    small_log().drop(columns="y").to_csv(tmp_path / "log.csv", index=False)
    with pytest.raises(InputError, match="no column y.*column map"):
        read_log(tmp_path / "log.csv")


def test_non_numeric_position_is_refused(tmp_path):
    log = small_log().astype({"x": object})
    log.loc[5, "x"] = "n/a m"
    log.to_csv(tmp_path / "log.csv", index=False)
    with pytest.raises(InputError, match="'x' is not numeric"):
        read_log(tmp_path / "log.csv")


def test_times_in_milliseconds_are_detected(tmp_path):
    log = small_log()
    log["t"] *= 1000.0
    log.to_csv(tmp_path / "log.csv", index=False)
    with pytest.raises(InputError, match="not a robot log in seconds"):
        read_log(tmp_path / "log.csv")


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_log(tmp_path / "nope.csv")
    with pytest.raises(InputError, match="not a ROS 2 bag"):
        read_log(tmp_path)


# --- MATLAB ------------------------------------------------------------------------------------

def test_mat_top_level_vectors_and_struct(tmp_path):
    log = small_log()
    savemat(tmp_path / "flat.mat", {c: log[c].to_numpy() for c in ("t", "x", "y", "theta")})
    savemat(tmp_path / "nested.mat", {"odom": {c: log[c].to_numpy()[:, None]
                                               for c in ("t", "x", "y", "theta")}})
    for name in ("flat.mat", "nested.mat"):
        read = read_log(tmp_path / name)
        np.testing.assert_allclose(read.table["y"], log["y"])
        np.testing.assert_allclose(read.table["t"], log["t"])


def test_mat_with_unequal_vectors_is_refused(tmp_path):
    savemat(tmp_path / "bad.mat", {"t": np.arange(20.0), "x": np.zeros(20), "y": np.zeros(19)})
    with pytest.raises(InputError, match="different lengths"):
        read_log(tmp_path / "bad.mat")


# --- ROS bags ----------------------------------------------------------------------------------

def write_bag(path, log: pd.DataFrame, *, fmt: str, topic: str = "/odom",
              msgtype: str = "nav_msgs/msg/Odometry", extra_topic: str | None = None,
              zero_stamps: bool = False) -> None:
    """A bag of nav_msgs/Odometry or geometry_msgs/PoseStamped written with rosbags."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if fmt == "ros1" else Stores.ROS2_HUMBLE)
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Pose, Point, Quat = (T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/Point"],
                         T["geometry_msgs/msg/Quaternion"])

    def message(row) -> object:
        ns = int(round(row.t * 1e9))
        stamp = Time(sec=0, nanosec=0) if zero_stamps else Time(sec=ns // 10**9,
                                                                 nanosec=ns % 10**9)
        header = Header(stamp=stamp, frame_id="odom", **({"seq": 0} if fmt == "ros1" else {}))
        pose = Pose(position=Point(x=row.x, y=row.y, z=0.0),
                    orientation=Quat(x=0.0, y=0.0, z=np.sin(row.theta / 2),
                                     w=np.cos(row.theta / 2)))
        if msgtype == "geometry_msgs/msg/PoseStamped":
            return T[msgtype](header=header, pose=pose)
        V3, Tw = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Twist"]
        twist = T["geometry_msgs/msg/TwistWithCovariance"](
            twist=Tw(linear=V3(x=row.v, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=row.omega)),
            covariance=np.zeros(36))
        return T[msgtype](header=header, child_frame_id="base_link",
                          pose=T["geometry_msgs/msg/PoseWithCovariance"](
                              pose=pose, covariance=np.zeros(36)), twist=twist)

    if fmt == "ros1":
        from rosbags.rosbag1 import Writer
        writer = Writer(path)
        serialize = store.serialize_ros1
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer
        plugin = StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3
        writer = Writer(path, version=9, storage_plugin=plugin)
        serialize = store.serialize_cdr
    with writer:
        conn = writer.add_connection(topic, msgtype, typestore=store)
        other = writer.add_connection(extra_topic, msgtype, typestore=store) \
            if extra_topic else None
        for row in log.itertuples():
            ns = int(round(row.t * 1e9)) + 1_000_000  # received 1 ms after the stamp
            writer.write(conn, ns, serialize(message(row), msgtype))
            if other is not None:
                writer.write(other, ns, serialize(message(row), msgtype))


@pytest.mark.parametrize("fmt", ["ros2", "mcap", "ros1"])
def test_bag_odometry_with_epoch_stamps_reads_like_the_csv(tmp_path, fmt):
    log = small_log(t0=EPOCH)
    path = tmp_path / ("log.bag" if fmt == "ros1" else "log_bag")
    write_bag(path, log, fmt=fmt)
    read = read_log(path, topic="/odom")
    # stamps are integer ns; float64 seconds at 1.7e9 s resolve 0.24 us
    np.testing.assert_allclose(read.table["t"], log["t"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(read.table[["x", "y"]], log[["x", "y"]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.unwrap(read.table["theta"]), log["theta"], atol=1e-9)
    np.testing.assert_allclose(read.table["v"], 0.25)


def test_bag_pose_stamped_and_a_single_db3_file(tmp_path):
    log = small_log(t0=EPOCH)
    write_bag(tmp_path / "bag", log, fmt="ros2", topic="/vicon/robot",
              msgtype="geometry_msgs/msg/PoseStamped")
    db3 = next((tmp_path / "bag").glob("*.db3"))
    read = read_log(db3)  # the only pose topic, no --topic needed
    np.testing.assert_allclose(read.table["x"], log["x"], atol=1e-12)
    assert "v" not in read.table.columns


def test_topic_not_in_bag_lists_the_pose_topics(tmp_path):
    write_bag(tmp_path / "bag", small_log(), fmt="ros2", extra_topic="/odom_filtered")
    with pytest.raises(InputError, match=r"'/wheel_odom' is not in bag.*/odom, /odom_filtered"):
        read_log(tmp_path / "bag", topic="/wheel_odom")
    with pytest.raises(InputError, match="several pose topics.*choose the topic"):
        read_log(tmp_path / "bag")


def test_zero_header_stamps_fall_back_to_bag_time(tmp_path):
    log = small_log(t0=EPOCH)
    write_bag(tmp_path / "bag", log, fmt="ros2", zero_stamps=True)
    read = read_log(tmp_path / "bag")
    np.testing.assert_allclose(read.table["t"], log["t"] + 1e-3, atol=1e-6)
    assert any("receive times" in w for w in read.warnings)


def test_topic_given_for_a_csv_is_refused(tmp_path):
    small_log().to_csv(tmp_path / "log.csv", index=False)
    with pytest.raises(InputError, match="a topic applies to ROS bags"):
        read_log(tmp_path / "log.csv", topic="/odom")


# --- track -------------------------------------------------------------------------------------

def test_track_flags_and_sorting(tmp_path):
    t = np.arange(30) / 30.0
    track = pd.DataFrame({"frame": np.arange(30), "t": t, "x": t, "y": t,
                          "flag": ["ok"] * 25 + ["missing", "interpolated", "ambiguous", "ok",
                                                 "ok"]})
    track.loc[25, ["x", "y"]] = np.nan
    read = read_track(track)
    assert int(read["usable"].sum()) == 27
    repeated = track.copy()
    repeated.loc[5, "t"] = repeated.loc[4, "t"]
    with pytest.raises(InputError, match="have the same time"):
        read_track(repeated)
    backwards = track.copy()
    backwards.loc[5, "t"] = repeated.loc[3, "t"]
    with pytest.raises(InputError, match="sort it by time"):
        read_track(backwards)
    with pytest.raises(InputError, match="make it with 'vass track'"):
        read_track(tmp_path / "none.csv")
