"""``vass.calibrate``: the lit grid to a Calibration, writing nothing; ``vass calibrate``'s file
path is the same calculation followed by the writes."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from helpers.grid_setups import small_camera

import vass
from calib import Calibration
from sim.render import GridScene, render_grid_image
from vass.grid_calibration import calibrate_file
from vass_base.errors import InputError


@pytest.fixture(scope="module")
def grid_png(tmp_path_factory):
    camera = small_camera()
    image = render_grid_image(camera, GridScene())
    folder = tmp_path_factory.mktemp("grid")
    path = folder / "grid.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR) if image.ndim == 3 else image)
    return camera, path


def test_calibrate_writes_nothing_and_equals_the_file_written_by_the_command(grid_png,
                                                                              tmp_path):
    camera, path = grid_png
    before = sorted(path.parent.iterdir())
    calibration = vass.calibrate(path, spacing=0.20, camera=camera.intrinsics)
    assert isinstance(calibration, Calibration)
    assert sorted(path.parent.iterdir()) == before
    outcome = calibrate_file(path, tmp_path / "calib.json", spacing=0.20,
                             camera=camera.intrinsics, figure=None)
    written = Calibration.load(outcome.output).to_dict()
    in_memory = calibration.to_dict()
    # the same calculation: equal up to the JSON round trip of floats (exact in Python)
    assert written.keys() == in_memory.keys()
    for key in ("intrinsic_matrix", "rotation", "translation_m", "rotation_vector_rad"):
        np.testing.assert_array_equal(written[key], in_memory[key])
    assert written["fit"]["rms_px"] == in_memory["fit"]["rms_px"]


def test_calibrate_takes_the_image_itself_and_the_measured_height(grid_png):
    camera, path = grid_png
    image = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    calibration = vass.calibrate(image, camera=camera.intrinsics,
                                 camera_height=camera.pose.height)
    # the measured height is a prior of 1 cm: the fitted height stays within a few of it
    assert abs(calibration.camera.pose.height - camera.pose.height) < 0.03
    assert calibration.fit["source"]["kind"] == "array"


@pytest.mark.parametrize("options", [{"spacing": -0.2}, {"camera_height": -3.0},
                                     {"camera_height_sigma": 0.0}, {"frame": 3}])
def test_calibrate_refuses_bad_options_with_an_input_error(grid_png, options):
    camera, path = grid_png
    image = cv2.imread(str(path))
    with pytest.raises(InputError) as caught:
        vass.calibrate(image, camera=camera.intrinsics, **options)
    assert "--" not in str(caught.value)
