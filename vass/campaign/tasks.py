"""What a Dask worker runs: one run (track, then align) or one grid calibration.

Tasks carry paths, never frames: a worker opens the video, log and calibration itself from the
shared filesystem, and writes its outputs under the campaign's output folder.  A run is built in
a staging folder ``OUT/runs/.<name>.partial-<pid>-<token>/`` (a name no reader takes for a
result) and renamed to ``OUT/runs/<name>/`` once every file is written, so a worker that dies
mid-run leaves no half-result under the run's name.  Every failure inside a run is returned as a
record with a one-line reason rather than raised, so that one bad recording never stops the
campaign; only the loss of the worker itself reaches the scheduler, which runs the task again
on another worker.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import socket
import threading
import time
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vass.campaign.manifest import RunSpec
from vass_base.errors import InputError

#: Topic of the frame-count events the workers send while tracking.
FRAMES_TOPIC = "vass-batch-frames"
#: Seconds between two frame-count events from one run.
FRAMES_EVENT_PERIOD_S = 0.5
RUN_RECORD = "run.json"
#: Default of ``--split-minutes``: an hour's session is six chunks, three per worker on a
#: 2-core machine, each with a 10 s warm-up (1.7 % of the chunk decoded twice).
DEFAULT_SPLIT_MINUTES = 10.0
STATUS_OK = "ok"
STATUS_FAILED = "failed"

#: Set while an in-process worker (an embedded cluster of one worker thread in the client's own
#: process, :class:`vass.campaign.engine.ClusterStart`) is being closed: the run on its thread
#: ends at its next frame, since a thread, unlike a worker process, cannot be stopped from
#: outside and Dask's close waits for it.  Never set in a worker process.
_STOP_HERE = threading.Event()


class RunStopped(Exception):
    """The campaign was stopped while this run was being tracked on an in-process worker."""


def stop_runs_here(stop: bool = True) -> None:
    """Make the runs on this process's worker threads stop at their next frame (``stop``), or
    let them run again (False: a new in-process cluster starts)."""
    if stop:
        _STOP_HERE.set()
    else:
        _STOP_HERE.clear()


@dataclass(frozen=True)
class RunOptions:
    """Options common to every run of a campaign.

    Parameters
    ----------
    track
        Keywords of :func:`vass.track` (``threshold``, ``method``, ``max_speed``, ...); the
        row's ``marker_height`` is added per run.
    align
        Keywords of :func:`vass.alignment.align_log.align_files` (``odometry_model``,
        ``fit_drift``, ...); the row's ``topic`` and ``time_offset`` are added per run.
    figures
        Draw the alignment figures of each run (as ``vass align`` does).
    bag_format
        ROS bag of the camera ground truth: ``"ros2"``, ``"ros1"`` or None.
    decoder_threads
        Each run's decoder threads: False (one), True (FFmpeg's choice) or a number; the
        embedded cluster's engine shape sets it (:mod:`vass.campaign.shape`).
    split_minutes
        A run whose video is longer than this (minutes) is tracked in chunks of at most this
        length, one task each, and stitched into its one-pass track
        (:mod:`vass.tracking.chunked`); None or 0 never splits.  Not part of a run's hash: the
        stitched track equals the one-pass track.
    """

    track: dict[str, Any] = field(default_factory=dict)
    align: dict[str, Any] = field(default_factory=dict)
    figures: bool = True
    bag_format: str | None = "ros2"
    decoder_threads: bool | int = False
    split_minutes: float | None = DEFAULT_SPLIT_MINUTES

    def __post_init__(self) -> None:
        if self.split_minutes is not None and not (self.split_minutes >= 0
                                                   and math.isfinite(self.split_minutes)):
            raise InputError(f"--split-minutes must be >= 0 minutes (0: never split), got "
                             f"{self.split_minutes}")

    def for_hash(self) -> dict[str, Any]:
        """What of these options changes a run's results (all of it)."""
        return {"track": self.track, "align": self.align, "figures": self.figures,
                "bag_format": self.bag_format}


def pin_threads() -> None:
    """One OpenCV thread in this process (BLAS and OpenMP are pinned to one by the Dask nanny's
    ``pre-spawn-environ`` before the worker starts)."""
    import cv2

    cv2.setNumThreads(1)


