"""``make bench``'s collector: RESULT lines in, the generated table of docs/results.md out, the
hand-written part above the marker kept (``benchmarks/collect.py``, ``benchmarks/results.py``)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    sys.path.insert(0, str(BENCHMARKS))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(BENCHMARKS))
    return module


collect = _load("collect")
results = _load("results")


def test_a_result_line_round_trips(capsys):
    line = results.emit("batch_vs_loop", 1.2345, "x", baseline=19.0, ratio=1.2345,
                        what="vass batch | against the loop")
    assert capsys.readouterr().out.strip() == line
    parsed = collect.parse_result(line)
    assert parsed == {"name": "batch_vs_loop", "value": "1.234", "unit": "x",
                      "baseline": "19", "ratio": "1.234", "what": "vass batch | against the loop"}
    assert collect.parse_result("RESULT only three fields") is None
    assert collect.parse_result("speed 3 x") is None
    with pytest.raises(ValueError):
        results.emit("two words", 1.0, "x")


def test_the_ratio_is_value_over_baseline_when_not_given(capsys):
    line = results.emit("calibrate_seconds", 1.5, "s", baseline=3.0)
    assert collect.parse_result(line)["ratio"] == "0.5"
    assert collect.parse_result(results.emit("x", 2.0, "s"))["baseline"] == "-"


def test_the_table_replaces_only_what_is_below_the_marker(tmp_path):
    document = tmp_path / "results.md"
    document.write_text("# Results\n\nhand-written table\n", encoding="utf-8")
    first = [collect.Outcome("benchmarks/bench_a.py", 0, 3.0, [
                 collect.parse_result("RESULT a_speed 0.9 x 10 0.9 | a against its baseline")]),
             collect.Outcome("benchmarks/bench_b.py", 2, 1.0, [])]
    collect.write(document, collect.section(first, "", quick=True))
    text = document.read_text(encoding="utf-8")
    assert text.startswith("# Results\n\nhand-written table\n")
    assert text.count(collect.MARKER) == 1
    assert "| `benchmarks/bench_a.py` | a_speed | 0.9 x | 10 | 0.9 | a against its baseline |" \
        in text
    assert "failed (exit status 2)" in text
    # a second run of bench_b alone keeps bench_a's row and replaces bench_b's
    again = [collect.Outcome("benchmarks/bench_b.py", 0, 1.0, [
                 collect.parse_result("RESULT b_mm 0.05 mm 0.1 0.5 | b against its bound")])]
    earlier = text.split(collect.MARKER)[1]
    collect.write(document, collect.section(again, earlier, quick=True))
    text = document.read_text(encoding="utf-8")
    assert "a_speed" in text and "b_mm" in text and "failed" not in text
    assert text.count(collect.MARKER) == 1 and "hand-written table" in text


#: Benchmarks short enough that make bench runs them whole (well under a minute idle).
SHORT = {"bench_align.py", "bench_campaign_check.py"}


def test_every_benchmark_prints_result_lines_and_the_long_ones_have_a_quick_mode():
    for script in sorted(BENCHMARKS.glob("bench_*.py")):
        source = script.read_text(encoding="utf-8")
        assert "from results import emit" in source and "emit(" in source, script.name
        assert script.name in SHORT or '"--quick"' in source, script.name


def test_the_makefile_runs_the_collector_quick():
    makefile = (BENCHMARKS.parent / "Makefile").read_text(encoding="utf-8")
    assert "benchmarks/collect.py --quick" in makefile
