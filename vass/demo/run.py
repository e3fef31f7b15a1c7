"""``vass demo``: the whole chain on the paper's experiment, for HOST, ST and PID.

For each controller, in ``DIR/<controller>/``:

1. ``run/`` — simulate the paper's scenario (``sim.simulate``), odometry fed back;
2. ``footage/`` — film it (``sim.render``): ``video.mp4``, ``grid.png``, ``truth_px.csv``,
   ``camera.json``, ``render.json``, each run with its own camera clock;
3. ``track.csv`` — track the LED (``vass.track``) with the calibration of step 0;
4. ``align/`` — align the track with the run's ``log.csv`` (``vass.align``): time offset, frame,
   lever arm, ATE, drift, tracking error per cycle, figures;
5. ``action_shot.png`` — the light trail over the lit grid with the reference placed by the
   alignment (the camera-measured version of the paper's Figs. 18-20);

and once, before the first track, ``DIR/calib/calib.json``: the grid is filmed once with the
lights on, so the first run's ``grid.png`` calibrates the camera for all three (as in a lab).

With more than one controller on two cores or more, steps 3-5 of a controller run in a second
process (:mod:`vass.demo.analyst`) while the next controller is simulated and rendered
(:func:`overlaps`): the renderer and the tracker each leave part of the cores idle, and the
alignment's figures are one thread's work.  Each stage computes the same either way.

Every stage's outputs stay on disk as they are finished, so a failure keeps what was done; the
report (``report.md``, ``demo.json``, ``accuracy.csv``, ``summary.png``) is written at the end
from what exists, and names any stage that failed.
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from calib.calibration import Calibration
from vass.demo.accuracy import camera_vs_truth, detection_counts, pixels_vs_truth
from vass.demo.config import DemoConfig
from vass_base.atomic import ensure_writable_dir
from vass_base.errors import InputError


@dataclass
class ControllerOutcome:
    """What the chain produced and measured for one controller (paths and numbers).

    Attributes
    ----------
    controller
        ``host``, ``st`` or ``pid``.
    folder
        Its folder of the demo (``run/``, ``footage/``, ``track.csv``, ``report/``).
    seconds
        Wall time of each step (s), by step name.
    numbers
        What was measured (accuracy against the truth, speeds, warnings), by name.
    failed
        Why the chain failed for this controller (one line); None when it did not.
    """

    controller: str
    folder: Path
    seconds: dict[str, float] = field(default_factory=dict)
    numbers: dict[str, Any] = field(default_factory=dict)
    failed: str | None = None


@dataclass
class DemoOutcome:
    """The whole demo: the calibration and one :class:`ControllerOutcome` per controller.

    Attributes
    ----------
    folder
        The demo's output folder.
    config
        What the demo was asked to do.
    calibration
        The calibration's numbers (its fit and its error against the true camera).
    controllers
        One outcome per controller, in the configuration's order.
    seconds
        Wall time of the whole demo (s).
    """

    folder: Path
    config: DemoConfig
    calibration: dict[str, Any] = field(default_factory=dict)
    controllers: list[ControllerOutcome] = field(default_factory=list)
    seconds: float = 0.0


def run_demo(folder: str | Path, config: DemoConfig | None = None, progress: bool = False,
             say: Callable[[str], None] | None = None) -> DemoOutcome:
    """Run the chain for every controller of ``config`` into ``folder`` and write the report.

    Parameters
    ----------
    folder
        Output folder (created).
    config
        See :class:`DemoConfig` (None: the defaults).
    progress
        Progress bars of the long stages on stderr.
    say
        Called with one line per finished stage (None: silent).

    Raises
    ------
    InputError
        After writing the report, if a stage failed on bad input (the message names it).
    """
    from sim.render.grid import floor_map
    from sim.render.placement import default_camera
    from vass.demo.report import write_demo_report

    config = config if config is not None else DemoConfig()
    out = ensure_writable_dir(folder)
    say = say or (lambda line: None)
    start = time.perf_counter()
    outcome = DemoOutcome(out, config)
    camera = default_camera()
    options = _render_options(config)
    floor = floor_map(camera, options.floor)
    calibration: Calibration | None = None
    first_error: InputError | None = None
    analyst = Analyst(say) if overlaps(config) else None
    try:
        for controller in config.controllers:
            result = ControllerOutcome(controller, out / controller)
            outcome.controllers.append(result)
            try:
                _simulate(result, config, say)
                _render(result, config, camera, floor, progress, say)
                if calibration is None:
                    calibration = _calibrate(outcome, result, camera, config, say)
                if analyst is not None:  # tracked while the next controller is rendered
                    analyst.submit(result, Path(outcome.calibration["path"]), config)
                    continue
                _analyse(result, calibration, config, progress, say)
            except InputError as exc:
                result.failed = str(exc)
                first_error = first_error or exc
                say(f"[{controller}] failed: {exc}")
                if calibration is None:
                    break  # nothing downstream can run without a calibration
        if analyst is not None:
            failed = analyst.wait()
            first_error = first_error or failed
    finally:
        if analyst is not None:
            analyst.close()
        outcome.seconds = time.perf_counter() - start
        write_demo_report(outcome)
    if first_error is not None:
        raise InputError(f"the demo stopped on a stage: {first_error}; what was done is in "
                         f"{out}")
    return outcome


# ---------------------------------------------------------------------------------------------
# tracking one controller while the next is rendered


def overlaps(config: DemoConfig) -> bool:
    """Whether the controllers' tracking and alignment run in a second process while the next
    controller is rendered: with more than one controller on a machine of two cores or more.

    Rendering (x264 and the composing thread) and tracking (FFmpeg's decoder threads and a
    little Python per frame) each leave part of two cores idle, and the alignment's figures
    are one thread's work: side by side they fill each other's idle time.  A process rather
    than a thread keeps the tracker's Python and the renderer's apart (no shared interpreter
    lock, no shared warnings filters).  What each stage computes is the same either way.
    """
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return len(config.controllers) > 1 and cores >= 2


class Analyst:
    """A second process (:mod:`vass.demo.analyst`) that tracks, aligns and draws the action shot
    of each rendered controller (:func:`analyse_in_process`), in the order they are submitted.

    Each controller's stage lines are said (``say``, from a reader thread) as soon as its
    analysis is done; its numbers, timings and failure are copied onto the
    :class:`ControllerOutcome` submitted by :meth:`wait`.
    """

    def __init__(self, say: Callable[[str], None]) -> None:
        import queue
        import subprocess
        import threading

        self._process = subprocess.Popen([sys.executable, "-m", "vass.demo.analyst"],
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self._say = say
        self._pending: list[ControllerOutcome] = []
        self._done: queue.Queue = queue.Queue()
        self._reader = threading.Thread(target=self._read, name="vass-demo-analyst",
                                        daemon=True)
        self._reader.start()

    def _read(self) -> None:
        from vass.demo.analyst import receive

        while True:
            try:
                ok, value = receive(self._process.stdout)
            except (EOFError, OSError, ValueError) as exc:
                self._done.put((False, RuntimeError(f"the demo's analysis process ended ({exc})")))
                return
            if ok:
                for line in value[1]:
                    self._say(line)
            self._done.put((ok, value))

    def submit(self, result: ControllerOutcome, calibration: Path, config: DemoConfig) -> None:
        """Queue the analysis of a rendered controller (``calibration``: its calib.json)."""
        from vass.demo.analyst import send

        send(self._process.stdin, (result, calibration, config))
        self._pending.append(result)

    def wait(self) -> InputError | None:
        """Wait for every analysis; the first stage failure on bad input, or None."""
        first: InputError | None = None
        while self._pending:
            ok, value = self._done.get()
            if not ok:
                raise value
            done, _ = value
            result = self._pending.pop(0)
            result.seconds.update(done.seconds)
            result.numbers.update(done.numbers)
            result.failed = done.failed
            if done.failed is not None and first is None:
                first = InputError(done.failed)
        return first

    def close(self) -> None:
        """End the process (at once if an analysis is still running: an interrupted demo)."""
        import contextlib

        with contextlib.suppress(OSError):
            self._process.stdin.close()
        if self._pending:
            self._process.kill()
        self._process.wait()
        self._reader.join(timeout=5.0)


#: What the analyst imports as it starts (while the first controller is rendered).
ANALYST_MODULES = ("vass.tracking.track_video", "vass.alignment.align_log",
                   "vass.alignment.validation", "vass.actionshot", "vass.formats.track_csv",
                   "matplotlib.figure", "matplotlib.backends.backend_agg")


def _analyst_setup() -> None:
    """The analyst process's warnings as the command line says them (one ``vass:`` line,
    numerical RuntimeWarnings left out), and its imports made."""
    import importlib

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"vass: warning: {' '.join(str(message).split())}", file=file or sys.stderr,
              flush=True)

    warnings.showwarning = show
    warnings.simplefilter("ignore", RuntimeWarning)
    for name in ANALYST_MODULES:
        importlib.import_module(name)


def analyse_in_process(result: ControllerOutcome, calibration: Path, config: DemoConfig
                       ) -> tuple[ControllerOutcome, list[str]]:
    """:func:`_analyse` in the analyst process: the outcome and the lines it said."""
    lines: list[str] = []
    try:
        _analyse(result, Calibration.load(calibration), config, False, lines.append)
    except InputError as exc:
        result.failed = str(exc)
        lines.append(f"[{result.controller}] failed: {exc}")
    return result, lines


def _analyse(result: ControllerOutcome, calibration: Calibration, config: DemoConfig,
             progress: bool, say: Callable[[str], None]) -> None:
    """Track the rendered controller, align it and draw its action shot."""
    trail = _track(result, calibration, config, progress, say)
    _align(result, config, say)
    _action_shot(result, calibration, config, trail)


# ---------------------------------------------------------------------------------------------
# stages


def _timed(result: ControllerOutcome, stage: str, say: Callable[[str], None], what: str,
           work: Callable[[], Any]) -> Any:
    t0 = time.perf_counter()
    value = work()
    result.seconds[stage] = time.perf_counter() - t0
    say(f"[{result.controller}] {stage}: {what} ({result.seconds[stage]:.1f} s)")
    return value


def _render_options(config: DemoConfig):
    from sim.render.footage import RenderOptions

    options = RenderOptions(seed=config.seed)
    if config.realism:
        from sim.render.preset import realistic_options
        from sim.scenario import make_scenario

        duration = (config.duration if config.duration is not None
                    else make_scenario("paper").duration)
        options = realistic_options(options, duration)
    return options


def _simulate(result: ControllerOutcome, config: DemoConfig, say) -> None:
    import sim

    def work():
        run = sim.simulate(result.controller, "paper", duration=config.duration,
                           seed=config.seed, led_offset=config.led_offset,
                           led_height=config.led_height)
        sim.write_run(run, result.folder / "run")
        return run

    run = _timed(result, "simulate", say, f"{result.folder / 'run'}", work)
    result.numbers["phases"] = run.meta.get("phases", [])


def _render(result: ControllerOutcome, config: DemoConfig, camera, floor, progress, say) -> None:
    from dataclasses import replace

    from sim.render.footage import render_run
    from sim.render.timing import VideoClock

    options = replace(_render_options(config),
                      clock=VideoClock(offset=config.clock_offset(result.controller)))
    video = result.folder / "footage" / "video.mp4"

    def work():
        return render_run(result.folder / "run", video, camera, options, progress=progress,
                          floor=floor)

    rendered = _timed(result, "render", say, f"{video}", work)
    result.numbers["frames"] = rendered.frames
    result.numbers["render_fps"] = rendered.frames / max(rendered.seconds, 1e-9)
    result.numbers["bitrate_mbps"] = rendered.bitrate / 1e6


def _calibrate(outcome: DemoOutcome, result: ControllerOutcome, camera, config: DemoConfig,
               say) -> Calibration:
    from calib.grid import FitConfig
    from vass.grid_calibration.calibrate_grid import calibrate_file

    measured_height = round(camera.pose.height + config.camera_height_error, 3)
    target = outcome.folder / "calib" / "calib.json"

    def work():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return calibrate_file(result.folder / "footage" / "grid.png", target,
                                  fit=FitConfig(camera_height=measured_height))

    done = _timed(result, "calibrate", say, f"{target} from {result.controller}'s grid.png",
                  work)
    fit = dict(done.result.calibration.fit or {})
    calibration = Calibration.load(target)
    outcome.calibration = {
        "path": str(target), "measured_camera_height_m": measured_height,
        "true_camera_height_m": float(camera.pose.height),
        "fitted_camera_height_m": float(calibration.camera.pose.height),
        "rms_px": fit.get("rms_px"), "max_px": fit.get("max_px"),
        "rms_mm": fit.get("rms_mm"), "n_points": fit.get("n_points"),
        "n_rejected": fit.get("n_rejected"), "warnings": fit.get("warnings", []),
        "seconds": result.seconds["calibrate"],
    }
    return calibration


def _track(result: ControllerOutcome, calibration: Calibration, config: DemoConfig,
           progress: bool, say):
    """Track the run's video; returns the light-trail recorder for the action shot."""
    from vass.actionshot import TrailRecorder
    from vass.formats.track_csv import write_track_csv
    from vass.tracking.track_video import TrackWarning, track

    video = result.folder / "footage" / "video.mp4"
    recorder = TrailRecorder(strobe_every=0)

    def work():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", TrackWarning)
            table = track(video, calibration, progress=progress, recorder=recorder,
                          marker_height=config.led_height).table
        write_track_csv(table, result.folder / "track.csv")
        result.numbers["track_warnings"] = [str(w.message) for w in caught
                                            if issubclass(w.category, TrackWarning)]
        return table

    table = _timed(result, "track", say, f"{result.folder / 'track.csv'}", work)
    result.numbers["track_fps"] = len(table) / max(result.seconds["track"], 1e-9)
    truth = pd.read_csv(result.folder / "run" / "truth.csv")
    truth_px = pd.read_csv(result.folder / "footage" / "truth_px.csv")
    offset = config.clock_offset(result.controller)
    result.numbers["camera_vs_truth"] = camera_vs_truth(table, truth, offset)
    result.numbers["pixels_vs_truth"] = pixels_vs_truth(table, truth_px)
    result.numbers["detection"] = detection_counts(table, truth_px)
    return recorder


