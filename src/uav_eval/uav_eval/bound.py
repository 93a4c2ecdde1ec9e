"""
The avoidability bound: is there a manoeuvre at the flyable rate that clears every obstacle.

An independent search, written without the avoider's code (no bands, no PH paths): from the UAV
state at first detection (the first step at which an obstacle is within the sensor range, on
the nominal flight), with full knowledge of every obstacle's motion, it looks for a witness
among two families of manoeuvres at the flyable turn rate omega = min(omega_max, kappa_max v):

- **turn-then-straight**: turn by a in one sense (every ``TURN_STEP``), then fly straight;
- **turn-turn-straight**: turn by a1 in one sense, then by a2 in the other (every
  ``TURN2_STEP`` each), then straight;

each flown in the constant wind of the encounter (the turn is a turn of the air velocity; no
gusts, no sideslip: those are the disturbances a guidance law has to absorb), until every
obstacle is behind (``HORIZON_S`` after detection, or the encounter's timeout if sooner).

The flight is sampled every ``DT`` seconds. Between samples the centre distance to obstacle j
cannot fall by more than (|v_uav| + |v_j|) DT / 2, so a witness must keep every sampled
distance at least that much above R_obstacle + R_s: a witness then *proves* the encounter
avoidable (the manoeuvre's safety circle never meets an obstacle). The bound's
collision-free rate is therefore a lower bound on what any method can achieve on the set, not
an estimate of it (an encounter avoidable only by other manoeuvres counts as unavoidable).

A roll-limited vehicle (``--yaw-accel-limit`` A, issue 18): each turn's rate is then reached
at A from the rate flown (the nominal flight up to detection is flown by that vehicle too),
the next turn ramps from the previous one's rate, and the turn ends when its heading change
is reached (no roll-out, as in the avoider's bands). Integrated numerically here (time steps
of DT / RAMP_SUBSTEPS, the rate linear over each, the heading exact at the end of each turn),
with no use of the avoider's formulas; the allowance grows by the position error of that
integration (:func:`_ramp_allowance`).
"""

from dataclasses import dataclass
import math

import numpy as np

from backstep_tracker.laws import Tracker, odometry_state
from backstep_tracker.reference import ExactPath
from uav_sim.scenario import track_positions
from uav_sim.stepper import Vehicle

#: [rad] turn amounts of the turn-then-straight family (both senses, [0, 2 pi)).
TURN_STEP = math.radians(1.0)
#: [rad] grid of each turn of the turn-turn-straight family.
TURN2_STEP = math.radians(10.0)
#: [s] sampling step of the manoeuvres.
DT = 0.05
#: [s] how long after detection a manoeuvre is checked (at most the encounter's timeout).
HORIZON_S = 60.0
#: [s] simulation step of the nominal flight up to detection (the nodes' step).
FLIGHT_DT = 0.02
#: Integration steps per sample of a ramped (roll-limited) manoeuvre.
RAMP_SUBSTEPS = 5


@dataclass(frozen=True)
class Bound:
    """
    Result of the avoidability search for one encounter.

    Attributes
    ----------
    avoidable : bool
        A witness was found (or no obstacle is ever detected).
    detection_time : float
        Time of first detection [s] (inf if never).
    family : str
        'turn_straight', 'turn_turn_straight', 'no_detection' or '' (none found).
    sense : int
        +1 anticlockwise, -1 clockwise (first turn), 0 when none.
    turn, turn2 : float
        Turn amounts of the witness [rad].
    clearance : float
        The witness's minimum sampled distance minus R_obstacle + R_s and the sampling
        allowance [m] (>= 0), or the best over every manoeuvre tried when none clears.
    evaluated : int
        Manoeuvres evaluated.
    detection : tuple or None
        (t, x, y, psi_air) the search started from.

    """

    avoidable: bool
    detection_time: float
    family: str
    sense: int
    turn: float
    turn2: float
    clearance: float
    evaluated: int
    detection: tuple = None


