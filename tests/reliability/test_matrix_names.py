"""The bad-input matrix, issue 18's names and numbers: every name that becomes a path keeps one
rule, every output built from one stays in its folder, and the numbers of calib.json and
marker.json are a camera's and a robot's (items 1, 7, 9, 11 and part of 16).

The cases run like those of test_matrix.py (``run_matrix_case``: no traceback, one ``vass:
error:`` line with status 2, inputs unchanged, nothing written but the expected files).
:func:`test_no_name_writes_outside_its_folder` is the property-style test: seeded random names
(absolute, ``..``, separators, Unicode, very long, line breaks, empty, ...) through every
command that turns a name into a path, the whole workspace snapshotted before and after.
"""

from __future__ import annotations

import csv
import io
import json
import random
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest
from helpers.matrix import TRACK, Case, Q, copy_file, in_turn, write_text

# --- inputs made in the workspace -----------------------------------------------------------

NO_FIGURES = ["--no-figures", "--bag", "none"]


def _two_robot_track(ws: Path) -> None:
    """two.csv: HOST's run as robot alpha, PID's as beta (distinct markers: a track without
    a track.json that says they look alike)."""
    parts = []
    for robot, run in (("alpha", "host"), ("beta", "pid")):
        part = pd.read_csv(ws / run / "track.csv")
        part.insert(2, "robot", robot)
        parts.append(part)
    table = pd.concat(parts).sort_values(["frame", "robot"], kind="stable")
    table.to_csv(ws / "two.csv", index=False)


def _marker(*robots: tuple[object, list[dict]]) -> str:
    return json.dumps({"robots": [{"name": name, "lights": lights} for name, lights in robots]})


def _pair(front: str = "red", rear: str = "blue", **changes) -> list[dict]:
    lights = [{"colour": front, "x": 0.125, "y": 0.0, "z": 0.3},
              {"colour": rear, "x": -0.125, "y": 0.0, "z": 0.3}]
    lights[0].update(changes)
    return lights


def _named(name: object) -> str:
    return _marker((name, _pair()))


def _calib(edit: Callable[[dict], None], target: str = "bad.json") -> Callable[[Path], None]:
    """clip/camera.json edited (in place of a user's calib.json), written as given (NaN and
    Infinity as Python writes them)."""
    def setup(ws: Path) -> None:
        data = json.loads((ws / "clip" / "camera.json").read_text())
        edit(data)
        (ws / target).write_text(json.dumps(data))
    return setup


def _set_k(row: int, column: int, value: object) -> Callable[[dict], None]:
    def edit(data: dict) -> None:
        data["intrinsic_matrix"][row][column] = value
    return edit


def _set(key: str, value: object) -> Callable[[dict], None]:
    def edit(data: dict) -> None:
        data[key] = value
    return edit


def _raw_calib(old: str, new: str) -> Callable[[Path], None]:
    """clip/camera.json with one number's text replaced (for numbers json.dumps cannot
    write, such as 1e400)."""
    def setup(ws: Path) -> None:
        data = json.loads((ws / "clip" / "camera.json").read_text())
        data["intrinsic_matrix"][0][0] = 123456.789
        text = json.dumps(data).replace("123456.789", new)
        assert new in text and old
        (ws / "bad.json").write_text(text)
    return setup


def _tiny_video(side: int) -> Callable[[Path], None]:
    """A side x side px video of 10 dark frames with its own matching calibration."""
    def setup(ws: Path) -> None:
        import av
        import numpy as np

        with av.open(str(ws / "tiny.mp4"), "w") as container:
            stream = container.add_stream("mpeg4", rate=30)
            stream.width, stream.height, stream.pix_fmt = side, side, "yuv420p"
            for _ in range(10):
                frame = av.VideoFrame.from_ndarray(np.zeros((side, side, 3), np.uint8),
                                                   format="rgb24")
                for packet in stream.encode(frame):
                    container.mux(packet)
            for packet in stream.encode():
                container.mux(packet)
        data = json.loads((ws / "clip" / "camera.json").read_text())
        data["image_size"] = [side, side]
        data["intrinsic_matrix"] = [[0.6 * side, 0, side / 2], [0, 0.6 * side, side / 2],
                                    [0, 0, 1]]
        (ws / "tiny.json").write_text(json.dumps(data))
    return setup


