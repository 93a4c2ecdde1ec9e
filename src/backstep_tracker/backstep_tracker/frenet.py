"""
Serret-Frenet tracking errors and their kinematics (paper section 3), in REP-103.

Convention (the one place where it is stated)
---------------------------------------------
The paper's section 3 is not consistent about its axes: (6) and (7) measure the
heading from the eta axis (xi' = v sin gamma, eta' = v cos gamma), while its tracking errors
project on psi_o measured from the xi axis; no relabelling of (xi, eta) makes both literal. So
the stack does not convert the paper's symbols at all: it writes everything in REP-103 (x east,
y north, psi from +x anticlockwise, omega = ROS ``angular.z``, anticlockwise positive, beta the
sideslip, anticlockwise positive) and re-derives the error kinematics there. (With eta = x,
xi = y, the paper's (6) holds verbatim and its gamma is psi; with xi = x its error definitions
do, and gamma = pi/2 - psi.) This docstring is the one statement of the convention; uav_sim's
dynamics follow it. In REP-103

    x' = v cos(psi),   y' = v sin(psi),   psi' = omega + beta'                      (6)

with psi the course (direction of the velocity; yaw + sideslip beta), and the errors relative to
the virtual target at arc length s, whose path heading psi_o is measured from +x:

    x_e   = (x_o - x) cos psi_o + (y_o - y) sin psi_o      (target ahead of UAV > 0)
    y_e   = (x_o - x) sin psi_o - (y_o - y) cos psi_o      (UAV left of the path > 0)
    psi_e = psi_o - psi                                    (wrapped to [-pi, pi))

Differentiating with x_o' = s' cos psi_o, y_o' = s' sin psi_o, psi_o' = c(s) s' gives, in
this convention, exactly the printed (9), (11) and the corrected (10) (ERRATA: the printed (10)
counts -v sin psi_d twice; with identity (8) it reads x_e c s' - v sin psi_e):

    x_e'   = s' - y_e c s' - v cos psi_e                                            (9)
    y_e'   = x_e c s' - v sin psi_e                                                 (10)
    psi_e' = c s' - omega - beta'                                                   (11)

``tests/backstep_tracker/test_frenet.py`` checks this against finite differences of the
geometric errors along simulated flights.
"""

import math

import numpy as np

from uav_common.angles import wrap_angle

__all__ = ['error_rates', 'frenet_errors', 'paper_heading_to_rep103', 'wrap_angle']


def paper_heading_to_rep103(gamma):
    """
    Convert the paper's heading gamma (from the eta axis, towards xi) to REP-103 psi [rad].

    Notes
    -----
    Under the reading xi = x (east), eta = y (north), in which the paper's error definitions are
    literal: psi = pi/2 - gamma maps xi' = v sin(gamma), eta' = v cos(gamma) of (6) onto
    x' = v cos(psi), y' = v sin(psi), and the paper's yaw rate then turns clockwise. The stack
    itself works in REP-103 throughout (module docstring); this helper is for reading the
    paper's figures.

    """
    return wrap_angle(0.5 * math.pi - np.asarray(gamma, dtype=float))


def frenet_errors(xy, psi, path, s):
    """
    Return the Serret-Frenet errors (x_e, y_e, psi_e) of a UAV about the target at ``s``.

    Parameters
    ----------
    xy : array_like, shape (2,) or (n, 2)
        UAV position [m], REP-103.
    psi : float or array_like, shape (n,)
        UAV course [rad], REP-103.
    path : PolylinePath or ExactPath
        Reference path.
    s : float or array_like, shape (n,)
        Arc length of the virtual target [m] (clamped to [0, length]).

    Returns
    -------
    tuple
        x_e [m], y_e [m], psi_e [rad] (wrapped to [-pi, pi)), and the curvature c(s) [1/m].

    Notes
    -----
    Definitions of section 3 in REP-103, see the module docstring.

    """
    if isinstance(psi, float) and np.ndim(s) == 0 and len(xy) == 2 and np.ndim(xy[0]) == 0:
        # one UAV at one arc length (a tracker's step): the same formulas in floats
        xo, yo, po, c = path.evaluate(float(s))
        dx, dy = float(xo) - float(xy[0]), float(yo) - float(xy[1])
        cp, sp = math.cos(po), math.sin(po)
        return (dx * cp + dy * sp, dx * sp - dy * cp, wrap_angle(float(po) - psi), float(c))
    q = np.asarray(xy, dtype=float)
    xo, yo, po, c = path.evaluate(s)
    dx, dy = xo - q[..., 0], yo - q[..., 1]
    cp, sp = np.cos(po), np.sin(po)
    x_e = dx * cp + dy * sp
    y_e = dx * sp - dy * cp
    psi_e = wrap_angle(po - np.asarray(psi, dtype=float))
    return x_e, y_e, psi_e, c


def error_rates(x_e, y_e, psi_e, c, s_dot, v, omega, beta_dot=0.0):
    """
    Return (x_e', y_e', psi_e') from the error kinematics (9), (10) corrected, (11).

    Parameters
    ----------
    x_e, y_e : float or ndarray
        Along- and cross-track errors [m].
    psi_e : float or ndarray
        Heading error [rad].
    c : float or ndarray
        Path curvature c(s) [1/m].
    s_dot : float or ndarray
        Virtual-target speed [m/s].
    v : float or ndarray
        UAV speed [m/s].
    omega : float or ndarray
        Yaw rate [rad/s].
    beta_dot : float or ndarray
        Sideslip rate [rad/s].

    Returns
    -------
    tuple of float or ndarray

    Notes
    -----
    x_e' = s' - y_e c s' - v cos psi_e (9); y_e' = x_e c s' - v sin psi_e (10, ERRATA);
    psi_e' = c s' - omega - beta' (11).

    """
    dx = s_dot - y_e * c * s_dot - v * np.cos(psi_e)
    dy = x_e * c * s_dot - v * np.sin(psi_e)
    dpsi = c * s_dot - omega - beta_dot
    return dx, dy, dpsi
