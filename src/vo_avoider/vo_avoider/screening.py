"""
Screening of manoeuvre candidates before they are realized as PH paths (pure, vectorized).

A candidate is a heading of the bands (sense, turn amount a_k) and a time t_q at which the UAV,
flying the turn-then-straight manoeuvre, reaches the interrupt point Q and turns back to the
goal. Its *proxy* flight is the bands' turn (arc), the straight leg to Q, then a straight line
from Q to the goal at the same speed. The proxy's predicted clearance against every obstacle
(constant velocity) is the minimum of

- the arc's lower bound (:attr:`vo_avoider.bands.Bands.arc_clearance`),
- the closest point of approach on each straight leg (relative motion is linear: closed form).

Screening hundreds of candidates costs one numpy pass; only the best few are planned with the
planner's replan function and verified exactly. The proxy ignores the rounding of the PH path
at Q, which the verification then measures.
"""

from dataclasses import dataclass
import math

import numpy as np

#: Seconds after the last obstacle's passing time at which Q may be placed.
Q_DELAYS = (0.5, 2.0, 4.0, 8.0)


@dataclass(frozen=True, eq=False)
class Candidates:
    """
    Screened manoeuvres, one row each.

    Attributes
    ----------
    sense_index, k : ndarray of int, shape (m,)
        Bands indices (sense, turn amount).
    t_q : ndarray, shape (m,)
        Time at which Q is reached [s].
    q : ndarray, shape (m, 2)
        Q relative to the UAV [m].
    clearance : ndarray, shape (m,)
        Proxy clearance beyond R_j [m].
    length : ndarray, shape (m,)
        Proxy path length to the goal [m].

    """

    sense_index: np.ndarray
    k: np.ndarray
    t_q: np.ndarray
    q: np.ndarray
    clearance: np.ndarray
    length: np.ndarray

    def __len__(self):
        return int(self.k.size)


def _leg_min(r0, w, duration):
    """Closest approach over [0, duration] of r0 + w t; shapes (m, n, 2), (m, n, 2), (m, 1)."""
    w2 = np.sum(w * w, axis=-1)
    rw = np.sum(r0 * w, axis=-1)
    t = np.clip(-rw / np.maximum(w2, 1e-300), 0.0, duration)
    m = r0 + w * t[..., None]
    return np.hypot(m[..., 0], m[..., 1])


def screen(bands, speed, positions, velocities, radii, goal, ks, delays=Q_DELAYS,
           min_leg=0.0):
    """
    Screen the candidates (sense index, k) of ``ks`` for every Q delay.

    Parameters
    ----------
    bands : Bands
        Bands of the UAV at the origin (positions relative to the UAV).
    speed : float
        Ground speed [m/s], > 0.
    positions, velocities : ndarray, shape (n, 2)
        Obstacles relative to the UAV [m] and their velocities [m/s].
    radii : ndarray, shape (n,)
        R_j [m].
    goal : array_like, shape (2,)
        Goal relative to the UAV [m].
    ks : sequence of (int, int)
        (sense index, turn index) pairs to screen.
    delays : sequence of float
        Q delays after the passing time [s].
    min_leg : float
        Shortest straight leg before Q [m].

    Returns
    -------
    Candidates

    """
    ks = np.asarray(list(ks), dtype=int).reshape(-1, 2)
    delays = np.asarray(delays, dtype=float)
    si = np.repeat(ks[:, 0], delays.size)
    k = np.repeat(ks[:, 1], delays.size)
    d = np.tile(delays, ks.shape[0])
    t_turn = bands.turn_times[k]
    t_q = np.maximum(np.maximum(bands.passing_time[si, k], t_turn) + d,
                     t_turn + min_leg / speed)
    end = bands.ends[si, k]                                         # (m, 2)
    g = bands.velocities[si, k]                                     # (m, 2)
    q = end + g * (t_q - t_turn)[:, None]
    to_goal = np.asarray(goal, dtype=float)[None, :] - q
    dist_goal = np.hypot(to_goal[:, 0], to_goal[:, 1])
    u = to_goal / np.maximum(dist_goal, 1e-9)[:, None]
    pos = np.asarray(positions, dtype=float)
    vel = np.asarray(velocities, dtype=float)
    rad = np.asarray(radii, dtype=float)
    if pos.shape[0] == 0:
        clearance = np.full(k.size, math.inf)
    else:
        # leg B: from the turn's end (t_turn) to Q (t_q) along g
        ob = pos[None] + vel[None] * t_turn[:, None, None]
        r_b = end[:, None, :] - ob
        w_b = g[:, None, :] - vel[None]
        leg_b = _leg_min(r_b, w_b, (t_q - t_turn)[:, None])
        # leg C: from Q (t_q) to the goal at ground speed
        oc = pos[None] + vel[None] * t_q[:, None, None]
        r_c = q[:, None, :] - oc
        w_c = speed * u[:, None, :] - vel[None]
        leg_c = _leg_min(r_c, w_c, (dist_goal / speed)[:, None])
        straight = np.min(np.minimum(leg_b, leg_c) - rad[None, :], axis=1)
        clearance = np.minimum(bands.arc_clearance[si, k], straight)
    length = speed * t_q + dist_goal
    return Candidates(si, k, t_q, q, clearance, length)