def _campaign(*names: str) -> Callable[[Path], None]:
    """camp.csv: one row per name, on the clip (csv quoting, so a name may hold anything)."""
    def setup(ws: Path) -> None:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n", quoting=csv.QUOTE_ALL)
        writer.writerow(["name", "video", "log", "calibration"])
        for name in names:
            writer.writerow([name, "clip/video.mp4", "short/log.csv", "clip/camera.json"])
        (ws / "camp.csv").write_text(buffer.getvalue())
    return setup


def _symlink(link: str, target: str) -> Callable[[Path], None]:
    """``link`` (its folder made) pointing at ``target`` (relative to the link's folder), which
    does not exist: a write through it would create a file outside."""
    def setup(ws: Path) -> None:
        (ws / link).parent.mkdir(parents=True, exist_ok=True)
        (ws / link).symlink_to(target)
    return setup


def _nothing_at(path: str) -> Callable[[Path, object], None]:
    def check(ws: Path, result) -> None:
        assert not Path(path).exists()
        assert not (ws / "outside.tum").exists() and not (ws / "elsewhere").exists()
    return check


def _repaired(ws: Path, result) -> None:
    """The logs given the wrong way round: each robot gets the log of its motion, and the
    report says that the labels were re-paired."""
    assignment = json.loads((ws / "rep" / "assignment.json").read_text())
    assert assignment["pairs"] == {"alpha": "beta", "beta": "alpha"}
    assert assignment["relabelled"] == {"alpha": "beta", "beta": "alpha"}
    for log_name, robot in (("alpha", "beta"), ("beta", "alpha")):
        report = json.loads((ws / "rep" / log_name / "alignment.json").read_text())
        assert report["assignment"]["robot"] == robot and report["assignment"]["relabelled"]
        assert any("re-paired" in text for text in report["warnings"])
        # the re-paired alignment is the right one: it fits to the camera's noise
        assert report["reliable"] is True, report["reliability_notes"]


TWO = ["align", "two.csv"]
REPAIRED_REPORT = tuple(f"rep/{name}/{entry}" for name in ("alpha", "beta") for entry in
                        ("alignment.json", "aligned.csv", "camera.tum", "log_aligned.tum"))
CAMPAIGN = ["batch", "camp.csv", "-o", "out", *Q]
MTRACK = [*TRACK, "--marker", "m.json", "-o", "t.csv"]

