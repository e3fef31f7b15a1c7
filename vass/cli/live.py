"""``vass live SOURCE --calib calib.json (--marker M | --marker-height H | --tags T)
-o SESSION/``: live ground truth from a camera stream, published as it runs and recorded."""

from __future__ import annotations

import argparse
import sys

DESCRIPTION = """\
Track a live camera stream frame by frame with the detection and tracking of 'vass track', and
publish every pose as it is measured, stamped with its capture time on this machine's clock
(arrival - --latency + the row's rolling-shutter delay + half the exposure):

  --zenoh      ROS 2 CDR geometry_msgs/msg/PoseStamped on key vass/<robot>/pose (the LED
               alone: vass/led/pose, identity orientation) and JSON on vass/status; a ROS 2
               system sees them as topics through zenoh-bridge-ros2dds (docs/live.md)
  --foxglove   a Foxglove WebSocket server: /vass/<robot>/pose (PoseInFrame), /tf, a
               downscaled live image with the detections (/vass/image), /vass/status
  stdout       one status line per second (frames per second, skipped, dropped, latency)

SESSION/ (a new or empty folder) receives the stream as received (video.ts, or video.mp4 for
codecs MPEG-TS does not carry: 'vass track' on it gives the same track), track.csv and
track.json (the schema of 'vass track'; t on the host's clock; track.json's "live" section says
how the session went), live.mcap (a ROS 2 MCAP bag of the poses) and latency.csv (per frame:
arrival, decoding, decoded, processed, published; host clock, s); with --tags also tags.csv
(every tag seen, as 'vass track --tags' writes it).  When processing falls
behind, frames are skipped to stay live (counted in track.json and vass/status; the recording
keeps them).

Exit status: 0 the session ended as asked (--duration, or a --realtime file played to its end);
2 with one line 'vass: error: ...' (the source does not answer within 5 s, its size is not the
calibration's, ...) and nothing written; 3 the stream stopped or broke: the session holds what
arrived (track.json status partial); 130 (Ctrl-C), 143 (SIGTERM) or 129 (SIGHUP): the session
is finalised and marked partial."""

EPILOG = """\
examples:
  vass live udp://@:8554 --calib calib.json --marker-height 0.30 -o session/ --zenoh --foxglove
  vass live rtsp://192.168.1.20:554/live --calib calib.json --marker marker.json -o s2/ \\
      --zenoh tcp/0.0.0.0:7447 --latency 0.12
  vass live udp://@:8554 --calib calib.json --tags tags.json -o s4/ --zenoh
  vass live run/video.mp4 --realtime --calib camera.json --marker-height 0.30 -o s3/"""


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    from vass.live.foxglove_out import DEFAULT_PORT
    from vass.live.zenoh_out import DEFAULT_ENDPOINT

    parser = subparsers.add_parser(
        "live", help="live tracking of a camera stream: poses over Zenoh and Foxglove, recorded",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", metavar="SOURCE",
                        help="udp://@:PORT, rtsp://..., srt://..., tcp://..., /dev/videoN, or a "
                             "file with --realtime")
    parser.add_argument("--calib", required=True, metavar="CALIB.json",
                        help="calibration of the camera; its image size must be the stream's")
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--marker", metavar="MARKER.json", default=None,
                       help="the robots and their lights: each robot's pose (vass/<robot>/pose)")
    which.add_argument("--marker-height", type=float, default=None, metavar="H",
                       help="the single LED's height above the floor (m): vass/led/pose")
    which.add_argument("--tags", metavar="TAGS.json", default=None,
                       help="AprilTag robots in a lit room, tracked as 'vass track --tags' "
                            "does: each robot's pose and its tag's heading "
                            "(vass/<robot>/pose); tags.csv in the session (docs/tags.md)")
    parser.add_argument("-o", "--output", required=True, metavar="SESSION",
                        help="the session folder (new or empty)")
    out = parser.add_argument_group("live outputs")
    out.add_argument("--zenoh", nargs="?", const=DEFAULT_ENDPOINT, default=None,
                     metavar="ENDPOINT",
                     help=f"publish over Zenoh, listening on ENDPOINT (default: "
                          f"{DEFAULT_ENDPOINT})")
    out.add_argument("--foxglove", nargs="?", const=DEFAULT_PORT, default=None, type=int,
                     metavar="PORT",
                     help=f"serve Foxglove on ws://HOST:PORT (default port {DEFAULT_PORT})")
    out.add_argument("--foxglove-host", default="127.0.0.1", metavar="HOST",
                     help="address the Foxglove server binds (default 127.0.0.1; 0.0.0.0 for "
                          "the lab's network)")
    run_opts = parser.add_argument_group("session")
    run_opts.add_argument("--duration", type=float, default=None, metavar="S",
                          help="stop after S seconds of stream (default: until the stream "
                               "stops or Ctrl-C)")
    run_opts.add_argument("--latency", type=float, default=None, metavar="S",
                          help="the stream's latency, exposure to arrival (s); default 0 "
                               "(with a warning: capture times are then arrival times)")
    run_opts.add_argument("--realtime", action="store_true",
                          help="play a file SOURCE at its own frame rate (tests, demos)")
    run_opts.add_argument("--decoder-threads", type=int, default=1, metavar="N",
                          help="frame threads of the decoder (default 1: slice threads only, "
                               "the lowest latency); N > 1 decodes N times faster at N - 1 "
                               "frames of added latency, for a stream one core cannot decode "
                               "in real time")
    detect = parser.add_argument_group("detection (as vass track)")
    detect.add_argument("--threshold", type=float, default=None, metavar="DN",
                        help="fixed luma threshold (default: from each frame)")
    detect.add_argument("--centroid", choices=("bandpass", "weighted", "gaussian"),
                        default="bandpass", help="sub-pixel centre (default: bandpass)")
    detect.add_argument("--transfer", choices=("srgb", "linear"), default="srgb",
                        help="luma codes to light for the centre (default: srgb)")
    detect.add_argument("--max-speed", type=float, default=2.5, metavar="M/S",
                        help="fastest the LED can move, for re-acquisition (default: 2.5)")
    return parser


