"""The embedded cluster's shape: chosen from the cores and the measured scaling, cached,
overridable, and said on a ``vass:`` line (:mod:`vass.campaign.shape`)."""

from __future__ import annotations

import json

import pytest

from vass.campaign import shape
from vass.campaign.shape import Scaling, choose, engine_shape, parse_shape
from vass_base.errors import InputError, VassWarning

#: A machine on which a second decoder thread nearly doubles one run (2 runs one after the
#: other with 2 threads: 2.2 s) and two workers gain little (2 runs side by side: 3.4 s).
THREADS_WIN = Scaling(cores=2, one_thread_s=2.0, two_threads_s=1.1, two_workers_s=3.4)
#: One on which the decoder barely threads (2 x 1.9 s) and two workers nearly double (2.1 s).
WORKERS_WIN = Scaling(cores=2, one_thread_s=2.0, two_threads_s=1.9, two_workers_s=2.1)


@pytest.mark.parametrize(("scaling", "cores", "tasks", "expected"), [
    (THREADS_WIN, 2, None, (1, 2)),
    (THREADS_WIN, 4, None, (2, 2)),
    (THREADS_WIN, 2, 5, (1, 2)),
    (WORKERS_WIN, 2, None, (2, 1)),
    (WORKERS_WIN, 8, None, (8, 1)),
    (WORKERS_WIN, 2, 1, (1, 2)),   # one run: the spare core is its decoder's
    (WORKERS_WIN, 4, 2, (2, 2)),
    (THREADS_WIN, 1, None, (1, 1)),
])
def test_the_shape_follows_the_measured_scaling(scaling, cores, tasks, expected):
    assert choose(scaling, cores, tasks) == expected


def test_the_choice_finishes_two_runs_soonest():
    # the chosen shape's modelled time for 2 runs on 2 cores is the smaller of the two
    for scaling in (THREADS_WIN, WORKERS_WIN):
        modelled = {(1, 2): 2 * scaling.two_threads_s, (2, 1): scaling.two_workers_s}
        assert modelled[choose(scaling, 2)] == min(modelled.values())


@pytest.mark.parametrize("text", ["2", "x2", "0x1", "2x0", "axb", "1x2x3", "-1x2"])
def test_a_malformed_shape_is_refused(text):
    with pytest.raises(InputError, match="VASS_ENGINE_SHAPE"):
        parse_shape(text)


def test_the_environment_sets_the_shape_without_measuring(monkeypatch):
    monkeypatch.setenv(shape.SHAPE_ENV, "3X1")
    monkeypatch.setattr(shape, "measure", _must_not_measure)
    chosen = engine_shape()
    assert (chosen.workers, chosen.threads_per_worker) == (3, 1)
    assert engine_shape(threads=2).threads_per_worker == 2


def test_the_options_win_over_everything(monkeypatch):
    monkeypatch.setenv(shape.SHAPE_ENV, "3x1")
    chosen = engine_shape(workers=1, threads=2)
    assert (chosen.workers, chosen.threads_per_worker) == (1, 2)
    with pytest.raises(InputError, match="threads-per-worker"):
        engine_shape(threads=0)


def test_the_measurement_is_cached_and_remeasured_when_the_cores_change(monkeypatch, tmp_path):
    cache = tmp_path / "sub" / "engine.json"
    monkeypatch.setenv(shape.CACHE_ENV, str(cache))
    monkeypatch.delenv(shape.SHAPE_ENV, raising=False)
    calls = []

    def fake_measure(cores):
        calls.append(cores)
        return Scaling(cores=cores, one_thread_s=2.0, two_threads_s=1.1, two_workers_s=3.4)

    monkeypatch.setattr(shape, "measure", fake_measure)
    assert shape.machine_scaling(2, quiet=True).cores == 2
    assert shape.machine_scaling(2, quiet=True).cores == 2
    assert calls == [2]  # the second came from the cache
    assert json.loads(cache.read_text())["two_threads_s"] == 1.1
    shape.machine_scaling(4, quiet=True)
    assert calls == [2, 4]
    cache.write_text("{not json", encoding="utf-8")
    shape.machine_scaling(4, quiet=True)
    assert calls == [2, 4, 4]


