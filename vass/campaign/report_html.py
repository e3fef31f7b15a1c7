"""``OUT/report.html``: one self-contained page for a campaign.

Everything is inside the file: the styles, a few lines of script (sortable tables), and every
figure as a ``data:image/png;base64`` URI, so the page opens from a mail attachment or a USB
stick with no network and no folder beside it.  Sections: the campaign's counts, the grouped
figure, the controller x cycle table, the grouped statistics of the headline metrics, the
campaign table (one row per run, failures with their reason), and each run's own figures in a
collapsible block.
"""

from __future__ import annotations

import base64
import html
import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import pandas as pd

from vass_base.atomic import write_text_atomic

#: A run's figures, in the order shown (written by vass align).
RUN_FIGURES = ("xy.png", "errors.png", "offset_search.png", "histograms.png")
#: Summary columns shown in the campaign table (after name and labels), and their scale to the
#: unit in the header.
TABLE_COLUMNS = (("status", None, ""), ("frames", None, ""),
                 ("time_offset_s", 1.0, "s"), ("time_offset_sigma_s", 1000.0, "ms"),
                 ("ate_rmse_m", 1000.0, "mm"), ("rpe_rmse_m", 1000.0, "mm"),
                 ("odometry_drift_end_m", 1000.0, "mm"), ("cycle1_true_rmse_m", 1000.0, "mm"),
                 ("cycle2_true_rmse_m", 1000.0, "mm"), ("cycle3_true_rmse_m", 1000.0, "mm"),
                 ("seconds", 1.0, "s"), ("reason", None, ""))
#: Metrics whose grouped statistics are shown (all of them are in statistics.csv).
HEADLINE_METRICS = ("ate_rmse_m", "rpe_rmse_m", "odometry_drift_end_m", "time_offset_s",
                    "cycle1_true_rmse_m", "cycle2_true_rmse_m", "cycle3_true_rmse_m")

STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:1.5em auto;max-width:78em;
padding:0 1em;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;font-size:.85em;margin:.5em 0}
th,td{border:1px solid #ddd;padding:.25em .5em;text-align:right}
th{background:#f3f3f3;cursor:pointer;user-select:none}
td.text,th.text{text-align:left}
tr.failed td{background:#fdecea}
img{max-width:100%;height:auto}
details{margin:.4em 0}summary{cursor:pointer;font-weight:600}
.figs img{max-width:48%;margin:.3em}
.note{color:#555;font-size:.9em}
"""

SCRIPT = """
(function () {
  function key(cell) {
    var text = cell.textContent.trim();
    var number = parseFloat(text);
    return isNaN(number) ? text.toLowerCase() : number;
  }
  function sortBy(table, column, header) {
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    var up = header.getAttribute("data-order") !== "up";
    rows.sort(function (a, b) {
      var x = key(a.cells[column]), y = key(b.cells[column]);
      if (x === y) { return 0; }
      if (typeof x !== typeof y) { return (typeof x === "number" ? -1 : 1); }
      return (x < y ? -1 : 1) * (up ? 1 : -1);
    });
    rows.forEach(function (row) { body.appendChild(row); });
    header.setAttribute("data-order", up ? "up" : "down");
  }
  var tables = document.querySelectorAll("table.sortable");
  Array.prototype.forEach.call(tables, function (table) {
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (header, column) {
      header.addEventListener("click", function () { sortBy(table, column, header); });
    });
  });
  document.body.setAttribute("data-ready", String(tables.length));
})();
"""


def data_uri(png: str | os.PathLike[str]) -> str:
    """A PNG file as a ``data:`` URI."""
    encoded = base64.b64encode(Path(png).read_bytes()).decode("ascii")
    return f"data:image/png;base64,{encoded}"


def write_report_html(path: str | os.PathLike[str], *, title: str, summary: pd.DataFrame,
                 label_columns: Sequence[str], statistics: pd.DataFrame,
                 cycles: pd.DataFrame | None, figure: str | os.PathLike[str] | None,
                 runs_folder: str | os.PathLike[str], note: str = "") -> Path:
    """Write the campaign's report page (atomically).

    Parameters
    ----------
    path
        The ``report.html`` to write.
    title
        Page title (the campaign file's name).
    summary, label_columns
        The summary table and its label columns.
    statistics
        The grouped statistics table.
    cycles
        The controller x cycle table (None or empty: no such section).
    figure
        The campaign figure PNG (None: none).
    runs_folder
        ``OUT/runs``: each ok run's figures are embedded from there.
    note
        A line under the title (counts, when).
    """
    parts = [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
             f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
             f"<title>{_e(title)}</title><style>{STYLE}</style></head><body>",
             f"<h1>{_e(title)}</h1>"]
    if note:
        parts.append(f"<p class=\"note\">{_e(note)}</p>")
    if figure is not None and Path(figure).is_file():
        parts.append("<h2>Runs by group</h2>"
                     f"<img alt=\"box and strip plots of the headline metrics\" "
                     f"src=\"{data_uri(figure)}\">")
    if cycles is not None and not cycles.empty:
        parts.append("<h2>Tracking error per cycle (mean over runs, mm)</h2>")
        parts.append(_cycle_html(cycles))
    shown = statistics[statistics["metric"].isin(HEADLINE_METRICS)] \
        if not statistics.empty else statistics
    if not shown.empty:
        parts.append("<h2>Grouped statistics</h2><p class=\"note\">mean, sample sd, median and "
                     "the 95 % confidence interval of the mean (Student's t); every metric is "
                     "in statistics.csv (in m and s there).</p>")
        parts.append(_table_html(_in_display_units(shown), number=three_significant))
    parts.append("<h2>Campaign</h2>")
    parts.append(_campaign_html(summary, label_columns))
    parts.append("<h2>Runs</h2>")
    parts.extend(_run_sections(summary, Path(runs_folder)))
    parts.append(f"<script>{SCRIPT}</script></body></html>\n")
    return write_text_atomic("\n".join(parts), path)


#: A metric's SI suffix -> (scale, the unit shown): lengths in mm, uncertainties of times in ms;
#: other times (offsets, durations) stay in s.
DISPLAY_UNITS = {"_m": (1000.0, "mm"), "_sigma_s": (1000.0, "ms"), "_s": (1.0, "s")}


def three_significant(value: float) -> str:
    """A figure as the page shows it: three significant digits (``0.339``, ``23.1``), whole
    numbers from 1000 on (``2317``, not ``2.32e+03``)."""
    if math.isfinite(value) and abs(value) >= 1000:
        return f"{value:.0f}"
    return f"{value:.3g}"


def _display_unit(name: str) -> tuple[str, float, str] | None:
    """``ate_rmse_m`` -> (``ate_rmse``, 1000, ``mm``); None for a unitless name."""
    for suffix, (scale, unit) in DISPLAY_UNITS.items():
        if name.endswith(suffix):
            return name.removesuffix(suffix), scale, unit
    return None


def _in_display_units(statistics: pd.DataFrame) -> pd.DataFrame:
    """The grouped statistics (one row per group and metric) with each metric's numbers in mm
    or ms and the unit in its name."""
    table = statistics.copy()
    numbers = [c for c in table.columns
               if c != "metric" and pd.api.types.is_float_dtype(table[c])]
    for index, metric in table["metric"].items():
        unit = _display_unit(str(metric))
        if unit is None:
            continue
        base, scale, shown = unit
        table.loc[index, numbers] = table.loc[index, numbers].astype(float) * scale
        table.loc[index, "metric"] = f"{base} ({shown})"
    return table


def _e(value: object) -> str:
    return html.escape(str(value), quote=True)


def _cell(value: object, number: Callable[[float], str],
          scale: float | None = None) -> tuple[str, bool]:
    """Cell text and whether it is text (left-aligned)."""
    if value is None or (isinstance(value, float) and math.isnan(value)) or value is pd.NA:
        return "", False
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return number(value * (scale or 1.0)), False
    return str(value), True


def _table_html(table: pd.DataFrame, number: Callable[[float], str] = three_significant,
                row_class: Sequence[str] | None = None,
                scales: dict[str, float] | None = None,
                headers: dict[str, str] | None = None) -> str:
    scales = scales or {}
    headers = headers or {}
    head = "".join(f"<th>{_e(headers.get(c, c))}</th>" for c in table.columns)
    body = []
    for i, (_, row) in enumerate(table.iterrows()):
        cells = []
        for column in table.columns:
            text, is_text = _cell(row[column], number, scales.get(column))
            cells.append(f"<td class=\"text\">{_e(text)}</td>" if is_text else
                         f"<td>{_e(text)}</td>")
        css = f" class=\"{row_class[i]}\"" if row_class and row_class[i] else ""
        body.append(f"<tr{css}>{''.join(cells)}</tr>")
    return (f"<table class=\"sortable\"><thead><tr>{head}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table>")


def _cycle_html(cycles: pd.DataFrame) -> str:
    scales = {c: 1000.0 for c in cycles.columns if c.endswith("_m")}
    headers = {c: c.replace("_m", " (mm)") for c in scales}
    return _table_html(cycles, scales=scales, headers=headers)


def _campaign_html(summary: pd.DataFrame, label_columns: Sequence[str]) -> str:
    columns = ["name", *label_columns]
    scales: dict[str, float] = {}
    headers: dict[str, str] = {}
    for column, scale, unit in TABLE_COLUMNS:
        if column in summary:
            columns.append(column)
            if scale is not None:
                scales[column] = scale
                headers[column] = f"{column.removesuffix('_m').removesuffix('_s')} ({unit})"
    classes = ["failed" if s != "ok" else "" for s in summary["status"]]
    return _table_html(summary[columns], row_class=classes, scales=scales, headers=headers)


def _run_sections(summary: pd.DataFrame, runs: Path) -> list[str]:
    parts = []
    for _, row in summary.iterrows():
        name = str(row["name"])
        if row["status"] != "ok":
            parts.append(f"<details><summary>{_e(name)}: failed</summary><p>"
                         f"{_e(row.get('reason', ''))}</p></details>")
            continue
        images = [runs / name / f for f in RUN_FIGURES if (runs / name / f).is_file()]
        figs = "".join(f"<img alt=\"{_e(name)} {_e(p.stem)}\" src=\"{data_uri(p)}\">"
                       for p in images)
        if not figs:
            figs = "<p class=\"note\">no figures (figures were turned off)</p>"
        parts.append(f"<details><summary>{_e(name)}: {_e(_run_figures_line(row))}</summary>"
                     f"<p class=\"note\">{_e(f'runs/{name}/')}</p>"
                     f"<div class=\"figs\">{figs}</div></details>")
    return parts


#: The figures a run's line shows, in order: summary column and its label.
RUN_LINE = (("ate_rmse_m", "ATE"), ("rpe_rmse_m", "RPE"),
            ("odometry_drift_end_m", "odometry drift at the end"),
            ("time_offset_sigma_s", "time offset sigma"))


def _run_figures_line(row: pd.Series) -> str:
    """``ATE 1.23 mm, RPE 0.456 mm, ...`` from a summary row (the figures it has)."""
    said = []
    for column, label in RUN_LINE:
        value = row.get(column)
        unit = _display_unit(column)
        if value is None or unit is None or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            continue
        said.append(f"{label} {three_significant(value * unit[1])} {unit[2]}")
    if row.get("reliable") is False or str(row.get("reliable")).lower() == "false":
        said.append("unreliable")
    return ", ".join(said) or "ok"
