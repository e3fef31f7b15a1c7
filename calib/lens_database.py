"""The bundled GoPro lens database: every mode, resolution and rate of the Gyroflow profiles.

``calib/lens_profiles/gopro/`` is the GoPro folder of the public Gyroflow lens-profile database
(github.com/gyroflow/lens_profiles, commit 886fc616, CC0 1.0; 431 profiles, HERO to HERO13 and
MAX).  Each profile is calibrated at one size (``calib_dimension``) and lists in
``compatible_settings`` the other sizes and frame rates the same lens geometry applies to, each
with its own ``frame_readout_time``.  One :class:`LensEntry` is made per (profile, setting): the
calibrated one and each compatible one, named by Gyroflow's ``identifier`` (e.g.
``gopro-hero5black-wide-2704x1520@29970-no-eis``) or, for the older profiles without one, by a
name of the same form built from the file name.

:func:`entry_intrinsics` gives an entry's camera at its own size (the profile's camera matrix
scaled, see :mod:`calib.rescale`); :func:`find_entries` filters by model, mode, size and rate;
:func:`pick_entry` chooses the entry for what a recording's telemetry says.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

from calib.camera import Intrinsics
from calib.gyroflow import intrinsics_from_gyroflow, measured_readout
from calib.rescale import rescale_intrinsics, same_aspect
from vass_base.errors import InputError

DATABASE_DIR = Path(__file__).parent / "lens_profiles" / "gopro"
# Frame rates that differ by less than this fraction are the same setting (29.97 vs 29.970).
FPS_TOLERANCE = 0.005
# Modes written several ways in the database, by the key of their normalised spelling.
_MODE_ALIASES = {"super": "superview", "superview": "superview", "wide": "wide",
                 "linear": "linear", "narrow": "narrow", "medium": "medium",
                 "maxwide": "maxwide", "max": "max", "hyperview": "hyperview"}
_MODE_WORDS = ("Max Wide", "Linear", "Wide", "Narrow", "Medium", "SuperView", "Superview",
               "HyperView", "Hyperview", "Max")


@dataclass(frozen=True)
class LensEntry:
    """One setting of one profile of the database.

    Attributes
    ----------
    name
        The entry's name, as ``--camera`` takes it.
    model
        Camera model as the profile writes it (``HERO5 Black``).
    mode
        Lens mode (``Linear``, ``Wide``, ...), ``""`` when the profile does not say.
    width, height
        Image size of this setting (px).
    fps
        Frame rate of this setting (frames/s), None if the profile does not say.
    readout_ms
        The setting's ``frame_readout_time`` (ms) as the profile writes it, None if absent.
    note
        The profile's note (``NO-EIS``, ``EIS-Y``, ...).
    file
        The profile's file name in :data:`DATABASE_DIR`.
    calibrated
        True for the size the profile was calibrated at.
    official
        The database marks the profile official.
    digital_lens
        GoPro's digital lens warp the profile needs (``gopro_superview``...), None for none.
    """

    name: str
    model: str
    mode: str
    width: int
    height: int
    fps: float | None
    readout_ms: float | None
    note: str
    file: str
    calibrated: bool
    official: bool
    digital_lens: str | None

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return (self.width, self.height)

    def describe(self) -> str:
        """One line: name, model, mode, size, rate."""
        fps = f"{self.fps:g} fps" if self.fps else "? fps"
        return f"{self.name} ({self.model} {self.mode or '?'} {self.width}x{self.height} {fps})"


def normalise_model(text: str) -> str:
    """A camera model's comparable key: lower case, letters and digits only (``hero5black``)."""
    return re.sub(r"[^a-z0-9]", "", text.lower().replace("gopro", ""))


def normalise_mode(text: str) -> str:
    """A lens mode's comparable key (``Super View`` and ``Superview`` -> ``superview``)."""
    key = re.sub(r"[^a-z]", "", text.lower())
    return _MODE_ALIASES.get(key, key)


