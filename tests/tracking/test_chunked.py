"""A recording tracked in chunks and stitched equals the one-pass track (issue 14, item 3).

The clip (synthetic, 320x180, 270 frames, a key frame every 10): the robot stands still for its
first 1.5 s (the LED cannot be acquired until it moves), the LED is hidden in frames 150-169, a
static lamp is in view, and each frame has its own exposure (an exposure table, looked up by the
recording's frame index).  Seams are put where they hurt: in the still part (frame 30), inside
the occlusion (frame 160, the LED missing at the chunk's start), and in the open (210).

"Equal" (module docs of :mod:`vass.tracking.chunked`): the same frames, the same flag per
frame, and ``t, u, v, x, y, sigma_x, sigma_y`` equal to 1e-9 (px, s, m; the stitching keeps
the chunk's own centres, which can differ from the one pass's in the last bits).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from helpers.synthetic import Light, Scene, camera, circle_path, encode, render, static

from sim.render.chapters import split_into_chapters
from vass.tracking import chunked
from vass.tracking.chunked import (
    ChunkingUnsafe,
    ChunkOptions,
    plan_recording,
    track_chunk,
    track_chunked,
)
from vass.tracking.track_video import TrackingInterrupted, TrackWarning, track
from vass.video import VideoSource

FRAMES = 270
STILL_S = 1.5
HIDDEN = (150, 170)
SEAMS = (30, 160, 210)
#: Warm-up long enough for the static lamp's 2 s (surveys every 30 frames) before 160 and 210.
CHUNKS = ChunkOptions(chunk_seconds=3.0, warmup_seconds=4.0, snapshot_seconds=0.5)
COLUMNS = ("t", "u", "v", "x", "y", "sigma_x", "sigma_y", "frame_time", "exposure")


def _path(t):
    circle = circle_path(radius=0.3, speed=0.25)
    return circle(np.maximum(np.asarray(t, dtype=float) - STILL_S, 0.0))


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    folder = tmp_path_factory.mktemp("chunked")
    calibration = camera(width=320, height=180, focal=300.0)
    scene = Scene(calibration=calibration, path=_path, frames=FRAMES, substeps=3, seed=11,
                  occluded=[HIDDEN], lights=[Light(static(60.0, 40.0), amplitude=160.0)])
    frames, _ = render(scene)
    video = encode(frames, folder / "video.mp4", gop=10)
    calib = calibration.save(folder / "calib.json")
    rng = np.random.default_rng(2)
    exposure = folder / "exposure.csv"
    pd.DataFrame({"frame": np.arange(FRAMES),
                  "exposure_s": rng.uniform(0.004, 0.02, FRAMES)}).to_csv(exposure, index=False)
    return video, calib, {"exposure_file": str(exposure), "threads": False}


def assert_same_track(one: pd.DataFrame, chunks: pd.DataFrame) -> None:
    assert len(one) == len(chunks)
    np.testing.assert_array_equal(one["frame"], chunks["frame"])
    differ = np.flatnonzero(one["flag"].to_numpy() != chunks["flag"].to_numpy())
    assert differ.size == 0, f"flags differ at frames {differ[:10]}"
    for name in COLUMNS:
        np.testing.assert_allclose(chunks[name], one[name], rtol=0, atol=1e-9, err_msg=name)


@pytest.fixture(scope="module")
def one_pass(clip):
    video, calib, options = clip
    return track(video, calib, **options).table


def test_chunks_start_at_key_frames_and_cover_the_recording(clip):
    video, _, _ = clip
    plan = plan_recording(video, chunks=ChunkOptions(chunk_seconds=2.0, warmup_seconds=1.0,
                                                      snapshot_seconds=0.5))
    with VideoSource(video) as source:
        _, keys = source.packet_timestamps()
    assert plan.frames == FRAMES and plan.key_frames == FRAMES // 10
    assert len(plan.chunks) == 5  # 9 s in parts of at most 2 s
    assert [c.start for c in plan.chunks[1:]] == [c.end for c in plan.chunks[:-1]]
    assert plan.chunks[0].start == 0 and plan.chunks[-1].end == FRAMES
    for chunk in plan.chunks:
        assert keys[chunk.start] and keys[chunk.warmup_start]
        assert chunk.start - chunk.warmup_start >= (30 if chunk.start else 0)
        assert sum(s.count for s in chunk.segments) == chunk.end - chunk.warmup_start
        assert chunk.snapshots[-1] == chunk.end - 1
        assert np.diff(chunk.snapshots).max() <= 15


def test_chunked_track_equals_one_pass(clip, one_pass):
    video, calib, options = clip
    plan = plan_recording(video, chunks=CHUNKS, starts=SEAMS)
    assert [c.start for c in plan.chunks] == [0, *SEAMS]
    table = track_chunked(video, calib, plan=plan, **options)
    assert_same_track(one_pass, table)
    assert one_pass["exposure"].nunique() > 100  # per-frame exposures, by the frame's index
    seams = {s["frame"]: s["repaired_frames"] for s in table.attrs["summary"]["seams"]}
    # Standing still at frame 30: no chunk can know the LED before it moves, so the seam is
    # re-tracked by the previous tracker, until one of the chunk's copies agrees.
    assert 0 < seams[30] < plan.chunks[1].frames
    assert one_pass["flag"][160] == "missing"  # the LED hidden at the chunk's start
    assert seams[210] == 0  # in the open, the warmed-up chunk is taken as it is
    summary, reference = table.attrs["summary"], one_pass.attrs["summary"]
    for key in ("frames", "flags", "acquisition", "lit_frames", "full_frame_searches"):
        assert summary[key] == reference[key], key


def test_a_chaptered_recording_split_at_a_join_and_inside_a_chapter(clip, tmp_path):
    video, calib, options = clip
    chapters = split_into_chapters(video, video.stat().st_size // 3, family="GH",
                                   recording=7, out_dir=tmp_path)
    assert len(chapters) == 3
    one = track(chapters[0], calib, **options).table
    with VideoSource(chapters[0]) as first:
        join = len(first.packet_timestamps()[0])
    plan = plan_recording(chapters[0], chunks=CHUNKS, starts=(join, join + 40))
    assert [c.start for c in plan.chunks] == [0, join, join + 40]
    assert len(plan.chunks[1].segments) == 2  # its warm-up runs over the join
    table = track_chunked(chapters[0], calib, plan=plan, **options)
    assert_same_track(one, table)


def test_gaps_are_filled_across_a_seam(clip):
    video, calib, options = clip
    gaps = {**options, "interpolate_gaps": 25}
    one = track(video, calib, **gaps).table
    assert (one["flag"][HIDDEN[0]:HIDDEN[1]] == "interpolated").all()
    plan = plan_recording(video, chunks=CHUNKS, starts=(160,))
    assert_same_track(one, track_chunked(video, calib, plan=plan, **gaps))


def test_an_interrupted_chunked_run_gives_the_chunks_done(clip, one_pass, monkeypatch):
    video, calib, options = clip
    plan = plan_recording(video, chunks=CHUNKS, starts=SEAMS)

    def stop_at_third(video, calibration, chunk, options=None, counter=None):
        if chunk.number == 2:
            raise KeyboardInterrupt
        return track_chunk(video, calibration, chunk, options, counter)

    monkeypatch.setattr(chunked, "track_chunk", stop_at_third)
    with pytest.raises(TrackingInterrupted) as caught:
        track_chunked(video, calib, plan=plan, **options)
    partial = caught.value.partial
    assert len(partial) == SEAMS[1] and partial.attrs["summary"]["interrupted"]
    assert_same_track(one_pass.iloc[:SEAMS[1]], partial)


def test_a_chunk_whose_frames_are_not_the_packets_is_refused(clip, one_pass, monkeypatch):
    video, calib, options = clip
    plan = plan_recording(video, chunks=CHUNKS, starts=SEAMS)
    chunk = plan.chunks[0]
    segment = chunk.segments[0]
    wrong = dataclasses.replace(segment, last_pts=segment.last_pts + 1)  # a frame "lost"
    broken = dataclasses.replace(chunk, segments=(wrong,))
    with pytest.raises(ChunkingUnsafe, match="not at its packet's time"):
        track_chunk(video, calib, broken, options)
    tampered = dataclasses.replace(plan, chunks=(broken, *plan.chunks[1:]))
    with pytest.warns(TrackWarning, match="tracked in one pass"):
        table = track_chunked(video, calib, plan=tampered, **options)
    assert_same_track(one_pass, table)


def test_vass_track_workers_refuses_action_shots(clip, tmp_path, capsys):
    from vass.cli.main import main

    video, calib, _ = clip
    code = main(["track", str(video), "--calib", str(calib), "-o", str(tmp_path / "t.csv"),
                 "--workers", "2", "--action-shot", str(tmp_path / "shot.png"), "--quiet"])
    assert code == 2
    assert "--workers" in capsys.readouterr().err
    assert not (tmp_path / "t.csv").exists()
