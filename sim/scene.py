"""Several robots in one scene: each its own run (controller, reference, start, seed), one marker.

A scene is what ``vass simulate --scene NAME -o DIR`` writes (the scene folder)::

    DIR/scene.json     kind "vass-scene", the robots (name, run folder, controller, seed,
                       reference, start pose), the closest approach found in the truth
    DIR/marker.json    every robot's lights in its body frame (docs/design.md, "Files")
    DIR/alpha/, ...    ordinary run folders (log.csv, truth.csv, meta.json), one per robot

``two-robots``: alpha runs HOST on the paper's scenario (circle of 1 m about the origin,
counter-clockwise, start (0.2, 0, 0)); beta runs PID on a smaller circle (0.7 m) whose centre
sits 0.32 m left of alpha's, at the same angular rate and sense, 1.2 rad behind, starting 0.2 m
outside its circle.  The circles cross twice near alpha's leftmost point (-0.96, +-0.29).  Both
scenarios have the paper's phases (cycle 2 perturbed parameters, cycle 3 centre shifted by
(-0.2, -0.2) m), so the robots meet once per cycle, 9.6 s into it: beta's front light comes
within 0.45 m (cycles 1 and 3) and 0.49 m (cycle 2) of alpha's rear light, with beta's nose 4 to
8 cm from alpha's body, their headings 69 degrees apart (the truth's figures, in
``scene.json``; :func:`closest_approach`).  Elsewhere their bodies stay at least 3.6 cm apart.
Both robots stay in the default camera's view.

What is not reached, and why: lights within 0.3 m of each other.  Every light rides on its
robot's centre line and the P3-AT is ~0.5 m square, so robots passing side by side keep their
lights a body width (0.5 m) apart, and lights come within 0.3 m only when a bumper is within a
few centimetres of the other body: one robot's front light and the other's rear light are
0.258 m plus the bumper gap apart when they follow in line, a front light and the side of the
other 0.23 m plus the gap.  Searches over crossing circles (equal and unequal radii, both
senses, 0.5 degree steps of phase; reference paths, the P3-AT footprint about the no-slip point)
found no collision-free scene with a gap of 3 cm closer than 0.42 m between lights, because the
robots meet again at the circles' other crossing; the phase above was then chosen on the
simulated truth as the closest whose bodies never come within 3 cm.

``two-robots-twins``: the same runs with identical markers (red front, blue rear on both), where
only the logs tell the robots apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from calib.marker import LED_HEIGHT_M
from sim.model.body import footprint_corners, rectangle_gap
from sim.references import Circle
from sim.result import SimulationResult
from sim.scenario import Phase, Scenario, make_scenario
from vass_base.errors import InputError
from vass_base.marker_file import Light, MarkerSet, RobotMarker, marker_set_to_dict

SCENES = ("two-robots", "two-robots-twins")

#: Distance of each light from the controlled point along the heading (m): 0.25 m apart.
LIGHT_HALF_SPACING_M = 0.125

#: Beta's circle: radius (m), centre (m) and its angle at t = 0 relative to alpha's (rad).
BETA_RADIUS_M = 0.70
BETA_CENTRE_M = (-0.32, 0.0)
BETA_PHASE_RAD = -1.2


@dataclass(frozen=True)
class SceneRobot:
    """One robot of a scene: its own run and its lights.

    Parameters
    ----------
    name
        The robot's name (its run folder, ``marker.json``'s name).
    controller
        ``host``, ``st`` or ``pid``.
    scenario
        Its reference, phases and start pose.
    seed
        Seed of its sensor noise.
    lights
        Its lights in the body frame (m).
    """

    name: str
    controller: str
    scenario: Scenario
    seed: int
    lights: tuple[Light, ...]


@dataclass(frozen=True)
class Scene:
    """A named scene: its robots.

    Parameters
    ----------
    name
        ``two-robots`` or ``two-robots-twins``.
    robots
        The robots, in ``marker.json``'s order.
    description
        One line on what happens in it.
    """

    name: str
    robots: tuple[SceneRobot, ...]
    description: str = ""

    @property
    def markers(self) -> MarkerSet:
        """The scene's ``marker.json`` content."""
        return MarkerSet(tuple(RobotMarker(r.name, r.lights) for r in self.robots))


@dataclass
class SceneResult:
    """The runs of a scene and what their truth says about the robots' passes.

    Attributes
    ----------
    scene
        The scene simulated.
    runs
        Each robot's :class:`sim.result.SimulationResult`, by name.
    approach
        :func:`closest_approach`'s summary of each pair of robots.
    """

    scene: Scene
    runs: dict[str, SimulationResult]
    approach: list[dict[str, Any]]


