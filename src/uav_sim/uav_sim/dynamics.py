"""
Kinematic fixed-wing UAV of the paper's equation (6), in REP-103, integrated with RK4.

Conventions
-----------
REP-103, as stated once in ``backstep_tracker/frenet.py`` (the paper's section 3 is not
consistent about its axes, so nothing is converted symbol by symbol):

    ẋ = v cos ψ,   ẏ = v sin ψ,   ψ̇ = ω + β̇,

with ψ from +x anticlockwise and ω (ROS ``angular.z``) and β anticlockwise positive. Read with
η = x (east) and ξ = y (north), this is the paper's (6) verbatim, γ_B = ψ, and the heading θ of
its sections 2 and 5 (measured from OX) is the same ψ.

What ψ means. In the paper γ_B is the direction of the resultant velocity and ψ_B = γ_B - β the
heading of the body; ω is the body's yaw rate. So the state ``psi`` here is the **course of the
air-relative velocity**, and the body (``base_link``) heading is ψ - β(t). The position moves
along ψ at the air speed, plus the wind:

    ẋ = (1 + e) v cos ψ + w_x,   ẏ = (1 + e) v sin ψ + w_y,

with e the speed error and w the wind (constant + gust) of :mod:`uav_sim.disturbances`. With no
sideslip and no wind, ψ is also the body heading and the ground track direction.

Yaw rate. The commanded yaw rate ω_c is clipped to ±ω_max. With a lag time constant τ > 0 the
body yaw rate ω is a state, ω̇ = (sat(ω_c) - ω)/τ (first-order lag); with τ = 0, ω = sat(ω_c).
The limit applies to ω, the body's yaw rate; the course rate ψ̇ = ω + β̇ also contains β̇.

Roll-in (issue 18). A fixed-wing aircraft turns by banking: in a coordinated turn
ω = g tan φ / v, so ω̇ = g φ̇ / (v cos² φ), and a roll-rate limit |φ̇| ≤ p_max bounds the yaw
acceleration by g p_max / (v cos² φ), smallest at φ = 0: the yaw-acceleration limit
``yaw_accel_limit`` = α_max = g p_max / v is that conservative bound (the bank limit is the
yaw-rate limit, φ_max = atan(ω_max v / g), consistent with κ_max when ω_max = κ_max v).
With α_max > 0 and no lag, ω is a state that moves towards sat(ω_c) at most α_max per second:
over a step, ω_{k+1} = ω_k + clip(sat(ω_c) - ω_k, ±α_max dt) and ω is linear in between
(ω̇ constant over the step, which RK4 integrates exactly); with a lag as well,
ω̇ = clip((sat(ω_c) - ω) / τ, ±α_max). Either way |ω_{k+1} - ω_k| ≤ α_max dt, whatever the
command. α_max = 0 (the default) keeps the ideal vehicle whose yaw rate may jump.

State layout: ``state[..., :] = (x [m], y [m], psi [rad], omega [rad/s])``. Every function
broadcasts over leading axes, so one call steps many UAVs at once.
"""

from dataclasses import dataclass
import math

import numpy as np

from uav_common import schema
from uav_common.schema import number
from uav_sim.disturbances import gust_initial, gust_step, sideslip

STATE_SIZE = 4

#: RK4's stability bound on the real axis is about 2.785; stay inside it with a margin so the
#: lag never overshoots (the RK4 amplification factor of the lag is then in (0, 1)).
MAX_DT_OVER_TAU = 2.5


@dataclass(frozen=True)
class VehicleModel:
    """Yaw-rate limit, lag, speed limits and disturbance shape of the kinematic UAV (SI)."""

    yaw_rate_limit: float = number(0.5, 1e-3, 10.0, 'yaw-rate limit omega_max [rad/s]')
    yaw_rate_tau: float = number(0.0, 0.0, 10.0, 'yaw-rate lag time constant, 0 = none [s]')
    yaw_accel_limit: float = number(0.0, 0.0, 1000.0,
                                    'yaw-acceleration limit alpha_max = g p_max / v (roll-in), '
                                    '0 = none [rad/s^2]')
    speed_min: float = number(10.0, 0.1, 500.0, 'lowest commanded air speed [m/s]')
    speed_max: float = number(100.0, 0.1, 500.0, 'highest commanded air speed [m/s]')
    speed_error: float = number(0.0, -0.9, 1.0, 'speed error e: flown speed (1+e)v [-]')
    sideslip_amplitude: float = number(0.0, 0.0, 0.5, 'sideslip amplitude A [rad]')
    sideslip_frequency: float = number(0.0, 0.0, 10.0, 'sideslip frequency f [Hz]')
    sideslip_phase: float = number(0.0, -2 * math.pi, 2 * math.pi, 'sideslip phase [rad]')

    def __post_init__(self):
        schema.validate(self)
        if self.speed_min > self.speed_max:
            raise ValueError(f'speed_min={self.speed_min} must be <= speed_max={self.speed_max}')