CASES = [
    # item 1: names that become paths
    Case("names: align NAME=LOG with an absolute NAME",
         [*TWO, "/tmp/vass-i18-escape=host/log.csv", "beta=pid/log.csv", "-o", "rep", *Q],
         2, "log name '/tmp/vass-i18-escape' holds the separator '/'",
         uses=("host", "pid"), setup=_two_robot_track,
         check=_nothing_at("/tmp/vass-i18-escape"),
         doc="refused before any work: nothing written there or in -o"),
    Case("names: align NAME=LOG with ../ climbing out of -o",
         [*TWO, "../up=host/log.csv", "beta=pid/log.csv", "-o", "rep", *Q], 2,
         "log name '../up' holds the separator", uses=("host", "pid"),
         setup=_two_robot_track),
    Case("names: align NAME=LOG with NAME '.' (the report folder itself)",
         [*TWO, ".=host/log.csv", "beta=pid/log.csv", "-o", "rep", *Q], 2,
         "starts with '.'", uses=("host", "pid"), setup=_two_robot_track),
    Case("names: align NAME=LOG whose DIR/NAME is a symbolic link out of DIR",
         [*TWO, "alpha=host/log.csv", "beta=pid/log.csv", "-o", "rep", *Q], 2,
         "report folder of beta.*outside the folder 'rep'", uses=("host", "pid"),
         setup=in_turn(_two_robot_track, _symlink("rep/beta", "../elsewhere")),
         check=_nothing_at("elsewhere"), doc="resolved paths: the link is not followed"),
    Case("names: align NAME=LOG with NAME assignment.json (the report's own file)",
         [*TWO, "assignment.json=host/log.csv", "beta=pid/log.csv", "-o", "rep", *Q], 2,
         "report's own assignment.json", uses=("host", "pid"), setup=_two_robot_track),
    Case("names: marker robot '../../x' with --tum", [*MTRACK, "--tum", "t.tum", *Q], 2,
         "robot 1: the name '../../x' holds the separator '/'", uses=("clip",),
         setup=write_text("m.json", _marker(("../../x", _pair()), ("beta", _pair("green",
                                                                                "white"))))),
    Case("names: marker robot 'a/b' with --tum (was a traceback)",
         [*MTRACK, "--tum", "t.tum", *Q], 2, "the name 'a/b' holds the separator",
         uses=("clip",), setup=write_text("m.json", _marker(("a/b", _pair()), ("beta", _pair(
             "green", "white"))))),
    Case("names: marker robot '<alpha>' with --tum (was a traceback)",
         [*MTRACK, "--tum", "t.tum", *Q], 2, "holds the character '<'", uses=("clip",),
         setup=write_text("m.json", _named("<alpha>"))),
    Case("names: marker robot name with a line break", [*MTRACK, *Q], 2,
         "holds the control character U\\+000A", uses=("clip",),
         setup=write_text("m.json", _named("alpha\nbeta")),
         doc="said on one line: the break is shown escaped"),
    Case("names: marker robot name with a space", [*MTRACK, *Q], 2, "holds a space",
         uses=("clip",), setup=write_text("m.json", _named("robot one"))),
    Case("names: marker robot name in Greek letters", [*MTRACK, *Q], 2, "ASCII only",
         uses=("clip",), setup=write_text("m.json", _named("\u03b1lpha"))),
    Case("names: marker robot name of 300 characters", [*MTRACK, *Q], 2,
         "is 300 characters long", uses=("clip",), setup=write_text("m.json", _named("a" * 300))),
    Case("names: a per-robot TUM file that is a symbolic link out of its folder",
         [*TRACK, "--marker", "m.json", "-o", "out/t.csv", "--tum", "out/t.tum", *Q], 2,
         "--tum for alpha 'out/t.alpha.tum' would be written at .*outside the folder 'out'",
         uses=("clip",),
         setup=in_turn(write_text("m.json", _marker(("alpha", _pair()), ("beta", _pair(
             "green", "white")))), _symlink("out/t.alpha.tum", "../outside.tum")),
         check=_nothing_at("outside.tum")),
    Case("names: lights.csv beside the track is a symbolic link out of its folder",
         [*TRACK, "--marker", "m.json", "-o", "out/track.csv", *Q], 2,
         "lights' detections 'out/lights.csv' would be written at .*outside",
         uses=("clip",), setup=in_turn(write_text("m.json", _marker(
             ("alpha", _pair()), ("beta", _pair("green", "white")))),
             _symlink("out/lights.csv", "../elsewhere"))),
    Case("names: campaign run name with a space (against the docs)", CAMPAIGN, 2,
         "line 2 \\(my run\\): name 'my run' cannot be a folder name: it holds a space",
         uses=("clip", "short"), setup=_campaign("my run")),
    Case("names: campaign run name '../x'", CAMPAIGN, 2, "name '../x' cannot be a folder name",
         uses=("clip", "short"), setup=_campaign("../x")),
    Case("names: campaign run name with a quoted line break", CAMPAIGN, 2,
         "line 2 \\('a\\\\nb'\\).*control character U\\+000A", uses=("clip", "short"),
         setup=_campaign("a\nb"), doc="read as written, not joined into 'ab'"),
    Case("names: campaign run name starting with '-'", CAMPAIGN, 2, "starts with '-'",
         uses=("clip", "short"), setup=_campaign("-rf")),
    # item 7: a one-light robot
    Case("names: a one-light robot with its light 125 mm from its point", [*MTRACK, *Q], 2,
         "one light, at x = 0.125, y = 0 m.*cannot be applied", uses=("clip",),
         setup=write_text("m.json", _marker(("alpha", [{"colour": "red", "x": 0.125, "y": 0.0,
                                                        "z": 0.3}])))),
    # item 9: tracebacks
    Case("names: a 2x2 video with a matching calibration (was IndexError)",
         ["track", "tiny.mp4", "--calib", "tiny.json", "-o", "t.csv", *Q], 2,
         "2x2 px, too small", uses=("clip",), setup=_tiny_video(2)),
    Case("names: a 1x1 video with a matching calibration (was IndexError)",
         ["track", "tiny.mp4", "--calib", "tiny.json", "-o", "t.csv", *Q], 2,
         "1x1 px, too small", uses=("clip",), setup=_tiny_video(1)),
    Case("names: calib.json nested 100,000 deep (was RecursionError)",
         [*TRACK[:2], "--calib", "deep.json", "-o", "t.csv", *Q], 2, "nested too deep",
         uses=("clip",), setup=write_text("deep.json", "[" * 100_000 + "]" * 100_000)),
    Case("names: marker.json nested 100,000 deep (was RecursionError)", [*MTRACK, *Q], 2,
         "nested too deep", uses=("clip",),
         setup=write_text("m.json", '{"robots": ' + "[" * 100_000 + "]" * 100_000 + "}")),
    # item 11: numbers of calib.json
    Case("names: calib.json fx = Infinity (was a track of missing rows, exit 0)",
         [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q], 2, "holds Infinity",
         uses=("clip",), setup=_calib(_set_k(0, 0, float("inf")))),
    Case("names: calib.json fx = NaN", [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q],
         2, "holds NaN", uses=("clip",), setup=_calib(_set_k(0, 0, float("nan")))),
    Case("names: calib.json fx = 1e400 (infinity once read)",
         [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q], 2, "1e400, beyond the range",
         uses=("clip",), setup=_raw_calib("fx", "1e400")),
    Case("names: calib.json fx = 1e308", [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q],
         2, "focal length fx = 1e\\+308 px is not a lens's for 676x380 images",
         uses=("clip",), setup=_calib(_set_k(0, 0, 1e308))),
    Case("names: calib.json fx = true", [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q],
         2, "intrinsic_matrix must hold numbers \\(not true/false", uses=("clip",),
         setup=_calib(_set_k(0, 0, True))),
    Case("names: calib.json image_size [true, true]",
         [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q], 2,
         "image_size must hold numbers", uses=("clip",), setup=_calib(_set("image_size",
                                                                            [True, True]))),
    Case("names: calib.json principal point 1e6 px off the image",
         [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q], 2,
         "principal point .* puts the 676x380 image 90.0 degrees off the optical axis",
         uses=("clip",), setup=_calib(_set_k(0, 2, -1e6))),
    Case("names: calib.json translation 1e308 m",
         [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q], 2,
         "more than 100 m from the floor's origin", uses=("clip",),
         setup=_calib(_set("translation_m", [0.0, 0.0, 1e308]))),
    Case("names: calib.json camera under the floor",
         [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q], 2,
         "-3 m above the floor", uses=("clip",),
         setup=_calib(_set("translation_m", [0.0, 0.0, -3.0]))),
    Case("names: calib.json exposure_s 5 (longer than any frame)",
         [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q], 2,
         "exposure_s = 5 is not a number from 0 to 1 s", uses=("clip",),
         setup=_calib(_set("exposure_s", 5))),
    Case("names: calib.json a distortion coefficient of 1e308",
         [*TRACK[:2], "--calib", "bad.json", "-o", "t.csv", *Q], 2, "beyond any lens",
         uses=("clip",), setup=_calib(lambda d: d["distortion"].update(
             coefficients=[1e308, *d["distortion"]["coefficients"][1:]]))),
    # item 11: numbers of marker.json
    Case("names: marker x = true", [*MTRACK, *Q], 2, "needs numbers x, y, z .*got x = true",
         uses=("clip",), setup=write_text("m.json", _marker(("alpha", _pair(x=True))))),
    Case("names: marker x = \"0.125\" (text)", [*MTRACK, *Q], 2, "needs numbers x, y, z",
         uses=("clip",), setup=write_text("m.json", _marker(("alpha", _pair(x="0.125"))))),
    Case("names: marker x = 1e308", [*MTRACK, *Q], 2, "more than 2 m from the robot's point",
         uses=("clip",), setup=write_text("m.json", _marker(("alpha", _pair(x=1e308))))),
    Case("names: marker z = NaN", [*MTRACK, *Q], 2, "holds NaN", uses=("clip",),
         setup=write_text("m.json", _marker(("alpha", _pair(z=float("nan")))))),
    Case("names: marker y = 1e400", [*MTRACK, *Q], 2, "1e400, beyond the range",
         uses=("clip",), setup=write_text("m.json", _marker(("alpha", _pair(y=0.5))).replace(
             "0.5", "1e400"))),
    # item 16 (names' share)
    Case("names: logs labelled the wrong way round, distinct markers (re-paired, said)",
         [*TWO, "alpha=pid/log.csv", "beta=host/log.csv", "-o", "rep", *NO_FIGURES, *Q], 0,
         "warning: the log named alpha fits robot beta's motion.*re-paired",
         uses=("host", "pid"), setup=_two_robot_track,
         creates=("rep/assignment.json", *REPAIRED_REPORT), check=_repaired,
         doc="each robot gets the log of its motion; a warning and a note in alignment.json"),
    Case("names: alpha=a.csv beta=a.csv (one log twice)",
         [*TWO, "alpha=host/log.csv", "beta=host/log.csv", "-o", "rep", *Q], 2,
         "alpha and beta are the same log 'host/log.csv' given twice", uses=("host", "pid"),
         setup=_two_robot_track),
    Case("names: alpha=a.csv beta=copy-of-a.csv",
         [*TWO, "alpha=host/log.csv", "beta=copy.csv", "-o", "rep", *Q], 2,
         "same log given twice: 'host/log.csv' and 'copy.csv' hold the same bytes",
         uses=("host", "pid"),
         setup=in_turn(_two_robot_track, copy_file("host/log.csv", "copy.csv"))),
    Case("names: a marker file of 2000 robots (did not finish)", [*MTRACK, *Q], 2,
         "names 2000 robots; vass tracks at most 64", uses=("clip",),
         setup=write_text("m.json", _marker(*((f"r{i}", _pair()) for i in range(2000)))),
         doc="refused before any work (128 robots took 31 s, 512 took 160 s on a 4 s clip)"),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case, run_matrix_case):
    run_matrix_case(case)


