"""``vass track VIDEO --calib calib.json -o track.csv``: the LED's path in a dark-room video."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from calib.marker import LED_HEIGHT_M

DESCRIPTION = """\
Track the LED through a dark-room video: one row per frame with the LED's centre in pixels
(u, v), its capture time t (frame timestamp + the rolling-shutter delay of its row + half that
frame's exposure; read-out and exposures from the GoPro telemetry where the file has them, see
'recording and timing'), its position x, y (m) on the plane of the marker's height, a flag
(ok, missing, ambiguous, interpolated) and sigma_x, sigma_y (m).  TRACK.json beside the track
records the summary and where the timing came from.  Any chapter of a GoPro recording tracks
the whole recording.

The threshold is set from each frame's dark level and lit tape; the LED is the light that moves
(a static reflection or lamp never becomes the track); a motion model gates the candidates and
limits the search to a small window around the prediction, so tracking runs at the decoder's
speed.  Beside the track, TRACK.json says how it was made (and where each frame's read-out and
exposure came from) and whether it is complete.

Exit status: 0 done; 2 with one line 'vass: error: ...' when nothing useful came out (not a
video, not a dark-room recording, a calibration of another size, no LED anywhere) and nothing
is written; 3 when the video is damaged or truncated: the frames that decode are tracked, and
TRACK.json counts the frames lost; 130 (Ctrl-C), 143 (SIGTERM) or 129 (SIGHUP) when
interrupted: the rows tracked so far go to TRACK.partial.csv, and an earlier complete TRACK.csv
is left as it was."""

EPILOG = """\
examples:
  vass track run/video.mp4 --calib calib.json -o track.csv
  vass track video.mp4 --calib calib.json -o track.csv --action-shot trail.png \\
      --strobe strobe.png --log run/log.csv --alignment report/alignment.json

