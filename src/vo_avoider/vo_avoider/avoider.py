"""
The avoider's one step: an odometry sample and the obstacles in, a decision out (pure).

:class:`Avoider` is what the node calls on every odometry message and what the evaluation calls
on every simulated step, so both run the same rules. It holds the history the decision needs
(the interrupt waiting for its path, the alert counter, the turn sense in force) and nothing
else; the caller converts messages to :class:`UavState` and :class:`ObstacleSet` and back.

Two decision rules (``AvoiderConfig.decision``):

``bands`` (default, ours; README "vo_avoider")
    Receding horizon. On every step the path being flown is re-checked against every obstacle
    in range (constant-velocity prediction, :func:`ph_planner.safety.swept_clearance`, a proven
    lower bound of the exact clearance). When it falls below ``alert_margin`` on M of the last N
    steps, the conflict bands of :mod:`vo_avoider.bands` are computed and the free heading
    nearest the current course (keeping the turn sense in force, the first free run of each
    sense only: no turn sweeps through a conflict band) is realized as a PH replan: detection
    pose -> Q on that heading, past the point where every obstacle is behind -> goal, built by
    the planner's own :func:`ph_planner.replan.replan` and verified in space-time against every
    obstacle with ``clearance_margin``. No free heading: RECOVERY, the heading that maximizes
    the minimum predicted distance, as the tightest flyable turn. Once every obstacle recedes,
    a direct path to the goal is tried and taken when it verifies (back to the route).

``paper`` (section 2.3, with our space-time verification unless ``verify`` is false)
    :class:`vo_avoider.threats.ThreatTracker`: one interrupt point per threat, the printed
    decision, the documented verification ladder and hysteresis.

Thresholds and why (all parameters of :class:`vo_avoider.config.AvoiderConfig`):

- ``clearance_margin`` 5 m: room for tracking error (cross-track RMS 0.4 m, max a few m).
- ``alert_margin`` 2.5 m: below the margin the path was verified with, so prediction noise on
  a verified path does not re-decide it every step (hysteresis).
- ``alert_m`` / ``alert_n`` = 2 / 3: one noisy step never alerts; two of three do (40 ms at
  50 Hz, against closing times of several seconds at the sensor ranges used).
- ``band_buffer`` 5 deg: the realized PH turn starts at the flown curvature and is slower than
  the model's constant-rate turn, so the heading is taken that far inside the free band.
"""

from collections import deque
from dataclasses import dataclass, replace
import enum
import math

import numpy as np

from ph_planner.design import TRANSITION_RATE_FRACTION
from ph_planner.dubins import route_poses
from ph_planner.dubins import shortest as dubins_shortest
from ph_planner.replan import replan
from ph_planner.safety import paths_clearance, swept_clearance
from uav_common.angles import wrap_angle
from uav_common.obstacles import TRAFFIC_ID_BASE
from vo_avoider.bands import SENSES, heading_bands, lookahead_for
from vo_avoider.report import FirstDetection
from vo_avoider.screening import refine, screen
from vo_avoider.threats import ThreatTracker


class Status(enum.Enum):
    """What the avoider is doing after a step (the node's status message)."""

    IDLE = 'idle'                    # no obstacle in range
    CLEAR = 'clear'                  # obstacles in range, the flown path clears them
    CONFLICT = 'conflict'            # the flown path conflicts; not yet M of N steps
    AVOIDING = 'avoiding'            # an interrupt was issued on this step
    RECOVERY = 'recovery'            # no free heading: the recovery heading was issued
    NO_SOLUTION = 'no_solution'      # conflict, and nothing flyable to publish
    PAPER = 'paper'                  # decision 'paper': see ``Step.paper``


class Kind(enum.Enum):
    """Why an interrupt was issued."""

    AVOID = 'avoid'          # a verified conflict-free heading
    RECOVERY = 'recovery'    # no free heading: maximize the minimum distance
    BEST_EFFORT = 'best_effort'  # free headings, but no realization verified: the best one
    RESUME = 'resume'        # back to the goal once every obstacle recedes
    PAPER = 'paper'          # the paper's interrupt point Q