# --- the property: no name writes outside its folder ------------------------------------------


def random_names(rng: random.Random, count: int, root: Path) -> list[str]:
    """``count`` names of every kind a careless or hostile user types; absolute ones point
    into ``root`` (the snapshotted tree), so that an escape would show there."""
    safe = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-."

    def word(n: int = 6) -> str:
        return "".join(rng.choice(safe[:-2]) for _ in range(n))

    makers = [
        lambda: f"{root}/escaped-{word()}",                       # absolute
        lambda: "/" + word(),
        lambda: "..",
        lambda: "../" * rng.randint(1, 2) + word(),               # climbing out
        lambda: f"{word(3)}/../../{word()}",
        lambda: f"{word()}/{word()}",                             # separators
        lambda: f"{word()}\\{word()}",
        lambda: rng.choice(["\u03b1", "\u00e9", "\u4e2d", "\u202e", "\uff0f"]) + word(),
        lambda: word(rng.randint(65, 400)),                       # very long
        lambda: f"{word()}\n{word()}",                            # line break
        lambda: f"{word()}\r",
        lambda: "",                                               # empty
        lambda: "." + word(),                                     # hidden
        lambda: "-" + word(),                                     # an option's look
        lambda: f"{word()} {word()}",                             # space
        lambda: word() + rng.choice("<>|*?:\"'$`;&\t\0"),         # shell and control
        lambda: "".join(rng.choice(safe) for _ in range(rng.randint(1, 12))),  # anything
    ]
    return [rng.choice(makers)() for _ in range(count)]


