"""--camera auto's stabilisation, --camera made moot by SROT, exposures longer than a frame."""

from __future__ import annotations

import warnings

import pandas as pd
import pytest
from helpers.gopro_files import PAYLOADS, mp4_with_met_track, real_payloads

from calib.lens_database import entry_stabilised, get_entry, pick_entry
from vass.tracking.frame_timing import read_exposure_table, resolve_timing
from vass.video.telemetry import read_telemetry
from vass_base.errors import InputError, VassWarning


def test_auto_prefers_the_recordings_stabilisation():
    # HERO5 Linear 1920x1080 at 59.94006 fps: an EIS-Y profile at exactly that rate and a
    # NO-EIS one at 59.94 (1e-6 apart). Before, the nearer rate won whatever the EIS.
    off, why = pick_entry("HERO5 Black", "Linear", (1920, 1080), 59.94006, False)
    on, _ = pick_entry("HERO5 Black", "Linear", (1920, 1080), 59.94006, True)
    assert entry_stabilised(off) is False and "stabilisation off" in why
    assert entry_stabilised(on) is True
    unknown, _ = pick_entry("HERO5 Black", "Linear", (1920, 1080), 59.94006, None)
    assert unknown is not None  # nothing recorded: the nearest rate decides, as before


def test_stabilisation_is_read_from_the_profile_name():
    assert entry_stabilised(get_entry("gopro-hero5black-linear-1920x1080@59940-eis-y")) is True
    assert entry_stabilised(get_entry("gopro-hero5black-linear-1920x1080@59940-no-eis")) is False


@pytest.fixture(scope="module")
def hero7_clip(tmp_path_factory):
    return mp4_with_met_track(tmp_path_factory.mktemp("h7") / "clip.mp4",
                              real_payloads("hero7.raw")[:2],
                              header=(PAYLOADS / "mp4header.raw").read_bytes())


def test_camera_is_said_to_be_moot_when_the_telemetry_has_srot(hero7_clip):
    from calib import Calibration
    from sim.render.placement import default_camera

    telemetry = read_telemetry(hero7_clip)
    calib = Calibration(default_camera())
    with pytest.warns(VassWarning, match="SROT gives the read-out"):
        timing = resolve_timing(calib, hero7_clip, telemetry,
                                profile="gopro-hero5black-linear-2704x1520@25000-no-eis")
    assert timing.readout_source == "telemetry SROT"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resolve_timing(calib, hero7_clip, telemetry)  # no --camera: nothing to say


def test_an_exposure_longer_than_a_frame_is_refused(tmp_path):
    period = 1001 / 30000
    path = tmp_path / "e.csv"
    pd.DataFrame({"frame": [0, 1, 2], "exposure_s": [0.01, period, 0.01]}).to_csv(
        path, index=False)
    assert len(read_exposure_table(path, frame_period=period)) == 3  # one period is allowed
    pd.DataFrame({"frame": [0, 1, 2], "exposure_s": [0.01, 0.5, 0.01]}).to_csv(
        path, index=False)
    with pytest.raises(InputError, match="frame 1 an exposure of 500.000 ms, longer than"):
        read_exposure_table(path, frame_period=period)
