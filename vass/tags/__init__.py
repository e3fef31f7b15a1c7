"""AprilTag robots and floor tags (issue 23): ``tags.json``, detection with its checks, the
pose from the corners, the per-frame tracker and ``tags.csv``; the calibration from floor tags
is :mod:`vass.tags.calibrate` (its geometry in :mod:`calib.tags`)."""

from vass.tags.detect import Detection, TagDetector
from vass.tags.tag_file import Tag, TagSet, read_tag_file
from vass.tags.tracker import TagTrackResult, track_tags, write_tags_csv

__all__ = ["Detection", "Tag", "TagDetector", "TagSet", "TagTrackResult", "read_tag_file",
           "track_tags", "write_tags_csv"]
