"""The lit grid from a video or an image file: pick the lit frames and average them.

A calibration video starts (or ends) with the room lights on over the grid, then the lights go
out for the run.  A frame is *lit* when its mean luma is at least :data:`LIT_LEVEL` of full
scale and it has contrast; the first run of lit frames is taken, frames whose mean level is
within :data:`LEVEL_TOLERANCE` of the run's brightest (so the ones caught while the lamps warm
up or the auto exposure settles are left out), at most ``max_frames`` of them, and averaged:
averaging N frames of a static scene divides the sensor noise by sqrt(N).

Frames come from :mod:`vass.video` (the project's one reader: PyAV, luma plane, presentation
times).  Luma is scaled to [0, 1] with the stream's range (limited-range 16-235 or full).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from vass_base.errors import InputError
from vass_base.native_output import native_stderr_captured

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".webp", ".pgm", ".ppm")
# Mean luma (fraction of full scale) from which a frame counts as lit.  A dark-room frame is a
# few percent (the LED and the black level); a lit floor is tens of percent.
LIT_LEVEL = 0.12
# Standard deviation (fraction of full scale) a lit grid frame at least has (tape vs floor).
LIT_CONTRAST = 0.02
# Lit frames whose mean level is within this fraction of the brightest lit frame are averaged.
LEVEL_TOLERANCE = 0.05
DEFAULT_MAX_FRAMES = 30


@dataclass(frozen=True)
class LitImage:
    """The image to calibrate from, and where it came from.

    Attributes
    ----------
    image : (H, W) float32 or (H, W, 3) array
        Grey levels in [0, 1] (video) or the image file's pixels (RGB).
    source
        The file.
    kind
        ``"image"`` or ``"video"``.
    frames : list of int
        Video frames averaged (empty for an image).
    times : list of float
        Their presentation times (s).
    scanned
        Video frames decoded to find them.
    lit_runs
        Runs of lit frames met in the frames decoded (video only).
    """

    image: np.ndarray
    source: str
    kind: str
    frames: list[int] = field(default_factory=list)
    times: list[float] = field(default_factory=list)
    scanned: int = 0
    lit_runs: int = 0

    def describe(self) -> dict:
        """JSON-ready description for ``calib.json``."""
        out: dict = {"file": self.source, "kind": self.kind}
        if self.kind == "video":
            out.update({"frames": self.frames, "times_s": [round(t, 6) for t in self.times],
                        "frames_scanned": self.scanned})
        return out


def is_image_file(path: str | Path) -> bool:
    """Whether ``path`` names a still image (by its suffix)."""
    return Path(path).suffix.lower() in IMAGE_SUFFIXES


def read_image(path: str | Path) -> LitImage:
    """An image file as an RGB (or grey) array.

    Raises
    ------
    InputError
        If the file is missing or not an image OpenCV can read.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"image {str(path)!r} does not exist")
    with native_stderr_captured():  # libpng's own "Read Error" line on a truncated file
        data = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if data is None:
        if path.is_dir():
            raise InputError(f"{str(path)!r} is a folder; give the image or video of the grid")
        if not os.access(path, os.R_OK):
            raise InputError(f"{str(path)!r} cannot be read (permission denied); check its "
                             "permissions")
        raise InputError(f"cannot read {str(path)!r} as an image (PNG, JPEG, TIFF, ...): it "
                         "is damaged or of another kind; export the grid frame again")
    if data.ndim == 3 and data.shape[2] == 4:
        data = data[:, :, :3]
    if data.ndim == 3:
        data = np.ascontiguousarray(data[:, :, ::-1])  # OpenCV's BGR -> RGB
    return LitImage(image=data, source=str(path), kind="image")


def _frame_level(luma: np.ndarray, black: float, scale: float) -> tuple[float, float]:
    """Mean and standard deviation of a frame's luma (fraction of full scale), from every
    8th pixel of every 8th row (the statistics of a few hundred thousand pixels)."""
    sample = (luma[::8, ::8].astype(np.float32) - black) / scale
    return float(sample.mean()), float(sample.std())


