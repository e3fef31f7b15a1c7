"""The public API, checked as python-control checks its own: every public function and options
class documents exactly the parameters its signature has (numpydoc ``Parameters``), shows every
option in its signature (no ``**options``), refuses keywords it does not know, and validates its
options when they are made, not later; every result class documents every field."""

from __future__ import annotations

import inspect

import numpy as np
import pandas as pd
import pytest
from helpers.docstrings import documented_fields, documented_parameters, signature_parameters

import calib
import sim
import vass
from calib.grid import FitConfig, GridDetectionConfig
from sim.figures import comparison_figure, monte_carlo_figure
from sim.render import RenderOptions
from sim.render.encoder import EncoderSettings
from sim.render.timing import VideoClock
from vass.actionshot import draw_light_trail, draw_strobe
from vass.alignment import AlignOptions, align_files
from vass.alignment.align_log import AlignmentResult, align_steps
from vass.alignment.identity import assign_logs
from vass.demo.config import DemoConfig
from vass.detection import DetectionConfig
from vass.figures.alignment import write_alignment_figures
from vass.figures.demo import plot_demo_summary
from vass.grid_calibration import calibrate_file
from vass.grid_calibration.figure import plot_calibration
from vass.logs import as_robot_log, read_log
from vass.tracking.result import TrackResult
from vass.tracking.track_video import TrackOptions
from vass.tracking.tracker import TrackerConfig
from vass_base.errors import InputError

PUBLIC_FUNCTIONS = {
    "vass.track": vass.track, "vass.align": vass.align, "vass.calibrate": vass.calibrate,
    "vass.batch": vass.batch, "vass.TrackResult.write": TrackResult.write,
    "vass.AlignmentResult.write": AlignmentResult.write,
    "vass.alignment.identity.assign_logs": assign_logs,
    "vass.simulate": vass.simulate, "sim.simulate": sim.simulate,
    "sim.run_monte_carlo": sim.run_monte_carlo,
    "calib.Calibration.load": calib.Calibration.load,
    "calib.Calibration.to_floor": calib.Calibration.to_floor,
    "calib.Calibration.to_pixel": calib.Calibration.to_pixel,
    "vass.grid_calibration.calibrate_file": calibrate_file,
    "vass.alignment.align_files": align_files,
    "vass.alignment.align_log.align_steps": align_steps,
    "vass.logs.read_log": read_log,
    "vass.figures.alignment.write_alignment_figures": write_alignment_figures,
    "vass.figures.demo.plot_demo_summary": plot_demo_summary,
    "vass.grid_calibration.figure.plot_calibration": plot_calibration,
    "vass.actionshot.draw_light_trail": draw_light_trail,
    "sim.figures.comparison_figure": comparison_figure,
    "sim.figures.monte_carlo_figure": monte_carlo_figure,
    "vass.actionshot.draw_strobe": draw_strobe,
    "vass.logs.as_robot_log": as_robot_log,
    "sim.write_run": sim.write_run, "sim.read_run": sim.read_run,
}
OPTION_CLASSES = {
    "AlignOptions": AlignOptions, "TrackOptions": TrackOptions, "TrackerConfig": TrackerConfig,
    "vass.detection.DetectionConfig": DetectionConfig, "calib.grid.FitConfig": FitConfig,
    "calib.grid.GridDetectionConfig": GridDetectionConfig, "RenderOptions": RenderOptions,
    "VideoClock": VideoClock, "EncoderSettings": EncoderSettings,
}


#: Packages whose ``__all__`` is public API: every function they export is checked too.
PUBLIC_MODULES = ("vass", "sim", "calib", "vass.alignment", "vass.logs", "vass.metrics",
                  "vass.formats", "vass.actionshot", "vass.grid_calibration", "vass.tracking",
                  "vass.detection", "vass.figures", "vass.video", "calib.grid", "sim.render")


def _exported_functions() -> dict[str, object]:
    import importlib

    out = {}
    for module_name in PUBLIC_MODULES:
        module = importlib.import_module(module_name)
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isfunction(obj):
                out[f"{module_name}.{name}"] = obj
    return out


