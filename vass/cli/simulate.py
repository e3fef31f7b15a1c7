"""``vass simulate``: runs of the bundled P3-AT simulator (HOST, ST, PID) as run folders.

One run writes ``DIR/log.csv``, ``DIR/truth.csv`` and ``DIR/meta.json`` (``--plot`` adds
``figure.png`` and ``metrics.json``); ``--compare host,st,pid`` writes one run folder per
controller, the paper-style comparison figures and a metrics table; ``--monte-carlo N`` steps N
robots as one batch and writes per-run metrics and a summary figure; ``--scene two-robots``
writes a scene folder (``scene.json``, ``marker.json`` and one run folder per robot, each its
own controller, reference, start and seed; :mod:`sim.scene`) for ``vass render``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from calib.marker import LED_HEIGHT_M

CONTROLLER_CHOICES = ("host", "st", "pid")
SCENARIO_CHOICES = ("paper", "figure-eight", "rounded-square")
SCENE_CHOICES = ("two-robots", "two-robots-twins")


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "simulate", help="simulate a P3-AT under HOST, ST or PID control",
        description="Simulate a Pioneer P3-AT (skid-steered) tracking a reference under HOST, ST "
                    "or PID control, with the paper's command limits, a 5 ms serial link, encoder "
                    "quantisation, noise and wheel odometry.  Writes log.csv (100 Hz, robot "
                    "clock), truth.csv (1 kHz, with the LED position) and meta.json.",
        epilog="Examples:  vass simulate --controller host -o run/ --plot;  "
               "vass simulate --compare host,st,pid -o cmp/;  "
               "vass simulate --monte-carlo 1000 --controller st -o mc/;  "
               "vass simulate --scene two-robots -o scene/ (then vass render scene/ -o "
               "scene/video.mp4)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    p.add_argument("--controller", choices=CONTROLLER_CHOICES, default=None,
                   help="controller of a single run or a Monte Carlo batch (default: host)")
    p.add_argument("--scene", choices=SCENE_CHOICES, default=None,
                   help="several robots in one scene, each its own run: two-robots (alpha "
                        "HOST on the paper's circle with a red front / blue rear light, beta "
                        "PID on a crossing 0.7 m circle with green / white; lights 0.25 m "
                        "apart, 0.30 m high), two-robots-twins (the same, both red / blue); "
                        "writes scene.json, marker.json and alpha/, beta/.  --duration, "
                        "--seed (alpha's; beta takes seed + 1), --noise, --feedback, --preset, "
                        "--perturbation, --d and --delay apply to both robots")
    p.add_argument("--scenario", choices=SCENARIO_CHOICES, default="paper",
                   help="reference and phases (default: paper, the three-cycle circle)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="seconds to simulate (default: the scenario's, 75.4 s for paper)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise (default 0)")
    p.add_argument("--noise", choices=("default", "off"), default="default",
                   help="'off': ideal sensors and link (no quantisation, jitter, delay, odometry "
                        "scale error)")
    p.add_argument("--feedback", choices=("odometry", "truth"), default="odometry",
                   help="what the controller feeds back (default: wheel odometry)")
    p.add_argument("--preset", choices=("paper", "formula"), default="paper",
                   help="HOST gains: the paper's printed betas (0.5, 4) or its formulas "
                        "(2/3, 1.5)")
    p.add_argument("--gain", action="append", default=[], metavar="NAME=VALUE",
                   help="override a gain, e.g. --gain ki=0.5 (HOST: kp, ki; ST: lam, k1, k2; "
                        "PID: kp, ki, kd); repeatable")
    p.add_argument("--perturbation", choices=("worst-corner", "random", "none"),
                   default="worst-corner", help="cycle-2 parameters (default: the box corner "
                                                "that maximises the linearisation's mismatch)")
    p.add_argument("--d", type=float, default=0.15, metavar="M",
                   help="distance from the no-slip point to the controlled point (default 0.15)")
    p.add_argument("--delay", type=float, metavar="S",
                   help="serial link delay (default 0.005 s; 0 with --noise off)")
    p.add_argument("--error-derivative", choices=("measured", "differentiator"),
                   default="measured", help="de/dt from measured velocities and the "
                   "differentiated reference (default) or Levant's differentiator on e")
    p.add_argument("--led-offset", type=float, nargs=2, default=(0.0, 0.0),
                   metavar=("DX", "DY"), help="LED position on the robot relative to the "
                                              "controlled point, m (default 0 0)")
    p.add_argument("--led-height", type=float, default=LED_HEIGHT_M, metavar="H",
                   help=f"LED height above the floor, m (default {LED_HEIGHT_M:.2f})")
    p.add_argument("--plot", action="store_true", help="also write paper-style figures")
    p.add_argument("--compare", metavar="LIST",
                   help="comma-separated controllers to run side by side, e.g. host,st,pid")
    p.add_argument("--monte-carlo", type=int, metavar="N",
                   help="N runs with cycle-2 parameters drawn in the +-20%% box, one batch")
    p.add_argument("--batch-size", type=int, default=None,
                   help="robots stepped together in a Monte Carlo, the unit of work a Dask "
                        "worker gets (memory bound; default 1000, or the runs split evenly "
                        "over the workers with --scheduler/--workers); the runs depend on the "
                        "seed and the batch size, not on where they are stepped")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="step the Monte Carlo's chunks on an existing Dask cluster "
                        "(tcp://HOST:PORT)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="step the Monte Carlo's chunks on an embedded local Dask cluster of N "
                        "worker processes")
    return p


def _gains(items: list[str]) -> dict[str, float]:
    from vass_base.errors import InputError

    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            number = float(value)
            if not math.isfinite(number):
                raise ValueError
            out[name.strip()] = number
        except ValueError:
            raise InputError(f"--gain {item!r} is not NAME=NUMBER, e.g. --gain ki=0.5") from None
    return out


def _options(args) -> dict:
    opts = {"scenario": args.scenario, "duration": args.duration, "seed": args.seed,
            "noise": args.noise, "feedback": args.feedback, "preset": args.preset,
            "d": args.d, "error_derivative": args.error_derivative}
    if args.delay is not None:
        opts["delay_s"] = args.delay
    return opts


def _say(args, text: str) -> None:
    if not args.quiet:
        print(text)


def run(args) -> int:
    from vass_base.atomic import removed_if_left_empty
    from vass_base.errors import InputError

    # the duration is checked once, by the simulator (sim.scenario.with_duration)
    if args.compare and args.monte_carlo:
        raise InputError("choose one of --compare and --monte-carlo")
    if args.scene:
        _check_scene_options(args)
    args.controller = args.controller or "host"
    gains = _gains(args.gain)
    with removed_if_left_empty(args.output) as out:
        return _run(args, out, gains)


def _run(args, out: Path, gains: dict) -> int:
    import sim
    from sim.metrics import run_metrics
    from vass_base.atomic import write_json_atomic, write_text_atomic
    from vass_base.errors import InputError

    if args.scene:
        return _scene(args, out)
    if args.monte_carlo is not None:
        return _monte_carlo(args, out, gains)
    if args.compare:
        names = [c.strip().lower() for c in args.compare.split(",") if c.strip()]
        bad = [c for c in names if c not in CONTROLLER_CHOICES]
        if bad or len(names) < 2 or len(set(names)) != len(names):
            raise InputError(f"--compare needs two or three distinct controllers from "
                             f"{','.join(CONTROLLER_CHOICES)} (got {args.compare!r})")
        if gains:
            raise InputError("--gain applies to one controller; use it without --compare")
        return _compare(args, out, names)

    result = sim.simulate(args.controller, gains=gains, perturbation=args.perturbation,
                          led_offset=tuple(args.led_offset), led_height=args.led_height,
                          **_options(args))
    sim.write_run(result, out)
    metrics = run_metrics(result)
    if args.plot:
        from sim.figures import comparison_figure

        comparison_figure({args.controller: result}, out / "figure.png")
        write_json_atomic(metrics, out / "metrics.json")
    write_text_atomic(_table({args.controller: metrics}), out / "metrics.md")
    _say(args, f"wrote {out}/log.csv, truth.csv, meta.json" + (", figure.png" if args.plot
                                                               else ""))
    _say(args, _table({args.controller: metrics}))
    return 0


def _check_scene_options(args) -> None:
    """Refuse the options a scene fixes itself (each robot has its own controller, reference,
    lights and gains)."""
    from vass_base.errors import InputError

    fixed = [("--controller", args.controller is not None), ("--compare", bool(args.compare)),
             ("--monte-carlo", args.monte_carlo is not None),
             ("--scenario", args.scenario != "paper"), ("--gain", bool(args.gain)),
             ("--led-offset", tuple(args.led_offset) != (0.0, 0.0)),
             ("--led-height", args.led_height != LED_HEIGHT_M), ("--plot", args.plot),
             ("--error-derivative", args.error_derivative != "measured")]
    given = [name for name, used in fixed if used]
    if given:
        raise InputError(f"--scene {args.scene} sets each robot's controller, reference, "
                         f"lights and gains itself; drop {', '.join(given)}")


def _scene(args, out: Path) -> int:
    from sim.scene import make_scene, simulate_scene, write_scene

    scene = make_scene(args.scene, seed=args.seed, perturbation=args.perturbation)
    options = {"noise": args.noise, "feedback": args.feedback, "preset": args.preset,
               "d": args.d}
    if args.delay is not None:
        options["delay_s"] = args.delay
    result = simulate_scene(scene, duration=args.duration, **options)
    write_scene(result, out, options={"duration": args.duration, "seed": args.seed,
                                      "perturbation": args.perturbation, **options})
    _say(args, f"wrote {out}/scene.json, marker.json, " + ", ".join(
        f"{name}/" for name in result.runs))
    for pair in result.approach:
        a, b = pair["robots"]
        _say(args, f"{a}-{b}: lights at least {100 * pair['light_distance_m']:.1f} cm apart "
                   f"(t = {pair['light_distance_t_s']:.1f} s), bodies at least "
                   f"{100 * pair['body_gap_m']:.1f} cm apart; {len(pair['passes'])} passes "
                   f"with lights within {100 * pair['near_m']:.0f} cm")
    return 0


METRIC_ROWS = [
    ("settling, cycle 1 (s)", "settle_log_s_1", 1.0),
    ("settling after the centre shift (s)", "settle_log_s_3", 1.0),
    ("RMS error cycle 2 after 5 s (mm)", "rms_cycle2_log_m", 1e3),
    ("RMS true error cycle 2 after 5 s (mm)", "rms_cycle2_true_m", 1e3),
    ("TV v_r, settled cycle 1 (mm/s per s)", "tv_v_1", 1e3),
    ("TV v_r, settled cycle 3 (mm/s per s)", "tv_v_3", 1e3),
    ("TV omega_r, settled cycle 1 (rad/s per s)", "tv_w_1", 1.0),
    ("v_r power above 5 Hz, cycle 1 (%)", "hf_v_1", 100.0),
    ("omega_r power above 5 Hz, cycle 1 (%)", "hf_w_1", 100.0),
    ("odometry drift at the end (mm)", "odometry_drift_end_m", 1e3),
]


def _table(metrics: dict[str, dict]) -> str:
    names = list(metrics)
    lines = ["| metric | " + " | ".join(n.upper() for n in names) + " |",
             "| --- | " + " | ".join("---:" for _ in names) + " |"]
    for label, key, scale in METRIC_ROWS:
        cells = []
        for n in names:
            v = metrics[n].get(key)
            cells.append("never" if v is None or v != v else f"{v * scale:.3g}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _compare(args, out: Path, names: list[str]) -> int:
    import pandas as pd

    import sim
    from sim.figures import comparison_figure
    from sim.io import write_csv_atomic
    from sim.metrics import run_metrics
    from vass_base.atomic import write_text_atomic
    from vass_base.progress import progress_bar

    results = {}
    bar = progress_bar(len(names), "simulate", "controller", enabled=not args.quiet)
    for name in names:
        bar.update(1)
        results[name] = sim.simulate(name, perturbation=args.perturbation,
                                     led_offset=tuple(args.led_offset),
                                     led_height=args.led_height, **_options(args))
        sim.write_run(results[name], out / name)
    metrics = {n: run_metrics(r) for n, r in results.items()}
    write_csv_atomic(pd.DataFrame(list(metrics.values())), out / "metrics.csv")
    write_text_atomic(_table(metrics), out / "metrics.md")
    figures = []
    for a, b in (("st", "pid"), ("host", "st")):
        if a in results and b in results:
            path = out / f"{a}_vs_{b}.png"
            comparison_figure({a: results[a], b: results[b]}, path)
            figures.append(path.name)
    comparison_figure(results, out / "comparison.png")
    figures.append("comparison.png")
    _say(args, f"wrote {out}: run folders {', '.join(names)}; {', '.join(figures)}; "
               "metrics.csv, metrics.md")
    _say(args, _table(metrics))
    return 0


DEFAULT_BATCH_SIZE = 1000


def _monte_carlo_on_dask(args, gains: dict):
    """The Monte Carlo's chunks stepped on Dask workers (the same runs as in one process with
    the same seed and batch size)."""
    import math

    import sim
    from vass.campaign.engine import dask_client, gather_with_bar
    from vass_base.errors import InputError

    if args.batch_size is not None and args.batch_size < 1:
        raise InputError(f"--batch-size must be a positive integer (got {args.batch_size})")
    if args.monte_carlo < 1:
        raise InputError(f"--monte-carlo needs a positive number of runs (got {args.monte_carlo})")
    with dask_client(args.scheduler, args.workers) as client:
        threads = max(1, sum(client.nthreads().values()))
        batch_size = args.batch_size if args.batch_size is not None else \
            min(DEFAULT_BATCH_SIZE, math.ceil(args.monte_carlo / threads))

        def map_chunks(function, chunks):
            return gather_with_bar(client, function, chunks,
                                   [f"vass-mc-chunk-{i}" for i in range(len(chunks))],
                                   desc="Monte Carlo", unit="chunk", progress=not args.quiet)

        mc = sim.run_monte_carlo(args.controller, args.monte_carlo, gains=gains,
                                 batch_size=batch_size, map_chunks=map_chunks,
                                 **_options(args))
    _say(args, f"stepped {mc.meta['monte_carlo']['chunks']} chunks of up to {batch_size} robots "
               f"on {threads} Dask worker threads (vass simulate --monte-carlo "
               f"{args.monte_carlo} --batch-size {batch_size} gives the same runs in one "
               "process)")
    return mc


def _monte_carlo(args, out: Path, gains: dict) -> int:
    import sim
    from sim.figures import monte_carlo_figure
    from sim.io import write_csv_atomic
    from sim.montecarlo import monte_carlo_summary
    from vass_base.atomic import write_json_atomic

    distributed = args.scheduler is not None or args.workers is not None
    if not distributed:
        batch_size = DEFAULT_BATCH_SIZE if args.batch_size is None else args.batch_size
        mc = sim.run_monte_carlo(args.controller, args.monte_carlo, gains=gains,
                                 batch_size=batch_size, progress=not args.quiet,
                                 **_options(args))
    else:
        mc = _monte_carlo_on_dask(args, gains)
    write_csv_atomic(mc.table, out / "runs.csv")
    summary = monte_carlo_summary(mc, args.controller, gains=gains, **_options(args))
    write_json_atomic(summary, out / "summary.json")
    monte_carlo_figure(mc.table, out / "monte_carlo.png", args.controller)
    dist = summary["distribution"]
    _say(args, f"wrote {out}/runs.csv, summary.json, monte_carlo.png")
    _say(args, "metric                                median      p95   worst-corner run")
    for label, key, scale in METRIC_ROWS[:6] + METRIC_ROWS[9:]:
        if key in dist:
            _say(args, f"{label:38s}{dist[key]['median'] * scale:8.3g} "
                       f"{dist[key]['p95'] * scale:8.3g} "
                       f"{summary['worst_corner_run'].get(key, float('nan')) * scale:10.3g}")
    return 0
