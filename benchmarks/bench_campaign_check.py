"""Benchmark of checking a large campaign file before anything starts (``vass batch``'s first
step, :func:`vass.campaign.manifest.read_campaign`).

Footage: a 1 s HOST run filmed by the synthetic GoPro at a quarter of 2.7K (676x380) with its
camera.json, rendered once into ``$VASS_BENCH_DIR`` (default ``/tmp/vass-bench-campaign``).
The campaign has ``$VASS_BENCH_ROWS`` rows (default 10,000), every one on that video, its log
and its calibration (a lab's repeated runs of one recording set), and its last row names a
log that does not exist: what a user sees is the one-line error about that row, after every
row was checked.

Printed: the rows, the seconds until the error (best of ``$VASS_BENCH_REPEATS``, default 2),
the number of times a video was opened and a calibration loaded, and the error's first 100
characters.  The load average is printed before and after (the machine is shared).

Run: ``.venv/bin/python benchmarks/bench_campaign_check.py``
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
BENCH_DIR = Path(os.environ.get("VASS_BENCH_DIR", "/tmp/vass-bench-campaign"))
ROWS = int(os.environ.get("VASS_BENCH_ROWS", "10000"))
REPEATS = int(os.environ.get("VASS_BENCH_REPEATS", "2"))


def footage() -> Path:
    """The rendered clip (made once)."""
    from vass.cli.main import main

    video = BENCH_DIR / "footage" / "video.mp4"
    if not video.is_file():
        assert main(["simulate", "--controller", "host", "--duration", "1", "-o",
                     str(BENCH_DIR / "run"), "--quiet"]) == 0
        assert main(["render", str(BENCH_DIR / "run"), "--scale", "4", "-o", str(video),
                     "--quiet"]) == 0
    return BENCH_DIR


def campaign(folder: Path, rows: int) -> Path:
    """``rows`` rows on the one clip, the last with a missing log."""
    lines = ["name,video,log,calibration,repetition"]
    for k in range(rows):
        log = "run/log.csv" if k < rows - 1 else "run/missing.csv"
        lines.append(f"r{k},footage/video.mp4,{log},footage/camera.json,{k}")
    path = folder / f"campaign-{rows}.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def counted(module: object, name: str, counts: dict[str, int]) -> None:
    """Count the calls of ``module.name``."""
    original = getattr(module, name)

    def wrapper(*args: object, **kwargs: object) -> object:
        counts[name] = counts.get(name, 0) + 1
        return original(*args, **kwargs)

    setattr(module, name, wrapper)


def main() -> None:
    import calib.calibration
    import vass.video
    from vass.campaign.manifest import read_campaign
    from vass_base.errors import InputError

    folder = footage()
    path = campaign(folder, ROWS)
    counts: dict[str, int] = {}
    counted(vass.video, "VideoSource", counts)
    counted(calib.calibration.Calibration, "load", counts)
    print(f"load average before: {os.getloadavg()[0]:.1f}")
    best, message = float("inf"), ""
    for _ in range(REPEATS):
        counts.clear()
        start = time.perf_counter()
        try:
            read_campaign(path)
        except InputError as exc:
            message = str(exc)
        best = min(best, time.perf_counter() - start)
    print(f"rows: {ROWS}")
    print(f"seconds until the one-line error: {best:.2f} (best of {REPEATS})")
    print(f"videos opened: {counts.get('VideoSource', 0)}, calibrations loaded: "
          f"{counts.get('load', 0)} (in the last repeat)")
    print(f"error: {message[:100]}...")
    emit("campaign_check_s", best, "s",
         what=f"vass batch's check of a {ROWS}-row campaign file until its one-line error "
              f"(videos opened: {counts.get('VideoSource', 0)})")
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