def _mode_of(data: dict, file: str) -> str:
    mode = str(data.get("lens_model") or "").strip()
    if mode:
        return mode
    for word in _MODE_WORDS:  # older profiles name the mode only in the file name
        if re.search(rf"(^|[_\s]){re.escape(word)}([_\s]|$)", file):
            return word
    return ""


def _slug(text: str) -> str:
    return re.sub(r"-+", "-", re.sub(r"[^a-z0-9]+", "-", text.lower())).strip("-")


def _fallback_name(model: str, mode: str, width: int, height: int, fps: float | None,
                   note: str) -> str:
    rate = f"@{round(fps * 1000)}" if fps else ""
    parts = ["gopro", _slug(model).replace("-", ""), _slug(mode) or "lens"]
    return "-".join(parts) + f"-{width}x{height}{rate}" + (f"-{_slug(note)}" if note else "")


def _is_warped_setting(name: str, mode: str) -> bool:
    warped = re.search(r"-(super|hyper)", name.lower()) is not None
    return warped and normalise_mode(mode) not in ("superview", "hyperview")


def _entries_of(data: dict, file: str) -> list[LensEntry]:
    """The calibrated setting and every compatible one of a parsed profile."""
    model = str(data.get("camera_model") or "").strip()
    mode = _mode_of(data, file)
    note = str(data.get("note") or "").strip()
    base = {"model": model, "mode": mode, "note": note, "file": file,
            "official": bool(data.get("official")),
            "digital_lens": data.get("digital_lens") or None}
    size = data["calib_dimension"]
    fps = float(data["fps"]) if data.get("fps") else None
    readout = data.get("frame_readout_time")
    own = LensEntry(name=str(data.get("identifier") or "").strip()
                    or _fallback_name(model, mode, int(size["w"]), int(size["h"]), fps, note),
                    width=int(size["w"]), height=int(size["h"]), fps=fps,
                    readout_ms=float(readout) if readout is not None else None,
                    calibrated=True, **base)
    entries = [own]
    for setting in data.get("compatible_settings") or []:
        try:
            w, h = int(setting["width"]), int(setting["height"])
        except (KeyError, TypeError, ValueError):
            continue
        s_fps = float(setting["fps"]) if setting.get("fps") else None
        s_readout = setting.get("frame_readout_time")
        name = str(setting.get("identifier") or "").strip() or _fallback_name(
            model, mode, w, h, s_fps, note)
        setting_base = base
        if _is_warped_setting(name, mode) and not base["digital_lens"]:
            # A SuperView/HyperView setting listed under a Wide 4:3 profile: GoPro's digital
            # warp of that geometry, which the profile's own numbers do not describe.
            warp = "HyperView" if "-hyper" in name.lower() else "SuperView"
            setting_base = {**base, "mode": warp, "digital_lens": f"gopro {warp} (setting)"}
        entries.append(LensEntry(name=name, width=w, height=h, fps=s_fps,
                                 readout_ms=float(s_readout) if s_readout is not None else None,
                                 calibrated=False, **setting_base))
    return entries


