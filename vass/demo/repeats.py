"""``vass demo --repeats K``: the demo as a campaign, K seeds per controller, through
``vass batch``.

1. Each (controller, repetition) is simulated and filmed on a Dask worker
   (``DIR/inputs/<controller>-<k>/run/`` and ``footage/``), with seed ``seed + k - 1`` for both
   the simulator's sensor noise and the renderer's image noise, and the controller's clock
   offset of the default demo.
2. The camera is calibrated once from the first run's lit grid, with the camera height taped to
   within the demo's 4 mm (``DIR/calib/calib.json``), as in the default demo.
3. ``DIR/campaign.csv`` (labels ``controller``, ``repetition``, ``seed``) goes through
   :func:`vass.campaign.run_batch.batch` on the same cluster: ``DIR/campaign/`` holds the runs,
   ``summary.csv``, ``statistics.csv``, ``controller_cycle.csv`` and ``report.html``.

Footage already rendered (its ``render.json`` is written last) is not rendered again, and the
batch skips runs already done, so an interrupted demo resumes.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from vass.campaign.result import CampaignResult
from vass.demo.config import DemoConfig
from vass_base.atomic import ensure_writable_dir, write_text_atomic
from vass_base.errors import InputError


@dataclass(frozen=True)
class FilmJob:
    """One run to simulate and film (what a worker gets: names, numbers and a folder).

    Parameters
    ----------
    controller
        ``host``, ``st`` or ``pid``.
    repetition
        Which of the controller's repetitions (1, 2, ...).
    seed
        Seed of the simulator's sensor noise and of the renderer's image noise.
    folder
        Where the run and its footage go (``run/``, ``footage/``).
    duration
        Seconds to simulate (None: the scenario's three cycles).
    led_offset
        The LED in the robot frame relative to the controlled point (m).
    led_height
        The LED's height above the floor (m).
    clock_offset
        Video time minus robot time of the footage (s).
    """

    controller: str
    repetition: int
    seed: int
    folder: str
    duration: float | None
    led_offset: tuple[float, float]
    led_height: float
    clock_offset: float


def film(job: FilmJob) -> str:
    """Simulate and render one run into ``job.folder``; returns the folder.  Skipped when its
    footage is complete (``render.json`` present)."""
    import sim
    from sim.render.footage import RenderOptions, render_run
    from sim.render.grid import floor_map
    from sim.render.placement import default_camera
    from sim.render.timing import VideoClock
    from vass.campaign.tasks import pin_threads

    pin_threads()
    folder = Path(job.folder)
    if (folder / "footage" / "render.json").is_file():
        return job.folder
    run = sim.simulate(job.controller, "paper", duration=job.duration, seed=job.seed,
                       led_offset=job.led_offset, led_height=job.led_height)
    sim.write_run(run, folder / "run")
    camera = default_camera()
    options = RenderOptions(seed=job.seed, clock=VideoClock(offset=job.clock_offset))
    render_run(folder / "run", folder / "footage" / "video.mp4", camera, options,
               floor=floor_map(camera, options.floor))
    return job.folder


def jobs(folder: Path, config: DemoConfig, repeats: int) -> list[FilmJob]:
    """The campaign's runs: every controller, ``repeats`` seeds each."""
    return [FilmJob(controller=c, repetition=k, seed=config.seed + k - 1,
                    folder=str(folder / "inputs" / f"{c}-{k}"), duration=config.duration,
                    led_offset=tuple(config.led_offset), led_height=config.led_height,
                    clock_offset=config.clock_offset(c))
            for c in config.controllers for k in range(1, repeats + 1)]


def calibrate_once(grid: Path, target: Path, config: DemoConfig) -> Path:
    """The demo's calibration: the lit grid with the camera height taped (true height plus the
    demo's tape error), written to ``target`` unless it is there already."""
    from calib.grid import FitConfig
    from sim.render.placement import default_camera
    from vass.grid_calibration.calibrate_grid import calibrate_file

    if target.is_file():
        return target
    height = round(default_camera().pose.height + config.camera_height_error, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        calibrate_file(grid, target, fit=FitConfig(camera_height=height))
    return target


def write_campaign_file(path: Path, films: list[FilmJob], calibration: Path) -> Path:
    """The CAMPAIGN.csv of the filmed runs (absolute paths)."""
    lines = ["name,video,log,calibration,marker_height,controller,repetition,seed"]
    for job in films:
        folder = Path(job.folder)
        lines.append(f"{job.controller}-{job.repetition},{folder / 'footage' / 'video.mp4'},"
                     f"{folder / 'run' / 'log.csv'},{calibration},{job.led_height},"
                     f"{job.controller},{job.repetition},{job.seed}")
    return write_text_atomic("\n".join(lines) + "\n", path)


def run_demo_campaign(folder: str | Path, config: DemoConfig, repeats: int, *,
                      scheduler: str | None = None, workers: int | None = None,
                      progress: bool = False,
                      say: Callable[[str], None] | None = None) -> CampaignResult:
    """Film ``repeats`` seeds per controller on Dask and run them as a campaign.

    Parameters
    ----------
    folder
        Output folder (see module docs).
    config
        The demo's settings (controllers, duration, seed, LED, clock offsets).
    repeats
        Seeds per controller (>= 1).
    scheduler, workers
        An existing Dask scheduler, or the size of the embedded local cluster.
    progress
        Progress bars on stderr.
    say
        Called with one line per finished stage.

    Returns
    -------
    CampaignResult
        The campaign's summary table (``.summary``) and what was done.
    """
    from vass.campaign.engine import dask_client, gather_with_bar
    from vass.campaign.run_batch import batch

    if repeats < 1:
        raise InputError(f"--repeats must be at least 1 (got {repeats})")
    say = say or (lambda line: None)
    out = ensure_writable_dir(folder).resolve()
    films = jobs(out, config, repeats)
    with dask_client(scheduler, workers) as client:
        gather_with_bar(client, film, films, [f"vass-demo-film-{Path(j.folder).name}"
                                              for j in films],
                        desc="filming", unit="run", progress=progress)
        say(f"filmed {len(films)} runs ({repeats} seeds x {len(config.controllers)} "
            f"controllers) in {out / 'inputs'}")
        calibration = calibrate_once(Path(films[0].folder) / "footage" / "grid.png",
                                     out / "calib" / "calib.json", config)
        say(f"calibrated the camera from {Path(films[0].folder).name}'s grid.png: "
            f"{calibration}")
        campaign = write_campaign_file(out / "campaign.csv", films, calibration)
        return batch(campaign, out / "campaign", scheduler=client.scheduler.address,
                     progress=progress)


def statistics_lines(summary: pd.DataFrame) -> list[str]:
    """The grouped figures a researcher reads first: per controller, mean +- sd (95 % CI) of the
    camera-measured tracking error per cycle, the ATE and the odometry drift, in mm."""
    from vass.campaign.statistics import describe

    ok = summary[summary["status"] == "ok"]
    columns = [c for c in ok.columns if c.startswith("cycle") and c.endswith("_true_rmse_m")]
    columns += ["ate_rmse_m", "odometry_drift_end_m"]
    lines = [f"{'controller':10s} {'metric':22s} {'runs':>4s} {'mean':>8s} {'sd':>7s} "
             f"{'95% CI of the mean (mm)':>24s}"]
    for controller, part in ok.groupby("controller", sort=False):
        for column in columns:
            if column not in part:
                continue
            d = describe(part[column].to_numpy(dtype=float) * 1000.0)
            interval = f"[{d['ci95_low']:.3g}, {d['ci95_high']:.3g}]" if d["count"] > 1 else "-"
            lines.append(f"{controller:10s} {column:22s} {d['count']:4d} {d['mean']:8.3g} "
                         f"{d['sd']:7.3g} {interval:>24s}")
    return lines