With --log, the reference path (x_r, y_r of log.csv) is drawn on the action shots and the track
is coloured by the log's phases.  The log's frame and clock are placed by --alignment (the
alignment.json of vass align); without it the log's frame is taken as the calibration's floor
frame and the clocks as equal (or --clock-offset apart), which holds for the simulator's runs
drawn with the renderer's camera.json, not for real odometry."""


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "track", help="track the LED in a video: track.csv (and action shots)",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("video", metavar="VIDEO", help="the dark-room video (MP4, MOV, ...)")
    parser.add_argument("--calib", required=True, metavar="CALIB.json",
                        help="calibration of the camera (vass calibrate), or the renderer's "
                             "camera.json; its image size must be the video's")
    parser.add_argument("-o", "--output", required=True, metavar="TRACK.csv",
                        help="the track, one row per frame (written atomically)")
    parser.add_argument("--marker-height", type=float, default=None, metavar="H",
                        help="height of the LED above the floor in metres (default: "
                             f"{LED_HEIGHT_M:.2f}; with --marker, each light's z)")
    parser.add_argument("--marker", metavar="MARKER.json", default=None,
                        help="the robots and their lights (colour or size, position in the "
                             "robot's frame, m): every robot's position and heading, one row "
                             "per frame per robot (columns robot, theta, sigma_theta, "
                             "heading_flag added); the per-light detections go to lights.csv "
                             "beside the track (NAME.lights.csv for another name)")
    parser.add_argument("--tags", metavar="TAGS.json", default=None,
                        help="AprilTag 36h11 robots (and floor tags) in a lit room: every "
                             "robot's pose from its tags' corners, one row per frame per robot "
                             "(the columns of --marker); every tag seen goes to tags.csv beside "
                             "the track (NAME.tags.csv for another name); no dark-room check "
                             "(docs/tags.md)")
    detect = parser.add_argument_group("detection")
    detect.add_argument("--threshold", type=float, default=None, metavar="DN",
                        help="fixed luma threshold; default: from each frame, the larger of "
                             "its median + max(6 noise, 12) and its 95th percentile (the lit "
                             "tape) + 6 noise")
    detect.add_argument("--centroid", choices=("bandpass", "weighted", "gaussian"),
                        default="bandpass",
                        help="sub-pixel centre: Crocker-Grier band-pass centroid in a 15 px "
                             "disc on the luma codes (default; the most precise on 2.7K "
                             "footage), the light-weighted centroid of the spot's core in "
                             "linear light (used where another light is near), or an "
                             "elliptical Gaussian fit")
    detect.add_argument("--transfer", choices=("srgb", "linear"), default="srgb",
                        help="how luma codes map back to light for the centre (default: the "
                             "sRGB curve, the renderer's and close to a camera's)")
    detect.add_argument("--max-speed", type=float, default=2.5, metavar="M/S",
                        help="fastest the LED can move, for re-acquisition (default: 2.5)")
    detect.add_argument("--interpolate-gaps", type=int, default=0, metavar="N",
                        help="fill gaps of at most N frames, flagged interpolated (default: 0, "
                             "gaps stay missing)")
    detect.add_argument("--stream", type=int, default=None, metavar="N",
                        help="video stream index (default: the video stream)")
    detect.add_argument("--max-frames", type=int, default=None, metavar="N",
                        help="track only the first N frames")
    detect.add_argument("--workers", type=int, default=1, metavar="N",
                        help="track the recording in N chunks on N local Dask worker processes "
                             "(at least a minute each), stitched into the one-pass track; at "
                             "most one per core and per chunk, with a warning; one pass with a "
                             "threaded decoder, with a warning, where this machine's measured "
                             "scaling says chunks cannot finish sooner (default: 1, one pass; "
                             "not with action shots)")
    timing = parser.add_argument_group("recording and timing")
    timing.add_argument("--single-file", action="store_true",
                        help="track only VIDEO, not every chapter of its GoPro recording")
    timing.add_argument("--allow-stabilised", action="store_true",
                        help="track a video filmed with electronic stabilisation on (refused "
                             "otherwise: said by its GoPro telemetry, or by static lights that "
                             "jitter from frame to frame): TRACK.json says reliable: false "
                             "with the reason, as it does for a calibration marked unreliable")
    timing.add_argument("--exposure-file", default=None, metavar="CSV",
                        help="per-frame exposure table (columns frame, exposure_s); default: "
                             "the GoPro telemetry's SHUT, else the renderer's exposure.csv "
                             "beside the video, else calib.json's exposure")
    timing.add_argument("--camera", default=None, metavar="ENTRY",
                        help="lens database entry whose measured read-out to use when the "
                             "telemetry has no SROT (default: the calibration's profile); an "
                             "entry of the calibration's size with a measured read-out")
    shots = parser.add_argument_group("action shots and exports")
    shots.add_argument("--action-shot", metavar="SHOT.png", default=None,
                       help="light trail (maximum over frames) with the track, grid and "
                            "scale bar")
    shots.add_argument("--strobe", metavar="STROBE.png", default=None,
                       help="stroboscopic composite: the LED every --strobe-every frames")
    shots.add_argument("--strobe-every", type=int, default=None, metavar="N",
                       help="frames between stroboscopic samples (default: one second of "
                            "the video's frame rate, 30 at 29.97 fps, 240 at 239.76)")
    shots.add_argument("--background", metavar="IMAGE", default=None,
                       help="lit grid image under the action shots (default: grid.png beside "
                            "the video if there is one, else the dark frame)")
    shots.add_argument("--no-background", action="store_true",
                       help="no lit image under the action shots, not even grid.png beside "
                            "the video")
    shots.add_argument("--log", metavar="LOG.csv", default=None,
                       help="a run's log.csv: draw its reference path, colour the track by "
                            "phase")
    shots.add_argument("--meta", metavar="META.json", default=None,
                       help="the run's meta.json, for the LED's lever arm (default: beside "
                            "the log)")
    shots.add_argument("--alignment", metavar="ALIGNMENT.json", default=None,
                       help="vass align's alignment.json: places the log's frame and clock")
    shots.add_argument("--clock-offset", type=float, default=None, metavar="S",
                       help="video time minus log time (s), when there is no alignment")
    shots.add_argument("--tum", metavar="TRACK.tum", default=None,
                       help="also write the ok rows as a TUM trajectory (t x y z q), for evo")
    return parser


