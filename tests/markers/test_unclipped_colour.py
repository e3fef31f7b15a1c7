"""A light whose core is not clipped (a short exposure, ``vass render --led-peak``) keeps its
colour in the core: the colour is read there, not only from the faint halo beyond it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vass.cli.main import main
from vass.tracking import track


@pytest.fixture(scope="module")
def unclipped_scene(tmp_path_factory):
    """The two-robot scene at quarter size, 2 s, every light's strongest channel at 0.4 of
    saturation (red, blue; green, white)."""
    scene = tmp_path_factory.mktemp("scene")
    assert main(["simulate", "--scene", "two-robots", "-o", str(scene), "--duration", "3",
                 "--quiet"]) == 0
    out = tmp_path_factory.mktemp("unclipped") / "video.mp4"
    assert main(["render", str(scene), "--scale", "4", "--duration", "2", "--led-peak", "0.4",
                 "-o", str(out), "--quiet"]) == 0
    return out.parent


def test_unclipped_lights_are_named_from_their_core(unclipped_scene):
    folder = unclipped_scene
    lights = track(folder / "video.mp4", folder / "camera.json",
                   marker=folder / "marker.json").lights
    marker = json.loads((folder / "marker.json").read_text())
    for robot in marker["robots"]:
        for index, light in enumerate(robot["lights"]):
            mine = lights[(lights.robot == robot["name"]) & (lights.light == index)]
            measured = mine.dropna(subset=["cb"])
            assert len(measured) > 0
            assert (measured.colour == light["colour"]).all()
            chroma = np.median(np.hypot(measured.cb, measured.cr))
            if light["colour"] == "white":
                assert chroma < 1.0  # grey to within the noise
            else:
                # Measured at peaks 0.2 and 0.5: 8-20 codes of chroma read from the core, 2.4-9
                # from the halo beyond a 1.5 px core as before (docs/markers.md).
                assert chroma >= 7.0, (robot["name"], index, chroma)
