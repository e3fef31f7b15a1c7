"""A one-worker embedded cluster runs in the command's own process (``LocalCluster(processes=
False)``): the same results as ``vass track`` + ``vass align``, and a run on its thread stops at
its next frame when the cluster is closed (Ctrl-C, a stop signal)."""

from __future__ import annotations

import json
import os
import time

import pytest
from helpers.campaign_compare import assert_same_headline

from vass.campaign.engine import ClusterStart, dask_client
from vass.campaign.tasks import FrameCounter, RunStopped

#: Frames the stand-in run counts at most (0.02 s each: 20 s) before it ends by itself.
STAND_IN_FRAMES = 1000
#: What the stand-in run did: a module's list, which a task in this process shares (a task's
#: arguments are copied on their way through the scheduler, even in process).
EVENTS: list[str] = []


def _counting_run() -> str:
    """A run's frame loop without a video: counts frames until told to stop."""
    events = EVENTS
    events.append("started")
    counter = FrameCounter("stand-in")
    try:
        for index in range(STAND_IN_FRAMES):
            counter.add(index, None, None)
            time.sleep(0.02)
    except RunStopped:
        events.append("stopped")
        return "stopped"
    events.append("finished")
    return "finished"


@pytest.mark.cluster
def test_a_run_on_the_in_process_worker_stops_at_its_next_frame_when_the_cluster_closes():
    EVENTS.clear()
    started = ClusterStart(1, processes=False)
    with dask_client(started=started, close_started=False) as client:
        future = client.submit(_counting_run, pure=False)
        while not EVENTS and not future.done():
            time.sleep(0.01)
        assert list(client.run(os.getpid).values()) == [os.getpid()]
        client.cancel([future])
    started.close()
    assert EVENTS == ["started", "stopped"]
    # a new in-process cluster runs its runs to the end again
    started = ClusterStart(1, processes=False)
    try:
        with dask_client(started=started, close_started=False) as client:
            quick = client.submit(_short_run, pure=False)
            assert quick.result() == 3
    finally:
        started.close()


def _short_run() -> int:
    counter = FrameCounter("short")
    for index in range(3):
        counter.add(index, None, None)
    return counter.frames


def test_an_in_process_cluster_has_one_worker():
    with pytest.raises(ValueError, match="one worker"):
        ClusterStart(2, processes=False)


@pytest.mark.cluster
def test_a_one_worker_campaign_runs_in_this_process_with_the_loops_results(
        footage, one_by_one, tmp_path, capfd):
    import vass

    clip = footage.clips["st"]
    campaign = tmp_path / "campaign.csv"
    campaign.write_text("name,video,log,calibration\n"
                        f"st-1,{clip}/footage/video.mp4,{clip}/run/log.csv,"
                        f"{clip}/footage/camera.json\n", encoding="utf-8")
    summary = vass.batch(campaign, tmp_path / "out", workers=1, progress=True, figures=False,
                         bag_format=None).summary
    lines = [line for line in capfd.readouterr().err.splitlines()
             if line.startswith("vass: engine:")]
    assert len(lines) == 1 and ", in this process (" in lines[0], lines
    record = json.loads((tmp_path / "out" / "runs" / "st-1" / "run.json").read_text())
    assert record["worker"].endswith(f":{os.getpid()}")
    assert list(summary["status"]) == ["ok"]
    assert_same_headline(summary, one_by_one.loc[["st-1"]])
    assert not list((tmp_path / "out" / "runs").glob(".*"))  # no staging folder left behind
