"""``vass info VIDEO [--json]``: what a recording is."""

from __future__ import annotations

import argparse

DESCRIPTION = """\
Describe a recording: container, codec (H.264/HEVC, bit depth), resolution, frame rate,
duration, frames, the chapters of a GoPro recording split into several files, the other
streams (audio, timecode, telemetry), and from the GoPro telemetry (GPMF) the camera model and
firmware, lens mode, the range of exposure times and ISO over the recording, the sensor's
read-out time (SROT, HERO7 on), and the lens database entry --camera auto would take."""

EPILOG = """\
examples:
  vass info GOPR0042.MP4            # the whole recording, every chapter
  vass info GP010042.MP4 --single-file
  vass info video.mp4 --json > info.json"""


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "info", help="describe a recording: codec, rate, chapters, streams, camera, telemetry",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("video", metavar="VIDEO", help="the video (any chapter of a recording)")
    parser.add_argument("--json", action="store_true", help="print JSON for scripts")
    parser.add_argument("--single-file", action="store_true",
                        help="describe only this file, not every chapter of its recording")
    parser.add_argument("--tags", nargs="?", const="", default=None, metavar="TAGS.json",
                        help="also say which AprilTag 36h11 tags the first frame shows (with a "
                             "tags file: which robot or floor tag each is, and which named "
                             "ones are not seen)")
    return parser


def _fmt_range(values: list[float] | None, unit: str, scale: float = 1.0,
               digits: int = 3) -> str:
    if not values:
        return "not recorded"
    lo, hi = values[0] * scale, values[1] * scale
    return f"{lo:.{digits}f} {unit}" if lo == hi else f"{lo:.{digits}f} to {hi:.{digits}f} {unit}"


def format_info(info: dict) -> str:
    """The human-readable page of :func:`vass.video.recording.describe_recording`'s dict."""
    v = info["video"]
    lines = [f"file       {info['file']}",
             f"container  {info['container']}" + (f", created {info['creation_time']}"
                                                  if info.get("creation_time") else "")]
    codec = f"{v['codec']}" + (f" {v['profile']}" if v.get("profile") else "")
    lines.append(f"video      {codec}, {v['bit_depth']} bit {v['pixel_format']}, "
                 f"{v['width']}x{v['height']}, {v['fps']:.3f} fps ({v['fps_fraction']})"
                 if v.get("fps") else f"video      {codec}, {v['width']}x{v['height']}")
    duration = f"{v['duration_s']:.3f} s" if v.get("duration_s") else "unknown"
    lines.append(f"length     {duration}, {v['frames']} frames")
    chapters = info["chapters"]
    if len(chapters) > 1:
        lines.append(f"chapters   {len(chapters)}:")
        for c in chapters:
            lines.append(f"           {c['file']}  from {c['start_s']:.3f} s, {c['frames']} frames")
    else:
        lines.append("chapters   1 (a single file)")
    lines.append("streams")
    for s in info["streams"]:
        extra = f" {s['handler']}" if s.get("handler") else ""
        extra += f", timecode {s['timecode']}" if s.get("timecode") else ""
        lines.append(f"           #{s['index']} {s['type']} {s['codec'] or ''}{extra}")
    cam = info.get("camera")
    if cam is None:
        why = info.get("telemetry_error") or "no GoPro telemetry in the file"
        lines.append(f"camera     {why}")
    else:
        eis = {True: "on", False: "off", None: "not recorded"}[cam["stabilised"]]
        lines.append(f"camera     {cam['brand'] or ''} {cam['model'] or '?'}, firmware "
                     f"{cam['firmware'] or '?'}, lens mode {cam['lens_mode'] or '?'} "
                     f"(VFOV {cam['fov_code'] or '?'}), stabilisation {eis}")
        tel = info["telemetry"]
        lines.append(f"exposure   {_fmt_range(tel['exposure_s'], 'ms', 1000.0)} "
                     f"({tel['exposure_samples']} per-frame values)")
        lines.append(f"ISO        {_fmt_range(tel['iso'], '', 1.0, 0)}".rstrip())
        readout = (f"{1000 * tel['readout_s']:.3f} ms (SROT)" if tel["readout_s"]
                   else "not recorded (SROT is written from HERO7 on); the lens profile's or "
                        "calib.json's is used")
        lines.append(f"read-out   {readout}")
    auto = info["auto_camera"]
    lines.append(f"--camera auto  {auto['entry'] or 'none'} ({auto['reason']})")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    import json

    from vass.video.recording import describe_recording

    info = describe_recording(args.video, single_file=args.single_file)
    from vass.cli.cameras import print_lines

    if args.tags is not None:
        from vass.tags.commands import info_lines

        tag_lines = info_lines(args.video, args.tags or None)
        info["tags_first_frame"] = tag_lines
    print_lines([json.dumps(info, indent=1) if args.json else format_info(info)
                 + ("\n" + "\n".join(tag_lines) if args.tags is not None else "")])
    return 0
