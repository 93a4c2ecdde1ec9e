"""
Fleet planning: N curvature-bounded PH paths whose safety circles stay disjoint when flown.

Section 2.1 of the paper states the problem for the i-th UAV of several: |kappa| <= kappa_max
(constraint 1) and the safety circles of any two UAVs never intersect (constraint 2). The paper
gives no method for (2) at planning time; this module is ours.

The rule (one place, called by ``ph-plan --fleet``):

1. every vehicle gets the planner's own path start -> goal (:func:`ph_planner.replan.plan_route`,
   the same tangent-length search as the planner node);
2. every pair is checked with the exact separation of :func:`ph_planner.safety.min_separation`:
   all vehicles start at t = 0 and fly their paths at their constant speeds, a vehicle that
   arrived holds its goal (the strict reading: a goal on another's path is a conflict);
   while planning, a pair that the grid of
   :func:`ph_planner.safety.separation_margin_bound` proves at the target is not refined
   (only the pairs below the target steer the plan); the result's pairs are all exact;
3. while the worst pair is closer than 2 R_s + ``margin``, one vehicle of that pair gets a via
   pose beside its own path at the time of the closest approach: offset sideways by 20-230 m,
   **to its right first** (the right-of-way rule of the air, so that in a symmetric encounter
   every vehicle turns the same way, as in a roundabout), with the path's heading there. Of the
   two vehicles, the one later in the list gives way first. The first candidate (smallest
   offset, right first) that clears that vehicle against every other is taken; failing that,
   the one with the least shortfall (sum over its pairs of max(0, 2 R_s + margin - distance)),
   then the shortest. It is accepted only if it lowers the fleet's total shortfall.
4. it stops when every pair is separated, or when no candidate helps: then it names the pair
   and the shortfall.

Each accepted via pose makes that vehicle's path longer and later, which is what separates
crossing traffic in time as well as in space.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from ph_planner.replan import PlanningConfig, plan_route
from ph_planner.safety import min_separation, separation_margin_bound

#: Sideways offsets [m] of a candidate via pose, tried to the right first, then to the left.
OFFSETS = (20.0, 40.0, 70.0, 110.0, 160.0, 230.0)


@dataclass(frozen=True)
class Vehicle:
    """One vehicle of the fleet: name, start and goal poses (x, y, yaw) [m, m, rad], speed."""

    name: str
    start: tuple
    goal: tuple
    speed: float

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f'vehicle name {self.name!r} must be a non-empty string')
        for key in ('start', 'goal'):
            value = getattr(self, key)
            try:
                pose = tuple(float(v) for v in value)
            except (TypeError, ValueError):
                raise ValueError(f'vehicle {self.name}: {key} must be [x, y, yaw], got '
                                 f'{value!r}') from None
            if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
                raise ValueError(f'vehicle {self.name}: {key} must be three finite numbers '
                                 f'[x, y, yaw], got {value!r}')
            if max(abs(pose[0]), abs(pose[1])) > 1e6:
                raise ValueError(f'vehicle {self.name}: {key} {pose[:2]} is more than 1000 km '
                                 'from the origin')
            object.__setattr__(self, key, pose)
        v = self.speed
        if isinstance(v, bool) or not isinstance(v, (int, float)) or \
                not (math.isfinite(v) and 0.0 < v <= 1000.0):
            raise ValueError(f'vehicle {self.name}: speed={v!r} must be a number in (0, 1000] '
                             '[m/s]')
        object.__setattr__(self, 'speed', float(v))


@dataclass
class FleetPlan:
    """
    The result of :func:`plan_fleet`.

    Attributes
    ----------
    vehicles : list of Vehicle
    paths : list of PHPath
        One per vehicle, in the same order.
    via : list of list of (x, y, yaw)
        The via poses added to each vehicle's path.
    pairs : dict
        (i, j) -> :class:`ph_planner.safety.Clearance` of every pair i < j.
    rounds : int
        Via poses accepted.

    """

    vehicles: list
    paths: list
    via: list
    pairs: dict = field(default_factory=dict)
    rounds: int = 0

    @property
    def worst(self):
        """(i, j, Clearance) of the closest pair (None for a single vehicle)."""
        if not self.pairs:
            return None
        (i, j), c = min(self.pairs.items(), key=lambda kv: kv[1].margin)
        return i, j, c

    @property
    def min_pair_separation(self):
        """Minimum over pairs and time of centre distance - 2 R_s [m] (inf for one vehicle)."""
        w = self.worst
        return math.inf if w is None else w[2].margin

    @property
    def separated(self):
        return self.min_pair_separation >= 0.0


class FleetPlanningError(ValueError):
    """A vehicle's own path cannot be planned (its reason is in the message)."""