def _pair(front: str, rear: str, z: float = LED_HEIGHT_M) -> tuple[Light, Light]:
    return (Light(LIGHT_HALF_SPACING_M, 0.0, z, colour=front),
            Light(-LIGHT_HALF_SPACING_M, 0.0, z, colour=rear))


def _beta_scenario(alpha: Scenario, radius: float = BETA_RADIUS_M,
                   centre: tuple[float, float] = BETA_CENTRE_M,
                   phase: float = BETA_PHASE_RAD) -> Scenario:
    """Beta's circle with alpha's phases (same perturbation, same centre shift), starting 0.2 m
    outside its reference (clear of alpha's start), heading along it."""
    ref = alpha.reference
    reference = Circle(radius=radius, rate=ref.rate, centre=centre, phase=phase)
    (x0, y0), = reference.evaluate(np.array([0.0]))[0]
    outward = np.array((x0, y0)) - centre
    outward /= np.linalg.norm(outward)
    start = (float(x0 + 0.2 * outward[0]), float(y0 + 0.2 * outward[1]),
             float(phase + np.pi / 2))
    phases = tuple(Phase(p.name, p.start_s, p.end_s, p.parameter_factors, p.centre_offset)
                   for p in alpha.phases)
    return Scenario("scene-beta-circle", reference, phases, start, alpha.perturbation,
                    f"circle of {radius:g} m about ({centre[0]:g}, {centre[1]:g}), crossing "
                    "alpha's near (-1, 0); alpha's phases")


def make_scene(name: str, seed: int = 0, perturbation: str = "worst-corner",
               beta_phase: float = BETA_PHASE_RAD) -> Scene:
    """A scene by name.

    Parameters
    ----------
    name
        One of :data:`SCENES`.
    seed
        Alpha's noise seed; beta takes ``seed + 1``.
    perturbation
        Cycle-2 parameters of both robots (see :func:`sim.scenario.make_scenario`).
    beta_phase
        Beta's angle on its circle at t = 0 (rad); how far behind alpha it runs.
    """
    if name not in SCENES:
        raise InputError(f"unknown scene {name!r}; choose one of {', '.join(SCENES)}")
    alpha = make_scenario("paper", perturbation, seed)
    beta = _beta_scenario(alpha, phase=beta_phase)
    twins = name == "two-robots-twins"
    robots = (SceneRobot("alpha", "host", alpha, seed, _pair("red", "blue")),
              SceneRobot("beta", "pid", beta, seed + 1,
                         _pair("red", "blue") if twins else _pair("green", "white")))
    text = ("alpha (HOST, the paper's circle) and beta (PID, a 0.7 m circle crossing it) pass "
            "within 0.45-0.49 m of each other's lights once per cycle, bodies never closer than "
            "3.6 cm" + ("; identical markers" if twins else ""))
    return Scene(name, robots, text)


def light_positions(truth: pd.DataFrame, lights: tuple[Light, ...]) -> np.ndarray:
    """Floor positions (L, N, 3) (m) of a robot's lights at its truth's rows."""
    x, y, th = (truth[k].to_numpy(float) for k in ("x", "y", "theta"))
    c, s = np.cos(th), np.sin(th)
    return np.stack([np.stack([x + c * li.x - s * li.y, y + s * li.x + c * li.y,
                               np.full(len(x), li.z)], axis=-1) for li in lights])


