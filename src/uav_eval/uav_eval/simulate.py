"""
Batch simulator of one encounter under one configuration: the nodes' cores in one process.

One run is the lockstep loop of the four nodes (docs/orchestrator.md), without DDS:

1. the planner's first plan: ``plan_path([start, goal], kappa_max)``;
2. every step k (dt = 0.02 s, the simulator's default): the true obstacle states at t_k and
   the odometry the simulator would publish (position, body heading psi - beta, ground speed,
   yaw rate omega; the tracker's course = ground course);
3. the tracker's command (``backstep_tracker.laws.Tracker.step``) on the path it holds;
4. the avoider (``vo_avoider.threats.ThreatTracker.step``, called as ``avoider_node._decide``
   calls it: R_i = R_obstacle + R_s, goal = end of the path held, kappa_start = omega / v, the
   path and "fresh" flag, the UAV's arc length on it by ``locate_on_path``). On an issued
   interrupt point the planner replans (pose at t_k, Q, goal) with ``plan_path`` (G2 start
   unless |kappa| >= kappa_max, as ``planner_node._on_interrupt``); an infeasible plan is
   refused and the last path kept, as the node does. The tracker takes the new path after the
   command of step k (``Tracker.set_path(path, state_k)``), so the command of step k + 1 flies it;
5. ``uav_sim.dynamics.rk4_step`` with the held command, the wind + gust of the step, the
   sideslip; the obstacles move; ``uav_sim.obstacles.MissionMonitor`` decides collision
   (centre distance < R_obstacle + R_s), goal (within the tolerance) and timeout.

Configurations (:data:`CONFIGURATIONS`): ``no_avoidance``; ``paper_printed`` (printed method of
section 2.3, ``verify=False``); ``paper_verified`` (the avoider's defaults, with the space-time
verification); ``direct_vo`` (velocity-obstacle baseline, :func:`direct_vo_heading`, no PH
replan); ``paper_verified/<law>`` for each law of ``backstep_tracker.config.LAWS`` other than
the default ``backstepping_tuned`` (``paper_verified`` *is* ``paper_verified/backstepping_tuned``).

The only difference from the nodes' arithmetic: the paths are :class:`FastPHPath` (the same
PH path, scalar evaluation in floats; equal to rounding). Wall times (decision, replanning) are
measured with ``time.perf_counter`` and are the only fields that differ between two runs.
"""

import math
import time

import numpy as np

from backstep_tracker.config import LAWS, TrackerConfig
from backstep_tracker.laws import Tracker, VehicleState
from backstep_tracker.paths import ExactPath
from ph_planner.design import InfeasibleCurvatureError
from ph_planner.path import plan_path
from uav_eval.encounters import gust_rng
from uav_eval.fastpath import FastPHPath
from uav_sim.disturbances import gust_initial, gust_step, sideslip
from uav_sim.dynamics import VehicleModel, initial_state, rk4_step
from uav_sim.obstacles import (
    COLLISION,
    GOAL_REACHED,
    TIMEOUT,
    MissionMonitor,
    MissionSpec,
    constant_velocity,
    obstacle_states,
)
from vo_avoider.config import AvoiderConfig
from vo_avoider.threats import ThreatTracker, in_range, locate_on_path

DT = 0.02
#: min_clearance_m reported for an encounter without obstacles (never generated) [m].
NO_OBSTACLE_CLEARANCE = 1e9
DEFAULT_LAW = 'backstepping_tuned'
#: Planner eps box relative to the chord (ph_planner config defaults eps_min/max_ratio).
EPS_RATIO = (0.1, 3.0)

AVOIDANCE_MODES = ('none', 'printed', 'verified', 'direct_vo')


def _configurations():
    out = {'no_avoidance': ('none', DEFAULT_LAW), 'paper_printed': ('printed', DEFAULT_LAW),
           'paper_verified': ('verified', DEFAULT_LAW), 'direct_vo': ('direct_vo', DEFAULT_LAW)}
    for law in LAWS:
        if law != DEFAULT_LAW:
            out[f'paper_verified/{law}'] = ('verified', law)
    return out


#: name -> (avoidance mode, tracking law).
CONFIGURATIONS = _configurations()
#: Run when --configs is not given: the four avoidance configurations (the law variants cost
#: as much as paper_verified each; run them with --configs all, see docs/evaluation.md).
DEFAULT_CONFIGS = ('no_avoidance', 'paper_printed', 'paper_verified', 'direct_vo')

# direct_vo settings (documented in docs/evaluation.md).
VO_HEADINGS = 180          # candidate headings, every 2 deg
VO_HORIZON = 20.0          # truncation of the velocity obstacle [s]
VO_MARGIN = 5.0            # extra radius, = AvoiderConfig.clearance_margin [m]
VO_GAIN = 2.0              # heading gain, omega = k wrap(h* - course) [1/s]
VO_LOOKAHEAD_TIME = 2.0    # preferred heading: towards the nominal path point v * 2 s ahead


