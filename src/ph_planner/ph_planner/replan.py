"""
The planner's one planning rule: poses in, a curvature-bounded PH path (or a named refusal) out.

Every caller that needs "the path the planner would publish" calls :func:`plan_route` or
:func:`replan` with the same :class:`PlanningConfig`: the planner node (first plan, new goal,
interrupt), the avoider's verification of a candidate interrupt, and the batch evaluation.
So the path the avoider verifies is, control point for control point, the path that is flown.

The rules that live here and nowhere else:

- the tangent-length search (objective, search box relative to each chord);
- the **G2 gate** of a replan: the first segment matches the curvature the UAV flies at the
  detection point when ``g2_replan`` is on and that curvature is finite and strictly inside the
  bound (|kappa| < kappa_max); otherwise the join is G1 and the jump is reported;
- constraint (3) of section 2.1: a path that passes a known static obstacle closer than
  R_obstacle + R_s gets via poses around it (:func:`_around_obstacles`), and is refused only
  when no detour is flyable within kappa_max.
"""

import dataclasses
from dataclasses import dataclass, field
import enum
import functools
import math

import numpy as np

from ph_planner.design import OBJECTIVES, InfeasibleCurvatureError, start_curvature
from ph_planner.path import G2_TOL, plan_path
from ph_planner.safety import min_distance_to_circle


class Refusal(enum.Enum):
    """Why a request was not planned (``NONE`` when it was)."""

    NONE = 'none'
    NOT_FINITE = 'not_finite'
    DEGENERATE = 'degenerate'
    INFEASIBLE_CURVATURE = 'infeasible_curvature'
    KNOWN_OBSTACLE = 'known_obstacle'
    TOO_FAR = 'too_far'


#: [m] longest route (sum of the straight distances between its poses) planned at all: a
#: bound on the work one request can cause (a goal or interrupt point 1000 km away would take
#: seconds and hundreds of MB), far above any mission of a fixed-wing UAV of this class.
MAX_ROUTE_LENGTH_M = 200_000.0


@dataclass(frozen=True)
class PlanningConfig:
    """
    What shapes a planned path (SI units); one object shared by planner, avoider and evaluation.

    Attributes
    ----------
    kappa_max : float
        Curvature bound [1/m], in [1e-5, 10].
    objective : str
        What the tangent-length search minimizes: 'length' or 'bending_energy'.
    eps_min_ratio, eps_max_ratio : float
        Tangent-length search box as multiples of each chord [-], 0 < min < max.
    g2_replan : bool
        Replans match the flown curvature at their start (when |kappa| <= kappa_max).
    kappa_rate_max : float
        Curvature-rate bound of the curvature-transition segments of a G2 replan [1/m^2]
        (issue 18): with it a replan is G2 at its start and at every join
        (:func:`ph_planner.path.plan_path`). 0: only the first segment is tried G2, with no
        transition (the behaviour before). Default 1e-3: kappa from 0 to 0.01 in 10 m, a
        yaw acceleration of kappa_rate v^2 = 2.5 rad/s^2 at 50 m/s.
    bound_segment_rates : bool
        Every segment of a path, not only the transitions, keeps max |d kappa / ds| <=
        ``kappa_rate_max`` where the design finds one (a roll-limited vehicle, issue 18:
        kappa_rate_max = its yaw acceleration / v^2); ``plan.max_curvature_rate`` tells.
        Default False (the ideal vehicle: only the transitions are bounded).
    g2_join_cost : float
        A join of a replan after its first leg (at Q) is made G2 only when that lengthens the
        leg by at most this fraction [-]; else it stays G1, reported. Default 1e9: always.
        A G2 leg next to the free design (:func:`ph_planner.path._near_free_leg`) costs
        0.03 % of its leg at the median and 0.7 % at most (288 legs of the evaluation); with
        every join G2 the evaluation's path overhead is that of G1 joins (issue 18).
    safety_radius : float
        R_s [m], >= 0.
    obstacles : tuple of (x, y, radius)
        Known static obstacles [m] (constraint 3).

    """

    kappa_max: float = 0.01
    objective: str = 'length'
    eps_min_ratio: float = 0.1
    eps_max_ratio: float = 3.0
    g2_replan: bool = True
    kappa_rate_max: float = 1e-3
    g2_join_cost: float = 1e9
    bound_segment_rates: bool = False
    safety_radius: float = 5.0
    obstacles: tuple = field(default=())

    def __post_init__(self):
        for name, lo, hi in (('kappa_max', 1e-5, 10.0), ('eps_min_ratio', 0.01, 10.0),
                             ('eps_max_ratio', 0.02, 50.0), ('safety_radius', 0.0, 1e4),
                             ('kappa_rate_max', 0.0, 10.0), ('g2_join_cost', 0.0, 1e9)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or \
                    not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f'{name}={v!r} must be a number in [{lo}, {hi}]')
        if self.objective not in OBJECTIVES:
            raise ValueError(f'objective={self.objective!r} is not one of {OBJECTIVES}')
        if self.eps_min_ratio >= self.eps_max_ratio:
            raise ValueError(f'eps_min_ratio={self.eps_min_ratio} must be < eps_max_ratio='
                             f'{self.eps_max_ratio}')
        for flag in ('g2_replan', 'bound_segment_rates'):
            if not isinstance(getattr(self, flag), bool):
                raise ValueError(f'{flag}={getattr(self, flag)!r} must be true or false')
        obstacles = tuple(tuple(float(v) for v in o) for o in self.obstacles)
        for o in obstacles:
            if len(o) != 3 or not all(math.isfinite(v) for v in o) or o[2] < 0:
                raise ValueError(f'obstacles entry {o} must be (x, y, radius >= 0) [m]')
        object.__setattr__(self, 'obstacles', obstacles)

    @property
    def eps_ratio(self):
        return (self.eps_min_ratio, self.eps_max_ratio)

    def start_curvature(self, kappa_flown):
        """
        Return the curvature a replan's first segment must start with, or None (G1 start).

        The G2 gate: ``g2_replan`` on and ``kappa_flown`` finite. Within the bound the path
        starts with it (G2). Beyond it (wind and gusts make the ground track curve more than
        the air path; a path within kappa_max cannot start G2 then) the path starts with the
        nearest curvature within the bound, +-kappa_max: the jump left is the excess only,
        and it is reported (the result is not ``g2``).

        """
        if not self.g2_replan or kappa_flown is None:
            return None
        k = float(kappa_flown)
        if not math.isfinite(k):
            return None
        return max(-self.kappa_max, min(self.kappa_max, k))


