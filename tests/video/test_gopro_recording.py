"""The real HERO5 Black recording: streams, telemetry, ``vass info``, and ``vass track``'s error.

The file (tests/data/gopro/, from GoPro's gpmf-parser samples) is 854x480 H.264 at 30000/1001
fps with AAC audio, a timecode track and the GPMF telemetry track; it films a lit outdoor scene
from a drone, so it has no LED.  The telemetry values asserted are checked against a decoding of
the GPMF bytes written here from GoPro's published KLV layout, independent of telemetry-parser.
"""

from __future__ import annotations

import json
import struct

import av
import numpy as np
import pytest

from vass.cli.main import main
from vass.video import VideoSource
from vass.video.recording import describe_recording
from vass.video.telemetry import read_telemetry


def _raw_shut(path) -> list[list[float]]:
    """Per payload, the SHUT values by hand: 8-byte KLV headers (key, type, size, repeat),
    big-endian, payloads padded to 4 bytes; SHUT is type 'f' (float32)."""
    out = []
    with av.open(str(path)) as container:
        stream = next(s for s in container.streams
                      if "GoPro MET" in (s.metadata.get("handler_name") or ""))
        for packet in container.demux(stream):
            data = bytes(packet)
            at = data.find(b"SHUT")
            if at < 0:
                continue
            kind, size, repeat = data[at + 4:at + 5], data[at + 5], \
                struct.unpack(">H", data[at + 6:at + 8])[0]
            assert kind == b"f" and size == 4
            out.append(list(struct.unpack(f">{repeat}f", data[at + 8:at + 8 + 4 * repeat])))
    return out


def test_the_video_stream_and_its_rate_are_read(karma):
    with VideoSource(karma) as source:
        info = source.info
        assert (info.width, info.height, info.codec) == (854, 480, "h264")
        assert str(info.average_rate) == "30000/1001"
        assert info.frame_count == 362
        frames = sum(1 for _ in source.frames())
    assert frames == 362


def test_the_other_streams_are_listed(karma):
    streams = describe_recording(karma)["streams"]
    kinds = [(s["type"], s["handler"]) for s in streams]
    assert ("audio", "GoPro AAC") in kinds
    assert ("data", "GoPro TCD") in kinds and ("data", "GoPro MET") in kinds
    assert streams[0]["timecode"] == "19:26:48:04"


def test_telemetry_gives_the_camera_and_an_exposure_for_every_frame(karma):
    telemetry = read_telemetry(karma)
    assert telemetry.model == "HERO5 Black"
    assert telemetry.firmware == "HD5.02.02.00.00"
    raw = _raw_shut(karma)
    assert len(raw) == telemetry.payloads == 13
    expected = np.concatenate(raw)
    assert len(telemetry.exposure) == len(expected) == 361
    # float32 in the file, so equal to float32 precision (1e-7 relative).
    np.testing.assert_allclose(telemetry.exposure.values, expected, rtol=1e-6)
    frame_times = np.arange(362) * 1001 / 30000
    per_frame = telemetry.exposure.at(frame_times)
    assert per_frame.shape == (362,) and np.all(per_frame > 0)
    # Payload k (1.001 s long) starts at k * 1.001 s: its first SHUT is its first frame's.
    assert telemetry.exposure.times[len(raw[0])] == pytest.approx(1.001, abs=1e-9)
    assert telemetry.readout_time is None  # SROT is written from HERO7 on
    assert telemetry.iso.range() is not None


def test_vass_info_describes_the_recording(karma, capsys):
    assert main(["info", str(karma)]) == 0
    text = capsys.readouterr().out
    for piece in ("h264", "854x480", "29.970 fps (30000/1001)", "362 frames", "HERO5 Black",
                  "HD5.02.02.00.00", "GoPro MET", "4.870 ms", "--camera auto"):
        assert piece in text, piece
    assert main(["info", str(karma), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["video"]["frames"] == 362 and info["video"]["bit_depth"] == 8
    assert info["camera"]["model"] == "HERO5 Black"
    assert info["telemetry"]["exposure_samples"] == 361
    assert info["auto_camera"]["entry"].startswith("gopro-hero5black-")


@pytest.mark.parametrize("size", [(854, 480), (640, 360)])
def test_vass_track_says_it_is_not_a_dark_room_recording(karma, tmp_path, capsys,
                                                         synthetic_camera, size):
    calib = synthetic_camera(*size).save(tmp_path / "calib.json")
    out = tmp_path / "track.csv"
    assert main(["track", str(karma), "--calib", str(calib), "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vass: error: ")
    assert "not a dark-room recording" in err[0]
    assert not out.exists()
