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
