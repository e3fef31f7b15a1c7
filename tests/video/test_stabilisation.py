"""Stabilisation found from real telemetry, and from static lights' per-frame positions."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.gopro_files import KARMA, mp4_with_met_track, real_payloads
from helpers.stabilised_files import HEADER

from vass.video.gpmf import decode_payload
from vass.video.stabilisation import (
    check_stabilisation,
    inherited_notes,
    mark_unreliable,
    recording_stabilisation,
    static_light_jitter,
)
from vass_base.errors import InputError


def test_what_the_real_payloads_say():
    # HERO5 (karma.mp4's MET track): EISA "N" in the per-frame payloads; the HERO7 header:
    # EISE "Y", EISA "HS EIS" (HyperSmooth).  The other payload files carry neither key.
    header = decode_payload(HEADER.read_bytes())
    assert (header.texts["EISE"], header.texts["EISA"]) == ("Y", "HS EIS")
    for name in ("hero5.raw", "hero6.raw", "hero7.raw", "hero11.raw", "Fusion.raw"):
        texts = [decode_payload(p).texts for p in real_payloads(name)]
        assert not any("EISE" in t or "EISA" in t for t in texts), name


def test_the_hero5_recording_is_steady_and_passes():
    assert recording_stabilisation(KARMA, single_file=True).stabilised is False
    assert check_stabilisation(KARMA, allow=False, single_file=True) is None


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    root = tmp_path_factory.mktemp("eis")
    on = mp4_with_met_track(root / "on.mp4", real_payloads("hero7.raw")[:2],
                            header=HEADER.read_bytes())
    silent = mp4_with_met_track(root / "silent.mp4", real_payloads("hero7.raw")[:2])
    return on, silent


def test_hypersmooth_is_refused_or_noted(clips):
    on, silent = clips
    assert recording_stabilisation(on, single_file=True).stabilised is True
    with pytest.raises(InputError, match="stabilisation off.*--allow-stabilised"):
        check_stabilisation(on, allow=False, single_file=True)
    note = check_stabilisation(on, allow=True, single_file=True)
    assert "stabilisation on" in note
    # the payloads alone do not say: not known, not refused
    assert recording_stabilisation(silent, single_file=True).stabilised is None
    assert check_stabilisation(silent, allow=False, single_file=True) is None


def test_notes_are_marked_and_inherited():
    record = mark_unreliable({}, ["warped"])
    assert record == {"reliable": False, "reliability_notes": ["warped"]}
    assert inherited_notes(record, "the calibration") == ["the calibration: warped"]
    assert inherited_notes({"reliable": True}, "x") == []
    assert inherited_notes({}, "x") == []
    assert mark_unreliable({"a": 1}, []) == {"a": 1}


# --- static lights that jitter -------------------------------------------------------------

FRAMES, LIGHTS, NOISE = 300, 4, 0.03  # px: a bright static LED's centroid noise


def _lights(rng, warp_px: float = 0.0) -> np.ndarray:
    """Four static lights with centroid noise, all moved by one per-frame warp of
    ``warp_px`` RMS per axis (a stabiliser's crop shift)."""
    home = rng.uniform(100, 1500, size=(1, LIGHTS, 2))
    noise = rng.normal(0, NOISE, size=(FRAMES, LIGHTS, 2))
    warp = rng.normal(0, warp_px, size=(FRAMES, 1, 2)) if warp_px else 0.0
    return home + noise + warp


def test_a_per_frame_warp_is_found():
    rng = np.random.default_rng(0)
    # a warp of 0.2 px RMS, below what the eye sees in a video, over 0.03 px of noise
    verdict = static_light_jitter(_lights(rng, warp_px=0.2))
    assert verdict.stabilised is True
    # the noise is measured from the lights' differences: the warp removed (within 20 %: the
    # MAD estimate of 4 lights x 300 frames scatters by a few %)
    np.testing.assert_allclose(verdict.noise_px, NOISE, rtol=0.2)
    assert np.all(verdict.jitter_px > 5 * NOISE)


def test_noise_a_knock_and_a_sag_are_not_stabilisation():
    rng = np.random.default_rng(1)
    steady = _lights(rng)
    assert static_light_jitter(steady).stabilised is False
    knocked = steady.copy()
    knocked[150:] += (1.2, -0.8)  # a knocked tripod: one step of 1.4 px
    assert static_light_jitter(knocked).stabilised is False
    sag = steady + np.linspace(0, 2.0, FRAMES)[:, None, None]  # 2 px over 10 s
    assert static_light_jitter(sag).stabilised is False
    # one light, its noise given
    assert static_light_jitter(steady[:, :1], noise_px=NOISE).stabilised is False
    warped = _lights(rng, warp_px=0.2)[:, :1]
    assert static_light_jitter(warped, noise_px=NOISE).stabilised is True


def test_too_few_frames_or_one_light_without_noise():
    rng = np.random.default_rng(2)
    assert static_light_jitter(_lights(rng, 0.2)[:10]).stabilised is None
    with pytest.raises(ValueError, match="noise_px"):
        static_light_jitter(_lights(rng)[:, :1])