def closest_approach(a: SimulationResult, b: SimulationResult, lights_a: tuple[Light, ...],
                     lights_b: tuple[Light, ...], near_m: float = 0.5,
                     step: int = 10) -> dict[str, Any]:
    """How close two robots come, from their truth (sampled every ``step`` ms).

    Parameters
    ----------
    a, b
        The two runs (truth on one 1 kHz clock from t = 0).
    lights_a, lights_b
        Their lights (body frame, m).
    near_m
        A *pass* is a stretch of time during which some light of one robot is closer than this
        to some light of the other (m, on the floor plane); 0.5 m, a body width, by default
        (see the module on why 0.3 m is not reached).
    step
        Truth rows between samples (10: every 10 ms).

    Returns
    -------
    dict
        ``light_distance_m`` (least floor distance between a light of a and one of b),
        ``light_distance_t_s``, ``body_gap_m`` (least gap between the two footprints,
        0 = touching; :mod:`sim.model.body`), ``body_gap_t_s``, ``collides`` and ``passes``: per
        pass its start, end, least light distance, the lights involved and the least body gap.
    """
    n = min(len(a.truth), len(b.truth))
    ta, tb = a.truth.iloc[:n:step], b.truth.iloc[:n:step]
    t = ta["t"].to_numpy(float)
    if not np.allclose(t, tb["t"].to_numpy(float), atol=1e-9):
        raise InputError("the two runs' truths are not on one clock; simulate them together")
    pa, pb = light_positions(ta, lights_a)[..., :2], light_positions(tb, lights_b)[..., :2]
    dist = np.linalg.norm(pa[:, None] - pb[None], axis=-1)  # (La, Lb, N)
    least = dist.min(axis=(0, 1))
    corners = [footprint_corners(*(tr[k].to_numpy(float) for k in ("x", "y", "theta")),
                                 d=float(run.meta["model"]["nominal"]["d"]))
               for tr, run in ((ta, a), (tb, b))]
    gap = rectangle_gap(*corners)
    passes = []
    near = least < near_m
    edges = np.flatnonzero(np.diff(np.concatenate([[0], near.astype(int), [0]])))
    for start, end in zip(edges[::2], edges[1::2], strict=True):
        k = start + int(np.argmin(least[start:end]))
        i, j = np.unravel_index(np.argmin(dist[:, :, k]), dist.shape[:2])
        passes.append({"start_s": float(t[start]), "end_s": float(t[end - 1]),
                       "t_s": float(t[k]), "light_distance_m": float(least[k]),
                       "lights": [int(i), int(j)],
                       "body_gap_m": float(gap[start:end].min())})
    return {"light_distance_m": float(least.min()), "light_distance_t_s": float(t[least.argmin()]),
            "body_gap_m": float(gap.min()), "body_gap_t_s": float(t[gap.argmin()]),
            "collides": bool(gap.min() <= 0.0), "near_m": near_m, "passes": passes}


def simulate_scene(scene: Scene, duration: float | None = None, **options: Any) -> SceneResult:
    """Simulate every robot of a scene, each its own run, and find their closest approaches.

    Parameters
    ----------
    scene
        From :func:`make_scene`.
    duration
        Seconds to simulate (default: the scenarios' three cycles).
    **options
        Passed to :func:`sim.simulate` for every robot (``noise``, ``feedback``, ``preset``,
        ``d``, ``delay_s``, ...).
    """
    from sim.api import simulate

    runs = {}
    for robot in scene.robots:
        front = robot.lights[0]
        runs[robot.name] = simulate(robot.controller, robot.scenario, duration=duration,
                                    seed=robot.seed, led_offset=(front.x, front.y),
                                    led_height=front.z, **options)
    approach = []
    for i, a in enumerate(scene.robots):
        for b in scene.robots[i + 1:]:
            entry = closest_approach(runs[a.name], runs[b.name], a.lights, b.lights)
            approach.append({"robots": [a.name, b.name], **entry})
    return SceneResult(scene, runs, approach)


def scene_record(result: SceneResult, options: dict[str, Any] | None = None) -> dict[str, Any]:
    """The content of ``scene.json``."""
    robots = []
    for robot in result.scene.robots:
        run = result.runs[robot.name]
        robots.append({"name": robot.name, "run": robot.name, "controller": robot.controller,
                       "seed": robot.seed, "scenario": robot.scenario.to_dict(),
                       "start_pose": list(robot.scenario.start_pose),
                       "d_m": run.meta["model"]["nominal"]["d"],
                       "lights": len(robot.lights)})
    return {"kind": "vass-scene", "scene": result.scene.name,
            "description": result.scene.description, "marker": "marker.json",
            "robots": robots, "closest_approach": result.approach,
            "identical_markers": result.scene.markers.identical_markers,
            **({"options": options} if options else {})}


def write_scene(result: SceneResult, directory: str | Path,
                options: dict[str, Any] | None = None) -> Path:
    """Write the scene folder (see the module): run folders, ``marker.json``, then
    ``scene.json`` last (its presence means the folder is complete).

    Parameters
    ----------
    result
        From :func:`simulate_scene`.
    directory
        The scene folder (created if needed).
    options
        The options it was simulated with, recorded in ``scene.json``.
    """
    from sim.io import write_run
    from vass_base.atomic import ensure_writable_dir, write_json_atomic

    folder = ensure_writable_dir(directory)
    for name, run in result.runs.items():
        write_run(run, folder / name)
    write_json_atomic(marker_set_to_dict(result.scene.markers), folder / "marker.json")
    write_json_atomic(scene_record(result, options), folder / "scene.json")
    return folder

