"""The bad-input matrix's campaign cases (``vass batch``) and ``--workers`` bounds (issue 18:
items 8, 13, 15 and 16's stale set-aside result), run in-process by ``run_matrix_case``.

Cases that need no Dask cluster: a campaign whose runs are all done starts none, so resuming,
restoring a set-aside result and reporting earlier failures are shown here on a campaign
finished once by this module's fixture (its runs done in this process with
:func:`vass.campaign.tasks.process_run`, as a worker does them).  What only a real cluster or
process shows (signals, a scheduler that is not Dask, a log file's stderr) is in
``test_processes_batch.py``.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pandas as pd
import pytest
from helpers.matrix import TRACK, Case, Q, in_turn, write_text

#: The prepared campaign's folder, set by the ``finished`` fixture (a case's setup has only
#: its workspace).
PREPARED: dict[str, Path] = {}
#: A campaign of the world's clip: r1 is a real run (the clip is rendered 0.3 s after the
#: log's clock: 3 s are too short for the offset search), r2's log is not a log (it fails).
CAMPAIGN = ("name,video,log,calibration,time_offset\n"
            "r1,../clip/video.mp4,../short/log.csv,../clip/camera.json,0.3\n"
            "r2,../clip/video.mp4,../clip/camera.json,../clip/camera.json,0.3\n")


def _many_rows(rows: int) -> str:
    """``rows`` rows on the one clip; the last one's log does not exist."""
    lines = ["name,video,log,calibration"]
    lines += [f"r{k},clip/video.mp4,short/log.csv,clip/camera.json" for k in range(rows - 1)]
    lines.append(f"r{rows - 1},clip/video.mp4,short/missing.csv,clip/camera.json")
    return "\n".join(lines) + "\n"


#: Video headers and calibrations read by the last case (see _count_probes).
PROBES: dict[str, int] = {}


def _count_probes(monkeypatch) -> None:
    import calib.calibration
    import vass.video

    PROBES.clear()
    for owner, name in ((vass.video, "VideoSource"), (calib.calibration.Calibration, "load")):
        original = getattr(owner, name)

        def counted(*args, _original=original, _name=name, **kwargs):
            PROBES[_name] = PROBES.get(_name, 0) + 1
            return _original(*args, **kwargs)

        monkeypatch.setattr(owner, name, counted)


def _probed_once(ws: Path, result) -> None:
    # 2,000 rows on one video and one calibration: each is read once (before, once per row)
    assert PROBES == {"VideoSource": 1, "load": 1}, PROBES


def _same_track_as_one_pass(ws: Path, result) -> None:
    one_pass = pd.read_csv(ws / "clip" / "track.csv")
    pd.testing.assert_frame_equal(pd.read_csv(ws / "t.csv"), one_pass)


CASES = [
    Case("track: --workers 1000 on a 3 s clip (bounded by the cores and the one chunk)",
         [*TRACK, "-o", "t.csv", "--workers", "1000", *Q], 0,
         r"vass: warning: --workers 1000: using 1 worker \(this machine has \d+ cores? and "
         r"there is 1 chunk of at least a minute in the 3 s recording",
         creates=("t.csv", "t.json"), uses=("clip",), check=_same_track_as_one_pass,
         doc="item 8: no cluster of 1000 workers; one pass, the same track"),
    Case("batch: --workers 0", ["batch", "c.csv", "-o", "out", "--workers", "0", *Q], 2,
         "--workers must be at least 1", uses=(), setup=write_text("c.csv", "name\n")),
    Case("batch: 2,000 rows on one video, the last row's log missing (each file read once)",
         ["batch", "c.csv", "-o", "out", *Q], 2,
         r"line 2001 \(r1999\): log 'short/missing.csv' not found",
         uses=("clip", "short"), setup=write_text("c.csv", _many_rows(2000)),
         patch=_count_probes, check=_probed_once,
         doc="item 15: the video's header and the calibration are read once, not per row"),
]


# --- cases on a campaign finished once -----------------------------------------------------