@dataclass(frozen=True, eq=False)
class PlanResult:
    """
    A planned path, or why there is none.

    Attributes
    ----------
    poses : ndarray, shape (n + 1, 3)
        The poses asked for (x, y, heading) [m, m, rad].
    plan : PathPlan or None
        The design report (``plan.path`` the path) when planned.
    refusal : Refusal
        ``Refusal.NONE`` when planned.
    message : str
        Human-readable reason of a refusal ('' when planned).
    kappa_start : float or None
        Start curvature the first segment was asked to match (after the G2 gate).
    best_curvature : float
        For INFEASIBLE_CURVATURE: the smallest max|kappa| the search reached [1/m] (else 0).

    """

    poses: np.ndarray
    plan: object
    refusal: Refusal
    message: str = ''
    kappa_start: float | None = None
    best_curvature: float = 0.0
    kappa_flown: float | None = None

    @property
    def ok(self):
        return self.refusal is Refusal.NONE

    @property
    def g2(self):
        """True when the path starts with the flown curvature (G2 join with the flight)."""
        return self.ok and self.kappa_start is not None and self.plan.g2_start and \
            self.kappa_flown is not None and abs(self.kappa_start - self.kappa_flown) <= G2_TOL

    @property
    def flown_curvature_jump(self):
        """
        kappa(0) of the path minus the flown curvature [1/m] (None: none flown, or refused).

        Unlike ``plan.start_curvature_jump`` (against the gated request) this is what the UAV
        meets: it is also reported when the G2 gate closed (|kappa flown| >= kappa_max) or the
        G2 design found no tangent lengths within the bound and the start fell back to G1.
        """
        if not self.ok or self.kappa_flown is None:
            return None
        return start_curvature(self.plan.path.segments[0]) - self.kappa_flown

    @property
    def path(self):
        return None if self.plan is None else self.plan.path


#: Plans remembered by :func:`plan_route` (a pure function of its arguments, memoized like
#: ``functools.lru_cache``). The avoider verifies a request and the planner then builds it: in
#: one process (the batch evaluation) the second call returns the first's result; in two
#: processes (the nodes) each computes it.
CACHE_SIZE = 64


