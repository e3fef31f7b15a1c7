"""``vass calibrate IMAGE_OR_VIDEO --spacing 0.20 -o calib.json``: camera from the floor grid."""

from __future__ import annotations

import argparse
import sys

from calib.marker import LED_HEIGHT_M

DESCRIPTION = """\
Calibrate the overhead camera from the taped floor grid filmed with the lights on: find the
tape lines and their intersections (sub-pixel, each with its lattice index), fit the camera's
pose and the intrinsics the grid constrains by robust least squares, and write calib.json
(every pixel to metres on the floor and on any plane above it) with a diagnostic PNG.

The input is an image of the lit grid, or a video: its lit frames (the first run of frames
with the lights on) are found and averaged, or --frame N takes one.

Floor frame: right-handed, z up, x along the grid lines closest to the image's horizontal,
y towards the top of the image, origin at a lattice point (--origin, default the bottom-left
corner of the detected grid)."""

EPILOG = """\
examples:
  vass calibrate grid.png -o calib.json
  vass calibrate calibration.mp4 --spacing 0.20 --camera-height 3.02 -o calib.json
  vass calibrate grid.png --camera my_gyroflow_profile.json --origin px:412,1290 -o calib.json
  vass calibrate before.png --after after.png -o calib.json   # did the camera move?
  vass calibrate session.mp4 --after-last -o calib.json      # its first vs last lit frames

What is refined: the pose, fx, fy, cx, cy and every distortion coefficient, each intrinsic
under a prior saying how far a unit may be from its profile (1.5 % in focal length, 15 px in
principal point, 10 px at the image corner per distortion term).  In a view from nearly
straight above, the focal length and the camera's height trade off against each other; the
fit measures how well the grid separates them and warns when positions on the plane of the
LED (0.3 m up) are uncertain by more than 1 mm.  Then measure the height of the lens above
the floor to 1 cm and pass --camera-height.

Camera motion (--after, --after-last): the pose alone is fitted to both grids with the first
one's intrinsics; calib.json's camera_motion gives the rotation (mrad), the image motion (px) at
the centre and corners and what it means on the LED's plane (mm), with the noise; above 3 times
the noise it is a warning.  A video whose GoPro telemetry says stabilisation was on is refused
unless --allow-stabilised (calib.json then says reliable: false).  How to film:
docs/filming.md."""


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "calibrate", help="calibrate the camera from the lit floor grid: calib.json",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", metavar="IMAGE_OR_VIDEO",
                        help="image of the lit grid (PNG, JPEG, TIFF) or a video whose lit "
                             "frames show it")
    parser.add_argument("-o", "--output", default="calib.json", metavar="CALIB.json",
                        help="calibration to write (default: calib.json; written atomically, "
                             "not at all if the calibration fails)")
    parser.add_argument("--spacing", type=float, default=0.20, metavar="M",
                        help="grid spacing in metres (default: 0.20)")
    parser.add_argument("--tags", default=None, metavar="TAGS.json",
                        help="calibrate from the floor tags of a tags file (AprilTag 36h11 "
                             "at measured places, lights on), and a grid of --spacing in the "
                             "same image too if there is one: 2 or more floor tags in view fix "
                             "the pose (intrinsics from the lens profile), 4 or more refine the "
                             "intrinsics too; the floor frame is the tags file's "
                             "(docs/tags.md)")
    parser.add_argument("--camera", default=None, metavar="NAME|FILE",
                        help="starting camera: 'auto' (the lens database entry the video's "
                             "GoPro telemetry names; the default for such videos), an entry of "
                             "the lens database (vass cameras), a built-in name, a Gyroflow "
                             "profile or a calib.json, at any size of the same aspect (the "
                             "camera matrix scaled); default without telemetry: "
                             "gopro-hero5-linear-2.7k")
    parser.add_argument("--camera-height", type=float, default=None, metavar="H",
                        help="measured height of the lens above the floor (m); pins the focal "
                             "length where the view cannot")
    parser.add_argument("--camera-height-sigma", type=float, default=0.01, metavar="S",
                        help="uncertainty of --camera-height (m, default: 0.01)")
    parser.add_argument("--origin", default="bottom-left", metavar="SPEC",
                        help="floor origin: bottom-left (default), bottom-right, top-left, "
                             "top-right, centre, I,J (cells from the bottom-left corner) or "
                             "px:U,V (the intersection nearest that pixel, e.g. a marked "
                             "corner)")
    parser.add_argument("--after", default=None, metavar="IMAGE_OR_VIDEO",
                        help="a second frame of the grid filmed after the runs (image, or a "
                             "video whose lit frames show it): how far the camera moved "
                             "between the two (mrad, px, mm on the LED's plane) goes to "
                             "calib.json's camera_motion, as a warning when above the noise")
    parser.add_argument("--after-last", action="store_true",
                        help="the same with the video's last run of lit frames as the second "
                             "grid (the grid filmed again at the end of the recording; the "
                             "calibration comes from the first run)")
    video = parser.add_argument_group("video input")
    video.add_argument("--frame", type=int, default=None, metavar="N",
                       help="use frame N (0-based) instead of searching for lit frames")
    video.add_argument("--max-frames", type=int, default=30, metavar="N",
                       help="average at most N lit frames (default: 30)")
    video.add_argument("--single-file", action="store_true",
                       help="read only this file, not every chapter of its GoPro recording")
    video.add_argument("--allow-stabilised", action="store_true",
                       help="calibrate from a video filmed with electronic stabilisation on "
                            "(refused otherwise): calib.json says reliable: false, and the "
                            "tracks and alignments made with it inherit the note")
    fit = parser.add_argument_group("fit")
    fit.add_argument("--refine", default=None, metavar="LIST",
                     help="comma-separated intrinsics to refine (default: all, i.e. "
                          "fx,fy,cx,cy and the lens model's distortion coefficients, e.g. "
                          "k1,k2,k3,k4; 'none' for the pose only)")
    fit.add_argument("--check-height", type=float, default=LED_HEIGHT_M, metavar="H",
                     help="height of the plane on which the predicted error is reported "
                          f"(m, default: {LED_HEIGHT_M:.2f}, the LED's)")
    fit.add_argument("--error-bound", type=float, default=1.0, metavar="MM",
                     help="warn when the predicted RMS error on the --check-height plane "
                          "exceeds this (mm, default: 1.0, the project's target)")
    out = parser.add_argument_group("figure")
    out.add_argument("--plot", default=None, metavar="PNG",
                     help="diagnostic figure (default: the output's name with .residuals.png, "
                          "e.g. calib.residuals.png)")
    out.add_argument("--no-plot", action="store_true", help="do not draw the figure")
    return parser