class _Pairs:
    """
    The pairs' separations during planning: exact below the target margin, bounded above it.

    A pair whose grid bound (:func:`ph_planner.safety.separation_margin_bound`) reaches the
    target is left unrefined until the end (:meth:`exact`), since the planner only uses the
    pairs below the target: the closest pair (which is then exact, its bound being below its
    margin) and the sum of shortfalls (zero for the others). The exact pairs are kept in
    (i, j) order, so the closest pair is chosen among ties as from the full table.
    """

    def __init__(self, paths, vehicles, radius, target):
        self.paths, self.vehicles, self.radius, self.target = paths, vehicles, radius, target
        self.known, self.bounded = {}, {}

    def refresh(self, i, j):
        args = (self.paths[i], self.vehicles[i].speed, self.paths[j], self.vehicles[j].speed,
                self.radius, self.radius)
        if separation_margin_bound(*args) >= self.target:
            self.bounded[(i, j)] = args
            self.known.pop((i, j), None)
        else:
            self.known[(i, j)] = min_separation(*args)
            self.bounded.pop((i, j), None)

    def below(self):
        """(i, j) -> Clearance of every pair not proven at the target, in (i, j) order."""
        return {key: self.known[key] for key in sorted(self.known)}

    def exact(self):
        """(i, j) -> Clearance of every pair, all exact, in (i, j) order."""
        for key, args in self.bounded.items():
            self.known[key] = min_separation(*args)
        self.bounded = {}
        return self.below()


def _deficit(margins, target):
    """Sum over pairs of the shortfall below the target margin [m] (0 when all are clear)."""
    return float(sum(max(0.0, target - m) for m in margins))


def _against(k, path, paths, vehicles, radius, target):
    """
    Margins of vehicle k flying ``path`` against every other vehicle, {m: margin}.

    Only the shortfall below ``target`` counts (:func:`_deficit`), so a pair whose grid
    already proves a margin >= ``target`` (:func:`ph_planner.safety.separation_margin_bound`)
    keeps that bound instead of the exact value: the same deficits, hence the same plan
    (docs/BENCHMARKS.md: 8 vehicles 417 -> 345 ms with this alone).
    """
    out = {}
    for m in range(len(vehicles)):
        if m == k:
            continue
        args = (path, vehicles[k].speed, paths[m], vehicles[m].speed, radius, radius)
        bound = separation_margin_bound(*args)
        out[m] = bound if bound >= target else min_separation(*args).margin
    return out


def _candidates(vehicle, path, via, t_conflict):
    """Via lists for ``vehicle``: one pose beside its path at the conflict time, right first."""
    s = min(max(t_conflict * vehicle.speed, 0.0), path.length)
    s = min(max(s, 0.05 * path.length), 0.95 * path.length)   # not on top of start or goal
    x, y, h, _ = (float(v[0]) for v in path.evaluate(np.array([s])))
    right = (math.sin(h), -math.cos(h))
    index = int(np.searchsorted(path.breaks[1:-1], s))        # keep the vias in path order
    for side in (1.0, -1.0):
        for d in OFFSETS:
            pose = (x + side * d * right[0], y + side * d * right[1], h)
            yield via[:index] + [pose] + via[index:]


