"""Two renders in one folder: neither overwrites the other's files, and a track takes only
its own video's (issue 18 item 6).

Before: the second render overwrote the first's truth_px.csv, camera.json, render.json and
grid.png, kept its exposure.csv, and ``vass track b.mp4`` took a's exposures.
"""

from __future__ import annotations

import json
import shutil
import warnings

import pytest

from vass.cli.main import main
from vass.tracking.frame_timing import resolve_timing
from vass.video.sidecars import ForeignSidecarWarning, find_sidecar
from vass_base.render_files import sidecar_paths

QUICK = ["--scale", "4", "--duration", "0.4", "--quiet"]
PLAIN = ("truth_px.csv", "camera.json", "grid.png", "render.json")


def _render(run, out, *extra):
    assert main(["render", str(run), "-o", str(out), *QUICK, *extra]) == 0


@pytest.fixture(scope="module")
def two_renders(circle_run, tmp_path_factory):
    """a.mp4 with a 1/120 s exposure, then b.mp4 (the camera's exposure) into one folder."""
    folder = tmp_path_factory.mktemp("shared")
    _render(circle_run, folder / "a.mp4", "--exposure", "1/120")
    before = {name: (folder / name).read_bytes() for name in (*PLAIN, "exposure.csv")}
    _render(circle_run, folder / "b.mp4", "--clock-offset", "0.3")
    return folder, before


def _timing(folder, video):
    from calib import Calibration

    calib = Calibration.load(folder / ("camera.json" if video == "a.mp4" else "b.camera.json"))
    return resolve_timing(calib, folder / video, frames=11)


def test_the_second_render_leaves_the_firsts_files_as_they_were(two_renders):
    folder, before = two_renders
    for name, data in before.items():
        assert (folder / name).read_bytes() == data, name
    for name in PLAIN:
        assert (folder / f"b.{name}").is_file()
    assert not (folder / "b.exposure.csv").exists()  # b has no exposure schedule
    assert json.loads((folder / "b.render.json").read_text())["video"] == "b.mp4"
    assert json.loads((folder / "render.json").read_text())["video"] == "a.mp4"


def test_each_video_takes_its_own_exposures(two_renders):
    folder, _ = two_renders
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a = _timing(folder, "a.mp4")
    assert a.exposure_source.endswith("exposure.csv")
    assert a.exposure(3, 0.1) == pytest.approx(1 / 120)
    with pytest.warns(ForeignSidecarWarning, match="belongs to a.mp4"):
        b = _timing(folder, "b.mp4")
    assert b.exposure_source == "calib.json"


def test_vass_track_b_says_whose_exposures_it_skipped(two_renders, tmp_path, capsys):
    folder, _ = two_renders
    out = tmp_path / "b_track.csv"
    code = main(["track", str(folder / "b.mp4"), "--calib", str(folder / "b.camera.json"),
                 "-o", str(out), "--quiet"])
    assert code == 0
    err = capsys.readouterr().err
    assert "belongs to a.mp4" in err
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["timing"]["exposure_source"] == "calib.json"


def test_a_replaced_video_does_not_take_the_old_ones_files(two_renders, tmp_path):
    folder, _ = two_renders
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    shutil.copy(copy / "b.mp4", copy / "a.mp4")  # another a.mp4 (another size)
    with pytest.warns(ForeignSidecarWarning, match="replaced"):
        assert find_sidecar(copy / "a.mp4", "exposure.csv") is None


def test_a_re_render_of_the_same_video_replaces_its_own_files(circle_run, tmp_path):
    _render(circle_run, tmp_path / "a.mp4", "--exposure", "1/120")
    assert (tmp_path / "exposure.csv").is_file()
    _render(circle_run, tmp_path / "a.mp4")  # now without an exposure schedule
    assert not (tmp_path / "exposure.csv").exists()  # a's stale table removed
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["a.mp4", *PLAIN])


def test_files_of_those_names_that_no_render_made_are_not_overwritten(circle_run, tmp_path):
    (tmp_path / "grid.png").write_bytes(b"the user's own photo")
    names = sidecar_paths(tmp_path / "video.mp4")
    assert names["grid.png"].name == "video.grid.png"
    _render(circle_run, tmp_path / "video.mp4")
    assert (tmp_path / "grid.png").read_bytes() == b"the user's own photo"
    assert (tmp_path / "video.truth_px.csv").is_file()


def test_a_folder_of_an_older_vass_is_checked_by_frame_count(two_renders, tmp_path):
    folder, _ = two_renders
    (tmp_path / "a.mp4").write_bytes((folder / "a.mp4").read_bytes())
    shutil.copy(folder / "exposure.csv", tmp_path / "exposure.csv")  # no render.json
    from calib import Calibration

    calib = Calibration.load(folder / "camera.json")
    timing = resolve_timing(calib, tmp_path / "a.mp4", frames=11)
    assert timing.exposure_source.endswith("exposure.csv")
    with pytest.warns(ForeignSidecarWarning, match="11 frames' exposures and the video 12"):
        timing = resolve_timing(calib, tmp_path / "a.mp4", frames=12)
    assert timing.exposure_source == "calib.json"
