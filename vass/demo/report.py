"""The demo's report: ``report.md`` (with figures), ``demo.json`` (every number) and
``accuracy.csv`` (one row per controller), written from what the chain left on disk."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pandas as pd

from vass_base.atomic import atomic_path, write_json_atomic, write_text_atomic


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _verdict(row: dict[str, Any]) -> str:
    """``yes``, or ``no:`` and the alignment's reasons."""
    if row.get("reliable") is None:
        return "-"
    return "yes" if row["reliable"] else f"no: {row.get('reliability_notes', '')}"


def accuracy_rows(outcome) -> list[dict[str, Any]]:
    """One flat row of headline figures per controller (the ``accuracy.csv`` content)."""
    rows = []
    for c in outcome.controllers:
        n = c.numbers
        cam, px = n.get("camera_vs_truth", {}), n.get("pixels_vs_truth", {})
        det, al, chk = n.get("detection", {}), n.get("alignment", {}), n.get("against_truth", {})
        drift = chk.get("drift_end_mm", {})
        rows.append({
            "controller": c.controller,
            "frames": det.get("frames"), "led_visible": det.get("visible"),
            "detected": det.get("detected"), "false_detections": det.get("false"),
            "camera_vs_truth_rms_mm": cam.get("rms_mm"),
            "camera_vs_truth_max_mm": cam.get("max_mm"),
            "pixel_rms_px": px.get("rms_px"),
            "true_clock_offset_s": al.get("true_time_offset_s"),
            "recovered_clock_offset_s": al.get("time_offset_s"),
            "clock_offset_error_ms": chk.get("time_offset_error_ms"),
            "clock_offset_sigma_ms": None if al.get("time_offset_sigma_s") is None
            else 1e3 * al["time_offset_sigma_s"],
            "lever_arm_error_mm": chk.get("lever_arm_error_mm"),
            "ate_log_vs_camera_mm": None if al.get("ate_rmse_m") is None
            else 1e3 * al["ate_rmse_m"],
            "drift_reported_mm": drift.get("reported"), "drift_true_mm": drift.get("true"),
            "drift_error_mm": drift.get("error"),
            "drift_sigma_mm": None if al.get("odometry_drift_end_sigma_m") is None
            else 1e3 * al["odometry_drift_end_sigma_m"],
            "reliable": al.get("reliable"),
            "reliability_notes": "; ".join(al.get("reliability_notes", [])),
            "render_fps": n.get("render_fps"), "track_fps": n.get("track_fps"),
            "failed": c.failed or "",
        })
    return rows


def _cycle_rows(outcome) -> list[str]:
    lines = ["| controller | cycle | true RMS (mm) | camera RMS (mm) | controller's log RMS (mm) |",
             "| --- | --- | ---: | ---: | ---: |"]
    for c in outcome.controllers:
        for cycle in c.numbers.get("against_truth", {}).get("cycles", []):
            lines.append(f"| {c.controller.upper()} | {cycle['name']} | "
                         f"{_fmt(cycle['true_rms_mm'], 1)} | {_fmt(cycle['camera_rms_mm'], 1)} | "
                         f"{_fmt(cycle['logged_rms_mm'], 1)} |")
    return lines


