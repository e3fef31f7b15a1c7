"""vass.batch's options: typed, checked before any work, recorded as the keywords they mean."""

from __future__ import annotations

import pytest

from vass.alignment.options import AlignOptions
from vass.campaign.run_batch import _check_options, align_keywords
from vass.campaign.tasks import RunOptions
from vass.detection import DetectionConfig
from vass_base.errors import InputError


def test_align_options_as_a_dataclass_are_recorded_as_the_keywords_they_set():
    """The keywords a run records and hashes: the same settings given either way hash alike
    (a campaign re-run with either skips its runs)."""
    given = AlignOptions(fit_drift=True, odometry_model="rigid", rpe_window_m=2.0)
    assert align_keywords(given) == {"fit_drift": True, "odometry_model": "rigid",
                                     "rpe_window_m": 2.0}
    assert align_keywords(AlignOptions()) == {}
    assert align_keywords(None) == {}
    assert align_keywords({"units": "mm"}) == {"units": "mm"}


@pytest.mark.parametrize("track", [{"marker": "m.json"}, {"threads": 2},
                                   {"marker_height": 0.2}, {"k_sigma": 5.0}],
                         ids=["marker", "threads", "marker_height", "unknown"])
def test_track_options_the_campaign_sets_or_vass_track_lacks_are_refused(track):
    with pytest.raises(InputError):
        _check_options(RunOptions(track=track))


def test_track_options_may_carry_a_detection_config():
    _check_options(RunOptions(track={"detection": DetectionConfig(k_sigma=5.0),
                                     "threshold": 40.0}))
