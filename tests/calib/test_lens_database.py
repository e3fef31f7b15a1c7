"""The bundled GoPro lens database: entries, filters, scaling to another size, refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from calib.gyroflow import GOPRO_READOUT_TIME, measured_readout
from calib.lens_database import (
    DATABASE_DIR,
    entry_intrinsics,
    find_entries,
    get_entry,
    load_database,
    pick_entry,
)
from calib.profiles import load_intrinsics
from calib.rescale import rescale_intrinsics
from vass.cli.main import main
from vass_base.errors import InputError

WIDE_4K = "gopro-hero5black-wide-3840x2160@29970-no-eis"
WIDE_27K = "gopro-hero5black-wide-2704x1520@29970-no-eis"


def test_every_profile_is_bundled_and_every_entry_named_once():
    files = sorted(DATABASE_DIR.glob("*.json"))
    assert len(files) == 431
    entries = load_database()
    names = [e.name for e in entries]
    assert len(set(names)) == len(names)
    assert {e.file for e in entries} == {f.name for f in files}
    # one calibrated entry per profile, the rest from compatible_settings
    assert sum(e.calibrated for e in entries) == 431
    listed = sum(len(json.loads(f.read_text())["compatible_settings"] or [])
                 for f in files if "compatible_settings" in json.loads(f.read_text()))
    assert len(entries) == 431 + listed


def test_filters_by_model_mode_size_and_rate():
    found = find_entries(model="hero5 black", mode="wide", size=(2704, 1520), fps=29.97)
    assert WIDE_27K in [e.name for e in found]
    assert all(e.size == (2704, 1520) and e.fps == pytest.approx(29.97, rel=0.005)
               and "HERO5BLACK" in e.model.upper().replace(" ", "") for e in found)
    assert all(e.mode == "Wide" for e in found)
    assert all(e.mode == "Linear" for e in find_entries(model="HERO5", mode="linear"))
    assert not any(e.mode == "Max Wide" for e in find_entries(mode="Wide"))


def test_a_compatible_setting_is_the_profile_scaled_with_the_half_pixel_shift():
    wide_4k = entry_intrinsics(WIDE_4K, GOPRO_READOUT_TIME)
    wide_27k = entry_intrinsics(WIDE_27K, GOPRO_READOUT_TIME)
    assert wide_27k.size == (2704, 1520)
    # A ray's pixel in the resampled image is s (u + 1/2) - 1/2 of its 4K pixel, per axis.
    rays = np.array([[0.0, 0.0, 1.0], [0.4, -0.3, 1.0], [-0.9, 0.5, 1.0]])
    big = wide_4k.rays_to_pixels(rays)
    small = wide_27k.rays_to_pixels(rays)
    scale = np.array([2704 / 3840, 1520 / 2160])
    np.testing.assert_allclose(small, scale * (big + 0.5) - 0.5, atol=1e-9)
    # The 2.7K setting's own read-out (26.69 ms, not a one-frame placeholder) is used.
    assert wide_27k.readout_time == pytest.approx(0.02669333)


def test_camera_at_another_size_of_the_same_aspect_is_scaled():
    scaled = load_intrinsics(WIDE_4K, size=(2704, 1520))
    direct = entry_intrinsics(WIDE_27K, GOPRO_READOUT_TIME)
    for field in ("fx", "fy", "cx", "cy", "readout_time"):
        assert getattr(scaled, field) == pytest.approx(getattr(direct, field), rel=1e-12)
    assert scaled.distortion == direct.distortion
    # the built-in default at 4K (same aspect within 0.06 %)
    assert load_intrinsics("gopro-hero5-linear-2.7k", size=(3840, 2160)).size == (3840, 2160)


def test_another_aspect_is_refused_with_the_entries_that_fit():
    with pytest.raises(InputError, match="another aspect.*entries that fit:.*2704x2028"):
        load_intrinsics(WIDE_4K, size=(2704, 2028))
    with pytest.raises(InputError, match="another aspect"):
        rescale_intrinsics(load_intrinsics(WIDE_4K), 4000, 3000)


def test_placeholder_readouts_are_not_taken_as_measurements():
    assert measured_readout(33.36667, 29.97) is None       # one frame period
    assert measured_readout(8.34167, 59.94) is None        # half a period
    assert measured_readout(26.69333, 29.97) == pytest.approx(0.02669333)
    linear = get_entry("gopro-hero5black-linear-2704x1520@29970-no-eis")
    assert entry_intrinsics(linear, GOPRO_READOUT_TIME).readout_time == GOPRO_READOUT_TIME


def test_warped_modes_are_listed_but_refused():
    warped = [e for e in load_database() if e.digital_lens]
    assert warped
    with pytest.raises(InputError, match="digital lens"):
        entry_intrinsics(warped[0], GOPRO_READOUT_TIME)


def test_auto_picks_model_mode_size_and_rate():
    entry, reason = pick_entry("HERO5 Black", "Linear", (2704, 1520), 30000 / 1001, False)
    assert entry.name == "gopro-hero5black-linear-2704x1520@29970-no-eis"
    assert "same size" in reason and "same rate" in reason
    entry, _ = pick_entry("HERO10 Black", "Wide", (3840, 2160), 59.94, False)
    assert entry.model == "HERO10 Black" and entry.mode == "Wide" and entry.fps == 59.94
    assert pick_entry("HERO99", "Wide", (100, 100), 30.0)[0] is None


def test_vass_cameras_lists_and_filters(capsys):
    assert main(["cameras", "--model", "HERO5 Black", "--mode", "Wide", "--size", "2704x1520",
                 "--fps", "29.97"]) == 0
    out = capsys.readouterr().out
    assert WIDE_27K in out and "SuperView" not in out
    assert out.strip().splitlines()[-1] == f"{len(out.strip().splitlines()) - 1} entries"
    assert main(["cameras", "--model", "hero5", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows and all("HERO5" in r["model"].upper() for r in rows)
    assert main(["cameras", "--size", "big"]) == 2
    assert capsys.readouterr().err.startswith("vass: error: --size")
