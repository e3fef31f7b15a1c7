"""Regression check of the trackers' tables: the same footage tracked before and after a change.

``save DIR`` tracks every case below and writes its tables (``CASE.track.csv``, and
``CASE.lights.csv`` for a marker track) with the full float precision, plus ``CASE.json`` (the
track's summary, and a digest of the action-shot trail where a recorder ran); ``compare DIR``
tracks them again with the code of the working tree and compares each table column by column:
exact equality, or the largest absolute difference of a numeric column (and the rows of a text
column that differ).  It prints one line per column that differs and a ``RESULT`` line per case
(``max_abs_diff``, 0 when identical); its exit status is 1 when anything differs.

Cases (the footage is made once into ``DIR/footage`` and reused):

- ``led-synthetic``: the tracking tests' default scene (the LED on a circle, a bright static
  light beside its path, a dim lamp, an occlusion; 640x360, 90 frames), with the action-shot
  recorder; ``led-interpolated``: the same with ``interpolate_gaps=8``;
- ``led-chunked``: the chunked tests' scene (the robot still for 1.5 s, the LED hidden in frames
  150-169, a static lamp, a per-frame exposure table; 320x180, 270 frames) tracked in chunks
  with seams at 30, 160 and 210 (in turn in this process, as a Dask worker runs each chunk:
  ``track_chunk``, then ``stitch``), and in one pass (``led-chunked-one-pass``);
- ``markers-two-robots``, ``markers-twins``: the marker tests' two robots with distinct
  markers on circles (one light hidden for a while), and identical markers passing each other;
- ``markers-fitted-calibration``, ``led-fitted-calibration``: the two robots and the LED with a
  calibration whose ``fit.rms_mm`` (1.7 mm) adds its error to every sigma;
- ``led-2.7k`` (not with ``--quick``): ``vass simulate`` (HOST) rendered at 2.7K for
  ``--seconds`` with the reflection, the second light and an occlusion, tracked by ``vass
  track`` with the true camera and an action shot;
- ``markers-2.7k`` (not with ``--quick``): ``vass simulate --scene two-robots`` rendered at
  2.7K for ``--seconds``, tracked by ``vass track --marker``.

Run::

    python benchmarks/track_regression.py save /tmp/before [--quick]
    python benchmarks/track_regression.py compare /tmp/before [--quick]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # the tests' clip helpers (helpers.synthetic, ...)


# -- footage ---------------------------------------------------------------------------------
def _led_clip(folder: Path) -> tuple[Path, Path]:
    from helpers.synthetic import Light, Scene, encode, render, static

    video, calib = folder / "led.mp4", folder / "led-calib.json"
    if not video.is_file():
        scene = Scene(frames=90, lights=[Light(static(420.0, 150.0), amplitude=150.0),
                                         Light(static(200.0, 100.0), amplitude=60.0)],
                      occluded=[(40, 46)], seed=3)
        frames, _ = render(scene)
        encode(frames, video, first_pts=30030, audio=True, data=True)
        scene.calibration.save(calib)
    return video, calib


def _chunk_clip(folder: Path) -> tuple[Path, Path, dict]:
    from helpers.synthetic import Light, Scene, camera, circle_path, encode, render, static

    video, calib = folder / "chunked.mp4", folder / "chunked-calib.json"
    exposure = folder / "chunked-exposure.csv"
    if not video.is_file():
        calibration = camera(width=320, height=180, focal=300.0)
        circle = circle_path(radius=0.3, speed=0.25)

        def path(t):
            return circle(np.maximum(np.asarray(t, dtype=float) - 1.5, 0.0))

        scene = Scene(calibration=calibration, path=path, frames=270, substeps=3, seed=11,
                      occluded=[(150, 170)], lights=[Light(static(60.0, 40.0), amplitude=160.0)])
        frames, _ = render(scene)
        encode(frames, video, gop=10)
        calibration.save(calib)
        rng = np.random.default_rng(2)
        pd.DataFrame({"frame": np.arange(270), "exposure_s": rng.uniform(0.004, 0.02, 270)}
                     ).to_csv(exposure, index=False)
    return video, calib, {"exposure_file": str(exposure), "threads": False}


def _marker_clips(folder: Path) -> dict[str, tuple[Path, Path, object]]:
    from helpers import synthetic
    from helpers.marker_clips import (
        MarkerClip,
        circle_pose,
        line_pose,
        render_clip,
        two_robot_marker,
    )

    calib = synthetic.camera(640, 360, focal=600.0)
    out = {}
    specs = {
        "two-robots": (two_robot_marker(), {
            "alpha": circle_pose((-0.7, 0.0), 0.4, 0.3, 0.0, 1.0),
            "beta": circle_pose((0.7, 0.0), 0.4, 0.3, np.pi, -1.0)},
            dict(frames=70, hidden={("alpha", 1): (30, 42)})),
        "twins": (two_robot_marker(alpha=("red", "blue"), beta=("red", "blue")), {
            "alpha": line_pose((-0.9, -0.15), 0.0, 0.6),
            "beta": line_pose((0.9, 0.15), np.pi, 0.6)}, dict(frames=90)),
    }
    for name, (marker, poses, extra) in specs.items():
        video = folder / f"markers-{name}.mp4"
        calib_path = folder / f"markers-{name}-calib.json"
        if not video.is_file():
            render_clip(MarkerClip(calib, marker, poses, **extra), video)
            calib.save(calib_path)
        out[name] = (video, calib_path, marker)
    return out


def rendered_footage(folder: Path, seconds: float) -> dict[str, Path]:
    from vass.cli.main import main

    led = folder / "host" / "render" / "video.mp4"
    if not led.is_file():
        assert main(["simulate", "--controller", "host", "-o", str(folder / "host" / "run"),
                     "--quiet"]) == 0
        assert main(["render", str(folder / "host" / "run"), "--duration", str(seconds),
                     "--reflection", "--second-light", "--occlude", "2.0:2.5", "-o", str(led),
                     "--quiet"]) == 0
    scene = folder / "scene" / "footage" / "video.mp4"
    if not scene.is_file():
        assert main(["simulate", "--scene", "two-robots", "--duration", str(seconds), "-o",
                     str(folder / "scene" / "scene"), "--quiet"]) == 0
        assert main(["render", str(folder / "scene" / "scene"), "-o", str(scene),
                     "--quiet"]) == 0
    return {"led": led, "scene": scene}


# -- tracking ---------------------------------------------------------------------------------
def _trail_digest(recorder) -> str | None:
    if recorder is None or recorder.trail is None:
        return None
    digest = hashlib.sha256(np.ascontiguousarray(recorder.trail).tobytes())
    for sample in recorder.samples:
        digest.update(f"{sample.index},{sample.u0},{sample.v0}".encode())
        digest.update(np.ascontiguousarray(sample.patch).tobytes())
    return digest.hexdigest()


def track_cases(folder: Path, quick: bool, seconds: float) -> dict[str, dict]:
    """Every case's tables: ``{case: {"track": DataFrame, "lights": DataFrame | None,
    "extra": dict}}``."""
    import dataclasses

    import vass
    from calib.calibration import Calibration
    from vass.actionshot import TrailRecorder
    from vass.tracking.chunked import ChunkOptions, plan_recording, stitch, track_chunk

    footage = folder / "footage"
    footage.mkdir(parents=True, exist_ok=True)
    out: dict[str, dict] = {}

    video, calib = _led_clip(footage)
    recorder = TrailRecorder(strobe_every=10)
    table = vass.track(video, calib, recorder=recorder).table
    out["led-synthetic"] = {"track": table, "lights": None,
                            "extra": {"summary": table.attrs["summary"],
                                      "trail": _trail_digest(recorder)}}
    table = vass.track(video, calib, interpolate_gaps=8).table
    out["led-interpolated"] = {"track": table, "lights": None,
                               "extra": {"summary": table.attrs["summary"]}}

    video, calib, options = _chunk_clip(footage)
    plan = plan_recording(video, chunks=ChunkOptions(chunk_seconds=3.0, warmup_seconds=4.0,
                                                     snapshot_seconds=0.5),
                          starts=(30, 160, 210))
    results = [track_chunk(video, calib, chunk, options) for chunk in plan.chunks]
    table = stitch(results, video, calib, options)
    out["led-chunked"] = {"track": table, "lights": None,
                          "extra": {"summary": table.attrs["summary"]}}
    table = vass.track(video, calib, **options).table
    out["led-chunked-one-pass"] = {"track": table, "lights": None,
                                   "extra": {"summary": table.attrs["summary"]}}

    for name, (video, calib, marker) in _marker_clips(footage).items():
        result = vass.track(video, calib, marker=marker)
        track, lights = result.table, result.lights
        out[f"markers-{name}"] = {"track": track, "lights": lights,
                                  "extra": {"summary": track.attrs["summary"]}}
    # A fitted calibration's error (fit.rms_mm) adds to every sigma: the LED's and the lights'.
    video, calib, marker = _marker_clips(footage)["two-robots"]
    fitted = dataclasses.replace(Calibration.load(calib), fit={"rms_mm": 1.7})
    result = vass.track(video, fitted, marker=marker)
    track, lights = result.table, result.lights
    out["markers-fitted-calibration"] = {"track": track, "lights": lights,
                                         "extra": {"summary": track.attrs["summary"]}}
    video, calib = _led_clip(footage)
    fitted = dataclasses.replace(Calibration.load(calib), fit={"rms_mm": 1.7})
    table = vass.track(video, fitted).table
    out["led-fitted-calibration"] = {"track": table, "lights": None,
                                     "extra": {"summary": table.attrs["summary"]}}

    if not quick:
        from vass.cli.main import main

        rendered = rendered_footage(footage, seconds)
        led = rendered["led"]
        work = folder / "work"
        work.mkdir(exist_ok=True)
        assert main(["track", str(led), "--calib", str(led.parent / "camera.json"), "-o",
                     str(work / "led.csv"), "--action-shot", str(work / "led-shot.png"),
                     "--quiet"]) == 0
        out["led-2.7k"] = {"track": pd.read_csv(work / "led.csv"), "lights": None,
                           "extra": {"summary": json.loads((work / "led.json").read_text())}}
        scene = rendered["scene"]
        marker = folder / "footage" / "scene" / "scene" / "marker.json"
        assert main(["track", str(scene), "--calib", str(scene.parent / "camera.json"),
                     "--marker", str(marker), "-o", str(work / "scene.csv"),
                     "--quiet"]) == 0
        out["markers-2.7k"] = {"track": pd.read_csv(work / "scene.csv"),
                               "lights": pd.read_csv(work / "scene.lights.csv"),
                               "extra": {"summary": json.loads(
                                   (work / "scene.json").read_text())}}
    return out


# -- saving and comparing --------------------------------------------------------------------
_VOLATILE = ("seconds", "video", "chapters", "path")  # wall times and temporary paths


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items() if k not in _VOLATILE}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def save(cases: dict[str, dict], folder: Path) -> None:
    for name, case in cases.items():
        case["track"].to_csv(folder / f"{name}.track.csv", index=False, float_format="%.17g")
        if case["lights"] is not None:
            case["lights"].to_csv(folder / f"{name}.lights.csv", index=False,
                                  float_format="%.17g")
        (folder / f"{name}.json").write_text(json.dumps(_clean(case["extra"]), indent=1,
                                                        sort_keys=True, default=str))
        print(f"saved {name}: {len(case['track'])} rows", flush=True)


def compare_tables(before: pd.DataFrame, after: pd.DataFrame, label: str) -> float:
    """Column by column; prints what differs, returns the largest absolute difference (inf for
    a changed text column, a missing column or another number of rows)."""
    worst = 0.0
    if len(before) != len(after):
        print(f"  {label}: {len(before)} rows before, {len(after)} after")
        return float("inf")
    for column in sorted(set(before.columns) | set(after.columns)):
        if column not in after.columns or column not in before.columns:
            print(f"  {label}: column {column} only {'before' if column in before else 'after'}")
            worst = float("inf")
            continue
        a, b = before[column], after[column]
        if pd.api.types.is_numeric_dtype(a) and pd.api.types.is_numeric_dtype(b):
            x, y = a.to_numpy(dtype=float), b.to_numpy(dtype=float)
            nan_differs = np.isnan(x) != np.isnan(y)
            both = ~np.isnan(x) & ~np.isnan(y)
            diff = float(np.max(np.abs(x[both] - y[both]))) if both.any() else 0.0
            if nan_differs.any():
                print(f"  {label}.{column}: {int(nan_differs.sum())} rows NaN on one side only")
                worst = float("inf")
            if diff > 0:
                print(f"  {label}.{column}: max abs difference {diff:.3g}")
            worst = max(worst, diff)
        else:
            differ = (a.fillna("").astype(str).to_numpy() != b.fillna("").astype(str).to_numpy())
            if differ.any():
                print(f"  {label}.{column}: {int(differ.sum())} rows differ "
                      f"(first at row {int(np.flatnonzero(differ)[0])})")
                worst = float("inf")
    return worst


def compare(cases: dict[str, dict], folder: Path) -> bool:
    same = True
    for name, case in cases.items():
        saved = folder / f"{name}.track.csv"
        if not saved.is_file():
            print(f"{name}: nothing saved in {folder}; skipped")
            continue
        # Read both back from CSV at full precision: the same dtypes on both sides.
        tmp = folder / f"{name}.now.track.csv"
        case["track"].to_csv(tmp, index=False, float_format="%.17g")
        worst = compare_tables(pd.read_csv(saved), pd.read_csv(tmp), f"{name} track")
        tmp.unlink()
        if case["lights"] is not None:
            tmp = folder / f"{name}.now.lights.csv"
            case["lights"].to_csv(tmp, index=False, float_format="%.17g")
            worst = max(worst, compare_tables(pd.read_csv(folder / f"{name}.lights.csv"),
                                              pd.read_csv(tmp), f"{name} lights"))
            tmp.unlink()
        before = json.loads((folder / f"{name}.json").read_text())
        now = json.loads(json.dumps(_clean(case["extra"]), sort_keys=True, default=str))
        for key in sorted(set(before) | set(now)):
            if key == "summary":
                for k in sorted(set(before[key]) | set(now[key])):
                    if before[key].get(k) != now[key].get(k):
                        print(f"  {name} summary.{k}: {before[key].get(k)!r} -> "
                              f"{now[key].get(k)!r}")
                        worst = float("inf")
            elif before.get(key) != now.get(key):
                print(f"  {name} {key}: differs")
                worst = float("inf")
        emit(f"track_regression.{name}.max_abs_diff", worst, "",
             what="largest difference of any column of the case's tables from the saved "
                  "ones (0: identical column by column)")
        same &= worst == 0
    return same


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("action", choices=("save", "compare"))
    parser.add_argument("folder", type=Path)
    parser.add_argument("--quick", action="store_true",
                        help="the synthetic clips only (no 2.7K render)")
    parser.add_argument("--seconds", type=float, default=4.0,
                        help="seconds of 2.7K footage rendered per case")
    args = parser.parse_args()
    args.folder.mkdir(parents=True, exist_ok=True)
    cases = track_cases(args.folder, args.quick, args.seconds)
    if args.action == "save":
        save(cases, args.folder)
        return 0
    same = compare(cases, args.folder)
    print("identical" if same else "DIFFERENT")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
