"""A campaign on a real Dask cluster (``dask scheduler`` and two ``dask worker`` processes on
127.0.0.1): one worker is killed mid-run, the campaign still completes with the same summary as
the runs done one by one, and a second invocation does nothing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from helpers.campaign_compare import assert_same_headline

# a campaign on the cluster, after the footage and the runs one by one when run first
pytestmark = [pytest.mark.cluster, pytest.mark.timeout(600)]

#: Bounds on every wait, so that a broken cluster fails the test instead of hanging it (s).
START_TIMEOUT_S = 60
CAMPAIGN_TIMEOUT_S = 240
#: A process still running this long after SIGTERM is killed (s).
STOP_TIMEOUT_S = 3
DASK = str(Path(sys.executable).with_name("dask"))
VASS = str(Path(sys.executable).with_name("vass"))
#: What the Dask nanny's pre-spawn-environ would set; a worker without a nanny gets it here.
ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def _wait_for(condition, timeout: float, what: str, poll: float = 0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture()
def cluster(tmp_path):
    """A scheduler and two single-threaded workers without nannies (so that killing a worker's
    process loses it for good), all on 127.0.0.1; always stopped at the end."""
    from distributed import Client

    scheduler_file = tmp_path / "scheduler.json"
    env = {**os.environ, **ONE_THREAD}
    processes: dict[str, subprocess.Popen] = {}
    logs = {name: open(tmp_path / f"{name}.log", "w") for name in ("scheduler", "w1", "w2")}
    try:
        processes["scheduler"] = subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(scheduler_file)], stdout=logs["scheduler"],
            stderr=subprocess.STDOUT, env=env)
        _wait_for(lambda: scheduler_file.is_file() and scheduler_file.stat().st_size,
                  START_TIMEOUT_S, "the scheduler")
        address = json.loads(scheduler_file.read_text())["address"]
        for name in ("w1", "w2"):
            processes[name] = subprocess.Popen(
                [DASK, "worker", address, "--nthreads", "1", "--no-nanny", "--host",
                 "127.0.0.1", "--no-dashboard", "--name", name, "--death-timeout", "60"],
                stdout=logs[name], stderr=subprocess.STDOUT, env=env)
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=START_TIMEOUT_S)
        yield address, processes
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.terminate()
        for process in processes.values():
            try:
                process.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=10)
        for log in logs.values():
            log.close()


@pytest.mark.slow
def test_a_lost_worker_is_retried_and_a_resume_does_nothing(cluster, footage, one_by_one,
                                                            tmp_path):
    address, processes = cluster
    out = tmp_path / "out"
    workers = {processes[n].pid: n for n in ("w1", "w2")}
    command = [VASS, "batch", str(footage.campaign), "-o", str(out), "--scheduler", address,
               "--quiet"]
    batch = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        def staged_on_a_worker():
            for folder in (out / "runs").glob(".*.partial-*"):
                pid = int(folder.name.rsplit(".partial-", 1)[1].split("-")[0])
                if pid in workers:
                    return folder.name[1:].split(".partial-")[0], pid
            return None

        victim_run, victim = _wait_for(staged_on_a_worker, CAMPAIGN_TIMEOUT_S,
                                       "a run to start on a worker", poll=0.01)
        os.kill(victim, signal.SIGKILL)
        processes[workers[victim]].wait(timeout=10)
        _, err = batch.communicate(timeout=CAMPAIGN_TIMEOUT_S)
    finally:
        if batch.poll() is None:
            batch.kill()
            batch.wait(timeout=10)
    assert batch.returncode == 0, err
    summary = pd.read_csv(out / "summary.csv", dtype={"repetition": str})
    assert list(summary["status"]) == ["ok"] * 4, summary[["name", "status", "reason"]]
    assert_same_headline(summary, one_by_one)
    record = json.loads((out / "runs" / victim_run / "run.json").read_text())
    assert not record["worker"].endswith(f":{victim}")  # done again by the other worker
    assert not list((out / "runs").glob(".*"))  # the lost worker's staging folder is gone

    stamps = {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("*") if p.is_file()}
    again = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert again.returncode == 0, again.stderr
    # nothing is run again (how fast a resume is belongs to benchmarks/, not to a test)
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    pd.testing.assert_frame_equal(pd.read_csv(out / "summary.csv", dtype={"repetition": str}),
                                  summary)


@pytest.mark.slow
def test_a_chunk_on_a_lost_worker_is_retried_and_the_track_equals_one_pass(cluster, footage,
                                                                            tmp_path):
    """A run split into chunks (``--split-minutes``): the worker tracking one of its chunks (not
    the one running the run's own task) is killed; the chunk is run again on the other worker
    and the stitched track is still the one-pass track."""
    import numpy as np
    from distributed import Client

    import vass

    address, processes = cluster
    clip = footage.clips["st"]
    campaign = tmp_path / "campaign.csv"
    campaign.write_text("name,video,log,calibration\n"
                        f"st-1,{clip}/footage/video.mp4,{clip}/run/log.csv,"
                        f"{clip}/footage/camera.json\n", encoding="utf-8")
    out = tmp_path / "out"
    command = [VASS, "batch", str(campaign), "-o", str(out), "--scheduler", address,
               "--split-minutes", "0.04", "--no-figures", "--bag", "none", "--quiet"]
    batch = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with Client(address, timeout="30s") as client:
            pids = client.run(os.getpid)  # worker address -> process id

            def chunk_on_another_worker():
                parents = {int(f.name.rsplit(".partial-", 1)[1].split("-")[0])
                           for f in (out / "runs").glob(".*.partial-*")}
                for worker, keys in client.processing().items():
                    pid = pids.get(worker)
                    if pid not in parents and any(str(k).startswith("vass-chunk") for k in keys):
                        return pid
                return None

            victim = _wait_for(chunk_on_another_worker, CAMPAIGN_TIMEOUT_S,
                               "a chunk on the worker without the run's task", poll=0.01)
        os.kill(victim, signal.SIGKILL)
        _, err = batch.communicate(timeout=CAMPAIGN_TIMEOUT_S)
    finally:
        if batch.poll() is None:
            batch.kill()
            batch.wait(timeout=10)
    assert batch.returncode == 0, err
    record = json.loads((out / "runs" / "st-1" / "run.json").read_text())
    assert record["status"] == "ok" and record["chunks"] > 1
    from vass.formats.track_csv import write_track_csv

    one = vass.track(clip / "footage" / "video.mp4", clip / "footage" / "camera.json",
                     threads=False).table
    expected = pd.read_csv(write_track_csv(one, tmp_path / "one-pass.csv"))
    stitched = pd.read_csv(out / "runs" / "st-1" / "track.csv")
    assert (stitched["flag"] == expected["flag"]).all()
    for column in ("frame", "t", "u", "v", "x", "y", "sigma_x", "sigma_y"):
        np.testing.assert_allclose(stitched[column], expected[column], rtol=0, atol=1e-9,
                                   err_msg=column)
