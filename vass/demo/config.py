"""What ``vass demo`` runs: the paper's experiment, filmed, calibrated, tracked and aligned.

Every number here is a property of the *synthetic lab*, chosen once and recorded in the report,
not tuned to a result:

- the LED is mounted on the top plate 10 cm behind and 4 cm left of the controlled point (so the
  lever arm the alignment recovers is not zero), 0.30 m above the floor (docs/design.md);
- each run's camera clock starts at a different, non-round time before the robot's (so the
  clock offset is found, not known), the renderer's default 2.3174 s for the first;
- the camera height the user "measured with a tape" is the true height plus 4 mm (the 1 cm
  tolerance the calibration asks for, met but not exactly), passed as ``--camera-height``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from calib.marker import LED_HEIGHT_M
from sim.defaults import DEFAULT_CLOCK_OFFSET_S
from vass_base.errors import InputError

CONTROLLERS = ("host", "st", "pid")


@dataclass(frozen=True)
class DemoConfig:
    """Settings of the demo.

    Parameters
    ----------
    controllers
        Which controllers to run, in order.
    duration
        Seconds of each run (None: the paper's three cycles, 24 pi s = 75.4 s).
    seed
        Seed of the simulator's sensor noise and of the renderer's image noise.
    led_offset
        LED position in the robot frame relative to the controlled point (m).
    led_height
        LED height above the floor (m); also the tracker's marker height.
    clock_offsets
        Video time minus robot time, per controller (s).
    camera_height_error
        What the user's tape measure is off by (m), added to the true camera height.
    realism
        Film the runs with the effects real footage has and the default render leaves out
        (``vass render --realism``: a blinking status light beside the LED, unclipped colour, a
        glossy floor's reflection, static reference lights, the camera bumped part-way, GoPro
        sharpening and noise reduction, vignetting, hand-laid tape): the chain is measured on
        that footage against the same truth.
    """

    controllers: tuple[str, ...] = CONTROLLERS
    duration: float | None = None
    seed: int = 0
    led_offset: tuple[float, float] = (-0.10, 0.04)
    led_height: float = LED_HEIGHT_M
    clock_offsets: dict[str, float] = field(
        default_factory=lambda: {"host": DEFAULT_CLOCK_OFFSET_S, "st": 1.4826, "pid": 3.0519})
    camera_height_error: float = 0.004
    realism: bool = False

    def __post_init__(self) -> None:
        controllers = tuple(str(c).strip().lower() for c in self.controllers)
        unknown = [c for c in controllers if c not in CONTROLLERS]
        if not controllers or unknown:
            raise InputError(f"unknown controller(s) {', '.join(unknown) or '(none)'}; choose "
                             f"from {', '.join(CONTROLLERS)}")
        object.__setattr__(self, "controllers", controllers)
        if self.duration is not None and not (math.isfinite(self.duration)
                                              and self.duration > 0):
            raise InputError(f"the demo's duration must be a positive number of seconds, got "
                             f"{self.duration}")
        if not (math.isfinite(self.led_height) and self.led_height >= 0):
            raise InputError(f"the LED height must be >= 0 m, got {self.led_height}")

    def clock_offset(self, controller: str) -> float:
        return self.clock_offsets.get(controller, DEFAULT_CLOCK_OFFSET_S)


#: ``vass demo --quick``: the same chain on the first 8 s of each run (the start's convergence).
QUICK_DURATION = 8.0


def quick(config: DemoConfig) -> DemoConfig:
    """The ``--quick`` variant of ``config``: shorter runs, same chain."""
    return replace(config, duration=QUICK_DURATION)