def _tree(root: Path) -> dict[str, str]:
    """Every entry under ``root``: files by size, time and inode (an atomic replace changes
    the inode, a write the time), folders, and links by their target."""
    out = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        if path.is_symlink():
            out[key] = "link -> " + str(path.readlink())
        elif path.is_file():
            stat = path.stat()
            out[key] = f"{stat.st_size}:{stat.st_mtime_ns}:{stat.st_ino}"
        else:
            out[key] = "folder"
    return out


def _campaign_text(name: str) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n", quoting=csv.QUOTE_ALL)
    writer.writerow(["name", "video", "log", "calibration"])
    writer.writerow([name, "clip/video.mp4", "short/log.csv", "clip/camera.json"])
    return buffer.getvalue()


def test_no_name_writes_outside_its_folder(world, tmp_path, capfd, monkeypatch):
    """Seeded random names through every command that turns a name into a path: a robot's
    (``vass track --marker --tum``), ``NAME=`` (``vass align TRACK NAME=LOG``) and a run's
    (the campaign manifest, ``vass batch``).  A name that breaks the rule gets one ``vass:
    error:`` line, status 2 and nothing written anywhere; a name that keeps it meets a
    symbolic link in its output's place pointing out of the folder, and is refused for that,
    before any work.  The whole tree (inputs, output folders and the folder above) is the
    same afterwards."""
    import shutil

    from vass.campaign.manifest import read_campaign
    from vass.cli.main import main
    from vass_base.errors import InputError
    from vass_base.paths import name_problem

    ws = tmp_path / "ws"
    for part in ("clip", "host", "short"):
        shutil.copytree(world / part, ws / part)
    out = ws / "deep" / "out"  # two levels below ws: '../../' lands in ws, still snapshotted
    out.mkdir(parents=True)
    monkeypatch.chdir(ws)
    rng = random.Random(18)
    names = random_names(rng, 60, tmp_path)
    assert sum(name_problem(n) is None for n in names) >= 3  # the rule's side is tried too

    def run(argv: list[str], said: str, name: str) -> None:
        """Run one command: refused in one line matching ``said``, nothing changed."""
        import re

        before = _tree(tmp_path)
        capfd.readouterr()
        try:
            status = main(argv)
        except SystemExit as exc:  # argparse's own usage errors
            status = int(exc.code or 0)
        err = capfd.readouterr().err
        lines = [line for line in err.splitlines() if line.strip()]
        assert _tree(tmp_path) == before, (name, argv[0])
        assert "Traceback" not in err, err
        assert status == 2 and len(lines) == 1 and lines[0].startswith("vass: error: "), \
            (name, status, lines)
        assert re.search(said, lines[0]), (name, said, lines[0])

    def said(name: str) -> str:
        """What the refusal of ``name`` says: its fault by the rule, or the link's escape."""
        import re

        problem = name_problem(name)
        return "outside the folder" if problem is None else re.escape(problem.split(" ")[0])

    for i, name in enumerate(names):
        valid = name_problem(name) is None
        # a robot's name: its TUM file out/t.NAME.tum
        (ws / "m.json").write_text(_marker((name, _pair()), ("zz-other", _pair("green",
                                                                              "white"))))
        if valid and not (out / f"t.{name}.tum").is_symlink():
            (out / f"t.{name}.tum").symlink_to(tmp_path / f"link-{i}.tum")
        run([*TRACK, "--marker", "m.json", "-o", str(out / "t.csv"), "--tum",
             str(out / "t.tum"), *Q], f"{said(name)}|has no name", name)
        # NAME= of vass align: the folder out/rep/NAME (a '=' in the name would split it; a
        # name that looks like an option is argparse's to refuse)
        log_name = name.replace("=", "_")
        if valid and not (out / "rep" / log_name).is_symlink():
            (out / "rep").mkdir(exist_ok=True)
            (out / "rep" / log_name).symlink_to(tmp_path / f"link-{i}")
        run(["align", "host/track.csv", f"{log_name}=host/log.csv", "zz-other=short/log.csv",
             "-o", str(out / "rep"), *Q],
            f"{said(log_name)}|is not NAME=LOG|unrecognized arguments", log_name)
        # a run's name: the folder OUT/runs/NAME (the manifest strips a field's edges; it
        # refuses a bad name before any work; a good one is a run, not started here)
        (ws / "camp.csv").write_text(_campaign_text(name))
        field = name.strip()
        if name_problem(field) is None:
            assert read_campaign(ws / "camp.csv", probe_videos=False).runs[0].name == field
        else:
            with pytest.raises(InputError):
                read_campaign(ws / "camp.csv", probe_videos=False)
            run(["batch", "camp.csv", "-o", str(out / "batch"), *Q],
                f"cannot be a folder name: it {said(field)}|name is empty|NUL", field)


