"""
Seeded encounter generator: start and goal, speed, moving obstacles on a collision course, wind.

Encounter ``(seed, index)`` is drawn from its own generator,
``np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))``, so it is
reproducible on its own, whatever else is generated, in any order and on any worker.

Distributions (all uniform unless said; v is the UAV speed, R_s = 5 m):

========================  ==================================================================
start                     x, y in [-200, 200] m, heading in [-pi, pi)
goal                      distance in [600, 1000] m at bearing heading + [-30, 30] deg;
                          goal heading = bearing + [-30, 30] deg; redrawn (at most 20 times)
                          while the nominal PH path needs more than kappa_max
speed v                   [35, 50] m/s (omega_max = 0.5 rad/s turns at kappa <= 0.01 1/m)
kappa_max                 0.01 1/m (docs/vo_avoider.md, section 5)
sensor range r            [200, 400] m (a few seconds of warning at closing speeds
                          up to 100 m/s; the paper's 100 m leaves ~1 s head-on)
obstacles                 1 to 5 (equally likely); the first one's kind labels the encounter
                          (kinds equally likely); the others' kinds are drawn the same way
obstacle radius           [10, 25] m
collision time t_c        first obstacle in [0.45, 0.75] T, others in [0.3, 0.85] T, with
                          T = nominal path length / v
miss offset               [-0.5, 0.5] (R_obstacle + R_s), normal to the nominal heading at t_c
head_on                   course h(t_c) + pi + N(0, 10 deg), speed [0.4, 1.0] v
crossing                  course h(t_c) +- [45, 135] deg, speed [0.3, 1.0] v
overtaking                course h(t_c) + N(0, 10 deg), speed [0.2, 0.5] v (the UAV overtakes)
faster                    course h(t_c) + N(0, 10 deg), speed [1.3, 1.8] v (from behind)
wind                      constant, speed [0, 5] m/s, direction [-pi, pi); gusts sigma
                          [0, 1] m/s per axis, tau 2 s (Gauss-Markov, uav_sim.disturbances)
sideslip                  beta(t) = A sin(2 pi f t + phi): A in [0, 0.05] rad, f in [0, 0.2]
                          Hz, phi in [-pi, pi)
========================  ==================================================================

Each obstacle moves at a constant velocity and sits, at t_c, on the nominal path point flown at
t_c (plus the miss offset), so without avoidance the UAV meets it up to the disturbances.
Obstacles that would start inside R_i + 10 m of the UAV are redrawn (at most 20 times).
"""

from dataclasses import dataclass
import math

import numpy as np

from ph_planner.design import InfeasibleCurvatureError
from ph_planner.path import plan_path
from uav_common.angles import wrap_angle

KINDS = ('head_on', 'crossing', 'overtaking', 'faster')
SAFETY_RADIUS = 5.0
KAPPA_MAX = 0.01
YAW_RATE_LIMIT = 0.5
GOAL_TOLERANCE = 10.0
MAX_REDRAWS = 20


@dataclass(frozen=True)
class Obstacle:
    """
    One constant-velocity circular obstacle.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    position : tuple of float
        Centre at t = 0 [m].
    velocity : tuple of float
        Velocity [m/s].
    radius : float
        R_obstacle [m] (without R_s).
    collision_time : float
        Time at which it sits on the nominal path [s].

    """

    kind: str
    position: tuple
    velocity: tuple
    radius: float
    collision_time: float


@dataclass(frozen=True)
class Encounter:
    """
    One Monte Carlo encounter; everything a run needs, plain floats and tuples.

    Attributes
    ----------
    seed, index : int
        The encounter ID.
    kind : str
        Kind of the first obstacle (the label).
    start, goal : tuple of float
        (x [m], y [m], heading [rad]).
    speed : float
        UAV air speed [m/s].
    kappa_max, yaw_rate_limit : float
        Curvature bound [1/m] and yaw-rate limit [rad/s].
    detection_range, safety_radius, goal_tolerance : float
        r, R_s, goal radius [m].
    obstacles : tuple of Obstacle
    wind : tuple of float
        Constant wind [m/s].
    gust_std, gust_tau : float
        Gust sigma [m/s] and correlation time [s].
    sideslip_amplitude, sideslip_frequency, sideslip_phase : float
        [rad], [Hz], [rad].
    nominal_length : float
        Length of the nominal PH path [m].
    timeout : float
        Simulated timeout [s]: 2 T + 20 s.

    """

    seed: int
    index: int
    kind: str
    start: tuple
    goal: tuple
    speed: float
    kappa_max: float
    yaw_rate_limit: float
    detection_range: float
    safety_radius: float
    goal_tolerance: float
    obstacles: tuple
    wind: tuple
    gust_std: float
    gust_tau: float
    sideslip_amplitude: float
    sideslip_frequency: float
    sideslip_phase: float
    nominal_length: float
    timeout: float

    @property
    def id(self):
        """The encounter ID string 'seed:index'."""
        return f'{self.seed}:{self.index}'


