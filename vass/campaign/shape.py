"""The embedded cluster's shape (workers x decoder threads per worker), chosen from the machine.

Tracking a run is a decode plus a little Python per frame.  Whether two runs go faster side by
side on two single-threaded workers or one after another with a two-threaded decoder depends
on the machine (its cores, their caches, FFmpeg's frame threading on this codec), so vass
measures it once: a short rendered 2.7K clip tracked

- with one decoder thread and with two (one run's thread scaling), and
- twice at once in two processes of one thread each (two runs' worker scaling),

and keeps the figures in ``$VASS_ENGINE_CACHE`` (default ``$XDG_CACHE_HOME/vass/engine.json``,
``~/.cache/vass/engine.json`` without it).  The figures are measured again when the cores
change, or when they were taken while other work held every core (a load average at or above
the cores) and the machine is calmer now.
``VASS_ENGINE_SHAPE=WxT`` (e.g. ``1x2``) sets the shape without measuring; ``--workers`` and
``--threads-per-worker`` set either part.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from vass_base.errors import InputError

#: Environment variable that sets the shape (``WxT``: workers x decoder threads per worker).
SHAPE_ENV = "VASS_ENGINE_SHAPE"
#: Environment variable that names the measurement's cache file.
CACHE_ENV = "VASS_ENGINE_CACHE"
#: Version of the cached measurement's format (and of how it is measured).
CACHE_FORMAT = 1
#: Seconds of 2.7K video the measurement tracks (long enough that a run's start-up is a
#: small part of its time, short enough to measure in about half a minute).
CLIP_SECONDS = 3.0
#: A shape must be this much faster than the other to be chosen over the one-worker default
#: (the measurement's own scatter on an idle machine is a few per cent).
MARGIN = 1.05


@dataclass(frozen=True)
class Scaling:
    """How one run and two runs scale on this machine (seconds of wall time).

    Attributes
    ----------
    cores
        Cores the measurement ran on.
    one_thread_s, two_threads_s
        One run tracked with one decoder thread, and with two.
    two_workers_s
        Two runs tracked at once in two processes, one decoder thread each.
    load
        The machine's 1-minute load average when measured (0 where not known): a measurement
        taken while other work held every core is measured again once the machine is calmer.
    format
        Version of the cached measurement's format (:data:`CACHE_FORMAT`): a cache of another
        version is measured again.
    """

    cores: int
    one_thread_s: float
    two_threads_s: float
    two_workers_s: float
    load: float = 0.0
    format: int = CACHE_FORMAT

    def provisional(self) -> bool:
        """Measured while other work held every core."""
        return self.load >= self.cores

    @property
    def thread_speedup(self) -> float:
        """One run's speed-up from a second decoder thread."""
        return self.one_thread_s / self.two_threads_s

    @property
    def worker_speedup(self) -> float:
        """Two runs' speed-up from running side by side on single-threaded workers."""
        return 2.0 * self.one_thread_s / self.two_workers_s


@dataclass(frozen=True)
class EngineShape:
    """Worker processes and decoder threads per worker, and where that choice came from.

    Attributes
    ----------
    workers
        Worker processes of the embedded cluster.
    threads_per_worker
        Decoder threads of each run.
    reason
        Why (the machine's measured scaling, ``VASS_ENGINE_SHAPE``, the user's numbers).
    """

    workers: int
    threads_per_worker: int
    reason: str

    def line(self, *, in_process: bool = False) -> str:
        """The ``vass:`` line that says the shape (``in_process``: the one worker is a thread
        of the command's own process)."""
        where = ", in this process" if in_process else ""
        return (f"vass: engine: {self.workers} worker{'s' * (self.workers != 1)} x "
                f"{self.threads_per_worker} decoder thread{'s' * (self.threads_per_worker != 1)}"
                f"{where} ({self.reason})")


