"""
Space-time verification of a decision (beyond the paper, ERRATA "Section 2.3", last item).

The paper never checks that the replanned path, detection point -> Q -> goal, misses the moving
obstacle. Here each candidate Q is planned with the planner's own replan function
(:func:`ph_planner.replan.replan`, with the planner's configuration: so the verified path is
the published one) and flown at the UAV's speed from the detection time t0; its separation from
every obstacle's predicted constant-velocity motion is bounded from below by
:func:`ph_planner.safety.swept_clearance` (within 5 mm of the exact root-based value, never
above it) and compared with R_i.

Candidate order (the first one that is flyable and clears wins):

1. the printed decision itself (its side, R = R_i + q_margin, t = min t_ci, the printed Q);
2. the same side, Q on that side, with the margin R + k * margin_step (k = 0..3), and for each
   margin the guidance time t (1 + j * later_step) (j = 0..2), i.e. a later Q;
3. the other side, in the same order.

The same side is tried first so that a verified answer flips side only when that side has no
clearing candidate (hysteresis, no flip-flopping). When no candidate clears, the flyable
candidate with the largest clearance is reported (``best``) and ``cleared`` is False.
"""

from dataclasses import dataclass, replace
import math

import numpy as np

from ph_planner.replan import Refusal, replan
from ph_planner.safety import swept_clearance
from vo_avoider.interrupt import interrupt_point, q_heading_for

#: Margins k * margin_step and later guidance times t (1 + j * later_step) that are tried.
MARGIN_LEVELS = (0, 1, 2, 3)
LATER_LEVELS = (0, 1, 2)
#: Curvature bound used only to draw the printed path when it is not flyable at kappa_max.
RELAXED_KAPPA = 1.0


@dataclass(frozen=True, eq=False)
class Candidate:
    """
    One replanned path detection point -> Q -> goal and its clearance.

    Attributes
    ----------
    label : str
        'printed', or 'side=+1 margin=20 later=1.25' and so on.
    side : int
        +1 anticlockwise, -1 clockwise.
    margin : float
        Extra margin added to R [m].
    later : float
        Factor on the guidance time.
    q : ndarray, shape (2,)
        Interrupt point [m].
    q_heading : float
        Heading at Q [rad].
    flyable : bool
        True when ``plan_path`` met kappa_max.
    max_curvature : float
        max|kappa| of the path [1/m] (of the relaxed path, or the best reachable value, when
        not flyable; inf when no path could be built).
    clearance : float
        min_j (distance_j - R_j) over the obstacles [m]; -inf when no path could be built.
    worst : int
        Index of the obstacle that sets the clearance (-1 when none).
    path : PHPath or None
        The planned path (the relaxed one for a non-flyable printed candidate).
    reason : str
        Why the candidate fails, '' when it clears.
    plan : PlanResult or None
        The planner's result (what the planner will publish) when flyable.

    """

    label: str
    side: int
    margin: float
    later: float
    q: np.ndarray
    q_heading: float
    flyable: bool
    max_curvature: float
    clearance: float
    worst: int
    path: object
    reason: str
    plan: object = None

    @property
    def clears(self):
        return self.flyable and self.clearance >= 0.0


@dataclass(frozen=True, eq=False)
class Verification:
    """
    Outcome of the space-time verification.

    Attributes
    ----------
    printed : Candidate
        The printed decision's path and its predicted clearance.
    chosen : Candidate or None
        The first candidate that clears; None when none does.
    best : Candidate
        ``chosen`` if any, else the flyable candidate with the largest clearance (else the
        printed one).
    candidates : tuple of Candidate
        Every candidate tried, in order.

    """

    printed: Candidate
    chosen: object
    best: Candidate
    candidates: tuple

    @property
    def cleared(self):
        return self.chosen is not None


def _clears(candidate, config):
    """Return whether a candidate is flyable and clears R_i by config.clearance_margin."""
    return candidate.flyable and candidate.clearance >= config.clearance_margin


def path_clearance(path, speed, t0, positions, velocities, radii, s0=0.0):
    """
    Return (clearance [m], index) of a path flown at ``speed`` from time ``t0`` at arc ``s0``.

    Obstacle positions hold at t0. clearance = min_j (d_j - R_j), a proven lower bound
    (:func:`ph_planner.safety.swept_clearance`); (inf, -1) without obstacles.

    """
    c = swept_clearance(path, speed, t0, positions, velocities, radii, s0=s0)
    return c.clearance, c.worst