def _check_args(args: argparse.Namespace) -> None:
    from vass_base.errors import InputError

    if args.strobe_every is not None and args.strobe_every < 1:
        raise InputError("--strobe-every must be at least 1 frame")
    if args.marker is not None and args.marker_height is not None:
        raise InputError("--marker-height does not apply with --marker: each light's height is "
                         "its z in the marker file")
    if args.marker is not None and args.log is not None:
        raise InputError("--log draws one robot's reference path; with --marker the action "
                         "shots draw every robot's track and heading, without a reference")
    if args.marker is not None and args.interpolate_gaps:
        raise InputError("--interpolate-gaps is for a single LED; with --marker a hidden "
                         "light's robot keeps its position from the other light")
    if args.marker_height is None:
        args.marker_height = LED_HEIGHT_M
    if args.workers < 1:
        raise InputError(f"--workers must be at least 1 (got {args.workers})")
    if args.workers > 1 and (args.action_shot or args.strobe):
        raise InputError("--action-shot and --strobe need every frame in one process: leave "
                         "out --workers (or make the shots in a second, one-pass run)")
    if args.workers > 1 and args.marker is not None:
        raise InputError("--workers splits a single LED's recording; track a marker file in "
                         "one pass (leave out --workers)")
    # the tracking options (gaps, frames, speed, height, threshold) are checked once, by the
    # library, before the first frame
    for option in ("output", "action_shot", "strobe", "tum"):
        value = getattr(args, option)
        if value is not None and Path(value).is_dir():
            raise InputError(f"--{option.replace('_', '-')} {value!r} is a folder; give a "
                             "file name")
    from vass.formats.track_csv import sidecar_path

    side = sidecar_path(args.output).resolve()
    for given in (args.video, args.calib, args.exposure_file):
        if given is not None and Path(given).resolve() == side:
            raise InputError(f"the track's sidecar {side.name} would overwrite the input "
                             f"{given}; name the output differently")
    if args.log is None and (args.alignment or args.meta):
        raise InputError("--alignment and --meta place a log's reference path; give --log too")
    for option in ("video", "calib", "background", "log", "meta", "alignment", "marker"):
        value = getattr(args, option)
        if value is not None and Path(value).is_dir():
            raise InputError(f"{_role(option)} {value!r} is a folder; give the file")


def _role(option: str) -> str:
    return {"video": "the video", "calib": "--calib", "marker": "--marker"}.get(option,
                                                          f"--{option.replace('_', '-')}")


def _check_paths(args: argparse.Namespace, background: str | None, markers=None) -> None:
    """No output over an input, no two outputs on one path (refused before any work);
    ``markers``: the marker file read, whose robots name the TUM files."""
    from vass.formats.track_csv import sidecar_path
    from vass_base.atomic import check_writable_location, partial_path
    from vass_base.paths import check_inside, check_outputs

    inputs = {_role(o): getattr(args, o) for o in ("video", "calib", "log", "meta",
                                                    "alignment", "marker")}
    inputs["the background image"] = background
    outputs = {"-o": args.output, "the track's description": sidecar_path(args.output),
               "the partial track of an interrupted run": partial_path(args.output),
               "--action-shot": args.action_shot, "--strobe": args.strobe}
    if args.tum:
        for robot, path in _tum_paths(args, markers).items():
            role = "--tum" if robot is None or len(markers.robots) == 1 else f"--tum for {robot}"
            if role != "--tum":  # named by the robot: proven to stay beside --tum
                check_inside(path, Path(args.tum).parent, role)
            outputs[role] = path
    if args.marker is not None:
        from vass.formats.track_csv import lights_path

        for role, path in (("the lights' detections", lights_path(args.output)),
                           ("the partial lights' detections",
                            partial_path(lights_path(args.output)))):
            check_inside(path, Path(args.output).parent, role)
            outputs[role] = path
    check_outputs(inputs, outputs)
    for value in outputs.values():
        if value is not None:
            check_writable_location(value)


def _background_path(args: argparse.Namespace) -> str | None:
    """--background, or grid.png beside the video (said, as a note) when action shots are
    drawn and --no-background is not given; None otherwise."""
    import warnings

    from vass_base.errors import SidecarFileWarning

    if not (args.action_shot or args.strobe):
        return None
    if args.background is not None:
        return args.background
    from vass.video.sidecars import find_sidecar

    beside = None if args.no_background else find_sidecar(args.video, "grid.png")
    if beside is not None:
        warnings.warn(f"{str(beside)!r} beside the video is drawn under the action shots "
                      "(--background chooses another, --no-background none)",
                      SidecarFileWarning, stacklevel=2)
        return str(beside)
    return None


