"""The files vass exchanges with other tools, each format's reader and writer together:
``track.csv`` and its ``track.json`` (:mod:`~vass.formats.track_csv`), ``aligned.csv``
(:mod:`~vass.formats.aligned_csv`), TUM trajectories for evo (:mod:`~vass.formats.tum`) and ROS
bags (:mod:`~vass.formats.rosbag`).  Every writer is atomic and takes the data first, the path
second."""

from vass.formats.aligned_csv import write_aligned_csv
from vass.formats.rosbag import is_bag, read_bag_table, write_ground_truth_bag, yaw_from_quaternion
from vass.formats.track_csv import read_track, sidecar_path, write_track_csv, write_track_sidecar
from vass.formats.tum import tum_lines, write_tum

__all__ = ["is_bag", "read_bag_table", "read_track", "sidecar_path", "tum_lines",
           "write_aligned_csv", "write_ground_truth_bag", "write_track_csv",
           "write_track_sidecar", "write_tum", "yaw_from_quaternion"]
