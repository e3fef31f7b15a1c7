"""What :func:`vass.track` returns: the track, a marker track's lights, and how it was made.

:class:`TrackResult` holds the tables of ``track.csv`` and ``lights.csv`` and the description
that ``track.json`` records; :meth:`TrackResult.write` writes the three files as ``vass track``
does (docs/design.md, "track.csv and what is beside it").
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from vass.formats.track_csv import (
    lights_path,
    write_lights_csv,
    write_track_csv,
    write_track_sidecar,
)
from vass_base.atomic import partial_path


@dataclass
class TrackResult:
    """A track and how it was made.

    Attributes
    ----------
    table : DataFrame
        The ``track.csv`` table: ``frame, t, u, v, x, y, flag, sigma_x, sigma_y`` (times in s
        on the video clock, ``u, v`` in px, ``x, y`` and the sigmas in m) and the extra columns
        of a single LED (``frame_time``, ``exposure``, ``sigma_u``, ``sigma_v``, ``flux``,
        ``peak``, ``area``, ``saturated``, ``radius``, ``background``, ``threshold``) or of a
        marker track (``robot, theta, sigma_theta, heading_flag``, ``lights_seen``; one row per
        frame per robot, ``theta`` in rad).  ``attrs["summary"]`` is :attr:`info`.
    lights : DataFrame or None
        A marker track's per-light detections (``lights.csv``): ``frame, t, robot, light, u,
        v, x, y, flag`` and ``sigma_x, sigma_y, colour, cb, cr, flux, height``, one row per
        frame per light; None for a single LED.
    info : dict
        What ``track.json`` records besides its schema, status and name: the video, its
        frames and chapters, the sources of timing, exposure and read-out, the tracker's
        settings, counts per flag, ``frames_lost``; for a marker track ``robots`` and
        ``marker_check``; ``reliable`` and ``reliability_notes`` when the recording or its
        calibration cannot be trusted.  The same dict as ``table.attrs["summary"]``.
    camera_motion : list of dict or None
        ``track.json``'s ``camera_motion``: the events of the camera moving mid-run; None when
        the camera could not be checked (no check has run).
    """

    table: pd.DataFrame
    lights: pd.DataFrame | None = None

    @property
    def info(self) -> dict[str, Any]:
        return self.table.attrs.setdefault("summary", {})

    @info.setter
    def info(self, value: dict[str, Any]) -> None:
        self.table.attrs["summary"] = value

    @property
    def camera_motion(self) -> list[dict[str, Any]] | None:
        return self.info.get("camera_motion")

    def write(self, path: str | os.PathLike[str], *, partial: bool = False) -> Path:
        """Write ``track.csv`` at ``path``, a marker track's ``lights.csv`` beside it
        (:func:`~vass.formats.track_csv.lights_path`) and then ``track.json``, each atomically.

        Parameters
        ----------
        path
            The track's CSV.
        partial
            The rows of an interrupted run: written under the partial names
            (``TRACK.partial.csv``, its lights' ``.partial`` name and JSON, ``status:
            partial``), and ``path`` itself is left as it was.

        Returns
        -------
        Path
            The CSV written.
        """
        target = partial_path(path) if partial else Path(path)
        write_track_csv(self.table, target)
        if self.lights is not None:
            lights = lights_path(path)
            write_lights_csv(self.lights, partial_path(lights) if partial else lights)
        write_track_sidecar(self.info, target, partial=partial)
        return target
