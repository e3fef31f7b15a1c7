"""Calibration from the lit floor grid (an image, or the lit frames of a video): the contract's
``vass.calibrate`` (a :class:`calib.Calibration`, nothing written) and ``vass calibrate``'s
``calib.json`` and diagnostic figure.  The geometry is :mod:`calib.grid`; this package reads the
input (:mod:`~vass.grid_calibration.frames`), draws the figure
(:mod:`~vass.grid_calibration.figure`) and calibrates and writes
(:mod:`~vass.grid_calibration.calibrate_grid`)."""

from vass.grid_calibration.calibrate_grid import CalibrateOutcome, calibrate, calibrate_file
from vass.grid_calibration.frames import LitImage, load_lit_image, pick_lit_frames

__all__ = ["CalibrateOutcome", "LitImage", "calibrate", "calibrate_file", "load_lit_image",
           "pick_lit_frames"]