EXPORTED_FUNCTIONS = _exported_functions()


@pytest.mark.parametrize("name", list(PUBLIC_FUNCTIONS) + list(OPTION_CLASSES))
def test_the_docstring_documents_exactly_the_signature(name):
    obj = PUBLIC_FUNCTIONS.get(name) or OPTION_CLASSES[name]
    assert documented_parameters(obj) == signature_parameters(obj)


@pytest.mark.parametrize("name", sorted(EXPORTED_FUNCTIONS))
def test_every_exported_function_documents_its_signature(name):
    function = EXPORTED_FUNCTIONS[name]
    assert documented_parameters(function) == signature_parameters(function)


@pytest.mark.parametrize("name", sorted(set(PUBLIC_FUNCTIONS) | set(EXPORTED_FUNCTIONS)))
def test_every_option_is_in_the_signature(name):
    """No ``**options``: ``help()`` and ``inspect.signature`` show every keyword a public
    function takes."""
    function = PUBLIC_FUNCTIONS.get(name) or EXPORTED_FUNCTIONS[name]
    hidden = [p.name for p in inspect.signature(function).parameters.values()
              if p.kind == p.VAR_KEYWORD]
    assert not hidden, f"{name} takes **{hidden[0]}"


def _public_dataclasses() -> dict[str, type]:
    """Every dataclass of the product packages (vass_base, calib, sim, vass) whose name is
    public, by its module path."""
    import dataclasses
    import importlib
    import pkgutil

    import vass_base

    out = {}
    for package in (vass_base, calib, sim, vass):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            module = importlib.import_module(info.name)
            for name, obj in vars(module).items():
                if (inspect.isclass(obj) and dataclasses.is_dataclass(obj)
                        and obj.__module__ == module.__name__ and not name.startswith("_")):
                    out[f"{module.__name__}.{name}"] = obj
    return out


DATACLASSES = _public_dataclasses()


@pytest.mark.parametrize("name", sorted(DATACLASSES))
def test_every_dataclass_documents_every_field(name):
    """Results and configs alike: each public field is named in the class's numpydoc
    Parameters or Attributes section."""
    import dataclasses

    cls = DATACLASSES[name]
    fields = {f.name for f in dataclasses.fields(cls) if not f.name.startswith("_")}
    assert fields - documented_fields(cls) == set()


@pytest.mark.parametrize("cls", [TrackResult, AlignmentResult], ids=lambda c: c.__name__)
def test_the_results_of_the_entry_points_document_their_properties_too(cls):
    properties = {name for name, value in vars(cls).items()
                  if isinstance(value, property) and not name.startswith("_")}
    assert properties - documented_fields(cls) == set()


def test_track_result_says_what_it_holds():
    import dataclasses

    names = [f.name for f in dataclasses.fields(TrackResult)]
    assert names == ["table", "lights"]
    assert {"info", "camera_motion"} <= set(dir(TrackResult))
    parameters = inspect.signature(vass.track).parameters
    for option in ("marker", "marker_height", "interpolate_gaps", "threshold", "method",
                   "detection", "tracker", "max_frames", "exposure_file"):
        assert parameters[option].kind == inspect.Parameter.KEYWORD_ONLY


@pytest.mark.parametrize("name", ["vass.track", "vass.align", "vass.calibrate", "vass.simulate"])
def test_the_entry_points_are_the_real_functions(name):
    function = PUBLIC_FUNCTIONS[name]
    # not a wrapper: its module is where the work is, and its parameters are visible
    assert not function.__module__.startswith(("vass.__init__", "sim.__init__"))
    assert function.__module__ not in ("vass", "sim")
    parameters = inspect.signature(function).parameters
    assert len([p for p in parameters.values() if p.kind != p.VAR_KEYWORD]) >= 2


