"""``vass align TRACK LOG -o DIR``: time offset, transform, lever arm, metrics and figures."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from vass_base.errors import InputError

DESCRIPTION = """\
Align a camera track (track.csv from 'vass track') with the robot's own log and measure the log
against it.  The time offset between the two clocks is found from the motion alone (the speed
profiles are correlated over every possible overlap, then a joint robust fit refines it); the
log's frame is related to the camera's floor frame by a rigid transform (SE(2), or Sim(2) with
--scale) estimated jointly with the LED's lever arm on the robot.  Wheel odometry's own errors
(distance and yaw-rate scale, lateral slip, heading random walk) are modelled when they explain
the data better than a rigid log does, so the drift reported is measured from the frame the
odometry started in.

Writes into DIR: alignment.json (offset, drift, transform, lever arm, ATE, RPE, odometry drift,
tracking error camera vs logged per cycle, chattering, uncertainties), aligned.csv (both paths on
the camera's times), camera.tum and log_aligned.tum (evo_ape on them, with no alignment options,
gives ate_rmse_m), the camera ground truth as a ROS bag, and the figures xy.png, errors.png,
offset_search.png and histograms.png.  The folder is replaced whole when the new report is
complete; a failed run leaves the previous one (or none).

alignment.json says whether the result can be trusted ("reliable", with "reliability_notes"):
a weak speed correlation, a fit whose residuals are far above the camera's noise (the log of
another run of the same path), a time offset uncertain by more than a frame, lengths that
disagree, a heading that does not follow the motion.  Each note is also printed as a warning."""

EPILOG = """\
LOG may be the contract's log.csv (or any CSV: map its names with --columns), a MATLAB .mat
(v7 or older), a ROS 1 .bag, or a ROS 2 bag (folder, .db3 or .mcap) with nav_msgs/Odometry or
geometry_msgs/PoseStamped on --topic.  Log times may be on any clock (epoch seconds from a bag,
zero at power-on from a CSV).

