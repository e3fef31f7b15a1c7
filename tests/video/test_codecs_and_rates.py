"""HEVC (8 and 10 bit) and 23.976-240 fps footage tracks as H.264 at 29.97 does.

The same synthetic scene (an LED on a circle, :mod:`tests.tracking.synthetic`) encoded each
way; the truth is the scene's own.  Bounds: the centre within 0.05 px RMS (H.264 at 29.97 fps
gives 0.022 px here; quantisation at CRF 12 is the same order for all three codecs), capture
times within 5 us (the read-out over the row error, 10 ms x 0.05 px / 360 rows = 1.4 us).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from helpers.keyframes import encode_with_keyframes

import vass
from vass.video import VideoSource


@pytest.fixture(scope="module")
def scene_frames():

    from helpers.synthetic import Scene, render

    def make(rate: Fraction, frames: int = 45):
        scene = Scene(frames=frames, frame_times=np.arange(frames) / float(rate), seed=7)
        return render(scene)

    return make


@pytest.mark.parametrize("codec, bits, rate", [
    ("libx265", 8, Fraction(30000, 1001)),
    ("libx265", 10, Fraction(30000, 1001)),
    ("libx264", 8, Fraction(24000, 1001)),
    ("libx264", 8, Fraction(60000, 1001)),
    ("libx265", 8, Fraction(240000, 1001)),
])
def test_codec_and_rate_are_tracked(scene_frames, synthetic_camera, tmp_path, codec, bits, rate):
    frames, truth = scene_frames(rate)
    path = encode_with_keyframes(frames, tmp_path / "clip.mp4", codec=codec, bits=bits, rate=rate)
    with VideoSource(path) as source:
        assert source.info.bit_depth == bits
        assert source.info.codec == ("hevc" if codec == "libx265" else "h264")
        assert source.info.average_rate == rate
    table = vass.track(path, synthetic_camera()).table
    ok = (table["flag"] == "ok").to_numpy()
    assert ok.all()
    error = np.hypot(table["u"] - truth["u"], table["v"] - truth["v"])
    assert np.sqrt(np.mean(error ** 2)) < 0.05
    assert np.abs(table["t"] - truth["t"]).max() < 5e-6
    np.testing.assert_allclose(table["frame_time"], np.arange(len(frames)) / float(rate),
                               atol=1e-9)
