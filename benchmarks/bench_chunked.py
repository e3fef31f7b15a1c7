"""Benchmark of one long recording tracked in chunks on 2 Dask workers against one pass.

Footage: a 60 s HOST run of the paper's scenario filmed by the synthetic GoPro at half of 2.7K
(1352x760, about 1,870 frames; the renderer's defaults otherwise: a key frame every 15 frames),
calibrated by the renderer's true camera.json.  Rendered once into ``$VASS_BENCH_DIR``
(default ``/tmp/vass-bench-chunked``) and reused.

Printed, in the same run, each timed ``$VASS_BENCH_REPEATS`` times (default 2, the best kept):

1. one pass: :func:`vass.track` in this process with one decoder thread (as a campaign worker
   tracks);
2. chunked: :func:`vass.tracking.chunked.track_chunked` on an embedded cluster of 2
   single-threaded workers (started before the clock, as ``vass batch`` has it running for the
   whole campaign), chunks of ``$VASS_BENCH_CHUNK_S`` s (default 32: two chunks, one per
   worker) with the default 10 s warm-up (on this short clip +16 % of the frames decoded twice;
   on an hour in 10-minute chunks, +1.7 %);
3. the wall-time ratio, the frames decoded twice (warm-ups, repairs), whether the stitched
   track equals the one pass (flags identical, values within 1e-9) and how the seams joined.

The machine is shared (2 cores, other engineers' jobs): the load average is printed before and
after; a ratio near 1 under load says the other jobs had the second core, not that chunks are
slow.

Run: ``.venv/bin/python benchmarks/bench_chunked.py [--quick]`` (``--quick``: each timing once)
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
BENCH_DIR = Path(os.environ.get("VASS_BENCH_DIR", "/tmp/vass-bench-chunked"))
REPEATS = int(os.environ.get("VASS_BENCH_REPEATS", "2"))
CHUNK_S = float(os.environ.get("VASS_BENCH_CHUNK_S", "32"))
SECONDS = 60


def film(folder: Path) -> Path:
    """Simulate and render the run (skipped when already there); the video's path."""
    video = folder / "footage" / "video.mp4"
    if (folder / "footage" / "render.json").is_file():
        return video
    vass = [sys.executable, "-m", "vass.cli.main"]
    subprocess.run([*vass, "simulate", "--controller", "host", "--duration", str(SECONDS),
                    "-o", str(folder / "run"), "--quiet"], check=True)
    subprocess.run([*vass, "render", str(folder / "run"), "--scale", "2", "-o", str(video),
                    "--quiet"], check=True)
    return video


def best_of(repeats: int, function):
    """(smallest wall time in s, the last result)."""
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def same_track(one, chunks) -> bool:
    if len(one) != len(chunks) or not (one["flag"].to_numpy() == chunks["flag"].to_numpy()).all():
        return False
    return all(np.allclose(one[c], chunks[c], rtol=0, atol=1e-9, equal_nan=True)
               for c in ("t", "u", "v", "x", "y", "sigma_x", "sigma_y"))


def main() -> None:
    import argparse

    global REPEATS
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="each timing once")
    if parser.parse_args().quick:
        REPEATS = 1
    sys.path.insert(0, str(ROOT))
    from vass.campaign.engine import dask_client
    from vass.tracking.chunked import ChunkOptions, plan_recording, stitch, track_chunk
    from vass.tracking.track_video import track

    video = film(BENCH_DIR)
    calib = video.parent / "camera.json"
    chunks = ChunkOptions(chunk_seconds=CHUNK_S)
    plan = plan_recording(video, chunks=chunks)
    print(f"footage: {video} ({plan.frames} frames, {plan.key_frames} key frames), "
          f"{len(plan.chunks)} chunks of <= {CHUNK_S:g} s, warm-up {chunks.warmup_seconds:g} s")
    print(f"load average before: {os.getloadavg()}")
    one_s, one = best_of(REPEATS, lambda: track(video, calib, threads=False).table)
    print(f"one pass, one decoder thread:      {one_s:7.2f} s  "
          f"({plan.frames / one_s:6.1f} frames/s)")
    phases: dict[str, float] = {}

    def chunked(client):
        # What track_chunked does, with its three phases timed.
        options = {"threads": False}
        start = time.perf_counter()
        plan = plan_recording(video, chunks=chunks)
        planned = time.perf_counter()
        futures = client.map(track_chunk, [str(video)] * len(plan.chunks),
                             [str(calib)] * len(plan.chunks), plan.chunks,
                             [options] * len(plan.chunks), pure=False)
        results = client.gather(futures)
        tracked = time.perf_counter()
        table = stitch(results, video, calib, options)
        phases.update(plan=planned - start, chunks=tracked - planned,
                      stitch=time.perf_counter() - tracked)
        return table

    with dask_client(None, 2) as client:
        client.run(lambda: None)  # workers up before the clock
        chunk_s, table = best_of(REPEATS, lambda: chunked(client))
    summary = table.attrs["summary"]
    decoded = sum(c["end"] - c["warmup_start"] for c in summary["chunks"])
    repaired = sum(s["repaired_frames"] for s in summary["seams"])
    print(f"chunked on 2 workers:              {chunk_s:7.2f} s  "
          f"({plan.frames / chunk_s:6.1f} frames/s)")
    print(f"  of which: key frames listed {phases['plan']:.2f} s, chunk tasks "
          f"{phases['chunks']:.2f} s, stitching {phases['stitch']:.2f} s (last repeat)")
    print(f"speed-up (one pass / chunked):     {one_s / chunk_s:7.2f} x")
    print(f"frames decoded by the chunks:      {decoded} of {plan.frames} "
          f"(+{100 * (decoded - plan.frames) / plan.frames:.1f} % warm-up), "
          f"{repaired} re-tracked at seams")
    times = ", ".join(f"{c['seconds']:.1f}" for c in summary["chunks"])
    print(f"chunk task times (s):              {times}")
    print(f"seams: {summary['seams']}")
    worst = max(float(np.nanmax(np.abs(one[c].to_numpy() - table[c].to_numpy())))
                for c in ("t", "u", "v", "x", "y", "sigma_x", "sigma_y"))
    print(f"stitched track equals one pass:    {same_track(one, table)} "
          f"(largest difference {worst:.3g})")
    emit("chunked_2_workers_vs_one_pass", one_s / chunk_s, "x", baseline=one_s,
         ratio=one_s / chunk_s,
         what=f"a 60 s recording tracked in chunks on 2 single-threaded workers, speed "
              f"against one single-threaded pass (baseline, s); stitched track equals the "
              f"one pass: {same_track(one, table)}")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
