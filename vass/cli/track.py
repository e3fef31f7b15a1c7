"""``vass track VIDEO --calib calib.json -o track.csv``: the LED's path in a dark-room video."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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
speed.  Exit status 2 with one line 'vass: error: ...' when nothing useful came out (not a
video, not a dark-room recording, a calibration of another size, no LED anywhere); a truncated
video is tracked up to
where it stops, with a warning."""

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
    parser.add_argument("--marker-height", type=float, default=0.30, metavar="H",
                        help="height of the LED above the floor in metres (default: 0.30)")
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
    timing = parser.add_argument_group("recording and timing")
    timing.add_argument("--single-file", action="store_true",
                        help="track only VIDEO, not every chapter of its GoPro recording")
    timing.add_argument("--exposure-file", default=None, metavar="CSV",
                        help="per-frame exposure table (columns frame, exposure_s); default: "
                             "the GoPro telemetry's SHUT, else the renderer's exposure.csv "
                             "beside the video, else calib.json's exposure")
    timing.add_argument("--camera", default=None, metavar="ENTRY",
                        help="lens database entry whose measured read-out to use when the "
                             "telemetry has no SROT (default: the calibration's profile)")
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
    if args.interpolate_gaps < 0:
        raise InputError("--interpolate-gaps must be >= 0")
    if args.max_frames is not None and args.max_frames < 1:
        raise InputError("--max-frames must be at least 1")
    if not args.max_speed > 0:
        raise InputError("--max-speed must be > 0 m/s")
    for option in ("output", "action_shot", "strobe", "tum"):
        value = getattr(args, option)
        if value is not None and Path(value).is_dir():
            raise InputError(f"--{option.replace('_', '-')} {value!r} is a folder; give a "
                             "file name")
    from vass.tracking.io import sidecar_path

    side = sidecar_path(args.output).resolve()
    for given in (args.video, args.calib, args.exposure_file):
        if given is not None and Path(given).resolve() == side:
            raise InputError(f"the track's sidecar {side.name} would overwrite the input "
                             f"{given}; name the output differently")
    if args.log is None and (args.alignment or args.meta):
        raise InputError("--alignment and --meta place a log's reference path; give --log too")


def _read_background(path: str | None, video: Path, size: tuple[int, int]):
    import cv2
    import numpy as np

    from vass_base.errors import InputError

    if path is None:
        beside = video.parent / "grid.png"
        if not beside.is_file():
            return None
        path = str(beside)
    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if image is None:
        raise InputError(f"background image {path!r} cannot be read; give a PNG or JPEG")
    if image.shape[1] != size[0] or image.shape[0] != size[1]:
        raise InputError(f"background image {path!r} is {image.shape[1]}x{image.shape[0]} but "
                         f"the video is {size[0]}x{size[1]}")
    if image.ndim == 3:
        image = cv2.cvtColor(image[:, :, :3], cv2.COLOR_BGR2RGB)
    return np.ascontiguousarray(image)


def run(args: argparse.Namespace) -> int:
    import warnings

    import numpy as np

    from calib.calibration import Calibration
    from vass.tracking.io import write_track_csv, write_track_sidecar
    from vass.tracking.pipeline import TrackingInterrupted, TrackWarning, track
    from vass_base.atomic import ensure_writable_dir

    _check_args(args)
    calibration = Calibration.load(args.calib)
    for option in ("output", "action_shot", "strobe", "tum"):
        value = getattr(args, option)
        if value is not None:
            ensure_writable_dir(Path(value).parent if str(Path(value).parent) else Path("."))
    recorder = None
    if args.action_shot or args.strobe:
        from vass.actionshot import TrailRecorder

        if args.strobe and args.strobe_every is None:
            args.strobe_every = _one_second_of_frames(args.video)
        recorder = TrailRecorder(strobe_every=args.strobe_every if args.strobe else 0)
    interrupted = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TrackWarning)
        try:
            table = track(args.video, calibration, progress=not args.quiet, recorder=recorder,
                          marker_height=args.marker_height, threshold=args.threshold,
                          method=args.centroid, transfer=args.transfer,
                          max_speed=args.max_speed,
                          interpolate_gaps=args.interpolate_gaps, stream=args.stream,
                          max_frames=args.max_frames, single_file=args.single_file,
                          exposure_file=args.exposure_file, camera_profile=args.camera)
        except TrackingInterrupted as exc:
            table, interrupted = exc.partial, exc
    for warning in caught:
        if issubclass(warning.category, TrackWarning):
            print(f"vass: warning: {warning.message}", file=sys.stderr)
    write_track_csv(table, args.output)
    write_track_sidecar(table, args.output)
    if interrupted is not None:
        print(f"vass: interrupted: the {len(table)} frames tracked so far are in {args.output}",
              file=sys.stderr)
        return 130
    if args.tum:
        from vass.export import write_tum

        ok = table[table["flag"] == "ok"]
        write_tum(args.tum, ok["t"].to_numpy(), ok[["x", "y"]].to_numpy())
    if recorder is not None and recorder.trail is not None:
        _write_action_shots(args, table, calibration, recorder)
    if not args.quiet:
        summary = table.attrs.get("summary", {})
        flags = summary.get("flags", {})
        ok = table["flag"] == "ok"
        noise = float(np.nanmedian(np.hypot(table.loc[ok, "sigma_x"], table.loc[ok, "sigma_y"]))
                      ) * 1000 if ok.any() else float("nan")
        print(f"vass track: {len(table)} frames -> {args.output}: "
              + ", ".join(f"{flags.get(k, 0)} {k}" for k in ("ok", "missing", "ambiguous",
                                                              "interpolated") if flags.get(k))
              + f"; median position sigma {noise:.2f} mm", file=sys.stderr)
    return 0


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


def _write_action_shots(args: argparse.Namespace, table, calibration, recorder) -> None:
    from vass.actionshot import draw_light_trail, draw_strobe, read_placement, reference_from_log

    video = Path(args.video)
    background = _read_background(args.background, video, calibration.image_size)
    reference = None
    name = video.name
    if args.log:
        meta = args.meta
        if meta is None and (Path(args.log).parent / "meta.json").is_file():
            meta = str(Path(args.log).parent / "meta.json")
        placement = read_placement(args.alignment, meta, args.clock_offset)
        reference = reference_from_log(args.log, placement)
        controller = _controller(meta)
        if controller:
            name = f"{controller.upper()} run ({video.name})"
    summary = table.attrs.get("summary", {})
    white = 255.0 if summary.get("full_range") else 235.0
    if args.action_shot:
        draw_light_trail(args.action_shot, recorder.trail, calibration, args.marker_height,
                         table, background, reference, title=f"light trail of {name}",
                         white=white)
    if args.strobe:
        draw_strobe(args.strobe, recorder.samples, recorder.trail, calibration,
                    args.marker_height, table, background, reference,
                    title=f"{name}: the LED every {args.strobe_every} frames", white=white)
