"""The frame source: stream choice, presentation times, luma views, truncated and bad files."""

from __future__ import annotations

from fractions import Fraction

import av
import numpy as np
import pytest
from helpers.synthetic import Scene, encode

from vass.video import open_video
from vass_base.errors import InputError


def test_picks_the_video_among_audio_and_data_streams(default_clip):
    with open_video(default_clip.path) as source:
        info = source.info
        kinds = " ".join(info.streams)
        assert "audio" in kinds and kinds.count("data") == 2  # timecode + binary, as GoPro
        assert info.stream_index == 1  # the audio stream comes first
        assert (info.width, info.height) == (640, 360)
        assert info.average_rate == Fraction(30000, 1001)
        count = sum(1 for _ in source.frames())
    assert count == len(default_clip.frames)
    assert source.stop is None


def test_times_are_the_presentation_timestamps_with_a_nonzero_start(default_clip):
    with open_video(default_clip.path) as source:
        times = np.array([frame.time for frame in source.frames()])
    expected = default_clip.truth["frame_time"].to_numpy() + default_clip.time_shift
    # PTS are integers of 1/30000 s: 29.97 fps frame times are exact multiples of 1001/30000,
    # so the only error is float rounding.
    assert np.abs(times - expected).max() < 1e-9
    assert times[0] == pytest.approx(1.001, abs=1e-12)


def test_variable_frame_rate_times_are_kept(clip_factory):
    rng = np.random.default_rng(7)
    steps = rng.choice([1001, 1001, 2002, 1500], size=29) / 30000  # dropped and odd frames
    times = np.concatenate([[0.0], np.cumsum(steps)])
    times = np.round(times * 30000) / 30000  # representable in the time base
    clip = clip_factory(Scene(frames=30, frame_times=times), "vfr", frame_times=times)
    with open_video(clip.path) as source:
        decoded = np.array([frame.time for frame in source.frames()])
    assert len(decoded) == 30
    assert np.abs(decoded - times).max() < 1e-9


def test_luma_is_a_zero_copy_view_of_the_y_plane(default_clip):
    with open_video(default_clip.path) as source:
        views = []
        for frame in source.frames():
            assert frame.luma.shape == (360, 640) and frame.luma.dtype == np.uint8
            assert not frame.luma.flags.owndata  # a view of the decoder's plane
            views.append(frame.luma.copy())
            if len(views) == 5:
                break
    with av.open(str(default_clip.path)) as container:
        # The native yuv420p array stacks Y (H rows) over the chroma planes.  (A "gray"
        # conversion is not the same: swscale expands limited-range luma to 0-255.)
        planar = [f.to_ndarray()[:360] for _, f in
                  zip(range(5), container.decode(container.streams.video[0]), strict=False)]
    for view, reference in zip(views, planar, strict=True):
        assert np.array_equal(view, reference)


def _reference_decode_count(path) -> int:
    """Frames a single-threaded decoder gets out of a damaged file before it fails."""
    count = 0
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        try:
            for packet in container.demux(stream):
                try:
                    count += len(packet.decode())
                except av.error.FFmpegError:
                    continue
        except av.error.FFmpegError:
            pass
    return count


def test_truncated_file_yields_every_decodable_frame_and_says_why(default_clip, tmp_path):
    data = default_clip.path.read_bytes()
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(data[: int(len(data) * 0.55)])
    with open_video(cut) as source:
        frames = [frame.index for frame in source.frames()]
        stop = source.stop
    assert frames == list(range(len(frames)))
    assert 10 < len(frames) < 90
    assert len(frames) == _reference_decode_count(cut)
    assert stop is not None and stop.frames_decoded == len(frames)
    assert stop.expected_frames == 90
    message = stop.message(str(cut))
    assert f"after {len(frames)} frames of the 90" in message and "truncated" in message


def test_mp4_without_index_is_a_clear_error(default_clip, tmp_path):
    frames = default_clip.frames[:20]
    whole = encode(frames, tmp_path / "no-faststart.mp4", faststart=False)
    data = whole.read_bytes()
    cut = tmp_path / "no-index.mp4"
    cut.write_bytes(data[: len(data) // 2])  # the moov atom is at the end: lost
    with pytest.raises(InputError, match="moov.*untrunc"):
        open_video(cut)


@pytest.mark.parametrize("content, match", [
    (b"frame,t,u,v\n0,0.0,1,2\n", "cannot read .* as a video"),
    (b"", "cannot read .* as a video"),
])
def test_not_a_video_is_a_clear_error(tmp_path, content, match):
    path = tmp_path / "not-a-video.mp4"
    path.write_bytes(content)
    with pytest.raises(InputError, match=match):
        open_video(path)


def test_missing_file_folder_and_still_image_are_clear_errors(tmp_path):
    import cv2

    with pytest.raises(InputError, match="does not exist"):
        open_video(tmp_path / "nothing.mp4")
    with pytest.raises(InputError, match="is a folder"):
        open_video(tmp_path)
    image = tmp_path / "grid.png"
    cv2.imwrite(str(image), np.zeros((40, 60), np.uint8))
    with pytest.raises(InputError, match="still image"):
        open_video(image)