@dataclass(frozen=True, eq=False)
class Trajectory:
    """
    Sampled flight of one or many UAVs.

    Attributes
    ----------
    t : ndarray, shape (n + 1,)
        Sample times [s].
    states : ndarray, shape (n + 1, ..., 4)
        (x [m], y [m], psi [rad], omega [rad/s]) at each time; ``psi`` is unwrapped.
    gusts : ndarray, shape (n + 1, ..., 2)
        Gust velocity [m/s] held over the step that starts at each time.

    """

    t: np.ndarray
    states: np.ndarray
    gusts: np.ndarray

    def __post_init__(self):
        for name in ('t', 'states', 'gusts'):
            arr = np.array(getattr(self, name), dtype=float)
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)


def initial_state(x, y, psi, omega=0.0):
    """
    Build state array(s) (x, y, psi, omega); the arguments broadcast.

    Raises
    ------
    ValueError
        A non-finite value.

    """
    parts = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, psi, omega)))
    state = np.stack(parts, axis=-1)
    if not np.all(np.isfinite(state)):
        raise ValueError(f'initial state must be finite, got {state.tolist()}')
    return state


def limit_yaw_rate(omega_cmd, model):
    """Clip yaw-rate command(s) [rad/s] to ±model.yaw_rate_limit."""
    lim = model.yaw_rate_limit
    return np.clip(np.asarray(omega_cmd, dtype=float), -lim, lim)


def limit_speed(speed_cmd, model):
    """Clip speed command(s) [m/s] to [model.speed_min, model.speed_max]."""
    return np.clip(np.asarray(speed_cmd, dtype=float), model.speed_min, model.speed_max)


def derivatives(t, state, omega_cmd, speed, wind, model):
    """
    Right-hand side of the kinematics (6) in REP-103, with lag and disturbances.

    Parameters
    ----------
    t : float
        Time [s] (enters through β̇(t)).
    state : ndarray, shape (..., 4)
        (x, y, psi, omega).
    omega_cmd : float or ndarray, shape (...)
        Yaw-rate command [rad/s], already limited.
    speed : float or ndarray, shape (...)
        Commanded air speed v [m/s], already limited.
    wind : ndarray, shape (..., 2) or (2,)
        Wind (constant + gust) [m/s], frame ``map``.
    model : VehicleModel
        Limits, lag and sideslip.

    Returns
    -------
    ndarray, shape (..., 4)

    Notes
    -----
    Equation (6), converted as the module docstring says:
    ẋ = (1+e) v cos ψ + w_x, ẏ = (1+e) v sin ψ + w_y, ψ̇ = ω + β̇(t),
    ω̇ = (ω_c - ω)/τ (τ > 0) or 0 (τ = 0, ω is then held at ω_c by :func:`rk4_step`); with a
    yaw-acceleration limit, ω̇ = clip((ω_c - ω)/τ, ±α_max) (τ > 0), or the constant slew of
    the step (τ = 0: ``omega_cmd`` is then the slope, set by :func:`rk4_step`).

    """
    _, beta_dot = sideslip(t, model.sideslip_amplitude, model.sideslip_frequency,
                           model.sideslip_phase)
    v_air = (1.0 + model.speed_error) * np.asarray(speed, dtype=float)
    psi, omega = state[..., 2], state[..., 3]
    wind = np.asarray(wind, dtype=float)
    # the wind's leading axes count too: one UAV under many winds is many UAVs
    out = np.empty(np.broadcast_shapes(state.shape, np.shape(omega_cmd) + (STATE_SIZE,),
                                       np.shape(v_air) + (STATE_SIZE,),
                                       wind.shape[:-1] + (STATE_SIZE,)))
    out[..., 0] = v_air * np.cos(psi) + wind[..., 0]
    out[..., 1] = v_air * np.sin(psi) + wind[..., 1]
    out[..., 2] = omega + beta_dot
    accel = model.yaw_accel_limit
    if model.yaw_rate_tau > 0.0:
        rate = (omega_cmd - omega) / model.yaw_rate_tau
        out[..., 3] = np.clip(rate, -accel, accel) if accel > 0.0 else rate
    elif accel > 0.0:
        out[..., 3] = omega_cmd         # the step's slew (rk4_step passes it)
    else:
        out[..., 3] = 0.0
    return out