def plan_route(poses, config, kappa_start=None, g2_joins=False):
    """
    Plan a curvature-bounded PH path through ``poses`` and check the known obstacles.

    Parameters
    ----------
    poses : array_like, shape (n + 1, 3)
        (x [m], y [m], heading [rad]) of the start, the via poses and the goal.
    config : PlanningConfig
        Curvature bound, objective, search box, R_s and the known obstacles.
    kappa_start : float, optional
        Curvature the first segment must start with [1/m] (already gated).
    g2_joins : bool
        G2 joins with transitions (``config.kappa_rate_max`` > 0) also without a start
        curvature (a replan; :func:`ph_planner.path.plan_path`).

    Returns
    -------
    PlanResult
        Never raises for a request that is merely unplannable: the refusal is a value.

    """
    poses = np.array(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3 or poses.shape[0] < 2:
        raise ValueError(f'poses must have shape (n + 1, 3) with n >= 1, got {poses.shape}')
    return _plan_cached(poses.tobytes(), poses.shape[0], config,
                        None if kappa_start is None else float(kappa_start), bool(g2_joins))


def clear_plan_cache():
    """Forget the memoized plans (benchmarks that must time every plan afresh)."""
    _plan_cached.cache_clear()


@functools.lru_cache(maxsize=CACHE_SIZE)
def _plan_cached(data, n, config, kappa_start, g2_joins=False):
    poses = np.frombuffer(data, dtype=float).reshape(n, 3)     # read-only: results are shared
    if not np.all(np.isfinite(poses)):
        return PlanResult(poses, None, Refusal.NOT_FINITE,
                          f'poses {poses.round(3).tolist()} are not finite', kappa_start)
    route = float(np.sum(np.hypot(*np.diff(poses[:, :2], axis=0).T)))
    if route > MAX_ROUTE_LENGTH_M:
        return PlanResult(poses, None, Refusal.TOO_FAR,
                          f'the route through {poses[:, :2].round(1).tolist()} is {route:.0f} m '
                          f'in straight lines, more than the {MAX_ROUTE_LENGTH_M:.0f} m planned '
                          'at most', kappa_start)
    result = _design(poses, config, kappa_start, g2_joins)
    if not result.ok or not config.obstacles:
        return result
    return _around_obstacles(poses, config, kappa_start, result, g2_joins)


def _design(poses, config, kappa_start, g2_joins=False):
    """Design the tangent lengths through ``poses`` (no obstacle check)."""
    try:
        plan = plan_path(poses, config.kappa_max, objective=config.objective,
                         kappa_start=kappa_start, eps_ratio=config.eps_ratio,
                         kappa_rate_max=config.kappa_rate_max, g2_joins=g2_joins,
                         g2_join_cost=config.g2_join_cost,
                         bound_segment_rates=config.bound_segment_rates)
    except InfeasibleCurvatureError as err:
        return PlanResult(poses, None, Refusal.INFEASIBLE_CURVATURE, str(err), kappa_start,
                          err.best_curvature)
    except ValueError as err:          # coincident poses and other degenerate geometry
        return PlanResult(poses, None, Refusal.DEGENERATE, str(err), kappa_start)
    return PlanResult(poses, plan, Refusal.NONE, '', kappa_start)


def _worst_obstacle(path, config):
    """Return the Clearance of the known obstacle the path passes closest to (by margin)."""
    return min((min_distance_to_circle(path, (x, y), r, config.safety_radius)
                for x, y, r in config.obstacles), key=lambda c: c.margin)


#: Detours around a known obstacle: the via pose's distance from its centre as multiples of
#: R_obstacle + R_s (plus :data:`DETOUR_EXTRA` metres), tried nearest first.
DETOUR_SCALES = (1.0, 1.25, 1.6, 2.2, 3.0)
DETOUR_EXTRA = 2.0
#: Known obstacles a route may detour around (one via pose each).
MAX_DETOURS = 4


def _around_obstacles(poses, config, kappa_start, result, g2_joins=False):
    """
    Constraint 3 of section 2.1, planned around instead of refused (ours; the paper states it).

    While the path passes a known obstacle closer than R_obstacle + R_s, a via pose is added
    in the segment that passes it: beside the obstacle at a distance from its centre of
    ``scale (R_obstacle + R_s) + DETOUR_EXTRA`` on the side the path already passes (then the
    other), heading along the path there. The shortest route that clears every known obstacle
    by the exact distance (:func:`ph_planner.safety.min_distance_to_circle`) is kept; none
    within ``MAX_DETOURS`` via poses and kappa_max: a KNOWN_OBSTACLE refusal that says so.
    """
    first = _worst_obstacle(result.path, config)
    if not first.violated:
        return result
    routes = [(poses, result, first)]       # (poses, PlanResult, its closest obstacle)
    for depth in range(MAX_DETOURS + 1):
        clear = [r for r in routes if not r[2].violated]
        if clear:
            route, res, _ = min(clear, key=lambda r: r[1].path.length)
            return PlanResult(route.copy(), res.plan, Refusal.NONE, '', kappa_start)
        if depth == MAX_DETOURS:
            break
        grown = []
        for route, res, c in routes:
            path = res.path
            seg = int(np.clip(np.searchsorted(path.breaks, c.s, side='right') - 1, 0,
                              len(path.segments) - 1))
            k = int(np.clip(res.plan.legs[seg], 0, len(route) - 2))    # the leg it is in
            _, _, heading, _ = path.evaluate(np.array([c.s]))
            h = float(heading[0])
            ox, oy = c.other
            away = np.array([c.point[0] - ox, c.point[1] - oy])
            norm = float(np.hypot(*away))
            # the path crosses the centre: go to its left
            away = away / norm if norm >= 1e-9 else np.array([-math.sin(h), math.cos(h)])
            for side in (1.0, -1.0):
                for scale in DETOUR_SCALES:
                    d = scale * c.required + DETOUR_EXTRA
                    via = (ox + side * d * away[0], oy + side * d * away[1], h)
                    cand = np.vstack([route[:k + 1], via, route[k + 1:]])
                    r = _design(cand, config, kappa_start, g2_joins)
                    if r.ok:
                        grown.append((cand, r, _worst_obstacle(r.path, config)))
                        break            # the nearest flyable detour on this side
        if not grown:
            break
        grown.sort(key=lambda r: (r[2].violated, r[1].path.length))
        routes = grown[:4]
    return PlanResult(
        poses, None, Refusal.KNOWN_OBSTACLE,
        f'the path passes {first.distance:.2f} m from the obstacle at {first.other}, inside '
        f'R_obstacle + R_s = {first.required:.2f} m (at s = {first.s:.1f} m), and no detour '
        f'of up to {MAX_DETOURS} via poses around the known obstacles is flyable within '
        f'kappa_max = {config.kappa_max:g} 1/m', kappa_start)


def plan_fixed(start, goal, eps, config):
    """
    One PH quintic start -> goal with the given tangent lengths (eps_s, eps_g) [m], checked.

    The Hermite interpolant of section 2.2 (``quintic.ph_hermite``) with no search; refused as
    INFEASIBLE_CURVATURE when its exact max|kappa| exceeds kappa_max, as KNOWN_OBSTACLE when it
    passes a known obstacle (no detour: the tangent lengths were asked for).
    """
    from ph_planner.path import PathPlan, PHPath
    from ph_planner.quintic import ph_hermite

    poses = np.array([start, goal], dtype=float).reshape(2, 3)
    if not np.all(np.isfinite(poses)):
        return PlanResult(poses, None, Refusal.NOT_FINITE,
                          f'poses {poses.round(3).tolist()} are not finite')
    try:
        curve = ph_hermite(poses[0], poses[1], float(eps[0]), float(eps[1]))
    except ValueError as err:
        return PlanResult(poses, None, Refusal.DEGENERATE, str(err))
    km = float(curve.max_abs_curvature()[0])
    if km > config.kappa_max:
        return PlanResult(poses, None, Refusal.INFEASIBLE_CURVATURE,
                          f'the tangent lengths {tuple(eps)} give max|kappa| {km:.6g} 1/m > '
                          f'kappa_max {config.kappa_max:g}', None, km)
    path = PHPath([curve])
    for x, y, r in config.obstacles:
        c = min_distance_to_circle(path, (x, y), r, config.safety_radius)
        if c.violated:
            return PlanResult(poses, None, Refusal.KNOWN_OBSTACLE,
                              f'the path passes {c.distance:.2f} m from the obstacle at '
                              f'{c.other}, inside R_obstacle + R_s = {c.required:.2f} m')
    plan = PathPlan(path, np.array([[float(eps[0]), float(eps[1])]]), np.array([km]),
                    path.curvature_jumps(), False, None)
    return PlanResult(poses, plan, Refusal.NONE, '')


def replan(start_pose, kappa_flown, via, goal, config):
    """
    Replan from the detection pose through the via poses (Q, ...) to the goal.

    Parameters
    ----------
    start_pose : array_like, shape (3,)
        Pose of the UAV at the detection instant (x, y, course) [m, m, rad].
    kappa_flown : float or None
        Curvature the UAV flies there [1/m] (course rate / ground speed).
    via : array_like, shape (m, 3)
        Via poses, m >= 0: the interrupt point Q with its heading, and any others.
    goal : array_like, shape (3,)
        Mission goal pose.
    config : PlanningConfig
        The planner's configuration (the G2 gate is applied here).

    Returns
    -------
    PlanResult

    Notes
    -----
    Section 2.3: "the new trajectory can be generated between the obstacle detected point and
    the interrupt point. Then take the interrupt point as the initial point and the object ...
    as the final point"; the tangent direction is kept at both. The G2 start is ours
    (:meth:`PlanningConfig.start_curvature`).

    """
    via = np.asarray(via, dtype=float).reshape(-1, 3)
    poses = np.vstack([np.asarray(start_pose, dtype=float).reshape(1, 3), via,
                       np.asarray(goal, dtype=float).reshape(1, 3)])
    result = plan_route(poses, config, config.start_curvature(kappa_flown),
                        g2_joins=config.g2_replan)
    if kappa_flown is not None and math.isfinite(float(kappa_flown)):
        result = dataclasses.replace(result, kappa_flown=float(kappa_flown))
    return result


class Planner:
    """
    The planner node's state as a pure object: the goal and the last good plan.

    The node calls it on every request and publishes what it returns; the evaluation calls the
    same methods. A request that cannot be planned leaves the last good plan in force.

    Parameters
    ----------
    config : PlanningConfig
    goal : array_like, shape (3,)
        Mission goal (x, y, heading) [m, m, rad].
    nominal_eps : (float, float), optional
        Fixed tangent lengths (eps_s, eps_g) [m] of the first plan start -> goal instead of the
        search (the paper does not print its nominal path's; a mission can fix them). Replans
        always search.
    nominal_via : sequence of (x, y, heading), optional
        Via poses of the first plan start -> via ... -> goal (a fleet plan's,
        :func:`ph_planner.fleet.plan_fleet`, so that the planner builds the path the fleet
        plan separated: the same :func:`plan_route` with the same config).
    start_curvature : float, optional
        Curvature the vehicle flies at the start of the first plan [1/m] (0: it starts
        straight, as the simulator's does): the first plan then starts G2 with it (and its
        joins are G2 as a replan's are); None (default): the first plan's start is free.

    """

    def __init__(self, config, goal, nominal_eps=None, nominal_via=(), start_curvature=None):
        self.config = config
        self.goal = np.array(goal, dtype=float).reshape(3)
        self.last = None        # last good PlanResult
        self.plans = 0
        self.nominal_eps = None if nominal_eps is None else tuple(float(e) for e in nominal_eps)
        if self.nominal_eps is not None and not (
                len(self.nominal_eps) == 2 and all(math.isfinite(e) and e > 0
                                                   for e in self.nominal_eps)):
            raise ValueError(f'nominal_eps={nominal_eps!r} must be two tangent lengths > 0 [m]')
        self.nominal_via = [tuple(float(v) for v in p) for p in nominal_via]
        self.start_curvature = None if start_curvature is None else \
            config.start_curvature(float(start_curvature))
        if self.nominal_via and self.nominal_eps is not None:
            raise ValueError('nominal_eps and nominal_via cannot be combined')

    @property
    def path(self):
        return None if self.last is None else self.last.path

    def _keep(self, result, goal=None):
        if result.ok:
            self.last = result
            self.plans += 1
            if goal is not None:
                self.goal = np.array(goal, dtype=float).reshape(3)
        return result

    def plan(self, start, goal):
        """Plan start -> goal (first plan, or a new goal); the goal becomes the mission's."""
        if self.nominal_eps is not None and self.plans == 0:
            return self._keep(plan_fixed(start, goal, self.nominal_eps, self.config), goal)
        via = self.nominal_via if self.plans == 0 else []
        if self.plans == 0 and self.start_curvature is not None:
            return self._keep(plan_route([start, *via, goal], self.config,
                                         self.start_curvature, g2_joins=True), goal)
        return self._keep(plan_route([start, *via, goal], self.config), goal)

    def replan(self, start, kappa_flown, via):
        """Replan start -> via ... -> the mission goal (:func:`replan`)."""
        return self._keep(replan(start, kappa_flown, via, self.goal, self.config))
