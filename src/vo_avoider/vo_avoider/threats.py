"""
Detection and hysteresis: which obstacles count, and when an avoidance is (re)issued.

Detection (the issue's "Detection" item): only obstacles within the detection range r of the
UAV count; the first moment one of them is on a collision course (cone test) is the detection
point, and an avoidance is issued there.

Hysteresis: an avoidance is issued once per threat. While it is active it is reissued only when
the prediction changes:

- ``new_obstacle``: an obstacle id not in the active threat set is COLLIDING, and the path being
  flown (when known) does not clear it in space-time;
- ``maneuver``: a threat's velocity differs from the one the decision used by more than
  ``maneuver_speed``, or its position drifts from the predicted one by more than
  ``maneuver_distance``;
- ``path_collides``: the path being flown, received after the issue, violates R_i for an
  obstacle in range, while the issued decision had been verified clear (or its clearance
  has since worsened by more than ``maneuver_distance``).

A reissue keeps the active side when that side can escape (no flip-flopping). The avoidance ends
when every threat is out of range or no longer approaching (the encounter is over).
"""

from dataclasses import dataclass, replace
import enum
import math

import numpy as np

from vo_avoider.cones import ConeStatus
from vo_avoider.interrupt import NO_SIDE, decide
from vo_avoider.verify import path_clearance, verify_decision


class Reason(enum.Enum):
    """Why :meth:`ThreatTracker.step` issued an avoidance, or why it did not."""

    NEW_THREAT = 'new_threat'
    NEW_OBSTACLE = 'new_obstacle'
    MANEUVER = 'maneuver'
    PATH_COLLIDES = 'path_collides'
    IDLE = 'idle'
    ACTIVE = 'active'
    ENDED = 'ended'
    UNVERIFIED_WITHHELD = 'unverified_withheld'
    INESCAPABLE = 'inescapable'
    NO_COLLISION = 'no_collision'   # a trigger fired but nothing collides now: kept, refreshed


#: Reasons that issue an avoidance.
TRIGGERS = (Reason.NEW_THREAT, Reason.NEW_OBSTACLE, Reason.MANEUVER, Reason.PATH_COLLIDES)


def in_range(uav_position, positions, detection_range):
    """Return the mask of obstacles whose centre is within ``detection_range`` [m]."""
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    d = np.hypot(pos[:, 0] - uav_position[0], pos[:, 1] - uav_position[1])
    return d <= detection_range


@dataclass(frozen=True, eq=False)
class Avoidance:
    """
    An issued avoidance.

    Attributes
    ----------
    time : float
        Detection time [s] (the odometry stamp of the decision).
    ids : ndarray of int
        Ids of the COLLIDING obstacles the decision handled.
    positions, velocities : ndarray, shape (m, 2)
        Their states at ``time`` [m], [m/s].
    side : int
        Turn side issued.
    q : ndarray, shape (2,)
        Interrupt point issued [m].
    q_heading : float
        Heading at Q [rad].
    cleared : bool
        True when the issued candidate was verified clear (False also when not verified).
    clearance : float
        Its predicted clearance [m] (-inf when not verified).
    path : PHPath or None
        The verified candidate's path (what the planner publishes); None when not verified.

    """

    time: float
    ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    side: int
    q: np.ndarray
    q_heading: float
    cleared: bool
    clearance: float
    path: object = None


@dataclass(frozen=True, eq=False)
class Step:
    """
    Result of one :meth:`ThreatTracker.step`.

    Attributes
    ----------
    decision : Decision
        The printed decision for the current scene (in-range obstacles).
    verification : Verification or None
        Present when an avoidance was (re)issued and verification ran.
    issued : Avoidance or None
        The avoidance issued at this step (None: nothing to publish).
    reason : Reason
        One of :data:`TRIGGERS` when issued; otherwise IDLE, ACTIVE, ENDED,
        UNVERIFIED_WITHHELD, INESCAPABLE or NO_COLLISION (a trigger fired but nothing collides
        now: the avoidance is kept, refreshed to the new states).
    trigger : Reason or None
        For NO_COLLISION, the trigger that fired.
    active : Avoidance or None
        The avoidance in force after this step.

    """

    decision: object
    verification: object
    issued: object
    reason: Reason
    active: object
    trigger: object = None


