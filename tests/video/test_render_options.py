"""``vass render`` films what real recordings hold: a database entry, 59.94 fps, HEVC, a
stepping exposure and GoPro-named chapters; ``vass track`` reads it back through all of them."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
from helpers.keyframes import write_circle_truth

from vass.cli.main import main


def test_render_entry_hevc_rate_exposure_and_chapters_then_track(tmp_path):
    run = write_circle_truth(tmp_path / "run", seconds=2.0)
    out = tmp_path / "out" / "video.mp4"
    assert main(["render", str(run), "--camera", "gopro-hero5black-wide-2704x1520@59940-no-eis",
                 "--scale", "4", "--codec", "hevc", "--exposure", "0:1/240,0.4:1/60",
                 "--chapter-size", "40000", "--clock-offset", "-0.5", "--duration", "0.8",
                 "-o", str(out), "--quiet"]) == 0
    chapters = sorted(p.name for p in out.parent.glob("GX*.MP4"))
    assert len(chapters) >= 2 and chapters[0] == "GX010001.MP4" and not out.exists()
    record = json.loads((out.parent / "render.json").read_text())
    assert record["fps"] == "60000/1001" and record["image_size"] == [676, 380]
    exposure = pd.read_csv(out.parent / "exposure.csv")
    assert np.allclose(sorted(set(exposure["exposure_s"].round(9))),
                       [round(1 / 240, 9), round(1 / 60, 9)])
    track = tmp_path / "track.csv"
    assert main(["track", str(out.parent / chapters[-1]), "--calib",
                 str(out.parent / "camera.json"), "-o", str(track), "--quiet"]) == 0
    table = pd.read_csv(track)
    truth = pd.read_csv(out.parent / "truth_px.csv")
    assert len(table) == len(truth)
    ok = (table["flag"] == "ok").to_numpy()
    assert ok.all()
    # 0.1 ms: the bound on capture times (read-out x row error / height is ~1e-6 s)
    assert np.abs(table["t"] - truth["t"]).max() < 1e-4
    side = json.loads((tmp_path / "track.json").read_text())
    assert side["codec"] == "hevc" and len(side["chapters"]) == len(chapters)
