"""``sim.simulate``: one run of a controller on a scenario, as a :class:`SimulationResult`."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from calib.marker import LED_HEIGHT_M
from sim.control import make_controller
from sim.differentiator import LevantDifferentiator
from sim.limits import CommandLimits
from sim.loop import LoopConfig, run_batch
from sim.meta import build_meta
from sim.model.parameters import NOMINAL
from sim.result import SimulationResult, build_frames
from sim.scenario import Scenario, make_scenario, with_duration
from sim.sensors import SensorModel
from vass_base.errors import InputError

NOISE_MODES = ("default", "off")


def build_config(noise: str = "default", feedback: str = "odometry", d: float | None = None,
                 delay_s: float | None = None, sensors: SensorModel | None = None,
                 limits: CommandLimits | None = None, lipschitz: float | None = None,
                 slip_gradient: float = 0.05, anti_windup: bool = True,
                 error_derivative: str = "measured",
                 sample_time_s: float = 0.01, substeps: int = 10) -> LoopConfig:
    """A :class:`LoopConfig` from the user-facing options (see :func:`simulate`)."""
    if noise not in NOISE_MODES:
        raise InputError(f"unknown noise mode {noise!r}; choose default or off")
    if sensors is None:
        sensors = SensorModel() if noise == "default" else SensorModel.ideal()
    if delay_s is not None:
        sensors = replace(sensors, delay_s=float(delay_s))
    nominal = NOMINAL if d is None else replace(NOMINAL, d=float(d))
    diff = LevantDifferentiator(None if lipschitz is None else float(lipschitz))
    if not (math.isfinite(slip_gradient) and slip_gradient >= 0):
        raise InputError(f"slip gradient must be >= 0 rad/(m/s^2) (got {slip_gradient})")
    return LoopConfig(sample_time_s=sample_time_s, substeps=substeps, feedback=feedback,
                      sensors=sensors, limits=limits or CommandLimits(), nominal=nominal,
                      differentiator=diff, slip_gradient=slip_gradient, anti_windup=anti_windup,
                      error_derivative=error_derivative)


def simulate(controller: str = "host", scenario: str | Scenario = "paper", *,
             duration: float | None = None,
             seed: int = 0, noise: str = "default", feedback: str = "odometry",
             preset: str = "paper", gains: dict[str, Any] | None = None,
             perturbation: str = "worst-corner", led_offset: tuple[float, float] = (0.0, 0.0),
             led_height: float = LED_HEIGHT_M, d: float | None = None, delay_s: float | None = None,
             sensors: SensorModel | None = None, limits: CommandLimits | None = None,
             lipschitz: float | None = None, slip_gradient: float = 0.05,
             anti_windup: bool = True, error_derivative: str = "measured",
             sample_time_s: float = 0.01, substeps: int = 10) -> SimulationResult:
    """Simulate one run of ``controller`` on ``scenario``.

    Parameters
    ----------
    controller : {"host", "st", "pid"}
    scenario : {"paper", "figure-eight", "rounded-square"} or Scenario
        A named scenario, or a :class:`sim.scenario.Scenario` built by the caller (a robot of a
        scene, :mod:`sim.scene`); ``perturbation`` then does not apply (its phases carry it).
    duration : float, optional
        Seconds to simulate (default: the scenario's three cycles, 24 pi s = 75.4 s for ``paper``).
    seed : int
        Seed of the measurement noise (and of a ``random`` perturbation).
    noise : {"default", "off"}
        ``off``: ideal sensors and link (no quantisation, jitter, delay or odometry scale error).
    feedback : {"odometry", "truth"}
        What the controller feeds back.
    preset : {"paper", "formula"}
        HOST gain preset (see :class:`sim.control.HostController`).
    gains : dict, optional
        Gains overriding the controller's defaults (e.g. ``{"lam": 2.0}`` for ST).
    perturbation : {"worst-corner", "random", "none"}
        How the true parameters differ from nominal in cycle 2.
    led_offset : (dx, dy)
        The LED in the robot frame relative to the controlled point, m.
    led_height : float
        The LED's height above the floor, m.
    d : float, optional
        Distance of the controlled point P ahead of the robot's centre C, m (default: the
        model's nominal 0.15 m).
    delay_s : float, optional
        The serial link's delay, s (default: the sensor model's).
    sensors : SensorModel, optional
        Encoders, odometry and link (default: :class:`sim.sensors.SensorModel`, or ideal
        sensors with ``noise="off"``).
    limits : CommandLimits, optional
        Magnitude and rate limits on the commands (default: :class:`sim.limits.CommandLimits`).
    lipschitz : float, optional
        The Levant differentiator's bound L on the second derivative (default: 1.5 times the
        reference's largest acceleration).
    slip_gradient : float
        Lateral slip angle per lateral acceleration of the plant, rad/(m/s^2).
    anti_windup : bool
        Hold the integrators while a command limit is active.
    error_derivative : {"measured", "differentiator"}
        How every controller gets de/dt (see :class:`sim.loop.LoopConfig`).
    sample_time_s : float
        The control period, s.
    substeps : int
        Plant steps per control period (10: a 1 ms grid, also the truth's sampling).
    """
    ctrl = make_controller(controller, preset, **(gains or {}))
    scen = (scenario if isinstance(scenario, Scenario)
            else make_scenario(scenario, perturbation, seed))
    if duration is not None:
        scen = with_duration(scen, float(duration))
    if not (math.isfinite(led_height) and led_height >= 0):
        raise InputError(f"LED height must be >= 0 m (got {led_height})")
    config = build_config(noise=noise, feedback=feedback, d=d, delay_s=delay_s, sensors=sensors,
                          limits=limits, lipschitz=lipschitz, slip_gradient=slip_gradient,
                          anti_windup=anti_windup, error_derivative=error_derivative,
                          sample_time_s=sample_time_s, substeps=substeps)
    raw = run_batch(ctrl, scen, config, n=1, seed=seed)
    log, truth = build_frames(raw, 0, scen, tuple(led_offset), led_height)
    meta = build_meta(ctrl, scen, config, seed=seed, noise=noise, led_offset=led_offset,
                      led_height=led_height)
    return SimulationResult(log, truth, meta)
