"""The engine's bookkeeping of results and failures, without a cluster."""

from __future__ import annotations

import json

from vass.campaign.engine import _keep, failed_record


def _result(out, name, run_hash):
    folder = out / "runs" / name
    folder.mkdir(parents=True)
    (folder / "run.json").write_text(json.dumps({"name": name, "hash": run_hash,
                                                 "status": "ok"}))
    return folder


def test_a_failure_with_new_inputs_retires_the_old_result(tmp_path):
    folder = _result(tmp_path, "x", "old")
    _keep(tmp_path, {"name": "x", "hash": "new", "status": "failed", "reason": "bad log"})
    assert not folder.exists()
    (retired,) = (tmp_path / "runs").glob(".x.superseded-*")
    assert json.loads((retired / "run.json").read_text())["hash"] == "old"
    assert json.loads(failed_record(tmp_path, "x").read_text())["reason"] == "bad log"


def test_a_lost_worker_is_not_recorded_as_a_failure_and_success_forgets_one(tmp_path):
    folder = _result(tmp_path, "y", "same")
    _keep(tmp_path, {"name": "y", "hash": "same", "status": "failed", "reason": "died",
                     "transient": True})
    assert folder.exists() and not failed_record(tmp_path, "y").exists()
    _keep(tmp_path, {"name": "y", "hash": "same", "status": "failed", "reason": "no LED"})
    assert folder.exists()  # the result of these very inputs stays
    assert failed_record(tmp_path, "y").exists()
    _keep(tmp_path, {"name": "y", "hash": "same", "status": "ok"})
    assert not failed_record(tmp_path, "y").exists()


def test_the_scheduler_comes_from_the_option_then_the_environment(monkeypatch):
    from vass.campaign.engine import scheduler_address

    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    assert scheduler_address(None) is None  # an embedded local cluster
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://10.0.0.5:8786")
    assert scheduler_address(None) == "tcp://10.0.0.5:8786"
    assert scheduler_address("tcp://127.0.0.1:9000") == "tcp://127.0.0.1:9000"


def test_an_unreachable_scheduler_is_one_line(tmp_path, footage, capsys, monkeypatch):
    import socket

    from vass.campaign import engine
    from vass.cli.main import main

    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 2)  # the real wait is 10 s
    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    code = main(["batch", str(footage.campaign), "-o", str(tmp_path / "out"), "--quiet",
                 "--scheduler", f"tcp://127.0.0.1:{port}"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert err.startswith(f"vass: error: cannot reach the Dask scheduler at 'tcp://127.0.0.1:{port}'")


def test_the_embedded_cluster_starts_beside_the_client_and_its_workers_preload(monkeypatch):
    """A cluster started on a helper thread: its workers import the modules asked for as they
    start (a module that does not exist is left alone), and run without Dask's profiler."""
    import time

    from vass.campaign.engine import ClusterStart, dask_client
    from vass.campaign.preload import PreloadPlugin

    modules = ("tabnanny", "pydoc_data.topics", "no_such_module_of_vass")  # none imported else
    with dask_client(None, started=ClusterStart(1, preload=modules)) as client:
        def loaded():
            import sys

            import dask

            return ([name in sys.modules for name in modules],
                    dask.config.get("distributed.worker.profile.enabled"))

        deadline = time.monotonic() + 60.0
        while True:  # the imports run on a thread of the worker: wait for them
            (found, profiling), = client.run(loaded).values()
            if found[:2] == [True, True] or time.monotonic() > deadline:
                break
            time.sleep(0.2)
    assert found == [True, True, False] and profiling is False
    assert PreloadPlugin(modules).modules == modules
