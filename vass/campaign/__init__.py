"""Campaigns: many runs tracked and aligned at once on Dask distributed, resumable, with
cross-run statistics and a self-contained HTML report (``vass batch``, :func:`vass.batch`).

Rooms: :mod:`~vass.campaign.manifest` (CAMPAIGN.csv, checked whole),
:mod:`~vass.campaign.hashing` (the per-run hash that makes a campaign resumable),
:mod:`~vass.campaign.tasks` (what a worker runs), :mod:`~vass.campaign.engine` (the Dask client
and the submission), :mod:`~vass.campaign.summary`, :mod:`~vass.campaign.statistics`,
:mod:`~vass.campaign.figures`, :mod:`~vass.campaign.report_html`, and
:mod:`~vass.campaign.run_batch` (:func:`batch`, tying them together).  The package is not named
``vass.batch`` so that importing it never hides the function :func:`vass.batch`.
"""

from vass.campaign.result import CampaignResult
from vass.campaign.run_batch import batch

__all__ = ["CampaignResult", "batch"]