class ThreatTracker:
    """
    Stateful wrapper of the pure decision that issues each avoidance once (hysteresis).

    Parameters
    ----------
    config : AvoiderConfig
    planning : PlanningConfig, optional
        The planner's configuration the verification plans with (default
        ``config.planning()``).

    """

    def __init__(self, config, planning=None):
        self.config = config
        self.planning = config.planning() if planning is None else planning
        self.active = None

    def reset(self):
        self.active = None

    def step(self, t, uav_pose, speed, ids, positions, velocities, radii, goal=None,
             kappa_start=None, path=None, path_fresh=False, path_s=0.0):
        """
        Process one detection instant.

        Parameters
        ----------
        t : float
            Time of the UAV state [s]; obstacle states hold at t.
        uav_pose : array_like, shape (3,)
            (x, y, heading) [m, m, rad].
        speed : float
            UAV speed [m/s], > 0.
        ids : array_like of int, shape (n,)
            Obstacle ids (all of them; the range filter is applied here).
        positions, velocities : array_like, shape (n, 2)
            Obstacle states at t [m], [m/s].
        radii : array_like, shape (n,)
            Combined radii R_i [m].
        goal : array_like, shape (3,), optional
            Mission goal; without it the decision is not verified.
        kappa_start : float, optional
            Curvature flown now [1/m].
        path : PHPath, optional
            The path being flown.
        path_fresh : bool
            True when ``path`` arrived after the active avoidance was issued (it is that
            avoidance's path); a stale path is not used for the ``path_collides`` test (it is
            the path the avoidance replaces).
        path_s : float
            Arc length of the UAV on ``path`` [m].

        Returns
        -------
        Step

        """
        cfg = self.config
        pose = np.asarray(uav_pose, dtype=float)
        ids = np.asarray(ids).reshape(-1)
        pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
        rad = np.asarray(radii, dtype=float).reshape(-1)
        mask = in_range(pose[:2], pos, cfg.detection_range)
        ids, pos, vel, rad = ids[mask], pos[mask], vel[mask], rad[mask]
        preferred = self.active.side if self.active is not None else NO_SIDE
        decision = decide(pose[:2], pose[2], speed, pos, vel, rad, cfg, preferred)
        status = decision.report.status
        reason = self._trigger(t, ids, pos, vel, rad, status, speed, path, path_fresh, path_s)
        if reason in (Reason.IDLE, Reason.ACTIVE, Reason.ENDED):
            if reason is Reason.ENDED:
                self.active = None
            return Step(decision, None, None, reason, self.active)
        colliding = status == ConeStatus.COLLIDING
        if not np.any(colliding):
            # a threat manoeuvred (or the path test fired) but nothing is on a collision course
            # now: keep the avoidance, refreshed to the new states so the trigger does not repeat
            keep = np.isin(ids, self.active.ids)
            self.active = replace(self.active, time=float(t), ids=ids[keep].copy(),
                                  positions=pos[keep].copy(), velocities=vel[keep].copy())
            return Step(decision, None, None, Reason.NO_COLLISION, self.active, reason)
        verification = None
        if cfg.verify and goal is not None:
            verification = verify_decision(decision, pose, speed, t, goal, pos, vel, rad, cfg,
                                           kappa_start, self.planning)
            pick = verification.best
            if not verification.cleared and not cfg.publish_unverified:
                return Step(decision, verification, None, Reason.UNVERIFIED_WITHHELD,
                            self.active)
            side, q, hq = pick.side, pick.q, pick.q_heading
            cleared, clearance = verification.cleared, pick.clearance
            path_out = pick.path if pick.flyable else None
        else:
            if not decision.escapable:
                return Step(decision, None, None, Reason.INESCAPABLE, self.active)
            side, q, hq = decision.side, decision.q, decision.q_heading
            cleared, clearance, path_out = False, -math.inf, None
        issued = Avoidance(float(t), ids[colliding].copy(), pos[colliding].copy(),
                           vel[colliding].copy(), int(side), np.array(q, dtype=float),
                           float(hq), bool(cleared), float(clearance), path_out)
        self.active = issued
        return Step(decision, verification, issued, reason, issued)

    def _trigger(self, t, ids, pos, vel, rad, status, speed, path, path_fresh, path_s):
        cfg = self.config
        colliding = status == ConeStatus.COLLIDING
        act = self.active
        if act is None:
            return Reason.NEW_THREAT if np.any(colliding) else Reason.IDLE
        approaching = (status == ConeStatus.COLLIDING) | (status == ConeStatus.CLEAR) | \
            (status == ConeStatus.INSIDE)
        live = np.isin(ids, act.ids) & approaching
        if not np.any(live) and not np.any(colliding):
            return Reason.ENDED
        # maneuver of a threat
        for j in np.flatnonzero(np.isin(ids, act.ids)):
            k = int(np.flatnonzero(act.ids == ids[j])[0])
            predicted = act.positions[k] + act.velocities[k] * (t - act.time)
            if (np.linalg.norm(vel[j] - act.velocities[k]) > cfg.maneuver_speed
                    or np.linalg.norm(pos[j] - predicted) > cfg.maneuver_distance):
                return Reason.MANEUVER
        fresh = path is not None and path_fresh
        new = colliding & ~np.isin(ids, act.ids)
        if np.any(new):
            if not fresh:
                return Reason.NEW_OBSTACLE
            clearance, _ = path_clearance(path, speed, t, pos[new], vel[new], rad[new], path_s)
            if clearance < 0.0:
                return Reason.NEW_OBSTACLE
        if fresh and ids.size:
            clearance, _ = path_clearance(path, speed, t, pos, vel, rad, path_s)
            if clearance < 0.0 and (act.cleared
                                    or clearance < act.clearance - cfg.maneuver_distance):
                return Reason.PATH_COLLIDES
        return Reason.ACTIVE


