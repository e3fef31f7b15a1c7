"""Running a campaign's runs on Dask distributed.

The cluster is an embedded :class:`distributed.LocalCluster` by default (worker processes with
one task thread each, as many as :mod:`vass.campaign.shape` chooses from the machine, each run's
decoder with that shape's threads; a cluster of one worker is Dask's in-process cluster, a
worker thread of the command's own process: :class:`ClusterStart`), or an
existing cluster given by its scheduler's address (``--scheduler tcp://HOST:PORT`` or
``DASK_SCHEDULER_ADDRESS``) that a lab started with ``dask scheduler`` and ``dask worker``.

Each run is one task (:func:`vass.campaign.tasks.process_run`), each distinct grid calibration one
task its runs depend on.  A worker lost mid-run is Dask's to handle: the scheduler gives the
task to another worker, up to ``distributed.scheduler.allowed-failures`` times (3 by default),
after which the run is recorded as failed.  Runs whose ``run.json`` holds the same hash of
inputs and options are not submitted at all.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import signal
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vass.campaign.hashing import file_fingerprint, run_hash
from vass.campaign.manifest import Campaign, RunSpec, describe
from vass.campaign.tasks import (
    FRAMES_TOPIC,
    RUN_RECORD,
    STATUS_FAILED,
    STATUS_OK,
    RunOptions,
    calibrate_grid,
    one_line,
    process_run,
    restore_set_aside,
    set_aside_names,
    stop_runs_here,
)
from vass_base.errors import InputError
from vass_base.progress import progress_bar

#: Seconds to wait for an existing scheduler to answer.
CONNECT_TIMEOUT_S = 10


@dataclass
class Outcome:
    """What one invocation did: the records of every run in campaign order, and counts.

    Attributes
    ----------
    records
        Each run's record (``run.json``'s content, or its failure's), in campaign order.
    done
        Runs finished in this invocation.
    skipped
        Runs not submitted: their result (or failure) stands from an earlier invocation.
    failed
        Runs that failed in this invocation.
    interrupted
        Whether the invocation was interrupted (Ctrl-C or a stop signal).
    signum
        The stop signal's number when interrupted (SIGINT for Ctrl-C); None otherwise.
    skipped_names
        The names of the skipped runs.
    """

    records: list[dict[str, Any]]
    done: int
    skipped: int
    failed: int
    interrupted: bool = False
    #: The stop signal's number when interrupted (SIGINT for Ctrl-C).
    signum: int | None = None
    #: The runs not submitted (their result or failure stands from an earlier invocation).
    skipped_names: tuple[str, ...] = ()


def scheduler_address(scheduler: str | None) -> str | None:
    """The scheduler to use: the one given, else ``DASK_SCHEDULER_ADDRESS``, else None (an
    embedded local cluster)."""
    return scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None


def machine_cores() -> int:
    """Cores this process may run on (its CPU affinity and container limits, as Dask counts
    them)."""
    from dask.system import CPU_COUNT

    return max(1, int(CPU_COUNT))


def bounded_workers(requested: int | None, *, tasks: int | None = None,
                    what: str = "tasks") -> int:
    """Worker processes for an embedded cluster: the request (default one per core), at most
    one per core and one per task that can run at once.

    Parameters
    ----------
    requested
        ``--workers`` (None: one per core, bounded silently).
    tasks
        Tasks that can run side by side (runs, chunks); None: not known.
    what
        Those tasks, as the warning names them (``"runs to do"``, ``"chunks"``).

    Returns
    -------
    int
        The number of workers to start; a :class:`~vass_base.errors.VassWarning` says why when
        fewer than requested.

    Raises
    ------
    InputError
        ``requested`` is below 1.
    """
    import warnings

    from vass_base.errors import VassWarning

    if requested is not None and requested < 1:
        raise InputError(f"--workers must be at least 1 (got {requested})")
    cores = machine_cores()
    limits = [cores] + ([max(1, tasks)] if tasks is not None else [])
    count = min([requested or cores, *limits])
    if requested is not None and count < requested:
        why = [f"this machine has {cores} core{'s' * (cores != 1)}"] if requested > cores \
            else []
        if tasks is not None and requested > tasks:
            why.append(f"there {'is' if tasks == 1 else 'are'} {tasks} {what}")
        warnings.warn(f"--workers {requested}: using {count} worker"
                      f"{'s' * (count != 1)} ({' and '.join(why)}; a worker more than that "
                      "would only wait or compete for a core)", VassWarning, stacklevel=2)
    return count


#: What a campaign run's task imports (tracking, alignment, its figures and ROS bag writer, the
#: summary's headline): each worker of an embedded cluster imports them on a thread of its own
#: as it starts (:class:`vass.campaign.preload.PreloadPlugin`), while the client still prepares the
#: campaign.
RUN_MODULES = ("vass.tracking.track_video", "vass.alignment.align_log",
               "vass.formats.track_csv", "vass.campaign.summary", "matplotlib.figure",
               "matplotlib.backends.backend_agg", "rosbags.rosbag2", "rosbags.typesys")


class ClusterStart:
    """An embedded :class:`distributed.LocalCluster` being started on a helper thread, so
    that what the client still does before its first task (checking options, importing what
    it needs) overlaps the workers' start and their imports (:data:`RUN_MODULES`).

    Parameters
    ----------
    workers
        Worker processes (already bounded: :func:`bounded_workers`).
    preload
        Modules each worker imports as it starts.
    processes
        Worker processes (each with its nanny); False: one worker thread in this process
        (``LocalCluster(processes=False)``, only with ``workers`` 1), which starts no
        interpreter, imports nothing twice and pickles nothing: what a machine whose shape is
        one worker gains.  A run on that thread stops at its next frame when the cluster is
        closed (:func:`~vass.campaign.tasks.stop_runs_here`); a crash of the run (memory,
        FFmpeg) is the command's, where a worker process would be retried.
    """

    def __init__(self, workers: int, preload: tuple[str, ...] = (), *,
                 processes: bool = True) -> None:
        import threading

        if not processes and workers != 1:
            raise ValueError("an in-process embedded cluster has one worker")
        self.workers = workers
        self.processes = processes
        if not processes:
            stop_runs_here(False)
        self._cluster: Any = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._start, args=(preload,),
                                        name="vass-cluster-start", daemon=True)
        self._thread.start()

    def _start(self, preload: tuple[str, ...]) -> None:
        import logging

        import dask
        from distributed import LocalCluster

        from vass.campaign.preload import PreloadPlugin

        try:
            # CRITICAL: the workers' own log lines (a nanny restarting a worker, a task
            # cancelled at Ctrl-C) are not vass lines; what matters reaches the run's record.
            # The scheduler's HTTP routes (no dashboard) on a free port, not on 8787 (another
            # campaign's, and a warning when taken).
            # No statistical profiler in the workers (it samples every thread's stack every
            # 10 ms, for a dashboard this cluster does not have); the nannies hand the
            # setting to their worker processes.
            # In this process: Dask's in-process transport (no host, no port).
            where = ({"processes": True, "host": "127.0.0.1", "scheduler_port": 0}
                     if self.processes else {"processes": False})
            with dask.config.set({"distributed.worker.profile.enabled": False}):
                self._cluster = LocalCluster(
                    n_workers=self.workers, threads_per_worker=1, **where,
                    dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"},
                    silence_logs=logging.CRITICAL,
                    plugins={PreloadPlugin(preload)} if preload else ())
        except BaseException as exc:  # raised where the cluster is waited for
            self._error = exc

    def result(self) -> Any:
        """The started cluster (waits for it); raises what its start raised."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        if self._cluster is None:
            raise RuntimeError("the embedded cluster was closed")
        return self._cluster

    def close(self) -> None:
        """Wait for the start to end and close what it started (an in-process worker's run
        first stops at its next frame: Dask's close waits for the thread)."""
        self._thread.join()
        cluster, self._cluster = self._cluster, None
        if cluster is not None:
            if not self.processes:
                stop_runs_here()
            try:
                cluster.close()
            finally:
                if not self.processes:
                    stop_runs_here(False)


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None, *,
                tasks: int | None = None, what: str = "tasks",
                started: ClusterStart | None = None, close_started: bool = True
                ) -> Iterator[Any]:
    """A :class:`distributed.Client` on the given scheduler, or on an embedded local cluster
    of single-threaded worker processes, closed on exit.

    Parameters
    ----------
    scheduler
        Address of an existing scheduler (None: ``DASK_SCHEDULER_ADDRESS``, else an embedded
        cluster).
    workers
        Worker processes of the embedded cluster (default: one per core), bounded by the cores
        and by ``tasks`` (:func:`bounded_workers`).
    tasks, what
        Tasks that can run side by side, and what they are (for the bound's warning).
    started
        The embedded cluster, already being started (:class:`ClusterStart`, of workers
        bounded by the caller); None starts one here.
    close_started
        Close ``started`` on exit (False: the caller closes it; a cluster started here is
        always closed).

    Raises
    ------
    InputError
        The scheduler cannot be reached or is not a Dask scheduler (checked within
        :data:`CONNECT_TIMEOUT_S`), or ``workers`` is not a positive number.
    """
    from distributed import Client

    address = scheduler_address(scheduler)
    if address is not None and started is None:
        check_scheduler(address, CONNECT_TIMEOUT_S)
        try:
            client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise _unreachable(address, one_line(exc)) from None
        try:
            yield client
        finally:
            client.close()
        return
    if started is None:
        started = ClusterStart(bounded_workers(workers, tasks=tasks, what=what))
        close_started = True
    try:
        client = Client(started.result())
        try:
            if started.processes:  # in this process, this process's own warnings apply
                client.register_plugin(one_line_warnings_plugin(),
                                       name="vass-one-line-warnings")
            yield client
        finally:
            client.close()
    finally:
        if close_started:
            started.close()