def _markdown(outcome, rows: list[dict[str, Any]], figure: Path | None) -> str:
    cfg = outcome.config
    cal = outcome.calibration
    duration = "the paper's three cycles (75.4 s)" if cfg.duration is None else \
        f"the first {cfg.duration:g} s (--quick)"
    lines = [
        "# vass demo: HOST, ST and PID on the paper's scenario, filmed and measured",
        "",
        f"Each controller ran {duration} of the paper's circle in the simulator (odometry fed "
        "back), was filmed by a synthetic GoPro HERO5 Black (2.7K, 29.97 fps, rolling shutter, "
        "motion blur, noise, H.264), and the footage went through the same chain a lab would "
        "use: `vass calibrate` on the lit grid, `vass track`, `vass align` against the robot's "
        f"own log. The LED sits {cfg.led_height:.2f} m above the floor at "
        f"({cfg.led_offset[0]:+.2f}, {cfg.led_offset[1]:+.2f}) m from the controlled point; "
        "each camera clock starts at a different unknown time. Everything below is measured "
        "against the simulator's truth, which the chain never sees.",
        "",
    ]
    if cfg.realism:
        lines += [
            "**Realistic footage** (`vass demo --realism`, `vass render --realism`): a blinking "
            "status light beside the LED, unclipped colour, a glossy floor's reflection, static "
            "reference lights, the camera bumped part-way through, GoPro sharpening and noise "
            "reduction, vignetting and hand-laid tape (docs/renderer.md). The figures below are "
            "what the chain measures on it, whatever they are.",
            "",
        ]
    if cal:
        lines += [
            "## Calibration (once, from the first run's grid.png)",
            "",
            f"{cal.get('n_points')} intersections ({cal.get('n_rejected')} rejected), "
            f"reprojection RMS {_fmt(cal.get('rms_px'), 3)} px; camera height measured by tape "
            f"{cal['measured_camera_height_m']:.3f} m (true {cal['true_camera_height_m']:.3f} m), "
            f"fitted {cal['fitted_camera_height_m']:.4f} m. Files: `calib/calib.json`, "
            "`calib/calib.residuals.png`.",
            "",
        ]
        for warning in cal.get("warnings") or []:
            lines.append(f"- calibration warning: {warning}")
        if cal.get("warnings"):
            lines.append("")
    lines += [
        "## Camera against the truth",
        "",
        "| controller | frames | LED in view | detected | false | position RMS (mm) | "
        "max (mm) | pixel RMS (px) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(f"| {r['controller'].upper()} | {_fmt(r['frames'])} | "
                     f"{_fmt(r['led_visible'])} | {_fmt(r['detected'])} | "
                     f"{_fmt(r['false_detections'])} | {_fmt(r['camera_vs_truth_rms_mm'], 3)} | "
                     f"{_fmt(r['camera_vs_truth_max_mm'], 3)} | {_fmt(r['pixel_rms_px'], 3)} |")
    lines += [
        "",
        "Position error: the track's LED against the true LED at the same instants, after "
        "removing only the rigid change between the calibration's floor frame and the "
        "simulator's world frame.",
        "",
        "## Alignment with the robot's log",
        "",
        "| controller | true offset (s) | recovered (s) | error (ms) | sigma (ms) | "
        "lever arm error (mm) | ATE log vs camera (mm) | reliable |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in rows:
        lines.append(f"| {r['controller'].upper()} | {_fmt(r['true_clock_offset_s'], 4)} | "
                     f"{_fmt(r['recovered_clock_offset_s'], 4)} | "
                     f"{_fmt(r['clock_offset_error_ms'], 2)} | "
                     f"{_fmt(r['clock_offset_sigma_ms'], 2)} | "
                     f"{_fmt(r['lever_arm_error_mm'], 2)} | {_fmt(r['ate_log_vs_camera_mm'], 1)} | "
                     f"{_verdict(r)} |")
    lines += [
        "",
        "The ATE of the log against the camera is mostly the odometry's own drift: the log is "
        "wheel odometry, which the camera is there to check.",
        "",
        "## Odometry drift at the end of the run",
        "",
        "| controller | reported by vass align (mm) | sigma (mm) | true (mm) | error of the "
        "reported vector (mm) |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(f"| {r['controller'].upper()} | {_fmt(r['drift_reported_mm'], 1)} | "
                     f"{_fmt(r['drift_sigma_mm'], 1)} | {_fmt(r['drift_true_mm'], 1)} | "
                     f"{_fmt(r['drift_error_mm'], 1)} |")
    lines += [
        "",
        "## Tracking error per cycle: the truth, the camera's measure, the controller's view",
        "",
        *_cycle_rows(outcome),
        "",
        "The controller's view is its own log (reference minus odometry); the camera's measure "
        "is the reference, placed by the alignment, minus the camera's position of the "
        "controlled point; the truth is the simulator's.",
        "",
    ]
    if figure is not None:
        lines += ["## Figures", "", f"![summary]({figure.name})", ""]
    for c in outcome.controllers:
        name = c.controller
        shots = [(f"{name}/action_shot.png", "light trail"), (f"{name}/align/xy.png", "x-y"),
                 (f"{name}/align/errors.png", "errors")]
        present = [f"![{name} {label}]({rel})" for rel, label in shots
                   if (outcome.folder / rel).is_file()]
        if present:
            lines += [f"### {name.upper()}", "", *present, ""]
    lines += ["## Time taken", "",
              "| controller | simulate (s) | render (s) | render fps | track (s) | track fps | "
              "align (s) |", "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for c in outcome.controllers:
        s = c.seconds
        lines.append(f"| {c.controller.upper()} | {_fmt(s.get('simulate'), 1)} | "
                     f"{_fmt(s.get('render'), 1)} | {_fmt(c.numbers.get('render_fps'), 1)} | "
                     f"{_fmt(s.get('track'), 1)} | {_fmt(c.numbers.get('track_fps'), 1)} | "
                     f"{_fmt(s.get('align'), 1)} |")
    lines += ["", f"Whole demo: {outcome.seconds:.0f} s.", ""]
    failed = [c for c in outcome.controllers if c.failed]
    if failed:
        lines += ["## Stages that failed", ""]
        lines += [f"- {c.controller}: {c.failed}" for c in failed]
        lines.append("")
    return "\n".join(lines)


def write_demo_report(outcome) -> Path:
    """Write ``report.md``, ``demo.json``, ``accuracy.csv`` and ``summary.png``."""
    from vass.figures.demo import plot_demo_summary, tracking_error_series

    folder = outcome.folder
    rows = accuracy_rows(outcome)
    with atomic_path(folder / "accuracy.csv") as tmp:
        pd.DataFrame(rows).to_csv(tmp, index=False, float_format="%.6g")
    summary = {
        "config": {"controllers": list(outcome.config.controllers),
                   "duration_s": outcome.config.duration, "seed": outcome.config.seed,
                   "led_offset_m": list(outcome.config.led_offset),
                   "led_height_m": outcome.config.led_height,
                   "clock_offsets_s": outcome.config.clock_offsets,
                   "camera_height_error_m": outcome.config.camera_height_error},
        "calibration": outcome.calibration,
        "controllers": [{"controller": c.controller, "folder": str(c.folder),
                         "seconds": c.seconds, "failed": c.failed, **c.numbers}
                        for c in outcome.controllers],
        "seconds": outcome.seconds,
    }
    write_json_atomic(summary, folder / "demo.json")
    runs = []
    for c in outcome.controllers:
        aligned_csv = c.folder / "align" / "aligned.csv"
        if c.failed or not aligned_csv.is_file():
            continue
        aligned = pd.read_csv(aligned_csv)
        log = pd.read_csv(c.folder / "run" / "log.csv")
        truth = pd.read_csv(c.folder / "run" / "truth.csv")
        runs.append({"name": c.controller, "aligned": aligned,
                     "errors": tracking_error_series(aligned, log, truth),
                     "phases": c.numbers.get("phases", [])})
    figure = plot_demo_summary(runs, folder / "summary.png") if runs else None
    return write_text_atomic(_markdown(outcome, rows, figure), folder / "report.md")
