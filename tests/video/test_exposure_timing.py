"""Capture times with the camera's own, changing exposure; the track through a 4x step.

Footage rendered with a known exposure schedule (1/120 s, then 1/30 s from 1.2 s: a 4x step, as
a GoPro's auto exposure makes), the renderer's per-frame values in ``exposure.csv`` (the
synthetic SHUT).  The truth ``truth_px.csv`` times each LED centre at its own row's
mid-exposure of that frame's exposure.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import vass
from calib.calibration import Calibration
from vass.cli.main import main


def _track(folder, **options):
    return vass.track(folder / "video.mp4", Calibration.load(folder / "camera.json"),
                      **options).table


def test_capture_times_follow_each_frame_exposure_to_a_tenth_of_a_millisecond(stepped_render):
    folder = stepped_render
    truth = pd.read_csv(folder / "truth_px.csv")
    exposure = pd.read_csv(folder / "exposure.csv")
    assert set(np.round(exposure["exposure_s"], 6)) == {round(1 / 120, 6), round(1 / 30, 6)}
    table = _track(folder)
    assert table.attrs["summary"]["timing"]["exposure_source"].endswith("exposure.csv")
    ok = table["flag"] == "ok"
    # The step is held: every frame where the LED is visible is an ok row.
    visible = truth["visible"].to_numpy(bool)
    assert ok.to_numpy()[visible].all()
    np.testing.assert_allclose(table["exposure"], exposure["exposure_s"], rtol=1e-9)
    # Capture time error = read-out x (row error) / height: with the centre within 0.1 px and a
    # 15 ms read-out over 380 rows, 4e-6 s; 0.1 ms is the bound.
    error = (table.loc[ok, "t"] - truth.loc[ok, "t"]).abs()
    assert error.max() < 1e-4
    # The row the LED is seen in and the position hold across the step too (0.3 px at this
    # binned 676x380 size is ~2.6 mm at 3 m: the spot's shape changes 4x in length).
    du = np.hypot(table.loc[ok, "u"] - truth.loc[ok, "u"], table.loc[ok, "v"] - truth.loc[ok, "v"])
    assert du.max() < 0.3


def test_a_single_nominal_exposure_would_be_wrong_by_milliseconds(stepped_render, tmp_path):
    """The same footage timed with calib.json's exposure only (the previous behaviour): the
    1/120 s frames are off by (1/29.97 - 1/120) / 2 = 12.5 ms; the table says which was used."""
    folder = stepped_render
    truth = pd.read_csv(folder / "truth_px.csv")
    nominal = tmp_path / "nominal.csv"
    frames = len(truth)
    calib = Calibration.load(folder / "camera.json")
    pd.DataFrame({"frame": np.arange(frames),
                  "exposure_s": np.full(frames, calib.intrinsics.exposure_time)}).to_csv(
        nominal, index=False)
    table = _track(folder, exposure_file=str(nominal))
    ok = table["flag"] == "ok"
    error = (table.loc[ok, "t"] - truth.loc[ok, "t"]).abs()
    short = truth.loc[ok, "t"] < 1.2
    expected = (calib.intrinsics.exposure_time - 1 / 120) / 2
    np.testing.assert_allclose(error[short], expected, atol=1e-4)


def test_the_track_sidecar_records_the_timing_sources(stepped_render, tmp_path, capsys):
    out = tmp_path / "track.csv"
    assert main(["track", str(stepped_render / "video.mp4"), "--calib",
                 str(stepped_render / "camera.json"), "-o", str(out), "--quiet"]) == 0
    side = json.loads((tmp_path / "track.json").read_text())
    timing = side["timing"]
    assert timing["readout_source"] == "calib.json"
    assert timing["exposure_source"].endswith("exposure.csv")
    assert timing["readout_s"] == Calibration.load(stepped_render / "camera.json"
                                                   ).intrinsics.readout_time
    assert "exposure" in pd.read_csv(out).columns


def test_readout_sources_in_order_of_preference(stepped_render):
    """SROT from the telemetry first, then the lens entry's measured read-out at the
    calibration's size, else calib.json's."""
    from dataclasses import replace

    from calib.lens_database import get_entry
    from vass.tracking.frame_timing import resolve_timing
    from vass.video.telemetry import SampleSeries, Telemetry

    calib = Calibration.load(stepped_render / "camera.json")
    video = stepped_render / "video.mp4"
    assert resolve_timing(calib, video).readout_source == "calib.json"
    # An entry with a measured read-out (26.69 ms), at the calibration's size
    entry = get_entry("gopro-hero5black-wide-2704x1520@29970-no-eis")
    big = replace(calib, camera=type(calib.camera)(
        replace(calib.intrinsics, width=2704, height=1520), calib.camera.pose),
        fit={"camera_profile": entry.name})
    timing = resolve_timing(big, video)
    assert timing.readout_source == f"lens profile {entry.name}"
    assert timing.readout_time == pytest.approx(0.02669333)
    # the same entry named for a calibration of another size is not used
    other = replace(calib, fit={"camera_profile": entry.name})
    assert resolve_timing(other, video).readout_source == "calib.json"
    empty = SampleSeries(np.zeros(0), np.zeros(0))
    telemetry = Telemetry(brand="GoPro", model="HERO9 Black", firmware=None, lens_mode=None,
                          fov_code=None, stabilised=None, exposure=empty, iso=empty,
                          readout_time=0.0081, payloads=1)
    timing = resolve_timing(big, video, telemetry)
    assert (timing.readout_source, timing.readout_time) == ("telemetry SROT", 0.0081)


def test_the_dark_level_follows_the_exposure(stepped_render):
    """All the room's light is collected for the frame's exposure: the tracker's measured dark
    level is higher after the 4x step (gain 0.25 -> 1.0 of the nominal exposure)."""
    table = _track(stepped_render)
    before = table.loc[table["exposure"] < 0.01, "background"].median()
    after = table.loc[table["exposure"] > 0.03, "background"].median()
    # Measured 20.4 -> 30.9 DN (4x the light is ~3x the code above black at this level of
    # the sRGB curve); 3 DN is over 4 times the frame-to-frame spread (< 0.8 DN RMS).
    assert after > before + 3.0, (before, after)