def _read_background(path: str | None, size: tuple[int, int]):
    from vass.actionshot.background import read_background

    return None if path is None else read_background(path, size)


def _check_camera_entry(name: str | None, size: tuple[int, int]) -> None:
    """--camera names a lens database entry of the calibration's size with a measured
    read-out (the only thing vass track takes from it); anything else is refused."""
    if name is None:
        return
    from calib.gyroflow import measured_readout
    from calib.lens_database import get_entry
    from vass_base.errors import InputError

    entry = get_entry(name)
    width, height = size
    if entry is None:
        raise InputError(f"--camera {name!r} is not an entry of the lens database; "
                         f"'vass cameras --size {width}x{height}' lists those of this video's "
                         "size (or leave --camera out: the calibration's read-out is used)")
    if entry.digital_lens:
        raise InputError(f"--camera {entry.name} is a {entry.digital_lens} profile (a warped "
                         "image, not a lens): give the entry of the lens mode the video was "
                         "shot in")
    if entry.size != (width, height):
        raise InputError(f"--camera {entry.name} is a {entry.width}x{entry.height} profile and "
                         f"the calibration is {width}x{height}: its read-out is another sensor "
                         f"mode's; give a {width}x{height} entry ('vass cameras --size "
                         f"{width}x{height}') or leave --camera out")
    if measured_readout(entry.readout_ms, entry.fps) is None:
        raise InputError(f"--camera {entry.name} has no measured read-out (its profile gives "
                         "a placeholder), the one thing vass track takes from it; leave "
                         "--camera out to use the calibration's")


def _reliability_notes(args: argparse.Namespace, calibration) -> list[str]:
    """Why the track cannot be trusted: the video filmed with stabilisation on (refused
    without --allow-stabilised) and the calibration's own notes (calib.json made from a
    stabilised video); each said once as a warning."""
    from vass.video.stabilisation import check_stabilisation, inherited_notes

    note = check_stabilisation(args.video, allow=args.allow_stabilised,
                               single_file=args.single_file)
    notes = ([note] if note else []) + inherited_notes(calibration.extra, "the calibration")
    for text in notes:
        print(f"vass: warning: unreliable: {text}", file=sys.stderr)
    return notes


def _mark_unreliable(result, notes: list[str]):
    """The track whose TRACK.json says ``reliable: false`` with ``notes`` (when any)."""
    from vass.video.stabilisation import mark_unreliable

    if notes:
        result.info = mark_unreliable(dict(result.info), notes)
    return result


def _remove_stale_lights(args: argparse.Namespace) -> None:
    """A single-LED track replaces a marker track's lights.csv too: the old one (and its
    partial) would pass for this track's.  A file given as an input is left alone."""
    from vass.formats.track_csv import lights_path
    from vass_base.atomic import partial_path

    names = ("video", "calib", "background", "log", "meta", "alignment", "marker",
             "exposure_file")
    inputs = {Path(p).resolve() for p in (getattr(args, n, None) for n in names) if p}
    stale = lights_path(args.output)
    for path in (stale, partial_path(stale)):
        if path.is_file() and path.resolve() not in inputs:
            path.unlink()


