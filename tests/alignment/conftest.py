"""Shared fixtures of the alignment tests: a kinematic run of our own (no simulator needed) and,
when the simulator is there, one truth-fed and one odometry-fed run of the paper's scenario with
a camera track made from the simulator's true LED positions (the tracker's job is tested
elsewhere; here the track is truth at 29.97 fps plus 0.5 mm of noise, the tracker's figure)."""

from __future__ import annotations

import pytest
from helpers import kinematic as kinematic_module
from helpers.sim_tracks import CLOCK_OFFSET_S, LED_OFFSET, track_from_truth

import sim


@pytest.fixture(scope="session")
def kinematic():
    """The module tests/helpers/kinematic.py (its ``kinematic_run`` and ``rot``)."""
    return kinematic_module


@pytest.fixture(scope="session")
def make_track():
    return track_from_truth


def _simulate(feedback: str):
    return sim.simulate("host", feedback=feedback, led_offset=LED_OFFSET, seed=0)


@pytest.fixture(scope="session")
def sim_truth_run():
    """HOST on the paper's scenario, fed back with the true pose (the log is the truth)."""
    return _simulate("truth")


@pytest.fixture(scope="session")
def sim_odometry_run():
    """HOST on the paper's scenario, fed back with wheel odometry (the log drifts)."""
    return _simulate("odometry")


@pytest.fixture(scope="session")
def odometry_folder(tmp_path_factory, sim_odometry_run):
    """A run folder (log.csv, truth.csv, meta.json) plus track.csv, as the CLI sees it."""
    folder = tmp_path_factory.mktemp("odometry_run")
    sim.write_run(sim_odometry_run, folder)
    track_from_truth(sim_odometry_run.truth, CLOCK_OFFSET_S).to_csv(folder / "track.csv",
                                                                     index=False)
    return folder


@pytest.fixture(scope="session")
def odometry_report(tmp_path_factory, odometry_folder):
    """``align_files`` on the odometry run: the report folder and the result."""
    from vass.alignment import align_files

    out = tmp_path_factory.mktemp("odometry_report")
    result = align_files(odometry_folder / "track.csv", odometry_folder / "log.csv", out,
                         meta=odometry_folder / "meta.json")
    return out, result
