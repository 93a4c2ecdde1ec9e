"""
Batch simulator of one encounter under one configuration: the nodes' cores in one process.

One run is the lockstep loop of the four nodes (README "uav-mission", lockstep handshake),
without DDS, as four calls per step k (dt = 0.02 s, the simulator's default):

1. ``uav_sim.stepper.Vehicle.odometry()``: the odometry the simulator publishes (position,
   body yaw, ground velocity, yaw rate), and the true obstacle states at t_k;
2. ``backstep_tracker.laws.Tracker.step``: the tracker's command on the path it holds (course
   and ground speed from the odometry twist);
3. ``vo_avoider.avoider.Avoider.step``: the avoider's decision (the node's ``_decide`` builds
   the same ``UavState`` and ``ObstacleSet``); on an interrupt, ``ph_planner.replan.Planner
   .replan`` (the planner node's call) builds the path, refused requests keeping the last one;
   the tracker takes a new path after the command of step k (``Tracker.set_path``), so the
   command of step k + 1 flies it;
4. ``Vehicle.step`` with the command (RK4 with wind, gust and sideslip); the obstacles move;
   ``uav_sim.scenario.MissionMonitor`` decides collision (centre distance < R_obstacle + R_s),
   goal (within the tolerance) and timeout.

The planner's first plan is ``Planner.plan(start, goal)``. Every configuration object is
built once per run from the encounter and shared by the callers that need it: the avoider and
the planner get the same :class:`ph_planner.replan.PlanningConfig`, so the path the avoider
verifies is the path the planner builds.

Configurations (:data:`CONFIGURATIONS`): ``no_avoidance``; ``paper_printed`` (printed method of
section 2.3, ``decision: paper, verify: false``); ``paper_verified`` (``decision: paper``, with
the space-time verification); ``bands`` (the node's default, conflict-free heading bands);
``direct_vo`` (velocity-obstacle baseline, :func:`direct_vo_heading`, no PH replan);
``paper_verified/<law>`` for each law of ``backstep_tracker.config.LAWS`` other than the default
``backstepping_tuned``.

Wall times (decision, replanning) are measured with ``time.perf_counter`` and are the only
fields that differ between two runs.
"""

import dataclasses
from dataclasses import dataclass
import math
import time

import numpy as np

from backstep_tracker.config import LAWS, TrackerConfig
from backstep_tracker.laws import Tracker, odometry_state
from backstep_tracker.reference import ExactPath
from ph_planner.path import G2_TOL
from ph_planner.replan import Planner, PlanningConfig
from uav_common.flight_metrics import FlightMetrics
from uav_eval.encounters import gust_rng
from uav_sim.dynamics import VehicleModel
from uav_sim.fleet import World
from uav_sim.scenario import (
    COLLISION,
    GOAL_REACHED,
    TIMEOUT,
    MissionSpec,
    constant_turn,
    constant_velocity,
    measure,
)
from uav_sim.stepper import Vehicle
from vo_avoider.avoider import Avoider, Kind, ObstacleSet, UavState
from vo_avoider.config import AvoiderConfig

DT = 0.02
#: min_clearance_m reported for an encounter without obstacles (never generated) [m].
NO_OBSTACLE_CLEARANCE = 1e9
DEFAULT_LAW = 'backstepping_tuned'

AVOIDANCE_MODES = ('none', 'printed', 'verified', 'bands', 'direct_vo')


def _configurations():
    out = {'no_avoidance': ('none', DEFAULT_LAW), 'paper_printed': ('printed', DEFAULT_LAW),
           'paper_verified': ('verified', DEFAULT_LAW), 'bands': ('bands', DEFAULT_LAW),
           'direct_vo': ('direct_vo', DEFAULT_LAW)}
    for law in LAWS:
        if law != DEFAULT_LAW:
            out[f'paper_verified/{law}'] = ('verified', law)
    return out


#: name -> (avoidance mode, tracking law).
CONFIGURATIONS = _configurations()
#: The avoidability bound (uav_eval.bound): a configuration of the report, not a flight.
BOUND = 'bound'
#: Run when --configs is not given: the five avoidance configurations and the bound (the law
#: variants cost as much as paper_verified each; run them with --configs all).
DEFAULT_CONFIGS = ('no_avoidance', 'paper_printed', 'paper_verified', 'bands', 'direct_vo',
                   BOUND)