def run(args: argparse.Namespace) -> int:
    import math

    from calib.grid import FitConfig
    from calib.profiles import DEFAULT_CAMERA
    from vass.grid_calibration import calibrate_file

    if args.tags is not None:
        from vass.tags.commands import calibrate_command

        return calibrate_command(args)
    refine = None
    if args.refine is not None:
        text = args.refine.strip().lower()
        refine = () if text in ("", "none", "pose") else tuple(
            name.strip() for name in text.split(",") if name.strip())
    config = FitConfig(refine=refine, camera_height=args.camera_height,
                       camera_height_sigma=args.camera_height_sigma,
                       check_height=args.check_height, error_bound_mm=args.error_bound)
    figure = None if args.no_plot else (args.plot or "auto")
    _check_paths(args, figure)
    _check_after(args)
    extra = _stabilisation_record(args)
    outcome = calibrate_file(args.source, args.output, spacing=args.spacing,
                             camera=args.camera, figure=figure,
                             frame=args.frame, max_frames=args.max_frames, origin=args.origin,
                             single_file=args.single_file,
                             fit=config, progress=not args.quiet, extra=extra,
                             after=args.after, after_last=args.after_last)
    stats = outcome.calibration.fit or {}
    for text in stats.get("warnings", []):
        print(f"vass: warning: {text}", file=sys.stderr)
    for text in extra.get("reliability_notes", []):
        print(f"vass: warning: unreliable: {text}", file=sys.stderr)
    if not args.quiet:
        cam = outcome.calibration.camera
        unc = stats.get("uncertainties", {})
        lit = outcome.lit
        source = (f"{len(lit.frames)} lit frames averaged" if lit.kind == "video" else "image")
        print(f"{outcome.output}: {stats['n_points']} intersections ({stats['n_rejected']} "
              f"rejected) from {source}; reprojection RMS {stats['rms_px']:.3f} px, "
              f"{stats['rms_mm']:.3f} mm on the floor")
        print(f"camera {cam.pose.height:.3f} m +- {100 * unc.get('camera_height_m', 0):.1f} cm "
              f"above the floor, tilt {math.degrees(cam.pose.tilt):.2f} deg; "
              f"predicted error {stats['predicted_error_mm']['plane_rms']:.2f} mm RMS at "
              f"{stats['predicted_error_mm']['plane_height_m']:g} m")
        auto = stats.get("camera_auto")
        if auto:
            print(auto)
        elif args.camera is None:
            print(f"no --camera given: started from the built-in {DEFAULT_CAMERA} profile; "
                  "the grid refined its focal length, centre and distortion")
        motion = outcome.calibration.extra.get("camera_motion")
        if motion:
            second = args.after or "the last lit frames"
            print(f"camera motion to {second}: {motion['rotation_mrad']:.3f} mrad, "
                  f"{motion['image_px']['centre']:.2f} px at the centre, up to "
                  f"{motion['image_px']['max']:.2f} px; up to "
                  f"{motion['led_plane_mm']['max']:.2f} mm on the LED's plane (noise "
                  f"{motion['noise_mm']:.2f} mm)")
        if outcome.figure is not None:
            print(f"figure: {outcome.figure}")
    return 0


