"""
Fleet encounters: 2-8 cooperative UAVs on crossing routes, with 0-3 non-cooperative intruders.

Encounter ``(seed, index)`` is drawn from its own generator (``SeedSequence(seed,
spawn_key=(FLEET_STREAM, index))``), so it is reproducible alone and on any worker, and it
never shares a stream with the single-UAV encounters of :mod:`uav_eval.encounters`.

Kinds (equally likely; every vehicle at 40 m/s, R_s = 5 m, kappa_max = 0.01 1/m):

=================  ===========================================================================
circle_swap        n vehicles on a circle of radius [300, 600] m (random phase) swap with the
                   antipodal point: every straight path crosses the centre at the same time
crossing           two corridors through the origin at [60, 120] deg; the vehicles alternate
                   between them, one behind the other [100, 200] m apart, the first ones
                   [400, 600] m out; each flies 1200-1500 m through the crossing
merging            starts on an arc of radius [400, 600] m spanning +-60 deg behind the
                   origin, all reaching it at once; goals 600 m beyond it in lanes 30 m
                   apart, in the order of the starts (the top start takes the top lane)
intruders          0-3 (equally likely), radius [10, 20] m, speed [20, 40] m/s, crossing a
                   point within 100 m of the origin at t in [8, 14] s from any direction
=================  ===========================================================================

The flight is the lockstep loop of a fleet mission (docs/uav_bringup.md, fleet missions) with
the same cores: the vehicles' first paths from the fleet plan (:func:`ph_planner.fleet.
plan_fleet`, margin 1 m + the avoiders' clearance margin, as ``uav-mission`` plans it), and
per vehicle and step the tracker's command, the bands avoider on the intruders plus the other
vehicles as traffic (:func:`uav_sim.fleet.traffic_rows`, traffic rule ``right``), the planner's
replan on an interrupt, the vehicle's step; :class:`uav_sim.fleet.SeparationMonitor` watches
constraint (2) and a :class:`uav_sim.scenario.MissionMonitor` per vehicle the intruders. A
vehicle lands at its goal. Losses of separation and intruder collisions are counted apart.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import Tracker, odometry_state
from backstep_tracker.reference import ExactPath
from ph_planner.fleet import FleetPlanningError, Vehicle, plan_fleet
from ph_planner.replan import Planner, PlanningConfig
from uav_common.angles import wrap_angle
from uav_common.obstacles import TRAFFIC_ID_BASE
from uav_sim.dynamics import VehicleModel
from uav_sim.fleet import World
from uav_sim.scenario import (
    COLLISION,
    MissionSpec,
    constant_velocity,
)
from uav_sim.stepper import Vehicle as SimVehicle
from vo_avoider.avoider import Avoider, ObstacleSet, UavState
from vo_avoider.config import AvoiderConfig

FLEET_STREAM = 0xF1EE7
KINDS = ('circle_swap', 'crossing', 'merging')
SPEED = 40.0
SAFETY_RADIUS = 5.0
KAPPA_MAX = 0.01
YAW_RATE_LIMIT = 0.5
GOAL_TOLERANCE = 10.0
#: Traffic and intruders are reported within this range [m] (ADS-B and a long-range sensor).
DETECTION_RANGE = 600.0
#: The fleet plan's margin beyond 2 R_s [m]: uav_bringup.mission's 1 m + clearance_margin.
PLAN_MARGIN = 1.0 + AvoiderConfig().clearance_margin
DT = 0.02


@dataclass(frozen=True)
class FleetEncounter:
    """One fleet encounter: the vehicles (ph_planner.fleet.Vehicle) and the intruders."""

    seed: int
    index: int
    kind: str
    vehicles: tuple
    intruders: tuple          # (x, y, vx, vy, radius) at t = 0 [m, m/s]
    timeout: float

    @property
    def id(self):
        return f'{self.seed}:{self.index}'


def _pose(x, y, h):
    return (float(x), float(y), wrap_angle(float(h)))


def generate_fleet(seed, index):
    """Return fleet encounter ``(seed, index)`` (module docstring)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FLEET_STREAM, index)))
    kind = KINDS[int(rng.integers(len(KINDS)))]
    n = int(rng.integers(2, 9))
    vehicles = []
    if kind == 'circle_swap':
        radius, phase = rng.uniform(300.0, 600.0), rng.uniform(-math.pi, math.pi)
        for i in range(n):
            a = phase + 2 * math.pi * i / n
            h = a + math.pi
            vehicles.append(Vehicle(f'uav{i + 1}', _pose(radius * math.cos(a),
                                                         radius * math.sin(a), h),
                                    _pose(-radius * math.cos(a), -radius * math.sin(a), h),
                                    SPEED))
    elif kind == 'crossing':
        theta = math.radians(rng.uniform(60.0, 120.0))
        gap, first = rng.uniform(100.0, 200.0), rng.uniform(400.0, 600.0)
        for i in range(n):
            h = 0.0 if i % 2 == 0 else theta
            d = first + gap * (i // 2)
            u = (math.cos(h), math.sin(h))
            vehicles.append(Vehicle(f'uav{i + 1}', _pose(-d * u[0], -d * u[1], h),
                                    _pose((1200.0 - d) * u[0] + 300.0 * u[0],
                                          (1200.0 - d) * u[1] + 300.0 * u[1], h), SPEED))
    else:
        radius = rng.uniform(400.0, 600.0)
        angles = np.linspace(-math.pi / 3, math.pi / 3, n) + math.pi
        for i, a in enumerate(angles):
            h = a + math.pi
            lateral = ((n - 1) / 2 - i) * 30.0    # lanes in the order of the starts
            vehicles.append(Vehicle(f'uav{i + 1}', _pose(radius * math.cos(a),
                                                         radius * math.sin(a), h),
                                    _pose(600.0, lateral, 0.0), SPEED))
    intruders = []
    for _ in range(int(rng.integers(0, 4))):
        speed, r = rng.uniform(20.0, 40.0), rng.uniform(10.0, 20.0)
        direction = rng.uniform(-math.pi, math.pi)
        t_c = rng.uniform(8.0, 14.0)
        p = rng.uniform(-100.0, 100.0, 2)
        v = speed * np.array([math.cos(direction), math.sin(direction)])
        s = p - v * t_c
        intruders.append((float(s[0]), float(s[1]), float(v[0]), float(v[1]), float(r)))
    longest = max(math.hypot(v.goal[0] - v.start[0], v.goal[1] - v.start[1]) for v in vehicles)
    return FleetEncounter(seed, index, kind, tuple(vehicles), tuple(intruders),
                          timeout=2.0 * longest / SPEED + 30.0)


def _obstacle_set(rows):
    return ObstacleSet.trusted(rows['id'], np.column_stack([rows['x'], rows['y']]),
                               np.column_stack([rows['vx'], rows['vy']]), rows['radius'])


def run_fleet_encounter(enc, dt=DT, traffic=True, intent=True):
    """
    Fly one fleet encounter (module docstring); return its figures as a dict.

    Keys: ``id``, ``index``, ``kind``, ``n_vehicles``, ``n_intruders``, ``plan_separated``
    and ``plan_min_separation_m`` (the fleet plan), ``loss_of_separation`` (two safety
    circles met), ``loss_time_s``, ``loss_pair``, ``min_pair_separation_m`` (minimum over
    pairs and time of centre distance - 2 R_s), ``intruder_collision`` (some vehicle met an
    intruder), ``min_intruder_clearance_m``, ``all_goals_reached``, ``max_curvature_ratio``
    (max |kappa| / kappa_max of every path published), ``interrupts``, ``refused_plans``,
    ``sim_time_s``, ``run_time_s`` (CPU). ``traffic=False`` hides the other vehicles from
    each avoider (only the fleet plan separates them; the intruders are still avoided);
    ``intent=False`` predicts traffic in a straight line only (``traffic_intent`` of the
    avoiders; with it, along the other vehicle's current path).
    """
    started = time.process_time()
    with_traffic = bool(traffic)
    planning = PlanningConfig(kappa_max=KAPPA_MAX, safety_radius=SAFETY_RADIUS)
    try:
        plan = plan_fleet(enc.vehicles, KAPPA_MAX, SAFETY_RADIUS, margin=PLAN_MARGIN,
                          config=planning)
        vias, plan_sep, separated = plan.via, plan.min_pair_separation, plan.separated
    except FleetPlanningError:
        vias, plan_sep, separated = [[] for _ in enc.vehicles], -math.inf, False
    model = VehicleModel(yaw_rate_limit=YAW_RATE_LIMIT)
    acfg = AvoiderConfig(decision='bands', detection_range=DETECTION_RANGE,
                         safety_radius=SAFETY_RADIUS, kappa_max=KAPPA_MAX,
                         yaw_rate_limit=YAW_RATE_LIMIT, cruise_speed=SPEED,
                         traffic_intent=bool(intent))
    tracks = [constant_velocity(i, (x, y), (vx, vy), r)
              for i, (x, y, vx, vy, r) in enumerate(enc.intruders)]
    fleet, specs, max_ratio, interrupts, refused = [], [], 0.0, 0, 0
    for v, via in zip(enc.vehicles, vias, strict=True):
        planner = Planner(planning, v.goal, nominal_via=via)
        first = planner.plan(v.start, v.goal)
        if not first.ok:
            raise ValueError(f'fleet encounter {enc.id}: {v.name} has no first path: '
                             f'{first.message}')
        max_ratio = max(max_ratio, float(np.max(first.plan.max_curvature)) / KAPPA_MAX)
        specs.append(MissionSpec((v.goal[0], v.goal[1]), GOAL_TOLERANCE, SAFETY_RADIUS,
                                 enc.timeout))
        fleet.append({'planner': planner, 'avoider': Avoider(acfg, planning), 'fresh': True,
                      'tracker': Tracker(TrackerConfig(cruise_speed=v.speed,
                                                       yaw_rate_limit=YAW_RATE_LIMIT),
                                         ExactPath(first.path)),
                      'sim': SimVehicle(model, v.start, v.speed, dt)})
    # the simulator node's world step; fly_through: a vehicle that met an intruder flies on
    world = World([v.name for v in enc.vehicles], [f['sim'] for f in fleet], specs, tracks,
                  SAFETY_RADIUS, dt, fleet=True, fly_through=True)
    while True:
        flying = world.flying()
        if not any(flying):
            break
        odom = world.samples()
        truth = world.truth
        traffic = world.traffic(odom, flying)
        # every vehicle's current path, by its traffic id (the avoiders' intent)
        paths = {TRAFFIC_ID_BASE + i: f['planner'].path for i, f in enumerate(fleet)}
        for i, f in enumerate(fleet):
            if not flying[i]:
                continue
            o = odom[i]
            vstate, beta = odometry_state(o.t, o.x, o.y, o.yaw, o.course, o.ground_speed,
                                          f.get('odom'))
            f['odom'] = (o.t, beta)
            cmd = f['tracker'].step(vstate, o.t)
            feed = np.concatenate([truth, traffic[i]]) if with_traffic else truth
            step = f['avoider'].step(UavState(o.t, o.x, o.y, o.course, o.ground_speed,
                                              o.curvature), _obstacle_set(feed),
                                     f['planner'].path, f['fresh'],
                                     intent=paths if with_traffic else None)
            out = step.interrupt
            if out is not None:
                interrupts += 1
                result = f['planner'].replan(out.start, out.curvature, out.via)
                f['fresh'] = result.ok
                if result.ok:
                    max_ratio = max(max_ratio,
                                    float(np.max(result.plan.max_curvature)) / KAPPA_MAX)
                    f['tracker'].set_path(ExactPath(result.path), vstate)
                else:
                    refused += 1
            f['sim'].hold(cmd.omega)
        world.advance()
    t = world.t
    clear = [m.status.min_clearance for m in world.monitors]
    sep = world.separation
    loss = sep.loss
    return {
        'id': enc.id, 'index': enc.index, 'kind': enc.kind, 'n_vehicles': len(fleet),
        'n_intruders': len(enc.intruders), 'plan_separated': bool(separated),
        'plan_min_separation_m': float(plan_sep),
        'loss_of_separation': loss is not None,
        'loss_time_s': float(loss.t) if loss else -1.0,
        'loss_pair': list(loss.pair) if loss else [],
        'min_pair_separation_m': float(sep.min_separation),
        'intruder_collision': any(m.status.outcome == COLLISION for m in world.monitors),
        'min_intruder_clearance_m': float(min(clear)) if tracks else None,
        'all_goals_reached': all(m.status.outcome == 'goal_reached' for m in world.flights),
        'max_curvature_ratio': max_ratio, 'interrupts': interrupts, 'refused_plans': refused,
        'sim_time_s': float(t), 'run_time_s': time.process_time() - started,
        'traffic': with_traffic, 'intent': bool(intent),
    }


def run_fleet_chunk(seed, indices, traffic=True, intent=True):
    """Fly fleet encounters (seed, i) for i in ``indices``; list of dict (a worker's task)."""
    return [run_fleet_encounter(generate_fleet(seed, i), traffic=traffic, intent=intent)
            for i in indices]


def run_fleet_batch(n, seed=0, workers=2, chunk=2, progress=None, traffic=True, intent=True):
    """Fly fleet encounters 0 .. n-1 of ``seed`` (a local pool of ``workers``); sorted records."""
    from uav_eval.runner import chunks, progress_tick, run_parts

    records = run_parts(run_fleet_chunk, chunks(int(n), int(chunk)), workers,
                        progress_tick(progress, n), seed, traffic=traffic, intent=intent)
    return sorted(records, key=lambda r: r['index'])


def summarize_fleet(records):
    """
    Return the fleet figures: rates with Wilson 95 % intervals, overall, by kind and size.

    ``separation_free`` counts encounters without any loss of separation between vehicles;
    ``intruder_free`` the encounters with intruders where no vehicle met one (counted apart:
    an intruder is not part of constraint 2).
    """
    from uav_eval.stats import quantiles, wilson_interval

    def rates(rows):
        n = len(rows)
        free = sum(not r['loss_of_separation'] for r in rows)
        with_intruders = [r for r in rows if r['n_intruders']]
        clean = sum(not r['intruder_collision'] for r in with_intruders)
        goals = sum(r['all_goals_reached'] for r in rows)
        return {'n': n, 'separation_free': free,
                'separation_free_rate': free / n if n else None,
                'separation_free_wilson95': list(wilson_interval(free, n)),
                'with_intruders': len(with_intruders), 'intruder_free': clean,
                'intruder_free_rate': clean / len(with_intruders) if with_intruders else None,
                'intruder_free_wilson95': list(wilson_interval(clean, len(with_intruders))),
                'all_goals_reached': goals,
                'max_curvature_ratio': max((r['max_curvature_ratio'] for r in rows),
                                           default=None)}

    out = rates(records)
    out['plan_separated'] = sum(r['plan_separated'] for r in records)
    out['min_pair_separation_m'] = quantiles([r['min_pair_separation_m'] for r in records])
    out['by_kind'] = {k: rates([r for r in records if r['kind'] == k]) for k in KINDS}
    out['by_vehicles'] = {str(m): rates([r for r in records if r['n_vehicles'] == m])
                          for m in range(2, 9)}
    out['losses'] = [{'id': r['id'], 'kind': r['kind'], 'n_vehicles': r['n_vehicles'],
                      'n_intruders': r['n_intruders'], 'pair': r['loss_pair'],
                      'time_s': r['loss_time_s'], 'min_pair_separation_m':
                      r['min_pair_separation_m']} for r in records if r['loss_of_separation']]
    return out


def fleet_markdown(summary, meta):
    """Return fleet_results.md: the summary as tables."""
    def pct(k, n):
        return f'{100.0 * k / n:.1f} % ({k}/{n})' if n else '-'

    s = summary
    lines = [f'# Fleet encounters: `{meta["command"]}`', '',
             f'{s["n"]} encounters, seed {meta["seed"]}, {meta["wall_time_s"]:.0f} s wall.', '',
             '| | free of loss of separation | Wilson 95 % | intruder-free (with intruders) '
             '| every goal reached |', '|---|---|---|---|---|']

    def row(label, r):
        lo, hi = r['separation_free_wilson95']
        return (f'| {label} | {pct(r["separation_free"], r["n"])} | [{100 * lo:.1f}, '
                f'{100 * hi:.1f}] | {pct(r["intruder_free"], r["with_intruders"])} | '
                f'{pct(r["all_goals_reached"], r["n"])} |')

    lines.append(row('all', s))
    lines += [row(k, r) for k, r in s['by_kind'].items() if r['n']]
    lines += [row(f'{m} vehicles', r) for m, r in s['by_vehicles'].items() if r['n']]
    q = s['min_pair_separation_m']
    lines += ['', f'Fleet plan separated {s["plan_separated"]} of {s["n"]}; largest |kappa| / '
              f'kappa_max {s["max_curvature_ratio"]:.4f}; min pair separation (m, centre '
              f'distance - 2 R_s) quantiles: ' + ', '.join(f'{k} {v:.1f}' for k, v in q.items()),
              '', 'Losses of separation: ' + (', '.join(
                  f'{x["id"]} ({x["kind"]}, {x["n_vehicles"]} vehicles, {x["n_intruders"]} '
                  f'intruders, {"/".join(x["pair"])} {x["min_pair_separation_m"]:.1f} m)'
                  for x in s['losses']) or 'none')]
    return '\n'.join(lines) + '\n'
