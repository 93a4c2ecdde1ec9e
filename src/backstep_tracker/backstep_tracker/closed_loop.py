"""
A small pure closed-loop simulator of a tracker and the planar kinematics, for tests and runs.

Kinematics (paper (6) in REP-103, see :mod:`backstep_tracker.frenet`) with disturbances:

    p' = v_true (cos psi, sin psi) + wind,   psi' = omega_applied + beta'(t)

psi is the air-relative course (direction of the air velocity; yaw + sideslip), v_true =
(1 + speed_error) v_cmd. omega_applied = clip(omega, +-omega_limit) is held over each step
(zero-order hold, like a 50 Hz command) and the state is integrated with fixed-step RK4.
The tracker sees what odometry would give: the position, the ground course and ground speed
(the direction and norm of p'), and the sideslip rate beta'(t).
"""

from dataclasses import dataclass
import math

import numpy as np

from backstep_tracker.laws import VehicleState


@dataclass(frozen=True, eq=False)
class SimResult:
    """
    Time series of one closed-loop run, all arrays of shape (n,), read-only.

    Attributes
    ----------
    t : ndarray
        Time [s].
    x, y, psi : ndarray
        Position [m] and air-relative course [rad].
    omega : ndarray
        Applied yaw rate [rad/s].
    omega_raw : ndarray
        Law output before saturation [rad/s].
    s, x_e, y_e, psi_e : ndarray
        Tracker's arc length [m] and errors [m], [m], [rad].
    v2 : ndarray
        Lyapunov function V2 reported by the law (0 where it has none).
    saturated, goal_reached : ndarray of bool

    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    omega: np.ndarray
    omega_raw: np.ndarray
    s: np.ndarray
    x_e: np.ndarray
    y_e: np.ndarray
    psi_e: np.ndarray
    v2: np.ndarray
    saturated: np.ndarray
    goal_reached: np.ndarray

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            arr = np.array(getattr(self, name))
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)


def _beta_rate(beta, t):
    if beta is None:
        return 0.0
    h = 1e-4
    return (beta(t + h) - beta(t - h)) / (2.0 * h)


def fly(tracker, start, duration, dt=0.02, speed=None, omega_limit=None,
             wind=(0.0, 0.0), beta=None, speed_error=0.0, stop_at_goal=False):
    """
    Fly ``tracker`` from ``start`` for ``duration`` seconds.

    Parameters
    ----------
    tracker : Tracker
        With its path set; it is stepped once per ``dt``.
    start : array_like, shape (3,)
        Initial x [m], y [m], course psi [rad].
    duration : float
        Flight time [s], > 0.
    dt : float
        Step [s], > 0 (commands are held over a step).
    speed : float, optional
        Commanded speed [m/s]; default ``tracker.config.cruise_speed``.
    omega_limit : float, optional
        Vehicle yaw-rate limit [rad/s]; default ``tracker.config.yaw_rate_limit``.
    wind : array_like, shape (2,)
        Constant wind [m/s], added to the ground velocity.
    beta : callable, optional
        Sideslip beta(t) [rad]; its rate (central difference) enters psi'.
    speed_error : float
        Relative speed error, v_true = (1 + speed_error) v_cmd, in (-1, 1).
    stop_at_goal : bool
        End the run at the first step where the tracker reports the goal.

    Returns
    -------
    SimResult

    Raises
    ------
    ValueError
        Bad shapes, non-finite or out-of-range arguments.

    """
    x0 = np.asarray(start, dtype=float)
    if x0.shape != (3,) or not np.all(np.isfinite(x0)):
        raise ValueError(f'start must be 3 finite numbers (x, y, psi), got {start!r}')
    w = np.asarray(wind, dtype=float)
    if w.shape != (2,) or not np.all(np.isfinite(w)):
        raise ValueError(f'wind must be 2 finite numbers [m/s], got {wind!r}')
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f'duration must be > 0 [s], got {duration!r}')
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'dt must be > 0 [s], got {dt!r}')
    if not (-1.0 < speed_error < 1.0):
        raise ValueError(f'speed_error must be in (-1, 1), got {speed_error!r}')
    v_cmd = tracker.config.cruise_speed if speed is None else float(speed)
    w_lim = tracker.config.yaw_rate_limit if omega_limit is None else float(omega_limit)
    v_true = (1.0 + speed_error) * v_cmd

    def rhs(t, z, omega):
        _, _, psi = z
        return np.array([v_true * math.cos(psi) + w[0], v_true * math.sin(psi) + w[1],
                         omega + _beta_rate(beta, t)])

    n = int(round(duration / dt)) + 1
    rows = []
    z = x0.copy()
    for i in range(n):
        t = i * dt
        gv = rhs(t, z, 0.0)[:2]
        state = VehicleState(float(z[0]), float(z[1]), math.atan2(gv[1], gv[0]),
                             math.hypot(gv[0], gv[1]), _beta_rate(beta, t))
        cmd = tracker.step(state, t)
        omega = min(max(cmd.omega, -w_lim), w_lim)
        rows.append((t, z[0], z[1], z[2], omega, cmd.omega_raw, cmd.s, cmd.x_e, cmd.y_e,
                     cmd.psi_e, cmd.diagnostics.get('V2', 0.0), cmd.saturated,
                     cmd.goal_reached))
        if stop_at_goal and cmd.goal_reached:
            break
        k1 = rhs(t, z, omega)
        k2 = rhs(t + 0.5 * dt, z + 0.5 * dt * k1, omega)
        k3 = rhs(t + 0.5 * dt, z + 0.5 * dt * k2, omega)
        k4 = rhs(t + dt, z + dt * k3, omega)
        z = z + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    cols = list(zip(*rows, strict=True))
    return SimResult(*(np.asarray(c, dtype=bool if j >= 11 else float)
                       for j, c in enumerate(cols)))


def cross_track_stats(result, after=0.0):
    """Return (rms, max) of |y_e| [m] for t >= ``after`` [s] and before the goal."""
    mask = (result.t >= after) & ~result.goal_reached
    if not np.any(mask):
        return 0.0, 0.0
    y = result.y_e[mask]
    return float(np.sqrt(np.mean(y * y))), float(np.max(np.abs(y)))