def _check_after(args: argparse.Namespace) -> None:
    """--after names a file that is there, --after-last a video, not both (before any work)."""
    from pathlib import Path

    from vass.grid_calibration.frames import is_image_file
    from vass_base.errors import InputError

    if args.after and args.after_last:
        raise InputError("--after gives the second grid and --after-last takes it from the "
                         "video's end: give one of them")
    if args.after and not Path(args.after).is_file():
        raise InputError(f"--after {args.after!r} is not a file; give the image or video of "
                         "the grid filmed after the runs")
    if args.after_last and is_image_file(args.source):
        raise InputError("--after-last takes the last lit frames of a video and the grid is "
                         "an image: give the second grid with --after IMAGE")


def _stabilisation_record(args: argparse.Namespace) -> dict:
    """calib.json's ``reliable``/``reliability_notes`` for a video (the grid's or --after's)
    filmed with stabilisation on and ``--allow-stabilised`` (refused without it); empty for
    images and steady videos (:mod:`vass.video.stabilisation`)."""
    from vass.grid_calibration.frames import is_image_file
    from vass.video.stabilisation import check_stabilisation, mark_unreliable

    notes = [check_stabilisation(video, allow=args.allow_stabilised,
                                 single_file=args.single_file)
             for video in (args.source, args.after) if video and not is_image_file(video)]
    return mark_unreliable({}, [note for note in notes if note])


def _check_paths(args: argparse.Namespace, figure: str | None) -> None:
    """The calibration and its figure overwrite neither the grid image nor each other."""
    from pathlib import Path

    from vass.grid_calibration.calibrate_grid import default_figure_path
    from vass_base.paths import check_outputs

    camera = args.camera if args.camera and Path(args.camera).is_file() else None
    figure_path = default_figure_path(Path(args.output)) if figure == "auto" else figure
    check_outputs({"the grid image or video": args.source, "--camera": camera,
                   "--after": args.after},
                  {"-o": args.output,
                   "the diagnostic figure" + (" (-o with .residuals.png; choose it with --plot)"
                                              if figure == "auto" else " (--plot)"):
                   figure_path})