def plan_fleet(vehicles, kappa_max, safety_radius, margin=1.0, max_rounds=None, config=None):
    """
    Plan every vehicle's path and separate the pairs (module docstring).

    Parameters
    ----------
    vehicles : sequence of Vehicle
        The fleet, in order of priority (a later vehicle gives way first).
    kappa_max : float
        Curvature bound [1/m] of every path.
    safety_radius : float
        R_s of every vehicle [m]; two circles are disjoint when the centres are >= 2 R_s apart.
    margin : float
        Extra distance [m] the separation aims at beyond 2 R_s (success is >= 0).
    max_rounds : int, optional
        Via poses to try at most (default 4 per vehicle).
    config : PlanningConfig, optional
        Objective and search box (default: the planner's, with ``kappa_max``).

    Returns
    -------
    FleetPlan
        ``separated`` False when no candidate separated the worst pair (it is ``worst``).

    Raises
    ------
    FleetPlanningError
        A vehicle's own path start -> goal cannot be planned within kappa_max.
    ValueError
        Bad arguments (duplicate names, non-positive bounds).

    """
    vehicles = list(vehicles)
    if not vehicles:
        raise ValueError('the fleet has no vehicles')
    names = [v.name for v in vehicles]
    if len(set(names)) != len(names):
        raise ValueError(f'vehicle names must be unique, got {names}')
    if not (math.isfinite(safety_radius) and safety_radius >= 0):
        raise ValueError(f'safety_radius={safety_radius!r} must be >= 0 [m]')
    if not (math.isfinite(margin) and margin >= 0):
        raise ValueError(f'margin={margin!r} must be >= 0 [m]')
    config = config or PlanningConfig(kappa_max=float(kappa_max),
                                      safety_radius=float(safety_radius))
    radius = float(safety_radius)
    paths, via = [], []
    for v in vehicles:
        result = plan_route([v.start, v.goal], config)
        if not result.ok:
            raise FleetPlanningError(f'vehicle {v.name}: no path {v.start} -> {v.goal} within '
                                     f'kappa_max {config.kappa_max}: {result.message}')
        paths.append(result.path)
        via.append([])
    plan = FleetPlan(vehicles, paths, via)
    n = len(vehicles)
    table = _Pairs(paths, vehicles, radius, margin)
    for i in range(n):
        for j in range(i + 1, n):
            table.refresh(i, j)
    plan.pairs = table.below()
    rounds = 4 * n if max_rounds is None else int(max_rounds)
    while plan.rounds < rounds:
        i, j, c = plan.worst or (0, 0, None)
        if c is None or c.margin >= margin:
            break
        total = _deficit((cl.margin for cl in plan.pairs.values()), margin)
        best = None
        for k in (j, i):                    # the later vehicle gives way first
            for cand in _candidates(vehicles[k], paths[k], via[k], c.time):
                result = plan_route([vehicles[k].start, *cand, vehicles[k].goal], config)
                if not result.ok:
                    continue
                mine = _against(k, result.path, paths, vehicles, radius, margin)
                key = (-_deficit(mine.values(), margin), -result.path.length)
                if best is None or key > best[0]:
                    best = (key, k, cand, result.path, mine)
                if key[0] == 0.0:
                    break                   # the smallest offset that clears it, right first
            if best is not None and best[0][0] == 0.0:
                break                       # the first to give way cleared itself alone
        if best is None:
            break
        _, k, cand, path, mine = best
        others = [cl.margin for (a, b), cl in plan.pairs.items() if k not in (a, b)]
        if _deficit([*mine.values(), *others], margin) >= total - 1e-9:
            break                           # no candidate helps: stop and report the pair
        paths[k], via[k] = path, cand
        for m in range(n):
            if m != k:
                table.refresh(min(k, m), max(k, m))
        plan.pairs = table.below()
        plan.rounds += 1
    plan.pairs = table.exact()
    return plan


def circle_swap(n, radius=500.0, speed=40.0):
    """
    Return ``n`` vehicles on a circle of ``radius`` [m] flying to the antipodal points.

    All at ``speed`` [m/s], so the direct paths meet at the centre at the same instant: the
    hardest symmetric case, used by the tests, the benchmark and ``config/fleet_swap4.yaml``.
    """
    out = []
    for i in range(n):
        a = 2 * math.pi * i / n
        c, s = math.cos(a), math.sin(a)
        out.append(Vehicle(f'uav{i + 1}', (radius * c, radius * s, a + math.pi),
                           (-radius * c, -radius * s, a + math.pi), speed))
    return out


def fleet_report(plan, kappa_max, safety_radius):
    """Return the ``ph-plan --fleet --json`` dictionary of a :class:`FleetPlan`."""
    w = plan.worst
    out = {
        'kmax': float(kappa_max),
        'safety_radius': float(safety_radius),
        'vehicles': [{
            'name': v.name,
            'speed': v.speed,
            'start': list(v.start),
            'goal': list(v.goal),
            'via': [list(p) for p in plan.via[k]],
            'control_points': plan.paths[k].control_points.tolist(),
            'length': float(plan.paths[k].length),
            'max_curvature': float(plan.paths[k].max_abs_curvature()),
        } for k, v in enumerate(plan.vehicles)],
        'min_pair_separation_m': (None if w is None else float(w[2].margin)),
        'separated': plan.separated,
        'via_poses_added': plan.rounds,
        'pairs': [{'a': plan.vehicles[a].name, 'b': plan.vehicles[b].name,
                   'separation_m': float(c.margin), 'time_s': float(c.time),
                   'a_xy': list(c.point), 'b_xy': list(c.other)}
                  for (a, b), c in sorted(plan.pairs.items())],
    }
    return out