def rk4_step(t, state, dt, omega_cmd, speed, wind, model):
    """
    Advance the state by one classical fixed-step Runge-Kutta 4 step.

    Parameters
    ----------
    t : float
        Time at the start of the step [s].
    state : array_like, shape (..., 4)
        (x, y, psi, omega) at t.
    dt : float
        Step [s], > 0; with a lag, dt <= 2.5 τ (RK4 stays monotone on the lag).
    omega_cmd, speed : float or array_like, shape (...)
        Yaw-rate command [rad/s] and air-speed command [m/s], held over the step (zero-order
        hold). They are clipped here to the model's limits.
    wind : array_like, shape (..., 2) or (2,)
        Wind [m/s], held over the step.
    model : VehicleModel
        Limits, lag and sideslip.

    Returns
    -------
    ndarray, shape (..., 4)
        The state at t + dt; |omega| <= yaw_rate_limit always holds.

    Raises
    ------
    ValueError
        dt not positive, dt too large for the lag, or a non-finite input.

    """
    state = np.asarray(state, dtype=float)
    if state.shape[-1:] != (STATE_SIZE,):
        raise ValueError(f'state must have shape (..., 4), got {state.shape}')
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'dt must be finite and > 0 [s], got {dt!r}')
    if model.yaw_rate_tau > 0.0 and dt > MAX_DT_OVER_TAU * model.yaw_rate_tau:
        raise ValueError(f'dt={dt} must be <= {MAX_DT_OVER_TAU} * yaw_rate_tau='
                         f'{MAX_DT_OVER_TAU * model.yaw_rate_tau} for a stable lag')
    if state.shape == (STATE_SIZE,) and np.ndim(omega_cmd) == 0 and np.ndim(speed) == 0 \
            and np.shape(wind) == (2,):
        return _rk4_single(t, state, dt, float(omega_cmd), float(speed), wind, model)
    omega_cmd = limit_yaw_rate(omega_cmd, model)
    speed = limit_speed(speed, model)
    wind = np.asarray(wind, dtype=float)
    for name, arr in (('state', state), ('omega_cmd', omega_cmd), ('speed', speed),
                      ('wind', wind)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f'{name} must be finite, got {np.asarray(arr).tolist()}')
    if model.yaw_rate_tau == 0.0 and model.yaw_accel_limit > 0.0:
        # roll-in without lag: omega slews linearly towards the command over the step
        step = model.yaw_accel_limit * dt
        omega_cmd = np.clip(omega_cmd - state[..., 3], -step, step) / dt
    elif model.yaw_rate_tau == 0.0:
        shape = np.broadcast_shapes(state.shape, np.shape(omega_cmd) + (STATE_SIZE,))
        state = np.broadcast_to(state, shape).copy()
        state[..., 3] = omega_cmd
    k1 = derivatives(t, state, omega_cmd, speed, wind, model)
    k2 = derivatives(t + 0.5 * dt, state + 0.5 * dt * k1, omega_cmd, speed, wind, model)
    k3 = derivatives(t + 0.5 * dt, state + 0.5 * dt * k2, omega_cmd, speed, wind, model)
    k4 = derivatives(t + dt, state + dt * k3, omega_cmd, speed, wind, model)
    new = state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    # A guard only: RK4 on the lag is monotone for dt <= 2.5 tau, so this is a no-op there.
    new[..., 3] = limit_yaw_rate(new[..., 3], model)
    return new


