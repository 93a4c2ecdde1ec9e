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
Q_DELAYS = (0.5, 2.0, 4.0)
#: Seconds after the end of the turn at which Q may be placed as well (an early return).
Q_EARLY = (1.0, 3.0, 6.0)
#: [s] time step of the sampled Dubins return legs of :func:`refine`.
RETURN_DT = 0.25
#: [rad] a first leg whose Dubins path turns more than the manoeuvre's own turn plus this is a
#: loop (:func:`refine`).
LOOP_TURN = math.pi / 2.0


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
    clear_to_q : ndarray, shape (m,)
        Proxy clearance of the turn and the leg to Q alone [m].

    """

    sense_index: np.ndarray
    k: np.ndarray
    t_q: np.ndarray
    q: np.ndarray
    clearance: np.ndarray
    length: np.ndarray
    clear_to_q: np.ndarray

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
    # Q at the passing time plus each delay, or early, a few seconds after the turn
    d = np.concatenate([np.asarray(delays, dtype=float), np.asarray(Q_EARLY, dtype=float)])
    after_pass = np.concatenate([np.ones(len(delays), bool), np.zeros(len(Q_EARLY), bool)])
    si = np.repeat(ks[:, 0], d.size)
    k = np.repeat(ks[:, 1], d.size)
    after = np.tile(after_pass, ks.shape[0])
    d = np.tile(d, ks.shape[0])
    t_turn = bands.turn_times[si, k]
    t_ref = np.where(after, np.maximum(bands.passing_time[si, k], t_turn), t_turn)
    t_q = np.maximum(t_ref + d, t_turn + min_leg / speed)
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
        clear_to_q = clearance.copy()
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
        to_q = np.min(leg_b - rad[None, :], axis=1)
        back = np.min(leg_c - rad[None, :], axis=1)
        clear_to_q = np.minimum(bands.arc_clearance[si, k], to_q)
        clearance = np.minimum(clear_to_q, back)
    length = speed * t_q + dist_goal
    return Candidates(si, k, t_q, q, clearance, length, clear_to_q)


def refine(cands, rows, bands, speed, positions, velocities, radii, goal, radius):
    """
    Replace the straight return of candidate ``rows`` by the Dubins path to the goal pose.

    The PH realization returns to the goal along Dubins via poses (turn radius ``radius``)
    where one quintic cannot, so its length and clearance are those of the Dubins path (sampled
    every RETURN_DT seconds; the allowance (|v| + |v_j|) RETURN_DT / 2 is subtracted, so the
    proxy stays conservative). Returns (clearance, length) arrays for ``rows``.

    The first leg, from the UAV (at the origin, course ``bands.course``) to Q, is realized the
    same way: where its Dubins path at ``radius`` turns by more than ROUTE_SINGLE_TURN, the
    realization follows it, so its length counts instead of the proxy's arc and straight leg.
    A Q too close for the Dubins turn to reach its heading directly gets a loop (a full circle
    first: a path of 1831 m for a 609 m route in the evaluation's encounter 1:576, which then
    timed out); a first leg that turns more than the manoeuvre's own turn plus LOOP_TURN is
    such a loop, and its candidate is given a clearance of -inf here: it is not among the
    candidates that clear, and is realized only after them (ours, 2026-12-18).

    """
    from ph_planner.dubins import ROUTE_SINGLE_TURN, sample, shortest, turning

    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    allowance = (speed + np.hypot(vel[:, 0], vel[:, 1])) * RETURN_DT / 2.0
    goal = np.asarray(goal, dtype=float)
    clear = np.empty(len(rows))
    length = np.empty(len(rows))
    start = (0.0, 0.0, float(bands.course))
    for n, j in enumerate(rows):
        i, k = int(cands.sense_index[j]), int(cands.k[j])
        q = (float(cands.q[j, 0]), float(cands.q[j, 1]), float(bands.headings[i, k]))
        word0, pieces0 = shortest(start, q, radius)
        turn0 = turning(word0, pieces0, radius)
        first = float(sum(pieces0)) if turn0 > ROUTE_SINGLE_TURN else speed * cands.t_q[j]
        word, pieces = shortest(q, goal, radius)
        pts, s = sample(q, word, pieces, radius, speed * RETURN_DT)
        t = cands.t_q[j] + s / speed
        worst = math.inf
        for o in range(pos.shape[0]):
            d = np.hypot(pts[:, 0] - pos[o, 0] - vel[o, 0] * t,
                         pts[:, 1] - pos[o, 1] - vel[o, 1] * t)
            worst = min(worst, float(d.min()) - rad[o] - allowance[o])
        loop = turn0 > float(bands.amounts[k]) + LOOP_TURN
        clear[n] = -math.inf if loop else min(float(cands.clear_to_q[j]), worst)
        length[n] = first + sum(pieces)
    return clear, length