def test_the_cache_lives_under_xdg_cache_home(monkeypatch, tmp_path):
    monkeypatch.delenv(shape.CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert shape.cache_path() == tmp_path / "vass" / "engine.json"


def test_the_shape_line_says_the_shape_and_why(monkeypatch, tmp_path):
    monkeypatch.setenv(shape.CACHE_ENV, str(tmp_path / "engine.json"))
    monkeypatch.delenv(shape.SHAPE_ENV, raising=False)
    monkeypatch.setattr(shape, "measure", lambda cores: THREADS_WIN)
    monkeypatch.setattr("vass.campaign.engine.machine_cores", lambda: 2)
    line = engine_shape().line()
    assert line.startswith("vass: engine: 1 worker x 2 decoder threads (2 cores; measured: 2 "
                           "decoder threads 1.82x one, 2 workers 1.18x one;")


def test_track_workers_fall_back_to_one_pass_where_chunks_cannot_win(monkeypatch, tmp_path):
    from vass.cli.track import chunks_can_win

    monkeypatch.setenv(shape.CACHE_ENV, str(tmp_path / "engine.json"))
    monkeypatch.delenv(shape.SHAPE_ENV, raising=False)
    monkeypatch.setattr("vass.campaign.engine.machine_cores", lambda: 2)
    monkeypatch.setattr(shape, "measure", lambda cores: THREADS_WIN)
    with pytest.warns(VassWarning, match="one pass with a threaded decoder"):
        assert not chunks_can_win(2, quiet=True)
    (tmp_path / "engine.json").unlink()
    monkeypatch.setattr(shape, "measure", lambda cores: WORKERS_WIN)
    assert chunks_can_win(2, quiet=True)


def test_chunks_win_only_by_more_than_their_warm_up_and_start():
    from vass.campaign.shape import CHUNKS_START_S, chunks_win

    # WORKERS_WIN: one pass 1.9 s per 3 s clip; side by side 2.1 s per clip each.  An hour in
    # six 10-minute chunks with 10 s of warm-up: 3 rounds x 610 s x 0.7 + 5 s = 1286 s against
    # 3600 x 0.633 = 2280 s: the split wins.
    assert chunks_win(WORKERS_WIN, 3600.0, 600.0, 6, 2, 10.0)
    # a 62 s recording in two 31 s chunks: 41 s x 0.7 + 5 = 33.7 s against 39.3 s: still wins
    # by more than the margin; with the threads' scaling it never does
    assert chunks_win(WORKERS_WIN, 62.0, 31.0, 2, 2, 10.0)
    assert not chunks_win(THREADS_WIN, 3600.0, 600.0, 6, 2, 10.0)
    # where the warm-up and the start eat the gain (a machine where two workers gain 10 %)
    close = Scaling(cores=2, one_thread_s=2.0, two_threads_s=2.0, two_workers_s=3.64)
    assert 2 * close.two_threads_s / close.two_workers_s > shape.MARGIN  # choose() splits
    assert not chunks_win(close, 62.0, 31.0, 2, 2, 10.0)
    split = 41.0 * close.two_workers_s / shape.CLIP_SECONDS + CHUNKS_START_S
    assert split > 62.0 * close.two_threads_s / shape.CLIP_SECONDS  # the reason
    # one worker or one chunk is never a split
    assert not chunks_win(WORKERS_WIN, 3600.0, 600.0, 6, 1, 10.0)
    assert not chunks_win(WORKERS_WIN, 50.0, 60.0, 1, 2, 10.0)


def test_track_workers_count_the_warm_up_in_the_fallback(monkeypatch, tmp_path):
    from vass.cli.track import chunks_can_win

    monkeypatch.setenv(shape.CACHE_ENV, str(tmp_path / "engine.json"))
    monkeypatch.delenv(shape.SHAPE_ENV, raising=False)
    monkeypatch.setattr("vass.campaign.engine.machine_cores", lambda: 2)
    close = Scaling(cores=2, one_thread_s=2.0, two_threads_s=2.0, two_workers_s=3.64)
    monkeypatch.setattr(shape, "measure", lambda cores: close)
    assert chunks_can_win(2, quiet=True)  # without the recording: the shape's rule alone
    with pytest.warns(VassWarning, match="warm-up"):
        assert not chunks_can_win(2, quiet=True, duration_s=62.0, chunk_s=31.0, chunks=2)
    assert chunks_can_win(2, quiet=True, duration_s=3600.0, chunk_s=600.0, chunks=6)


def test_the_decoder_gets_the_threads_asked_for(tmp_path):
    from vass.video.source import VideoSource, decoder_thread_count

    assert [decoder_thread_count(t) for t in (True, False, 1, 2, 3)] == [0, 1, 1, 2, 3]
    video, _ = _tiny_clip(tmp_path)
    for threads, count in ((False, 1), (2, 2)):
        with VideoSource(video, threads=threads) as source:
            assert source._stream.codec_context.thread_count == count


def _tiny_clip(folder):
    from vass.cli.main import main

    run = folder / "run"
    assert main(["simulate", "--duration", "1", "-o", str(run), "--quiet"]) == 0
    video = folder / "clip.mp4"
    assert main(["render", str(run), "--scale", "8", "--duration", "0.3", "-o", str(video),
                 "--quiet"]) == 0
    return video, folder / "camera.json"


def _must_not_measure(cores):
    raise AssertionError("measured although the shape was set")


def test_a_measurement_under_load_is_taken_again_when_the_machine_is_calmer(monkeypatch,
                                                                           tmp_path):
    monkeypatch.setenv(shape.CACHE_ENV, str(tmp_path / "engine.json"))
    shape.write_cache(Scaling(cores=2, one_thread_s=9.0, two_threads_s=9.0, two_workers_s=12.0,
                              load=7.5))
    monkeypatch.setattr(shape, "measure", lambda cores: THREADS_WIN)
    monkeypatch.setattr(shape, "machine_load", lambda: 5.0)  # still busy: keep it
    assert shape.machine_scaling(2, quiet=True).load == 7.5
    monkeypatch.setattr(shape, "machine_load", lambda: 0.4)
    assert shape.machine_scaling(2, quiet=True) == THREADS_WIN


def test_a_failed_measurement_warns_and_falls_back_to_a_worker_per_core(monkeypatch, tmp_path):
    cache = tmp_path / "engine.json"
    monkeypatch.setenv(shape.CACHE_ENV, str(cache))

    def broken(cores):
        raise OSError("no space left on device")

    monkeypatch.setattr(shape, "measure", broken)
    with pytest.warns(VassWarning, match="cannot measure how tracking scales"):
        scaling = shape.machine_scaling(2, quiet=True)
    assert choose(scaling, 2) == (2, 1)
    assert not cache.exists()


@pytest.mark.cluster
def test_vass_batch_says_the_shape_it_chose_and_runs_with_it(footage, tmp_path, capfd):
    import vass

    # the suite's seeded scaling (tests/conftest.py): two workers beat a two-threaded decoder,
    # but with one run to do the spare core is its decoder's
    clip = footage.clips["host"]
    campaign = tmp_path / "campaign.csv"
    campaign.write_text("name,video,log,calibration\n"
                        f"one,{clip}/footage/video.mp4,{clip}/run/log.csv,"
                        f"{clip}/footage/camera.json\n", encoding="utf-8")
    summary = vass.batch(campaign, tmp_path / "out", progress=True, figures=False).summary
    lines = [line for line in capfd.readouterr().err.splitlines()
             if line.startswith("vass: engine:")]
    assert len(lines) == 1 and lines[0].startswith("vass: engine: 1 worker x 2 decoder threads")
    assert list(summary["status"]) == ["ok"]