# direct_vo settings (documented in docs/evaluation.md).
VO_HEADINGS = 180          # candidate headings, every 2 deg
VO_HORIZON = 20.0          # truncation of the velocity obstacle [s]
VO_MARGIN = 5.0            # extra radius, = AvoiderConfig.clearance_margin [m]
VO_GAIN = 2.0              # heading gain, omega = k wrap(h* - course) [1/s]
VO_LOOKAHEAD_TIME = 2.0    # preferred heading: towards the nominal path point v * 2 s ahead


@dataclass(frozen=True)
class Stress:
    """
    Encounter stresses behind ``uav-eval`` options (none by default: the documented set).

    Attributes
    ----------
    detection_range : float or None
        Overrides every encounter's sensor range [m] (``--detection-range``).
    position_std, velocity_std : float
        Gaussian noise of the obstacle feed the avoider receives [m], [m/s] (``--feed-noise``).
    dropout : float
        Probability that an obstacle is missing from a feed message (``--dropout``).
    turn_rate : float
        Every obstacle turns at this rate [rad/s], its sense drawn per obstacle
        (``--turning-obstacles``, given in deg/s); 0 = constant velocity.
    yaw_accel_limit : float
        A roll-limited vehicle (``--yaw-accel-limit``) [rad/s^2]: the simulator's roll-in,
        the tracker's command slew and the planner's transition rate A / v^2 (issue 18); the
        avoider's bands and the bound still model an instant turn entry. 0 = ideal vehicle.

    """

    detection_range: float | None = None
    position_std: float = 0.0
    velocity_std: float = 0.0
    dropout: float = 0.0
    turn_rate: float = 0.0
    yaw_accel_limit: float = 0.0

    def __post_init__(self):
        if self.detection_range is not None and not (
                math.isfinite(self.detection_range) and self.detection_range > 0.0):
            raise ValueError(f'detection_range={self.detection_range!r} must be > 0 [m]')
        for name in ('position_std', 'velocity_std', 'turn_rate', 'yaw_accel_limit'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f'{name}={v!r} must be a finite value >= 0')
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f'dropout={self.dropout!r} must be in [0, 1)')

    @property
    def noisy(self):
        return self.position_std > 0.0 or self.velocity_std > 0.0 or self.dropout > 0.0

    def describe(self):
        """Return the non-default stresses as a dict (for results.json)."""
        return {k: v for k, v in dataclasses.asdict(self).items()
                if v not in (None, 0.0)}

    def apply(self, encounter):
        """Return the encounter with its sensor range overridden (if asked)."""
        if self.detection_range is None:
            return encounter
        return dataclasses.replace(encounter, detection_range=float(self.detection_range))


NO_STRESS = Stress()


def obstacle_tracks(encounter, stress=NO_STRESS):
    """Return the obstacles' tracks (constant velocity, or turning under ``stress``)."""
    enc = encounter
    if stress.turn_rate <= 0.0:
        return [constant_velocity(i, o.position, o.velocity, o.radius)
                for i, o in enumerate(enc.obstacles)]
    rng = np.random.default_rng(np.random.SeedSequence(enc.seed, spawn_key=(enc.index, 3)))
    senses = rng.choice((-1.0, 1.0), size=len(enc.obstacles))
    return [constant_turn(i, o.position, o.velocity, o.radius, sense * stress.turn_rate,
                          enc.timeout + 1.0)
            for i, (o, sense) in enumerate(zip(enc.obstacles, senses, strict=True))]


def feed_rng(encounter):
    """Return the generator of the noisy obstacle feed of an encounter."""
    return np.random.default_rng(np.random.SeedSequence(encounter.seed,
                                                        spawn_key=(encounter.index, 2)))


def parse_configs(text):
    """Return the configuration names of a comma-separated list ('all' = every one)."""
    if text is None or text == 'all':
        return tuple(CONFIGURATIONS) + (BOUND,)
    names = tuple(n.strip() for n in str(text).split(',') if n.strip())
    bad = [n for n in names if n not in CONFIGURATIONS and n != BOUND]
    if bad or not names:
        raise ValueError(f'configs={text!r}: unknown {bad}; expected a comma-separated subset '
                         f'of {list(CONFIGURATIONS)}')
    return names