def _rk4_single(t, state, dt, omega_cmd, speed, wind, model):
    """
    Do :func:`rk4_step` for one UAV with plain floats (the node's hot path, ~6x faster).

    The arithmetic is the same as the array path, term by term, so both give the same result to
    rounding (checked by the tests).

    """
    x, y, psi, omega = (float(v) for v in state)
    wx, wy = float(wind[0]), float(wind[1])
    for name, value in (('state', x + y + psi + omega), ('omega_cmd', omega_cmd),
                        ('speed', speed), ('wind', wx + wy)):
        if not math.isfinite(value):
            raise ValueError(f'{name} must be finite, got {value!r}')
    lim = model.yaw_rate_limit
    wc = min(max(omega_cmd, -lim), lim)
    v = (1.0 + model.speed_error) * min(max(speed, model.speed_min), model.speed_max)
    tau = model.yaw_rate_tau
    accel = model.yaw_accel_limit
    slew = 0.0
    if tau == 0.0 and accel > 0.0:
        slew = min(max(wc - omega, -accel * dt), accel * dt) / dt
    elif tau == 0.0:
        omega = wc
    amp, w_beta, phase = (model.sideslip_amplitude, 2.0 * math.pi * model.sideslip_frequency,
                          model.sideslip_phase)

    def rate(tt, p, om):
        bdot = w_beta * amp * math.cos(w_beta * tt + phase)
        if tau > 0.0:
            d_om = (wc - om) / tau
            if accel > 0.0:
                d_om = min(max(d_om, -accel), accel)
        else:
            d_om = slew
        return (v * math.cos(p) + wx, v * math.sin(p) + wy, om + bdot, d_om)

    h = 0.5 * dt
    k1 = rate(t, psi, omega)
    k2 = rate(t + h, psi + h * k1[2], omega + h * k1[3])
    k3 = rate(t + h, psi + h * k2[2], omega + h * k2[3])
    k4 = rate(t + dt, psi + dt * k3[2], omega + dt * k3[3])
    c = dt / 6.0
    out = [s0 + c * (a + 2.0 * b + 2.0 * e + d)
           for s0, a, b, e, d in zip((x, y, psi, omega), k1, k2, k3, k4, strict=True)]
    out[3] = min(max(out[3], -lim), lim)
    return np.array(out)


def body_heading(t, state, model):
    """
    Return the body (``base_link``) heading ψ - β(t) [rad] of state(s) at time t.

    The state's ``psi`` is the course of the air velocity (the paper's γ_B).

    """
    beta, _ = sideslip(t, model.sideslip_amplitude, model.sideslip_frequency,
                       model.sideslip_phase)
    return np.asarray(state, dtype=float)[..., 2] - beta


def ground_velocity(state, speed, wind, model):
    """Return the ground velocity [m/s], shape (..., 2), frame ``map``."""
    state = np.asarray(state, dtype=float)
    v_air = (1.0 + model.speed_error) * limit_speed(speed, model)
    psi = state[..., 2]
    wind = np.asarray(wind, dtype=float)
    return np.stack([v_air * np.cos(psi) + wind[..., 0], v_air * np.sin(psi) + wind[..., 1]],
                    axis=-1)


def simulate(state0, dt, n_steps, model, omega_cmd=0.0, speed=50.0, wind=(0.0, 0.0),
             gust_std=0.0, gust_tau=1.0, rng=None, t0=0.0):
    """
    Fly one or many UAVs for ``n_steps`` fixed steps.

    Parameters
    ----------
    state0 : array_like, shape (..., 4)
        Initial state(s).
    dt : float
        Step [s].
    n_steps : int
        Number of steps, >= 0.
    model : VehicleModel
        Limits, lag and sideslip.
    omega_cmd : float, array_like or callable
        Yaw-rate command [rad/s], or ``omega_cmd(t, state) -> array`` evaluated at the start of
        each step and held over it (zero-order hold, as a sampled controller does).
    speed : float or array_like
        Commanded air speed [m/s].
    wind : array_like, shape (2,) or (..., 2)
        Constant wind [m/s].
    gust_std, gust_tau : float
        Gust σ_g [m/s] and τ_g [s] (:func:`uav_sim.disturbances.gust_step`).
    rng : numpy.random.Generator, optional
        The only source of randomness; needed when ``gust_std`` > 0.
    t0 : float
        Start time [s].

    Returns
    -------
    Trajectory

    """
    if int(n_steps) != n_steps or n_steps < 0:
        raise ValueError(f'n_steps must be an integer >= 0, got {n_steps!r}')
    state = np.asarray(state0, dtype=float)
    wind = np.asarray(wind, dtype=float)
    gust = gust_initial(state.shape[:-1] + (2,), gust_std, rng)
    states, gusts = [state], [gust]
    for k in range(int(n_steps)):
        t = t0 + k * dt
        cmd = omega_cmd(t, state) if callable(omega_cmd) else omega_cmd
        state = rk4_step(t, state, dt, cmd, speed, wind + gust, model)
        gust = gust_step(gust, dt, gust_std, gust_tau, rng)
        states.append(state)
        gusts.append(gust)
    return Trajectory(t0 + dt * np.arange(int(n_steps) + 1), np.stack(states), np.stack(gusts))
