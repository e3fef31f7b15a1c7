"""What the robot measures: wheel encoders, the firmware's odometry, and the serial link.

The P3-AT's microcontroller reads the wheel encoders and integrates a dead-reckoned pose (a
unicycle at the no-slip point C); the onboard PC reads pose and velocities over the serial link
every 5 ms and runs the controller every 10 ms (paper, section V-A).  Modelled here:

- **Effective track width.**  A skid-steered base turns less per unit of differential wheel
  travel than a differential-drive one: the wheels' instantaneous centres of rotation lie outside
  the wheels (Martinez et al. 2005, IEEE T-RA 21(4); on a P3-AT, Mandow et al. 2007 (IROS) and
  Wang et al. 2015 (Sensors 15:9681), who found the ICR coefficient to vary with the path's
  radius and the speed).  The true effective track on the current path, ``effective_track_m``,
  and the one the firmware divides by, ``odometry_track_m`` (calibrated once, e.g. by spinning in
  place as Pioneer's RevCount procedure does), therefore differ on a curve.  Default: 1 % (0.594 vs
  0.600 m, expansion factor 1.5 on a 0.40 m track) -- an assumed, conservative value for a path of
  1 m radius, not a measured one; the yaw-rate is under-estimated by that fraction.
- **Wheel radius (distance scale).**  ``distance_scale`` = travel the encoders count per metre
  the wheel really rolls (a worn or under-inflated tyre); default 1 (calibrated).
- **Encoder quantisation.**  Wheel travel is counted in steps of ``pi * wheel_diameter_m /
  counts_per_rev``.  Default 19,920 counts per wheel revolution (100-line encoder, x4 quadrature,
  49.8:1 gearbox, the figures commonly quoted for the P3-AT -- an assumption, not verified here)
  and a 0.215 m wheel: 0.034 mm per count, 3.4 mm/s per count at 10 ms.
- **Measurement noise.**  Wheel-ground micro-slip and tyre compliance make each wheel's travel
  differ from the body's by a random amount, ``wheel_jitter_m`` (standard deviation per wheel per
  control period, seeded); default 0.05 mm, of the order of one count (assumed).  It enters both
  the measured velocities and the odometry (a random walk of about 3 mm over the paper's run).
- **Serial link delay.**  A command computed at t_k acts from t_k + ``delay_s``; default 5 ms,
  the link's period in the paper.
- **Lateral slip** is in the plant (see :mod:`sim.model.plant`), not here: the encoders cannot
  see it, which is why odometry drifts on curves.

``SensorModel.ideal()`` (``--noise off``) turns all of these off: exact wheel travel, no delay.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from sim.model.frame import heading_axes
from vass_base.errors import InputError


@dataclass(frozen=True)
class SensorModel:
    """Encoders, odometry and serial link (see the module's notes).

    Parameters
    ----------
    delay_s
        The serial link's delay (s).
    counts_per_rev
        Encoder counts per wheel revolution (0: no quantisation).
    wheel_diameter_m
        Wheel diameter (m).
    effective_track_m
        The true effective track on the current path (m).
    odometry_track_m
        The track the firmware divides by (m).
    distance_scale
        Travel the encoders count per metre the wheels roll.
    wheel_jitter_m
        Standard deviation of a wheel's travel against the body's, per wheel per control step
        (m).
    """

    delay_s: float = 0.005
    counts_per_rev: int = 19920
    wheel_diameter_m: float = 0.215
    effective_track_m: float = 0.594
    odometry_track_m: float = 0.600
    distance_scale: float = 1.0
    wheel_jitter_m: float = 5e-5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.delay_s) and self.delay_s >= 0):
            raise InputError(f"serial delay must be >= 0 s (got {self.delay_s})")
        if self.counts_per_rev < 0:
            raise InputError(f"counts_per_rev must be >= 0, 0 for no quantisation "
                             f"(got {self.counts_per_rev})")
        for name in ("wheel_diameter_m", "effective_track_m", "odometry_track_m",
                     "distance_scale"):
            if not getattr(self, name) > 0:
                raise InputError(f"sensor parameter {name} must be > 0 (got "
                                 f"{getattr(self, name)})")
        if not self.wheel_jitter_m >= 0:
            raise InputError(f"wheel_jitter_m must be >= 0 (got {self.wheel_jitter_m})")

    @classmethod
    def ideal(cls) -> SensorModel:
        """Perfect sensors and link (the plant's lateral slip, a property of the floor, stays)."""
        return cls(delay_s=0.0, counts_per_rev=0, effective_track_m=0.6, odometry_track_m=0.6,
                   distance_scale=1.0, wheel_jitter_m=0.0)

    @property
    def count_m(self) -> float:
        """Wheel travel per encoder count, m (0 = not quantised)."""
        if self.counts_per_rev == 0:
            return 0.0
        return math.pi * self.wheel_diameter_m / self.counts_per_rev

    def to_dict(self) -> dict:
        d = asdict(self)
        d["count_m"] = self.count_m
        d["yaw_rate_scale"] = self.effective_track_m / self.odometry_track_m * self.distance_scale
        return d


@dataclass
class Odometry:
    """The firmware's dead reckoning for N robots (state only; see :func:`odometry_update`).

    Attributes
    ----------
    wheels
        (2, N) true cumulative travel of the right and left wheels (m).
    counts
        (2, N) the travel the encoders have counted (m, a multiple of one count).
    xy
        (2, N) position of C as the firmware believes it (m).
    theta
        (N,) its heading (rad).
    """

    wheels: np.ndarray
    counts: np.ndarray
    xy: np.ndarray
    theta: np.ndarray

    @classmethod
    def start(cls, n: int, pose_p: tuple[float, float, float], d: float) -> Odometry:
        x, y, th = pose_p
        xy = np.empty((2, n))
        xy[0], xy[1] = x - d * math.cos(th), y - d * math.sin(th)
        return cls(np.zeros((2, n)), np.zeros((2, n)), xy, np.full(n, float(th)))

    def position_p(self, d: float, axes: np.ndarray | None = None,
                   out: np.ndarray | None = None) -> np.ndarray:
        """The controlled point P = C + d (cos, sin)(theta) as the firmware believes it, (2, N).

        ``axes``: :func:`sim.model.frame.heading_axes` of ``theta``, if already computed;
        ``out``: where to write P."""
        if axes is None:
            axes = heading_axes(self.theta)
        out = np.multiply(axes[0], d, out)
        return np.add(out, self.xy, out)


def wheel_matrices(sensors: SensorModel) -> tuple[np.ndarray, np.ndarray]:
    """(2, 2) maps [C travel, heading change] -> true [right, left] wheel travel, and counted
    [right, left] -> odometry [distance, heading change]."""
    half_true = 0.5 * sensors.effective_track_m
    scale = sensors.distance_scale
    to_wheels = np.array([[scale, half_true], [scale, -half_true]])
    inv_track = 1.0 / sensors.odometry_track_m
    to_odometry = np.array([[0.5, 0.5], [inv_track, -inv_track]])
    return to_wheels, to_odometry


class DeadReckoning:
    """The firmware's odometry update for N robots, its constants and work arrays set up once.

    Per control period: the wheels turn through ``to_wheels @ travel`` (+ jitter), the encoders
    count that travel in whole counts, and the counted travel since the last period gives the
    distance and heading change (``measured``); C advances along the mid-period heading.
    """

    def __init__(self, sensors: SensorModel, n: int) -> None:
        self.to_wheels, self.to_odometry = wheel_matrices(sensors)
        count = sensors.count_m
        # scalars as 0-d arrays: numpy converts a Python float on every use
        self._count = np.array(count) if count > 0 else None
        self._per_count = np.array(1.0 / count) if count > 0 else None
        self._half = np.array(0.5)
        self.measured = np.zeros((2, n))  # [distance, heading change] of the last period
        self._distance, self._turn = self.measured
        self._wheel_step = np.empty((2, n))
        self._counted = np.empty((2, n))
        self._new_counts = np.empty((2, n))
        self._mid = np.empty(n)
        self._step = np.empty((2, n))
        self._step_x, self._step_y = self._step

    def update(self, odo: Odometry, travel: np.ndarray,
               jitter: np.ndarray | None) -> np.ndarray:
        """Advance ``odo`` (in place) by one period; returns ``measured``, the measured
        [distance, heading change] (2, N).  See :func:`odometry_update`."""
        wheels = odo.wheels
        np.add(wheels, np.matmul(self.to_wheels, travel, self._wheel_step), wheels)
        if jitter is not None:
            np.add(wheels, jitter, wheels)
        counted = self._new_counts
        if self._count is not None:
            np.multiply(wheels, self._per_count, counted)
            np.floor(counted, counted)
            np.multiply(counted, self._count, counted)
        else:
            counted[...] = wheels
        measured = np.matmul(self.to_odometry, np.subtract(counted, odo.counts, self._counted),
                             self.measured)
        # the new counts become the state; the old array is reused next period
        odo.counts, self._new_counts = counted, odo.counts
        distance, turn = self._distance, self._turn
        mid = np.multiply(turn, self._half, self._mid)
        np.add(odo.theta, mid, mid)
        np.multiply(np.cos(mid, self._step_x), distance, self._step_x)
        np.multiply(np.sin(mid, self._step_y), distance, self._step_y)
        np.add(odo.xy, self._step, odo.xy)
        np.add(odo.theta, turn, odo.theta)
        return measured


def odometry_update(odo: Odometry, travel: np.ndarray, jitter: np.ndarray | None,
                    sensors: SensorModel) -> np.ndarray:
    """Advance odometry by one control period (``odo`` is updated in place); returns the measured
    [distance, heading change].

    The functional form of :class:`DeadReckoning` (which a loop uses, to avoid allocating).

    Parameters
    ----------
    travel : (2, N) array
        True travel of C (m) and true heading change (rad) over the period.
    jitter : (2, N) array or None
        Random extra travel of the right and left wheels, m.

    Returns
    -------
    (2, N) array: distance (m) and heading change (rad) the odometry measured.
    """
    return DeadReckoning(sensors, odo.theta.shape[0]).update(odo, travel, jitter)
