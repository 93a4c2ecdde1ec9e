"""
Disturbances of the kinematic UAV: wind with gusts, sideslip β(t), speed error.

The paper's section 3 names "external disturbance torque and parameter uncertainty" and keeps a
sideslip rate β̇ in the kinematics (6) but gives no model for any of them. This module completes
it with three simple, documented models (the paper is silent; the choices are ours):

- **Wind**: a constant vector plus gusts, each axis an independent first-order Gauss-Markov
  (Ornstein-Uhlenbeck) process of standard deviation σ_g and correlation time τ_g, sampled
  exactly at the simulator step and held constant over the step (zero-order hold). The gust is a
  velocity of the air mass [m/s, frame ``map``]; it is added to the UAV's ground velocity.
- **Sideslip**: β(t) = A·sin(2π f t + φ) [rad], with the exact rate β̇(t) = 2π f A·cos(2π f t + φ).
- **Speed error**: the true air speed is (1 + e)·v for a commanded speed v (the paper's
  "parameter uncertainty": the tracker believes v, the aircraft flies (1 + e)·v).

Randomness comes only from an ``rng: np.random.Generator`` argument.
"""

import math

import numpy as np


def sideslip(t, amplitude, frequency, phase=0.0):
    """
    Evaluate the sinusoidal sideslip angle and its rate.

    Parameters
    ----------
    t : float or array_like
        Time [s].
    amplitude : float
        A [rad], >= 0.
    frequency : float
        f [Hz], >= 0 (0 gives the constant β = A·sin φ).
    phase : float
        φ [rad].

    Returns
    -------
    beta, beta_dot : float or ndarray
        β(t) [rad] and β̇(t) [rad/s].

    Notes
    -----
    β(t) = A sin(2π f t + φ), β̇(t) = 2π f A cos(2π f t + φ). β̇ is the term of the paper's
    equation (6), γ̇_B = ω + β̇.

    """
    w = 2.0 * math.pi * frequency
    arg = w * np.asarray(t, dtype=float) + phase
    return amplitude * np.sin(arg), w * amplitude * np.cos(arg)


def gust_initial(shape, sigma, rng):
    """
    Draw gusts from the stationary distribution N(0, σ²) of the Gauss-Markov process.

    Parameters
    ----------
    shape : tuple of int
        Shape of the result; the last axis is usually 2 (x, y).
    sigma : float
        σ_g [m/s], >= 0. With σ_g = 0 nothing is drawn and zeros come back.
    rng : numpy.random.Generator or None
        Needed only when σ_g > 0.

    Returns
    -------
    ndarray
        Gust velocities [m/s].

    Raises
    ------
    ValueError
        σ_g < 0, or σ_g > 0 and no generator.

    """
    _check_gust(sigma, 1.0, rng)
    if sigma == 0.0:
        return np.zeros(shape)
    return sigma * rng.standard_normal(shape)


def gust_step(gust, dt, sigma, tau, rng):
    """
    Advance Gauss-Markov gusts by one step, exactly.

    Parameters
    ----------
    gust : array_like
        Gust velocities at t [m/s].
    dt : float
        Step [s], > 0.
    sigma : float
        Stationary standard deviation σ_g [m/s], >= 0 (0 returns zeros, draws nothing).
    tau : float
        Correlation time τ_g [s], > 0.
    rng : numpy.random.Generator or None
        Needed only when σ_g > 0.

    Returns
    -------
    ndarray
        Gust velocities at t + dt [m/s], same shape as ``gust``.

    Notes
    -----
    g(t + dt) = a·g(t) + σ_g·sqrt(1 - a²)·N(0, 1), a = exp(-dt/τ_g): the exact transition of
    dg = -g/τ_g dt + σ_g sqrt(2/τ_g) dW, so the statistics do not depend on dt.

    """
    _check_gust(sigma, tau, rng)
    gust = np.asarray(gust, dtype=float)
    if sigma == 0.0:
        return np.zeros_like(gust)
    if not dt > 0.0:
        raise ValueError(f'dt must be > 0 [s], got {dt!r}')
    a = math.exp(-dt / tau)
    return a * gust + sigma * math.sqrt(1.0 - a * a) * rng.standard_normal(gust.shape)


def _check_gust(sigma, tau, rng):
    if not (math.isfinite(sigma) and sigma >= 0.0):
        raise ValueError(f'gust sigma must be finite and >= 0 [m/s], got {sigma!r}')
    if not (math.isfinite(tau) and tau > 0.0):
        raise ValueError(f'gust tau must be finite and > 0 [s], got {tau!r}')
    if sigma > 0.0 and not isinstance(rng, np.random.Generator):
        raise ValueError(f'rng must be a numpy.random.Generator when gust sigma > 0, got {rng!r}')
