"""notebooks/walkthrough.ipynb runs as written (its code cells, in order, in a fresh folder)."""

import json
import os
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "walkthrough.ipynb"


@pytest.mark.slow
@pytest.mark.timeout(900)  # 12 s of 2.7K footage rendered and tracked
def test_walkthrough_notebook_runs(tmp_path, monkeypatch, capsys):
    import matplotlib
    import matplotlib.pyplot as plt

    previous_backend = matplotlib.get_backend()
    open_before = set(plt.get_fignums())
    matplotlib.use("Agg")
    cells = json.loads(NOTEBOOK.read_text())["cells"]
    code = ["".join(c["source"]) for c in cells if c["cell_type"] == "code"]
    assert len(code) >= 6
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    try:
        for source in code:
            exec(compile(source, str(NOTEBOOK), "exec"), scope)  # noqa: S102 - our own notebook
    finally:
        # the notebook's own pyplot figures stay open, as in a kernel: close them here so the
        # next test in this worker starts with pyplot as it found it
        for number in set(plt.get_fignums()) - open_before:
            plt.close(number)
        matplotlib.use(previous_backend)
    out = capsys.readouterr().out
    assert "pixel error" in out and "clock offset" in out
    # the numbers the notebook prints are the chain's: hold them to the bounds
    assert abs(scope["result"].time_offset_s - scope["true_offset"]) < 2e-3
    assert scope["err_px"].pow(2).mean() ** 0.5 < 0.1
    assert os.path.isfile(tmp_path / "walkthrough-output" / "calib.json")
