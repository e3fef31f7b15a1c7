"""``batch(campaign, output)``: a campaign of runs, tracked and aligned on Dask, then summarised.

Output folder::

    OUT/runs/<name>/        track.csv and the vass align report of each run (alignment.json,
                            aligned.csv, TUM files, ROS bag, figures) and run.json (its hash,
                            timings, warnings)
    OUT/failed/<name>.json  the record of a run that failed (its one-line reason, its hash)
    OUT/calibrations/       calib.json of each distinct grid image or video (when the campaign
                            gives grids rather than calib.json files)
    OUT/summary.csv         one row per run (and summary.parquet)
    OUT/statistics.csv      headline metrics grouped by each label column
    OUT/controller_cycle.csv  tracking error per group of the primary label and cycle
    OUT/figures/campaign.png  box and strip plots by group
    OUT/report.html         the self-contained page

The campaign-level files are written once every run has a result; an interrupted campaign
writes ``summary.partial.csv`` instead (the runs finished are complete in ``runs/`` and the next
invocation skips them).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from vass.campaign.engine import (
    RUN_MODULES,
    ClusterStart,
    Outcome,
    bounded_workers,
    dask_client,
    plan,
    run_campaign,
    scheduler_address,
)
from vass.campaign.manifest import Campaign, read_campaign
from vass.campaign.result import CampaignResult
from vass.campaign.shape import engine_shape
from vass.campaign.tasks import DEFAULT_SPLIT_MINUTES, RunOptions
from vass_base.atomic import ensure_writable_dir
from vass_base.errors import InputError

if TYPE_CHECKING:
    from vass.alignment.options import AlignOptions

#: Campaign-level outputs, removed before new work so that a stale one never passes for the
#: result of the campaign being run.
CAMPAIGN_OUTPUTS = ("summary.csv", "summary.parquet", "statistics.csv", "controller_cycle.csv",
                    "report.html", "figures/campaign.png", "summary.partial.csv")


def batch(campaign: str | os.PathLike[str], output: str | os.PathLike[str],
          *, scheduler: str | None = None, workers: int | None = None,
          threads_per_worker: int | None = None,
          track_options: Mapping[str, Any] | None = None,
          align_options: AlignOptions | Mapping[str, Any] | None = None, figures: bool = True,
          bag_format: str | None = "ros2", progress: bool = False,
          report: bool = True, retry_failed: bool = False,
          split_minutes: float | None = DEFAULT_SPLIT_MINUTES) -> CampaignResult:
    """Track and align every run of a campaign on Dask; write the summary, statistics and
    report.

    Parameters
    ----------
    campaign
        The ``CAMPAIGN.csv`` (docs/design.md, "Files"): ``name, video, log, calibration``, optional
        ``marker, topic, camera, marker_height, time_offset``, any other column a label.
    output
        The campaign's output folder (created if needed).
    scheduler
        Address of an existing Dask scheduler (``tcp://HOST:PORT``); None uses
        ``DASK_SCHEDULER_ADDRESS`` if set, else an embedded local cluster.
    workers, threads_per_worker
        Worker processes of the embedded cluster and decoder threads of each run (default:
        chosen from the cores and the machine's measured scaling, or ``VASS_ENGINE_SHAPE``:
        :func:`vass.campaign.shape.engine_shape`; said on stderr with ``progress``); ignored
        with a scheduler.
    track_options
        Keywords of :func:`vass.track` for every run (``threshold``, ``method``,
        ``detection``, ...; not ``marker``, ``marker_height`` or ``threads``, which the
        campaign and the engine set).
    align_options
        The alignment's settings for every run: an :class:`~vass.alignment.options.AlignOptions`,
        or its fields and ``columns``, ``units``, ``meta`` as keywords (``odometry_model``,
        ``fit_drift``, ...).
    figures
        Draw each run's alignment figures (shown in the report).
    bag_format
        ROS bag of each run's camera ground truth: ``"ros2"``, ``"ros1"`` or None.
    progress
        Progress bars (runs and frames) on stderr.
    report
        Write the statistics, figure and report.html (the summary is always written).
    retry_failed
        Run again the runs that failed for a reason of their own with unchanged inputs
        (default: they keep their recorded failure; runs whose worker died are always retried).
    split_minutes
        Track a run whose video is longer than this (minutes) as chunks of at most this length
        on several workers, stitched into the one-pass track (:mod:`vass.tracking.chunked`);
        None or 0 never splits.

    Returns
    -------
    CampaignResult
        The summary table (``OUT/summary.csv``) as ``.summary``, and what this call did:
        ``.done``, ``.skipped``, ``.failed``, ``.seconds``, ``.report``.

    Raises
    ------
    InputError
        A row of the campaign is wrong (nothing is started), the output folder cannot be
        written, or the scheduler cannot be reached.
    CampaignInterrupted
        Interrupted (a KeyboardInterrupt: Ctrl-C or a stop signal) while the runs ran; the runs
        finished are kept and ``summary.partial.csv`` lists them.
    """
    options = RunOptions(track=dict(track_options or {}), align=align_keywords(align_options),
                         figures=figures, bag_format=bag_format, split_minutes=split_minutes)
    _check_plain_options(options)
    checked = read_campaign(campaign)
    out = ensure_writable_dir(output)
    _check_output(out, checked)
    hashes, done = plan(checked, out, options, retry_failed=retry_failed)
    started = time.perf_counter()
    if len(done) == len(checked.runs):
        _check_options(options)
        outcome = run_campaign(None, checked, out, options, hashes, done, progress=False)
        return _finish(checked, out, outcome, time.perf_counter() - started, report)
    tasks = parallel_tasks(checked, done, options)
    what = "runs or chunks to do"
    cluster = None
    if scheduler_address(scheduler) is None:
        shape = engine_shape(workers=workers, threads=threads_per_worker, tasks=tasks,
                             quiet=not progress)
        shape = replace(shape, workers=bounded_workers(shape.workers, tasks=tasks, what=what))
        # one worker: a thread of this process (no interpreter to start, nothing imported
        # twice or pickled); more: worker processes
        in_process = shape.workers == 1
        if progress:
            print(shape.line(in_process=in_process), file=sys.stderr, flush=True)
        options = replace(options, decoder_threads=shape.threads_per_worker)
        # the workers start (and import what a run needs) while this process checks the
        # options, importing the tracker and the alignment for it
        cluster = ClusterStart(shape.workers, preload=RUN_MODULES, processes=not in_process)
    closing = None
    try:
        _check_options(options)
        _remove_stale(out)
        report_modules = _preload_report_modules() if report else None
        with dask_client(scheduler, tasks=tasks, what=what, started=cluster,
                         close_started=False) as client:
            outcome = run_campaign(client, checked, out, options, hashes, done,
                                   progress=progress)
        if cluster is not None:  # its workers stop while the summary and report are written
            closing = threading.Thread(target=cluster.close, name="vass-cluster-close",
                                       daemon=True)
            closing.start()
        if report_modules is not None:
            report_modules.join()
        return _finish(checked, out, outcome, time.perf_counter() - started, report)
    finally:
        if closing is not None:
            closing.join()
        elif cluster is not None:
            cluster.close()


def _preload_report_modules() -> threading.Thread:
    """Import what the summary and report need (pandas' writers, matplotlib) on a daemon
    thread, while this process only waits for the runs."""
    import importlib

    def load() -> None:
        for name in ("vass.campaign.summary", "vass.campaign.statistics",
                     "vass.campaign.figures", "vass.campaign.report_html",
                     "matplotlib.figure", "matplotlib.backends.backend_agg"):
            with contextlib.suppress(Exception):
                importlib.import_module(name)

    thread = threading.Thread(target=load, name="vass-report-imports", daemon=True)
    thread.start()
    return thread


def parallel_tasks(campaign: Campaign, done: dict[str, Any], options: RunOptions) -> int:
    """Tasks of the runs to do that can run side by side: one per run, or one per chunk of a
    run split over workers (``--split-minutes``); at least the distinct grid calibrations."""
    chunks = 0
    for spec in campaign.runs:
        if spec.name in done:
            continue
        seconds = spec.frames / spec.fps if spec.frames and spec.fps else 0.0
        limit = 60.0 * (options.split_minutes or 0.0)
        chunks += max(1, math.ceil(seconds / limit)) if limit > 0 and spec.marker is None \
            else 1
    grids = {(spec.calibration, spec.camera) for spec in campaign.runs
             if spec.calibration_is_grid and spec.name not in done}
    return max(chunks, len(grids), 1)


def align_keywords(options: AlignOptions | Mapping[str, Any] | None) -> dict[str, Any]:
    """The alignment options of a campaign as the keywords its runs record and hash: an
    :class:`AlignOptions` as the fields it sets to other than their defaults (so that it hashes
    as the same settings given as keywords do).  Keywords need no import of the alignment (a
    second and a half of SciPy before the embedded cluster could start)."""
    if options is None or isinstance(options, Mapping):
        return dict(options or {})
    from vass.alignment.options import AlignOptions

    if not isinstance(options, AlignOptions):
        return dict(options)
    default = AlignOptions()
    return {f.name: getattr(options, f.name) for f in dataclasses.fields(AlignOptions)
            if getattr(options, f.name) != getattr(default, f.name)}


#: Keywords of vass.align that read the log rather than configure the fit.
LOG_READING = ("columns", "units", "meta")


def _check_plain_options(options: RunOptions) -> None:
    """Refuse options that every run would fail on and that need no import to see."""
    if {"threads", "marker_height", "marker"} & set(options.track):
        raise InputError("track options may not set threads (the engine shape's, or "
                         "threads_per_worker), marker or marker_height (columns of the "
                         "campaign)")
    per_run = sorted({"topic", "time_offset_s"} & set(options.align))
    if per_run:
        raise InputError(f"alignment option(s) {', '.join(per_run)} are set per run: use the "
                         "campaign's topic and time_offset columns")
    if options.bag_format not in (None, "ros1", "ros2"):
        raise InputError(f"unknown bag format {options.bag_format!r}; use ros2, ros1 or None")


def _check_options(options: RunOptions) -> None:
    """Refuse options that every run would fail on, before any run starts (the tracker's
    and the alignment's own options: this imports both)."""
    from vass.alignment.options import AlignOptions
    from vass.tracking.track_video import TrackOptions

    _check_plain_options(options)
    try:
        TrackOptions.from_keywords(**options.track)
    except TypeError as exc:
        raise InputError(f"tracking options: {exc}") from None
    known = {f.name for f in dataclasses.fields(AlignOptions)} | set(LOG_READING)
    unknown = sorted(set(options.align) - known)
    if unknown:
        raise InputError(f"unknown alignment option(s) {', '.join(unknown)}; the options are "
                         f"those of vass.align: {', '.join(sorted(known))}")


def _check_output(out: Path, campaign: Campaign) -> None:
    """Refuse an output folder whose results would land on an input."""
    out = out.resolve()
    owned = [out / "runs", out / "calibrations", out / "figures"]
    owned_files = [out / name for name in CAMPAIGN_OUTPUTS]
    inputs = [campaign.path.resolve()]
    for spec in campaign.runs:
        inputs += [Path(spec.video), Path(spec.log), Path(spec.calibration)]
    for path in inputs:
        if path in owned_files or any(path.is_relative_to(folder) for folder in owned):
            raise InputError(f"input {str(path)!r} is inside the campaign's output "
                             f"{str(out)!r} (runs/, calibrations/, figures/ or its summary "
                             "files), where results are written; choose another -o")


class CampaignInterrupted(KeyboardInterrupt):
    """The campaign was interrupted (Ctrl-C or a stop signal) after some runs had finished.

    Parameters
    ----------
    kept
        What is on disk: the complete runs and ``summary.partial.csv``.
    signum
        The signal's number (SIGINT for Ctrl-C); the command exits with 128 + it.
    """

    def __init__(self, kept: str, signum: int) -> None:
        super().__init__(kept)
        self.kept = kept
        self.signum = signum


def _what_was_kept(campaign: Campaign, out: Path, outcome: Outcome) -> str:
    ok = sum(r["status"] == "ok" for r in outcome.records)
    failed = len(outcome.records) - ok
    now = f", {outcome.done} of them done now" if outcome.skipped else ""
    failures = f" and {failed} failed" if failed else ""
    return (f"{ok} of {len(campaign.runs)} runs are complete in {str(out / 'runs')!r}{now}"
            f"{failures}, listed in {str(out / 'summary.partial.csv')!r}; no summary.csv or "
            "report was written; the same command again does the rest")


def _remove_stale(out: Path) -> None:
    for name in CAMPAIGN_OUTPUTS:
        path = out / name
        if path.is_file():
            path.unlink()


def _finish(campaign: Campaign, out: Path, outcome: Outcome, seconds: float,
            report: bool) -> CampaignResult:
    from vass.campaign.summary import summary_table, write_summary

    labels = {spec.name: spec.labels for spec in campaign.runs}
    table = summary_table(outcome.records, labels, campaign.label_columns)
    if outcome.interrupted:
        write_summary(table, out, stem="summary.partial")
        (out / "summary.partial.parquet").unlink(missing_ok=True)
        raise CampaignInterrupted(_what_was_kept(campaign, out, outcome),
                                  outcome.signum or int(signal.SIGINT))
    write_summary(table, out)
    if report:
        write_campaign_report(campaign, out, table, outcome, seconds)
    return CampaignResult(summary=table, folder=out, done=outcome.done,
                          skipped=outcome.skipped, failed=outcome.failed, seconds=seconds,
                          skipped_names=tuple(outcome.skipped_names),
                          report=out / "report.html" if report else None)


def write_campaign_report(campaign: Campaign, out: Path, table: pd.DataFrame,
                          outcome: Outcome, seconds: float) -> None:
    """Write statistics.csv, controller_cycle.csv, figures/campaign.png and report.html."""
    from vass.campaign.figures import campaign_figure
    from vass.campaign.report_html import write_report_html
    from vass.campaign.statistics import cycle_table, grouped_statistics, primary_label
    from vass_base.atomic import atomic_path

    statistics = grouped_statistics(table, campaign.label_columns)
    with atomic_path(out / "statistics.csv") as tmp:
        statistics.to_csv(tmp, index=False, float_format="%.9g")
    by = primary_label(campaign.label_columns)
    cycles = None
    if by is not None and (table["status"] == "ok").any():
        cycles = cycle_table(table, by)
        with atomic_path(out / "controller_cycle.csv") as tmp:
            cycles.to_csv(tmp, index=False, float_format="%.9g")
    figure = None
    if (table["status"] == "ok").any():
        figure = campaign_figure(table, by, out / "figures" / "campaign.png")
    ok = int((table["status"] == "ok").sum())
    note = (f"{len(table)} runs: {ok} ok, {len(table) - ok} failed; this invocation did "
            f"{outcome.done + outcome.failed} and skipped {outcome.skipped} unchanged "
            f"({seconds:.1f} s). Campaign file: {campaign.path.name}.")
    write_report_html(out / "report.html", title=f"vass campaign: {campaign.path.name}",
                      summary=table, label_columns=campaign.label_columns, statistics=statistics,
                      cycles=cycles, figure=figure, runs_folder=out / "runs", note=note)