def first_detection(path, speed, obstacle_start, obstacle_velocity, radius, detection_range,
                    dt=0.02):
    """
    Return the first time [s] a UAV flying ``path`` from t = 0 detects a colliding obstacle.

    Parameters
    ----------
    path : PHPath
        Nominal path, flown from its start at t = 0.
    speed : float
        Constant UAV speed along it [m/s].
    obstacle_start, obstacle_velocity : array_like, shape (2,)
        Obstacle centre at t = 0 [m] and its constant velocity [m/s].
    radius : float
        Combined radius R_i [m].
    detection_range : float
        r [m].
    dt : float
        Scan step [s]; the first step where the obstacle is in range and COLLIDING is refined
        by bisection to 1e-10 s.

    Returns
    -------
    float
        Detection time [s]; inf when the obstacle is never detected on a collision course.

    """
    o0 = np.asarray(obstacle_start, dtype=float)
    vo = np.asarray(obstacle_velocity, dtype=float)
    end = path.length / speed

    def detected(ts):
        x, y, h, _ = path.evaluate(np.minimum(ts * speed, path.length))
        px, py = o0[0] + vo[0] * ts - x, o0[1] + vo[1] * ts - y
        d = np.hypot(px, py)
        wx, wy = speed * np.cos(h) - vo[0], speed * np.sin(h) - vo[1]
        pw = px * wx + py * wy
        line = np.abs(px * wy - py * wx) / np.maximum(np.hypot(wx, wy), 1e-300)
        return (d <= detection_range) & (d > radius) & (pw > 0.0) & (line < radius)

    ts = np.append(np.arange(0.0, end, dt), end)
    hit = detected(ts)
    if not np.any(hit):
        return math.inf
    i = int(np.argmax(hit))
    if i == 0:
        return 0.0
    lo, hi = float(ts[i - 1]), float(ts[i])
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        if detected(np.array([mid]))[0]:
            hi = mid
        else:
            lo = mid
    return hi
