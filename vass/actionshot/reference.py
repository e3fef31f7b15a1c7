"""The reference path of a run, placed on the camera's floor frame for an action shot.

A run's ``log.csv`` gives the controller's reference ``x_r, y_r`` (of the controlled body point,
in the log's frame, on the robot's clock) and ``phase``.  To draw it where the LED should appear:

1. **Which point.**  The LED sits at a lever arm ``l`` from the controlled point, in the robot
   frame (``meta.json`` ``led.offset_m``, or the alignment's ``lever_arm_m``); along the reference
   the robot faces the reference's direction of travel, so the LED's reference is
   ``p_r + R(theta_r) l`` with ``theta_r = atan2(dy_r, dx_r)``.
2. **Which frame.**  The log's frame is not the camera's: ``vass align``'s ``alignment.json``
   holds the map ``q = translation + scale R(rotation) p`` (log -> camera floor frame, the same
   convention as :mod:`vass.alignment`).  Without it the log's frame is taken as the floor frame,
   which holds for the simulator's runs drawn with the renderer's ``camera.json``, but not in
   general: a ``calib.json`` from ``vass calibrate`` puts its origin on a grid intersection of its
   choice and its x axis along either grid direction, and a real robot's odometry starts
   wherever the robot stood.  The action shot says which placement it used.
3. **Which clock.**  Track times are video times; ``alignment.json``'s ``time_offset_s`` (add to
   log time to get video time) or a given clock offset maps them to the log's phases.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from vass_base.errors import InputError


@dataclass(frozen=True)
class Placement:
    """How the log's frame and clock map onto the camera's.

    Attributes
    ----------
    rotation
        Angle of the log frame in the floor frame (rad).
    translation
        (2,) offset (m).
    scale
        Log units to metres.
    time_offset
        Add to log time to get video time (s).
    lever_arm
        (2,) LED position relative to the controlled point, robot frame (m).
    source
        Where the placement came from, for the figure's caption.
    """

    rotation: float = 0.0
    translation: tuple[float, float] = (0.0, 0.0)
    scale: float = 1.0
    time_offset: float = 0.0
    lever_arm: tuple[float, float] = (0.0, 0.0)
    source: str = "log frame taken as the floor frame, clocks taken as equal"

    def to_floor(self, xy: np.ndarray) -> np.ndarray:
        """Log-frame points (N, 2) in the floor frame (N, 2)."""
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        xy = np.asarray(xy, dtype=float)
        rotated = np.stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]], axis=1)
        return np.asarray(self.translation) + self.scale * rotated


@dataclass(frozen=True)
class ReferencePath:
    """A run's reference for the LED, in the floor frame.

    Attributes
    ----------
    t
        (N,) log times (s).
    xy
        (N, 2) LED reference positions in the floor frame (m).
    phase
        (N,) phase numbers (1, 2, 3 for the paper's cycles; 0 if the log has none).
    placement
        The placement used.
    """

    t: np.ndarray
    xy: np.ndarray
    phase: np.ndarray
    placement: Placement

    def phase_at(self, log_time: np.ndarray) -> np.ndarray:
        """Phase number at log times (nearest earlier log row; 0 outside the log)."""
        log_time = np.asarray(log_time, dtype=float)
        index = np.searchsorted(self.t, log_time, side="right") - 1
        inside = (index >= 0) & (log_time <= self.t[-1]) & np.isfinite(log_time)
        out = np.zeros(len(log_time), dtype=int)
        out[inside] = self.phase[index[inside]]
        return out


def read_placement(alignment: str | Path | None = None, meta: str | Path | None = None,
                   clock_offset: float | None = None) -> Placement:
    """A :class:`Placement` from an ``alignment.json`` and/or a run's ``meta.json``.

    Parameters
    ----------
    alignment
        ``vass align``'s ``alignment.json`` (rotation, translation, scale, time offset and, if
        fitted, the lever arm).
    meta
        A run's ``meta.json``, for the LED's lever arm ``led.offset_m`` when the alignment does
        not give one.
    clock_offset
        Video time minus log time (s), when there is no alignment.
    """
    placement = Placement()
    if alignment is not None:
        data = _read_json(alignment, "alignment file", "run vass align")
        try:
            placement = Placement(
                rotation=float(data.get("rotation_rad", 0.0)),
                translation=tuple(float(v) for v in data.get("translation_m", (0.0, 0.0)))[:2],
                scale=float(data.get("scale", 1.0) or 1.0),
                time_offset=float(data.get("time_offset_s", 0.0)),
                lever_arm=tuple(float(v) for v in data.get("lever_arm_m", (0.0, 0.0)))[:2],
                source=f"placed by {Path(alignment).name}")
        except (TypeError, ValueError) as exc:
            raise InputError(f"alignment file {str(alignment)!r} has a malformed transform "
                             f"({exc}); run vass align again") from None
    elif clock_offset is not None:
        placement = Placement(time_offset=float(clock_offset),
                              source=f"log frame taken as the floor frame, clock offset "
                                     f"{clock_offset:+.3f} s")
    if meta is not None and not any(placement.lever_arm):
        data = _read_json(meta, "run metadata", "give the meta.json of the run")
        offset = (data.get("led") or {}).get("offset_m")
        if offset is not None:
            try:
                lever = (float(offset[0]), float(offset[1]))
            except (TypeError, ValueError, IndexError):
                raise InputError(f"run metadata {str(meta)!r}: led.offset_m must be [dx, dy] "
                                 "in metres") from None
            placement = Placement(placement.rotation, placement.translation, placement.scale,
                                  placement.time_offset, lever, placement.source)
    return placement


def reference_from_log(log: pd.DataFrame | str | Path, placement: Placement) -> ReferencePath:
    """The LED's reference path of a run's log, in the floor frame.

    Parameters
    ----------
    log
        ``log.csv`` (path or DataFrame) with ``t, x_r, y_r`` and optionally ``phase``.
    placement
        How the log maps onto the floor frame (:func:`read_placement`).
    """
    if not isinstance(log, pd.DataFrame):
        path = Path(log)
        try:
            log = pd.read_csv(path, skipinitialspace=True)
        except FileNotFoundError:
            raise InputError(f"log {str(path)!r} does not exist") from None
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
            raise InputError(f"log {str(path)!r} is not a readable CSV; give a run's log.csv"
                             ) from None
    missing = [c for c in ("t", "x_r", "y_r") if c not in log.columns]
    if missing:
        raise InputError(f"the log has no column {', '.join(missing)}; the action shot's "
                         "reference needs a run's log.csv (t, x_r, y_r)")
    t = log["t"].to_numpy(dtype=float)
    xy = log[["x_r", "y_r"]].to_numpy(dtype=float)
    phase = log["phase"].to_numpy(dtype=int) if "phase" in log.columns else np.zeros(len(t), int)
    if any(placement.lever_arm):
        heading = np.arctan2(np.gradient(xy[:, 1], t), np.gradient(xy[:, 0], t))
        lx, ly = placement.lever_arm
        xy = xy + np.stack([np.cos(heading) * lx - np.sin(heading) * ly,
                            np.sin(heading) * lx + np.cos(heading) * ly], axis=1)
    return ReferencePath(t=t, xy=placement.to_floor(xy), phase=phase, placement=placement)


def _read_json(path: str | Path, what: str, hint: str) -> dict:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{what} {str(path)!r} does not exist; {hint}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{what} {str(path)!r} is not readable JSON ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{what} {str(path)!r} does not hold a JSON object")
    return data