class FrameCounter:
    """Tracking's per-frame hook: sends the number of frames done as a Dask event, at most every
    :data:`FRAMES_EVENT_PERIOD_S`, so the client's progress bar can count frames."""

    def __init__(self, name: str, part: int | None = None) -> None:
        self.name = name
        self.part = part
        self.frames = 0
        self._last = 0.0
        try:
            from distributed import get_worker

            self._worker = get_worker()
        except (ImportError, ValueError):  # not inside a Dask worker
            self._worker = None

    def add(self, index: int, luma: Any, spot: Any) -> None:
        if _STOP_HERE.is_set():
            raise RunStopped("the campaign was stopped")
        self.frames = index + 1
        now = time.monotonic()
        if self._worker is not None and now - self._last >= FRAMES_EVENT_PERIOD_S:
            self._last = now
            self.flush()

    def flush(self) -> None:
        if self._worker is not None:
            with contextlib.suppress(Exception):  # progress is never worth failing a run
                self._worker.log_event(FRAMES_TOPIC, {"run": self.name, "part": self.part,
                                                      "frames": self.frames})


class PeakMemory:
    """Samples this process's resident memory while a run works (a context manager); ``peak``
    is the largest value seen (bytes), so that run.json says what a run needs of a worker."""

    def __init__(self, period_s: float = 0.05) -> None:
        import threading

        import psutil  # a dependency of distributed

        self._process = psutil.Process()
        self._period = period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self.peak = self._process.memory_info().rss

    def _sample(self) -> None:
        while not self._stop.wait(self._period):
            self.peak = max(self.peak, self._process.memory_info().rss)

    def __enter__(self) -> PeakMemory:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, self._process.memory_info().rss)


def one_line(exc: BaseException) -> str:
    """An exception as the one-line reason of a failed run."""
    text = " ".join(str(exc).split())
    if isinstance(exc, InputError):
        return text or "bad input"
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


@contextlib.contextmanager
def recorded_warnings(into: list[str], prefix: str = "") -> Any:
    """Every warning raised in the block goes into ``into`` as one line (``prefix`` first)
    instead of a worker's stderr with its source line: vass's own warnings, and other
    libraries' but numerical RuntimeWarnings (which the command line shows only with
    ``--debug``); the notes that a file beside an input was read are left out (every run of a
    campaign would repeat them)."""
    from vass_base.errors import SidecarFileWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:  # a run that fails keeps what was said before it failed
            for warning in caught:
                if issubclass(warning.category,
                              SidecarFileWarning | RuntimeWarning | DeprecationWarning):
                    continue
                text = prefix + " ".join(str(warning.message).split())
                if text not in into:
                    into.append(text)


def calibrate_grid(source: str, camera: str | None, target: str) -> dict[str, Any]:
    """Calibrate a lit grid image or video once, into ``target`` (a calib.json).

    Returns
    -------
    dict
        ``{"path": target, "warnings": [...]}``, or ``{"error": one-line reason}`` when the
        calibration failed.
    """
    from vass.grid_calibration import calibrate_file

    pin_threads()
    said: list[str] = []
    if Path(target).is_file():
        return {"path": target, "warnings": said}
    try:
        with recorded_warnings(said, f"calibration of {Path(source).name!r}: "):
            calibrate_file(source, target, camera=camera, figure="auto")
    except Exception as exc:  # recorded against every run that needs this calibration
        return {"error": f"calibration of {Path(source).name!r} failed: {one_line(exc)}"}
    return {"path": target, "warnings": said}