@dataclass(frozen=True)
class UavState:
    """
    What every core needs from one odometry sample (SI units, frame ``map``).

    Attributes
    ----------
    t : float
        Stamp [s].
    x, y : float
        Position [m].
    course : float
        Direction of the ground velocity [rad] (the odometry twist, not the body yaw: they
        differ by the crab angle under wind or sideslip).
    ground_speed : float
        [m/s].
    curvature : float
        Curvature flown [1/m]: yaw rate / ground speed.

    """

    t: float
    x: float
    y: float
    course: float
    ground_speed: float
    curvature: float = 0.0

    def __post_init__(self):
        for name in ('t', 'x', 'y', 'course', 'ground_speed', 'curvature'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'{name}={getattr(self, name)!r} must be finite')
        if self.ground_speed < 0.0:
            raise ValueError(f'ground_speed={self.ground_speed!r} must be >= 0 [m/s]')

    @property
    def position(self):
        return np.array([self.x, self.y])

    @property
    def pose(self):
        return np.array([self.x, self.y, self.course])


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """
    Obstacle states at one instant.

    Attributes
    ----------
    ids : ndarray of int, shape (n,)
    positions, velocities : ndarray, shape (n, 2)
        Centres [m] and velocities [m/s].
    radii : ndarray, shape (n,)
        R_obstacle [m] (the avoider adds R_s).

    """

    ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray

    def __post_init__(self):
        ids = np.asarray(self.ids).reshape(-1)
        pos = np.asarray(self.positions, dtype=float).reshape(-1, 2)
        vel = np.asarray(self.velocities, dtype=float).reshape(-1, 2)
        rad = np.asarray(self.radii, dtype=float).reshape(-1)
        n = ids.size
        if pos.shape != (n, 2) or vel.shape != (n, 2) or rad.shape != (n,):
            raise ValueError(f'ids, positions, velocities, radii must have shapes (n,), (n, 2), '
                             f'(n, 2), (n,); got {ids.shape}, {pos.shape}, {vel.shape}, '
                             f'{rad.shape}')
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))
                and np.all(np.isfinite(rad)) and np.all(rad > 0)):
            raise ValueError('obstacle states must be finite and radii > 0')
        for name, arr in (('ids', ids), ('positions', pos), ('velocities', vel),
                          ('radii', rad)):
            object.__setattr__(self, name, arr)

    @classmethod
    def empty(cls):
        return cls(np.zeros(0, dtype=int), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))

    @classmethod
    def trusted(cls, ids, positions, velocities, radii):
        """Build from float arrays already checked (no copy, no validation: hot paths)."""
        out = object.__new__(cls)
        for name, arr in (('ids', ids), ('positions', positions), ('velocities', velocities),
                          ('radii', radii)):
            object.__setattr__(out, name, arr)
        return out

    def __len__(self):
        return int(self.ids.size)

    def take(self, index):
        """Return the obstacles selected by a mask or an index array."""
        return ObstacleSet.trusted(self.ids[index], self.positions[index],
                                    self.velocities[index], self.radii[index])

    def at(self, dt):
        """Return the same obstacles ``dt`` seconds later (constant velocity)."""
        return ObstacleSet.trusted(self.ids, self.positions + self.velocities * dt,
                                    self.velocities, self.radii)


@dataclass(frozen=True, eq=False)
class Interrupt:
    """
    A replan request, with everything the planner needs to rebuild exactly the verified path.

    Attributes
    ----------
    stamp : float
        The odometry stamp it was decided on [s] (the planner's path carries it back).
    start : ndarray, shape (3,)
        Detection pose (x, y, course) [m, m, rad].
    curvature : float
        Curvature flown there [1/m] (the planner's G2 gate decides whether to match it).
    via : ndarray, shape (m, 3)
        Via poses, Q among them (``q_index``); m = 0 for a RESUME (straight to the goal).
    kind : Kind
    path : PHPath
        The path the avoider verified (what the planner will publish).
    clearance : float
        Its predicted clearance beyond R_i [m] (lower bound).
    sense : int
        Turn sense (+1 anticlockwise, -1 clockwise, 0 none).
    heading_change : float
        Course change of the chosen heading [rad].
    q_index : int
        Which via pose is the interrupt point Q (Dubins via poses may follow it); -1: the last.
    roughness : float
        0 when the path is flyable as planned: it starts with the curvature flown (G2), or no
        path within kappa_max can (flown beyond it), every join is G2, and (a roll-limited
        vehicle) every segment keeps the curvature-rate bound; else how far it is from that
        (:func:`_roughness`, issue 18).

    """

    stamp: float
    start: np.ndarray
    curvature: float
    via: np.ndarray
    kind: Kind
    path: object
    clearance: float
    sense: int = 0
    heading_change: float = 0.0
    q_index: int = -1
    roughness: float = 0.0

    @property
    def smooth(self):
        """Flyable as planned (``roughness`` 0)."""
        return self.roughness == 0.0

    @property
    def q(self):
        """The interrupt point Q (a via pose), or the start for a RESUME."""
        return (self.via[self.q_index] if len(self.via) else self.start)[:2]

    @property
    def q_heading(self):
        return float((self.via[self.q_index] if len(self.via) else self.start)[2])


@dataclass(frozen=True, eq=False)
class Step:
    """
    Result of one :meth:`Avoider.step`.

    Attributes
    ----------
    status : Status
    interrupt : Interrupt or None
        The replan to publish on this step.
    clearance : float
        Predicted clearance of the flown path beyond R_i over the lookahead [m] (inf when not
        checked).
    in_range : int
        Obstacles considered.
    bands : Bands or None
        The bands of a decision made on this step.
    message : str
        Why, in words.
    paper : vo_avoider.threats.Step or None
        The paper decision's own step (decision 'paper').
    alerts : int
        Conflicting steps among the last N.

    """

    status: Status
    interrupt: object = None
    clearance: float = math.inf
    in_range: int = 0
    bands: object = None
    message: str = ''
    paper: object = None
    alerts: int = 0


