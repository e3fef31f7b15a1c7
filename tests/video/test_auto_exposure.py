"""Auto exposure in a dark room: a 4x exposure step with the LED 4x brighter and the dark level
and noise raised (ISO), mid-run.  The track must hold: no missing or wrong row.

Frames 0-29 come from a scene exposed 5 ms, frames 30-59 from the same scene (same LED path,
same frame times) exposed 20 ms, with 4x the LED's light, the dark level from 16 to 40 DN and
twice the noise (the sensor gain a GoPro raises with its exposure).  The per-frame exposures
are given as the exposure table (what SHUT gives on a real file).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from helpers.keyframes import encode_with_keyframes
from helpers.synthetic import Scene, camera, render

import vass


def test_a_4x_exposure_step_with_gain_is_held(tmp_path):
    short, long = camera(exposure=0.005), camera(exposure=0.020)
    before = Scene(calibration=short, frames=60, amplitude=300.0, seed=11)
    after = Scene(calibration=long, frames=60, amplitude=1200.0, background=40.0, noise=2.4,
                  seed=12)
    frames_a, truth_a = render(before)
    frames_b, truth_b = render(after)
    frames = frames_a[:30] + frames_b[30:]
    truth = pd.concat([truth_a.iloc[:30], truth_b.iloc[30:]], ignore_index=True)
    video = encode_with_keyframes(frames, tmp_path / "step.mp4")
    table_file = tmp_path / "exposure.csv"
    pd.DataFrame({"frame": np.arange(60),
                  "exposure_s": np.r_[np.full(30, 0.005), np.full(30, 0.020)]}).to_csv(
        table_file, index=False)
    table = vass.track(video, short, exposure_file=str(table_file)).table
    assert (table["flag"] == "ok").all()  # no missing, no ambiguous row at the step
    error = np.hypot(table["u"] - truth["u"], table["v"] - truth["v"])
    # A wrong row would be pixels off; 0.1 px is 4x the RMS of these clips (0.022 px).
    assert error.max() < 0.1
    # Capture times follow each frame's own exposure (the 20 ms frames are 7.5 ms later).
    assert np.abs(table["t"] - truth["t"]).max() < 5e-6
    assert table.attrs["summary"]["timing"]["exposure_source"] == str(table_file)