def process_run(spec: RunSpec, calibration: str | dict[str, Any], out_root: str,
                options: RunOptions, run_hash: str) -> dict[str, Any]:
    """Track and align one run into ``OUT/runs/<name>/``; never raises for a bad run.

    Parameters
    ----------
    spec
        The campaign row.
    calibration
        Path of the calib.json, or the result of :func:`calibrate_grid`.
    out_root
        The campaign's output folder.
    options
        The campaign's options.
    run_hash
        The run's input and option hash, kept in its ``run.json`` for resuming.

    Returns
    -------
    dict
        The run's record: ``name``, ``status`` (``ok`` or ``failed``), ``reason``, ``hash``,
        ``seconds``, ``frames``, ``worker``, ``warnings`` and, when ok, ``cpu_seconds`` (CPU
        time of the worker process meanwhile, all its threads), ``peak_rss_mb`` (the
        worker's largest resident memory during the run, MiB) and ``headline`` (the summary
        fields of its alignment.json).
    """
    start, cpu_start = time.perf_counter(), time.process_time()
    record: dict[str, Any] = {"name": spec.name, "hash": run_hash, "status": STATUS_FAILED,
                              "reason": "", "frames": None, "warnings": [],
                              "worker": f"{socket.gethostname()}:{os.getpid()}"}
    runs = Path(out_root) / "runs"
    staging = runs / f".{spec.name}.partial-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    try:
        pin_threads()
        if isinstance(calibration, dict):
            if "error" in calibration:
                raise InputError(calibration["error"])
            record["warnings"] += calibration.get("warnings", [])
            calibration = calibration["path"]
        staging.mkdir(parents=True)
        with PeakMemory() as memory:
            _track_and_align(spec, calibration, staging, options, record)
        record["peak_rss_mb"] = round(memory.peak / 2**20, 1)
        record["status"] = STATUS_OK
        record["seconds"] = round(time.perf_counter() - start, 3)
        record["cpu_seconds"] = round(time.process_time() - cpu_start, 3)
        from vass_base.atomic import write_json_atomic

        write_json_atomic(record, staging / RUN_RECORD)
        _publish(staging, runs / spec.name)
    except Exception as exc:  # the run fails, the campaign goes on
        record["status"] = STATUS_FAILED
        record["reason"] = one_line(exc)
        record["seconds"] = round(time.perf_counter() - start, 3)
        shutil.rmtree(staging, ignore_errors=True)
    return record


def _track_and_align(spec: RunSpec, calibration: str, folder: Path, options: RunOptions,
                     record: dict[str, Any]) -> None:
    from vass.alignment.align_log import LOG_KEYWORDS, align_files
    from vass.alignment.options import AlignOptions
    from vass.campaign.summary import headline
    from vass.formats.track_csv import lights_path, write_lights_csv, write_track_csv
    from vass.tracking.track_video import track

    counter = FrameCounter(spec.name)
    track_options = {**options.track, "marker_height": spec.marker_height}
    lights = None
    with recorded_warnings(record["warnings"], "track: "):
        if spec.tags is not None:  # the robot's pose from its tags (the LED options unused)
            from vass.tags.tracker import tags_csv_path, track_tags, write_tags_csv

            result = track_tags(spec.video, calibration, spec.tags)
            table = result.table
            write_tags_csv(result.tags, tags_csv_path(folder / "track.csv"))
        elif spec.marker is not None:  # the robot's pose from its marker, in one pass
            marker_options = {k: v for k, v in options.track.items()
                              if k not in ("marker_height", "interpolate_gaps")}
            tracked = track(spec.video, calibration, marker=spec.marker, recorder=counter,
                            threads=options.decoder_threads, **marker_options)
            table, lights = tracked.table, tracked.lights
        elif _split(spec, options):
            table = _track_in_chunks(spec, calibration, options, track_options)
            record["chunks"] = len(table.attrs["summary"]["chunks"])
            record["repaired_frames"] = sum(s["repaired_frames"]
                                            for s in table.attrs["summary"]["seams"])
        else:
            table = track(spec.video, calibration, recorder=counter,
                          threads=options.decoder_threads, **track_options).table
    counter.flush()
    record["frames"] = int(len(table))
    flags = table["flag"].value_counts()
    record["frames_ok"] = int(flags.get("ok", 0))
    write_track_csv(table, folder / "track.csv")
    if lights is not None:
        write_lights_csv(lights, lights_path(folder / "track.csv"))
    settings = dict(options.align)
    reading = {key: settings.pop(key) for key in LOG_KEYWORDS if key in settings}
    if spec.topic is not None:
        reading["topic"] = spec.topic
    if spec.time_offset is not None:
        settings["time_offset_s"] = spec.time_offset
    said: list[str] = []
    with recorded_warnings(said, "align: "):
        result = align_files(folder / "track.csv", spec.log, folder,
                             options=AlignOptions.from_kwargs(settings),
                             figures=options.figures, bag_format=options.bag_format,
                             progress=False, **reading)
    record["warnings"] += [f"align: {' '.join(str(w).split())}" for w in result.warnings]
    record["warnings"] += [w for w in said if w not in record["warnings"]]
    record["headline"] = headline(result.report)