def test_the_lazy_entry_points_load_nothing_heavy():
    import subprocess
    import sys

    code = ("import sys, vass, sim, calib; "
            "print(sorted(m for m in ('cv2', 'av', 'matplotlib', 'scipy') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.strip() == "[]"


@pytest.mark.parametrize("call", [
    lambda: vass.track("video.mp4", "calib.json", bogus=1),
    lambda: vass.align("track.csv", "log.csv", bogus=1),
    lambda: vass.calibrate("grid.png", bogus=1),
    lambda: sim.simulate("host", bogus=1),
    lambda: AlignOptions(bogus=1),
    lambda: TrackOptions.from_keywords(bogus=1),
], ids=["track", "align", "calibrate", "simulate", "AlignOptions", "TrackOptions"])
def test_unknown_keywords_are_refused_before_any_work(call):
    with pytest.raises(TypeError, match="bogus"):
        call()


@pytest.mark.parametrize("make", [
    lambda: AlignOptions(search_step_s=-1),
    lambda: AlignOptions(smoothing_s=0),
    lambda: AlignOptions(odometry_model="kalman"),
    lambda: AlignOptions(lever_arm=(0.1,)),
    lambda: AlignOptions(rpe_distances_m=(1.0, -2.0)),
    lambda: AlignOptions(min_correlation=2.0),
    lambda: TrackOptions(marker_height=-0.3),
    lambda: TrackOptions(interpolate_gaps=-1),
    lambda: TrackerConfig(max_speed=0.0),
    lambda: DetectionConfig(method="nearest"),
    lambda: FitConfig(camera_height=-3.0),
    lambda: FitConfig(camera_height_sigma=0.0),
    lambda: VideoClock(fps=0),
    lambda: DemoConfig(controllers=("host", "mpc")),
    lambda: EncoderSettings(maxrate=0),
], ids=["search_step_s", "smoothing_s", "odometry_model", "lever_arm", "rpe_distances_m",
        "min_correlation", "marker_height", "interpolate_gaps", "max_speed", "method",
        "camera_height", "camera_height_sigma", "fps", "demo_controllers", "maxrate"])
def test_options_are_validated_when_made(make):
    with pytest.raises(InputError):
        make()


def test_library_errors_name_no_command_line_flag(tmp_path):
    """A Python caller is told about the parameter, not about ``--time-offset``."""
    t = np.arange(0.0, 5.0, 0.01)
    log = pd.DataFrame({"t": t, "x": 0.0, "y": 0.0, "theta": 0.0})
    track = pd.DataFrame({"frame": np.arange(len(t)), "t": t, "u": np.nan, "v": np.nan,
                          "x": 0.0, "y": 0.0, "flag": "ok", "sigma_x": 5e-4, "sigma_y": 5e-4})
    with pytest.raises(InputError) as caught:
        vass.align(track, log)  # a robot that never moves: the offset cannot be found
    assert "--" not in str(caught.value)
    assert "time_offset_s" in str(caught.value)


def test_writers_take_the_data_first_and_refuse_the_other_order(tmp_path):
    from vass.formats import write_tum
    from vass_base.atomic import write_json_atomic, write_text_atomic

    target = tmp_path / "out.json"
    with pytest.raises(TypeError, match="after the data"):
        write_json_atomic(target, {"a": 1})
    with pytest.raises(TypeError, match="text comes first"):
        write_text_atomic(target, "x")
    with pytest.raises(TypeError, match="after the data"):
        write_tum(target, np.zeros(3), np.zeros((3, 2)))
    assert not target.exists()
    write_json_atomic({"a": 1}, target)
    assert target.read_text() == '{\n  "a": 1\n}\n'


@pytest.mark.parametrize("name", ["vass.track", "vass.align", "vass.calibrate",
                                  "vass.grid_calibration.calibrate_file",
                                  "vass.alignment.align_files", "sim.run_monte_carlo"])
def test_progress_is_a_bool_everywhere(name):
    parameter = inspect.signature(PUBLIC_FUNCTIONS[name]).parameters["progress"]
    assert parameter.default is False and parameter.annotation in (bool, "bool")