def run(args: argparse.Namespace) -> int:

    from calib.calibration import Calibration
    from vass.tracking.result import TrackResult
    from vass.tracking.track_video import TrackingInterrupted, track
    from vass_base.atomic import partial_path

    if args.tags is not None:
        from vass.tags.commands import track_command

        return track_command(args)
    _check_args(args)
    background_path = _background_path(args)
    markers = None
    if args.marker is not None:
        from vass.markers import read_marker_file

        markers = read_marker_file(args.marker)
    _check_paths(args, background_path, markers)
    calibration = Calibration.load(args.calib)
    _check_camera_entry(args.camera, calibration.image_size)
    unreliable = _reliability_notes(args, calibration)
    shots = None
    recorder = None
    if args.action_shot or args.strobe:
        from vass.actionshot import TrailRecorder

        if args.strobe and args.strobe_every is None:
            args.strobe_every = _one_second_of_frames(args.video)
        # every input of the action shots is read now, not after minutes of tracking
        shots = _ShotInputs(background=_read_background(background_path,
                                                        calibration.image_size),
                            **_reference(args))
        recorder = TrailRecorder(strobe_every=args.strobe_every if args.strobe
                                 and markers is None else 0)
    # the library's warnings reach stderr through vass.cli.main's one-line handler
    options = dict(threshold=args.threshold, method=args.centroid, transfer=args.transfer,
                   max_speed=args.max_speed, stream=args.stream, max_frames=args.max_frames,
                   single_file=args.single_file, exposure_file=args.exposure_file,
                   camera_profile=args.camera, refuse_stabilised=not args.allow_stabilised)
    if markers is not None:
        options["marker"] = markers
    else:
        options.update(marker_height=args.marker_height, interpolate_gaps=args.interpolate_gaps)
    try:
        if markers is None and args.workers > 1 and (plan := _worker_plan(args))[0] > 1:
            result = TrackResult(_track_on_workers(args, calibration, options, *plan))
        else:
            result = track(args.video, calibration, progress=not args.quiet, recorder=recorder,
                           **options)
    except TrackingInterrupted as exc:
        _mark_unreliable(exc.result, unreliable)  # the partial rows' summary, in place
        return _keep_partial(args, exc)
    result = _mark_unreliable(result, unreliable)
    table, summary = result.table, result.info
    if result.lights is None:
        _remove_stale_lights(args)
    result.write(args.output)
    partial = partial_path(args.output)
    if partial.exists():  # an earlier interrupted run's rows: this run's are complete
        partial.unlink()
        partial.with_suffix(".json").unlink(missing_ok=True)
    try:
        if args.tum:
            from vass.formats import write_tum

            for robot, path in _tum_paths(args, markers).items():
                ok = table[(table["flag"] == "ok")
                           & ((table["robot"] == robot) if robot else True)]
                yaw = ok["theta"].to_numpy() if "theta" in ok.columns else None
                write_tum(ok["t"].to_numpy(), ok[["x", "y"]].to_numpy(), path, yaw=yaw)
        if shots is not None and recorder.trail is not None:
            if markers is not None:
                _write_robot_shots(args, table, calibration, recorder, shots, markers)
            else:
                _write_action_shots(args, table, calibration, recorder, shots)
    except OSError as exc:  # a full disk after the track was written: say that it was
        from vass_base.errors import InputError

        raise InputError(f"{args.output!r} is complete, but the TUM file or an action shot "
                         f"could not be written ({exc.strerror or exc}); free space and run "
                         "again for them") from None
    if not args.quiet:
        print(_summary_line(table, args.output))
    lost = int(summary.get("frames_lost") or 0)
    if lost:
        from vass.cli.main import EXIT_DATA_LOST

        print(f"vass: warning: {lost} frames of the video could not be decoded; the track "
              f"holds the {len(table)} that could (exit status {EXIT_DATA_LOST})",
              file=sys.stderr)
        return EXIT_DATA_LOST
    return 0


def _tum_paths(args: argparse.Namespace, markers) -> dict[str | None, Path]:
    """``--tum``'s file per robot: the file itself for one robot (or no marker file),
    ``NAME.ROBOT.tum`` beside it for each of several robots."""
    if markers is None:
        return {None: Path(args.tum)}
    if len(markers.robots) == 1:
        return {markers.robots[0].name: Path(args.tum)}
    path = Path(args.tum)
    return {robot.name: path.with_name(f"{path.stem}.{robot.name}{path.suffix}")
            for robot in markers.robots}


def _worker_plan(args: argparse.Namespace) -> tuple[int, float]:
    """``--workers`` bounded by the cores and by the chunks of at least a minute the recording
    (up to ``--max-frames``) makes, with a warning when fewer than asked; and the chunk length
    (s).  One worker means one pass in this process."""
    from vass.campaign.engine import bounded_workers, machine_cores
    from vass.tracking.chunked import worker_chunks
    from vass.video.chapters import open_recording

    with open_recording(args.video, stream=args.stream, threads=False,
                        single_file=args.single_file) as source:
        info = source.info
    duration = float(info.duration or 0.0)
    if args.max_frames is not None and info.fps:
        duration = min(duration, args.max_frames / info.fps)
    seconds, count = worker_chunks(duration, min(args.workers, machine_cores()))
    what = (f"chunk{'s' * (count != 1)} of at least a minute in the {duration:.0f} s "
            "recording")
    workers = bounded_workers(args.workers, tasks=count, what=what)
    if workers > 1 and not chunks_can_win(workers, quiet=args.quiet, duration_s=duration,
                                          chunk_s=seconds, chunks=count):
        return 1, seconds
    return workers, seconds