def detection_state(encounter, tracks, dt=FLIGHT_DT, stress=None, with_rate=False):
    """
    Fly the nominal path with the tracker until an obstacle is within the sensor range.

    Returns (t, x, y, psi_air) at the first such step, or None when none ever is (the
    nominal flight up to the goal or the timeout; gusts off). ``tracks`` are the obstacles'
    true tracks. With ``with_rate`` also the yaw rate flown there [rad/s] (a fifth value);
    ``stress`` gives the vehicle (a roll-limited one under ``yaw_accel_limit``).

    """
    from ph_planner.replan import Planner, PlanningConfig
    from uav_eval.lockstep import NO_STRESS, tracker_config, vehicle_model
    stress = NO_STRESS if stress is None else stress

    enc = encounter
    planner = Planner(PlanningConfig(kappa_max=enc.kappa_max, safety_radius=enc.safety_radius),
                      enc.goal)
    first = planner.plan(enc.start, enc.goal)
    if not first.ok:
        raise ValueError(f'encounter {enc.id}: the nominal path is refused: {first.message}')
    tracker = Tracker(tracker_config(enc, stress=stress), ExactPath(first.path))
    vehicle = Vehicle(vehicle_model(enc, stress), enc.start, enc.speed, dt, enc.wind)
    r2 = enc.detection_range ** 2
    goal = np.array(enc.goal[:2])
    steps = np.arange(0.0, enc.timeout + dt, dt)
    paths = [track_positions(tr, steps) for tr in tracks]
    previous = None                   # (t, beta) of the odometry before (odometry_state)
    while vehicle.t <= enc.timeout:
        o = vehicle.odometry()
        k = min(vehicle.k, steps.size - 1)
        obs = np.array([p[k] for p in paths]).reshape(-1, 2)
        if np.any((obs[:, 0] - o.x) ** 2 + (obs[:, 1] - o.y) ** 2 <= r2):
            out = (o.t, o.x, o.y, float(vehicle.state[2]))
            return out + (float(vehicle.state[3]),) if with_rate else out
        if math.hypot(o.x - goal[0], o.y - goal[1]) <= enc.goal_tolerance:
            return None
        state, beta = odometry_state(o.t, o.x, o.y, o.yaw, o.course, o.ground_speed, previous)
        previous = (o.t, beta)
        cmd = tracker.step(state, o.t)
        vehicle.step(cmd.omega)
    return None


def _clearances(x, y, obstacles, required):
    """Min over samples and obstacles of distance - required; x, y (m, k), obstacles (k, 2)."""
    best = np.full(x.shape[0], np.inf)
    for j, o in enumerate(obstacles):
        d = np.sqrt((x - o[:, 0]) ** 2 + (y - o[:, 1]) ** 2).min(axis=1) - required[j]
        np.minimum(best, d, out=best)
    return best


def _fly(x0, y0, psi0, v, wind, rate, turns, t):
    """
    Positions (m, k) of manoeuvres: successive turns (m, p) of signed amounts, then straight.

    ``turns[:, i]`` is the signed heading change of turn i [rad] (its sign is its sense);
    sampled at times ``t`` (k,) after the start.

    """
    m = turns.shape[0]
    x = np.full((m, t.size), float(x0))
    y = np.full((m, t.size), float(y0))
    psi = np.full(m, float(psi0))
    start = np.zeros(m)
    px, py = np.full(m, float(x0)), np.full(m, float(y0))
    tt = t[None, :]
    for i in range(turns.shape[1]):
        a = turns[:, i]
        dur = np.abs(a) / rate
        sense = np.where(a >= 0.0, 1.0, -1.0)
        tau = np.clip(tt - start[:, None], 0.0, dur[:, None])          # time into this turn
        h = psi[:, None] + sense[:, None] * rate * tau
        rx = (v / rate) * sense[:, None] * (np.sin(h) - np.sin(psi)[:, None])
        ry = (v / rate) * sense[:, None] * (np.cos(psi)[:, None] - np.cos(h))
        active = tt >= start[:, None]
        x = np.where(active, px[:, None] + rx + wind[0] * tau, x)
        y = np.where(active, py[:, None] + ry + wind[1] * tau, y)
        end = psi + sense * rate * dur
        px = px + (v / rate) * sense * (np.sin(end) - np.sin(psi)) + wind[0] * dur
        py = py + (v / rate) * sense * (np.cos(psi) - np.cos(end)) + wind[1] * dur
        psi, start = end, start + dur
    tau = np.maximum(tt - start[:, None], 0.0)
    straight = tt >= start[:, None]
    gx = v * np.cos(psi) + wind[0]
    gy = v * np.sin(psi) + wind[1]
    x = np.where(straight, px[:, None] + gx[:, None] * tau, x)
    y = np.where(straight, py[:, None] + gy[:, None] * tau, y)
    return x, y