examples:
  vass align run/track.csv run/log.csv -o run/report
  vass align track.csv robot.bag --topic /odom -o report
  vass align track.csv log.csv --columns t=stamp,x=px,y=py,theta=yaw --units mm -o report
  vass align track.csv log.csv --time-offset 2.345 --odometry-model rigid -o report
  vass align track.csv alpha.csv --robot alpha -o report/alpha"""


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``align`` subcommand (cheap imports only)."""
    parser = subparsers.add_parser(
        "align", help="align a camera track with a robot log; metrics and figures",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("track", help="track.csv from 'vass track' (video clock)")
    parser.add_argument("log", nargs="+", metavar="LOG",
                        help="robot log: .csv, .mat, .bag, .db3, .mcap or a ROS 2 bag folder; "
                             "for a track of several robots, NAME=LOG for each (each robot is "
                             "matched to the log that fits it: DIR/NAME/ and "
                             "DIR/assignment.json)")
    parser.add_argument("-o", "--output", required=True, metavar="DIR",
                        help="report folder (created if needed)")
    parser.add_argument("--robot", metavar="NAME",
                        help="for a track of several robots (from a marker file): the robot "
                             "whose rows to align with LOG")
    read = parser.add_argument_group("reading the log")
    read.add_argument("--topic", help="bag topic (default: the bag's only pose topic)")
    read.add_argument("--columns", metavar="MAP",
                      help="CSV/MAT column names, e.g. t=stamp,x=pos_x,y=pos_y,theta=yaw")
    read.add_argument("--units", choices=("m", "cm", "mm"), default="m",
                      help="length unit of the log's positions (default: m)")
    read.add_argument("--angle-units", choices=("auto", "rad", "deg"), default="auto",
                      help="unit of the log's heading theta (default: auto: radians, unless "
                           "the heading follows the direction of motion only when read as "
                           "degrees; then it is converted, with a warning)")
    read.add_argument("--meta", metavar="JSON",
                      help="meta.json with the run's phases (default: the one beside the log, "
                           "when it is a run's)")
    read.add_argument("--no-meta", action="store_true",
                      help="read no meta.json, not even the one beside the log")
    fit = parser.add_argument_group("alignment")
    fit.add_argument("--time-offset", type=float, metavar="S",
                     help="fix the offset (video time = log time + S) instead of searching")
    fit.add_argument("--clock-drift", action="store_true",
                     help="also estimate the clock drift (ppm); useful for runs of minutes")
    fit.add_argument("--scale", action="store_true",
                     help="Sim(2): also estimate a scale of the log's lengths")
    lever = fit.add_mutually_exclusive_group()
    lever.add_argument("--lever-arm", type=float, nargs=2, metavar=("X", "Y"),
                       help="fix the LED's offset from the log's point, robot frame (m)")
    lever.add_argument("--no-lever-arm", action="store_true",
                       help="assume the LED is at the log's point")
    fit.add_argument("--odometry-model", choices=("auto", "skid", "rigid"), default="auto",
                     help="how the log may drift: skid-steer wheel odometry, rigid, or the "
                          "better of the two by BIC (default: auto)")
    fit.add_argument("--odometry-point-offset", type=float, metavar="M",
                     help="distance from the odometry's no-slip point forward to the log's point "
                          "(m; default: meta.json's d, else 0)")
    fit.add_argument("--no-robust", action="store_true",
                     help="plain least squares instead of the Huber fit")
    fit.add_argument("--min-overlap", type=float, metavar="S",
                     help="shortest overlap the offset search considers (default: half the "
                          "shorter recording)")
    out = parser.add_argument_group("outputs")
    out.add_argument("--bag", choices=("ros2", "ros1", "none"), default="ros2",
                     help="format of the camera ground-truth bag (default: ros2)")
    out.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    return parser


def run(args: argparse.Namespace) -> int:
    """Align and write the report; print a summary unless ``--quiet``."""
    from vass.alignment.align_log import align_files
    from vass.alignment.options import AlignOptions

    reading: dict[str, Any] = {
        "topic": args.topic, "columns": args.columns, "units": args.units,
        "meta": False if args.no_meta else args.meta, "angle_units": args.angle_units}
    lever_arm = tuple(args.lever_arm) if args.lever_arm is not None else None
    options = AlignOptions(
        time_offset_s=args.time_offset, fit_drift=args.clock_drift, fit_scale=args.scale,
        robust=not args.no_robust, odometry_model=args.odometry_model,
        odometry_point_offset_m=args.odometry_point_offset, min_overlap_s=args.min_overlap,
        lever_arm=(0.0, 0.0) if args.no_lever_arm else lever_arm)
    if len(args.log) > 1 or "=" in args.log[0] and not Path(args.log[0]).exists():
        if args.robot is not None:
            raise InputError("--robot NAME aligns one robot with one LOG; with NAME=LOG pairs "
                             "every robot is matched to a log (leave out --robot)")
        return _align_several(args, reading, options)
    robots = _robots_in(args.track)
    if len(robots) > 1 and args.robot is None:
        raise InputError(f"track {args.track!r} holds several robots ({', '.join(robots)}); "
                         "choose one with --robot NAME, or give each robot's log as NAME=LOG "
                         "to match them all")
    result = align_files(args.track, args.log[0], args.output, robot=args.robot,
                         options=options, figures=not args.no_figures,
                         bag_format=None if args.bag == "none" else args.bag,
                         progress=not args.quiet, **reading)
    # its warnings reached stderr as they were raised (vass.cli.main prints every VassWarning)
    for note in result.reliability_notes:
        print(f"vass: warning: unreliable: {note}", file=sys.stderr)
    if not args.quiet:
        print(summary(result.report, args.output))
    return 0


def _robots_in(track: str) -> list[str]:
    """The robots a track file names (its ``robot`` column), empty when it has none or cannot
    be read here (reading it for the alignment then says what is wrong)."""
    import pandas as pd

    from vass.formats.track_csv import robots_in_track

    try:
        names = pd.read_csv(track, skipinitialspace=True,
                            usecols=lambda column: str(column).strip() == "robot")
    except (OSError, ValueError, pd.errors.ParserError, UnicodeDecodeError):
        return []
    names.columns = [str(c).strip() for c in names.columns]
    return robots_in_track(names)


#: Names a report folder holds besides one folder per log: a log may not take them.
RESERVED_NAMES = ("assignment.json",)


def _named_logs(items: list[str]) -> dict[str, str]:
    """``NAME=LOG`` pairs, each name once and keeping the name rule (it becomes the folder
    ``DIR/NAME/``), each log once."""
    from vass_base.paths import check_name, same_file

    logs: dict[str, str] = {}
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not name.strip() or not path.strip():
            raise InputError(f"{item!r} is not NAME=LOG; with several logs give each as "
                             "NAME=LOG, e.g. alpha=alpha.csv beta=beta.bag")
        check_name(name, "the log name")
        if name in RESERVED_NAMES:
            raise InputError(f"the log name {name!r} is the name of the report's own "
                             f"{name}; give the log another name")
        if name in logs:
            raise InputError(f"the name {name!r} is given to two logs")
        for other, other_path in logs.items():
            if same_file(other_path, path.strip()):
                raise InputError(f"{other} and {name} are the same log {path.strip()!r} given "
                                 "twice; give each robot its own log")
            if _same_bytes(other_path, path.strip()):
                raise InputError(f"{other} and {name} are the same log given twice: "
                                 f"{other_path!r} and {path.strip()!r} hold the same bytes; "
                                 "give each robot its own log")
        logs[name] = path.strip()
    return logs


def _same_bytes(a: str, b: str) -> bool:
    """Whether two logs are two files of the same bytes (a copy of one log)."""
    import filecmp

    pa, pb = Path(a), Path(b)
    try:
        return pa.is_file() and pb.is_file() and filecmp.cmp(pa, pb, shallow=False)
    except OSError:
        return False


def _report_folders(out: Path, logs: dict[str, str], args: argparse.Namespace) -> None:
    """Refuse, before any work, a report folder ``DIR/NAME`` that would land outside ``DIR``
    (a symbolic link there) or write over the track or a log."""
    from vass.alignment.align_log import REPORT_ENTRIES
    from vass_base.paths import check_inside, check_outputs, same_file

    inputs: dict[str, str | None] = {"the track": args.track, "the meta file": args.meta}
    inputs.update({f"the log {name}": path for name, path in logs.items()})
    outputs: dict[str, Path] = {"the assignment": out / "assignment.json"}
    for name in logs:
        folder = out / name
        check_inside(folder, out, f"the report folder of {name}")
        outputs.update({f"{name}'s {entry}": folder / entry for entry in REPORT_ENTRIES})
        for role, path in inputs.items():
            if path is not None and same_file(path, folder):
                raise InputError(f"the report folder {str(folder)!r} is {role}; choose "
                                 "another output folder")
    check_outputs(inputs, outputs)


def _align_several(args: argparse.Namespace, reading: dict[str, Any], options) -> int:
    """Several robots: match each to its log, then write one report folder per log."""
    import pandas as pd

    from vass.alignment.identity import assign_logs
    from vass_base.atomic import check_writable_location, ensure_writable_dir, write_json_atomic

    logs = _named_logs(args.log)
    out = Path(args.output)
    check_writable_location(out / "assignment.json")
    _report_folders(out, logs, args)
    assignment = assign_logs(pd.read_csv(args.track), logs,
                             look_alike=_look_alike(args.track), options=options, **reading)
    out = ensure_writable_dir(args.output)
    from vass.alignment.upstream import with_track_reliability

    for name, result in assignment.results.items():  # each assigned pair's own alignment
        result = with_track_reliability(result, args.track)
        result.write(out / name, figures=not args.no_figures,
                     bag_format=None if args.bag == "none" else args.bag)
    write_json_atomic(assignment.to_json(), out / "assignment.json")
    if not args.quiet:
        margin = "only one log fits" if assignment.margin == float("inf") else \
            f"margin {assignment.margin:.1f}x"
        for robot, name in assignment.pairs.items():
            print(f"{robot} -> {name} ({name}/alignment.json)")
        print(f"assignment     {margin} (runner-up's residual over the assigned one's; "
              f"{args.output}/assignment.json)")
    return 0


def _look_alike(track: str) -> bool | None:
    """Whether the track's robots carry look-alike markers (its track.json says so; None when
    it does not): then the names in the track are the tracker's, not the robots' own."""
    import json

    from vass.formats.track_csv import sidecar_path

    try:
        described = json.loads(sidecar_path(track).read_text(encoding="utf-8"))
        value = described.get("marker", {}).get("identical_markers")
    except (OSError, ValueError, AttributeError, RecursionError):
        return None
    return value if isinstance(value, bool) else None


def _mm(value: Any, digits: int = 2) -> str:
    """A length in mm, or n/a where the report has none (NaN or null: not computable)."""
    if value is None or not math.isfinite(value):
        return "n/a"
    return f"{1000.0 * value:.{digits}f}"


def _mrad(value: Any) -> str:
    """An angle in mrad, or n/a where the report has none."""
    if value is None or not math.isfinite(value):
        return "n/a"
    return f"{1000.0 * value:.2f}"


def summary(report: dict[str, Any], out_dir: str) -> str:
    """A few lines a researcher reads first."""
    mm = 1000.0
    unc = report.get("uncertainty", {})
    verdict = ("reliable" if report.get("reliable", True) else
               "NOT RELIABLE: " + "; ".join(report.get("reliability_notes", [])))
    lines = [
        f"verdict        {verdict}",
        f"time offset    {report['time_offset_s']:.4f} s +- "
        f"{1000 * unc.get('time_offset_s', 0.0):.2f} ms"
        + (" (fixed)" if report.get("time_offset_fixed") else "")
        + (f", clock drift {report['clock_drift_ppm']:.1f} ppm"
           if report.get("clock_drift_fitted") else ""),
        f"transform      {report['transform']}: rotation {report['rotation_rad']:.5f} rad, "
        f"translation ({report['translation_m'][0]:.4f}, {report['translation_m'][1]:.4f}) m"
        + (f", scale {report['scale']:.5f}" if report['transform'] == "Sim(2)" else ""),
        f"lever arm      ({report['lever_arm_m'][0] * mm:.1f}, "
        f"{report['lever_arm_m'][1] * mm:.1f}) mm"
        + ("" if report.get("lever_arm_fitted") else " (fixed)"),
        f"odometry model {report['odometry_model']['name']}",
        f"ATE            RMSE {_mm(report['ate_rmse_m'])} mm, median "
        f"{_mm(report['ate_median_m'])} mm, max {_mm(report['ate_max_m'])} mm",
        f"RPE            {_mm(report['rpe_rmse_m'])} mm RMS over "
        f"{report['rpe_window']['size_m']} m of travel"
        + (" (the run is shorter than that)" if _mm(report['rpe_rmse_m']) == "n/a" else ""),
        f"odometry drift {_mm(report['odometry_drift_end_m'], 1)} mm at the end",
    ]
    if "odometry_heading_error" in report:
        he, rpe = report["odometry_heading_error"], report["rpe_rotation"]["distance_m"]
        window = next((w for w in rpe if w["window"] == report["rpe_window"]["size_m"]), None)
        lines.append(f"heading        odometry error {_mrad(he['end_rad'])} +- "
                     f"{_mrad(he['end_sigma_rad'])} mrad at the end (RMS "
                     f"{_mrad(he['rmse_rad'])}); marker offset "
                     f"{_mrad(report['heading_offset_rad'])} mrad"
                     + (f"; RPE {_mrad(window['rmse_rad'])} mrad RMS over "
                        f"{window['window']:g} m" if window else ""))
    cycles = [c for c in report.get("cycles", []) if c.get("tracking_error")]
    if cycles:
        lines.append("tracking error |p_r - p| RMS (mm):  true (camera)   logged")
        for c in cycles:
            te = c["tracking_error"]
            lines.append(f"  {c['name'][:30]:30s} {_mm(te['camera']['rmse_m'], 1):>10s} "
                         f"{_mm(te['logged']['rmse_m'], 1):>9s}")
    lines.append(f"report         {out_dir}/alignment.json (and aligned.csv, TUM files, "
                 "figures)")
    return "\n".join(lines)
