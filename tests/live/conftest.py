"""The synthetic live camera of the ``vass live`` tests.

A quarter-size clip (676x380, 4 s of the HOST controller from its 4th second on, when the robot
is moving and the tracker finds the LED at once; rendered once per session) is streamed
by PyAV as MPEG-TS over UDP on 127.0.0.1 at its own rate from a thread
(:class:`vass.live.camera_sim.StreamedFile`) to ``vass live`` run as a subprocess (the real
command, its exit status and its signal handling); every port is a free loopback port.
"""

from __future__ import annotations

from pathlib import Path

import pytest

CLIP_SECONDS = 4.0
#: Robot time at the clip's first frame (s): the robot is up to speed.
ROBOT_START_S = 4.0


@pytest.fixture(scope="session")
def live_clip(tmp_path_factory) -> Path:
    """Folder with ``video.mp4`` (quarter size, 29.97 fps, GOP 15) and its ``camera.json``."""
    import sim
    from vass.cli.main import main

    root = tmp_path_factory.mktemp("live")
    run = sim.simulate("host", duration=ROBOT_START_S + CLIP_SECONDS, seed=1)
    sim.write_run(run, root / "run")
    assert main(["render", str(root / "run"), "-o", str(root / "clip" / "video.mp4"),
                 "--scale", "4", "--duration", str(CLIP_SECONDS),
                 "--clock-offset", str(-ROBOT_START_S), "--quiet"]) == 0
    return root / "clip"