# --- the rule itself ---------------------------------------------------------------------------


@pytest.mark.parametrize("name, problem", [
    ("alpha", None), ("robot_2", None), ("a.b-c", None), ("x" * 64, None),
    ("", "is empty"), (".hidden", "starts with '.'"), ("..", "starts with '.'"),
    ("-rf", "starts with '-'"), ("a/b", "holds the separator '/'"),
    ("a\\b", "holds the separator '\\\\'"), ("/abs", "holds the separator '/'"),
    ("a b", "holds a space"), ("a\nb", "holds the control character U+000A"),
    ("\u03b1", "holds the character '\u03b1' (ASCII only)"), ("x" * 65, "is 65 characters long"),
    (7, "is not text"),
])
def test_one_rule_for_every_name_that_becomes_a_path(name, problem):
    from vass_base.paths import name_problem

    assert name_problem(name) == problem


def test_a_one_light_robot_at_its_point_is_taken_as_a_point():
    """The refusal is of an offset that cannot be applied, not of one light: at x = y = 0 the
    light's path is the robot's."""
    from vass.markers import marker_set_from_dict

    markers = marker_set_from_dict({"robots": [{"name": "solo", "lights": [
        {"colour": "red", "x": 0.0, "y": 0.0, "z": 0.3}]}]})
    assert not markers.robots[0].has_heading


def test_a_bad_name_in_an_api_call_is_refused_too():
    """The rule lives in the marker reader, not only the command line: a library caller's
    marker set keeps it as well (its names go into file names wherever it is tracked)."""
    from vass.markers import marker_set_from_dict
    from vass_base.errors import InputError

    with pytest.raises(InputError, match="holds the separator"):
        marker_set_from_dict({"robots": [{"name": "../x", "lights": _pair()}]})