def chunks_can_win(workers: int, *, quiet: bool = False, duration_s: float | None = None,
                   chunk_s: float | None = None, chunks: int | None = None) -> bool:
    """Whether ``workers`` single-threaded chunk workers beat one pass with a threaded decoder
    on this machine (its measured scaling, :mod:`vass.campaign.shape`: the chunks' warm-ups
    and the cluster's start counted, :func:`vass.campaign.shape.chunks_win`, when the
    recording's ``duration_s``, ``chunk_s`` and ``chunks`` are given; ``VASS_ENGINE_SHAPE``
    decides when set); a warning says so when they do not."""
    import os
    import warnings

    from vass.campaign.engine import machine_cores
    from vass.campaign.shape import SHAPE_ENV, choose, chunks_win, machine_scaling, parse_shape
    from vass.tracking.chunked import ChunkOptions
    from vass_base.errors import VassWarning

    if os.environ.get(SHAPE_ENV):
        chosen, why = parse_shape(os.environ[SHAPE_ENV])[0], SHAPE_ENV
    else:
        scaling = machine_scaling(machine_cores(), quiet=quiet)
        chosen = choose(scaling, machine_cores(), tasks=workers)[0]
        why = (f"on this machine two decoder threads track {scaling.thread_speedup:.2f}x as "
               f"fast as one, two workers {scaling.worker_speedup:.2f}x")
        if chosen > 1 and None not in (duration_s, chunk_s, chunks):
            warmup = ChunkOptions().warmup_seconds
            if not chunks_win(scaling, duration_s, chunk_s, chunks, workers, warmup):
                chosen = 1
                why += (f"; {chunks} chunks of {chunk_s:.0f} s, each with {warmup:.0f} s of "
                        "warm-up, and the cluster's start")
    if chosen > 1:
        return True
    warnings.warn(f"--workers {workers}: tracking in one pass with a threaded decoder instead "
                  f"of chunks on {workers} workers ({why}: chunks would not finish sooner)",
                  VassWarning, stacklevel=2)
    return False


def _track_on_workers(args: argparse.Namespace, calibration, options: dict, workers: int,
                      chunk_seconds: float):
    """The track from chunks of ``chunk_seconds`` on an embedded Dask cluster of ``workers``
    (one decoder thread each)."""
    from vass.campaign.engine import dask_client
    from vass.tracking.chunked import ChunkOptions, track_chunked

    chunks = ChunkOptions(chunk_seconds=chunk_seconds)
    with dask_client(None, workers) as client:
        return track_chunked(args.video, calibration, chunks=chunks, client=client,
                             progress=not args.quiet, threads=False, **options)


def _keep_partial(args: argparse.Namespace, exc) -> int:
    """Write an interrupted run's rows under the partial name; the complete name (an earlier
    whole track, say) is left as it was."""
    import signal

    table = exc.partial
    signum = getattr(exc.__cause__, "signum", int(signal.SIGINT))
    if len(table):
        target = exc.result.write(args.output, partial=True)
        print(f"vass: interrupted: the {len(table)} frames tracked so far are in "
              f"{str(target)!r} (marked partial; {args.output!r} was not written)",
              file=sys.stderr)
    else:
        print("vass: interrupted before the first frame; nothing was written", file=sys.stderr)
    return 128 + signum


def _summary_line(table, output: str) -> str:
    import numpy as np

    if "robot" in table.columns:
        return _marker_summary_line(table, output)
    flags = table.attrs.get("summary", {}).get("flags", {})
    ok = table["flag"] == "ok"
    sigmas = np.hypot(table.loc[ok, "sigma_x"], table.loc[ok, "sigma_y"]).to_numpy(dtype=float)
    sigmas = sigmas[np.isfinite(sigmas)]
    noise = (f"; median position sigma {float(np.median(sigmas)) * 1000:.2f} mm"
             if sigmas.size else "")
    return (f"vass track: {len(table)} frames -> {output}: "
            + ", ".join(f"{flags.get(k, 0)} {k}" for k in ("ok", "missing", "ambiguous",
                                                            "interpolated") if flags.get(k))
            + noise)