@lru_cache(maxsize=1)
def load_database() -> tuple[LensEntry, ...]:
    """Every entry of the bundled database, names made unique (a ``-2`` suffix on repeats)."""
    entries: list[LensEntry] = []
    seen: dict[str, int] = {}
    for path in sorted(DATABASE_DIR.glob("*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        for entry in _entries_of(data, path.name):
            count = seen.get(entry.name, 0) + 1
            seen[entry.name] = count
            entries.append(entry if count == 1 else replace(entry, name=f"{entry.name}-{count}"))
    return tuple(entries)


@lru_cache(maxsize=1)
def _by_name() -> dict[str, LensEntry]:
    return {entry.name: entry for entry in load_database()}


def get_entry(name: str) -> LensEntry | None:
    """The entry called ``name`` (case-insensitive), None if there is none."""
    table = _by_name()
    return table.get(name) or table.get(name.lower())


def find_entries(model: str | None = None, mode: str | None = None,
                 size: tuple[int, int] | None = None, fps: float | None = None
                 ) -> list[LensEntry]:
    """Entries matching every filter given.

    Parameters
    ----------
    model
        Part of the camera model (``hero5`` matches ``HERO5 Black`` and ``HERO5 Session``;
        spaces, case and punctuation are ignored).
    mode
        Lens mode, exact after normalisation (``wide`` does not match ``Max Wide``).
    size
        Image size (px).
    fps
        Frame rate (frames/s), within :data:`FPS_TOLERANCE`.
    """
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        # inf would match every rate (|rate - inf| <= tolerance x inf)
        raise InputError(f"a frame rate must be a positive number of frames/s, got {fps}")
    out = []
    for entry in load_database():
        if model and normalise_model(model) not in normalise_model(entry.model):
            continue
        if mode and normalise_mode(mode) != normalise_mode(entry.mode):
            continue
        if size and entry.size != (int(size[0]), int(size[1])):
            continue
        if fps and not (entry.fps and abs(entry.fps - fps) <= FPS_TOLERANCE * fps):
            continue
        out.append(entry)
    return out


def placeholder_readout(default_readout: float, fps: float | None) -> float:
    """The read-out assumed when a profile gives none: ``default_readout``, or half a frame
    period where that does not fit in one (100 fps and up: a sensor mode at that rate reads in
    under a period, and half is the middle of what is possible)."""
    if fps and default_readout >= 0.9 / fps:
        return 0.5 / fps
    return default_readout


def _profile_data(entry: LensEntry) -> dict:
    return json.loads((DATABASE_DIR / entry.file).read_text(encoding="utf-8"))


def entry_intrinsics(entry: LensEntry | str, default_readout: float) -> Intrinsics:
    """The camera of a database entry at the entry's own size.

    Parameters
    ----------
    entry
        The entry or its name.
    default_readout
        Read-out time (s) used when the entry's is a placeholder (see :func:`measured_readout`).

    Raises
    ------
    InputError
        Unknown name, or a profile that needs GoPro's SuperView/HyperView digital warp, which
        this camera model does not include.
    """
    if isinstance(entry, str):
        found = get_entry(entry)
        if found is None:
            raise InputError(f"no lens database entry {entry!r}; list them with 'vass cameras' "
                             "(filter with --model, --mode, --size, --fps)")
        entry = found
    if entry.digital_lens:
        raise InputError(f"{entry.name} needs GoPro's {entry.digital_lens} digital lens, which "
                         "vass's camera model does not include; film in Linear or Wide mode")
    base = intrinsics_from_gyroflow(_profile_data(entry), name=entry.name)
    scaled = rescale_intrinsics(base, entry.width, entry.height, what=entry.name)
    readout = measured_readout(entry.readout_ms, entry.fps)
    if readout is None:
        readout = placeholder_readout(default_readout, entry.fps)
    return replace(scaled, name=entry.name, readout_time=readout,
                   exposure_time=1.0 / entry.fps if entry.fps else scaled.exposure_time)


def entries_that_fit(size: tuple[int, int], model: str | None = None,
                     mode: str | None = None, limit: int = 6) -> list[LensEntry]:
    """Entries for an image of ``size``: of the same model and mode (then model) at that size,
    then of that aspect; else any at that size or aspect.  Warped (SuperView) entries are left
    out.  Used in the message that refuses a profile of another aspect.
    """
    tries = ({"model": model, "mode": mode}, {"model": model}) if model else ()
    for filters in tries:  # the same camera first: this size, then this aspect
        for exact in (True, False):
            found = [e for e in find_entries(**filters)
                     if not e.digital_lens and (e.size == tuple(size) if exact
                                                else same_aspect(e.size, size))]
            if found:
                return found[:limit]
    found = [e for e in find_entries(size=size) if not e.digital_lens]
    return found[:limit] or [e for e in load_database()
                             if not e.digital_lens and same_aspect(e.size, size)][:limit]


def entry_stabilised(entry: LensEntry) -> bool | None:
    """Whether a profile was calibrated with electronic stabilisation: True (``EIS-Y``, ``EIS``),
    False (``NO-EIS``), None when its name and note do not say."""
    words = re.findall(r"[a-z]+(?:-[a-z]+)?", (entry.note + " " + entry.name).lower())
    if any(w in ("no-eis", "noeis") for w in words):
        return False
    if any(w in ("eis-y", "eis", "eis-on") for w in words):
        return True
    return None


def eis_rank(entry: LensEntry, stabilised: bool | None) -> int:
    """0 a profile of the recording's stabilisation (or the recording does not say), 1 a
    profile that does not say, 2 a profile of the other stabilisation."""
    if stabilised is None:
        return 0
    known = entry_stabilised(entry)
    return 1 if known is None else 0 if known == bool(stabilised) else 2


def _eis_words(entry: LensEntry, stabilised: bool | None) -> str:
    rank = eis_rank(entry, stabilised)
    state = "on" if stabilised else "off"
    if rank == 2:
        return (f", stabilisation {state} but the database has no such {entry.model} profile "
                "of this size and rate: this one's geometry may not fit")
    return f", stabilisation {state}" if stabilised is not None and rank == 0 else ""


def pick_entry(model: str, mode: str | None, size: tuple[int, int], fps: float | None,
               stabilised: bool | None = None) -> tuple[LensEntry | None, str]:
    """The entry a recording's telemetry points to, and a sentence saying why.

    Preference, in order: same model (normalised, exact), same lens mode (when the telemetry
    gives one), same size (else the same aspect, scaled), same frame rate (else the nearest),
    the stabilisation the file records (NO-EIS when off), the profile's own calibrated size, a
    profile marked official.
    """
    key = normalise_model(model)
    candidates = [e for e in load_database()
                  if normalise_model(e.model) == key and not e.digital_lens]
    if not candidates:
        return None, f"the database has no profile of a {model}"
    if mode:
        moded = [e for e in candidates if normalise_mode(e.mode) == normalise_mode(mode)]
        if not moded:
            modes = sorted({e.mode for e in candidates if e.mode})
            return None, (f"the database has no {model} profile in {mode} mode "
                          f"(it has {', '.join(modes) or 'no named mode'})")
        candidates = moded
    exact = [e for e in candidates if e.size == tuple(size)]
    pool = exact or [e for e in candidates if same_aspect(e.size, size)]
    if not pool:
        return None, (f"no {model} {mode or ''} profile is {size[0]}x{size[1]} or of its aspect"
                      ).replace("  ", " ")

    def rank(e: LensEntry) -> tuple:
        rate_error = abs(e.fps - fps) / fps if (e.fps and fps) else 1.0
        # Among the profiles of the recording's rate, the one of the stabilisation the file
        # records wins, before the nearest rate (59.94006 against 59.94 is no reason to take a
        # stabilised profile's crop and warp); a profile of another rate only when none is of
        # this rate (its read-out would be another sensor timing's).
        return (rate_error > FPS_TOLERANCE, eis_rank(e, stabilised), rate_error,
                not e.calibrated, not e.official, e.name)

    best = min(pool, key=rank)
    how = "same size" if exact else f"scaled from {best.width}x{best.height}"
    rate = "same rate" if best.fps and fps and abs(best.fps - fps) <= FPS_TOLERANCE * fps \
        else f"nearest rate {best.fps:g} fps" if best.fps else "rate not given"
    eis = _eis_words(best, stabilised)
    return best, f"{model}, {mode or 'mode not recorded'}, {how}, {rate}{eis}"