def _fly_ramped(x0, y0, psi0, omega0, v, wind, rate, accel, turns, t):
    """
    Like :func:`_fly`, for a vehicle whose turn rate moves at most ``accel`` per second.

    Each turn i ramps the rate towards sense_i * ``rate`` (from the rate flown, ``omega0`` for
    the first) and ends when its heading change reaches |turns[:, i]|; then straight. Steps of
    DT / RAMP_SUBSTEPS: the rate is linear over a step, so the heading is exact; the step that
    completes a turn is cut there (the heading is set to the turn's end exactly and the rest of
    the step is flown on). Positions by the trapezoidal rule (see :func:`_ramp_allowance`).
    """
    m, n_turns = turns.shape
    h = float(t[1] - t[0]) / RAMP_SUBSTEPS if t.size > 1 else DT / RAMP_SUBSTEPS
    x = np.empty((m, t.size))
    y = np.empty((m, t.size))
    px, py = np.full(m, float(x0)), np.full(m, float(y0))
    psi = np.full(m, float(psi0))
    omega = np.full(m, float(omega0))
    phase = np.zeros(m, dtype=int)                   # turn index; n_turns = straight
    done = np.zeros(m)                               # heading change of the current turn
    x[:, 0], y[:, 0] = px, py
    rows = np.arange(m)
    for j in range(1, t.size):
        for _ in range(RAMP_SUBSTEPS):
            turning = phase < n_turns
            amount = np.abs(turns[rows, np.minimum(phase, n_turns - 1)])
            sense = np.where(turns[rows, np.minimum(phase, n_turns - 1)] >= 0.0, 1.0, -1.0)
            target = np.where(turning, sense * rate, 0.0)
            new = np.where(turning, omega + np.clip(target - omega, -accel * h, accel * h), 0.0)
            dpsi = 0.5 * (omega + new) * h
            d_done = sense * dpsi
            ends = turning & (done + d_done >= amount)
            # heading exactly at the turn's end where it ends in this step
            dpsi = np.where(ends, sense * (amount - done), np.where(turning, dpsi, 0.0))
            psi_new = psi + dpsi
            px = px + 0.5 * h * v * (np.cos(psi) + np.cos(psi_new)) + wind[0] * h
            py = py + 0.5 * h * v * (np.sin(psi) + np.sin(psi_new)) + wind[1] * h
            psi = psi_new
            done = np.where(ends, 0.0, np.where(turning, done + d_done, done))
            omega = np.where(turning & ~ends, new, np.where(ends, new, 0.0))
            phase = phase + ends
            omega = np.where(phase >= n_turns, 0.0, omega)
        x[:, j], y[:, j] = px, py
    return x, y


def _ramp_allowance(v, rate, omega0, accel, horizon, h):
    """
    Bound [m] of the position error of :func:`_fly_ramped` over ``horizon``.

    The trapezoidal rule on v (cos psi, sin psi) errs by at most h^3 max|d2/dt2| / 12 per
    step, and |d2/dt2 (v e^{i psi})| <= v (omega^2 + |omega'|) <= v (w^2 + accel) with
    w = max(rate, |omega0|); a cut step errs at most as much again (v w h^2 / 2 for the
    heading held over its rest). Summed over the steps of the horizon, and the turns' cuts.
    """
    w = max(rate, abs(omega0))
    steps = horizon / h
    return steps * h ** 3 * v * (w * w + accel) / 12.0 + 2.0 * v * w * h * h


