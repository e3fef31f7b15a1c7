"""VASS: video to trajectory to comparison.

Frame source, LED detection, tracking, action shots, log readers, alignment, metrics, figures,
reports and the command line.  The contract's entry points are :func:`vass.track`,
:func:`vass.align` and :func:`vass.batch` (campaigns, :mod:`vass.campaign`).
"""

from __future__ import annotations

from typing import Any

__all__ = ["track", "align", "batch"]


def track(video_path: Any, calibration: Any, **options: Any) -> Any:
    """The LED's path in a video, as the ``track.csv`` DataFrame (see :mod:`vass.tracking`)."""
    from vass.tracking.pipeline import track as _track

    return _track(video_path, calibration, **options)


def align(track: Any, log: Any, **options: Any) -> Any:
    """Align a camera track with a robot log (see :mod:`vass.alignment`)."""
    from vass.alignment.pipeline import align as _align

    return _align(track, log, **options)


def batch(campaign: Any, output: Any, scheduler: str | None = None, *,
          workers: int | None = None, track_options: dict[str, Any] | None = None,
          align_options: dict[str, Any] | None = None, figures: bool = True,
          bag_format: str | None = "ros2", progress: bool = False, report: bool = True,
          retry_failed: bool = False) -> Any:
    """Track and align every run of a ``CAMPAIGN.csv`` on Dask (an embedded local cluster, or
    the scheduler at ``scheduler``); write ``output``'s runs, summary, statistics and report,
    and return the summary DataFrame (see :mod:`vass.campaign.pipeline`)."""
    from vass.campaign.pipeline import batch as _batch

    return _batch(campaign, output, scheduler, workers=workers, track_options=track_options,
                  align_options=align_options, figures=figures, bag_format=bag_format,
                  progress=progress, report=report, retry_failed=retry_failed)
