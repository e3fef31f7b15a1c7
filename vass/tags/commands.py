"""The ``--tags`` branches of ``vass track``, ``vass calibrate`` and ``vass info``.

Kept here so that the commands' own modules only gain an option and a call.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from vass_base.errors import InputError

#: Options of ``vass track`` that belong to the LED route and do not apply with ``--tags``.
_LED_ONLY = {"marker": "--marker", "marker_height": "--marker-height",
             "action_shot": "--action-shot", "strobe": "--strobe", "log": "--log",
             "tum": "--tum", "exposure_file": "--exposure-file",
             "threshold": "--threshold", "stream": "--stream"}


def track_command(args: argparse.Namespace) -> int:
    """``vass track VIDEO --calib calib.json --tags tags.json -o track.csv``."""
    from calib.calibration import Calibration
    from vass.formats.track_csv import sidecar_path, write_track_csv, write_track_sidecar
    from vass.tags.tag_file import read_tag_file
    from vass.tags.tracker import tags_csv_path, track_tags, write_tags_csv
    from vass_base.atomic import check_writable_location
    from vass_base.paths import check_outputs

    for name, option in _LED_ONLY.items():
        if getattr(args, name, None) not in (None, False):
            raise InputError(f"{option} is for tracking lights; with --tags each tag's pose "
                             "comes from tags.json (leave out the one or the other)")
    if getattr(args, "workers", 1) > 1:
        raise InputError("--workers splits a single LED's recording; track tags in one pass")
    for value, role in ((args.video, "the video"), (args.calib, "--calib"),
                        (args.tags, "--tags")):
        if Path(value).is_dir():
            raise InputError(f"{role} {value!r} is a folder; give the file")
    tags = read_tag_file(args.tags)
    outputs = {"-o": args.output, "the track's description": sidecar_path(args.output),
               "the tags' detections": tags_csv_path(args.output)}
    check_outputs({"the video": args.video, "--calib": args.calib, "--tags": args.tags},
                  outputs)
    for value in outputs.values():
        check_writable_location(value)
    calibration = Calibration.load(args.calib)
    result = track_tags(args.video, calibration, tags, progress=not args.quiet,
                        max_frames=args.max_frames, single_file=args.single_file)
    write_track_csv(result.table, args.output)
    write_tags_csv(result.tags, tags_csv_path(args.output))
    write_track_sidecar(result.info, args.output)
    if not args.quiet:
        print(_summary_line(result, args.output))
    return 0


def _summary_line(result, output: str) -> str:
    import numpy as np

    table = result.table
    parts = []
    for robot, rows in table.groupby("robot", sort=False):
        ok = rows["flag"] == "ok"
        sigma = float(np.nanmedian(np.hypot(rows.loc[ok, "sigma_x"], rows.loc[ok, "sigma_y"]))
                      ) * 1e3 if ok.any() else float("nan")
        heading = float(np.nanmedian(rows.loc[ok, "sigma_theta"])) * 1e3 if ok.any() \
            else float("nan")
        parts.append(f"{robot} {int(ok.sum())} ok (median sigma {sigma:.2f} mm, "
                     f"{heading:.2f} mrad)")
    unnamed = result.info.get("unnamed_ids") or {}
    tail = (f"; ids not in the tags file ignored: {', '.join(unnamed)}" if unnamed else "")
    return (f"vass track: {table['frame'].nunique()} frames -> {output} (tags.csv beside it): "
            + "; ".join(parts) + tail)


def calibrate_command(args: argparse.Namespace) -> int:
    """``vass calibrate IMAGE_OR_VIDEO --tags tags.json -o calib.json``."""
    from vass.tags.calibrate import calibrate_from_tags_file

    outcome = calibrate_from_tags_file(args.source, args.tags, args.output,
                                       camera=args.camera, frame=args.frame,
                                       camera_height=args.camera_height,
                                       camera_height_sigma=args.camera_height_sigma,
                                       check_height=args.check_height,
                                       error_bound_mm=args.error_bound,
                                       refine=args.refine,
                                       spacing=getattr(args, "spacing", None),
                                       figure=None if args.no_plot else (args.plot or "auto"))
    stats = outcome.calibration.fit or {}
    for text in stats.get("warnings", []):
        print(f"vass: warning: {text}", file=sys.stderr)
    if not args.quiet:
        for line in outcome.lines:
            print(line)
    return 0


def info_lines(video: str, tags_path: str | None, *, frame: int = 0) -> list[str]:
    """Which tags frame ``frame`` of ``video`` shows (and which of them ``tags.json`` names)."""
    from vass.tags.detect import TagDetector
    from vass.tags.tag_file import read_tag_file
    from vass.video.source import VideoSource

    tags = read_tag_file(tags_path) if tags_path else None
    detector = TagDetector(tags.family if tags else "tag36h11")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with VideoSource(video) as source:
            luma = None
            for item in source.frames():
                if item.index >= frame:
                    luma = item.luma.copy()
                    break
    if luma is None:
        raise InputError(f"{video!r} has no frame {frame}")
    found = detector.detect(luma)
    by_id = tags.by_id() if tags else {}
    if not found:
        return [f"tags       none in frame {frame} (tag36h11)"]
    parts = []
    for det in sorted(found, key=lambda d: d.id):
        tag = by_id.get(det.id)
        role = ("" if tags is None else " not in the tags file" if tag is None
                else f" robot {tag.robot}" if tag.robot else " floor")
        trust = "" if det.trusted else " (bits uncertain)"
        parts.append(f"{det.id}{role}{trust}")
    lines = [f"tags       frame {frame}: {len(found)} tag36h11 tag(s): " + ", ".join(parts)]
    if tags is not None:
        missing = [str(t.id) for t in tags.tags if t.id not in {d.id for d in found}]
        if missing:
            lines.append(f"           named in the tags file but not seen: {', '.join(missing)}")
    return lines
