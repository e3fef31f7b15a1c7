"""Electronic stabilisation (GoPro HyperSmooth, EIS): found, refused, or carried as a note.

A stabilised recording is warped frame by frame (the camera crops and re-projects each frame
to cancel its shake), so no single calibration maps its pixels to the floor.  ``vass
calibrate`` and ``vass track`` refuse such a recording unless ``--allow-stabilised``; then
every result made from it says ``reliable: false`` with the reason (:data:`RELIABLE_KEY`,
:data:`NOTES_KEY` in calib.json and track.json; ``vass align`` carries them into
alignment.json).

Two ways to know:

- the GoPro telemetry (:func:`recording_stabilisation`): the per-frame payloads' ``EISA``
  (HERO5-6: ``N`` off, ``Y`` on) and the HERO7-and-later MP4 header's ``EISE`` (``Y``/``N``)
  and ``EISA`` (``HS EIS`` HyperSmooth, ``N/A``...), read by :mod:`vass.video.telemetry`;
- static lights that jitter (:func:`static_light_jitter`): on per-frame positions of lights
  that do not move, a warp shows as a frame-to-frame scatter far above the centroid noise with
  no trend.  ``vass track`` feeds it the static lights it watches for camera motion
  (:mod:`vass.tracking.camera_watch`, their noise measured from the angles between them) and
  refuses a jittering video as it refuses one whose telemetry says stabilised; ``vass
  calibrate`` (a lit grid, no light) is not checked this way (see docs/filming.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vass_base.errors import InputError

#: calib.json / track.json keys of the verdict; alignment.json has the same two.
RELIABLE_KEY = "reliable"
NOTES_KEY = "reliability_notes"
#: A static light's frame-to-frame scatter above this many times its centroid noise is a warp.
#: For noise alone the robust scatter estimate is the noise within ~1/sqrt(frames) (15 % at 50
#: frames), so a factor 3 is never reached by noise; a warp of 0.1 px over 0.02 px of centroid
#: noise is 5 times.
JITTER_FACTOR = 3.0
MIN_JITTER_FRAMES = 20


@dataclass(frozen=True)
class StabilisationCheck:
    """What a recording says about its stabilisation.

    Attributes
    ----------
    stabilised
        On (True), off (False), not recorded (None).
    source
        Where that came from (``"GoPro telemetry"``), None when nothing said.
    """

    stabilised: bool | None
    source: str | None


def recording_stabilisation(path: str | Path, *, single_file: bool = False
                            ) -> StabilisationCheck:
    """The stabilisation of a video from its GoPro telemetry (None without telemetry).

    Parameters
    ----------
    path
        A video (any chapter of a GoPro recording).
    single_file
        Read only that file, not every chapter of its recording.
    """
    from vass.video.telemetry import has_gpmf

    if not has_gpmf(path):
        return StabilisationCheck(None, None)
    from vass.video.chapters import chapter_infos
    from vass.video.recording import recording_chapters, recording_telemetry

    chapters = recording_chapters(path, single_file)
    try:
        telemetry = recording_telemetry(chapters, chapter_infos(chapters))
    except InputError:
        # damaged telemetry (a truncated file): not known; the tracker and the calibration say
        # themselves that it cannot be read, and go on with the file's other timing sources
        return StabilisationCheck(None, None)
    if telemetry is None or telemetry.stabilised is None:
        return StabilisationCheck(None, None)
    return StabilisationCheck(bool(telemetry.stabilised), "GoPro telemetry (EISE/EISA)")


def stabilised_note(video: str | Path, source: str) -> str:
    """The reliability note of a result made from a stabilised recording."""
    return (f"{Path(video).name} was filmed with electronic stabilisation on (its {source} "
            "says so): each frame is warped, so no single calibration holds and positions may "
            "be wrong by millimetres")


def check_stabilisation(video: str | Path, *, allow: bool, single_file: bool = False
                        ) -> str | None:
    """Refuse a stabilised recording, or return the note its results carry.

    Parameters
    ----------
    video
        The video to be calibrated from or tracked.
    allow
        ``--allow-stabilised``: go on, and return the note instead of refusing.
    single_file
        Read only that file, not every chapter of its recording.

    Returns
    -------
    str or None
        None when the recording is not known to be stabilised; the note when it is and
        ``allow``.

    Raises
    ------
    InputError
        The recording is stabilised and not ``allow``.
    """
    check = recording_stabilisation(video, single_file=single_file)
    if not check.stabilised:
        return None
    if not allow:
        raise InputError(f"{Path(video).name} was filmed with electronic stabilisation on "
                         f"(HyperSmooth/EIS, says its {check.source}): each frame is warped "
                         "and no calibration holds; film again with stabilisation off, or "
                         "pass --allow-stabilised for results marked unreliable")
    return stabilised_note(video, check.source)


def mark_unreliable(record: dict, notes: list[str]) -> dict:
    """``record`` (a calib.json's extra fields, a track.json's summary) with ``reliable:
    false`` and ``notes`` added to its reliability notes; unchanged without notes."""
    if not notes:
        return record
    kept = [n for n in record.get(NOTES_KEY, []) if isinstance(n, str)]
    record[RELIABLE_KEY] = False
    record[NOTES_KEY] = list(dict.fromkeys(kept + list(notes)))
    return record


def inherited_notes(record: dict | None, what: str) -> list[str]:
    """The reliability notes an input (calib.json's fields, track.json) passes on, each
    prefixed by ``what`` (``"the calibration"``); empty when it is reliable."""
    if not isinstance(record, dict) or record.get(RELIABLE_KEY, True) is not False:
        return []
    notes = [n for n in record.get(NOTES_KEY, []) if isinstance(n, str)]
    return [f"{what}: {n}" for n in notes] or [f"{what} is marked unreliable"]


@dataclass(frozen=True)
class JitterVerdict:
    """What :func:`static_light_jitter` found.

    Attributes
    ----------
    stabilised
        The lights jitter far above their noise (True), not (False), too few frames (None).
    jitter_px
        Per light, the robust frame-to-frame scatter of its position (px, per axis).
    noise_px
        Per light, the centroid noise it is compared with (px, per axis).
    """

    stabilised: bool | None
    jitter_px: np.ndarray
    noise_px: np.ndarray


def _robust_sigma(values: np.ndarray, axis: int = 0) -> np.ndarray:
    """Standard deviation from the median absolute deviation (a step or outlier ignored)."""
    median = np.nanmedian(values, axis=axis, keepdims=True)
    return 1.4826 * np.nanmedian(np.abs(values - median), axis=axis)


def static_light_jitter(positions: np.ndarray, *, noise_px: float | np.ndarray | None = None,
                        factor: float = JITTER_FACTOR) -> JitterVerdict:
    """Whether lights that do not move jitter frame to frame, as under stabilisation.

    A light's jitter is the robust scatter of its frame-to-frame position changes divided by
    sqrt(2) (equal to its noise for a still image): a knock is one large change and a slow sag
    a tiny one each frame, so neither counts, while a per-frame warp moves it every frame.

    Parameters
    ----------
    positions : (F, N, 2) array
        Pixel positions (px) of N static lights in F consecutive frames (NaN where not seen).
    noise_px
        Each light's centroid noise (px, per axis; a scalar for all).  None: from the
        differences between lights (a warp moves neighbouring lights alike, noise does not),
        which needs two lights or more.
    factor
        Jitter above ``factor`` times the noise counts as a warp.

    Returns
    -------
    JitterVerdict
        ``stabilised`` is True when most lights jitter above ``factor`` times their noise.

    Raises
    ------
    ValueError
        Positions not (F, N, 2), or one light without ``noise_px``.
    """
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 3 or positions.shape[2] != 2:
        raise ValueError(f"positions must be (frames, lights, 2), got {positions.shape}")
    frames, lights, _ = positions.shape
    steps = np.diff(positions, axis=0)
    jitter = np.nanmean(_robust_sigma(steps, axis=0), axis=-1) / np.sqrt(2)
    if noise_px is None:
        if lights < 2:
            raise ValueError("one static light needs its centroid noise (noise_px)")
        relative = steps - np.nanmedian(steps, axis=1, keepdims=True)  # the common warp removed
        # the median of N lights' steps carries ~1.25/sqrt(N) of one light's noise; its removal
        # leaves each light's relative step with sqrt(1 - 1/N) of it (close enough for N >= 2)
        noise = np.nanmean(_robust_sigma(relative, axis=0), axis=-1) / np.sqrt(2)
        noise = noise / np.sqrt(max(1.0 - 1.0 / lights, 0.5))
    else:
        noise = np.broadcast_to(np.asarray(noise_px, dtype=float), (lights,)).copy()
    if frames < MIN_JITTER_FRAMES:
        return JitterVerdict(None, jitter, noise)
    above = jitter > factor * np.maximum(noise, 1e-6)
    return JitterVerdict(bool(above.sum() * 2 > lights), jitter, noise)
