"""``vass simulate --monte-carlo N`` on Dask workers: the same runs as in one process for the
same seed and batch size, byte for byte."""

from __future__ import annotations

import json

from vass.cli.main import main


def test_monte_carlo_on_workers_equals_one_process(tmp_path, capsys):
    common = ["simulate", "--monte-carlo", "12", "--controller", "st", "--duration", "3",
              "--seed", "5"]
    assert main([*common, "--workers", "2", "-o", str(tmp_path / "dask")]) == 0
    said = capsys.readouterr().out
    assert "stepped 2 chunks of up to 6 robots on 2 Dask worker threads" in said
    assert main([*common, "--batch-size", "6", "-o", str(tmp_path / "one"), "--quiet"]) == 0
    dask_runs = (tmp_path / "dask" / "runs.csv").read_bytes()
    assert dask_runs == (tmp_path / "one" / "runs.csv").read_bytes()
    assert len(dask_runs.splitlines()) == 13
    meta = json.loads((tmp_path / "dask" / "summary.json").read_text())["meta"]
    assert meta["monte_carlo"]["chunks"] == 2 and meta["monte_carlo"]["batch_size"] == 6