def _unreachable(address: str, why: str) -> InputError:
    return InputError(f"cannot reach the Dask scheduler at {address!r} ({why}); start one with "
                      "'dask scheduler' and 'dask worker', or leave out --scheduler (and "
                      "DASK_SCHEDULER_ADDRESS) for a local cluster")


def check_scheduler(address: str, timeout_s: float) -> None:
    """Connect to ``address``, do Dask's handshake and ask it who it is, all within
    ``timeout_s`` seconds.

    Dask's own connect bounds the TCP connection only: a web server or a silent acceptor on
    that port leaves the handshake waiting forever, and a peer that sends a banner has its
    first bytes read as a frame length (an allocation of exabytes).  This runs the whole
    exchange on its own event loop in a helper thread, so that nothing it does can hold the
    command beyond the timeout.

    Raises
    ------
    InputError
        Nothing answered as a Dask scheduler within the time.
    """
    import asyncio
    import threading

    outcome: dict[str, Any] = {}

    async def exchange() -> None:
        from distributed.comm import connect
        from distributed.core import send_recv
        from distributed.security import Security

        # the TLS settings of Dask's configuration, as the Client uses them
        comm = await connect(address, timeout=timeout_s,
                             **Security().get_connection_args("client"))
        try:
            outcome["reply"] = await send_recv(comm, op="identity")
        finally:
            comm.abort()

    def attempt() -> None:
        try:
            asyncio.run(asyncio.wait_for(exchange(), timeout_s))
        except asyncio.TimeoutError:
            outcome["error"] = (f"no Dask handshake within {timeout_s:g} s: is another "
                                "service listening on that port?")
        except OSError as exc:  # refused, unreachable, closed during the handshake
            outcome["error"] = one_line(exc)
        except BaseException:  # noqa: BLE001 - what a foreign peer's bytes make of the reader
            outcome["error"] = "what answers there does not speak Dask's protocol"

    thread = threading.Thread(target=attempt, name="vass-scheduler-check", daemon=True)
    thread.start()
    thread.join(timeout_s + 2.0)  # the loop's own timeout ends it first; this is the backstop
    reply = outcome.get("reply")
    if thread.is_alive():
        raise _unreachable(address, f"no Dask handshake within {timeout_s:g} s")
    if "error" in outcome:
        raise _unreachable(address, outcome["error"])
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        kind = reply.get("type") if isinstance(reply, dict) else type(reply).__name__
        raise _unreachable(address, f"it answers as {kind!r}, not as a Dask scheduler")


