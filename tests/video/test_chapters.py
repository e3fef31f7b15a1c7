"""GoPro chapters: names, discovery, a missing chapter, and a chaptered recording read as one.

The chaptered recording is the renderer's own splitter applied to one encoded clip (packets
copied, every chapter's timestamps from zero, as a GoPro writes them), so the frames are the
same bits and the equality checks below are exact.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import vass
from sim.render.chapters import chapter_name, split_into_chapters
from vass.video import VideoSource
from vass.video.chapters import ChapteredSource, find_chapters, open_recording, parse_chapter_name
from vass_base.errors import InputError


def test_gopro_names_are_parsed():
    assert parse_chapter_name("GOPR0042.MP4") == parse_chapter_name("gopr0042.mp4")
    assert parse_chapter_name("GOPR0042.MP4").chapter == 0
    assert parse_chapter_name("GP020042.MP4").chapter == 2
    name = parse_chapter_name("GX030042.MP4")
    assert (name.family, name.chapter, name.recording) == ("GX", 3, "0042")
    for other in ("video.mp4", "GOPR42.MP4", "GH0042.MP4", "GP01004.MP4"):
        assert parse_chapter_name(other) is None
    assert chapter_name("GP", 0, 42) == "GOPR0042.MP4"
    assert chapter_name("GP", 1, 42) == "GP010042.MP4"
    assert chapter_name("GH", 2, 7) == "GH020007.MP4"


def test_chapters_are_ordered_by_number_not_name(tmp_path):
    for name in ("GP020042.MP4", "GOPR0042.MP4", "GP010042.MP4", "GOPR0043.MP4",
                 "GH010042.MP4"):
        (tmp_path / name).write_bytes(b"")
    found = [p.name for p in find_chapters(tmp_path / "GP010042.MP4")]
    assert found == ["GOPR0042.MP4", "GP010042.MP4", "GP020042.MP4"]
    assert [p.name for p in find_chapters(tmp_path / "GOPR0043.MP4")] == ["GOPR0043.MP4"]


def test_a_missing_middle_chapter_is_named(tmp_path):
    for name in ("GH010042.MP4", "GH030042.MP4"):
        (tmp_path / name).write_bytes(b"")
    with pytest.raises(InputError, match="GH020042.MP4"):
        find_chapters(tmp_path / "GH030042.MP4")


@pytest.fixture(scope="module")
def chaptered(led_clip, tmp_path_factory):
    path, scene, truth = led_clip
    folder = tmp_path_factory.mktemp("chapters")
    chapters = split_into_chapters(path, path.stat().st_size // 3, family="GH", recording=42,
                                   out_dir=folder)
    return path, chapters


def test_a_chaptered_recording_decodes_as_the_single_file(chaptered):
    single, chapters = chaptered
    assert len(chapters) >= 3
    source = open_recording(chapters[1])  # any chapter opens the whole recording
    assert isinstance(source, ChapteredSource) and source.paths == chapters
    with VideoSource(single) as one:
        reference = [(f.index, f.time, f.luma.copy()) for f in one.frames()]
    joined = [(f.index, f.time, f.luma.copy()) for f in source.frames()]
    assert [r[0] for r in joined] == [r[0] for r in reference] == list(range(60))
    # Times continue across each boundary one frame period apart: equal to the single file's
    # to the rounding of a 1/30000 s time base (below 1e-9 s).
    np.testing.assert_allclose([r[1] for r in joined], [r[1] for r in reference], atol=1e-9)
    assert all(np.array_equal(a[2], b[2]) for a, b in zip(joined, reference, strict=True))
    assert source.info.frame_count == 60
    single_only = open_recording(chapters[1], single_file=True)
    assert isinstance(single_only, VideoSource)


def test_tracking_a_chaptered_recording_equals_tracking_the_single_file(chaptered,
                                                                         synthetic_camera):
    single, chapters = chaptered
    calib = synthetic_camera()
    one = vass.track(single, calib).table
    joined = vass.track(chapters[-1], calib).table
    assert joined.attrs["summary"]["chapters"] == [str(p) for p in chapters]
    columns = ["frame", "t", "u", "v", "x", "y", "flag", "sigma_x", "sigma_y"]
    pd.testing.assert_frame_equal(joined[columns], one[columns], check_exact=False, rtol=0,
                                  atol=1e-9)
    first_chapter = vass.track(chapters[0], calib, single_file=True).table
    assert len(first_chapter) < len(one)


def test_vass_info_lists_the_chapters_and_their_starts(chaptered, capsys):
    import json

    from vass.cli.main import main

    single, chapters = chaptered
    assert main(["info", str(chapters[1]), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert [c["file"] for c in info["chapters"]] == [str(p) for p in chapters]
    assert info["video"]["frames"] == 60
    starts = [c["start_s"] for c in info["chapters"]]
    frames = [c["frames"] for c in info["chapters"]]
    # each chapter starts where the previous one's frames end, at 30000/1001 fps
    np.testing.assert_allclose(starts, np.r_[0, np.cumsum(frames)[:-1]] * 1001 / 30000,
                               atol=1e-9)
    assert info["camera"] is None and info["auto_camera"]["entry"] is None
    assert main(["info", str(chapters[1]), "--single-file", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["chapters"]) == 1
