"""How the log's path may differ from the truth: nothing (``rigid``), or the errors of wheel
odometry on a skid-steered base (``skid``).

A skid-steered robot's dead reckoning drifts in ways that are fixed properties of the robot and
its floor (Martinez et al. 2005; Mandow et al. 2007; Wang et al. 2015), and in a way that is not:

- a distance scale, from the wheel radius:            ``ds' = (1 + k_s) ds``;
- a yaw-rate scale, from the effective track width:   ``dtheta' = (1 + k_theta) dtheta``;
- a lateral slip the encoders cannot see, growing with the lateral acceleration ``v omega``:
  a sideways velocity ``k_lat v^2 omega`` of the no-slip point;
- a random walk of the heading (wheel micro-slip, tyre compliance, encoder quantisation), which
  no constant can describe: modelled as a piecewise-linear heading correction ``w(t)`` with
  knots every ``heading_knot_s`` seconds and ``w = 0`` at the log's first row;
- the same micro-slip's random walk of the distance travelled (the two wheels' mean where the
  heading's is their difference; for independent wheels the two are uncorrelated), optional:
  a piecewise-linear extra distance ``D(t)`` along the heading, knots every
  ``distance_knot_s`` seconds, ``D = 0`` at the first row.  Along the path it looks like a
  time shift, so it is only worth its knots where something else pins the time and the heading
  (a measured heading, see :mod:`vass.alignment.align_log`).

The ``skid`` model re-integrates the log's own increments with these corrections from the log's
first row, where the corrected and the logged path coincide.  A fit of the corrected path to the
camera therefore finds the frame the odometry started in -- not a best-fit compromise across the
drift -- and leaves residuals near the camera's noise, on which the time offset and the LED's
lever arm can be estimated without the drift biasing them.  The odometry integrates the no-slip
point C; the log may report another body point, ``point_offset_m`` ahead of it (the paper's
controlled point P = C + d (cos theta, sin theta)).

Both models give, at any relative log time ``tau``, the position and heading, their time
derivatives and their derivatives with respect to the model's parameters.  The ``skid`` model
interpolates linearly between the log's rows (its parameters' derivatives are many columns, and
at 100 Hz the chord error is ~3 um).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vass.alignment.interpolation import LogTrajectory

ODOMETRY_MODELS = ("auto", "skid", "rigid")
#: The skid model's constant parameters (the heading knots follow them).
SKID_PARAMETERS = ("distance_scale_error", "yaw_rate_scale_error", "lateral_slip_s2_per_m")


@dataclass(frozen=True)
class LogState:
    """The log's (modelled) state at a set of times.

    Parameters
    ----------
    p, theta
        (N, 2) position (log units) and (N,) heading (rad; None for a log without headings).
    dp, dtheta
        Their time derivatives (per s).
    dp_dk, dtheta_dk
        (N, 2, K) and (N, K) derivatives with respect to the model's K parameters.
    """

    p: np.ndarray
    theta: np.ndarray | None
    dp: np.ndarray
    dtheta: np.ndarray | None
    dp_dk: np.ndarray
    dtheta_dk: np.ndarray


@dataclass(frozen=True)
class RigidLog:
    """The log as it is: no parameters.

    Parameters
    ----------
    trajectory
        The log as recorded.
    names
        The model's parameter names (none).
    """

    trajectory: LogTrajectory
    names: tuple[str, ...] = ()

    def evaluate(self, tau: np.ndarray, k: np.ndarray, derivatives: bool = True) -> LogState:
        """State at relative log times ``tau`` (s); ``k`` is empty."""
        p, theta = self.trajectory.at(tau)
        dp, dtheta = self.trajectory.velocity_at(tau)
        n = len(p)
        return LogState(p, theta, dp, dtheta, np.zeros((n, 2, 0)), np.zeros((n, 0)))


def hat_weights(t: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """(N, K) weights of piecewise-linear interpolation between ``knots`` at times ``t``
    (constant beyond the last knot)."""
    t = np.clip(np.asarray(t, dtype=float), knots[0], knots[-1])
    i = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
    frac = (t - knots[i]) / (knots[i + 1] - knots[i])
    w = np.zeros((len(t), len(knots)))
    rows = np.arange(len(t))
    w[rows, i] = 1.0 - frac
    w[rows, i + 1] += frac
    return w


@dataclass(frozen=True)
class SkidSteerOdometry:
    """The log re-integrated with a skid-steer odometry error model (see the module's notes).

    Parameters
    ----------
    trajectory
        The log as recorded (must have headings).
    point_offset_m
        Distance from the no-slip point the odometry integrates forward to the log's point (m).
    heading_knot_s
        Spacing of the heading random-walk knots (s); 0 for none.
    heading_walk_rad_per_sqrt_s
        Scale of the prior on the knots' steps: a random walk of this intensity.  It keeps the
        knots to what a random walk does and leaves a steady trend to the yaw-rate scale (with
        which a steady circle would otherwise confound them).
    distance_knot_s
        Spacing of the distance random-walk knots (s); 0 (default) for none.
    distance_walk_m_per_sqrt_s
        Scale of the prior on their steps (m/sqrt(s)).
    odometry_heading_walk_rad_per_sqrt_s, odometry_distance_walk_m_per_sqrt_s
        The intensity of the odometry's own random walks in heading and distance (the wheels'
        micro-slip), which the knots follow only in part: not a prior of the fit, but the
        process noise its covariance carries (:func:`vass.alignment.fit.odometry_walk_covariance`).

    Attributes
    ----------
    knots, distance_knots
        Times of the heading and distance random-walk knots from the log's start (s).
    names
        The model's parameter names, in the order of its parameter vector.
    """

    trajectory: LogTrajectory
    point_offset_m: float = 0.0
    heading_knot_s: float = 5.0
    heading_walk_rad_per_sqrt_s: float = 3e-3
    distance_knot_s: float = 0.0
    distance_walk_m_per_sqrt_s: float = 1e-3
    odometry_heading_walk_rad_per_sqrt_s: float = 0.0
    odometry_distance_walk_m_per_sqrt_s: float = 0.0
    knots: np.ndarray = field(init=False, repr=False)
    distance_knots: np.ndarray = field(init=False, repr=False)
    names: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        duration = self.trajectory.duration
        knots = _knot_times(duration, self.heading_knot_s)
        distance_knots = _knot_times(duration, self.distance_knot_s)
        object.__setattr__(self, "knots", knots)
        object.__setattr__(self, "distance_knots", distance_knots)
        # the first knot is fixed at zero: there the odometry is what it says
        heading = tuple(f"heading_knot_{i}" for i in range(1, len(knots))) \
            if self.heading_knot_s > 0 else ()
        distance = tuple(f"distance_knot_{i}" for i in range(1, len(distance_knots))) \
            if self.distance_knot_s > 0 else ()
        object.__setattr__(self, "names", SKID_PARAMETERS + heading + distance)

    @property
    def n_knots(self) -> int:
        """Number of free heading knots."""
        return len(self.knots) - 1 if self.heading_knot_s > 0 else 0

    @property
    def n_distance_knots(self) -> int:
        """Number of free distance knots."""
        return len(self.distance_knots) - 1 if self.distance_knot_s > 0 else 0

    def _split(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Heading and distance knot values, each with its fixed zero first (``[0, 0]`` when
        there are none)."""
        k = np.asarray(k, dtype=float)
        n3, nh = len(SKID_PARAMETERS), self.n_knots
        heading = np.concatenate([[0.0], k[n3:n3 + nh]]) if nh else np.zeros(2)
        nd = self.n_distance_knots
        distance = np.concatenate([[0.0], k[n3 + nh:n3 + nh + nd]]) if nd else np.zeros(2)
        return heading, distance

    def prior(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Prior residuals on the knots' steps (in standard deviations) and their Jacobian
        (n_knots + n_distance_knots, K)."""
        heading, distance = self._split(k)
        blocks = [(self.n_knots, len(SKID_PARAMETERS), self.knots,
                   self.heading_walk_rad_per_sqrt_s, heading),
                  (self.n_distance_knots, len(SKID_PARAMETERS) + self.n_knots,
                   self.distance_knots, self.distance_walk_m_per_sqrt_s, distance)]
        residuals, jacobians = [], []
        for n, first, knots, walk, values in blocks:
            if n == 0:
                continue
            jac = np.zeros((n, len(self.names)))
            scale = walk * np.sqrt(np.diff(knots))
            rows = np.arange(n)
            jac[rows, first + rows] = 1.0 / scale
            jac[rows[1:], first - 1 + rows[1:]] = -1.0 / scale[1:]
            residuals.append(np.diff(values) / scale)
            jacobians.append(jac)
        if not residuals:
            return np.zeros(0), np.zeros((0, len(self.names)))
        return np.concatenate(residuals), np.concatenate(jacobians)

    def corrected_rows(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Corrected positions (M, 2) and headings (M,) at the log's rows."""
        rows = self._rows(np.asarray(k, dtype=float), derivatives=False)
        return rows[:, 0:2], rows[:, 2]

    def _rows(self, k: np.ndarray, derivatives: bool = True) -> np.ndarray:
        """Columns at the log's rows: p' (2), theta' (1) and, with ``derivatives``, dp'/dk
        (2 K, parameter-major) and dtheta'/dk (K)."""
        ks, kth, klat = k[:3]
        knot_values, distance_values = self._split(k)
        traj = self.trajectory
        t, p, th = traj.t, traj.xy, traj.theta
        d = self.point_offset_m
        u = np.stack([np.cos(th), np.sin(th)], axis=1)
        c = p - d * u  # the point the odometry integrates
        dc = np.diff(c, axis=0)
        dt = np.diff(t)
        t_mid = 0.5 * (t[1:] + t[:-1])
        th_mid = 0.5 * (th[1:] + th[:-1])
        rel_mid = th_mid - th[0]
        hat_mid = hat_weights(t_mid, self.knots)
        alpha = kth * rel_mid + hat_mid @ knot_values  # corrected minus logged heading
        ca, sa = np.cos(alpha), np.sin(alpha)
        rot_dc = np.stack([ca * dc[:, 0] - sa * dc[:, 1], sa * dc[:, 0] + ca * dc[:, 1]], axis=1)
        th_new_mid = th_mid + alpha
        lateral_dir = np.stack([-np.sin(th_new_mid), np.cos(th_new_mid)], axis=1)
        v2 = np.sum(dc * dc, axis=1) / (dt * dt)
        slip = v2 * np.diff(th)  # v^2 omega dt
        inc = (1.0 + ks) * rot_dc + klat * slip[:, None] * lateral_dir
        heading_dir = np.stack([np.cos(th_new_mid), np.sin(th_new_mid)], axis=1)
        if self.n_distance_knots:  # the extra distance of each step, along the heading
            hat_distance = np.diff(hat_weights(t - t[0], self.distance_knots), axis=0)
            inc = inc + (hat_distance @ distance_values)[:, None] * heading_dir
        else:
            hat_distance = np.zeros((len(t_mid), 1))
        hat_rows = hat_weights(t, self.knots)
        rel = th - th[0]
        theta_new = th + kth * rel + hat_rows @ knot_values
        u_new = np.stack([np.cos(theta_new), np.sin(theta_new)], axis=1)
        c_new = np.empty_like(c)
        c_new[0] = c[0]
        np.cumsum(inc, axis=0, out=c_new[1:])
        c_new[1:] += c[0]
        p_new = c_new + d * u_new
        if not derivatives:
            return np.column_stack([p_new, theta_new])
        perp_inc = np.stack([-inc[:, 1], inc[:, 0]], axis=1)      # J inc: d inc / d alpha
        perp_u = d * np.stack([-u_new[:, 1], u_new[:, 0]], axis=1)  # d (d u') / d theta'
        # derivatives of the increments (M-1, 2, K) and of the heading (M, K), parameter-last
        knot_cols = hat_mid[:, 1:] if self.n_knots else np.zeros((len(t_mid), 0))
        distance_cols = hat_distance[:, 1:] if self.n_distance_knots \
            else np.zeros((len(t_mid), 0))
        d_inc = np.concatenate([rot_dc[:, :, None], (rel_mid[:, None] * perp_inc)[:, :, None],
                                (slip[:, None] * lateral_dir)[:, :, None],
                                perp_inc[:, :, None] * knot_cols[:, None, :],
                                heading_dir[:, :, None] * distance_cols[:, None, :]], axis=2)
        d_theta = np.concatenate([np.zeros((len(t), 1)), rel[:, None], np.zeros((len(t), 1)),
                                  hat_rows[:, 1:] if self.n_knots else np.zeros((len(t), 0)),
                                  np.zeros((len(t), self.n_distance_knots))], axis=1)
        d_p = np.empty((len(t), 2, d_inc.shape[2]))
        d_p[0] = 0.0
        np.cumsum(d_inc, axis=0, out=d_p[1:])
        d_p += perp_u[:, :, None] * d_theta[:, None, :]
        n_par = d_inc.shape[2]
        return np.concatenate([p_new, theta_new[:, None],
                               d_p.transpose(0, 2, 1).reshape(len(t), 2 * n_par), d_theta],
                              axis=1)

    def evaluate(self, tau: np.ndarray, k: np.ndarray, derivatives: bool = True) -> LogState:
        """State at relative log times ``tau`` (s) under parameters ``k`` (without
        ``derivatives``, the parameter derivatives are left empty)."""
        rows = self._rows(np.asarray(k, dtype=float), derivatives)
        t = self.trajectory.t
        i = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, len(t) - 2)
        span = t[i + 1] - t[i]
        frac = ((tau - t[i]) / span)[:, None]
        lo, hi = rows[i], rows[i + 1]
        val = lo + frac * (hi - lo)
        rate = (hi[:, 0:3] - lo[:, 0:3]) / span[:, None]
        n = len(tau)
        if not derivatives:
            return LogState(val[:, 0:2], val[:, 2], rate[:, 0:2], rate[:, 2],
                            np.zeros((n, 2, 0)), np.zeros((n, 0)))
        n_par = len(self.names)
        dp_dk = val[:, 3:3 + 2 * n_par].reshape(n, n_par, 2).transpose(0, 2, 1)
        dtheta_dk = val[:, 3 + 2 * n_par:]
        return LogState(val[:, 0:2], val[:, 2], rate[:, 0:2], rate[:, 2], dp_dk, dtheta_dk)


def _knot_times(duration: float, spacing: float) -> np.ndarray:
    """Knot times (s from the log's first row) every ``spacing`` over ``duration`` (two knots,
    start and end, when the spacing is 0 or longer than the log)."""
    if spacing > 0 and duration > spacing:
        return np.linspace(0.0, duration, int(np.ceil(duration / spacing)) + 1)
    return np.array([0.0, max(duration, 1e-9)])