def _marker_summary_line(table, output: str) -> str:
    import numpy as np

    parts = []
    for robot, rows in table.groupby("robot", sort=False):
        ok = rows["flag"] == "ok"
        heading = rows["heading_flag"] == "ok"
        sigmas = rows.loc[heading, "sigma_theta"].to_numpy(dtype=float)
        sigmas = sigmas[np.isfinite(sigmas)]
        if sigmas.size:  # a one-light robot has no heading: say so, not "nan mrad"
            said = (f"heading measured in {int(heading.sum())} (median sigma "
                    f"{float(np.median(sigmas)) * 1e3:.2f} mrad)")
        else:
            said = "no heading measured"
        parts.append(f"{robot} {int(ok.sum())} ok, {said}")
    frames = table["frame"].nunique()
    return f"vass track: {frames} frames -> {output}: " + "; ".join(parts)


class _ShotInputs:
    """What the action shots draw besides the track, read before tracking starts."""

    def __init__(self, background, reference=None, name: str | None = None) -> None:
        self.background = background
        self.reference = reference
        self.name = name


def _reference(args: argparse.Namespace) -> dict:
    """The log's reference path and the run's name for the titles (empty without --log)."""
    from vass.actionshot import read_placement, reference_from_log

    if not args.log:
        return {}
    meta = args.meta
    if meta is None and (Path(args.log).parent / "meta.json").is_file():
        meta = str(Path(args.log).parent / "meta.json")
    placement = read_placement(args.alignment, meta, args.clock_offset)
    reference = reference_from_log(args.log, placement)
    controller = _controller(meta)
    name = f"{controller.upper()} run ({Path(args.video).name})" if controller else None
    return {"reference": reference, "name": name}


def _one_second_of_frames(video: str) -> int:
    """Frames in one second of the video (its nominal rate rounded), 30 if it does not say."""
    from vass.video import VideoSource

    with VideoSource(video, threads=False) as source:
        fps = source.info.fps
    return max(1, round(fps)) if fps else 30


def _controller(meta: str | None) -> str | None:
    """The controller's name in a run's meta.json, for the pictures' titles."""
    import json

    if meta is None:
        return None
    try:
        value = json.loads(Path(meta).read_text(encoding="utf-8")).get("controller")
    except (OSError, ValueError, AttributeError):
        return None
    return value if isinstance(value, str) else None


def _write_robot_shots(args: argparse.Namespace, table, calibration, recorder,
                       shots: _ShotInputs, markers) -> None:
    import numpy as np

    from vass.actionshot import draw_robot_strobe, draw_robot_trails

    height = float(np.mean([light.z for robot in markers.robots for light in robot.lights]))
    white = 255.0 if table.attrs.get("summary", {}).get("full_range") else 235.0
    name = Path(args.video).name
    if args.action_shot:
        draw_robot_trails(recorder.trail, calibration, height, args.action_shot, table,
                          shots.background, title=f"light trails: {name}", white=white)
    if args.strobe:
        draw_robot_strobe(recorder.trail, calibration, height, args.strobe, table,
                          args.strobe_every, shots.background,
                          title=f"poses every {args.strobe_every} frames: {name}", white=white)


def _write_action_shots(args: argparse.Namespace, table, calibration, recorder,
                        shots: _ShotInputs) -> None:
    from vass.actionshot import draw_light_trail, draw_strobe

    name = shots.name or Path(args.video).name
    summary = table.attrs.get("summary", {})
    white = 255.0 if summary.get("full_range") else 235.0
    if args.action_shot:
        draw_light_trail(recorder.trail, calibration, args.marker_height, args.action_shot,
                         table, shots.background, shots.reference,
                         title=f"light trail of {name}", white=white)
    if args.strobe:
        draw_strobe(recorder.samples, recorder.trail, calibration, args.marker_height,
                    args.strobe, table, shots.background, shots.reference,
                    title=f"{name}: the LED every {args.strobe_every} frames", white=white)
