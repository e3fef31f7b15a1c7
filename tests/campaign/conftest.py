"""Shared footage of the campaign tests: two short simulated runs (HOST and ST, 4 s) filmed at a
quarter of 2.7K (676x380), each run twice in a campaign of four, and the same four runs done
one by one with ``vass track`` and ``vass align`` (the reference the campaign must equal)."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest
from helpers.render_cache import CLI_RENDER, cached_folder

from vass.cli.main import main

RUN_SECONDS = "4"
#: The four runs of the campaign: name -> (clip, labels).
RUNS = {"host-1": ("host", {"controller": "host", "repetition": "1"}),
        "host-2": ("host", {"controller": "host", "repetition": "2"}),
        "st-1": ("st", {"controller": "st", "repetition": "1"}),
        "st-2": ("st", {"controller": "st", "repetition": "2"})}


@dataclass
class Footage:
    """The campaign folder: ``clips[name]`` holds ``run/`` and ``footage/video.mp4`` (+
    camera.json), ``campaign`` the CAMPAIGN.csv of the four runs."""

    folder: Path
    clips: dict[str, Path]
    campaign: Path


def _make_clip(folder: Path, controller: str) -> Path:
    run = folder / "run"
    assert main(["simulate", "--controller", controller, "--duration", RUN_SECONDS, "-o",
                 str(run), "--quiet"]) == 0
    assert main(["render", str(run), "--scale", "4", "-o", str(folder / "footage" / "video.mp4"),
                 "--quiet"]) == 0
    return folder


def write_campaign(path: Path, clips: dict[str, Path], runs: dict, extra: str = "") -> Path:
    """A CAMPAIGN.csv of ``runs`` (name -> (clip, labels)) with paths relative to its folder."""
    lines = ["name,video,log,calibration,controller,repetition"]
    for name, (clip, labels) in runs.items():
        base = os.path.relpath(clips[clip], path.parent)
        lines.append(f"{name},{base}/footage/video.mp4,{base}/run/log.csv,"
                     f"{base}/footage/camera.json,{labels['controller']},{labels['repetition']}")
    path.write_text("\n".join(lines) + "\n" + extra, encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def footage(tmp_path_factory, render_cache) -> Footage:
    folder = tmp_path_factory.mktemp("campaign")
    clips = {c: cached_folder(render_cache, f"batch-{c}", _make_clip, folder / c,
                              args={"controller": c}, files=CLI_RENDER)
             for c in ("host", "st")}
    campaign = write_campaign(folder / "campaign.csv", clips, RUNS)
    return Footage(folder, clips, campaign)


@pytest.fixture(scope="session")
def one_by_one(footage, tmp_path_factory) -> pd.DataFrame:
    """The headline of each clip tracked and aligned one at a time, as a user would with
    ``vass track`` and ``vass align``; one row per campaign run (name as index)."""
    import json

    from vass.campaign.summary import headline

    out = tmp_path_factory.mktemp("one-by-one")
    rows = {}
    for clip, folder in footage.clips.items():
        track = out / f"{clip}.csv"
        video = folder / "footage" / "video.mp4"
        assert main(["track", str(video), "--calib", str(folder / "footage" / "camera.json"),
                     "-o", str(track), "--quiet"]) == 0
        assert main(["align", str(track), str(folder / "run" / "log.csv"), "-o",
                     str(out / clip), "--quiet", "--no-figures", "--bag", "none"]) == 0
        report = json.loads((out / clip / "alignment.json").read_text())
        rows[clip] = headline(report)
    return pd.DataFrame({name: rows[clip] for name, (clip, _) in RUNS.items()}).T


@pytest.fixture(scope="session")
def local_campaign(footage, tmp_path_factory):
    """The campaign of four runs and a fifth whose log is not a log, on an embedded cluster of
    two workers: ``(summary, out folder, seconds)``."""
    import vass

    folder = tmp_path_factory.mktemp("local")
    bad_log = folder / "not-a-log.csv"
    bad_log.write_text("a,b\n1,2\n", encoding="utf-8")
    campaign = folder / "campaign.csv"
    write_campaign(campaign, footage.clips, RUNS,
                   extra=f"broken,{footage.clips['st']}/footage/video.mp4,{bad_log},"
                         f"{footage.clips['st']}/footage/camera.json,st,1\n")
    start = time.perf_counter()
    summary = vass.batch(campaign, folder / "out", workers=2).summary
    return summary, folder / "out", time.perf_counter() - start, campaign
