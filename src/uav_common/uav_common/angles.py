"""
The one angle wrap of the stack (pure: numpy only).

Convention: every wrapped angle lies in [-pi, pi) [rad] (so pi itself wraps to -pi). An angle
already in the interval is returned unchanged, bit for bit, so wrapping a difference that needs
no wrap adds no rounding. The tracker's Frenet errors, the avoider's interrupt heading, the
planner's join checks, the evaluation's encounters and the orchestrator's reports all call
:func:`wrap_angle`.
"""

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """
    Wrap an angle [rad] (scalar or array) to [-pi, pi).

    A Python float or int gives a float; anything else an ndarray of floats. Values already in
    [-pi, pi) come back unchanged; the others as (angle + pi) mod 2 pi - pi. A non-finite angle
    gives NaN.
    """
    if isinstance(angle, (float, int)) and not isinstance(angle, bool):
        a = float(angle)
        if -math.pi <= a < math.pi:
            return a
        return (a + math.pi) % TWO_PI - math.pi
    a = np.asarray(angle, dtype=float)
    inside = (a >= -math.pi) & (a < math.pi)
    return np.where(inside, a, (a + math.pi) % TWO_PI - math.pi)
