"""Who imports whom (docs/architecture.md): checked on a fresh interpreter, module by module."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("cv2", "av", "matplotlib")


def _loaded_after(statement: str) -> list[str]:
    code = f"import sys, json; {statement}; print(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout)


def test_the_simulator_core_takes_only_vass_metrics_from_vass():
    loaded = _loaded_after("import sim.metrics, sim.montecarlo, sim.api")
    from_vass = [m for m in loaded if m == "vass" or m.startswith("vass.")]
    assert all(m in ("vass", "vass.metrics") or m.startswith("vass.metrics.")
               for m in from_vass), from_vass
    assert not [m for m in loaded if m.split(".")[0] in HEAVY]


@pytest.mark.parametrize("module", ["calib.marker", "sim.defaults", "vass_base",
                                    "vass_base.marker_file"])
def test_the_shared_defaults_are_light(module):
    loaded = _loaded_after(f"import {module}")
    assert not [m for m in loaded if m.split(".")[0] in HEAVY + ("numpy",)]


def test_calib_imports_nothing_of_sim_or_vass():
    loaded = _loaded_after("import calib.calibration, calib.grid")
    assert not [m for m in loaded if m.split(".")[0] in ("sim", "vass")]