def _candidate(label, side, margin, later, q, q_heading, start_pose, goal, speed, t0, pos, vel,
               rad, planning, kappa_start, relax):
    via = np.array([(q[0], q[1], q_heading)], dtype=float)
    result = replan(start_pose, kappa_start, via, goal, planning)
    flyable, path, reason, kmax = result.ok, result.path, result.message, math.inf
    if result.ok:
        kmax = float(np.max(result.plan.max_curvature))
    elif result.refusal is Refusal.INFEASIBLE_CURVATURE:
        kmax = result.best_curvature
        reason = f'kappa {kmax:.4g} 1/m'
        if relax:   # draw the printed path anyway, at a relaxed bound
            drawn = replan(start_pose, kappa_start, via, goal,
                           replace(planning, kappa_max=RELAXED_KAPPA))
            if drawn.ok:
                path, kmax = drawn.path, float(np.max(drawn.plan.max_curvature))
    if path is None:
        return Candidate(label, side, margin, later, q, q_heading, False, kmax, -math.inf, -1,
                         None, reason or 'no path', result)
    clearance, worst = path_clearance(path, speed, t0, pos, vel, rad)
    if flyable and clearance < 0.0:
        reason = f'clearance {clearance:.3g} m'
    return Candidate(label, side, margin, later, q, q_heading, flyable, kmax, clearance, worst,
                     path, reason, result if flyable else None)


def verify_decision(decision, start_pose, speed, t0, goal, positions, velocities, radii, config,
                    kappa_start=None, planning=None):
    """
    Verify a printed decision in space and time, trying the documented candidates in order.

    Parameters
    ----------
    decision : Decision
        The printed decision (``decision.needed`` must be True).
    start_pose : array_like, shape (3,)
        (x, y, heading) of the UAV at the detection point [m, m, rad].
    speed : float
        UAV speed [m/s].
    t0 : float
        Detection time [s]; obstacle positions hold at t0.
    goal : array_like, shape (3,)
        Goal pose of the current mission [m, m, rad].
    positions, velocities, radii : ndarray
        Obstacles in range, shapes (n, 2), (n, 2), (n,); R_i combined [m].
    config : AvoiderConfig
        q_heading, q_margin, margin_step, later_step, clearance_margin.
    kappa_start : float, optional
        Curvature flown at the detection point [1/m] (the planner's G2 gate decides).
    planning : PlanningConfig, optional
        The planner's configuration; default ``config.planning()``.

    Returns
    -------
    Verification

    """
    if not decision.needed:
        raise ValueError('decision.needed is False: there is nothing to verify')
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    start_pose = np.asarray(start_pose, dtype=float)
    goal = np.asarray(goal, dtype=float)
    planning = config.planning() if planning is None else planning
    ks = kappa_start
    pu, heading = start_pose[:2], float(start_pose[2])
    common = (start_pose, goal, speed, t0, pos, vel, rad, planning, ks)
    printed = _candidate('printed', decision.side, 0.0, 1.0, decision.q, decision.q_heading,
                         *common, relax=True)
    candidates = [printed]
    chosen = printed if _clears(printed, config) else None
    k = decision.deciding
    angles = {1: decision.psi, -1: decision.phi}
    base_r = decision.radius_q
    seen = [decision.q]
    if chosen is None:
        for side in (decision.side, -decision.side):
            for m in MARGIN_LEVELS:
                for j in LATER_LEVELS:
                    later = 1.0 + j * config.later_step
                    margin = m * config.margin_step
                    o_hat = pos[k] + vel[k] * decision.guidance_time * later
                    q = interrupt_point(o_hat, vel[k], base_r + margin, heading, side,
                                        printed=False)
                    if any(np.allclose(q, s, atol=1e-9) for s in seen):
                        continue
                    seen.append(q)
                    hq = q_heading_for(config.q_heading, pu, heading, side, angles[side], q)
                    label = f'side={side:+d} margin={margin:g} later={later:g}'
                    cand = _candidate(label, side, margin, later, q, hq, *common, relax=False)
                    candidates.append(cand)
                    if _clears(cand, config):
                        chosen = cand
                        break
                if chosen is not None:
                    break
            if chosen is not None:
                break
    if chosen is not None:
        best = chosen
    else:
        flyable = [c for c in candidates if c.flyable]
        best = max(flyable, key=lambda c: c.clearance) if flyable else printed
    return Verification(printed, chosen, best, tuple(candidates))