def parse_configs(text):
    """Return the configuration names of a comma-separated list ('all' = every one)."""
    if text is None or text == 'all':
        return tuple(CONFIGURATIONS)
    names = tuple(n.strip() for n in str(text).split(',') if n.strip())
    bad = [n for n in names if n not in CONFIGURATIONS]
    if bad or not names:
        raise ValueError(f'configs={text!r}: unknown {bad}; expected a comma-separated subset '
                         f'of {list(CONFIGURATIONS)}')
    return names


def avoider_config(encounter, verify):
    """Return the avoider's configuration for an encounter (node defaults otherwise)."""
    return AvoiderConfig(detection_range=encounter.detection_range,
                         safety_radius=encounter.safety_radius, kappa_max=encounter.kappa_max,
                         speed=encounter.speed, verify=verify)


def vehicle_model(encounter):
    """Return the simulator's vehicle model for an encounter."""
    return VehicleModel(yaw_rate_limit=encounter.yaw_rate_limit,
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


def locate(path, point, spacing=1.0):
    """
    Return the arc length [m] of the point of ``path`` nearest to ``point``, fast.

    Same coarse step as ``vo_avoider.threats.locate_on_path`` (samples every ``spacing``,
    the nearest one, its two neighbours as the bracket), refined by Newton on
    f(s) = (p(s) - q) . t(s) inside the bracket instead of golden section: the two agree to
    1e-5 m (tests/uav_eval/test_eval_sim.py); where f' < 0.1 (near a centre of curvature)
    the original is called.
    """
    samples = path.sample(spacing)
    d = np.hypot(samples[:, 1] - point[0], samples[:, 2] - point[1])
    i = int(np.argmin(d))
    lo = float(samples[max(i - 1, 0), 0])
    hi = float(samples[min(i + 1, len(samples) - 1), 0])
    s = float(samples[i, 0])
    for _ in range(20):
        x, y, h, c = path.evaluate(s)
        dx, dy = x - point[0], y - point[1]
        ch, sh = math.cos(h), math.sin(h)
        f = dx * ch + dy * sh
        fp = 1.0 + c * (-dx * sh + dy * ch)
        if fp < 0.1:
            return locate_on_path(path, point, spacing)
        s_new = min(max(s - f / fp, lo), hi)
        if abs(s_new - s) < 1e-10:
            return s_new
        s = s_new
    return s


class _Recorder:
    """Per-run accumulators."""

    def __init__(self):
        self.ye2_sum = 0.0
        self.ye_n = 0
        self.ye_max = 0.0
        self.flown = 0.0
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
        self.trajectory = []


def _plan(rec, poses, kappa_max, kappa_start=None):
    t0 = time.perf_counter()
    try:
        plan = plan_path(np.asarray(poses, dtype=float), kappa_max, kappa_start=kappa_start,
                         eps_ratio=EPS_RATIO)
    except InfeasibleCurvatureError as err:
        rec.replan_times.append(time.perf_counter() - t0)
        rec.refused += 1
        rec.refused_kappa_ratio = max(rec.refused_kappa_ratio, err.best_curvature / kappa_max)
        return None
    except ValueError:
        rec.replan_times.append(time.perf_counter() - t0)
        rec.refused += 1
        return None
    rec.replan_times.append(time.perf_counter() - t0)
    rec.plans += 1
    kmax = float(np.max(plan.max_curvature))
    rec.max_kappa_ratio = max(rec.max_kappa_ratio, kmax / kappa_max)
    return FastPHPath(plan.path)


def run_encounter(encounter, config_name, record_trajectory=False, dt=DT):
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
        plan needed, 0 if none), ``interrupts``, ``unverified_interrupts``,
        ``cross_track_rms_m``, ``cross_track_max_m``, ``cross_track_sum_sq``,
        ``cross_track_steps``, ``decision_time_ms`` (mean wall time of the avoider calls that
        issued an interrupt, the per-step decision for direct_vo), ``decision_time_max_ms``,
        ``step_decision_time_ms`` (mean over every avoider call), ``replan_time_ms`` (mean of
        the replanning plan_path calls), ``replan_time_max_ms``, ``sim_time_s``, ``steps``.
        With ``record_trajectory`` also ``trajectory`` (list of [t, x, y]) and ``paths``
        (list of sampled planned paths, each a list of [x, y]).

    """
    if config_name not in CONFIGURATIONS:
        raise ValueError(f'config_name={config_name!r} is not one of {list(CONFIGURATIONS)}')
    mode, law = CONFIGURATIONS[config_name]
    enc = encounter
    rec = _Recorder()
    model = vehicle_model(enc)
    g_rng = gust_rng(enc)
    tracks = [constant_velocity(i, o.position, o.velocity, o.radius)
              for i, o in enumerate(enc.obstacles)]
    ids = np.arange(len(tracks))
    kmax = enc.kappa_max
    nominal = _plan(rec, [enc.start, enc.goal], kmax)
    if nominal is None:
        raise ValueError(f'encounter {enc.id}: the nominal path is infeasible')
    rec.replan_times.clear()
    paths = [nominal]
    goal = np.array(enc.goal, dtype=float)
    tcfg = TrackerConfig(law=law, speed=enc.speed, omega_max=enc.yaw_rate_limit)
    tracker = Tracker(tcfg, ExactPath(nominal))
    nominal_exact = tracker.path
    cur_path = nominal
    path_fresh = True       # the avoider has received the nominal path
    threats = None
    if mode in ('printed', 'verified'):
        threats = ThreatTracker(avoider_config(enc, verify=(mode == 'verified')))
    acfg = avoider_config(enc, verify=True)
    state = initial_state(enc.start[0], enc.start[1], enc.start[2])
    gust = gust_initial((2,), enc.gust_std, g_rng)
    wind0 = np.array(enc.wind, dtype=float)
    spec = MissionSpec(goal=(enc.goal[0], enc.goal[1]), goal_tolerance=enc.goal_tolerance,
                       safety_radius=enc.safety_radius, timeout=enc.timeout)
    truth = obstacle_states(tracks, 0.0)
    # The simulator's monitor decides the outcome (first event: collision, goal, timeout).
    # The batch run then flies on through a collision (the obstacles are ghosts) so that the
    # clearance and the path length are those of the whole flight; a second monitor without
    # obstacles ends the flight at the goal or the timeout.
    monitor = MissionMonitor(spec, 0.0, state[:2], truth)
    flight = MissionMonitor(spec, 0.0, state[:2], truth[:0])
    radii_all = truth['radius'] + enc.safety_radius
    min_clear = float(np.min(np.hypot(truth['x'] - state[0], truth['y'] - state[1])
                             - radii_all)) if len(tracks) else math.inf
    v_air = enc.speed
    k = 0
    while not flight.status.finished:
        t = k * dt
        wind = wind0 + gust
        psi = float(state[2])
        gvx, gvy = v_air * math.cos(psi) + wind[0], v_air * math.sin(psi) + wind[1]
        course, ground_speed = math.atan2(gvy, gvx), math.hypot(gvx, gvy)
        beta, _ = sideslip(t, model.sideslip_amplitude, model.sideslip_frequency,
                           model.sideslip_phase)
        yaw = psi - float(beta)
        omega_now = float(state[3])
        vstate = VehicleState(float(state[0]), float(state[1]), course, ground_speed, 0.0)
        cmd = tracker.step(vstate, t)
        omega_cmd = cmd.omega
        if not cmd.goal_reached:
            rec.ye2_sum += cmd.y_e * cmd.y_e
            rec.ye_n += 1
            rec.ye_max = max(rec.ye_max, abs(cmd.y_e))
        pos = np.column_stack([truth['x'], truth['y']])
        vel = np.column_stack([truth['vx'], truth['vy']])
        if threats is not None:
            speed = ground_speed if ground_speed >= acfg.min_speed else acfg.speed
            near = in_range(state[:2], pos, enc.detection_range)
            if np.any(near) or threats.active is not None:
                rad = truth['radius'] + enc.safety_radius
                path_s = 0.0
                if threats.active is not None and path_fresh:
                    path_s = locate(cur_path, (float(state[0]), float(state[1])))
                t0 = time.perf_counter()
                step = threats.step(t, (float(state[0]), float(state[1]), yaw), speed, ids,
                                    pos, vel, rad, goal=cur_path.end_pose(),
                                    kappa_start=omega_now / speed, path=cur_path,
                                    path_time=math.inf if path_fresh else -math.inf,
                                    path_s=path_s)
                elapsed = time.perf_counter() - t0
                rec.step_times.append(elapsed)
                if step.issued is not None:
                    rec.interrupts += 1
                    rec.decision_times.append(elapsed)
                    if mode == 'verified' and not step.issued.cleared:
                        rec.unverified += 1
                    path_fresh = False
                    q = step.issued
                    ks = omega_now / ground_speed if ground_speed > 1e-6 else 0.0
                    if abs(ks) >= kmax:
                        ks = None
                    new = _plan(rec, [(float(state[0]), float(state[1]), yaw),
                                      (q.q[0], q.q[1], q.q_heading), goal], kmax, ks)
                    if new is not None:
                        cur_path = new
                        paths.append(new)
                        tracker.set_path(ExactPath(new), vstate)
                        path_fresh = True
        elif mode == 'direct_vo':
            near = in_range(state[:2], pos, enc.detection_range)
            if np.any(near):
                t0 = time.perf_counter()
                look = min(tracker.s + VO_LOOKAHEAD_TIME * enc.speed, nominal_exact.length)
                px, py, _, _ = nominal_exact.evaluate_extended(look)
                preferred = math.atan2(py - state[1], px - state[0])
                rad = truth['radius'][near] + enc.safety_radius + VO_MARGIN
                heading, free, pref_free = direct_vo_heading(
                    state[:2], ground_speed, course, preferred, pos[near], vel[near], rad)
                cur_free = pref_free or _course_free(state[:2], ground_speed, course,
                                                     pos[near], vel[near], rad)
                if not (pref_free and cur_free):
                    d = math.atan2(math.sin(heading - course), math.cos(heading - course))
                    omega_cmd = min(max(VO_GAIN * d, -enc.yaw_rate_limit),
                                    enc.yaw_rate_limit)
                    rec.vo_active_steps += 1
                    rec.vo_blocked_steps += int(not free)
                elapsed = time.perf_counter() - t0
                rec.step_times.append(elapsed)
                rec.decision_times.append(elapsed)
        if record_trajectory:
            rec.trajectory.append([t, float(state[0]), float(state[1])])
        new_state = rk4_step(t, state, dt, omega_cmd, v_air, wind, model)
        gust = gust_step(gust, dt, enc.gust_std, enc.gust_tau, g_rng)
        rec.flown += math.hypot(new_state[0] - state[0], new_state[1] - state[1])
        state = new_state
        k += 1
        truth = obstacle_states(tracks, k * dt)
        monitor.update(k * dt, state[:2], truth)
        flight.update(k * dt, state[:2], truth[:0])
        if len(tracks):
            min_clear = min(min_clear, float(np.min(
                np.hypot(truth['x'] - state[0], truth['y'] - state[1]) - radii_all)))
    st = monitor.status
    end = flight.status
    min_clear = min(min_clear, float(st.min_clearance))
    if record_trajectory:
        rec.trajectory.append([end.t, float(state[0]), float(state[1])])
    rms = math.sqrt(rec.ye2_sum / rec.ye_n) if rec.ye_n else 0.0
    reached = end.outcome == GOAL_REACHED

    def ms(values, fn):
        return 1e3 * float(fn(values)) if values else 0.0

    out = {
        'id': enc.id, 'index': enc.index, 'kind': enc.kind, 'n_obstacles': len(enc.obstacles),
        'config': config_name, 'outcome': st.outcome, 'collision': st.outcome == COLLISION,
        'collision_time_s': float(st.collision_t),
        'goal_reached': reached, 'timeout': end.outcome == TIMEOUT,
        'min_clearance_m': min_clear if math.isfinite(min_clear) else NO_OBSTACLE_CLEARANCE,
        'flown_length_m': rec.flown, 'nominal_length_m': enc.nominal_length,
        'overhead': (rec.flown + end.goal_distance) / enc.nominal_length - 1.0 if reached
        else None,
        'max_curvature_ratio': rec.max_kappa_ratio, 'plans': rec.plans,
        'refused_plans': rec.refused, 'refused_curvature_ratio': rec.refused_kappa_ratio,
        'interrupts': rec.interrupts, 'unverified_interrupts': rec.unverified,
        'vo_active_steps': rec.vo_active_steps, 'vo_blocked_steps': rec.vo_blocked_steps,
        'cross_track_rms_m': rms, 'cross_track_max_m': rec.ye_max,
        'cross_track_sum_sq': rec.ye2_sum, 'cross_track_steps': rec.ye_n,
        'decision_time_ms': ms(rec.decision_times, np.mean),
        'decision_time_max_ms': ms(rec.decision_times, np.max),
        'step_decision_time_ms': ms(rec.step_times, np.mean),
        'replan_time_ms': ms(rec.replan_times, np.mean),
        'replan_time_max_ms': ms(rec.replan_times, np.max),
        'sim_time_s': float(end.t), 'steps': k,
    }
    if record_trajectory:
        out['trajectory'] = rec.trajectory
        out['paths'] = [p.sample(5.0)[:, 1:3].tolist() for p in paths]
    return out


def _course_free(position, speed, course, pos, vel, rad):
    _, _, free = direct_vo_heading(position, speed, course, course, pos, vel, rad)
    return free


#: Fields that hold wall-clock measurements (excluded from determinism comparisons).
TIMING_FIELDS = ('decision_time_ms', 'decision_time_max_ms', 'step_decision_time_ms',
                 'replan_time_ms', 'replan_time_max_ms')
