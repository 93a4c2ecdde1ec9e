"""
A small pure closed-loop simulation of a tracker and the simulator's vehicle, for tests and runs.

The vehicle is the simulator's own, :class:`uav_sim.stepper.Vehicle` (the paper's (6) in
REP-103, :mod:`uav_sim.dynamics`, one RK4 for the node, the evaluation and this loop): the
command is clipped to the yaw-rate limit and held over each step (zero-order hold, a 50 Hz
command), with a constant wind, a speed error and a sinusoidal sideslip
beta(t) = A sin(2 pi f t + phase) whose rate enters psi'. psi is the air-relative course
(direction of the air velocity; yaw + sideslip). The tracker sees what odometry gives, built
as the node and the evaluation build it (:func:`backstep_tracker.laws.odometry_state`): the
position, the ground course and ground speed (the direction and norm of the ground velocity),
and the rate of beta = course - yaw by difference quotient.
"""

from dataclasses import dataclass
import math

import numpy as np

from backstep_tracker.laws import odometry_state
from uav_sim.dynamics import VehicleModel, limit_yaw_rate
from uav_sim.stepper import Vehicle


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


def fly(tracker, start, duration, dt=0.02, speed=None, omega_limit=None,
        wind=(0.0, 0.0), sideslip=(0.0, 0.0, 0.0), speed_error=0.0, stop_at_goal=False):
    """
    Fly ``tracker`` from ``start`` for ``duration`` seconds on the simulator's vehicle.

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
    sideslip : (float, float, float)
        Sideslip amplitude A [rad], frequency f [Hz] and phase [rad] (uav_sim's sideslip).
    speed_error : float
        Relative speed error, v_true = (1 + speed_error) v_cmd, in [-0.9, 1].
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
    if len(tuple(sideslip)) != 3:
        raise ValueError(f'sideslip must be (amplitude, frequency, phase), got {sideslip!r}')
    amplitude, frequency, phase = (float(v) for v in sideslip)
    v_cmd = tracker.config.cruise_speed if speed is None else float(speed)
    w_lim = tracker.config.yaw_rate_limit if omega_limit is None else float(omega_limit)
    # the simulator's vehicle (its schema checks speed_error, sideslip and the limit)
    model = VehicleModel(yaw_rate_limit=w_lim, speed_error=float(speed_error),
                         speed_min=min(VehicleModel.speed_min, v_cmd),
                         speed_max=max(VehicleModel.speed_max, v_cmd),
                         sideslip_amplitude=amplitude, sideslip_frequency=frequency,
                         sideslip_phase=phase)
    vehicle = Vehicle(model, x0, v_cmd, dt, wind=w)
    n = int(round(duration / dt)) + 1
    rows = []
    previous = None
    for _ in range(n):
        odom = vehicle.odometry()
        t = odom.t
        state, beta = odometry_state(t, odom.x, odom.y, odom.yaw, odom.course,
                                     odom.ground_speed, previous)
        previous = (t, beta)
        cmd = tracker.step(state, t)
        omega = float(limit_yaw_rate(cmd.omega, model))     # what the vehicle applies
        rows.append((t, odom.x, odom.y, float(vehicle.state[2]), omega, cmd.omega_raw, cmd.s,
                     cmd.x_e, cmd.y_e, cmd.psi_e, cmd.diagnostics.get('V2', 0.0),
                     cmd.saturated, cmd.goal_reached))
        if stop_at_goal and cmd.goal_reached:
            break
        vehicle.step(cmd.omega)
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
