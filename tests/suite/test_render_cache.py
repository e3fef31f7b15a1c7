"""The suite's own machinery: the render cache (tests/helpers/render_cache.py) builds an entry
once however many processes ask for it, hands each caller a private copy, makes a new entry
when what it depends on changes, and takes over a lock left by a dead process; and the test
modules keep the suite's rules (no imports from a conftest, no directory change that outlives
a test)."""

from __future__ import annotations

import multiprocessing
import os
import re
import subprocess
import sys
from pathlib import Path

from helpers import render_cache
from helpers.render_cache import cached_folder, entry_key

TESTS = Path(__file__).resolve().parents[1]


def _build(folder: Path, *, text: str, log: str) -> None:
    """Write ``text`` into ``folder/a.txt`` and append a line to ``log`` (counts the builds)."""
    with open(log, "a", encoding="utf-8") as handle:
        handle.write(f"{os.getpid()}\n")
    (folder / "a.txt").write_text(text)


def test_an_entry_is_built_once_and_each_caller_gets_a_private_copy(tmp_path):
    cache, log = tmp_path / "cache", tmp_path / "builds.log"
    cache.mkdir()
    args = {"text": "one", "log": str(log)}
    first = cached_folder(cache, "x", _build, tmp_path / "first", args=args)
    second = cached_folder(cache, "x", _build, tmp_path / "second", args=args)
    assert log.read_text().count("\n") == 1
    assert (first / "a.txt").read_text() == (second / "a.txt").read_text() == "one"
    (first / "a.txt").write_text("changed by a test")
    assert (cached_folder(cache, "x", _build, tmp_path / "third", args=args) / "a.txt"
            ).read_text() == "one"
    assert not list(first.glob(render_cache.RECIPE))


def test_other_arguments_make_another_entry_and_forget_the_old_one(tmp_path):
    cache, log = tmp_path / "cache", tmp_path / "builds.log"
    cache.mkdir()
    cached_folder(cache, "x", _build, tmp_path / "a", args={"text": "one", "log": str(log)})
    copy = cached_folder(cache, "x", _build, tmp_path / "b", args={"text": "two",
                                                                   "log": str(log)})
    assert (copy / "a.txt").read_text() == "two"
    assert log.read_text().count("\n") == 2
    assert len([p for p in cache.iterdir() if p.name.startswith("x-")]) == 1


def test_the_key_follows_the_render_source(monkeypatch):
    args = {"text": "one", "log": "-"}
    before = entry_key("x", _build, args)
    assert entry_key("x", _build, args) == before
    monkeypatch.setattr(render_cache, "source_digest", lambda files=(): "another renderer")
    assert entry_key("x", _build, args) != before


def test_the_source_digest_covers_the_renderer():
    digest = render_cache.source_digest()
    assert digest != render_cache.source_digest(files=("vass/cli/render.py",))
    assert digest != render_cache.source_digest(packages=("vass_base", "calib"))


def _race(cache: str, into: str, log: str, start) -> None:
    start.wait()
    cached_folder(Path(cache), "race", _slow_build, Path(into), args={"text": "x", "log": log})


def _slow_build(folder: Path, *, text: str, log: str) -> None:
    import time

    _build(folder, text=text, log=log)
    time.sleep(0.5)  # long enough for the other process to find the lock taken


def test_two_processes_asking_at_once_build_it_once(tmp_path):
    cache, log = tmp_path / "cache", tmp_path / "builds.log"
    cache.mkdir()
    context = multiprocessing.get_context("fork")  # the children need no import
    start = context.Event()
    workers = [context.Process(target=_race, args=(str(cache), str(tmp_path / f"copy{k}"),
                                                   str(log), start)) for k in range(2)]
    for worker in workers:
        worker.start()
    start.set()
    for worker in workers:
        worker.join(timeout=120)
        assert worker.exitcode == 0
    assert log.read_text().count("\n") == 1
    assert all((tmp_path / f"copy{k}" / "a.txt").read_text() == "x" for k in range(2))


def test_a_lock_left_by_a_dead_process_is_taken_over(tmp_path):
    cache, log = tmp_path / "cache", tmp_path / "builds.log"
    cache.mkdir()
    args = {"text": "one", "log": str(log)}
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    lock = cache / f"x-{entry_key('x', _build, args)}.lock"
    lock.mkdir()
    (lock / "owner").write_text(dead.stdout.strip())
    copy = cached_folder(cache, "x", _build, tmp_path / "copy", args=args)
    assert (copy / "a.txt").read_text() == "one" and not lock.exists()


def _test_modules() -> list[Path]:
    return sorted(p for p in TESTS.rglob("*.py") if p.name != "conftest.py")


def test_no_test_module_imports_from_a_conftest():
    pattern = re.compile(r"^\s*(from\s+\S*conftest\s+import|import\s+\S*conftest)", re.M)
    offenders = [str(p.relative_to(TESTS)) for p in _test_modules()
                 if pattern.search(p.read_text(encoding="utf-8"))]
    assert not offenders, f"move what they share to tests/helpers/: {offenders}"


def test_no_test_changes_directory_for_good():
    pattern = re.compile(r"\bos\.chdir\(")
    offenders = [str(p.relative_to(TESTS)) for p in TESTS.rglob("*.py")
                 if p != Path(__file__) and pattern.search(p.read_text(encoding="utf-8"))]
    assert not offenders, f"use monkeypatch.chdir or cwd=: {offenders}"
