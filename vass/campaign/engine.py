"""Running a campaign's runs on Dask distributed.

The cluster is an embedded :class:`distributed.LocalCluster` by default (worker processes with
one thread each, sized to the machine: tracking is decode-bound, so one worker per core), or an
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
import json
import os
import sys
from collections.abc import Iterator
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
)
from vass_base.errors import InputError

#: Seconds to wait for an existing scheduler to answer.
CONNECT_TIMEOUT_S = 10


@dataclass
class Outcome:
    """What one invocation did: the records of every run in campaign order, and counts."""

    records: list[dict[str, Any]]
    done: int
    skipped: int
    failed: int
    interrupted: bool = False


def scheduler_address(scheduler: str | None) -> str | None:
    """The scheduler to use: the one given, else ``DASK_SCHEDULER_ADDRESS``, else None (an
    embedded local cluster)."""
    return scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A :class:`distributed.Client` on the given scheduler, or on an embedded local cluster
    of ``workers`` single-threaded worker processes (default: one per core), closed on exit.

    Raises
    ------
    InputError
        The scheduler cannot be reached, or ``workers`` is not a positive number.
    """
    from distributed import Client, LocalCluster

    address = scheduler_address(scheduler)
    if address is not None:
        try:
            client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {address!r} ({one_line(exc)}); "
                             "start one with 'dask scheduler' and 'dask worker', or leave out "
                             "--scheduler (and DASK_SCHEDULER_ADDRESS) for a local cluster"
                             ) from None
        try:
            yield client
        finally:
            client.close()
        return
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1 (got {workers})")
    from dask.system import CPU_COUNT

    cluster = LocalCluster(n_workers=workers or CPU_COUNT, threads_per_worker=1,
                           processes=True, host="127.0.0.1", dashboard_address=None,
                           scheduler_port=0, silence_logs=40)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def gather_with_bar(client: Any, function: Any, items: list[Any], keys: list[str], *,
                    desc: str, unit: str, progress: bool) -> list[Any]:
    """``client.map`` with a tqdm bar (stderr) counting finished tasks; results in order.

    Raises the first task's exception, as :meth:`distributed.Client.gather` does.
    """
    from distributed import as_completed
    from tqdm import tqdm

    futures = client.map(function, items, pure=False, key=keys)
    with tqdm(total=len(futures), desc=desc, unit=unit, disable=not progress,
              file=sys.stderr, dynamic_ncols=True, leave=False) as bar:
        for _ in as_completed(futures):
            bar.update(1)
    return client.gather(futures)


def plan(campaign: Campaign, out: Path, options: RunOptions, *, retry_failed: bool = False
         ) -> tuple[dict[str, str], dict[str, dict[str, Any]]]:
    """Each run's hash, and the records of the runs already done with that hash.

    A run is done when ``OUT/runs/<name>/run.json`` holds its hash, or when it failed with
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
    for spec in campaign.runs:
        inputs = {"video": spec.video, "log": spec.log, "calibration": spec.calibration}
        if spec.marker is not None:
            inputs["marker"] = spec.marker
        hashes[spec.name] = run_hash(inputs, describe(spec), batch_options, fingerprint)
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


def calibration_target(out: Path, spec: RunSpec) -> Path:
    """Where the calibration of a grid image or video goes: one folder per distinct file and
    starting camera, named by their content digest."""
    import hashlib

    key = json.dumps({"grid": file_fingerprint(spec.calibration), "camera": spec.camera},
                     sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return out / "calibrations" / f"{Path(spec.calibration).stem}-{digest}" / "calib.json"


def run_campaign(client: Any, campaign: Campaign, out: Path, options: RunOptions,
                 hashes: dict[str, str], done: dict[str, dict[str, Any]], *,
                 progress: bool = False) -> Outcome:
    """Submit the runs not done yet, collect their records as they finish.

    A KeyboardInterrupt cancels what is pending and returns with ``interrupted`` set; the runs
    finished until then are in place and a next invocation skips them.
    """
    from distributed import as_completed
    from tqdm import tqdm

    todo = [spec for spec in campaign.runs if spec.name not in done]
    records: dict[str, dict[str, Any]] = dict(done)
    runs_bar = tqdm(total=len(campaign.runs), initial=len(done), unit="run", desc="runs",
                    disable=not progress, file=sys.stderr, position=0, dynamic_ncols=True)
    frame_total = sum(spec.frames or 0 for spec in todo)
    frames_bar = tqdm(total=frame_total or None, unit="frame", desc="frames", disable=not progress,
                      file=sys.stderr, position=1, dynamic_ncols=True, unit_scale=True)
    # Frames counted per (run, chunk); a run tracked in one pass has the chunk None.
    counts: dict[tuple[str, Any], int] = {}

    def on_frames(event: tuple[float, dict[str, Any]]) -> None:
        message = event[1]
        key, frames = (message.get("run"), message.get("part")), int(message.get("frames", 0))
        if frames > counts.get(key, 0):  # a run retried elsewhere counts from 0 again
            frames_bar.update(frames - counts.get(key, 0))
            counts[key] = frames

    interrupted = False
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
                if record["status"] == STATUS_FAILED:
                    runs_bar.write(f"vass: run {spec.name!r} failed: {record['reason']}",
                                   file=sys.stderr)
        except KeyboardInterrupt:
            interrupted = True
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
                   interrupted=interrupted)


def _submit(client: Any, todo: list[RunSpec], out: Path, options: RunOptions,
            hashes: dict[str, str]) -> dict[Any, RunSpec]:
    """One task per distinct grid calibration, one per run; the longest videos first."""
    import uuid

    token = uuid.uuid4().hex[:8]
    calibrations: dict[Path, Any] = {}
    futures: dict[Any, RunSpec] = {}
    for spec in todo:
        calibration: Any = spec.calibration
        if spec.calibration_is_grid:
            target = calibration_target(out, spec)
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