def avoidability(encounter, detection=None, chunk=400, tracks=None, accel=0.0):
    """
    Search for a manoeuvre that keeps every safety circle clear (module docstring).

    Parameters
    ----------
    encounter : Encounter
        The encounter (its obstacles, wind, limits and sensor range).
    detection : tuple, optional
        (t, x, y, psi_air) at first detection; default :func:`detection_state`.
    chunk : int
        Manoeuvres evaluated per numpy pass.
    tracks : list of ObstacleTrack, optional
        The obstacles' true tracks (default: their constant velocities).
    accel : float
        Yaw-acceleration limit of a roll-limited vehicle [rad/s^2] (0: instant turn entry);
        ``detection`` then has the yaw rate flown as a fifth value.

    Returns
    -------
    Bound

    """
    enc = encounter
    if tracks is None:
        from uav_eval.lockstep import obstacle_tracks
        tracks = obstacle_tracks(enc)
    det = detection_state(enc, tracks) if detection is None else detection
    if det is None:
        return Bound(True, math.inf, 'no_detection', 0, 0.0, 0.0, math.inf, 0)
    t0, x0, y0, psi0 = det[:4]
    omega0 = float(det[4]) if len(det) > 4 else 0.0
    v = float(enc.speed)
    rate = min(enc.yaw_rate_limit, enc.kappa_max * v)
    wind = np.array(enc.wind, dtype=float)
    horizon = max(min(HORIZON_S, enc.timeout - t0), DT)
    t = np.arange(0.0, horizon + DT / 2.0, DT)
    obstacles = [track_positions(tr, t0 + t) for tr in tracks]
    speed_o = np.array([np.max(np.hypot(*np.diff(o, axis=0).T)) / DT if len(o) > 1 else 0.0
                        for o in obstacles])
    allowance = (v + float(np.hypot(*wind)) + speed_o) * DT / 2.0
    if accel > 0.0:
        allowance = allowance + _ramp_allowance(v, rate, omega0, accel, horizon,
                                                DT / RAMP_SUBSTEPS)
    required = np.array([tr.radius for tr in tracks]) + enc.safety_radius + allowance
    amounts = np.arange(0.0, 2.0 * math.pi, TURN_STEP)
    single = np.concatenate([amounts, -amounts[1:]])[:, None]
    grid = np.arange(TURN2_STEP, 2.0 * math.pi, TURN2_STEP)
    a1, a2 = np.meshgrid(grid, grid, indexing='ij')
    first, second = a1.ravel(), a2.ravel()
    double = np.concatenate([np.stack([first, -second], axis=1),
                             np.stack([-first, second], axis=1)])
    best, evaluated = -math.inf, 0
    for family, turns_all in (('turn_straight', single), ('turn_turn_straight', double)):
        for a in range(0, turns_all.shape[0], chunk):
            turns = turns_all[a:a + chunk]
            if accel > 0.0:
                x, y = _fly_ramped(x0, y0, psi0, omega0, v, wind, rate, accel, turns, t)
            else:
                x, y = _fly(x0, y0, psi0, v, wind, rate, turns, t)
            c = _clearances(x, y, obstacles, required)
            evaluated += turns.shape[0]
            i = int(np.argmax(c))
            if c[i] >= 0.0:
                second_turn = abs(float(turns[i, 1])) if turns.shape[1] > 1 else 0.0
                return Bound(True, t0, family, 1 if turns[i, 0] >= 0 else -1,
                             abs(float(turns[i, 0])), second_turn, float(c[i]), evaluated,
                             det)
            best = max(best, float(c[i]))
    return Bound(False, t0, '', 0, 0.0, 0.0, best, evaluated, det)


def bound_record(encounter, stress=None):
    """Return the evaluation record of configuration ``bound`` for one encounter."""
    import time

    from uav_eval.lockstep import NO_STRESS, obstacle_tracks
    stress = NO_STRESS if stress is None else stress
    enc = stress.apply(encounter)
    t0 = time.process_time()
    tracks = obstacle_tracks(enc, stress)
    if stress.yaw_accel_limit > 0.0:      # the roll-limited vehicle's own bound
        det = detection_state(enc, tracks, stress=stress, with_rate=True)
        b = avoidability(enc, detection=det, tracks=tracks, accel=stress.yaw_accel_limit)
    else:
        b = avoidability(enc, tracks=tracks)
    elapsed = time.process_time() - t0
    return {'id': encounter.id, 'index': encounter.index, 'kind': encounter.kind,
            'n_obstacles': len(encounter.obstacles), 'config': 'bound',
            'outcome': 'avoidable' if b.avoidable else 'unavoidable',
            'collision': not b.avoidable, 'avoidable': b.avoidable,
            'bound_family': b.family, 'bound_sense': b.sense,
            'bound_turn_deg': math.degrees(b.turn), 'bound_turn2_deg': math.degrees(b.turn2),
            'bound_clearance_m': b.clearance if math.isfinite(b.clearance) else 1e9,
            'detection_time_s': b.detection_time if math.isfinite(b.detection_time) else -1.0,
            'bound_evaluated': b.evaluated, 'run_time_s': elapsed}