def _split(spec: RunSpec, options: RunOptions) -> bool:
    """True if the run's video is longer than ``split_minutes`` (by its container's count and
    rate, as the campaign's check read them: opening the video again here cost a probe of its
    first frames per run, 0.1-1 s of 2.7K)."""
    if not options.split_minutes or not spec.frames:
        return False
    fps = spec.fps
    if not fps:
        from vass.video.chapters import open_recording

        with open_recording(spec.video, threads=False) as source:
            fps = source.info.fps or 30000 / 1001
    return spec.frames / fps > 60.0 * options.split_minutes


class ChunkCounter:
    """Prepares the worker a chunk task runs on (one OpenCV thread) and builds the chunk's
    progress hook there (picklable: it travels with the task)."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __call__(self, chunk: Any) -> FrameCounter:
        pin_threads()
        return FrameCounter(self.name, part=chunk.number)


def _track_in_chunks(spec: RunSpec, calibration: str, options: RunOptions,
                     track_options: dict[str, Any]) -> Any:
    """The run's track from chunk tasks submitted from this task (Dask's tasks-from-tasks:
    this task leaves its worker's slot while it waits); in turn here outside a worker."""
    from vass.tracking.chunked import ChunkOptions, track_chunked

    chunks = ChunkOptions(chunk_seconds=60.0 * float(options.split_minutes or 0))
    keywords = {**track_options, "threads": options.decoder_threads}
    try:
        from distributed import get_worker, worker_client

        get_worker()
    except (ImportError, ValueError):
        return track_chunked(spec.video, calibration, chunks=chunks, **keywords)
    with worker_client() as client:
        return track_chunked(spec.video, calibration, chunks=chunks, client=client,
                             counter=ChunkCounter(spec.name), **keywords)


def _publish(staging: Path, final: Path) -> None:
    """Rename the finished staging folder onto the run's name; an older result moves aside
    first (``.<name>.old-<token>``) and is removed after.  Then the leftovers of the same run
    go: staging folders of workers lost mid-run, and results set aside by a replacement that
    was interrupted between its two renames (the complete result now stands).

    A result that was a symbolic link (a user's link to a folder elsewhere) is moved aside and
    removed as a link: its target is never touched."""
    old = None
    if final.exists() or final.is_symlink():
        old = final.with_name(f"{SET_ASIDE.format(name=final.name)}{uuid.uuid4().hex[:8]}")
        os.rename(final, old)
    os.rename(staging, final)
    if old is not None:
        _remove(old)
    for pattern in (".{name}.partial-*", SET_ASIDE + "*"):
        for stale in final.parent.glob(pattern.format(name=final.name)):
            _remove(stale)


#: Where an older result waits while the new one is renamed onto the run's name.
SET_ASIDE = ".{name}.old-"


def _remove(path: Path) -> None:
    """Remove a folder, or only the link when it is a symbolic link."""
    if path.is_symlink() or path.is_file():
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
    else:
        shutil.rmtree(path, ignore_errors=True)


def set_aside_names(runs: Path) -> set[str]:
    """The runs with a result set aside in ``runs`` (one listing of the folder)."""
    marker = SET_ASIDE.format(name="")[1:]  # ".old-"
    try:
        entries = [entry.name for entry in os.scandir(runs)]
    except OSError:
        return set()
    return {entry[1:entry.rindex(marker)] for entry in entries
            if entry.startswith(".") and marker in entry}


def restore_set_aside(runs: Path, name: str) -> None:
    """Before a campaign is planned: when a replacement of run ``name`` was interrupted
    between moving the older result aside and renaming the new one into place, the run's
    name is empty and the complete older result waits under ``.<name>.old-<token>``; it is
    renamed back (the newest, when several).  When the run's name holds a result, what was
    set aside is stale and removed.

    Parameters
    ----------
    runs
        The campaign's ``OUT/runs`` folder.
    name
        The run's name.
    """
    waiting = sorted(runs.glob(SET_ASIDE.format(name=name) + "*"),
                     key=lambda p: p.lstat().st_mtime)
    final = runs / name
    if waiting and not (final.exists() or final.is_symlink()):
        complete = [p for p in waiting if (p / RUN_RECORD).is_file()]
        if complete:
            os.rename(complete[-1], final)
            waiting.remove(complete[-1])
    for stale in waiting:
        _remove(stale)