def run(args: argparse.Namespace) -> int:
    from vass.live.options import check_session_options
    from vass.live.receiver import LiveReceiver
    from vass.live.session import prepare_folder

    # The source is opened (in its own thread) while the trackers are loaded: one that does
    # not answer is reported within 5 s of the command's start.
    check_session_options(duration=args.duration, latency=args.latency, foxglove=args.foxglove)
    prepare_folder(args.output, args.source)
    receiver = LiveReceiver(args.source, realtime=args.realtime,
                            decoder_threads=args.decoder_threads)
    if not receiver.is_file:  # a file is played from when the session is ready
        receiver.start()
    try:
        return _run(args, receiver)
    finally:
        receiver.close()


def _run(args: argparse.Namespace, receiver) -> int:
    import warnings

    from calib.calibration import Calibration
    from vass.cli.main import EXIT_DATA_LOST
    from vass.live import LiveOptions, live
    from vass.tracking.track_video import TrackOptions, TrackWarning

    keywords = dict(threshold=args.threshold, method=args.centroid, transfer=args.transfer,
                    max_speed=args.max_speed)
    tags = None
    if args.marker is not None:
        from vass.markers import read_marker_file

        keywords["marker"] = read_marker_file(args.marker)
    elif args.tags is not None:
        from vass.tags.tag_file import read_tag_file
        from vass_base.errors import InputError

        if args.threshold is not None:
            raise InputError("--threshold is for tracking lights; with --tags each tag is "
                             "found by its pattern (leave it out)")
        tags = read_tag_file(args.tags)
    else:
        keywords["marker_height"] = args.marker_height
    options = LiveOptions(track=TrackOptions.from_keywords(**keywords), zenoh=args.zenoh,
                          foxglove=args.foxglove, foxglove_host=args.foxglove_host,
                          duration=args.duration, latency=args.latency, realtime=args.realtime,
                          decoder_threads=args.decoder_threads, tags=tags)
    calibration = Calibration.load(args.calib)
    if args.latency is None:
        warnings.warn("--latency not given: poses are stamped as if each frame was exposed "
                      "when it arrived (a GoPro's stream is typically 0.1-0.3 s late; "
                      "docs/live.md says how to measure it)", TrackWarning, stacklevel=1)
    result = live(receiver, calibration, args.output, options=options,
                  status=None if args.quiet else sys.stdout)
    info = result.summary["live"]
    frames = len(result.table["frame"].unique())
    if not args.quiet:
        lat = info["latency_arrival_to_publication"]
        median = "-" if lat["median_ms"] is None else f"{lat['median_ms']:.1f}"
        p99 = "-" if lat["p99_ms"] is None else f"{lat['p99_ms']:.1f}"
        print(f"vass live: {frames} frames -> {args.output}: {info['frames_tracked']} tracked, "
              f"{info['frames_skipped']} skipped, {info['frames_dropped']} dropped; latency "
              f"median {median} ms, p99 {p99} ms; ended: {result.end}")
    if result.signum is not None:
        print(f"vass: interrupted by signal {result.signum}: the {frames} frames that arrived "
              f"are in {args.output!r} (track.json status partial)", file=sys.stderr)
        return 128 + result.signum
    if result.partial:
        print(f"vass: warning: the stream stopped ({result.end}) after {frames} frames; "
              f"{args.output!r} holds what arrived (track.json status partial; exit status "
              f"{EXIT_DATA_LOST})", file=sys.stderr)
        return EXIT_DATA_LOST
    return 0
