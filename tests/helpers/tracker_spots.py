"""Spots as detection hands them to a tracker, for the tracker tests' spot sequences (no
video): the synthetic camera's scale and frame rate, and one spot of the usual LED's size."""

from __future__ import annotations

from vass.detection import Spot

PX_PER_M = 222.0  # the synthetic camera's scale at 0.3 m
PERIOD = 1001 / 30000  # s, 29.97 fps
SIZE = (640, 360)  # (width, height), px


def led_spot(u: float, v: float, flux: float = 5000.0, radius: float = 2.4) -> Spot:
    """A detected spot at ``(u, v)`` (px) with the LED's flux and radius (px)."""
    return Spot(u=float(u), v=float(v), flux=flux, peak=220.0, area=50, saturated=0,
                background=16.0, sigma_u=0.03, sigma_v=0.03, radius=radius)