def avoider_config(encounter, mode='bands', stress=NO_STRESS):
    """Return the avoider's configuration for an encounter and mode (node defaults otherwise)."""
    decision = 'bands' if mode == 'bands' else 'paper'
    planning = planning_config(encounter, stress)
    return AvoiderConfig(decision=decision, detection_range=encounter.detection_range,
                         yaw_accel_limit=stress.yaw_accel_limit,
                         kappa_rate_max=planning.kappa_rate_max,
                         g2_join_cost=planning.g2_join_cost,
                         bound_segment_rates=planning.bound_segment_rates,
                         safety_radius=encounter.safety_radius, kappa_max=encounter.kappa_max,
                         yaw_rate_limit=encounter.yaw_rate_limit, cruise_speed=encounter.speed,
                         verify=(mode != 'printed'),
                         # the records do not carry the printed report: no work for it (the
                         # decisions are the same either way; the replayed node reports it)
                         report_printed=False)


def planning_config(encounter, stress=NO_STRESS):
    """Return the planner's configuration for an encounter (shared by planner and avoider)."""
    if stress.yaw_accel_limit > 0.0:      # transitions the roll-limited vehicle can fly
        rate = min(PlanningConfig.kappa_rate_max, stress.yaw_accel_limit / encounter.speed ** 2)
        return PlanningConfig(kappa_max=encounter.kappa_max,
                              safety_radius=encounter.safety_radius, kappa_rate_max=rate,
                              bound_segment_rates=True)     # every segment, not only ramps
    return PlanningConfig(kappa_max=encounter.kappa_max, safety_radius=encounter.safety_radius)


#: The tracker's curvature limit sits this fraction under kappa_max: the ground speed a command
#: is scaled with changes (gusts) before the next odometry, by up to ~0.3 % per 20 ms step at
#: the evaluation's 1 m/s gusts, and the flown curvature must stay within kappa_max for a
#: replan to start G2 (issue 18).
CURVATURE_MARGIN = 0.005


def tracker_config(encounter, law='backstepping_tuned', stress=NO_STRESS):
    """
    Return the tracker's configuration for an encounter (the flight and the bound's alike).

    The command never asks for a ground curvature beyond (1 - CURVATURE_MARGIN) kappa_max
    (``curvature_limit``): the UAV then never flies beyond the planner's bound, and every
    replan can start with the curvature it flies (G2). Measured on encounters 0-99 of seed 0:
    16 of 260 replans started beyond kappa_max without it, none with it; the cross-track RMS
    went from 0.35 to 0.41 m (the tracker has no authority left beyond a kappa_max arc).
    """
    return TrackerConfig(law=law, cruise_speed=encounter.speed,
                         yaw_rate_limit=encounter.yaw_rate_limit,
                         curvature_limit=(1.0 - CURVATURE_MARGIN) * encounter.kappa_max,
                         yaw_accel_limit=stress.yaw_accel_limit)


def vehicle_model(encounter, stress=NO_STRESS):
    """Return the simulator's vehicle model for an encounter."""
    return VehicleModel(yaw_rate_limit=encounter.yaw_rate_limit,
                        yaw_accel_limit=stress.yaw_accel_limit,
                        sideslip_amplitude=encounter.sideslip_amplitude,
                        sideslip_frequency=encounter.sideslip_frequency,
                        sideslip_phase=encounter.sideslip_phase)