def pick_lit_frames(path: str | Path, frame: int | None = None,
                    max_frames: int = DEFAULT_MAX_FRAMES, progress: bool = False,
                    single_file: bool = False, last_run: bool = False) -> LitImage:
    """The average of the lit frames at the start of a video (or one chosen frame).

    Parameters
    ----------
    path
        The video.
    frame
        Take only this frame (0-based, in presentation order) instead of searching.
    max_frames
        Average at most this many lit frames.
    progress
        Show a progress bar on stderr while scanning (if stderr is a terminal).
    single_file
        Read only ``path``, not every chapter of its GoPro recording.
    last_run
        Average the last run of lit frames instead of the first (the grid filmed again after
        the runs; the whole video is decoded).  ``lit_runs`` of the result counts the runs.

    Raises
    ------
    InputError
        No lit frame in the video, or ``frame`` beyond its end.
    """
    from vass.video.chapters import open_recording
    from vass_base.progress import progress_bar

    if max_frames < 1:
        raise InputError(f"the number of frames to average must be at least 1, got {max_frames}")
    if frame is not None and frame < 0:
        raise InputError(f"the frame number must be 0 or more, got {frame}")
    with open_recording(path, single_file=single_file) as video:
        info = video.info
        black = 0.0 if info.full_range else 16.0 * (info.luma_max + 1) / 256
        white = float(info.luma_max) if info.full_range else 235.0 * (info.luma_max + 1) / 256
        scale = white - black
        total = info.frame_count if frame is None else frame + 1
        bar = progress_bar(total, "looking for lit frames", "frame", enabled=progress,
                           leave=False)
        kept: list[np.ndarray] = []
        levels: list[float] = []
        indices: list[int] = []
        times: list[float] = []
        scanned = 0
        brightest = 0.0
        runs, in_run = 0, False
        try:
            for item in video.frames():
                scanned += 1
                bar.update(1)
                if frame is not None:
                    if item.index == frame:
                        kept.append(item.luma.copy())
                        indices.append(item.index)
                        times.append(item.time)
                        levels.append(_frame_level(item.luma, black, scale)[0])
                        break
                    continue
                level, contrast = _frame_level(item.luma, black, scale)
                brightest = max(brightest, level)
                lit = level >= LIT_LEVEL and contrast >= LIT_CONTRAST
                if lit:
                    if not in_run:
                        runs += 1
                        if last_run:  # a later run replaces the earlier one
                            kept, levels, indices, times = [], [], [], []
                    in_run = True
                    # Keep a few more than needed so the tolerance can drop the dim ones.
                    if len(kept) < 2 * max_frames:
                        kept.append(item.luma.copy())
                        levels.append(level)
                        indices.append(item.index)
                        times.append(item.time)
                    if len(kept) >= 2 * max_frames and not last_run:
                        break
                else:
                    in_run = False
                    if kept and not last_run:
                        break  # the lights went out: the lit run is over
        finally:
            bar.close()
    if video.stop is not None and not kept:
        raise InputError(video.stop.message(str(path)))
    if frame is not None and not kept:
        raise InputError(f"{path} has only {scanned} frames; frame {frame} is beyond its end")
    if not kept:
        raise InputError(f"no lit frame in {path} ({scanned} frames, brightest mean level "
                         f"{100 * brightest:.0f} % of full scale): film the floor grid with the "
                         "lights on, or give an image of it")
    levels_arr = np.asarray(levels)
    chosen = np.flatnonzero(levels_arr >= (1 - LEVEL_TOLERANCE) * levels_arr.max())[:max_frames]
    total_image = np.zeros(kept[0].shape, dtype=np.float64)
    for k in chosen:
        total_image += kept[k]
    image = ((total_image / len(chosen) - black) / scale).clip(0.0, 1.0).astype(np.float32)
    return LitImage(image=image, source=str(path), kind="video",
                    frames=[indices[k] for k in chosen], times=[times[k] for k in chosen],
                    scanned=scanned, lit_runs=runs)


def load_lit_image(path: str | Path, frame: int | None = None,
                   max_frames: int = DEFAULT_MAX_FRAMES, progress: bool = False,
                   single_file: bool = False) -> LitImage:
    """The lit grid from an image file or a video (see :func:`pick_lit_frames`).

    Parameters
    ----------
    path
        Image file or video.
    frame
        Video only: this frame (0-based) instead of searching for the lit ones.
    max_frames
        Video only: average at most this many lit frames.
    progress
        Progress bar while scanning a video.
    single_file
        Video only: read that file, not every chapter of its GoPro recording.
    """
    if is_image_file(path):
        if frame is not None:
            raise InputError("a frame number applies to videos; the input is an image")
        return read_image(path)
    return pick_lit_frames(path, frame=frame, max_frames=max_frames, progress=progress,
                           single_file=single_file)
