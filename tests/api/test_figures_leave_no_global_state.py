"""Every figure function draws on a figure of its own: calling one from a notebook leaves the
kernel's matplotlib backend and pyplot's list of open figures as they were."""

from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd
import pytest
from helpers.grid_setups import small_camera
from helpers.kinematic import kinematic_run

import sim
from calib.grid import calibrate_image
from sim.figures import comparison_figure, monte_carlo_figure
from sim.render import GridScene, render_grid_image
from vass.actionshot import draw_light_trail, draw_strobe
from vass.alignment import align
from vass.figures.alignment import write_alignment_figures
from vass.figures.demo import plot_demo_summary, tracking_error_series
from vass.grid_calibration.figure import plot_calibration

#: A backend none of the library's functions would choose: a switch away from it shows.
NOTEBOOK_BACKEND = "svg"


@pytest.fixture(scope="module")
def inputs():
    run = kinematic_run(duration=20.0)
    aligned = align(run.track, run.log)
    camera = small_camera()
    scene = GridScene()
    grid = calibrate_image(render_grid_image(camera, scene), camera.intrinsics, scene.spacing)
    width, height = grid.calibration.image_size
    simulated = sim.simulate("host", duration=4.0, seed=0)
    monte_carlo = pd.DataFrame({"rms_cycle2_log_m": [0.01, 0.02, np.nan],
                                "settle_log_s_1": [5.0, 5.5, 6.0]})
    errors = tracking_error_series(aligned.aligned, run.log, run.truth)
    demo_runs = [{"name": "host", "aligned": aligned.aligned, "errors": errors, "phases": []}]
    trail = np.full((height, width), 16, np.uint8)
    return {"alignment": aligned, "grid": grid, "grid_image": render_grid_image(camera, scene),
            "simulated": simulated, "monte_carlo": monte_carlo, "demo_runs": demo_runs,
            "trail": trail}


FIGURES = {
    "alignment figures": lambda i, out: write_alignment_figures(i["alignment"], out),
    "calibration figure": lambda i, out: plot_calibration(i["grid"], i["grid_image"],
                                                          out / "calib.png"),
    "light trail": lambda i, out: draw_light_trail(i["trail"], i["grid"].calibration, 0.30,
                                                   out / "trail.png"),
    "strobe": lambda i, out: draw_strobe([], i["trail"], i["grid"].calibration, 0.30,
                                         out / "strobe.png"),
    "demo summary": lambda i, out: plot_demo_summary(i["demo_runs"], out / "demo.png"),
    "simulator comparison": lambda i, out: comparison_figure({"host": i["simulated"]},
                                                             out / "compare.png"),
    "monte carlo": lambda i, out: monte_carlo_figure(i["monte_carlo"], out / "mc.png", "host"),
}


@pytest.mark.parametrize("name", list(FIGURES))
def test_a_figure_function_keeps_the_backend_and_the_pyplot_figures(name, inputs, tmp_path):
    import matplotlib.pyplot as plt

    previous = matplotlib.get_backend()
    matplotlib.use(NOTEBOOK_BACKEND)
    mine = plt.figure()  # a notebook's figure that must stay open
    # another test in this worker may have left figures open: the function must neither add
    # to that list nor take anything from it
    open_before = plt.get_fignums()
    try:
        written = FIGURES[name](inputs, tmp_path)
        assert matplotlib.get_backend() == NOTEBOOK_BACKEND
        assert plt.get_fignums() == open_before
        assert mine.number in open_before
        paths = written if isinstance(written, list) else [written]
        for path in paths:
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    finally:
        plt.close(mine)
        matplotlib.use(previous)