def encounter_rng(seed, index):
    """Return the generator of encounter (seed, index) (SeedSequence spawn key (index,))."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))


def parse_id(text):
    """Return (seed, index) of an encounter ID 'seed:index'."""
    try:
        seed, index = (int(p) for p in str(text).split(':'))
    except ValueError:
        raise ValueError(f"encounter ID must be 'seed:index' (two integers), got {text!r}") \
            from None
    if seed < 0 or index < 0:
        raise ValueError(f'encounter ID {text!r}: seed and index must be >= 0')
    return seed, index


def _obstacle(rng, kind, path, speed, t_c, start_xy):
    x, y, h, _ = (float(v) for v in path.evaluate(min(t_c * speed, path.length)))
    radius = float(rng.uniform(10.0, 25.0))
    if kind == 'head_on':
        course, v_o = h + math.pi + rng.normal(0.0, math.radians(10.0)), rng.uniform(0.4, 1.0)
    elif kind == 'crossing':
        side = 1.0 if rng.random() < 0.5 else -1.0
        course = h + side * rng.uniform(math.radians(45.0), math.radians(135.0))
        v_o = rng.uniform(0.3, 1.0)
    elif kind == 'overtaking':
        course, v_o = h + rng.normal(0.0, math.radians(10.0)), rng.uniform(0.2, 0.5)
    else:
        course, v_o = h + rng.normal(0.0, math.radians(10.0)), rng.uniform(1.3, 1.8)
    v_o *= speed
    vel = (v_o * math.cos(course), v_o * math.sin(course))
    miss = rng.uniform(-0.5, 0.5) * (radius + SAFETY_RADIUS)
    cx, cy = x - miss * math.sin(h), y + miss * math.cos(h)
    pos = (cx - vel[0] * t_c, cy - vel[1] * t_c)
    d0 = math.hypot(pos[0] - start_xy[0], pos[1] - start_xy[1])
    ok = d0 > radius + SAFETY_RADIUS + 10.0
    return Obstacle(kind, pos, vel, radius, float(t_c)), ok


def nominal_plan(start, goal, kappa_max):
    """Return the nominal PlanPath start -> goal (the planner node's first plan)."""
    return plan_path(np.array([start, goal], dtype=float), kappa_max)


def generate(seed, index):
    """
    Draw encounter (seed, index) from the documented distributions (module docstring).

    Parameters
    ----------
    seed : int
        Root seed, >= 0.
    index : int
        Encounter index, >= 0.

    Returns
    -------
    Encounter

    """
    if int(seed) != seed or seed < 0 or int(index) != index or index < 0:
        raise ValueError(f'seed and index must be integers >= 0, got {seed!r}, {index!r}')
    rng = encounter_rng(seed, index)
    speed = float(rng.uniform(35.0, 50.0))
    detection_range = float(rng.uniform(200.0, 400.0))
    plan = None
    for _ in range(MAX_REDRAWS):
        start = (float(rng.uniform(-200.0, 200.0)), float(rng.uniform(-200.0, 200.0)),
                 float(rng.uniform(-math.pi, math.pi)))
        dist = rng.uniform(600.0, 1000.0)
        bearing = start[2] + rng.uniform(-math.pi / 6.0, math.pi / 6.0)
        goal = (float(start[0] + dist * math.cos(bearing)),
                float(start[1] + dist * math.sin(bearing)),
                float(wrap_angle(bearing + rng.uniform(-math.pi / 6.0, math.pi / 6.0))))
        try:
            plan = nominal_plan(start, goal, KAPPA_MAX)
            break
        except InfeasibleCurvatureError:
            continue
    if plan is None:
        raise ValueError(f'encounter {seed}:{index}: no flyable nominal path in '
                         f'{MAX_REDRAWS} draws')
    path = plan.path
    big_t = path.length / speed
    kind = KINDS[int(rng.integers(len(KINDS)))]
    n_obstacles = int(rng.integers(1, 6))
    obstacles = []
    for j in range(n_obstacles):
        k = kind if j == 0 else KINDS[int(rng.integers(len(KINDS)))]
        lo, hi = (0.45, 0.75) if j == 0 else (0.3, 0.85)
        for _ in range(MAX_REDRAWS):
            ob, ok = _obstacle(rng, k, path, speed, rng.uniform(lo, hi) * big_t, start[:2])
            if ok:
                obstacles.append(ob)
                break
    wind_speed, wind_dir = rng.uniform(0.0, 5.0), rng.uniform(-math.pi, math.pi)
    return Encounter(
        seed=int(seed), index=int(index), kind=kind, start=start, goal=goal, speed=speed,
        kappa_max=KAPPA_MAX, yaw_rate_limit=YAW_RATE_LIMIT, detection_range=detection_range,
        safety_radius=SAFETY_RADIUS, goal_tolerance=GOAL_TOLERANCE, obstacles=tuple(obstacles),
        wind=(float(wind_speed * math.cos(wind_dir)), float(wind_speed * math.sin(wind_dir))),
        gust_std=float(rng.uniform(0.0, 1.0)), gust_tau=2.0,
        sideslip_amplitude=float(rng.uniform(0.0, 0.05)),
        sideslip_frequency=float(rng.uniform(0.0, 0.2)),
        sideslip_phase=float(rng.uniform(-math.pi, math.pi)),
        nominal_length=float(path.length), timeout=float(2.0 * big_t + 20.0))


def gust_rng(encounter):
    """Return the generator of the encounter's gusts (independent of the draw above)."""
    return np.random.default_rng(np.random.SeedSequence(
        encounter.seed, spawn_key=(encounter.index, 1)))


#: The four canonical encounters of :func:`canonical`: obstacle start [m], velocity [m/s].
CANONICAL = {
    'head_on': ((900.0, 0.0), (-30.0, 0.0)),        # meets the UAV at ~12.9 s
    'crossing': ((500.0, -400.0), (0.0, 32.0)),     # crosses the route at x = 500 m at 12.5 s
    'overtaking': ((300.0, 0.0), (12.0, 0.0)),      # the UAV catches it at ~10.7 s
    'faster': ((-300.0, 0.0), (60.0, 0.0)),         # catches the UAV from behind at 15 s
}


def canonical(kind, speed=40.0, detection_range=300.0, radius=20.0):
    """
    Return a textbook encounter of one kind on the straight route (0, 0, 0) -> (1000, 0, 0).

    One obstacle on the route (exactly on a collision course, no miss offset), no wind, no
    gusts, no sideslip; ``seed`` 9999, ``index`` the kind's position in :data:`KINDS`.

    """
    if kind not in CANONICAL:
        raise ValueError(f'kind={kind!r} is not one of {list(CANONICAL)}')
    start, goal = (0.0, 0.0, 0.0), (1000.0, 0.0, 0.0)
    plan = nominal_plan(start, goal, KAPPA_MAX)
    big_t = plan.path.length / speed
    pos, vel = CANONICAL[kind]
    t_c = math.hypot(pos[0], pos[1]) / max(math.hypot(speed - vel[0], vel[1]), 1e-9)
    ob = Obstacle(kind, pos, vel, float(radius), float(t_c))
    return Encounter(seed=9999, index=KINDS.index(kind), kind=kind, start=start, goal=goal,
                     speed=float(speed), kappa_max=KAPPA_MAX, yaw_rate_limit=YAW_RATE_LIMIT,
                     detection_range=float(detection_range), safety_radius=SAFETY_RADIUS,
                     goal_tolerance=GOAL_TOLERANCE, obstacles=(ob,), wind=(0.0, 0.0),
                     gust_std=0.0, gust_tau=2.0, sideslip_amplitude=0.0,
                     sideslip_frequency=0.0, sideslip_phase=0.0,
                     nominal_length=float(plan.path.length), timeout=float(2.0 * big_t + 20.0))
