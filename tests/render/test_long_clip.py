"""A longer clip of a real simulated run, end to end (slow: ~3 s of 2.7K footage)."""

import av
import numpy as np
import pandas as pd
import pytest

import sim
from sim.render.footage import RenderOptions, render_run
from sim.render.measure import led_centroid
from sim.render.timing import VideoClock

OFFSET = 0.6  # the camera starts 0.6 s before the robot's clock


@pytest.mark.slow
@pytest.mark.timeout(600)  # a long 2.7K render
def test_simulated_host_run_renders_with_a_trackable_led(tmp_path, gopro_camera):
    run = tmp_path / "run"
    sim.write_run(sim.simulate("host", duration=2.5), run)
    out = tmp_path / "render" / "video.mp4"
    result = render_run(run, out, gopro_camera, RenderOptions(clock=VideoClock(offset=OFFSET)))
    truth = pd.read_csv(out.parent / "truth_px.csv")
    # every frame whose last row is exposed before the run ends (read-out 15 ms + exposure)
    duration = 2.5 + OFFSET
    assert result.frames == int(np.floor((duration - 0.015 - 1001 / 30000) * 30000 / 1001)) + 1
    assert truth.visible.all()
    # before the robot's clock starts the robot stands still at its start pose
    before = truth[truth.robot_t < 0]
    assert len(before) >= 17 and np.ptp(before.u) < 1e-9 and np.ptp(before.v) < 1e-9
    errors = []
    with av.open(str(out)) as container:
        for n, frame in enumerate(container.decode(video=0)):
            y = np.frombuffer(frame.planes[0], np.uint8).reshape(frame.height, -1)[:, :frame.width]
            cu, cv = led_centroid(y, truth.u[n], truth.v[n])
            errors.append(np.hypot(cu - truth.u[n], cv - truth.v[n]))
    errors = np.array(errors)
    assert len(errors) == result.frames and np.isfinite(errors).all()
    # what the default scene gives: a third of the 0.3 px bound for default noise and
    # compression in the median, and that bound for the 99th percentile
    assert np.median(errors) < 0.1 and np.percentile(errors, 99) < 0.3
    # x264's VBV starts 90 % full, so a clip may spend the 60 Mbit/s rate plus 0.9 of the
    # 60 Mbit buffer over its duration; noise keeps it near the rate
    seconds = result.frames * 1001 / 30000
    assert 0.5 * 60e6 < result.bitrate < 60e6 * (1 + 0.9 / seconds) * 1.02
