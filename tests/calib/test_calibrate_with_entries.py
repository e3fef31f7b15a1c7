"""``vass calibrate --camera`` with a profile calibrated at another size (the issue's report:
a 2.7K grid with the HERO5 Wide profile made at 3840x2160 was refused) and ``--camera auto``.

The grid is rendered at 2704x1520 through the profile scaled to that size, and calibrated from
the profile *file* as a user passes it.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from helpers.grid_setups import lattice_floor_points

from calib.calibration import Calibration
from calib.camera import Camera
from calib.lens_database import DATABASE_DIR
from calib.profiles import load_intrinsics
from sim.render import GridScene, render_grid_image
from sim.render.placement import CameraPlacement
from vass.cli.main import main
from vass.grid_calibration.calibrate_grid import resolve_camera

WIDE_FILE = DATABASE_DIR / "GoPro_HERO5 Black_Wide_NO-EIS_16by9.json"
KARMA = Path(__file__).resolve().parents[1] / "data" / "gopro" / "hero5-black-karma.mp4"


@pytest.fixture(scope="module")
def wide_grid(tmp_path_factory):
    camera = Camera(load_intrinsics(str(WIDE_FILE), size=(2704, 1520)),
                    CameraPlacement().pose())
    scene = GridScene()
    image = render_grid_image(camera, scene)
    path = tmp_path_factory.mktemp("wide") / "grid.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path, camera, scene


def test_a_profile_of_another_size_calibrates_the_grid(wide_grid, tmp_path, capsys):
    from calib.grid.accuracy import accuracy_against_camera

    png, camera, scene = wide_grid
    out = tmp_path / "calib.json"
    assert main(["calibrate", str(png), "--camera", str(WIDE_FILE), "-o", str(out),
                 "--no-plot", "--quiet"]) == 0
    calibration = Calibration.load(out)
    assert calibration.intrinsics.size == (2704, 1520)
    acc = accuracy_against_camera(calibration, camera, lattice_floor_points(scene), 0.3)
    # The bounds (0.1 mm floor, 0.6 mm at 0.3 m RMS); bench_cameras.py measures
    # 0.015 / 0.25 mm on this set-up.
    assert acc.floor_rms < 1e-4 and acc.plane_rms < 6e-4


def test_another_aspect_is_refused_in_one_line(wide_grid, tmp_path, capsys):
    png, _, _ = wide_grid
    image = cv2.imread(str(png))
    square = tmp_path / "grid43.png"
    cv2.imwrite(str(square), cv2.resize(image, (2704, 2028)))
    assert main(["calibrate", str(square), "--camera", str(WIDE_FILE), "-o",
                 str(tmp_path / "c.json"), "--no-plot", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another aspect" in err[0] and "entries that fit" in err[0]
    assert "2704x2028" in err[0]


def test_auto_takes_the_entry_the_telemetry_names():
    entry, reason = resolve_camera("auto", KARMA)
    assert entry.startswith("gopro-hero5black-medium-") and "HERO5 Black" in reason
    assert resolve_camera(None, KARMA)[0] == entry
    with pytest.raises(Exception, match="camera 'auto' needs a video with GoPro telemetry"):
        resolve_camera("auto", WIDE_FILE.with_suffix(".png"))
    assert resolve_camera("gopro-hero5-linear-2.7k", KARMA) == ("gopro-hero5-linear-2.7k", None)


def test_calib_json_records_the_profile_given(wide_grid, tmp_path):
    png, _, _ = wide_grid
    out = tmp_path / "calib.json"
    entry = "gopro-hero5black-wide-3840x2160@29970-no-eis"
    assert main(["calibrate", str(png), "--camera", entry, "-o", str(out), "--no-plot",
                 "--quiet"]) == 0
    fit = json.loads(out.read_text())["fit"]
    assert fit["camera_profile"] == entry and fit["camera_profile_given"] is True
    assert np.isfinite(fit["rms_px"])
