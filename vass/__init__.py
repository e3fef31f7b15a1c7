"""VASS: video to trajectory to comparison.

Frame source, LED detection, tracking, action shots, log readers, alignment, metrics, figures,
reports, campaigns and the command line.  The contract's entry points (docs/design.md):

- :func:`vass.calibrate` -- the lit floor grid (image or video) to a :class:`calib.Calibration`;
- :func:`vass.track` -- a video and a calibration (and a marker file) to a
  :class:`~vass.tracking.result.TrackResult`: the ``track.csv`` table, a marker track's
  ``lights.csv`` table, what ``track.json`` records;
- :func:`vass.align` -- a track and a robot log to an
  :class:`~vass.alignment.align_log.AlignmentResult`;
- :func:`vass.batch` -- a campaign of runs on Dask to its summary (:mod:`vass.campaign`);
- :func:`vass.simulate` -- the simulator's :func:`sim.simulate`, for synthetic runs.

They are the real functions (their signatures and docstrings), imported when first used
(PEP 562), so ``import vass`` loads no video, OpenCV, Dask or simulator code.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = ["AlignmentResult", "CampaignResult", "TrackResult", "align", "batch", "calibrate",
           "simulate", "track"]

#: Where each entry point lives: module and attribute.
_ENTRY_POINTS = {
    "align": ("vass.alignment.align_log", "align"),
    "batch": ("vass.campaign.run_batch", "batch"),
    "calibrate": ("vass.grid_calibration.calibrate_grid", "calibrate"),
    "simulate": ("sim.api", "simulate"),
    "track": ("vass.tracking.track_video", "track"),
    "AlignmentResult": ("vass.alignment.align_log", "AlignmentResult"),
    "TrackResult": ("vass.tracking.result", "TrackResult"),
    "CampaignResult": ("vass.campaign.result", "CampaignResult"),
}


def __getattr__(name: str) -> Any:
    if name in _ENTRY_POINTS:
        module, attribute = _ENTRY_POINTS[name]
        value = getattr(import_module(module), attribute)
        globals()[name] = value  # later look-ups are plain attributes
        return value
    raise AttributeError(f"module 'vass' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
