"""Per-frame cost of the frame step (:class:`vass.tracking.frame_loop.FrameStep`): the single LED
against a marker file's two robots (four lights), on the renderer's 2.7K footage.

The frames are decoded into memory first, so the figures are the step's own work (levels,
windowed search, centres, colour, association), one thread, measured as process time; a bare
decode of the same file (luma and chroma planes taken, nothing else) is timed in the same run as
the baseline.  Each figure is the median of ``--repeats`` passes, the decode alternating with
the steps so that a change of the machine's load hits all of them.

Footage: ``benchmarks/track_regression.py``'s renders (HOST with a reflection, a second light
and an occlusion; ``vass simulate --scene two-robots``), made into ``--folder`` when absent.

Run: ``python benchmarks/bench_frame_step.py [--folder DIR] [--seconds 4] [--repeats 3]
[--quick]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from results import emit  # benchmarks/results.py: the RESULT lines
from track_regression import rendered_footage

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


class _Timed:
    """A step timed frame by frame (process time), frames searched whole kept apart."""

    def __init__(self, step) -> None:
        self.step, self.windowed, self.whole = step, [], []

    def __call__(self, frame):
        before = self.step.counts["full_frame_searches"]
        begin = time.process_time()
        result = self.step(frame)
        spent = time.process_time() - begin
        (self.whole if self.step.counts["full_frame_searches"] > before
         else self.windowed).append(spent)
        return result

    def figures(self) -> tuple[float, float, int]:
        """ms per frame over all frames, ms per frame searched in windows only, and the number
        of frames searched whole."""
        every = self.windowed + self.whole
        return (1e3 * sum(every) / len(every),
                1e3 * sum(self.windowed) / max(len(self.windowed), 1), len(self.whole))


class _InMemory:
    """A frame source over frames decoded beforehand."""

    def __init__(self, info, frames) -> None:
        self.info, self._frames = info, frames

    def frames(self):
        return iter(self._frames)


def _decoded(video: Path, chroma: bool):
    from vass.video import LumaFrame, VideoSource

    kept = []
    with VideoSource(video, threads=False) as source:
        info = source.info
        for frame in source.frames():
            planes = tuple(c.copy() for c in frame.chroma) if chroma and frame.chroma else None
            kept.append(LumaFrame(frame.index, frame.time, frame.luma.copy(), planes))
    return info, kept


def _decode_ms(video: Path) -> float:
    """Process time per frame of a bare decode (one thread), its planes touched."""
    from vass.video import VideoSource

    begin, n = time.process_time(), 0
    with VideoSource(video, threads=False) as source:
        for frame in source.frames():
            _ = frame.luma[0, 0]
            n += 1
    return 1e3 * (time.process_time() - begin) / max(n, 1)


def _led_ms(video: Path, frames) -> tuple[float, float, int]:
    from calib.calibration import Calibration
    from vass.tracking.frame_loop import run_frame_loop
    from vass.tracking.frame_timing import resolve_timing
    from vass.tracking.metric import scale_px_per_m
    from vass.tracking.track_led import LedRows, led_step
    from vass.tracking.track_video import TrackOptions
    from vass.tracking.tracker import LedTracker

    info, kept = frames
    calib = Calibration.load(video.parent / "camera.json")
    opts = TrackOptions()
    tracker = LedTracker(opts.tracker, scale_px_per_m(calib, opts.marker_height),
                         (info.width, info.height))
    step = led_step(info, resolve_timing(calib, video), opts, tracker, LedRows())
    timed = _Timed(step)
    run_frame_loop(_InMemory(info, kept), timed)
    return timed.figures()


def _marker_ms(video: Path, marker: Path, frames) -> tuple[float, float, int]:
    from calib.calibration import Calibration
    from vass.markers import read_marker_file
    from vass.tracking.frame_loop import run_frame_loop
    from vass.tracking.frame_timing import resolve_timing
    from vass.tracking.marker_tracker import MarkerTracker
    from vass.tracking.metric import scale_px_per_m
    from vass.tracking.track_markers import MarkerRows, marker_step
    from vass.tracking.track_video import TrackOptions

    info, kept = frames
    calib = Calibration.load(video.parent / "camera.json")
    markers = read_marker_file(marker)
    opts = TrackOptions(marker=markers)
    height = float(np.mean([light.z for robot in markers.robots for light in robot.lights]))
    tracker = MarkerTracker(markers, calib, opts.tracker, opts.marker_tracker,
                            scale_px_per_m(calib, height), (info.width, info.height))
    step = marker_step(info, resolve_timing(calib, video), opts, tracker, MarkerRows())
    timed = _Timed(step)
    run_frame_loop(_InMemory(info, kept), timed)
    return timed.figures()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--folder", type=Path, default=None,
                        help="where the footage is (or is rendered); default: a temporary one")
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true",
                        help="4 s of footage, one repeat (2 s is too short: the LED, at rest at "
                             "first, is not yet acquired, so no frame is searched in windows)")
    args = parser.parse_args()
    if args.quick:
        args.repeats = 1
    import scipy.optimize  # noqa: F401 - the marker tracker's first acquisition imports it

    with tempfile.TemporaryDirectory() as tmp:
        folder = args.folder or Path(tmp)
        rendered = rendered_footage(folder / "footage", args.seconds)
        led, scene = rendered["led"], rendered["scene"]
        marker = scene.parents[1] / "scene" / "marker.json"
        led_frames, scene_frames = _decoded(led, False), _decoded(scene, True)
        decode, led_ms, marker_ms, scene_decode = [], [], [], []
        led_windowed, marker_windowed = [], []
        for _ in range(args.repeats):
            decode.append(_decode_ms(led))
            ms, windowed, led_full = _led_ms(led, led_frames)
            led_ms.append(ms)
            led_windowed.append(windowed)
            scene_decode.append(_decode_ms(scene))
            ms, windowed, marker_full = _marker_ms(scene, marker, scene_frames)
            marker_ms.append(ms)
            marker_windowed.append(windowed)
    d, s = statistics.median(decode), statistics.median(scene_decode)
    one, four = statistics.median(led_ms), statistics.median(marker_ms)
    one_w, four_w = statistics.median(led_windowed), statistics.median(marker_windowed)
    print(f"bare decode {d:.2f} ms/frame (LED clip), {s:.2f} ms/frame (scene); step: LED "
          f"{one:.2f} ms/frame, two robots {four:.2f} ms/frame (median of {args.repeats}); "
          f"whole-frame searches: LED {led_full} of {len(led_frames[1])} frames, two robots "
          f"{marker_full} of {len(scene_frames[1])}; the frames searched in windows only: LED "
          f"{one_w:.2f} ms/frame, two robots {four_w:.2f} ms/frame")
    emit("frame_step_led_vs_decode", one / d, "x", baseline=d, ratio=one / d,
         what="the single LED's frame step, process time per frame (ms) over a bare decode's "
              "of the same 2.7K file (baseline, ms/frame)")
    emit("frame_step_markers_vs_decode", four / s, "x", baseline=s, ratio=four / s,
         what="the frame step of two robots (four lights), process time per frame over a bare "
              "decode's of the same 2.7K file (baseline, ms/frame)")
    if not one_w or not four_w:
        raise SystemExit("no frame was searched in windows only (the lights were never "
                         "acquired): use longer footage (--seconds)")
    emit("frame_step_markers_vs_led_windowed", four_w / one_w, "x", baseline=one_w,
         ratio=four_w / one_w,
         what="the two robots' frame step over the single LED's, frames searched in windows "
              "only (tracking, no survey or acquisition; baseline: the LED's, ms/frame)")


if __name__ == "__main__":
    main()