class ObstacleFilter:
    """
    Smooth the obstacle feed per id and coast obstacles through dropouts (pure, per step).

    Each id's estimate is predicted at constant velocity to the new stamp and corrected by the
    measurement with the weight a = 1 - exp(-dt / tau) (first-order smoothing of position and
    velocity, time constant ``tau``): white feed noise is averaged over about tau seconds.
    With an exact feed (the simulator without noise) the prediction equals the measurement and
    the estimate is the measurement. An id missing from a message is kept, propagated, for up
    to ``timeout`` seconds (a dropout), then forgotten. ``tau`` = 0 passes the feed through.

    """

    def __init__(self, tau, timeout):
        self.tau, self.timeout = float(tau), float(timeout)
        self._tracks = {}        # id -> [t, x, y, vx, vy, radius]

    def reset(self):
        self._tracks.clear()

    def update(self, t, obstacles):
        """Take the feed at time ``t`` [s]; return the estimated ObstacleSet at ``t``."""
        if self.tau <= 0.0 and self.timeout <= 0.0:
            return obstacles
        tracks = self._tracks
        seen = set()
        for oid, (x, y), (vx, vy), r in zip(obstacles.ids.tolist(),
                                            obstacles.positions.tolist(),
                                            obstacles.velocities.tolist(),
                                            obstacles.radii.tolist(), strict=True):
            seen.add(oid)
            old = tracks.get(oid)
            if old is None or t <= old[0] or self.tau <= 0.0:
                tracks[oid] = [t, x, y, vx, vy, r]
                continue
            dt = t - old[0]
            a = 1.0 - math.exp(-dt / self.tau)
            px, py = old[1] + old[3] * dt, old[2] + old[4] * dt
            tracks[oid] = [t, px + a * (x - px), py + a * (y - py),
                           old[3] + a * (vx - old[3]), old[4] + a * (vy - old[4]), r]
        for oid in [k for k, v in tracks.items() if k not in seen and t - v[0] > self.timeout]:
            del tracks[oid]
        if not tracks:
            return ObstacleSet.empty()
        ids = sorted(tracks)
        rows = np.array([tracks[k] for k in ids], dtype=float)
        dt = (t - rows[:, 0])[:, None]           # coasted ids: propagate to t
        return ObstacleSet.trusted(np.array(ids), rows[:, 1:3] + rows[:, 3:5] * dt,
                                   rows[:, 3:5].copy(), rows[:, 5].copy())


def in_range(position, obstacles, detection_range, cap):
    """
    Return the obstacles within ``detection_range`` [m] of ``position``, nearest first, capped.

    At most ``cap`` are kept (the nearest): bounded work whatever the feed holds.

    """
    if not len(obstacles):
        return obstacles
    p = obstacles.positions
    d2 = (p[:, 0] - position[0]) ** 2 + (p[:, 1] - position[1]) ** 2
    idx = np.flatnonzero(d2 <= detection_range * detection_range)
    if idx.size == len(obstacles) and idx.size <= cap:
        return obstacles
    if idx.size > cap:
        idx = np.sort(idx[np.argsort(d2[idx], kind='stable')[:cap]])
    return obstacles.take(idx)


