"""The simulator's figures in docs/results.md and docs/simulator.md are the runs' own numbers:
each is checked against the same runs (paper scenario, seed 0) to the digits it is printed with
-- a printed 5.46 s must be within 0.005 s of the run's settling time."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ORDER = ("host", "st", "pid")

#: Table rows (label as printed, up to its first parenthesis) -> (metric key, scale to the unit).
RESULTS_ROWS = {
    "settling, cycle 1": ("settle_log_s_1", 1.0),
    "settling after the centre shift": ("settle_log_s_3", 1.0),
    "RMS error, cycle 2 after its first 5 s": ("rms_cycle2_log_m", 1e3),
    "v_r power above 5 Hz, cycle 1": ("hf_v_1", 100.0),
}
DOCS_ROWS = {
    "settling, cycle 1": ("settle_log_s_1", 1.0),
    "settling after the centre shift": ("settle_log_s_3", 1.0),
    "RMS error cycle 2 after 5 s": ("rms_cycle2_log_m", 1e3),
    "RMS *true* error cycle 2": ("rms_cycle2_true_m", 1e3),
    "TV v_r, settled cycle 1": ("tv_v_1", 1e3),
    "TV omega_r, settled cycle 1": ("tv_w_1", 1.0),
    "v_r power above 5 Hz, cycle 1": ("hf_v_1", 100.0),
    "omega_r power above 5 Hz, cycle 1": ("hf_w_1", 100.0),
    "odometry drift at the end": ("odometry_drift_end_m", 1e3),
}


def _table(path: Path, first_row: str) -> dict[str, list[str]]:
    """{row label: [cells]} of the Markdown table whose first data row starts with
    ``first_row``."""
    lines = path.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_row}"))
    rows = {}
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0].split(" (")[0]] = cells[1:]
    return rows


def _close_to_printed(value: float, printed: str) -> bool:
    """``value`` rounds to ``printed`` (a number, optionally with a unit after it)."""
    number = re.match(r"[-+]?\d+(?:\.\d+)?", printed).group(0)
    decimals = len(number.split(".")[1]) if "." in number else 0
    return abs(value - float(number)) <= 0.5 * 10.0 ** -decimals + 1e-12


@pytest.mark.parametrize(("document", "rows"), [("docs/results.md", RESULTS_ROWS),
                                                ("docs/simulator.md", DOCS_ROWS)])
def test_the_tables_are_the_runs_numbers(paper_runs, document, rows):
    table = _table(ROOT / document, "settling, cycle 1")
    assert set(rows) <= set(table), sorted(table)
    for label, (key, scale) in rows.items():
        for name, printed in zip(ORDER, table[label], strict=True):
            value = paper_runs[(name, "default")][1][key] * scale
            assert _close_to_printed(value, printed), (document, label, name, value, printed)


def test_the_notes_below_the_results_table(paper_runs):
    m = {key: metrics for key, (_, metrics) in paper_runs.items()}
    text = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    ratio = m[("pid", "default")]["rms_cycle2_log_m"] / m[("st", "default")]["rms_cycle2_log_m"]
    assert "(8.6x ST's RMS)" in text and _close_to_printed(ratio, "8.6")
    off = ("host", "off"), ("st", "off"), ("pid", "off")
    settle = [m[k]["settle_log_s_1"] for k in off]
    assert "(6.42 vs 7.53 s)" in text
    assert _close_to_printed(settle[1], "6.42") and _close_to_printed(settle[2], "7.53")
    assert "(5.6 % vs 56 % of its power above 5 Hz" in text
    assert _close_to_printed(100 * m[off[0]]["hf_v_1"], "5.6")
    assert _close_to_printed(100 * m[off[1]]["hf_v_1"], "56")
    assert "0.88x ST's" in text
    assert _close_to_printed(m[off[0]]["tv_v_1"] / m[off[1]]["tv_v_1"], "0.88")
