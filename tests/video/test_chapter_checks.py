"""Files that are not the chapters of one recording are refused, by vass info and vass track.

The cases of issue 18 item 10: a HERO5 file and a file of another size under one recording's
names; a byte-identical copy as a further chapter; a foreign video of the same size as a middle
chapter of a render; chapters of two cameras; a timecode that does not continue.
"""

from __future__ import annotations

import shutil

import pytest
from helpers.gopro_files import KARMA, mp4_with_met_track, real_payloads

from sim.render.chapters import split_into_chapters
from vass.cli.main import main
from vass.video.chapters import _check_timecodes, _Identity, check_chapters, open_recording
from vass.video.recording import describe_recording
from vass.video.source import VideoInfo
from vass_base.errors import InputError


def _both_refuse(first, match):
    """vass info (describe_recording) and vass track (open_recording) both refuse."""
    with pytest.raises(InputError, match=match):
        describe_recording(first)
    with pytest.raises(InputError, match=match):
        open_recording(first)


def test_a_file_of_another_size_is_not_a_chapter(tmp_path):
    shutil.copy(KARMA, tmp_path / "GOPR0042.MP4")  # 854x480
    mp4_with_met_track(tmp_path / "GP010042.MP4", real_payloads("hero7.raw")[:2],
                       size=(848, 480))
    _both_refuse(tmp_path / "GOPR0042.MP4", "GP010042.MP4 is not a chapter .*848x480")


def test_a_byte_identical_copy_is_refused(tmp_path):
    shutil.copy(KARMA, tmp_path / "GOPR0042.MP4")
    shutil.copy(KARMA, tmp_path / "GP010042.MP4")
    _both_refuse(tmp_path / "GP010042.MP4", "copy of GOPR0042.MP4")


def test_chapters_of_two_cameras_are_refused(tmp_path):
    mp4_with_met_track(tmp_path / "GH010042.MP4", real_payloads("hero7.raw")[:2])
    mp4_with_met_track(tmp_path / "GH020042.MP4", real_payloads("hero11.raw")[:2])
    _both_refuse(tmp_path / "GH010042.MP4", "HERO11 Black.*Hero7 Black")


@pytest.fixture(scope="module")
def rendered_chapters(led_clip, tmp_path_factory):
    path, _, _ = led_clip
    folder = tmp_path_factory.mktemp("rendered")
    return split_into_chapters(path, path.stat().st_size // 3, family="GH", recording=42,
                               out_dir=folder)


def test_a_renders_chapters_still_join(rendered_chapters):
    assert len(rendered_chapters) >= 3
    assert open_recording(rendered_chapters[0]).info.frame_count == 60
    assert len(describe_recording(rendered_chapters[0])["chapters"]) == len(rendered_chapters)


def test_a_foreign_video_of_the_same_size_in_the_middle_is_refused(rendered_chapters,
                                                                   led_clip, tmp_path):
    chapters = [shutil.copy(p, tmp_path / p.name) for p in rendered_chapters]
    shutil.copy(led_clip[0], chapters[1])  # same size, codec and rate, not a chapter
    _both_refuse(chapters[0], "GH020042.MP4 is not a chapter .*not")


def test_a_chapter_of_another_render_is_refused(rendered_chapters, led_clip, tmp_path):
    # The same clip cut at other sizes: each file is a real chapter, of another cutting.
    other = split_into_chapters(led_clip[0], led_clip[0].stat().st_size // 2, family="GH",
                                recording=42, out_dir=tmp_path / "other")
    assert other[0].read_bytes() != rendered_chapters[0].read_bytes()
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    for p in rendered_chapters:
        shutil.copy(p, mixed / p.name)
    shutil.copy(other[1], mixed / rendered_chapters[1].name)
    _both_refuse(mixed / rendered_chapters[0].name, "expected chapter 1")


def test_vass_track_says_it_in_one_line(tmp_path, capsys):
    shutil.copy(KARMA, tmp_path / "GOPR0042.MP4")
    shutil.copy(KARMA, tmp_path / "GP010042.MP4")
    assert main(["info", str(tmp_path / "GOPR0042.MP4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vass: error:") and "copy of" in err[0]


def _info(duration: float) -> VideoInfo:
    from fractions import Fraction

    return VideoInfo(path="x", stream_index=0, width=8, height=8, codec="h264",
                     pixel_format="yuv420p", average_rate=Fraction(30000, 1001),
                     time_base=Fraction(1, 30000), frame_count=None, duration=duration,
                     start_time=0.0, bit_rate=None, bit_depth=8, full_range=False,
                     streams=())


def test_a_timecode_must_continue_the_previous_chapters(tmp_path):
    from pathlib import Path

    paths = [Path("GOPR0042.MP4"), Path("GP010042.MP4")]
    infos = [_info(512.5), _info(100.0)]
    continuing = [_Identity("19:26:48:04", None, None), _Identity("19:35:20:19", None, None)]
    _check_timecodes(paths, infos, continuing)  # 19:26:48 + 512.5 s = 19:35:20.6 (+0.1 s)
    later = [continuing[0], _Identity("20:35:20:19", None, None)]
    with pytest.raises(InputError, match=r"does not continue .*\+3600"):
        _check_timecodes(paths, infos, later)
    with pytest.raises(InputError, match="has a timecode and the other has none"):
        _check_timecodes(paths, infos, [continuing[0], _Identity(None, None, None)])


def test_one_file_needs_no_check():
    check_chapters([KARMA], [])
