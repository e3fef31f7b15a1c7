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
from helpers.render_cache import CLI_RENDER, cached_folder

CLIP_SECONDS = 4.0
#: Robot time at the clip's first frame (s): the robot is up to speed.
ROBOT_START_S = 4.0


def _render_live_clip(root: Path) -> None:
    import sim
    from vass.cli.main import main

    run = sim.simulate("host", duration=ROBOT_START_S + CLIP_SECONDS, seed=1)
    sim.write_run(run, root / "run")
    assert main(["render", str(root / "run"), "-o", str(root / "clip" / "video.mp4"),
                 "--scale", "4", "--duration", str(CLIP_SECONDS),
                 "--clock-offset", str(-ROBOT_START_S), "--quiet"]) == 0


@pytest.fixture(scope="session")
def live_clip(tmp_path_factory, render_cache) -> Path:
    """Folder with ``video.mp4`` (quarter size, 29.97 fps, GOP 15) and its ``camera.json``
    (rendered once per run, in the render cache: two test modules use it)."""
    root = cached_folder(render_cache, "live-clip", _render_live_clip,
                         tmp_path_factory.mktemp("live") / "live", files=CLI_RENDER)
    return root / "clip"
