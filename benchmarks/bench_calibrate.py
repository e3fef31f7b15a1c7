"""Benchmark of the grid calibration (issue 4): speed, precision of the detector against other
methods, metric accuracy over the issue's set-ups, and what a lens unlike its profile does.

Every figure is printed with a ratio to a baseline measured in the same run:

- speed: one 2.7K frame calibrated (detection + fit) against the 3 s budget, and against
  OpenCV's sub-pixel corner refinement (``cv2.cornerSubPix``) of the same crossings;
- precision: RMS error of the intersections against the renderer's truth for the default
  detector (tape lines, edge pairs) and the alternatives (tape centroids, the crossing's blob,
  ``cv2.cornerSubPix``), as ratios to the default's;
- accuracy: to_floor's metric error on the floor and 0.3 m up, and the reprojection RMS, on the
  four set-ups of ``tests/grid_calibration``, as ratios to the issue's bounds;
- lens unlike its profile: a unit whose lens follows the HERO5 Linear 4:3 profile's distortion
  curve (the published profiles of the same lens disagree by ~3 px), calibrated from the 16:9
  profile, with the distortion trusted (held fixed) or refined under its prior.

Run: ``.venv/bin/python benchmarks/bench_calibrate.py [--quick]`` (renders seven 2.7K grids: ~2 min;
``--quick``: three).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from helpers.grid_setups import (  # noqa: E402
    GOPRO,
    LED_HEIGHT,
    lattice_floor_points,
    match_to_truth,
    setups,
)
from results import emit  # noqa: E402 - benchmarks/results.py: the RESULT lines

from calib import Camera, Pose  # noqa: E402
from calib.grid import FitConfig, GridDetectionConfig, calibrate_image, detect_grid  # noqa: E402
from calib.grid.accuracy import accuracy_against_camera  # noqa: E402
from calib.grid.image import as_gray  # noqa: E402
from calib.grid.intersections import crossing_peaks  # noqa: E402
from calib.profiles import BUILTIN_CAMERAS  # noqa: E402
from sim.render import GridScene, render_grid_image  # noqa: E402

BUDGET_S = 3.0
BOUNDS = {"floor_mm": 0.5, "plane_mm": 1.0, "reprojection_px": 0.3}


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(np.atleast_2d(values) ** 2, axis=-1))))


def _corner_subpix(image: np.ndarray, start: np.ndarray, tape_px: float) -> np.ndarray:
    gray = (as_gray(image) * 255).astype(np.float32)
    half = max(3, int(round(tape_px)))
    pts = start.astype(np.float32).reshape(-1, 1, 2).copy()
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    return cv2.cornerSubPix(gray, pts, (half, half), (-1, -1), criteria).reshape(-1, 2)


def bench_speed_and_precision(camera: Camera, scene: GridScene, image: np.ndarray) -> None:
    times = []
    for _ in range(3):
        start = time.perf_counter()
        result = calibrate_image(image, GOPRO, scene.spacing)
        times.append(time.perf_counter() - start)
    total = float(np.median(times))
    start = time.perf_counter()
    det = detect_grid(image, GOPRO)
    t_detect = time.perf_counter() - start
    coarse = det.uv + np.random.default_rng(0).normal(0, 1.0, det.uv.shape)  # ~1 px start
    start = time.perf_counter()
    subpix = _corner_subpix(image, coarse, det.tape_width_px)
    t_subpix = time.perf_counter() - start
    print("== speed (one 2704x1520 frame, median of 3)")
    print(f"  calibrate_image (detect + fit)  {total:6.2f} s   = {total / BUDGET_S:.2f} x the "
          f"{BUDGET_S:g} s budget")
    emit("calibrate_seconds", total, "s", baseline=BUDGET_S,
         what=f"calibration of one 2.7K grid frame (detect + fit) against the {BUDGET_S:g} s "
              "budget")
    print(f"  detection alone                 {t_detect:6.2f} s")
    print(f"  cv2.cornerSubPix of the same {len(det.uv)} crossings {t_subpix:6.3f} s  "
          f"(detection = {t_detect / max(t_subpix, 1e-9):.0f} x that)")

    _, truth_uv, matched = match_to_truth(det.indices, det.uv, camera, scene)
    centroid = detect_grid(image, GOPRO, GridDetectionConfig(centre_method="centroid"))
    _, truth_c, matched_c = match_to_truth(centroid.indices, centroid.uv, camera, scene)
    blob = crossing_peaks(as_gray(image), det.uv, det.tape_width_px, det.polarity)
    ok = np.all(np.isfinite(blob), axis=1) & matched
    base = _rms(det.uv[matched] - truth_uv[matched])
    rows = [("tape lines, edge pairs (default)", base, int(matched.sum())),
            ("tape lines, centroids", _rms(centroid.uv[matched_c] - truth_c[matched_c]),
             int(matched_c.sum())),
            ("crossing blob, quadratic peak", _rms(blob[ok] - truth_uv[ok]), int(ok.sum())),
            ("cv2.cornerSubPix", _rms(subpix[matched] - truth_uv[matched]),
             int(matched.sum()))]
    print("== precision of the intersections against the renderer's truth (default set-up)")
    for name, value, n in rows:
        print(f"  {name:34s} {value:7.4f} px RMS  ({n} points)  = {value / base:6.1f} x default")
    print(f"  fit: reprojection RMS {result.calibration.fit['rms_px']:.4f} px")
    emit("grid_crossings_px", base, "px", baseline=rows[3][1],
         what="grid intersections against the renderer's truth, RMS; baseline "
              "cv2.cornerSubPix on the same crossings")


def bench_accuracy(rendered: dict) -> None:
    print("== accuracy over the issue's set-ups (ratios to the issue's bounds: floor 0.5 mm, "
          "0.3 m plane 1 mm, reprojection 0.3 px)")
    print(f"  {'set-up':20s} {'height':>8s} {'floor mm':>9s} {'0.3 m mm':>9s} {'(pred)':>7s} "
          f"{'reproj px':>10s}   ratios floor/plane/reproj  warnings")
    worst = 0.0
    for name, (camera, scene, image) in rendered.items():
        for label, offset in (("none", None), ("+1 cm", 0.01), ("-1 cm", -0.01)):
            config = FitConfig() if offset is None else FitConfig(
                camera_height=camera.pose.height + offset)
            result = calibrate_image(image, GOPRO, scene.spacing, fit=config)
            acc = accuracy_against_camera(result.calibration, camera,
                                          lattice_floor_points(scene), LED_HEIGHT)
            fit = result.calibration.fit
            floor, plane = 1000 * acc.floor_rms, 1000 * acc.plane_rms
            print(f"  {name:20s} {label:>8s} {floor:9.4f} {plane:9.3f} "
                  f"{fit['predicted_error_mm']['plane_rms']:7.2f} {fit['rms_px']:10.4f}   "
                  f"{floor / BOUNDS['floor_mm']:.3f} / {plane / BOUNDS['plane_mm']:.2f} / "
                  f"{fit['rms_px'] / BOUNDS['reprojection_px']:.3f}   {len(fit['warnings'])}")
            worst = max(worst, plane) if offset is None else worst
    emit("calibrate_plane_mm_worst", worst, "mm", baseline=BOUNDS["plane_mm"],
         what=f"calibration error at the LED's 0.3 m plane, RMS, worst of {len(rendered)} "
              "set-ups without a measured height, against the 1 mm bound")


def bench_lens_unlike_profile() -> None:
    other = BUILTIN_CAMERAS["gopro-hero5-linear-2.7k-4by3"]
    unit = replace(GOPRO, fx=GOPRO.fx * 1.004, fy=GOPRO.fy * 1.004, distortion=other.distortion,
                   name="unit-with-4by3-curve")
    camera = Camera(unit, Pose.looking_down(3.0, np.radians(1.5), -2.0, np.radians(4.0),
                                            (-0.1, -0.1)))
    scene = GridScene(seed=9)
    image = render_grid_image(camera, scene)
    print("== a lens unlike its profile (16:9 profile, true lens on the 4:3 profile's curve)")
    print(f"  {'fit':38s} {'height':>7s} {'0.3 m mm':>9s} {'pred mm':>8s} {'reproj px':>10s}"
          "  ratio actual/predicted")
    for label, config in (
            ("distortion held (k2-k4 fixed)", FitConfig(refine=("fx", "fy", "cx", "cy", "k1"))),
            ("distortion under its prior (default)", FitConfig()),
            ("default + height measured -1 cm", FitConfig(camera_height=camera.pose.height
                                                          - 0.01))):
        result = calibrate_image(image, GOPRO, scene.spacing, fit=config)
        acc = accuracy_against_camera(result.calibration, camera, lattice_floor_points(scene),
                                      LED_HEIGHT)
        fit = result.calibration.fit
        pred = fit["predicted_error_mm"]["plane_rms"]
        plane = 1000 * acc.plane_rms
        print(f"  {label:38s} {result.fit.camera.pose.height:7.4f} {plane:9.3f} {pred:8.3f} "
              f"{fit['rms_px']:10.4f}  {plane / pred:6.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="the default and the hidden-30 set-ups only, no lens unlike its "
                             "profile (about a third of the time)")
    args = parser.parse_args()
    named = setups()
    if args.quick:
        named = {k: v for k, v in named.items() if k in ("default", "hidden-30")}
    rendered = {}
    start = time.perf_counter()
    for name, (camera, scene) in named.items():
        rendered[name] = (camera, scene, render_grid_image(camera, scene))
    print(f"(rendered {len(rendered)} set-ups in {time.perf_counter() - start:.0f} s)")
    bench_speed_and_precision(*rendered["default"])
    bench_accuracy(rendered)
    if not args.quick:
        bench_lens_unlike_profile()


if __name__ == "__main__":
    main()
