"""Benchmark of the lens database (issue 12): calibration on rendered Wide and Linear grids at
2.7K and 4K from database entries, against the issue's bounds and the built-in path.

For each case the true camera is a database entry at the video's size (for "4K profile at
2.7K" the HERO5 Wide profile calibrated at 3840x2160, scaled by ``--camera``'s rule), at the
default lab placement 3 m over the floor; the grid is rendered through it and calibrated by
the grid fit starting from the entry named, loaded at the image's size as ``vass calibrate
--camera ENTRY`` loads it (``calib.profiles.load_intrinsics(entry, size=...)``).  The
figures are the metric error of ``to_floor`` on the floor and at 0.3 m (RMS over the lattice
points, after the rigid fit that removes the floor frame's choice) and the reprojection RMS.

Baselines in the same run: the issue's bounds (0.1 mm on the floor, 0.6 mm at 0.3 m), and the
case that worked before the database (built-in HERO5 Linear 2.7K), as ratios.  Each case is
also fitted with the lens height measured to 5 mm (``--camera-height``): seen from straight
above, the focal length and the height trade off, worst for the narrow Linear view at 4K.

Run: ``.venv/bin/python benchmarks/bench_cameras.py`` (renders four grids, two at 4K: ~2 min).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.append(str(ROOT / "tests"))

from helpers.grid_setups import lattice_floor_points  # noqa: E402
from results import emit  # noqa: E402 - benchmarks/results.py: the RESULT lines

from calib.camera import Camera  # noqa: E402
from calib.grid import FitConfig, calibrate_image  # noqa: E402
from calib.grid.accuracy import accuracy_against_camera  # noqa: E402
from calib.profiles import load_intrinsics  # noqa: E402
from sim.render import GridScene, render_grid_image  # noqa: E402
from sim.render.placement import CameraPlacement  # noqa: E402

BOUNDS_MM = {"floor": 0.1, "plane": 0.6}
CASES = [
    # (label, entry named by --camera, video size)
    ("built-in Linear 2.7K (baseline)", "gopro-hero5-linear-2.7k", (2704, 1520)),
    ("Linear 2.7K entry", "gopro-hero5black-linear-2704x1520@29970-no-eis", (2704, 1520)),
    ("Linear 4K entry", "gopro-hero5black-linear-3840x2160@29970-no-eis", (3840, 2160)),
    ("Wide 4K profile at 2.7K", "gopro-hero5black-wide-3840x2160@29970-no-eis", (2704, 1520)),
    ("Wide 4K entry", "gopro-hero5black-wide-3840x2160@29970-no-eis", (3840, 2160)),
]


def run_case(entry: str, size: tuple[int, int]) -> dict:
    intrinsics = load_intrinsics(entry, size=size)
    camera = Camera(intrinsics, CameraPlacement().pose())
    scene = GridScene()
    image = render_grid_image(camera, scene)
    start = time.perf_counter()
    starting = load_intrinsics(entry, size=(image.shape[1], image.shape[0]))
    calibration = calibrate_image(image, starting, scene.spacing).calibration
    seconds = time.perf_counter() - start
    acc = accuracy_against_camera(calibration, camera, lattice_floor_points(scene), 0.3)
    # The same with the lens height measured to 5 mm (--camera-height, sigma 1 cm): a view
    # from straight above cannot separate focal length from height by itself.
    taped = FitConfig(camera_height=camera.pose.height + 0.005, camera_height_sigma=0.01)
    with_height = calibrate_image(image, starting, scene.spacing, fit=taped).calibration
    acc_h = accuracy_against_camera(with_height, camera, lattice_floor_points(scene), 0.3)
    return {"floor": 1e3 * acc.floor_rms, "plane": 1e3 * acc.plane_rms,
            "plane_h": 1e3 * acc_h.plane_rms, "floor_h": 1e3 * acc_h.floor_rms,
            "reprojection": calibration.fit["rms_px"], "seconds": seconds,
            "points": calibration.fit["n_points"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="the baseline and the Wide 4K profile at 2.7K only (no 4K render)")
    cases = CASES[::3] if parser.parse_args().quick else CASES
    results = {}
    for label, entry, size in cases:
        results[label] = run_case(entry, size)
        r = results[label]
        print(f"{label:32s} {size[0]}x{size[1]}: floor {r['floor']:.4f} mm, 0.3 m "
              f"{r['plane']:.3f} mm RMS, reprojection {r['reprojection']:.3f} px, "
              f"{r['points']} points, {r['seconds']:.1f} s; with --camera-height (5 mm off): "
              f"floor {r['floor_h']:.4f} mm, 0.3 m {r['plane_h']:.3f} mm", flush=True)
    base = results[CASES[0][0]]
    print("\n== against the issue's bounds and the built-in baseline")
    for label, r in results.items():
        print(f"{label:32s} floor {r['floor'] / BOUNDS_MM['floor']:.2f} x bound, "
              f"{r['floor'] / base['floor']:.2f} x baseline; 0.3 m "
              f"{r['plane'] / BOUNDS_MM['plane']:.2f} x bound, "
              f"{r['plane'] / base['plane']:.2f} x baseline; with --camera-height "
              f"{r['plane_h'] / BOUNDS_MM['plane']:.2f} x bound")
        emit(f"camera_plane_mm_{_slug(label)}", r["plane"], "mm", baseline=base["plane"],
             what=f"{label}: calibration error at 0.3 m, RMS, against the built-in Linear "
                  f"2.7K baseline (bound {BOUNDS_MM['plane']:g} mm)")


def _slug(label: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in label.split(" (")[0].lower()).strip("_")


if __name__ == "__main__":
    main()