@pytest.fixture(scope="module")
def finished(world, tmp_path_factory) -> Path:
    """``camp/`` with CAMPAIGN.csv and ``out/``: r1 done, r2 failed (its failure recorded),
    as a first ``vass batch`` leaves them (without its summary files)."""
    from vass.campaign.engine import _keep, plan
    from vass.campaign.manifest import read_campaign
    from vass.campaign.tasks import RunOptions, process_run

    root = tmp_path_factory.mktemp("finished")
    for part in ("clip", "short"):
        shutil.copytree(world / part, root / part)
    camp = root / "camp"
    camp.mkdir()
    (camp / "campaign.csv").write_text(CAMPAIGN, encoding="utf-8")
    options = RunOptions(figures=False, bag_format=None)
    campaign = read_campaign(camp / "campaign.csv")
    hashes, _ = plan(campaign, camp / "out", options)
    for spec in campaign.runs:
        record = process_run(spec, spec.calibration, str(camp / "out"), options,
                             hashes[spec.name])
        _keep(camp / "out", record)
        assert record["status"] == ("ok" if spec.name == "r1" else "failed"), record
    PREPARED["camp"] = camp
    return camp


def _prepared(ws: Path) -> None:
    shutil.copytree(PREPARED["camp"], ws / "camp", symlinks=True)


def _interrupted_replacement(ws: Path) -> None:
    """r1's replacement stopped between its two renames: its complete result set aside."""
    runs = ws / "camp" / "out" / "runs"
    (runs / "r1").rename(runs / ".r1.old-0123abcd")


def _stale_link(ws: Path) -> None:
    """A set-aside r1 that is a link to a folder of the user's, left by an older vass."""
    (ws / "mine").mkdir()
    (ws / "mine" / "notes.txt").write_text("the user's\n")
    (ws / "camp" / "out" / "runs" / ".r1.old-0123abcd").symlink_to(ws / "mine")


def _restored(ws: Path, result) -> None:
    runs = ws / "camp" / "out" / "runs"
    assert sorted(p.name for p in runs.iterdir()) == ["r1"]
    assert (runs / "r1" / "run.json").is_file()
    # skipped, not done again: its inputs and options are unchanged
    assert "2 runs: 0 done, 2 unchanged and skipped" in result.stdout, result.stdout


def _link_removed_not_its_target(ws: Path, result) -> None:
    runs = ws / "camp" / "out" / "runs"
    assert sorted(p.name for p in runs.iterdir()) == ["r1"]
    assert (ws / "mine" / "notes.txt").read_text() == "the user's\n"


def _one_failure_line_summary_on_stdout(ws: Path, result) -> None:
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vass: run 'r2' failed (recorded earlier"), \
        lines
    assert result.stdout.startswith("vass batch: 2 runs: 0 done, 2 unchanged and skipped, "
                                    "1 failed"), result.stdout


BATCH = ["batch", "camp/campaign.csv", "-o", "camp/out", "--no-figures", "--bag", "none"]
#: What the campaign-level step writes when every run is done.
SUMMARY = ("camp/out/summary.csv", "camp/out/summary.parquet", "camp/out/statistics.csv",
           "camp/out/report.html", "camp/out/figures/campaign.png")

FINISHED_CASES = [
    Case("batch: a replacement interrupted between its renames (the earlier result set aside)",
         BATCH, 1, "vass: run 'r2' failed", uses=("clip", "short"),
         setup=in_turn(_prepared, _interrupted_replacement), check=_restored,
         doc="item 16: the complete result is put back and the run skipped; nothing stale"),
    Case("batch: a stale set-aside result that is a link (removed, its target kept)",
         BATCH, 1, "vass: run 'r2' failed", uses=("clip", "short"),
         setup=in_turn(_prepared, _stale_link), check=_link_removed_not_its_target,
         doc="item 16: runs/.r1.old-* removed as a link"),
    Case("batch: a failure recorded earlier: said once, the summary on stdout",
         BATCH, 1, None, uses=("clip", "short"), setup=_prepared,
         check=_one_failure_line_summary_on_stdout,
         doc="item 13: one vass: line per failed run; the account of the campaign on stdout"),
]


def _runs_files(ws_camp: Path, folder: str) -> tuple[str, ...]:
    return tuple(f"camp/out/runs/{folder}/{p.relative_to(ws_camp / 'out' / 'runs' / 'r1')}"
                 for p in sorted((ws_camp / "out" / "runs" / "r1").rglob("*")) if p.is_file())


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case, run_matrix_case):
    run_matrix_case(case)


