"""The bad-input matrix: what every command does with the mistakes a lab makes.

Each case runs one command and is checked for the rules every command keeps (no traceback,
every stderr line a ``vass:`` line, exactly one ``vass: error:`` line with exit status 2, inputs
byte-identical afterwards, no file written but the expected ones, no NaN in a JSON output) and
for its own outcome.  ``VASS_RELIABILITY_TABLE=rows.jsonl`` records each case's outcome;
``python tests/reliability/write_table.py rows.jsonl`` turns them into docs/reliability.md.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers.matrix import (
    ALIGN,
    CALIBRATE,
    MARKER,
    MARKER_CM,
    REPORT,
    TRACK,
    Case,
    Q,
    copy_file,
    edit_csv,
    full_disk,
    in_turn,
    read_report,
    reliable,
    write_text,
)

# --- inputs made in the workspace -----------------------------------------------------------


def _degrees(log: pd.DataFrame) -> pd.DataFrame:
    return log.assign(theta=np.degrees(log["theta"]))


def _beside_log(meta_text: str) -> Callable[[Path], None]:
    """host/log.csv in a folder with a meta.json another tool wrote."""
    def setup(ws: Path) -> None:
        (ws / "other").mkdir()
        (ws / "other" / "log.csv").write_bytes((ws / "host" / "log.csv").read_bytes())
        (ws / "other" / "meta.json").write_text(meta_text)
    return setup


def _mat_other_names(ws: Path) -> None:
    from scipy.io import savemat

    log = pd.read_csv(ws / "host" / "log.csv")
    savemat(ws / "odd.mat", {"time": log["t"].to_numpy(), "px": log["x"].to_numpy(),
                             "py": log["y"].to_numpy()})


def _semicolons(ws: Path) -> None:
    log = pd.read_csv(ws / "host" / "log.csv")
    log.to_csv(ws / "semicolon.csv", index=False, sep=";", decimal=",")


def _repeat_row(log: pd.DataFrame) -> pd.DataFrame:
    return pd.concat([log.iloc[:100], log.iloc[99:]], ignore_index=True)


def _text_in_x(track: pd.DataFrame) -> pd.DataFrame:
    track = track.astype({"x": object})
    track.loc[200, "x"] = "abc"
    return track


def _truncated_video(ws: Path) -> None:
    """The clip as a camera writes it (index first: "faststart"), cut off half-way."""
    import av

    with av.open(str(ws / "clip" / "video.mp4")) as source, \
            av.open(str(ws / "fast.mp4"), "w", options={"movflags": "faststart"}) as target:
        stream = target.add_stream_from_template(source.streams.video[0])
        for packet in source.demux(source.streams.video[0]):
            if packet.dts is None:
                continue
            packet.stream = stream
            target.mux(packet)
    data = (ws / "fast.mp4").read_bytes()
    (ws / "fast.mp4").unlink()
    (ws / "cut.mp4").write_bytes(data[: len(data) // 2])


def _calib_with_string_size(ws: Path) -> None:
    data = json.loads((ws / "clip" / "camera.json").read_text())
    data["image_size"] = "2704x1520"
    (ws / "camera_str.json").write_text(json.dumps(data))


# --- checks of what a case left --------------------------------------------------------------


def _degrees_aligns_as_radians(ws: Path, result) -> None:
    """Converted, the log aligns as the same log in radians does (to rounding: degrees and
    back lose ~1e-16 rad)."""
    from vass.alignment import align

    report = read_report(ws)
    right = align(ws / "host" / "track.csv", ws / "host" / "log.csv")
    assert report["reliable"] is True, report["reliability_notes"]
    assert abs(report["time_offset_s"] - right.time_offset_s) < 1e-6
    assert np.allclose(report["lever_arm_m"], right.lever_arm_m, atol=1e-6)
    assert abs(report["ate_rmse_m"] - right.ate_rmse_m) < 1e-6


def _short_run_rpe_is_null(ws: Path, result) -> None:
    report = read_report(ws)
    assert report["rpe_rmse_m"] is None


def _rosbag_opens_after_copy(ws: Path, result) -> None:
    import shutil

    from rosbags.highlevel import AnyReader

    names = sorted(p.name for p in (ws / "rep" / "camera_ground_truth").iterdir())
    assert names == ["camera_ground_truth.db3", "metadata.yaml"]
    shutil.copytree(ws / "rep" / "camera_ground_truth", ws / "copied_bag")
    with AnyReader([ws / "copied_bag"]) as reader:
        assert sum(1 for _ in reader.messages()) > 100
    shutil.rmtree(ws / "copied_bag")


def _frames_lost_counted(ws: Path, result) -> None:
    described = json.loads((ws / "cut.json").read_text())
    table = pd.read_csv(ws / "cut.csv")
    assert described["status"] == "frames_lost"
    assert described["frames_lost"] == described["frames_in_index"] - len(table) > 0


def _stale_figures_removed(ws: Path, result) -> None:
    left = sorted(p.name for p in (ws / "rep").iterdir())
    assert not [n for n in left if n.endswith(".png")], left
    assert "notes.txt" in left  # the user's own file in the folder is left alone


def _previous_report_intact(ws: Path, result) -> None:
    assert read_report(ws)["schema"] == "vass-alignment"


# --- the cases --------------------------------------------------------------------------------

CASES = [
    # track
    Case("track: a dark-room clip", [*TRACK, "-o", "t.csv", *Q], 0,
         creates=("t.csv", "t.json"), uses=("clip",)),
    Case("track: --max-speed inf", [*TRACK, "-o", "t.csv", "--max-speed", "inf", *Q], 2,
         "max.speed.*finite", uses=("clip",)),
    Case("track: --max-speed nan", [*TRACK, "-o", "t.csv", "--max-speed", "nan", *Q], 2,
         "max.speed", uses=("clip",)),
    Case("track: --max-speed 0", [*TRACK, "-o", "t.csv", "--max-speed", "0", *Q], 2,
         "max.speed", uses=("clip",)),
    Case("track: --max-speed 500 (km/h for m/s)", [*TRACK, "-o", "t.csv", "--max-speed", "500",
                                                   *Q], 2, "beyond any planar robot",
         uses=("clip",)),
    Case("track: --marker-height 30 (cm for m)", [*TRACK, "-o", "t.csv", "--marker-height", "30",
                                                  *Q], 2, "above the camera.*metres",
         uses=("clip",)),
    Case("track: --marker-height -0.3", [*TRACK, "-o", "t.csv", "--marker-height", "-0.3", *Q],
         2, "marker.height", uses=("clip",)),
    Case("track: --threshold nan", [*TRACK, "-o", "t.csv", "--threshold", "nan", *Q], 2,
         "threshold", uses=("clip",)),
    Case("track: --threshold 300 on 8-bit video", [*TRACK, "-o", "t.csv", "--threshold", "300",
                                                   *Q], 2, "above the video's white",
         uses=("clip",)),
    Case("track: --threshold -5", [*TRACK, "-o", "t.csv", "--threshold", "-5", *Q], 2,
         "threshold -5.0 is not a luma code", uses=("clip",)),
    Case("track: -o is the video", [*TRACK, "-o", "clip/video.mp4", *Q], 2,
         "is the video.*destroy an input", uses=("clip",)),
    Case("track: -o next to calib (track.json would be the calibration)",
         [*TRACK, "-o", "clip/camera.csv", *Q], 2,
         "(description.*is --calib|sidecar camera.json would overwrite the input)",
         uses=("clip",)),
    Case("track: --action-shot is the grid image under it",
         [*TRACK, "-o", "t.csv", "--action-shot", "clip/grid.png", *Q], 2,
         "background image.*destroy", uses=("clip",)),
    Case("track: --tum and -o the same file", [*TRACK, "-o", "t.csv", "--tum", "t.csv", *Q], 2,
         "both 't.csv'", uses=("clip",)),
    Case("track: --marker is not JSON", [*TRACK, "-o", "t.csv", "--marker", "m.json", *Q], 2,
         "not valid JSON", uses=("clip",), setup=write_text("m.json", "{robots: alpha\n")),
    Case("track: --marker lights at z = 30 (cm for m)",
         [*TRACK, "-o", "t.csv", "--marker", "m.json", *Q], 2, "is not a height",
         uses=("clip",), setup=write_text("m.json", MARKER_CM)),
    Case("track: --marker with --marker-height",
         [*TRACK, "-o", "t.csv", "--marker", "m.json", "--marker-height", "0.3", *Q], 2,
         "does not apply with --marker", uses=("clip",), setup=write_text("m.json", MARKER)),
    Case("track: --marker of a two-light robot on a one-LED clip",
         [*TRACK, "-o", "t.csv", "--marker", "m.json", *Q], 2,
         "no robot of the marker file was found", uses=("clip",),
         setup=write_text("m.json", MARKER)),
    Case("track: -o is the marker file", [*TRACK, "-o", "m.json", "--marker", "m.json", *Q], 2,
         uses=("clip",), setup=write_text("m.json", MARKER)),
    Case("track: the video does not exist", ["track", "none.mp4", "--calib", "clip/camera.json",
                                             "-o", "t.csv", *Q], 2, "does not exist",
         uses=("clip",)),
    Case("track: the video is a folder", ["track", "clip", "--calib", "clip/camera.json",
                                          "-o", "t.csv", *Q], 2, "folder", uses=("clip",)),
    Case("track: the video is a text file", ["track", "notes.mp4", "--calib",
                                             "clip/camera.json", "-o", "t.csv", *Q], 2,
         "cannot read 'notes.mp4' as a video", uses=("clip",),
         setup=write_text("notes.mp4", "not a video\n")),
    Case("track: the calibration does not exist", ["track", "clip/video.mp4", "--calib",
                                                   "none.json", "-o", "t.csv", *Q], 2,
         "does not exist", uses=("clip",)),
    Case("track: the calibration is not JSON", ["track", "clip/video.mp4", "--calib", "bad.json",
                                                "-o", "t.csv", *Q], 2, "not valid JSON",
         uses=("clip",), setup=write_text("bad.json", "{image_size: 2704x1520")),
    Case("track: image_size written as \"2704x1520\"", ["track", "clip/video.mp4", "--calib",
                                                        "camera_str.json", "-o", "t.csv", *Q],
         2, "676x380 but the camera .* is 2704x1520", uses=("clip",),
         setup=_calib_with_string_size),
    Case("track: a calibration of another resolution", ["track", "clip/video.mp4", "--calib",
                                                        "grid/camera.json", "-o", "t.csv", *Q],
         2, "676x380 but the camera", uses=("clip", "grid")),
    Case("track: --background missing (checked before tracking)",
         [*TRACK, "-o", "t.csv", "--action-shot", "shot.png", "--background", "none.png", *Q],
         2, "background image 'none.png' does not exist", uses=("clip",)),
    Case("track: --log missing (checked before tracking)",
         [*TRACK, "-o", "t.csv", "--action-shot", "shot.png", "--log", "none.csv", *Q], 2,
         "does not exist", uses=("clip",)),
    Case("track: --alignment not JSON (checked before tracking)",
         [*TRACK, "-o", "t.csv", "--action-shot", "shot.png", "--log", "short/log.csv",
          "--alignment", "bad.json", *Q], 2, "bad.json", uses=("clip", "short"),
         setup=write_text("bad.json", "{")),
    Case("track: --alignment without --log", [*TRACK, "-o", "t.csv", "--alignment", "a.json",
                                              *Q], 2, "give --log too", uses=("clip",)),
    Case("track: the lit grid as the video", ["track", "clip/grid.png", "--calib",
                                              "clip/camera.json", "-o", "t.csv", *Q], 2,
         "still image, not a video", uses=("clip",)),
    Case("track: a truncated recording (exit 3, frames lost counted)",
         ["track", "cut.mp4", "--calib", "clip/camera.json", "-o", "cut.csv", *Q], 3,
         "could not be decoded", creates=("cut.csv", "cut.json"), uses=("clip",),
         setup=_truncated_video, check=_frames_lost_counted),
    Case("track: --max-frames 0", [*TRACK, "-o", "t.csv", "--max-frames", "0", *Q], 2,
         "max.frames", uses=("clip",)),
    Case("track: a full disk while writing track.csv", [*TRACK, "-o", "t.csv", *Q], 2,
         "No space left on device", uses=("clip",),
         patch=full_disk("vass.formats.track_csv.atomic_path", "t.csv")),
    Case("track: the track of a clip where it was tracked before (re-run)",
         [*TRACK, "-o", "clip/track.csv", *Q], 0, replaces=("clip/track.csv", "clip/track.json"),
         uses=("clip",),
         doc="the earlier complete track is replaced by the new one, atomically"),
    # calibrate
    Case("calibrate: the photo is named calib.png (once the figure's default name)",
         ["calibrate", "calib.png", *Q], 0, uses=("grid",),
         setup=copy_file("grid/grid.png", "calib.png"),
         creates=("calib.json", "calib.residuals.png"),
         doc="the figure's default name cannot be the photo's"),
    Case("calibrate: grid.png -o grid.json", [*CALIBRATE, "-o", "grid/grid.json", *Q], 0,
         uses=("grid",), creates=("grid/grid.json", "grid/grid.residuals.png")),
    Case("calibrate: the photo is named as the figure would be",
         ["calibrate", "calib.residuals.png", *Q], 2,
         "diagnostic figure.*'calib.residuals.png' is the grid image", uses=("grid",),
         setup=copy_file("grid/grid.png", "calib.residuals.png")),
    Case("calibrate: -o is the grid image", [*CALIBRATE, "-o", "grid/grid.png", *Q], 2,
         "destroy an input", uses=("grid",)),
    Case("calibrate: --plot is -o", [*CALIBRATE, "-o", "c.json", "--plot", "c.json", *Q], 2,
         "both 'c.json'", uses=("grid",)),
    Case("calibrate: --plot is the grid image", [*CALIBRATE, "-o", "c.json", "--plot",
                                                 "grid/grid.png", *Q], 2, "destroy an input",
         uses=("grid",)),
    Case("calibrate: --check-height nan", [*CALIBRATE, "-o", "c.json", "--check-height", "nan",
                                           *Q], 2, "check.height", uses=("grid",)),
    Case("calibrate: --check-height -0.3", [*CALIBRATE, "-o", "c.json", "--check-height",
                                            "-0.3", *Q], 2, "check.height", uses=("grid",)),
    Case("calibrate: --camera-height nan", [*CALIBRATE, "-o", "c.json", "--camera-height",
                                            "nan", *Q], 2, "camera.height", uses=("grid",)),
    Case("calibrate: --spacing 0", [*CALIBRATE, "-o", "c.json", "--spacing", "0", *Q], 2,
         "spacing", uses=("grid",)),
    Case("calibrate: --origin 99,99 (20 m off the grid)", [*CALIBRATE, "-o", "c.json",
                                                           "--origin", "99,99", *Q], 2,
         "outside the detected grid", uses=("grid",)),
    Case("calibrate: a truncated PNG (libpng's own message kept out)",
         ["calibrate", "cut.png", "-o", "c.json", *Q], 2, "cannot read 'cut.png' as an image",
         uses=("grid",), setup=lambda ws: (ws / "cut.png").write_bytes(
             (ws / "grid" / "grid.png").read_bytes()[:200_000])),
    Case("calibrate: a text file named .png", ["calibrate", "text.png", "-o", "c.json", *Q], 2,
         "cannot read 'text.png' as an image", uses=("grid",), setup=write_text("text.png", "hi")),
    Case("calibrate: the image does not exist", ["calibrate", "none.png", "-o", "c.json", *Q],
         2, "does not exist", uses=()),
    Case("calibrate: a full disk while writing calib.json", [*CALIBRATE, "-o", "c.json",
                                                             "--no-plot", *Q], 2,
         "No space left", uses=("grid",),
         patch=full_disk("calib.calibration.write_json_atomic", "c.json")),
    Case("calibrate: the lit grid", [*CALIBRATE, "-o", "c.json", "--camera-height", "3.0", *Q],
         0, creates=("c.json", "c.residuals.png"), uses=("grid",)),
    # align
    Case("align: a run's track and its log", [*ALIGN, "-o", "rep", *Q], 0,
         creates=REPORT, check=reliable(True)),
    Case("align: theta in degrees (detected, converted)",
         ["align", "host/track.csv", "host/deg.csv", "--no-figures", "--bag", "none", "-o", "rep",
          *Q], 0, "heading theta is in degrees",
         setup=edit_csv("host/log.csv", "host/deg.csv", _degrees),
         creates=REPORT, check=_degrees_aligns_as_radians),
    Case("align: theta in degrees, --angle-units rad forced (unreliable)",
         ["align", "host/track.csv", "host/deg.csv", "--no-figures", "--bag", "none", "-o", "rep",
          "--angle-units", "rad", *Q], 0, "unreliable",
         setup=edit_csv("host/log.csv", "host/deg.csv", _degrees),
         creates=REPORT,
         check=reliable(False, "heading does not follow")),
    Case("align: LOG TRACK (arguments swapped)", ["align", "host/log.csv", "host/track.csv",
                                                  "-o", "rep", *Q], 2,
         "looks like a robot log.*vass align TRACK LOG"),
    Case("align: the log of another run of the same path (PID's log, HOST's video)",
         ["align", "host/track.csv", "pid/log.csv", "--no-figures", "--bag", "none", "-o",
          "rep", *Q], 0, "unreliable.*residual", uses=("host", "pid"),
         creates=REPORT,
         check=reliable(False, "times the camera's noise")),
    Case("align: --min-overlap 0", [*ALIGN, "-o", "rep", "--min-overlap", "0", *Q], 2,
         "at least 1 s"),
    Case("align: --min-overlap inf", [*ALIGN, "-o", "rep", "--min-overlap", "inf", *Q], 2,
         "at least 1 s"),
    Case("align: a log clock 1000x too short", ["align", "host/track.csv", "ks.csv", "-o",
                                                "rep", *Q], 2, "not in seconds",
         setup=edit_csv("host/log.csv", "ks.csv", lambda log: log.assign(t=log["t"] / 1000))),
    Case("align: an invalid meta.json beside the log (not named by the user)",
         ["align", "host/track.csv", "other/log.csv", "--no-figures", "--bag", "none", "-o",
          "rep", *Q], 0, "ignored 'other/meta.json'", setup=_beside_log("{ not json"),
         creates=REPORT),
    Case("align: meta.json beside the log with phases of another shape",
         ["align", "host/track.csv", "other/log.csv", "--no-figures", "--bag", "none", "-o",
          "rep", *Q], 0, "ignored 'other/meta.json'",
         setup=_beside_log('{"phases": {"cycle": [0, 10]}, "model": "p3at"}'),
         creates=REPORT),
    Case("align: --meta names an invalid file", [*ALIGN, "-o", "rep", "--meta", "bad.json",
                                                 *Q], 2, "not valid JSON",
         setup=write_text("bad.json", "{")),
    Case("align: the track is a folder", ["align", "host", "host/log.csv", "-o", "rep", *Q], 2,
         "is a folder"),
    Case("align: the track is a partial (interrupted) track",
         ["align", "host/track.partial.csv", "host/log.csv", "-o", "rep", *Q], 2,
         "partial result of an interrupted",
         setup=copy_file("host/track.csv", "host/track.partial.csv")),
    Case("align: a track whose track.json says it is partial",
         ["align", "host/track.csv", "host/log.csv", "-o", "rep", *Q], 2,
         "partial result of an interrupted",
         setup=write_text("host/track.json", '{"schema": "vass-track", "status": "partial"}')),
    Case("align: a text file named .mat", ["align", "host/track.csv", "fake.mat", "-o", "rep",
                                           *Q], 2, "not a readable MAT file",
         setup=write_text("fake.mat", "t,x,y\n" * 500)),
    Case("align: a MAT file with other variable names", ["align", "host/track.csv", "odd.mat",
                                                         "-o", "rep", *Q], 2,
         "holds the vectors px, py, time.*--columns", setup=_mat_other_names),
    Case("align: --lever-arm nan 0", [*ALIGN, "-o", "rep", "--lever-arm", "nan", "0", *Q], 2,
         "lever.arm"),
    Case("align: --odometry-point-offset nan", [*ALIGN, "-o", "rep", "--odometry-point-offset",
                                                "nan", *Q], 2, "odometry.point.offset"),
    Case("align: a 3 s run, shorter than the RPE window (RPE null)",
         ["align", "short/track.csv", "short/log.csv", "--no-figures", "--bag", "none", "-o",
          "rep", "--time-offset", "2.345"], 0, creates=REPORT,
         uses=("short",), check=_short_run_rpe_is_null),
    Case("align: -o holds the log under a report name", ["align", "host/track.csv",
                                                         "rep/aligned.csv", "-o", "rep", *Q],
         2, "report's aligned.csv.*is the log", setup=copy_file("host/log.csv", "rep/aligned.csv")),
    Case("align: a re-run with --no-figures removes the old figures",
         [*ALIGN, "-o", "rep", *Q], 0,
         setup=in_turn(write_text("rep/xy.png", "old"), write_text("rep/errors.png", "old"),
                     write_text("rep/notes.txt", "mine")),
         replaces=("rep/xy.png", "rep/errors.png"),
         creates=REPORT, check=_stale_figures_removed,
         doc="report folder replaced whole; the user's own notes.txt kept"),
    Case("align: a full disk while writing the report", [*ALIGN, "-o", "rep", *Q], 2,
         "No space left", patch=full_disk("vass.formats.write_aligned_csv", "aligned.csv"),
         doc="no folder at all: nothing half-written"),
    Case("align: a full disk over an earlier report", [*ALIGN, "-o", "old", *Q], 2,
         "No space left", patch=full_disk("vass.formats.write_aligned_csv", "aligned.csv"),
         setup=write_text("old/alignment.json", '{"schema": "vass-alignment"}'),
         check=lambda ws, r: json.loads((ws / "old" / "alignment.json").read_text()),
         doc="the earlier report is left as it was"),
    Case("align: the ROS 2 bag keeps its name when copied",
         ["align", "host/track.csv", "host/log.csv", "--no-figures", "-o", "rep", *Q], 0,
         creates=(*REPORT, "rep/camera_ground_truth/camera_ground_truth.db3",
                  "rep/camera_ground_truth/metadata.yaml"), check=_rosbag_opens_after_copy),
    Case("align: a track whose x column holds text",
         ["align", "bad_track.csv", "host/log.csv", "-o", "rep", *Q], 2,
         "column x holds text \\('abc' in row 202\\)",
         setup=edit_csv("host/track.csv", "bad_track.csv", _text_in_x)),
    Case("align: a log with a repeated time", ["align", "host/track.csv", "rep_t.csv", "-o",
                                               "rep", *Q], 2, "duplicate times.*remove",
         setup=edit_csv("host/log.csv", "rep_t.csv", _repeat_row)),
    Case("align: a semicolon CSV with decimal commas (read as such)",
         ["align", "host/track.csv", "semicolon.csv", "--no-figures", "--bag", "none", "-o",
          "rep", *Q], 0, setup=_semicolons,
         creates=REPORT, check=reliable(True)),
    Case("align: --units mm on a log in metres", [*ALIGN, "-o", "rep", "--units", "mm", *Q], 2,
         "in metres already"),
    Case("align: a log with no pose topic in the bag", ["align", "host/track.csv", "strings",
                                                        "-o", "rep", *Q], 2,
         "no pose topic.*/chatter \\(std_msgs/msg/String\\)",
         setup=lambda ws: _string_bag(ws / "strings")),
    # simulate and render
    Case("simulate: --gain lam=3 for PID (ST's gain)", ["simulate", "--controller", "pid",
                                                        "--gain", "lam=3", "-o", "run", *Q], 2,
         "PID has no gain lam \\(ST's\\)", uses=(), doc="no run folder left"),
    Case("simulate: --gain foo=1", ["simulate", "--controller", "host", "--gain", "foo=1", "-o",
                                    "run", *Q], 2, "HOST has no gain foo", uses=()),
    Case("simulate: --gain ki=nan", ["simulate", "--controller", "host", "--gain", "ki=nan",
                                     "-o", "run", *Q], 2, "NAME=NUMBER", uses=()),
    Case("simulate: --duration 0", ["simulate", "--controller", "host", "--duration", "0", "-o",
                                    "run", *Q], 2, "duration", uses=()),
    Case("render: -o beside its own --camera file (camera.json would be overwritten)",
         ["render", "short", "-o", "clip/video.mp4", "--camera", "clip/camera.json", *Q], 2,
         "camera.json written beside the video.*is --camera", uses=("short", "clip")),
    Case("render: the run folder does not exist", ["render", "none", "-o", "v.mp4", *Q], 2,
         "does not exist", uses=()),
]


def _string_bag(path: Path) -> None:
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    String = store.types["std_msgs/msg/String"]
    with Writer(path, version=9) as writer:
        conn = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        for i in range(20):
            writer.write(conn, i * 10_000_000, store.serialize_cdr(String(data=f"hello {i}"),
                                                                   "std_msgs/msg/String"))


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case, run_matrix_case):
    run_matrix_case(case)


def test_the_matrix_has_sixty_cases_or_more():
    assert len(CASES) >= 60  # and test_processes.py: three stop signals, start-up, progress
