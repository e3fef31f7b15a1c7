"""GPMF decoding on real payloads of six GoPro models, and telemetry paired by time.

The payloads (tests/data/gopro/gpmf-payloads/, SOURCES.txt there) are the bytes HERO5, HERO6,
HERO7, HERO11 and Fusion cameras wrote.  Expected values are read here straight from the bytes
at the key's offset (struct, big-endian, GoPro's published KLV layout), independently of
vass.video.gpmf's tree walk.

None of the real files has an empty first telemetry group (karma.mp4's 13 groups are its 13
samples), so the HERO7+/MAX case of issue 18 is built honestly: a clip whose MET track is the
17 real HERO7 payloads of hero7.raw, and whose MP4 header holds the real HERO7 header
(mp4header.raw, the udta GPMF box of global settings).  telemetry-parser then returns 18 groups
for 17 samples, the first one with no per-frame value: the case that put every exposure one
payload late.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from helpers.gopro_files import PAYLOADS, mp4_with_met_track, real_payloads

from vass.cli.main import main
from vass.video.gpmf import GpmfError, decode_payload, split_payloads
from vass.video.telemetry import read_telemetry

# file -> (payloads, SHUT values, ISO key, SROT present, DVNM), from walking the bytes.
MODELS = {
    "hero5.raw": (1, 24, "ISOG", False, "Camera"),
    "karma.raw": (2, 29, "ISOG", False, "Camera"),
    "hero6.raw": (1, 30, "ISOE", False, "Hero6 Black"),
    "hero6+ble.raw": (2, 24, "ISOE", False, "Hero6 Black"),
    "hero7.raw": (17, 509, "ISOE", True, "Hero7 Black"),
    "consecutive1.raw": (2, 56, "ISOE", True, "Hero7 Black"),
    "consecutive2.raw": (3, 82, "ISOE", True, "Hero7 Black"),
    "hero11.raw": (11, 274, "ISOE", False, "HERO11 Black"),
    "Fusion.raw": (1, 31, "ISOG", False, "Fusion"),
}


def _by_hand(data: bytes, key: bytes) -> list[float]:
    """Every ``key`` entry's numbers, found by searching the bytes (types f, S, L only)."""
    out, at = [], data.find(key)
    while at >= 0:
        kind, size = chr(data[at + 4]), data[at + 5]
        repeat = struct.unpack(">H", data[at + 6:at + 8])[0]
        fmt = {"f": "f", "S": "H", "L": "I"}[kind]
        assert struct.calcsize(fmt) == size
        out += struct.unpack(f">{repeat}{fmt}", data[at + 8:at + 8 + size * repeat])
        at = data.find(key, at + 8 + size * repeat)
    return out


@pytest.mark.parametrize("name", sorted(MODELS))
def test_each_models_payload_decodes_to_its_exposure_iso_and_readout(name):
    data = (PAYLOADS / name).read_bytes()
    count, shut_count, iso_key, has_srot, device = MODELS[name]
    payloads = split_payloads(data)
    assert len(payloads) == count
    decoded = decode_payload(data)
    shut = decoded.numbers["SHUT"]
    assert len(shut) == shut_count
    # float32 in the file, kept exactly (float32 -> float64 is exact).
    assert shut == _by_hand(data, b"SHUT")
    # An exposure is positive and shorter than a frame at the slowest rate (24 fps).
    assert all(0 < s < 1 / 24 for s in shut)
    iso = decoded.numbers[iso_key]
    assert iso == _by_hand(data, iso_key.encode())
    assert len(iso) == shut_count  # one ISO per frame, as one exposure per frame
    other = "ISOG" if iso_key == "ISOE" else "ISOE"
    assert other not in decoded.numbers
    assert ("SROT" in decoded.numbers) == has_srot
    if has_srot:
        srot = decoded.numbers["SROT"]
        assert srot == _by_hand(data, b"SROT") and len(srot) == shut_count
        assert all(5.0 < v < 33.4 for v in srot)  # ms: a read-out fits in a 30 fps frame
    assert decoded.texts["DVNM"] == device
    # Payload by payload, the values add up to the whole.
    assert sum(len(decode_payload(p).numbers.get("SHUT", [])) for p in payloads) == shut_count