@pytest.mark.parametrize("case", FINISHED_CASES, ids=[c.id for c in FINISHED_CASES])
def test_finished_campaign_case(case, finished, run_matrix_case):
    creates, replaces = SUMMARY, ()
    if "interrupted" in case.id:  # the set-aside files are back under the run's name
        creates += _runs_files(finished, "r1")
        replaces = (*_runs_files(finished, ".r1.old-0123abcd"), "camp/out/runs/.r1.old-0123abcd/")
    elif "link" in case.id:
        replaces = ("camp/out/runs/.r1.old-0123abcd/",)
    run_matrix_case(dataclasses.replace(case, creates=creates, replaces=replaces))


# --- the pieces, directly ------------------------------------------------------------------


def test_workers_are_bounded_by_the_cores_and_the_tasks():
    import warnings

    from dask.system import CPU_COUNT

    from vass.campaign.engine import bounded_workers
    from vass_base.errors import VassWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert bounded_workers(1000, tasks=3, what="runs to do") == min(CPU_COUNT, 3)
        assert bounded_workers(None, tasks=1) == 1  # the default is bounded silently
        assert bounded_workers(1, tasks=5) == 1
    said = [str(w.message) for w in caught if issubclass(w.category, VassWarning)]
    assert len(said) == 1 and said[0].startswith(f"--workers 1000: using {min(CPU_COUNT, 3)} "
                                                 "worker"), said


def test_a_replacement_interrupted_between_its_renames_keeps_the_earlier_result(
        tmp_path, monkeypatch):
    from vass.campaign import tasks

    runs = tmp_path / "runs"
    (runs / "r1").mkdir(parents=True)
    (runs / "r1" / "run.json").write_text('{"status": "ok", "hash": "earlier"}')
    staging = runs / ".r1.partial-1-abcd"
    staging.mkdir()
    (staging / "run.json").write_text('{"status": "ok", "hash": "new"}')
    renames = []
    original = tasks.os.rename

    def rename(source, target):  # Ctrl-C lands after the first of the two renames
        renames.append(target)
        if len(renames) == 2:
            raise KeyboardInterrupt
        original(source, target)

    monkeypatch.setattr(tasks.os, "rename", rename)
    with pytest.raises(KeyboardInterrupt):
        tasks._publish(staging, runs / "r1")
    monkeypatch.setattr(tasks.os, "rename", original)
    assert not (runs / "r1").exists() and tasks.set_aside_names(runs) == {"r1"}
    tasks.restore_set_aside(runs, "r1")
    assert (runs / "r1" / "run.json").read_text() == '{"status": "ok", "hash": "earlier"}'
    assert tasks.set_aside_names(runs) == set()


def test_a_result_that_is_a_link_is_replaced_as_a_link(tmp_path):
    from vass.campaign import tasks

    runs, elsewhere = tmp_path / "runs", tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "run.json").write_text("the user's")
    runs.mkdir()
    (runs / "r1").symlink_to(elsewhere)
    staging = runs / ".r1.partial-1-abcd"
    staging.mkdir()
    (staging / "run.json").write_text("new")
    tasks._publish(staging, runs / "r1")
    assert sorted(p.name for p in runs.iterdir()) == ["r1"]  # no .r1.old-* link left
    assert not (runs / "r1").is_symlink() and (runs / "r1" / "run.json").read_text() == "new"
    assert (elsewhere / "run.json").read_text() == "the user's"