def cache_path() -> Path:
    """Where the measurement is kept (see the module)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "vass" / "engine.json"


def parse_shape(text: str) -> tuple[int, int]:
    """``WxT`` -> (workers, threads per worker).

    Raises
    ------
    InputError
        Not two positive integers joined by ``x``.
    """
    parts = text.lower().split("x")
    try:
        workers, threads = (int(p) for p in parts)
    except ValueError:
        workers = threads = 0
    if len(parts) != 2 or workers < 1 or threads < 1:
        raise InputError(f"{SHAPE_ENV}={text!r} is not a shape: give WORKERSxTHREADS, e.g. 1x2 "
                         f"(or unset it to use the measured shape)")
    return workers, threads


def choose(scaling: Scaling, cores: int, tasks: int | None = None) -> tuple[int, int]:
    """The shape that finishes ``tasks`` runs soonest on ``cores`` cores, from ``scaling``.

    Two-threaded runs (one worker per two cores) are chosen when two of them one after the
    other take no longer than two single-threaded runs side by side, or when there are fewer
    runs than cores (a core no worker has is a decoder thread's); otherwise one
    single-threaded worker per core.  Decoder threads are at most two (what was measured).

    Parameters
    ----------
    scaling
        The machine's measured scaling.
    cores
        Cores to use.
    tasks
        Runs (or chunks) that can run at once; None: not known (many).

    Returns
    -------
    workers, threads_per_worker
    """
    if cores < 2:
        return 1, 1
    threads_win = 2.0 * scaling.two_threads_s <= scaling.two_workers_s * MARGIN
    if threads_win:
        return max(1, min(cores // 2, tasks or cores)), 2
    if tasks is not None and tasks < cores:
        workers = max(1, tasks)
        return workers, 2 if scaling.thread_speedup > 1.0 and cores >= 2 * workers else 1
    return cores, 1


#: What tracking a recording in chunks costs beyond the chunks' own tracking (s): the embedded
#: cluster's start and each worker's imports (2-3 s on this project's 2-core machine, idle),
#: listing the key frames and stitching the chunks (0.2-0.5 s each for half an hour of 2.7K),
#: rounded up: a split that would gain less than this is not worth its risk of losing.
CHUNKS_START_S = 5.0


def chunks_win(scaling: Scaling, duration_s: float, chunk_s: float, chunks: int,
               workers: int, warmup_s: float) -> bool:
    """Whether ``chunks`` chunks of at most ``chunk_s`` on ``workers`` single-threaded workers
    finish a ``duration_s`` recording sooner than one pass with two decoder threads, by the
    machine's measured scaling.

    One pass takes ``two_threads_s`` per :data:`CLIP_SECONDS` of video; a worker running beside
    another takes ``two_workers_s`` per clip (what two runs side by side were measured at),
    for its chunk plus the ``warmup_s`` decoded before it, chunk after chunk
    (``ceil(chunks / workers)`` rounds); the split also pays :data:`CHUNKS_START_S` and must
    win by :data:`MARGIN`.

    Parameters
    ----------
    scaling
        The machine's measured scaling.
    duration_s, chunk_s, warmup_s
        The recording's duration, the longest chunk and each chunk's warm-up (s).
    chunks, workers
        Chunks the recording makes, workers that track them.
    """
    if workers < 2 or chunks < 2:
        return False
    rounds = math.ceil(chunks / workers)
    split = (rounds * (chunk_s + warmup_s) * scaling.two_workers_s / CLIP_SECONDS
             + CHUNKS_START_S)
    one_pass = duration_s * scaling.two_threads_s / CLIP_SECONDS
    return split * MARGIN < one_pass


def read_cached(cores: int) -> Scaling | None:
    """The cached measurement of a machine with ``cores`` cores, or None."""
    try:
        data = json.loads(cache_path().read_text(encoding="utf-8"))
        scaling = Scaling(**data)
    except (OSError, ValueError, TypeError):
        return None
    if scaling.format != CACHE_FORMAT or scaling.cores != cores:
        return None
    return scaling


def write_cache(scaling: Scaling) -> None:
    """Keep the measurement (a cache: a failure to write it is not the command's)."""
    from vass_base.atomic import write_json_atomic

    path = cache_path()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(asdict(scaling), path)
    except OSError:
        pass


def machine_load() -> float:
    """The 1-minute load average (0 where the system does not say)."""
    try:
        return float(os.getloadavg()[0])
    except (AttributeError, OSError):
        return 0.0


def machine_scaling(cores: int, *, quiet: bool = False) -> Scaling:
    """The cached measurement, measured (about half a minute) and cached when there is none;
    when the measurement itself fails, a warning and figures that choose one single-threaded
    worker per core (the engine's shape before it was measured), not cached."""
    cached = read_cached(cores)
    if cached is not None and not (cached.provisional() and machine_load() < cores):
        return cached
    if not quiet:
        print(f"vass: measuring how tracking scales on this machine (once; kept in "
              f"{cache_path()})", file=sys.stderr, flush=True)
    try:
        scaling = measure(cores)
    except (OSError, RuntimeError, ValueError, subprocess.SubprocessError) as exc:
        import warnings

        from vass_base.errors import VassWarning

        warnings.warn(f"cannot measure how tracking scales on this machine ({exc}); assuming "
                      "two single-threaded workers beat one two-threaded (set "
                      f"{SHAPE_ENV}=WxT to choose)", VassWarning, stacklevel=2)
        return Scaling(cores=cores, one_thread_s=2.0, two_threads_s=2.0, two_workers_s=2.0,
                       load=float(cores))  # provisional: measured again next time
    write_cache(scaling)
    return scaling


def engine_shape(*, workers: int | None = None, threads: int | None = None,
                 tasks: int | None = None, quiet: bool = False) -> EngineShape:
    """The embedded cluster's shape: ``--workers`` / ``--threads-per-worker`` where given,
    else ``VASS_ENGINE_SHAPE``, else chosen from the cores and the machine's measured scaling
    (:func:`choose`).  ``workers`` is bounded afterwards by
    :func:`vass.campaign.engine.bounded_workers`.

    Raises
    ------
    InputError
        ``threads`` below 1, or a malformed ``VASS_ENGINE_SHAPE``.
    """
    from vass.campaign.engine import machine_cores

    if threads is not None and threads < 1:
        raise InputError(f"--threads-per-worker must be at least 1 (got {threads})")
    cores = machine_cores()
    if workers is not None and threads is not None:
        return EngineShape(workers, threads, "as given")
    if os.environ.get(SHAPE_ENV):
        env_workers, env_threads = parse_shape(os.environ[SHAPE_ENV])
        return EngineShape(workers or env_workers, threads or env_threads, f"{SHAPE_ENV}")
    if workers is not None:  # the cores the workers leave go to their decoders
        return EngineShape(workers, max(1, min(2, cores // max(1, workers))),
                           "--workers given; spare cores to the decoders")
    scaling = machine_scaling(cores, quiet=quiet)
    best_workers, best_threads = choose(scaling, cores, tasks)
    if threads is not None:
        best_workers, best_threads = max(1, cores // threads), threads
    return EngineShape(best_workers, best_threads,
                       f"{cores} cores; measured: 2 decoder threads {scaling.thread_speedup:.2f}x"
                       f" one, 2 workers {scaling.worker_speedup:.2f}x one; {cache_path()}")


# -- the measurement -------------------------------------------------------------------------

_TRACK_SCRIPT = """
import sys, time
from vass.tracking.track_video import track
video, calibration, threads = sys.argv[1], sys.argv[2], int(sys.argv[3])
track(video, calibration, threads=threads, max_frames=5)  # imports and first-frame set-up
print("ready", flush=True)
sys.stdin.readline()
start = time.perf_counter()
track(video, calibration, threads=threads)
print(time.perf_counter() - start, flush=True)
"""


def render_clip(folder: Path, seconds: float = CLIP_SECONDS) -> tuple[Path, Path]:
    """A short 2.7K clip of the paper's HOST run (default camera, noise and encoder) and its
    camera.json: the footage the measurement tracks.  Made by ``vass simulate`` and ``vass
    render`` in a subprocess (the campaign engine does not import the simulator)."""
    command = [sys.executable, "-m", "vass.cli.main"]
    run, video = folder / "run", folder / "clip.mp4"
    subprocess.run([*command, "simulate", "-o", str(run), "--duration", f"{seconds + 2:g}",
                    "--quiet"], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    subprocess.run([*command, "render", str(run), "-o", str(video), "--duration", f"{seconds:g}",
                    "--clock-offset=-1", "--quiet"], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.PIPE)
    return video, folder / "camera.json"


def _start(video: Path, calibration: Path, threads: int) -> subprocess.Popen:
    process = subprocess.Popen([sys.executable, "-c", _TRACK_SCRIPT, str(video),
                                str(calibration), str(threads)], stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                               env={**os.environ, "OMP_NUM_THREADS": "1"})
    if process.stdout.readline().strip() != "ready":
        process.kill()
        raise RuntimeError("the measurement's tracking process did not start")
    return process


def _timed(processes: list[subprocess.Popen]) -> float:
    """Start the prepared processes' runs at once; wall time until the last ends (s)."""
    start = time.perf_counter()
    for p in processes:
        p.stdin.write("go\n")
        p.stdin.flush()
    for p in processes:
        p.stdout.readline()
        p.wait()
    return time.perf_counter() - start


def time_runs(video: Path, calibration: Path, threads: int, runs: int = 1) -> float:
    """Wall time (s) of ``runs`` runs side by side, each a process with ``threads`` decoder
    threads, start-up excluded."""
    return _timed([_start(video, calibration, threads) for _ in range(runs)])


def measure(cores: int) -> Scaling:
    """Render the clip and time it tracked with 1 and 2 decoder threads, and twice at once on
    1 thread each (the best of two tries each, against a passing load)."""
    load = machine_load()
    with tempfile.TemporaryDirectory(prefix="vass-engine-") as tmp:
        video, calibration = render_clip(Path(tmp))
        one = min(time_runs(video, calibration, 1) for _ in range(2))
        two = min(time_runs(video, calibration, 2) for _ in range(2))
        pair = min(time_runs(video, calibration, 1, runs=2) for _ in range(2)) \
            if cores >= 2 else 2.0 * one
    return Scaling(cores=cores, one_thread_s=one, two_threads_s=two, two_workers_s=pair,
                   load=max(load, machine_load()))
