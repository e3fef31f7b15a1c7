"""``vass demo``: simulate, render, calibrate, track and align HOST, ST and PID; one report."""

from vass.demo.config import DemoConfig
from vass.demo.run import run_demo

__all__ = ["DemoConfig", "run_demo"]