def one_line_warnings_plugin() -> Any:
    """A worker plugin: warnings raised in a worker's tasks outside a run's own record (a chunk
    task's, a library's) are printed as the command line prints them, ``vass: warning: ...``
    on one line, not with their source line; numerical RuntimeWarnings are left out, as the
    command line leaves them out without ``--debug``."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class OneLineWarnings(WorkerPlugin):
        idempotent = True

        def setup(self, worker: Any) -> None:
            import warnings

            def show(message, category, filename, lineno, file=None, line=None) -> None:
                text = " ".join(str(message).split())
                print(f"vass: warning: {text}", file=file or sys.stderr, flush=True)

            warnings.showwarning = show
            warnings.simplefilter("ignore", RuntimeWarning)

    return OneLineWarnings()


def gather_with_bar(client: Any, function: Any, items: list[Any], keys: list[str], *,
                    desc: str, unit: str, progress: bool) -> list[Any]:
    """``client.map`` with progress (stderr) counting finished tasks; results in order.

    Raises the first task's exception, as :meth:`distributed.Client.gather` does.
    """
    from distributed import as_completed

    futures = client.map(function, items, pure=False, key=keys)
    with progress_bar(len(futures), desc, unit, enabled=progress, dynamic_ncols=True,
                      leave=False) as bar:
        for _ in as_completed(futures):
            bar.update(1)
    return client.gather(futures)


def plan(campaign: Campaign, out: Path, options: RunOptions, *, retry_failed: bool = False
         ) -> tuple[dict[str, str], dict[str, dict[str, Any]]]:
    """Each run's hash, and the records of the runs already done with that hash.

    A result set aside by an interrupted replacement is first put back under the run's name
    (:func:`~vass.campaign.tasks.restore_set_aside`).  A run is done when
    ``OUT/runs/<name>/run.json`` holds its hash, or when it failed with
    that hash for a reason of its own (``OUT/failed/<name>.json``: the same inputs would fail
    the same way) unless ``retry_failed``.  A run whose worker died is never recorded as done.

    Returns
    -------
    hashes, done
        Run name -> hash; run name -> its record for the runs to skip.
    """
    fingerprints: dict[str, dict[str, Any]] = {}

    def fingerprint(path: str) -> dict[str, Any]:
        if path not in fingerprints:
            fingerprints[path] = file_fingerprint(path)
        return fingerprints[path]

    hashes: dict[str, str] = {}
    done: dict[str, dict[str, Any]] = {}
    batch_options = options.for_hash()
    set_aside = set_aside_names(out / "runs")
    for spec in campaign.runs:
        inputs = {"video": spec.video, "log": spec.log, "calibration": spec.calibration}
        if spec.marker is not None:
            inputs["marker"] = spec.marker
        hashes[spec.name] = run_hash(inputs, describe(spec), batch_options, fingerprint)
        if spec.name in set_aside:
            restore_set_aside(out / "runs", spec.name)
        record = _read_record(out / "runs" / spec.name / RUN_RECORD)
        if record is not None and record.get("hash") == hashes[spec.name] \
                and record.get("status") == STATUS_OK:
            done[spec.name] = record
            continue
        failure = _read_record(failed_record(out, spec.name))
        if not retry_failed and failure is not None \
                and failure.get("hash") == hashes[spec.name]:
            done[spec.name] = failure
    return hashes, done


def failed_record(out: Path, name: str) -> Path:
    """Where a run's failure is recorded (never under the run's own name)."""
    return out / "failed" / f"{name}.json"


def _read_record(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _keep(out: Path, record: dict[str, Any]) -> None:
    """Record a failure of the run's own (not of its worker) so that a resume skips it while
    its inputs are unchanged; forget an earlier failure once the run succeeds."""
    from vass_base.atomic import write_json_atomic

    path = failed_record(out, record["name"])
    if record["status"] == STATUS_OK:
        path.unlink(missing_ok=True)
        return
    if not record.get("transient"):
        write_json_atomic(record, path)
    _retire_superseded(out / "runs" / record["name"], record["hash"])


def _retire_superseded(folder: Path, current_hash: str) -> None:
    """A result of the run's earlier inputs must not stand under its name once the run with the
    current inputs has failed: it moves to a dot-folder (kept, never taken for a result)."""
    import uuid

    old = _read_record(folder / RUN_RECORD)
    if old is not None and old.get("hash") != current_hash:
        os.rename(folder, folder.with_name(f".{folder.name}.superseded-{uuid.uuid4().hex[:8]}"))


def calibration_target(out: Path, spec: RunSpec,
                       fingerprint: Callable[[str], dict[str, Any]] = file_fingerprint) -> Path:
    """Where the calibration of a grid image or video goes: one folder per distinct file and
    starting camera, named by their content digest (``fingerprint``: a memoised
    :func:`~vass.campaign.hashing.file_fingerprint` when many runs share a grid)."""
    import hashlib

    key = json.dumps({"grid": fingerprint(spec.calibration), "camera": spec.camera},
                     sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return out / "calibrations" / f"{Path(spec.calibration).stem}-{digest}" / "calib.json"


def run_campaign(client: Any, campaign: Campaign, out: Path, options: RunOptions,
                 hashes: dict[str, str], done: dict[str, dict[str, Any]], *,
                 progress: bool = False) -> Outcome:
    """Submit the runs not done yet, collect their records as they finish.

    Each run that fails is said at once, one line ``vass: run NAME failed: REASON`` on stderr,
    and each warning of a run done here as ``vass: warning: run NAME: ...``.  Progress (runs
    and frames) goes to stderr as every command shows it (:func:`vass_base.progress.
    progress_bar`: bars on a terminal, a plain line every tenth of the work in a log file).

    A KeyboardInterrupt (Ctrl-C, or a stop signal raised as one) cancels what is pending and
    returns with ``interrupted`` set (and ``signum``: the signal's number, SIGINT for Ctrl-C);
    the runs finished until then are in place and a next invocation skips them.
    """
    from distributed import as_completed

    todo = [spec for spec in campaign.runs if spec.name not in done]
    records: dict[str, dict[str, Any]] = dict(done)
    runs_bar = progress_bar(len(campaign.runs), "vass: runs", "run", enabled=progress,
                            initial=len(done), position=0, dynamic_ncols=True)
    frame_total = sum(spec.frames or 0 for spec in todo)
    frames_bar = progress_bar(frame_total or None, "vass: frames", "frame", enabled=progress,
                              position=1, dynamic_ncols=True, unit_scale=True)
    # Frames counted per (run, chunk); a run tracked in one pass has the chunk None.
    counts: dict[tuple[str, Any], int] = {}

    def on_frames(event: tuple[float, dict[str, Any]]) -> None:
        message = event[1]
        key, frames = (message.get("run"), message.get("part")), int(message.get("frames", 0))
        if frames > counts.get(key, 0):  # a run retried elsewhere counts from 0 again
            frames_bar.update(frames - counts.get(key, 0))
            counts[key] = frames

    interrupted, signum = False, None
    if todo:
        if progress:
            client.subscribe_topic(FRAMES_TOPIC, on_frames)
        futures = _submit(client, todo, out, options, hashes)
        try:
            for future in as_completed(list(futures)):
                spec = futures[future]
                record = _collect(future, spec, hashes[spec.name])
                records[spec.name] = record
                _keep(out, record)
                counted = sum(n for (run, _), n in counts.items() if run == spec.name)
                if record.get("frames") and record["frames"] > counted:
                    frames_bar.update(record["frames"] - counted)
                    counts[(spec.name, "rest")] = record["frames"] - counted
                runs_bar.update(1)
                _say_record(record, runs_bar)
        except KeyboardInterrupt as exc:
            interrupted, signum = True, getattr(exc, "signum", int(signal.SIGINT))
            client.cancel(list(futures))
        finally:
            if progress:
                with contextlib.suppress(Exception):
                    client.unsubscribe_topic(FRAMES_TOPIC)
    runs_bar.close()
    frames_bar.close()
    ordered = [records[s.name] for s in campaign.runs if s.name in records]
    new = [r for r in ordered if r["name"] not in done]
    return Outcome(records=ordered, done=sum(r["status"] == STATUS_OK for r in new),
                   skipped=len(done), failed=sum(r["status"] == STATUS_FAILED for r in new),
                   interrupted=interrupted, signum=signum,
                   skipped_names=tuple(s.name for s in campaign.runs if s.name in done))


def _say_record(record: dict[str, Any], bar: Any) -> None:
    """A finished run's failure and warnings, one ``vass:`` line each, on stderr (above a
    terminal's bars)."""
    lines = [f"vass: warning: run {record['name']!r}: {' '.join(str(w).split())}"
             for w in record.get("warnings") or []]
    if record["status"] == STATUS_FAILED:
        lines.append(failure_line(record))
    for line in lines:
        write = getattr(bar, "write", None)  # a tqdm bar: print above it
        if write is not None:
            write(line, file=sys.stderr)
        else:
            print(line, file=sys.stderr, flush=True)


def failure_line(record: dict[str, Any], *, earlier: bool = False) -> str:
    """The one line that says a run failed (``earlier``: recorded by an earlier invocation
    with the same inputs, and not run again)."""
    when = (" (recorded earlier with these inputs; --retry-failed runs it again)"
            if earlier else "")
    return f"vass: run {record['name']!r} failed{when}: {record['reason']}"


def _submit(client: Any, todo: list[RunSpec], out: Path, options: RunOptions,
            hashes: dict[str, str]) -> dict[Any, RunSpec]:
    """One task per distinct grid calibration, one per run; the longest videos first."""
    import uuid

    token = uuid.uuid4().hex[:8]
    calibrations: dict[Path, Any] = {}
    futures: dict[Any, RunSpec] = {}
    fingerprint = functools.cache(file_fingerprint)
    for spec in todo:
        calibration: Any = spec.calibration
        if spec.calibration_is_grid:
            target = calibration_target(out, spec, fingerprint)
            if target not in calibrations:
                calibrations[target] = client.submit(
                    calibrate_grid, spec.calibration, spec.camera, str(target), pure=False,
                    key=f"vass-calibrate-{target.parent.name}-{token}", priority=1 << 40)
            calibration = calibrations[target]
        future = client.submit(process_run, spec, calibration, str(out), options,
                               hashes[spec.name], pure=False,
                               key=f"vass-run-{spec.name}-{token}", priority=spec.frames or 0)
        futures[future] = spec
    return futures


def _collect(future: Any, spec: RunSpec, run_hash_: str) -> dict[str, Any]:
    """The run's record, or a failed record when the task itself did not finish."""
    from distributed import KilledWorker

    try:
        return future.result()
    except KilledWorker as exc:
        reason = (f"every worker that ran it died ({one_line(exc)}); the video may need more "
                  "memory than a worker has")
    except Exception as exc:  # the task could not run at all (e.g. vass missing on a worker)
        reason = f"the task did not run: {one_line(exc)}"
    return {"name": spec.name, "hash": run_hash_, "status": STATUS_FAILED, "reason": reason,
            "frames": None, "warnings": [], "transient": True}