class Avoider:
    """
    The avoidance decision, one call per odometry sample.

    Parameters
    ----------
    config : AvoiderConfig
    planning : PlanningConfig, optional
        The planner's configuration (default ``config.planning()``): the avoider verifies the
        path the planner will build from its interrupt with exactly this.

    """

    def __init__(self, config, planning=None):
        self.config = config
        self.planning = config.planning() if planning is None else planning
        self.threats = ThreatTracker(config, self.planning)
        self.feed = ObstacleFilter(config.track_tau, config.track_timeout)
        self.reset()

    def reset(self):
        self.threats.reset()
        self.feed.reset()
        self.pending = None            # Interrupt issued, its path not yet received
        self.active = None             # the last Interrupt whose path is flown
        self.path = None               # the path the decision takes as flown
        self.mismatches = 0            # received paths that differ from the verified one
        self._replaced = None          # the path in force when the last interrupt was issued
        self.sense = int(self.config.resume_sense)    # turn sense in force (over a respawn)
        self._alerts = deque(maxlen=self.config.alert_n)
        self._last_resume_try = -math.inf
        self._next_try = -math.inf
        self._s_hint, self._hint_path = 0.0, None
        self._intent_hints = {}        # traffic id -> (its path, arc length, time) last step
        self._intent_cache = {}        # traffic id -> the last paths_clearance and its state
        self.intent_along = 0          # traffic predicted along its path by the last re-check
        self.first_detection = FirstDetection()   # the printed decision, for reports
        self._report_inputs = None     # the last step's, for take_report

    def configure(self, config, planning=None):
        """Apply new parameters (the history is kept)."""
        self.config = config
        self.planning = config.planning() if planning is None else planning
        self.threats.config, self.threats.planning = config, self.planning
        self.feed.tau, self.feed.timeout = config.track_tau, config.track_timeout
        if self._alerts.maxlen != config.alert_n:
            self._alerts = deque(self._alerts, maxlen=config.alert_n)

    # -- the step ---------------------------------------------------------------------------
    def step(self, state, obstacles, path, path_fresh=True, intent=None):
        """
        Decide on one odometry sample.

        Parameters
        ----------
        state : UavState
            The odometry sample (course and ground speed from the twist).
        obstacles : ObstacleSet
            Every obstacle known at ``state.t`` (the range filter is applied here).
        path : PHPath or None
            The latest path the planner published.
        path_fresh : bool
            False between an issued interrupt and the arrival of its answer.
        intent : mapping of int to PHPath, optional
            The published path of cooperative traffic, by obstacle id (``traffic_intent``:
            the re-check predicts that vehicle along it, :meth:`_recheck`).

        Returns
        -------
        Step

        """
        cfg = self.config
        self.intent_along = 0
        speed = state.ground_speed if state.ground_speed >= cfg.min_speed else cfg.cruise_speed
        tracked = self.feed.update(state.t, obstacles)
        near = in_range(state.position, tracked, cfg.detection_range, cfg.max_obstacles)
        path = self._current(state.t, path, path_fresh)
        self._report_inputs = (state, speed, near, path) \
            if cfg.report_printed and len(near) else None
        if cfg.decision == 'paper':
            return self._paper(state, speed, near, path)
        if not len(near):
            self._alerts.clear()
            self.sense = 0
            return Step(Status.IDLE, message='no obstacle in range')
        if path is None:
            return Step(Status.NO_SOLUTION, in_range=len(near), message='no path yet')
        rad = near.radii + cfg.safety_radius
        lookahead = lookahead_for(speed, near.positions - state.position, near.velocities, rad,
                                  cfg.band_lookahead, cfg.band_lookahead_max)
        hint = self._s_hint if self._hint_path is path else None
        s_now = path.project((state.x, state.y), s_hint=hint, window=PROJECT_WINDOW)
        self._s_hint, self._hint_path = s_now, path
        px, py, _, _ = path.evaluate(s_now)
        offset = math.hypot(px - state.x, py - state.y)
        per = self._recheck(state, speed, near, rad, path, s_now, offset, lookahead, intent)
        clearance = float(per.min())
        conflict = clearance < cfg.alert_margin
        self._alerts.append(conflict)
        alerts = int(sum(self._alerts))
        if not conflict:
            resume = self._resume(state, speed, near, rad, path, s_now, lookahead)
            if resume is not None:
                return self._issue(resume, Status.AVOIDING, clearance, len(near), None,
                                   alerts, 'every obstacle recedes: straight back to the goal')
            return Step(Status.CLEAR, clearance=clearance, in_range=len(near), alerts=alerts,
                        message=f'flown path clears by {clearance:.2f} m')
        if alerts < cfg.alert_m:
            return Step(Status.CONFLICT, clearance=clearance, in_range=len(near), alerts=alerts,
                        message=f'flown path clearance {clearance:.2f} m < alert_margin, '
                                f'{alerts} of {cfg.alert_m} steps')
        goal = path.end_pose()
        prefer = self._traffic_sense(near, per)
        return self._decide(state, speed, near, rad, goal, clearance, lookahead, alerts,
                            prefer)

    def take_report(self):
        """
        Take the printed decision of the last step for reports (``report_printed``).

        Kept apart from :meth:`step`, which it never changes: the node publishes the step's
        interrupt first, so that the report's one verification (at the first detection; up
        to 1.9 s among 20 obstacles, bench_vo --capped 200) does not delay it.

        Returns
        -------
        bool
            True when ``first_detection.report`` changed in a way a reader must hear of
            (:meth:`vo_avoider.report.FirstDetection.update`).

        """
        if self._report_inputs is None:
            return False
        state, speed, near, path = self._report_inputs
        self._report_inputs = None
        return self.first_detection.update(
            state.t, state.pose, speed, near.positions, near.velocities,
            near.radii + self.config.safety_radius, self.config,
            goal=path.end_pose() if path is not None else None, kappa_start=state.curvature)

    def _recheck(self, state, speed, near, rad, path, s_now, offset, lookahead, intent):
        """
        Return the flown path's predicted clearance beyond R_i against each obstacle [m].

        Every obstacle at constant velocity (:func:`ph_planner.safety.swept_clearance`, a
        proven lower bound), less the UAV's offset from its path; with ``traffic_intent``, a
        cooperative vehicle whose published path is known (``intent``) and that flies it
        (:func:`intent_of`) is predicted along that path instead
        (:func:`ph_planner.safety.paths_clearance`, less its offset too). A fleet plan keeps
        two such paths apart while their straight-line predictions can cross (two vehicles
        merging onto neighbouring lanes, issue 13): the straight line alerted, both turned and
        then met.
        """
        along = intent_of(near, intent, self.config.min_speed, self._intent_hints, state.t) \
            if intent and self.config.traffic_intent else {}
        self.intent_along = len(along)
        if not along:
            check = swept_clearance(path, speed, state.t, near.positions, near.velocities,
                                    rad, s0=s_now, horizon=lookahead, stride=RECHECK_STRIDE)
            return check.per_obstacle - offset
        per = np.empty(len(near))
        rest = np.ones(len(near), dtype=bool)
        for j, (other, s_other, v_other, off_other) in along.items():
            rest[j] = False
            per[j] = self._intent_clearance(int(near.ids[j]), state.t, path, speed, s_now,
                                            other, v_other, s_other, rad[j],
                                            lookahead) - off_other
        if rest.any():
            per[rest] = swept_clearance(path, speed, state.t, near.positions[rest],
                                        near.velocities[rest], rad[rest], s0=s_now,
                                        horizon=lookahead,
                                        stride=RECHECK_STRIDE).per_obstacle
        return per - offset

    def _intent_clearance(self, oid, t, path, speed, s_now, other, v_other, s_other, radius,
                          lookahead):
        """
        Return a lower bound of the clearance of the flown path against traffic ``oid``'s.

        :func:`ph_planner.safety.paths_clearance` over ``lookahead`` + INTENT_CACHE_S, kept
        for the steps that follow while both paths are the same. Why the kept value less a
        deduction bounds today's from below: at a time tau the prediction made at t_c differs
        from today's by at most, per vehicle, |s - s_c - v_c (t - t_c)| + |v - v_c| lookahead
        of arc length, hence of distance (the drift); the kept minimum is over [t_c, e_c]
        (e_c: the window's end or the first path end, whichever is first), which holds today's
        window up to e_c; a part of today's window beyond e_c (the window moved on, or a path
        end moved later by the drift) is bounded by the distance at e_c less (v + v_other)
        times its length. Deduction above INTENT_DRIFT_MAX, or another path: computed afresh
        (tests/vo_avoider/test_traffic_intent.py checks the bound against fresh calls).
        """
        end_now = t + min(lookahead, (path.length - s_now) / speed,
                          (other.length - s_other) / v_other)
        cache = self._intent_cache.get(oid)
        if cache is not None:
            own, theirs, t_c, e_c, s_c, v_c, so_c, vo_c, clearance = cache
            if own is path and theirs is other and t_c <= t:
                deduction = (abs(s_now - s_c - v_c * (t - t_c)) + abs(speed - v_c) * lookahead
                             + abs(s_other - so_c - vo_c * (t - t_c))
                             + abs(v_other - vo_c) * lookahead
                             + (speed + v_other) * max(0.0, end_now - e_c))
                if deduction <= INTENT_DRIFT_MAX:
                    return clearance - deduction
        window = lookahead + INTENT_CACHE_S
        result = paths_clearance(path, speed, s_now, other, v_other, s_other, radius,
                                 horizon=window)
        e_c = t + min(window, (path.length - s_now) / speed, (other.length - s_other) / v_other)
        self._intent_cache[oid] = (path, other, t, e_c, s_now, speed, s_other, v_other,
                                   result.clearance)
        return result.clearance

    def _traffic_sense(self, near, per):
        """
        Return the turn sense the traffic rule asks for, or 0 (none).

        ``traffic_rule: right``: when cooperative traffic (ids >= TRAFFIC_ID_BASE) is itself in
        conflict with the flown path (its predicted clearance ``per`` below alert_margin),
        right (clockwise) turns are tried first. Two vehicles of a fleet run the same rule, so
        in a head-on both turn right and pass left side to left side, and in a converging pair
        both circle the conflict point the same way, like a roundabout: the mirror-symmetric
        choice of a rule without a convention (each turning towards the other's tail) is what
        it prevents (tests/vo_avoider/test_traffic_rule.py, and the crossing pair over DDS).
        """
        if self.config.traffic_rule != 'right':
            return 0
        mine = np.asarray(near.ids) >= TRAFFIC_ID_BASE
        if not mine.any():
            return 0
        return -1 if float(per[mine].min()) < self.config.alert_margin else 0

    def _current(self, t, path, path_fresh):
        """
        Return the path the decision takes as flown, and confirm an issued interrupt's one.

        From the step after an interrupt the UAV flies the path that interrupt asks for (the
        tracker takes it after the command of the issuing step, and the planner builds it with
        the same replan function and configuration), so the decision uses the verified path
        from then on, whenever the planner's message arrives: the decision does not depend
        on delivery order, which keeps lockstep runs deterministic. The planner's path, when it
        comes, confirms it; one that differs is taken instead and counted (``mismatches``).
        No answer within ``pending_timeout``: the planner refused it, back to its last path.

        """
        pending = self.pending
        if pending is None:
            self.path = path
            return path
        expected = pending.path
        if path is not None and path_fresh and path is not self._replaced:
            if expected is not None and not _same_path(expected, path):
                self.mismatches += 1
                self.path = path
            else:
                self.path = expected if expected is not None else path
            self.active, self.pending = pending, None
        elif expected is None or t - pending.stamp >= self.config.pending_timeout:
            self.pending = None        # refused, or the planner did not answer
            self.path = path
        else:
            self.path = expected
        return self.path

    # -- bands decision ---------------------------------------------------------------------
    def _decide(self, state, speed, near, rad, goal, clearance, lookahead, alerts, prefer=0):
        cfg = self.config
        if state.t < self._next_try:
            return Step(Status.NO_SOLUTION, clearance=clearance, in_range=len(near),
                        alerts=alerts, message='no solution at the last decision; retrying '
                                               f'at {self._next_try:.2f} s')
        rel = near.positions - state.position
        bands = heading_bands((0.0, 0.0), state.course, speed, rel, near.velocities, rad,
                              self._turn_rate(speed), cfg.clearance_margin, lookahead,
                              cfg.band_step, accel=self._entry_accel(speed),
                              rate0=state.curvature * speed)
        free_any = bands.any_free
        r_turn = speed / bands.rate
        cands = screen(bands, speed, rel, near.velocities, rad, goal[:2] - state.position,
                       self._pairs(bands, free_any), min_leg=0.5 * r_turn)
        tried, rough = [], None
        for j in self._order(cands, free_any, bands, speed, near, rad, goal, state.position,
                             prefer or self.sense):
            i, k = int(cands.sense_index[j]), int(cands.k[j])
            q = state.position + cands.q[j]
            found = self._realize(state, speed, near, rad, goal, bands, i, k, q)
            tried.append(found)
            verified = found is not None and found.clearance >= cfg.clearance_margin
            if verified and not found.smooth and self.planning.bound_segment_rates:
                # the same manoeuvre with gentler Dubins turns: room for the curvature ramps
                # of a roll-limited vehicle
                wide = self._realize(state, speed, near, rad, goal, bands, i, k, q,
                                     inflation=WIDE_DUBINS_INFLATION)
                tried.append(wide)
                if wide is not None and wide.clearance >= cfg.clearance_margin and \
                        wide.roughness < found.roughness:
                    found = wide
            if verified and found.smooth:
                return self._issue_verified(found, free_any, clearance, near, bands, alerts)
            if verified and (rough is None or found.roughness < rough.roughness):
                rough = found     # a flyable path is worth a few more candidates first
            if len(tried) >= (MAX_REALIZATIONS if rough is None else
                              MAX_REALIZATIONS + G2_REALIZATIONS):
                break
        if rough is not None:
            return self._issue_verified(rough, free_any, clearance, near, bands, alerts)
        kind = Kind.BEST_EFFORT if free_any else Kind.RECOVERY
        status = Status.AVOIDING if free_any else Status.RECOVERY
        why = 'no realization verified' if free_any else 'no conflict-free heading'
        flyable = [c for c in tried if c is not None]
        if flyable:
            best = max(flyable, key=lambda c: c.clearance)
            if best.clearance > clearance + RECOVERY_GAIN:
                self.sense = best.sense
                return self._issue(replace(best, kind=kind), status, clearance, len(near),
                                   bands, alerts, f'{why}: best predicted clearance '
                                   f'{best.clearance:.2f} m (flown path {clearance:.2f} m)')
        self._next_try = state.t + RETRY_PERIOD_S
        return Step(Status.NO_SOLUTION, clearance=clearance, in_range=len(near), bands=bands,
                    alerts=alerts, message=f'{why}, and no flyable path improves the flown '
                                           f'one ({clearance:.2f} m) by {RECOVERY_GAIN} m')

    def _turn_rate(self, speed):
        """
        Turn rate of the bands' manoeuvres [rad/s]: the flyable rate min(omega_max, kappa_max v).

        A roll-limited vehicle turns at ROLL_TURN_FRACTION of it (and ramps in at that fraction
        of its yaw acceleration, :meth:`_entry_accel`): a PH leg cannot follow a ramp then an
        arc that sit exactly on both of its bounds (kappa_max and the curvature rate), so a
        manoeuvre planned on the bounds came back from the planner breaking the rate bound by
        up to 30x, which that vehicle cannot fly (issue 18). The ideal vehicle's bands keep the
        flyable rate: its tracker has the authority to fly a few per cent beyond a leg's shape.
        """
        rate = self.config.flyable_rate(speed)
        return ROLL_TURN_FRACTION * rate if self.config.yaw_accel_limit > 0.0 else rate

    def _entry_accel(self, speed):
        """
        Yaw acceleration of the bands' turn entry [rad/s^2]: the model of the paths flown.

        A roll-limited vehicle: ROLL_TURN_FRACTION x its limit (``yaw_accel_limit``). The
        ideal vehicle (limit 0) with G2 replans: the planner's curvature transition, a ramp at
        TRANSITION_RATE_FRACTION x kappa_rate_max per metre, i.e. that x v^2 in yaw
        acceleration (issue 18: the bands then model the turn the replanned path makes, and a
        heading they call free has a G2 path that reaches it). Else 0: instant entry.
        """
        if self.config.yaw_accel_limit > 0.0:
            return ROLL_TURN_FRACTION * self.config.yaw_accel_limit
        planning = self.planning
        if planning.g2_replan and planning.kappa_rate_max > 0.0:
            return TRANSITION_RATE_FRACTION * planning.kappa_rate_max * speed * speed
        return 0.0

    def _issue_verified(self, found, free_any, clearance, near, bands, alerts):
        self.sense = found.sense
        status = Status.AVOIDING if free_any else Status.RECOVERY
        why = '' if free_any else 'no conflict-free heading (recovery); '
        g1 = '' if found.smooth else (' (not flyable as planned, roughness '
                                      f'{found.roughness:.3g}: no verified candidate is)')
        return self._issue(found, status, clearance, len(near), bands, alerts,
                           f'{why}turn {math.degrees(found.heading_change):+.0f} deg, '
                           f'verified clearance {found.clearance:.2f} m{g1}')

    def _pairs(self, bands, free_any):
        """(sense index, turn index) pairs to screen: the first free run of each sense."""
        cfg = self.config
        n = bands.amounts.size
        stride = max(1, int(round(SCREEN_STRIDE / bands.step)))
        buffer = int(round(cfg.band_buffer / bands.step))
        pairs = []
        for i in range(len(SENSES)):
            if not free_any:
                ks = list(range(0, n, stride))
            else:
                run = bands.first_free_interval(i)
                if run is None:
                    continue
                lo, hi = run
                start = lo + buffer if 0 < lo and lo + buffer <= hi else lo
                ks = list(range(start, hi + 1, stride))
            pairs += [(i, k) for k in ks]
        return pairs

    def _order(self, cands, free_any, bands, speed, near, rad, goal, origin, sense):
        """
        Candidate rows in order of preference.

        Candidates whose straight-return proxy clears get their Dubins return measured
        (:func:`vo_avoider.screening.refine`, the shortest REFINE of them); those that still
        clear come first, ``sense`` (the kept turn sense, or the traffic rule's) before the
        other, then the shortest; then every other candidate by decreasing proxy clearance.

        """
        target = self.config.clearance_margin + SCREEN_BUFFER
        keep = np.array([SENSES[i] for i in cands.sense_index]) == sense
        clearance, length = cands.clearance.copy(), cands.length.copy()
        ok = clearance >= target if free_any else np.zeros(len(cands), dtype=bool)
        rows = np.flatnonzero(ok)
        rows = rows[np.argsort(length[rows], kind='stable')][:REFINE]
        if rows.size:
            radius = self._dubins_radius(speed)
            c, ln = refine(cands, rows, bands, speed, near.positions - origin,
                           near.velocities, rad, np.append(goal[:2] - origin, goal[2]), radius)
            clearance[rows], length[rows] = c, ln
        good = rows[clearance[rows] >= target]
        first = good[np.lexsort((length[good], ~keep[good]))]
        rest = np.setdiff1d(np.arange(len(cands)), first)
        rest = rest[np.argsort(-clearance[rest], kind='stable')]
        seen = set()
        for j in np.concatenate([first, rest]).astype(int):
            key = (int(cands.sense_index[j]), int(cands.k[j]) // 3, round(float(cands.t_q[j])))
            if key in seen:
                continue
            seen.add(key)
            yield int(j)

    def _dubins_radius(self, speed, inflation=None):
        """Radius [m] of Dubins turns: ``inflation`` (DUBINS_INFLATION) x the tightest turn."""
        inflation = DUBINS_INFLATION if inflation is None else inflation
        return inflation * max(1.0 / self.config.kappa_max, speed / self.config.yaw_rate_limit)

    def _realize(self, state, speed, near, rad, goal, bands, i, k, q,
                 inflation=None):
        """
        Plan detection pose -> Q (heading of manoeuvre (i, k)) -> goal and verify it.

        Where a leg needs more than a quarter turn in total, Dubins via poses at
        ``inflation`` (default DUBINS_INFLATION) x the turn radius are inserted
        (:func:`ph_planner.dubins.route_poses`) so that every PH segment can meet kappa_max.

        """
        heading = float(bands.headings[i, k])
        radius = self._dubins_radius(speed, inflation)
        poses, where = route_poses([state.pose, (q[0], q[1], heading), goal], radius,
                                   return_index=True)
        via = poses[1:-1]
        result = replan(state.pose, state.curvature, via, goal, self.planning)
        if not result.ok:
            return None
        c = swept_clearance(result.path, speed, state.t, near.positions, near.velocities, rad)
        return Interrupt(state.t, state.pose, state.curvature, via, Kind.AVOID, result.path,
                         c.clearance, SENSES[i], bands.heading_change(i, k), int(where[1]) - 1,
                         roughness=_roughness(result, self.planning))

    def _resume(self, state, speed, near, rad, path, s_now, lookahead):
        """Back to the route: a direct, verified path to the goal once every obstacle recedes."""
        cfg = self.config
        act = self.active
        if not cfg.resume or act is None or act.kind is Kind.RESUME or not len(act.via):
            return None
        if state.t - self._last_resume_try < RESUME_PERIOD_S:
            return None
        rel = near.positions - state.position
        g = state.ground_speed * np.array([math.cos(state.course), math.sin(state.course)])
        closing = np.einsum('ij,ij->i', rel, g[None, :] - near.velocities)
        if np.any(closing > 0.0):
            return None
        self._last_resume_try = state.t
        goal = path.end_pose()
        radius = self._dubins_radius(speed)
        _, pieces = dubins_shortest(state.pose, goal, radius)
        if path.length - s_now <= RESUME_GAIN * sum(pieces):
            return None          # the path flown is already about as short as it gets
        result = replan(state.pose, state.curvature, np.zeros((0, 3)), goal, self.planning)
        if not result.ok or result.path.length >= path.length - s_now or \
                _roughness(result, self.planning) > 0.0:
            return None         # (going back is optional: never at the price of a G1 join)
        c = swept_clearance(result.path, speed, state.t, near.positions, near.velocities, rad)
        if c.clearance < cfg.clearance_margin:
            return None
        return Interrupt(state.t, state.pose, state.curvature, np.zeros((0, 3)), Kind.RESUME,
                         result.path, c.clearance)

    def _issue(self, interrupt, status, clearance, n, bands, alerts, message):
        self.pending = interrupt
        self._replaced = self.path
        self._alerts.clear()
        self._next_try = -math.inf
        return Step(status, interrupt, clearance, n, bands, message, alerts=alerts)

    # -- paper decision ---------------------------------------------------------------------
    def _paper(self, state, speed, near, path):
        cfg = self.config
        rad = near.radii + cfg.safety_radius
        # the threat tracker tests the path flown for a new collision only once it is the
        # answer to its own avoidance (not the path that avoidance replaced)
        fresh = path is not None and self.threats.active is not None and \
            path is not self._replaced
        path_s = path.project((state.x, state.y)) if fresh else 0.0
        step = self.threats.step(state.t, state.pose, speed, near.ids, near.positions,
                                 near.velocities, rad,
                                 goal=path.end_pose() if path is not None else None,
                                 kappa_start=state.curvature, path=path, path_fresh=fresh,
                                 path_s=path_s)
        interrupt = None
        if step.issued is not None:
            a = step.issued
            via = np.array([[a.q[0], a.q[1], a.q_heading]])
            expected = a.path
            if expected is None and path is not None:     # not verified: what the planner builds
                result = replan(state.pose, state.curvature, via, path.end_pose(),
                                self.planning)
                expected = result.path if result.ok else None
            interrupt = Interrupt(state.t, state.pose, state.curvature, via, Kind.PAPER,
                                  expected, a.clearance, a.side)
            self.pending, self._replaced = interrupt, path
        return Step(Status.PAPER, interrupt, in_range=len(near), paper=step,
                    message=step.reason.value)


def _roughness(result, planning):
    """
    How far a planned replan is from flyable as planned: 0 when it is (issue 18).

    Flyable as planned: G2 at its start (a start flown beyond kappa_max cannot be, and does
    not count) and at every join; with ``g2_replan`` off neither is asked for, and with
    ``kappa_rate_max`` 0 the joins are G1 by design: those do not count. With
    ``planning.bound_segment_rates``
    (a roll-limited vehicle) every segment within max |d kappa / ds| <= kappa_rate_max
    (RATE_TOL relative). A curvature jump counts 1 + its size [1/m], a rate excess its
    relative size (max rate / bound - 1): a jump ranks worse than an excess up to 100 %, and
    better than a segment twice as quick as the vehicle can follow, which it would fly no
    better.
    """
    kf = result.kappa_flown
    jumps = np.abs(result.plan.curvature_jumps)
    joins = planning.g2_replan and planning.kappa_rate_max > 0.0 and not result.plan.g2_joins
    start = planning.g2_replan and not result.g2 and kf is not None and \
        abs(kf) <= planning.kappa_max
    jump = max(float(jumps.max(initial=0.0)) if joins else 0.0,
               abs(result.flown_curvature_jump or 0.0) if start else 0.0)
    if jump > 0.0:
        return 1.0 + jump
    if not planning.bound_segment_rates:
        return 0.0
    excess = result.plan.max_curvature_rate / planning.kappa_rate_max - 1.0
    return excess if excess > RATE_TOL else 0.0


#: Relative slack of the curvature-rate check of :func:`_roughness` (the design's own check
#: samples 1025 points of each segment).
RATE_TOL = 1e-3


def intent_of(near, intent, min_speed, hints=None, t=0.0):
    """
    Return the cooperative vehicles of ``near`` predicted along their published path.

    ``intent`` maps obstacle ids to PH paths. A vehicle is taken as flying its path when it
    moves faster than ``min_speed``, lies within INTENT_OFFSET_MAX of the path and its course
    is within INTENT_COURSE_MAX of the path's tangent there; otherwise (it is leaving the path,
    or its answer to a replan has not come) the straight line stays. Returns {index in near:
    (path, its arc length, its speed, its offset from the path [m])}. ``hints`` (a dict kept
    by the caller, updated here) holds each id's path, arc length and time ``t`` [s] of the
    previous call, so the projection starts where the vehicle should be now.
    """
    out = {}
    hints = {} if hints is None else hints
    for j, oid in enumerate(near.ids.tolist()):
        other = intent.get(oid)
        if other is None:
            continue
        vx, vy = near.velocities[j]
        speed = math.hypot(vx, vy)
        if speed < max(min_speed, 1e-6):
            continue
        px, py = near.positions[j]
        last = hints.get(oid)
        if last is not None and last[0] is other:
            # Newton from where it was, moved on by what it flew since (same answer, 1e-9 m)
            s = other.project((px, py), s_hint=last[1], window=PROJECT_WINDOW,
                              start=last[1] + speed * (t - last[2]))
        else:
            s = other.project((px, py))
        hints[oid] = (other, s, t)
        x, y, heading, _ = other.evaluate(s)
        off = math.hypot(x - px, y - py)
        if off <= INTENT_OFFSET_MAX and \
                abs(wrap_angle(math.atan2(vy, vx) - heading)) \
                <= INTENT_COURSE_MAX:
            out[j] = (other, s, speed, off)
    return out


def _same_path(a, b, tol=1e-6):
    """Return whether two PH paths have the same control points (to ``tol`` metres)."""
    if a is b:
        return True
    pa, pb = a.control_points, b.control_points
    return pa.shape == pb.shape and float(np.max(np.abs(pa - pb))) <= tol


#: [m] cooperative traffic farther than this from its published path is predicted in a
#: straight line (:func:`intent_of`): ten times the tracking error's RMS.
INTENT_OFFSET_MAX = 5.0
#: [rad] ... or whose course differs from the path's tangent by more than this.
INTENT_COURSE_MAX = math.radians(15.0)
#: [s] the pair clearance along the intent is computed this much beyond the lookahead and
#: kept for the steps that follow (:meth:`Avoider._intent_clearance`): one computation per
#: second and traffic vehicle instead of one per step.
INTENT_CACHE_S = 1.0
#: [m] ... while the two vehicles drift from the cached prediction by at most this much in
#: all (arc length, and speed change times the lookahead), subtracted from the kept value.
INTENT_DRIFT_MAX = 0.5
#: [m] half width of the local projection around the previous step's arc length.
PROJECT_WINDOW = 20.0
#: The per-step re-check uses every 3rd of the verification's samples (6 m apart: proven error
#: (6 m)^2 kappa_max / 8 = 4.5 cm at kappa_max 0.01 1/m; the verification's is 5 mm).
RECHECK_STRIDE = 3
#: Dubins via poses are placed on turns this much wider than the vehicle's tightest one.
DUBINS_INFLATION = 1.2
#: A roll-limited vehicle's bands turn at this fraction of its flyable rate and ramp in at
#: this fraction of its yaw-acceleration limit (:meth:`Avoider._turn_rate`).
ROLL_TURN_FRACTION = 0.9
#: ... and this much wider for a second realization of a verified manoeuvre that is not
#: flyable as planned by a roll-limited vehicle (``bound_segment_rates``, issue 18): its
#: curvature ramps (36 m from 0 to kappa_max at 0.616 rad/s^2 and 47 m/s) do not fit between
#: via poses of the tightest turns.
WIDE_DUBINS_INFLATION = 2.0
#: [s] between two attempts to go back to the route.
RESUME_PERIOD_S = 1.0
#: Going back to the route is tried only when the path left is longer than this times the
#: shortest (Dubins) path to the goal.
RESUME_GAIN = 1.05
#: [m] an unverified (recovery or best-effort) path replaces the flown one only when its
#: predicted clearance is better by this much: no churn of paths a few cm apart, each of which
#: the tracker would have to converge to again.
RECOVERY_GAIN = 2.0
#: [s] after a decision that found nothing before the next one (bounded work per step).
RETRY_PERIOD_S = 0.1
#: PH paths planned and verified per decision, at most.
MAX_REALIZATIONS = 4
#: ... and this many more when one was verified but is not flyable as planned (issue 18): the
#: first of them that is both is flown, else the least rough verified one.
G2_REALIZATIONS = 4
#: [rad] heading stride of the screened candidates.
SCREEN_STRIDE = math.radians(3.0)
#: [m] proxy clearance beyond clearance_margin that ranks a candidate as likely to verify.
SCREEN_BUFFER = 5.0
#: Candidates whose Dubins return is measured per decision (the shortest by the proxy).
REFINE = 24