def _align(result: ControllerOutcome, config: DemoConfig, say) -> None:
    from vass.alignment import align_files
    from vass.alignment.validation import against_truth

    report_dir = result.folder / "align"

    def work():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return align_files(result.folder / "track.csv", result.folder / "run" / "log.csv",
                               report_dir, meta=result.folder / "run" / "meta.json")

    aligned = _timed(result, "align", say, f"{report_dir}", work)
    truth = pd.read_csv(result.folder / "run" / "truth.csv")
    offset = config.clock_offset(result.controller)
    checked = against_truth(aligned, truth, clock_offset_s=offset,
                            led_offset_m=config.led_offset)
    report = aligned.report
    result.numbers["alignment"] = {
        "time_offset_s": aligned.time_offset_s,
        "time_offset_sigma_s": report.get("time_offset_sigma_s"),
        "true_time_offset_s": offset,
        "lever_arm_m": list(aligned.lever_arm_m), "true_lever_arm_m": list(config.led_offset),
        "ate_rmse_m": report["ate_rmse_m"], "ate_max_m": report["ate_max_m"],
        "rpe_rmse_m": report["rpe_rmse_m"],
        "odometry_drift_end_m": report["odometry_drift_end_m"],
        "odometry_drift_end_sigma_m": report.get("odometry_drift_end_sigma_m"),
        "odometry_model": report.get("odometry_model", {}).get("name"),
        "warnings": list(report.get("warnings", [])),
        "reliable": report.get("reliable"),
        "reliability_notes": list(report.get("reliability_notes", [])),
    }
    result.numbers["against_truth"] = checked


def _action_shot(result: ControllerOutcome, calibration: Calibration, config: DemoConfig,
                 recorder) -> None:
    from vass.actionshot import (
        draw_light_trail,
        read_background,
        read_placement,
        reference_from_log,
    )

    if recorder.trail is None:
        return
    table = pd.read_csv(result.folder / "track.csv")
    background = read_background(result.folder / "footage" / "grid.png", calibration.image_size)
    placement = read_placement(result.folder / "align" / "alignment.json",
                               result.folder / "run" / "meta.json")
    reference = reference_from_log(result.folder / "run" / "log.csv", placement)
    draw_light_trail(recorder.trail, calibration, config.led_height,
                     result.folder / "action_shot.png", table, background, reference,
                     title=f"{result.controller.upper()}: light trail of the camera's video, "
                           "reference placed by vass align")


def print_line(line: str) -> None:
    """The default ``say``: one line on stderr."""
    print(line, file=sys.stderr, flush=True)