def direct_vo_heading(position, speed, course, preferred, positions, velocities, radii):
    """
    Pick the heading closest to ``preferred`` outside every truncated collision cone.

    Parameters
    ----------
    position : array_like, shape (2,)
        UAV position [m].
    speed : float
        UAV ground speed [m/s], > 0.
    course : float
        Current course [rad]; the candidates are course + 2 deg * j, j = -90..89.
    preferred : float
        Preferred heading [rad].
    positions, velocities : ndarray, shape (n, 2)
        Obstacles [m], [m/s].
    radii : ndarray, shape (n,)
        Protected radii R_obstacle + R_s + VO_MARGIN [m].

    Returns
    -------
    heading : float
        Chosen heading [rad].
    free : bool
        False when every candidate is in some cone (the one with the largest predicted miss
        distance, capped at its radius, is returned).
    preferred_free : bool
        True when ``preferred`` itself is outside every cone.

    Notes
    -----
    Velocity v = speed (cos h, sin h) is forbidden by obstacle i when, with p = p_i - p_u and
    w = v - v_i, the closest approach t* = p.w / |w|^2 lies in (0, VO_HORIZON] and
    |p - w t*| < R_i; inside R_i, every v with p.w > 0 is forbidden. This is the cone test of
    ``vo_avoider.cones`` (miss distance < R_i, approaching), truncated, for many headings at once.

    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    rel = pos - np.asarray(position, dtype=float)[None, :]
    h = np.concatenate([[preferred], course + np.radians(2.0) * np.arange(-90, 90)])
    wx = speed * np.cos(h)[:, None] - vel[None, :, 0]
    wy = speed * np.sin(h)[:, None] - vel[None, :, 1]
    w2 = np.maximum(wx * wx + wy * wy, 1e-12)
    pw = rel[None, :, 0] * wx + rel[None, :, 1] * wy
    t_star = pw / w2
    tc = np.clip(t_star, 0.0, VO_HORIZON)
    mx, my = rel[None, :, 0] - wx * tc, rel[None, :, 1] - wy * tc
    miss = np.hypot(mx, my)
    inside = np.hypot(rel[:, 0], rel[:, 1])[None, :] < rad[None, :]
    blocked = np.where(inside, pw > 0.0, (t_star > 0.0) & (miss < rad[None, :]))
    bad = np.any(blocked, axis=1)
    if not bad[0]:
        return float(preferred), True, True
    free = ~bad[1:]
    cand = h[1:]
    if np.any(free):
        dev = np.abs(np.arctan2(np.sin(cand - preferred), np.cos(cand - preferred)))
        dev = np.where(free, dev, np.inf)
        return float(cand[int(np.argmin(dev))]), True, False
    score = np.min(np.minimum(miss[1:] - rad[None, :], 0.0), axis=1)
    return float(cand[int(np.argmax(score))]), False, False


class _Recorder:
    """Per-run accumulators."""

    def __init__(self):
        self.max_kappa_ratio = 0.0
        self.refused_kappa_ratio = 0.0
        self.plans = 0
        self.refused = 0
        self.interrupts = 0
        self.decision_times = []
        self.step_times = []
        self.replan_times = []
        self.unverified = 0
        self.vo_active_steps = 0
        self.vo_blocked_steps = 0
        self.recoveries = 0
        self.resumes = 0
        self.max_start_jump = 0.0
        self.g1_replans = 0
        self.g1_beyond = 0
        self.max_join_jump = 0.0
        self.max_rate = 0.0
        self.interrupt_points = []
        self.decisions = []
        self.trajectory = []


def _note_plan(rec, result, kappa_max, elapsed, replan=True):
    """Account for one planner call (the planner node's publish or refusal)."""
    if replan:
        rec.replan_times.append(elapsed)
    if not result.ok:
        rec.refused += 1
        rec.refused_kappa_ratio = max(rec.refused_kappa_ratio, result.best_curvature / kappa_max)
        return
    rec.plans += 1
    kmax = float(np.max(result.plan.max_curvature))
    rec.max_rate = max(rec.max_rate, result.plan.max_curvature_rate)
    rec.max_kappa_ratio = max(rec.max_kappa_ratio, kmax / kappa_max)
    jump = result.flown_curvature_jump
    if replan and jump is not None:
        rec.max_start_jump = max(rec.max_start_jump, abs(jump))
        if not result.g2:
            rec.g1_replans += 1
            if abs(result.kappa_flown) > kappa_max + G2_TOL:
                rec.g1_beyond += 1
    joins = result.plan.curvature_jumps
    if len(joins):
        rec.max_join_jump = max(rec.max_join_jump, float(np.max(np.abs(joins))))


def obstacle_set(truth):
    """Return the avoider's ObstacleSet of true OBSTACLE_DTYPE states (finite by construction)."""
    return ObstacleSet.trusted(truth['id'], np.column_stack([truth['x'], truth['y']]),
                               np.column_stack([truth['vx'], truth['vy']]), truth['radius'])


def run_encounter(encounter, config_name, record_trajectory=False, dt=DT, stress=NO_STRESS):
    """
    Fly one encounter under one configuration and return its figures.

    Parameters
    ----------
    encounter : Encounter
        The encounter (:func:`uav_eval.encounters.generate`).
    config_name : str
        A key of :data:`CONFIGURATIONS`.
    record_trajectory : bool
        Also return the flown trajectory and the planned paths (for drawing).
    dt : float
        Step [s] of the simulator, the tracker and the avoider (the nodes' lockstep step).
    stress : Stress
        Sensor range override, feed noise and dropouts, turning obstacles (none by default).

    Returns
    -------
    dict
        Keys: ``id``, ``index``, ``kind``, ``n_obstacles``, ``config``, ``outcome`` (the
        simulator monitor's first event: 'goal_reached', 'collision', 'timeout'),
        ``collision``, ``collision_time_s`` (-1 if none), ``goal_reached`` and ``timeout``
        (of the whole flight, flown on through a collision), ``min_clearance_m`` (min over the
        whole flight and the obstacles of centre distance - (R_obstacle + R_s), sampled every
        step and at the monitor's interpolated events), ``flown_length_m``,
        ``nominal_length_m``, ``overhead`` ((flown + distance left to the goal centre) /
        nominal - 1, None unless the goal was reached), ``max_curvature_ratio``
        (max|kappa| / kappa_max over every path the planner published), ``plans``,
        ``refused_plans``, ``refused_curvature_ratio`` (largest kappa / kappa_max a refused
        plan needed, 0 if none), ``interrupts``, ``interrupt_points`` ([x, y] of each Q, or of
        the detection point for a RESUME), ``unverified_interrupts`` (paper: no
        candidate cleared; bands: RECOVERY or BEST_EFFORT), ``recoveries``, ``resumes``,
        ``cross_track_rms_m``, ``cross_track_max_m``, ``cross_track_sum_sq``,
        ``cross_track_steps``, ``decision_time_ms`` (mean wall time of the avoider calls that
        issued an interrupt, the per-step decision for direct_vo), ``decision_time_max_ms``,
        ``step_decision_time_ms`` (mean over every avoider call with an obstacle in range),
        ``replan_time_ms`` (mean of the planner's replans), ``replan_time_max_ms``,
        ``max_start_curvature_jump`` (largest |kappa(0) - kappa flown| of a replan [1/m],
        also when the G2 gate closed or the G2 design fell back to G1), ``g1_replans``
        (replans that did not start with the flown curvature), ``g1_replans_beyond_kappa_max``
        (of those, the ones flown beyond kappa_max, where no path within it can start G2),
        ``max_join_curvature_jump`` (largest curvature jump at a join of a planned path
        [1/m]), ``max_command_step`` (largest change of the yaw-rate command between two
        steps [rad/s]), ``max_yaw_accel_commanded`` (that change / dt [rad/s^2]),
        ``max_curvature_rate`` (largest sampled |d kappa / ds| of a published path [1/m^2]),
        ``run_time_s`` (CPU seconds of the run),
        ``sim_time_s``, ``steps``. With ``record_trajectory`` also ``trajectory`` (list of
        [t, x, y]), ``paths`` (list of sampled planned paths, each a list of [x, y]) and
        ``decisions`` (each bands decision: t, x, y, course and the free heading intervals
        [sense, course change low, high] [rad]).

    """
    if config_name not in CONFIGURATIONS:
        raise ValueError(f'config_name={config_name!r} is not one of {list(CONFIGURATIONS)}')
    mode, law = CONFIGURATIONS[config_name]
    enc = stress.apply(encounter)
    rec = _Recorder()
    started = time.process_time()      # CPU seconds: not inflated by a busy machine
    kmax = enc.kappa_max
    planning = planning_config(enc, stress)
    planner = Planner(planning, enc.goal)
    first = planner.plan(enc.start, enc.goal)
    if not first.ok:
        raise ValueError(f'encounter {enc.id}: the nominal path is refused: {first.message}')
    _note_plan(rec, first, kmax, 0.0, replan=False)
    paths = [first.path]
    tracker = Tracker(tracker_config(enc, law, stress), ExactPath(first.path))
    nominal_exact = tracker.path
    avoider = None
    if mode in ('printed', 'verified', 'bands'):
        avoider = Avoider(avoider_config(enc, mode, stress), planning)
    path_fresh = True       # the avoider holds the path the tracker flies
    vehicle = Vehicle(vehicle_model(enc, stress), enc.start, enc.speed, dt, enc.wind, enc.gust_std,
                      enc.gust_tau, gust_rng(enc))
    tracks = obstacle_tracks(enc, stress)
    f_rng = feed_rng(enc) if stress.noisy else None
    spec = MissionSpec(goal=(enc.goal[0], enc.goal[1]), goal_tolerance=enc.goal_tolerance,
                       safety_radius=enc.safety_radius, timeout=enc.timeout)
    # The simulator's world step (uav_sim.fleet.World, one vehicle): its monitor decides the
    # outcome (first event: collision, goal, timeout). The batch run then flies on through a
    # collision (fly_through: the obstacles are ghosts) so that the clearance and the path
    # length are those of the whole flight; a second monitor without obstacles ends the
    # flight at the goal or the timeout.
    world = World([''], [vehicle], [spec], tracks, enc.safety_radius, dt, fly_through=True)
    monitor, flight = world.monitors[0], world.flights[0]
    truth = world.truth
    xy0 = vehicle.state[:2]
    radii_all = truth['radius'] + enc.safety_radius
    min_clear = float(np.min(np.hypot(truth['x'] - xy0[0], truth['y'] - xy0[1])
                             - radii_all)) if len(tracks) else math.inf
    detection2 = enc.detection_range ** 2
    metrics = FlightMetrics()
    metrics.position(float(xy0[0]), float(xy0[1]))
    previous = None                     # (t, beta) of the odometry before (odometry_state)
    while not flight.status.finished:
        odom = vehicle.odometry()
        t = odom.t
        course, ground_speed = odom.course, odom.ground_speed
        vstate, beta = odometry_state(t, odom.x, odom.y, odom.yaw, course, ground_speed,
                                      previous)
        previous = (t, beta)
        cmd = tracker.step(vstate, t)
        omega_cmd = cmd.omega
        feed = truth if f_rng is None else measure(truth, f_rng, stress.position_std,
                                                   stress.velocity_std, stress.dropout)
        near = bool(len(tracks)) and bool(np.any(
            (truth['x'] - odom.x) ** 2 + (truth['y'] - odom.y) ** 2 <= detection2))
        if avoider is not None:
            state = UavState(t, odom.x, odom.y, course, ground_speed, odom.curvature)
            t0 = time.perf_counter()
            step = avoider.step(state, obstacle_set(feed), planner.path, path_fresh)
            elapsed = time.perf_counter() - t0
            if near:
                rec.step_times.append(elapsed)
            out = step.interrupt
            if record_trajectory and step.bands is not None:
                rec.decisions.append({
                    't': t, 'x': odom.x, 'y': odom.y, 'course': course,
                    'status': step.status.value,
                    'free': [[s_, lo, hi] for s_, lo, hi in step.bands.conflict_intervals()]})
            if out is not None:
                rec.interrupts += 1
                rec.interrupt_points.append([float(out.q[0]), float(out.q[1])])
                rec.decision_times.append(elapsed)
                if out.kind in (Kind.RECOVERY, Kind.BEST_EFFORT) or \
                        (out.kind is Kind.PAPER and mode == 'verified'
                         and not step.paper.issued.cleared):
                    rec.unverified += 1
                rec.recoveries += out.kind is Kind.RECOVERY
                rec.resumes += out.kind is Kind.RESUME
                t1 = time.perf_counter()
                result = planner.replan(out.start, out.curvature, out.via)
                _note_plan(rec, result, kmax, time.perf_counter() - t1)
                path_fresh = result.ok
                if result.ok:
                    paths.append(result.path)
                    tracker.set_path(ExactPath(result.path), vstate)
        elif mode == 'direct_vo' and near and len(feed):
            pos = np.column_stack([feed['x'], feed['y']])
            vel = np.column_stack([feed['vx'], feed['vy']])
            inr = (pos[:, 0] - odom.x) ** 2 + (pos[:, 1] - odom.y) ** 2 <= detection2
            t0 = time.perf_counter()
            look = min(tracker.s + VO_LOOKAHEAD_TIME * enc.speed, nominal_exact.length)
            px, py, _, _ = nominal_exact.evaluate_extended(look)
            preferred = math.atan2(py - odom.y, px - odom.x)
            rad = feed['radius'][inr] + enc.safety_radius + VO_MARGIN
            xy = np.array([odom.x, odom.y])
            heading, free, pref_free = direct_vo_heading(
                xy, ground_speed, course, preferred, pos[inr], vel[inr], rad)
            cur_free = pref_free or _course_free(xy, ground_speed, course, pos[inr], vel[inr],
                                                 rad)
            if not (pref_free and cur_free):
                d = math.atan2(math.sin(heading - course), math.cos(heading - course))
                omega_cmd = min(max(VO_GAIN * d, -enc.yaw_rate_limit), enc.yaw_rate_limit)
                rec.vo_active_steps += 1
                rec.vo_blocked_steps += int(not free)
            elapsed = time.perf_counter() - t0
            rec.step_times.append(elapsed)
            rec.decision_times.append(elapsed)
        if record_trajectory:
            rec.trajectory.append([t, odom.x, odom.y])
        metrics.command(t, cmd.y_e, omega_cmd, cmd.goal_reached)
        vehicle.hold(omega_cmd)
        world.advance()
        new = vehicle.odometry()
        metrics.position(new.x, new.y)
        truth = world.truth
        if len(tracks):
            min_clear = min(min_clear, float(np.min(
                np.hypot(truth['x'] - new.x, truth['y'] - new.y) - radii_all)))
    st = monitor.status
    end = flight.status
    min_clear = min(min_clear, float(st.min_clearance))
    if record_trajectory:
        rec.trajectory.append([end.t, float(vehicle.state[0]), float(vehicle.state[1])])
    reached = end.outcome == GOAL_REACHED
    flight_figures = metrics.figures(first.path.length, end.goal_distance, reached)
    cmd_step = flight_figures['max_command_step'] or 0.0

    def ms(values, fn):
        return 1e3 * float(fn(values)) if values else 0.0

    out = {
        'id': enc.id, 'index': enc.index, 'kind': enc.kind, 'n_obstacles': len(enc.obstacles),
        'config': config_name, 'outcome': st.outcome, 'collision': st.outcome == COLLISION,
        'collision_time_s': float(st.collision_t),
        'goal_reached': reached, 'timeout': end.outcome == TIMEOUT,
        'min_clearance_m': min_clear if math.isfinite(min_clear) else NO_OBSTACLE_CLEARANCE,
        'flown_length_m': flight_figures['flown_length_m'],
        'nominal_length_m': flight_figures['nominal_length_m'],
        'overhead': flight_figures['overhead'],
        'max_curvature_ratio': rec.max_kappa_ratio, 'plans': rec.plans,
        'refused_plans': rec.refused, 'refused_curvature_ratio': rec.refused_kappa_ratio,
        'interrupts': rec.interrupts, 'unverified_interrupts': rec.unverified,
        'interrupt_points': rec.interrupt_points,
        'recoveries': rec.recoveries, 'resumes': rec.resumes,
        'vo_active_steps': rec.vo_active_steps, 'vo_blocked_steps': rec.vo_blocked_steps,
        'cross_track_rms_m': flight_figures['cross_track_rms_m'] or 0.0,
        'cross_track_max_m': flight_figures['cross_track_max_m'] or 0.0,
        'cross_track_sum_sq': metrics.ye_sum_sq, 'cross_track_steps': metrics.ye_steps,
        'decision_time_ms': ms(rec.decision_times, np.mean),
        'decision_time_max_ms': ms(rec.decision_times, np.max),
        'step_decision_time_ms': ms(rec.step_times, np.mean),
        'replan_time_ms': ms(rec.replan_times, np.mean),
        'replan_time_max_ms': ms(rec.replan_times, np.max),
        'max_start_curvature_jump': rec.max_start_jump,
        'g1_replans': rec.g1_replans,
        'g1_replans_beyond_kappa_max': rec.g1_beyond,
        'max_join_curvature_jump': rec.max_join_jump,
        'max_command_step': cmd_step,
        'max_yaw_accel_commanded': cmd_step / dt,
        'max_curvature_rate': rec.max_rate,
        'sim_time_s': float(end.t), 'steps': vehicle.k,
        'run_time_s': time.process_time() - started,
    }
    if record_trajectory:
        out['trajectory'] = rec.trajectory
        out['paths'] = [p.samples(5.0)[:, 1:3].tolist() for p in paths]
        out['decisions'] = rec.decisions
    return out


def _course_free(position, speed, course, pos, vel, rad):
    _, _, free = direct_vo_heading(position, speed, course, course, pos, vel, rad)
    return free


#: Fields that hold wall-clock measurements (excluded from determinism comparisons).
TIMING_FIELDS = ('decision_time_ms', 'decision_time_max_ms', 'step_decision_time_ms',
                 'replan_time_ms', 'replan_time_max_ms', 'run_time_s')