def test_the_hero7_header_names_camera_lens_and_stabilisation():
    header = decode_payload((PAYLOADS / "mp4header.raw").read_bytes())
    assert header.texts["MINF"] == "HERO7 Black"
    assert header.texts["VFOV"] == "W"
    assert header.texts["EISE"] == "Y"
    assert "SHUT" not in header.numbers  # the header has no per-frame stream


def test_bytes_that_are_not_gpmf_are_refused():
    with pytest.raises(GpmfError):
        decode_payload(b"\x89PNG\r\n\x1a\n" + bytes(16))
    truncated = (PAYLOADS / "hero5.raw").read_bytes()[:100]
    with pytest.raises(GpmfError):
        decode_payload(truncated)


@pytest.fixture(scope="module")
def hero7_with_header(tmp_path_factory):
    """17 s clip: the 17 real HERO7 payloads as its MET track, the real HERO7 header in udta."""
    path = tmp_path_factory.mktemp("hero7") / "GH010042.MP4"
    return mp4_with_met_track(path, real_payloads("hero7.raw"),
                              header=(PAYLOADS / "mp4header.raw").read_bytes())


def test_the_constructed_file_has_the_empty_first_group(hero7_with_header):
    import telemetry_parser

    groups = telemetry_parser.Parser(str(hero7_with_header)).telemetry()
    assert len(groups) == 18  # 17 samples + the header
    assert "Exposure" not in groups[0] and all("Exposure" in g for g in groups[1:])


def test_every_frame_gets_its_own_payloads_exposure(hero7_with_header):
    payloads = real_payloads("hero7.raw")
    telemetry = read_telemetry(hero7_with_header)
    assert telemetry.payloads == 17 and telemetry.notes == []
    assert (telemetry.model, telemetry.lens_mode, telemetry.stabilised) == (
        "HERO7 Black", "Wide", True)
    per_payload = [_by_hand(p, b"SHUT") for p in payloads]
    assert len(telemetry.exposure) == sum(map(len, per_payload)) == 509
    # Payload j starts at j x 1.001 s and its values are spread over it: frame times inside
    # payload j's span take payload j's values, never payload j-1's.
    frame_times = np.arange(510) * 1001 / 30000
    exposure = telemetry.exposure.at(frame_times)
    for j, values in enumerate(per_payload):
        inside = (frame_times >= j * 1.001 + 0.02) & (frame_times < (j + 1) * 1.001 - 0.02)
        assert inside.any()
        assert set(exposure[inside]) <= set(values), f"payload {j}"
    # The last payload's values are kept (the positional pairing dropped them).
    assert telemetry.exposure.times[-len(per_payload[-1])] == pytest.approx(16 * 1.001)
    iso_first = _by_hand(payloads[0], b"ISOE")
    np.testing.assert_array_equal(telemetry.iso.values[:len(iso_first)], iso_first)
    srot = [v for p in payloads for v in _by_hand(p, b"SROT")]
    assert telemetry.readout_time == pytest.approx(np.median(srot) / 1000, abs=1e-12)


def test_vass_info_counts_every_value(hero7_with_header, capsys):
    assert main(["info", str(hero7_with_header), "--single-file"]) == 0
    out = capsys.readouterr().out
    assert "509 per-frame values" in out and "510 frames" in out
    assert "GoPro HERO7 Black" in out and "GoPro GoPro" not in out
    assert "stabilisation on" in out


def test_the_brand_is_not_repeated_in_the_model():
    from vass.video.telemetry import camera_name

    # telemetry-parser names a MAX brand "GoPro", model "GoPro Max": "GoPro GoPro Max" before.
    assert camera_name("GoPro", "GoPro Max") == ("GoPro", "Max")
    assert camera_name("GoPro", "HERO7 Black") == ("GoPro", "HERO7 Black")
    assert camera_name(None, " HERO5 Black ") == (None, "HERO5 Black")
