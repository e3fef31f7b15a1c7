"""``vass render``: synthetic GoPro footage of a simulated run, with its exact truth.

Writes the video and, beside it, ``grid.png`` (the lit floor grid through the same camera, the
robot at its start), ``truth_px.csv`` (where the LED truly is in each frame), ``camera.json``
(the true camera, ``calib.json`` schema) and ``render.json`` (clock offset, rate, frame count,
bitrate, all options); with the real-footage options (``--realism``...) also
``truth_lights.csv`` (companion, static and mirrored lights) and, when the camera moves,
``camera_motion.csv`` and ``grid_end.png`` (:mod:`sim.render.realism`).  In a folder that
already holds another video's render they are named by the video (``b.truth_px.csv``...:
:mod:`vass_base.render_files`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sim.defaults import DEFAULT_CLOCK_OFFSET_S


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "render", help="render synthetic overhead footage of a run",
        description="Render a run's LED as a dark-room GoPro HERO5 Black would film it from "
                    "about 3 m above the floor (2.7K, 29.97 fps, Linear lens, rolling shutter, "
                    "motion blur, bloom, sensor noise, H.264 at up to 60 Mbit/s).  Video time = "
                    "robot time + the clock offset.  Beside the video: grid.png, truth_px.csv, "
                    "camera.json and render.json (named by the video, b.grid.png ..., in a "
                    "folder that holds another render's: no render overwrites another's).",
        epilog="Examples:  vass render run/ -o run/video.mp4;  "
               "vass render run/ --duration 10 --scale 2 -o preview/video.mp4;  "
               "vass render run/ --occlude 20:21.5 --second-light -o hard/video.mp4;  "
               "vass render scene/ -o scene/video.mp4 (a vass simulate --scene folder)")
    p.add_argument("run", metavar="RUNDIR", help="run folder of vass simulate (holds truth.csv), "
                   "or a scene folder of vass simulate --scene (holds scene.json): then every "
                   "robot's marker lights are filmed, truth_px.csv has a row per frame per "
                   "light, truth_pose.csv one per frame per robot, and marker.json is copied")
    p.add_argument("-o", "--output", required=True, metavar="VIDEO.mp4",
                   help="output video; the other files go beside it")
    cam = p.add_argument_group("camera")
    cam.add_argument("--camera", default="gopro-hero5-linear-2.7k", metavar="NAME|FILE",
                     help="built-in camera name, a Gyroflow lens profile (JSON, as exported) or "
                          "a calib.json/camera.json (whose pose is used unless the pose options "
                          "below are given); default gopro-hero5-linear-2.7k")
    cam.add_argument("--fps", default=None, metavar="RATE",
                     help="frame rate; 29.97 means 30000/1001 exactly, likewise 23.976, "
                          "59.94, 119.88, 239.76 (default: the lens database entry's rate, "
                          "else 29.97)")
    cam.add_argument("--exposure", default=None, metavar="SCHEDULE",
                     help="exposure per frame: a fixed value (1/120) or steps START:EXPOSURE,"
                          "... in video seconds (0:1/120,10:1/30 is a 4x step at 10 s); "
                          "written to exposure.csv beside the video (default: one frame "
                          "period, the camera's)")
    cam.add_argument("--height", type=float, metavar="M",
                     help="camera height above the floor (default 3.0)")
    cam.add_argument("--tilt", type=float, metavar="DEG",
                     help="tilt of the optical axis from vertical (default 1.5)")
    cam.add_argument("--tilt-azimuth", type=float, metavar="DEG",
                     help="floor direction the axis leans to, from +x (default -120)")
    cam.add_argument("--yaw", type=float, metavar="DEG",
                     help="image x axis against floor x (default 4.0: not parallel)")
    cam.add_argument("--aim", type=float, nargs=2, metavar=("X", "Y"),
                     help="floor point the axis passes through at 0.3 m (default -0.1 -0.1, the "
                          "middle of the paper's circles)")
    cam.add_argument("--scale", type=int, default=1, metavar="N",
                     help="render at 1/N resolution (binned sensor) for quick previews")
    clk = p.add_argument_group("clock")
    clk.add_argument("--clock-offset", type=float, metavar="S",
                     help=f"video time at robot time 0 (default {DEFAULT_CLOCK_OFFSET_S} s)")
    clk.add_argument("--clock-drift-ppm", type=float, default=0.0, metavar="PPM",
                     help="robot clock rate error against the camera's (default 0)")
    clk.add_argument("--duration", type=float, metavar="S",
                     help="render only the first S seconds of video (default: the whole run)")
    scene = p.add_argument_group("scene")
    scene.add_argument("--noise", choices=("default", "off"), default="default",
                       help="'off': no sensor noise (compression remains)")
    scene.add_argument("--seed", type=int, default=0, help="seed of noise and floor (default 0)")
    scene.add_argument("--ambient", type=float, metavar="F",
                       help="faint ambient light: linear value of a white floor, fraction of "
                            "full well (default 0.008; 0 for a black room)")
    scene.add_argument("--led-diameter", type=float, metavar="M",
                       help="LED diffuser diameter (default 0.010)")
    scene.add_argument("--led-brightness", type=float, metavar="B",
                       help="peak of a still LED at 3 m in units of saturation (default 10)")
    scene.add_argument("--tape-width", type=float, metavar="M",
                       help="grid tape width (default 0.019)")
    scene.add_argument("--reflection", action="store_true",
                       help="add a static soft reflection on the floor (a distractor)")
    scene.add_argument("--second-light", action="store_true",
                       help="add a second, static small light (a status LED; a distractor)")
    scene.add_argument("--occlude", action="append", default=[], metavar="START:END",
                       help="hide the LED between these robot times (s); repeatable")
    scene.add_argument("--flicker", metavar="HZ[:DEPTH]",
                       help="LED flicker frequency and depth (default depth 0.5); off by default")
    real = p.add_argument_group(
        "real footage (each with its truth: truth_lights.csv, camera_motion.csv; see "
        "docs/renderer.md)")
    real.add_argument("--realism", action="store_true",
                      help="all of the below at plausible values (a blinking blue companion "
                           "light, unclipped colour, glossy floor, two static lights, a camera "
                           "bump at 40%% of the video, sharpening, noise reduction, cos^2 "
                           "vignetting, hand-laid tape); options given explicitly win")
    real.add_argument("--led-colour", choices=("red", "green", "blue", "white"),
                      help="the run's LED colour (default white)")
    real.add_argument("--led-peak", type=float, metavar="P",
                      help="the marker lights' strongest channel peaks at P (still, at 3 m; "
                           "fraction of saturation): below ~0.7 the core is not clipped and "
                           "keeps its colour (a run's LED and a scene's lights)")
    real.add_argument("--companion", action="append", default=[], metavar="FWD,LEFT[,UP]",
                      help="a companion (status) light at this offset in mm from the marker "
                           "light in the robot's frame, moving rigidly with it; repeatable")
    real.add_argument("--companion-colour", default="blue",
                      choices=("red", "green", "blue", "white"),
                      help="the companion lights' colour (default blue)")
    real.add_argument("--companion-peak", type=float, default=2.0, metavar="P",
                      help="their strongest channel's still peak at 3 m (default 2)")
    real.add_argument("--companion-blink", metavar="PERIOD[:DUTY]",
                      help="blink with this period (s) and duty (default 0.5); default steady")
    real.add_argument("--static-light", action="append", default=[], metavar="X,Y[,Z]",
                      help="a small white reference light at this floor point (m; z default "
                           "0.02); repeatable")
    real.add_argument("--glossy", nargs="?", type=float, const=0.05, metavar="REFLECTANCE",
                      help="a glossy floor: a moving mirror image of every light with this "
                           "share of its flux (default 0.05), blurred over 30 mm")
    real.add_argument("--bump", type=float, metavar="T",
                      help="knock the camera at video time T (s): from the first frame at or "
                           "after T it is turned by --bump-rotation and moved by --bump-shift")
    real.add_argument("--bump-rotation", default="0.04,0,0", metavar="RX,RY,RZ",
                      help="the bump's rotation in degrees about the camera's x, y, z (default "
                           "0.04,0,0: ~1 px at 2.7K)")
    real.add_argument("--bump-shift", default="0,0,0", metavar="DX,DY,DZ",
                      help="the bump's shift of the camera in mm (floor frame; default 0)")
    real.add_argument("--sag", metavar="RX,RY,RZ",
                      help="a sagging mount: a steady rotation in degrees per minute")
    real.add_argument("--stabilised", nargs="?", type=float, const=0.02, metavar="DEG",
                      help="electronic-stabilisation-like warps: a random rotation per frame "
                           "of DEG (default 0.02) about the camera's x and y, 2.5 DEG in roll")
    real.add_argument("--sharpen", nargs="?", type=float, const=0.6, metavar="AMOUNT",
                      help="in-camera unsharp mask on the luma (default amount 0.6, 1 px)")
    real.add_argument("--denoise", nargs="?", type=float, const=0.4, metavar="SHARE",
                      help="in-camera temporal noise reduction of still pixels (default 0.4)")
    real.add_argument("--vignetting", type=float, metavar="P",
                      help="lens fall-off cos(field angle)^P on the floor, the lights and the "
                           "lit grid (default 1)")
    real.add_argument("--hand-laid", action="store_true",
                      help="hand-laid tape: lines off and wiggling by ~1 mm, varying width, "
                           "gaps, dirt (the grid's truth follows the true tape)")
    enc = p.add_argument_group("encoder")
    enc.add_argument("--bitrate", type=float, metavar="MBPS",
                     help="H.264 bitrate (and VBV cap) in Mbit/s (default 60, the HERO5's; "
                          "60/N^2 with --scale N)")
    enc.add_argument("--codec", choices=("h264", "hevc"), default="h264",
                     help="H.264 (default, as the HERO5) or HEVC 8 bit (HERO6 on)")
    enc.add_argument("--chapter-size", type=int, default=None, metavar="BYTES",
                     help="split the video into GoPro-named chapters of about BYTES each "
                          "(GH01nnnn.MP4, GH02nnnn.MP4, ... or GX for HEVC; a GoPro-named "
                          "output such as GOPR0042.MP4 sets the family and number)")
    enc.add_argument("--crf", type=float, metavar="Q",
                     help="constant-quality mode instead (x264 CRF), capped at --bitrate")
    enc.add_argument("--preset", default="ultrafast",
                     help="x264 preset (default ultrafast, with CABAC and 8x8 transforms on: a "
                          "High-profile stream like a GoPro's, ~4x faster than veryfast)")
    return p


def _interval(text: str) -> tuple[float, float]:
    from vass_base.errors import InputError

    start, sep, end = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return float(start), float(end)
    except ValueError:
        raise InputError(f"--occlude takes START:END in seconds of robot time, got {text!r}"
                         ) from None


def _flicker(text: str | None) -> tuple[float, float]:
    from vass_base.errors import InputError

    if not text:
        return 0.0, 0.0
    hz, _, depth = text.partition(":")
    try:
        return float(hz), float(depth) if depth else 0.5
    except ValueError:
        raise InputError(f"--flicker takes HZ or HZ:DEPTH, got {text!r}") from None


def _numbers(text: str, option: str, count: tuple[int, ...]) -> tuple[float, ...]:
    from vass_base.errors import InputError

    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) not in count:
        raise InputError(f"{option} takes {' or '.join(str(c) for c in count)} comma-separated "
                         f"numbers, got {text!r}")
    return values


def _realism(args, options, camera):
    """The real-footage options of the command line (on top of --realism's preset)."""
    from dataclasses import replace

    from sim.render.realism import (
        CameraMotion,
        CompanionLight,
        GlossyFloor,
        ImageProcessing,
        StaticLight,
    )
    from vass_base.errors import InputError

    if args.realism:
        from sim.render.preset import realistic_options

        options = realistic_options(options, _video_seconds(args, camera, options))
    realism = options.realism
    if args.led_colour:
        from sim.render.led import LIGHT_COLOURS

        options = replace(options, led=replace(options.led,
                                               colour=LIGHT_COLOURS[args.led_colour]))
    if args.led_peak is not None:
        options = replace(options, led_peak=args.led_peak)
    if args.companion:
        period, duty = 0.0, 0.5
        if args.companion_blink:
            values = _numbers(args.companion_blink.replace(":", ","), "--companion-blink",
                              (1, 2))
            period, duty = values[0], values[1] if len(values) > 1 else 0.5
        companions = []
        for text in args.companion:
            mm = _numbers(text, "--companion", (2, 3))
            companions.append(CompanionLight(
                offset=(mm[0] / 1e3, mm[1] / 1e3, mm[2] / 1e3 if len(mm) > 2 else 0.0),
                colour=args.companion_colour, peak=args.companion_peak, period=period,
                duty=duty))
        realism = replace(realism, companions=tuple(companions))
    if args.static_light:
        lights = []
        for text in args.static_light:
            xyz = _numbers(text, "--static-light", (2, 3))
            lights.append(StaticLight(x=xyz[0], y=xyz[1], z=xyz[2] if len(xyz) > 2 else 0.02))
        realism = replace(realism, static_lights=tuple(lights))
    if args.glossy is not None:
        realism = replace(realism, glossy=GlossyFloor(reflectance=args.glossy))
    motion = realism.motion if realism.motion is not None else CameraMotion(seed=args.seed)
    moved = False
    if args.bump is not None:
        motion = replace(motion, bump_time=args.bump,
                         bump_rotation=_numbers(args.bump_rotation, "--bump-rotation", (3,)),
                         bump_shift=tuple(v / 1e3 for v in _numbers(
                             args.bump_shift, "--bump-shift", (3,))))
        moved = True
    if args.sag:
        motion = replace(motion, sag_rate=_numbers(args.sag, "--sag", (3,)))
        moved = True
    if args.stabilised is not None:
        if not args.stabilised > 0:
            raise InputError("--stabilised takes a positive rotation in degrees")
        motion = replace(motion, jitter=args.stabilised, jitter_roll=2.5 * args.stabilised)
        moved = True
    if moved or realism.motion is not None:
        realism = replace(realism, motion=motion)
    processing = realism.processing if realism.processing is not None else ImageProcessing()
    if args.sharpen is not None:
        processing = replace(processing, sharpen=args.sharpen)
    if args.denoise is not None:
        processing = replace(processing, denoise=args.denoise)
    if processing.active:
        realism = replace(realism, processing=processing)
    options = replace(options, realism=realism)
    if args.vignetting is not None:
        options = replace(options, room=replace(options.room, vignetting=args.vignetting),
                          led=replace(options.led, vignetting=args.vignetting),
                          floor=replace(options.floor, lighting=replace(
                              options.floor.lighting, vignetting=args.vignetting)))
    if args.hand_laid and options.floor.hand_laid is None:
        from sim.render.grid import HandLaidTape

        options = replace(options, floor=replace(options.floor,
                                                 hand_laid=HandLaidTape(seed=args.seed)))
    return options


def _video_seconds(args, camera, options) -> float:
    """How long the video will be (s), for --realism's bump at 40 % of it."""
    from sim.render.footage import effective_camera, frame_count
    from sim.render.scene_footage import is_scene_folder, read_scene
    from sim.render.truth import read_truth

    if is_scene_folder(args.run):
        path = min(read_scene(args.run)[2].values(), key=lambda p: p.end)
    else:
        path = read_truth(args.run)
    frames = frame_count(path, effective_camera(camera, options.clock), options)
    return frames * float(options.clock.period)


def _frame_rate(args) -> str:
    """--fps, else the lens database entry's rate, else 29.97."""
    if args.fps is not None:
        return args.fps
    from calib.lens_database import get_entry

    entry = get_entry(str(args.camera))
    if entry is not None and entry.fps:
        for text in ("23.976", "29.97", "59.94", "119.88", "239.76"):
            if abs(entry.fps - float(text)) < 0.01:
                return text
        return f"{entry.fps:g}"
    return "29.97"


def _split(args, video: Path) -> list[Path]:
    """The rendered video cut into GoPro-named chapters beside it (the single file removed)."""
    from sim.render.chapters import naming_for, split_into_chapters

    family, recording = naming_for(video, "hevc" if args.codec == "hevc" else "h264")
    chapters = split_into_chapters(video, args.chapter_size, family=family,
                                   recording=recording, out_dir=video.parent)
    if video not in chapters:
        video.unlink()
    return chapters


def _record_chapters(render_json: Path, chapters: list[Path]) -> None:
    """Name the chapters in render.json, so that its files are known to be theirs."""
    import json

    from vass_base.atomic import write_json_atomic

    record = json.loads(render_json.read_text(encoding="utf-8"))
    record["chapters"] = [p.name for p in chapters]
    record["chapter_bytes"] = [p.stat().st_size for p in chapters]
    write_json_atomic(record, render_json)


def _camera(args):
    """The render's camera from the command line (angles given in degrees)."""
    import math

    from sim.render.placement import render_camera

    def radians(value):
        return None if value is None else math.radians(value)

    return render_camera(args.camera, height=args.height, tilt=radians(args.tilt),
                         tilt_azimuth=radians(args.tilt_azimuth), yaw=radians(args.yaw),
                         aim=None if args.aim is None else tuple(args.aim), scale=args.scale)


def run(args: argparse.Namespace) -> int:
    import sys
    from dataclasses import replace

    from sim.render.dark_room import DarkRoom, SecondLight, StaticReflection
    from sim.render.encoder import EncoderSettings
    from sim.render.exposure import parse_exposure
    from sim.render.footage import DEFAULT_CLOCK_OFFSET, RenderOptions, render_run
    from sim.render.frames import LedEvents
    from sim.render.grid import GridScene
    from sim.render.led import LedModel
    from sim.render.timing import VideoClock, parse_frame_rate
    from vass_base.errors import InputError

    if not Path(args.run).is_dir():
        raise InputError(f"run folder {args.run!r} does not exist; make one with "
                         "vass simulate -o DIR")
    if args.scale < 1:
        raise InputError("--scale must be a whole number >= 1")
    names = _check_paths(args)
    bitrate = 60.0 / args.scale**2 if args.bitrate is None else args.bitrate  # checked by
    # the encoder's settings (EncoderSettings), once
    camera = _camera(args)
    clock = VideoClock(fps=parse_frame_rate(_frame_rate(args)),
                       offset=DEFAULT_CLOCK_OFFSET if args.clock_offset is None
                       else args.clock_offset, drift_ppm=args.clock_drift_ppm)
    led = LedModel()
    if args.led_diameter is not None:
        led = replace(led, diameter=args.led_diameter)
    if args.led_brightness is not None:
        led = replace(led, brightness=args.led_brightness)
    room = DarkRoom(noise=args.noise == "default",
                    reflection=StaticReflection() if args.reflection else None,
                    second_light=SecondLight() if args.second_light else None)
    if args.ambient is not None:
        room = replace(room, ambient=args.ambient)
    floor = GridScene(seed=args.seed)
    if args.tape_width is not None:
        floor = replace(floor, tape_width=args.tape_width)
    hz, depth = _flicker(args.flicker)
    events = LedEvents(occlusions=tuple(_interval(t) for t in args.occlude), flicker_hz=hz,
                       flicker_depth=depth)
    encoder = EncoderSettings(codec="libx265" if args.codec == "hevc" else "libx264",
                              preset=args.preset, crf=args.crf,
                              maxrate=int(round(bitrate * 1e6)))
    if args.chapter_size is not None and args.chapter_size <= 0:
        raise InputError("--chapter-size must be a positive number of bytes")
    exposure = parse_exposure(args.exposure) if args.exposure else None
    if exposure is not None and exposure.longest > float(clock.period) * (1 + 1e-9):
        raise InputError(f"--exposure {args.exposure} holds an exposure of "
                         f"{exposure.longest * 1e3:.3f} ms, longer than a frame "
                         f"({float(clock.period) * 1e3:.3f} ms at {float(clock.fps):.3f} fps): a "
                         "shutter cannot stay open longer; give at most one frame period")
    options = RenderOptions(clock=clock, led=led, room=room, events=events, floor=floor,
                            encoder=encoder, duration=args.duration, seed=args.seed,
                            exposure=exposure)
    options = _realism(args, options, camera)
    argv = {k: v for k, v in vars(args).items() if not k.startswith("_")}
    from sim.render.scene_footage import is_scene_folder, render_scene

    render = render_scene if is_scene_folder(args.run) else render_run
    result = render(args.run, args.output, camera, options, progress=not args.quiet,
                    extra=argv)
    chapters = _split(args, result.video) if args.chapter_size else []
    if chapters:
        _record_chapters(result.render_json, chapters)
    if names["render.json"].name != "render.json":
        print(f"vass: note: {result.video.parent} holds another render's files (or files of "
              f"their names), so this render's are named by its video: "
              f"{names['render.json'].name}, {names['truth_px.csv'].name}, ...",
              file=sys.stderr)
    if not args.quiet:
        if chapters:
            print(f"vass render: chapters {', '.join(p.name for p in chapters)}",
                  file=sys.stderr)
        print(f"vass render: {result.frames} frames ({result.frames / float(clock.fps):.1f} s) "
              f"at {camera.intrinsics.width}x{camera.intrinsics.height}, "
              f"{result.bitrate / 1e6:.1f} Mbit/s, {result.frames / result.seconds:.1f} frames/s"
              f" -> {chapters[0].parent if chapters else result.video}", file=sys.stderr)
    return 0


def _check_paths(args: argparse.Namespace) -> dict[str, Path]:
    """The video and the files beside it overwrite neither the run nor the camera given;
    returns where the files beside it go (:func:`vass_base.render_files.sidecar_paths`)."""
    from vass_base.paths import check_outputs
    from vass_base.render_files import sidecar_paths

    run = Path(args.run)
    video = Path(args.output)
    camera = args.camera if args.camera and Path(args.camera).is_file() else None
    inputs = {f"the run's {name}": run / name for name in ("log.csv", "truth.csv", "meta.json")}
    beside = ["grid.png", "truth_px.csv", "camera.json", "render.json", "truth_lights.csv",
              "camera_motion.csv", "grid_end.png"]
    if (run / "scene.json").is_file():
        inputs = {f"the scene's {name}": run / name for name in ("scene.json", "marker.json")}
        for folder in sorted(p for p in run.iterdir() if (p / "truth.csv").is_file()):
            inputs.update({f"{folder.name}'s {name}": folder / name
                           for name in ("log.csv", "truth.csv", "meta.json")})
        beside += ["truth_pose.csv"]
    inputs["--camera"] = camera
    names = sidecar_paths(video, inputs=tuple(p for p in inputs.values() if p is not None))
    outputs = {"-o": video}
    outputs.update({f"the {name} written beside the video": names[name] for name in beside})
    check_outputs(inputs, outputs)
    return names
