"""
The scenario the simulator flies: moving obstacles, their feed, and the mission status.

The mission status is the goal, a collision or the timeout.

Obstacles are circles in frame ``map`` that move piecewise-linearly: either at a constant
velocity, or through scripted waypoints at a constant speed. Their states at a time t are an
obstacle array of :data:`uav_common.obstacles.OBSTACLE_DTYPE`. The feed (what the simulator
publishes on ``obstacles``) is those states with optional measurement noise and dropouts.

The mission status lives here too, because it is a relation between the UAV and the obstacles:
the UAV's safety circle of radius R_s collides with obstacle i when the centre distance is
< R_i + R_s; the goal is reached when the UAV's centre is within a tolerance of the goal; the
run times out at a given simulated time. Between two samples both the UAV and the obstacles are
taken to move linearly, so an event inside a step is found with its time and place (a tangent
pass between samples is not missed).
"""

from dataclasses import dataclass
import math

import numpy as np

from uav_common.obstacles import OBSTACLE_DTYPE, empty_obstacles

RUNNING = 'running'
GOAL_REACHED = 'goal_reached'
COLLISION = 'collision'
TIMEOUT = 'timeout'
OUTCOMES = (RUNNING, GOAL_REACHED, COLLISION, TIMEOUT)


def _readonly(arr):
    arr = np.array(arr, dtype=float)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class ObstacleTrack:
    """
    Piecewise-linear motion of one circular obstacle.

    Attributes
    ----------
    obstacle_id : int
        Identifier in [0, 2**32).
    radius : float
        Radius [m], > 0.
    knot_t : ndarray, shape (m,)
        Strictly increasing knot times [s], m >= 1.
    knot_p : ndarray, shape (m, 2)
        Positions at the knots [m], frame ``map``.
    v_before, v_after : ndarray, shape (2,)
        Velocity [m/s] before the first knot and after the last one.

    """

    obstacle_id: int
    radius: float
    knot_t: np.ndarray
    knot_p: np.ndarray
    v_before: np.ndarray
    v_after: np.ndarray

    def __post_init__(self):
        for name in ('knot_t', 'knot_p', 'v_before', 'v_after'):
            object.__setattr__(self, name, _readonly(getattr(self, name)))
        m = self.knot_t.size
        if m < 1 or self.knot_t.shape != (m,) or self.knot_p.shape != (m, 2):
            raise ValueError(f'knots must be (m,) times and (m, 2) positions with m >= 1, got '
                             f'{self.knot_t.shape} and {self.knot_p.shape}')
        if np.any(np.diff(self.knot_t) <= 0.0):
            raise ValueError(f'knot_t must increase strictly, got {self.knot_t.tolist()}')
        if not (math.isfinite(self.radius) and self.radius > 0.0):
            raise ValueError(f'radius must be finite and > 0 [m], got {self.radius!r}')
        if not 0 <= int(self.obstacle_id) <= np.iinfo(np.uint32).max:
            raise ValueError(f'obstacle_id must be in [0, 2**32), got {self.obstacle_id!r}')
        for name in ('knot_t', 'knot_p', 'v_before', 'v_after'):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f'{name} must be finite, got {getattr(self, name).tolist()}')

    def state(self, t):
        """
        Return the position [m] and velocity [m/s] at time t [s], each shape (2,).

        At a knot the velocity is that of the segment that starts there.

        """
        kt, kp = self.knot_t, self.knot_p
        if t < kt[0]:
            return kp[0] + self.v_before * (t - kt[0]), self.v_before.copy()
        if t >= kt[-1]:
            return kp[-1] + self.v_after * (t - kt[-1]), self.v_after.copy()
        k = int(np.searchsorted(kt, t, side='right')) - 1
        vel = (kp[k + 1] - kp[k]) / (kt[k + 1] - kt[k])
        return kp[k] + vel * (t - kt[k]), vel


def constant_velocity(obstacle_id, position, velocity, radius, t0=0.0):
    """
    Return a track that moves at a constant velocity, at ``position`` when t = t0 [s].

    Parameters
    ----------
    obstacle_id : int
        Identifier in [0, 2**32).
    position : array_like, shape (2,)
        Centre at t0 [m].
    velocity : array_like, shape (2,)
        Velocity [m/s] (zero for a fixed obstacle).
    radius : float
        Radius [m], > 0.
    t0 : float
        Reference time [s].

    Returns
    -------
    ObstacleTrack

    """
    p = np.asarray(position, dtype=float).reshape(2)
    v = np.asarray(velocity, dtype=float).reshape(2)
    return ObstacleTrack(int(obstacle_id), float(radius), [float(t0)], [p], v, v)


def constant_turn(obstacle_id, position, velocity, radius, rate, duration, knot_step=0.25):
    """
    Return a track that turns at a constant ``rate`` [rad/s], at ``position`` when t = 0.

    The circle of radius |v| / |rate| is sampled at knots ``knot_step`` seconds apart (chords
    flown at the chord's speed, within |v| rate knot_step^2 / 8 of the circle) over
    [0, ``duration``]; the obstacle then goes straight with the last chord's velocity.

    """
    p = np.asarray(position, dtype=float).reshape(2)
    v = np.asarray(velocity, dtype=float).reshape(2)
    if not (math.isfinite(rate) and math.isfinite(duration) and duration > 0.0):
        raise ValueError(f'rate={rate!r} must be finite and duration={duration!r} > 0 [s]')
    t = np.arange(0.0, duration + knot_step, knot_step)
    speed = float(np.hypot(v[0], v[1]))
    h0 = math.atan2(v[1], v[0])
    if abs(rate) < 1e-12 or speed == 0.0:
        return constant_velocity(obstacle_id, p, v, radius)
    r = speed / rate
    h = h0 + rate * t
    knots = np.column_stack([p[0] + r * (np.sin(h) - math.sin(h0)),
                             p[1] - r * (np.cos(h) - math.cos(h0))])
    v_after = (knots[-1] - knots[-2]) / knot_step
    return ObstacleTrack(int(obstacle_id), float(radius), t, knots, v, v_after)


def track_positions(track, t):
    """Return the positions (k, 2) [m] of one track at times ``t`` (k,) [s], vectorized."""
    t = np.asarray(t, dtype=float)
    kt, kp = track.knot_t, track.knot_p
    x = np.interp(t, kt, kp[:, 0])
    y = np.interp(t, kt, kp[:, 1])
    before, after = t < kt[0], t > kt[-1]
    x = np.where(before, kp[0, 0] + track.v_before[0] * (t - kt[0]), x)
    y = np.where(before, kp[0, 1] + track.v_before[1] * (t - kt[0]), y)
    x = np.where(after, kp[-1, 0] + track.v_after[0] * (t - kt[-1]), x)
    y = np.where(after, kp[-1, 1] + track.v_after[1] * (t - kt[-1]), y)
    return np.column_stack([x, y])


def scripted(obstacle_id, waypoints, speed, radius, t0=0.0):
    """
    Return a track through ``waypoints`` at a constant ``speed``, leaving the first at t0.

    The obstacle waits at the first waypoint before t0 and stays at the last one after it
    arrives (velocity zero in both cases). Consecutive waypoints reached at the same
    floating-point time (repeated ones) are merged.

    Parameters
    ----------
    obstacle_id : int
        Identifier in [0, 2**32).
    waypoints : array_like, shape (m, 2)
        Waypoints [m], m >= 1, frame ``map``.
    speed : float
        Speed along the polyline [m/s], > 0.
    radius : float
        Radius [m], > 0.
    t0 : float
        Departure time from the first waypoint [s].

    Returns
    -------
    ObstacleTrack

    Raises
    ------
    ValueError
        Bad shape, non-finite waypoints or non-positive speed.

    """
    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[1] != 2 or wp.shape[0] < 1:
        raise ValueError(f'waypoints must have shape (m, 2), m >= 1, got {wp.shape}')
    if not np.all(np.isfinite(wp)):
        raise ValueError(f'waypoints must be finite, got {wp.tolist()}')
    if not (math.isfinite(speed) and speed > 0.0):
        raise ValueError(f'speed must be finite and > 0 [m/s], got {speed!r}')
    seg = np.hypot(*np.diff(wp, axis=0).T) if wp.shape[0] > 1 else np.zeros(0)
    times = float(t0) + np.concatenate([[0.0], np.cumsum(seg) / speed])
    # Merge waypoints reached at the same (floating-point) time: repeated or nearly repeated.
    keep = np.concatenate([[True], np.diff(times) > 0.0])
    wp, times = wp[keep], times[keep]
    zero = np.zeros(2)
    return ObstacleTrack(int(obstacle_id), float(radius), times, wp, zero, zero)


def obstacle_states(tracks, t):
    """
    Return the true states of all tracks at time t [s] as an OBSTACLE_DTYPE array.

    Parameters
    ----------
    tracks : sequence of ObstacleTrack
        The obstacles.
    t : float
        Time [s].

    Returns
    -------
    ndarray, shape (len(tracks),), dtype OBSTACLE_DTYPE

    """
    out = empty_obstacles(len(tracks))
    for i, tr in enumerate(tracks):
        p, v = tr.state(t)
        out[i] = (tr.obstacle_id, p[0], p[1], v[0], v[1], tr.radius)
    return out


def measure(states, rng=None, position_std=0.0, velocity_std=0.0, dropout=0.0):
    """
    Turn true obstacle states into a feed with measurement noise and dropouts.

    Parameters
    ----------
    states : ndarray of OBSTACLE_DTYPE, shape (n,)
        True states.
    rng : numpy.random.Generator, optional
        The only source of randomness; needed when any of the three is > 0. Every call with
        noise draws 4 n normals and n uniforms, whatever the values, so runs with different
        noise levels and the same seed see the same random stream.
    position_std, velocity_std : float
        Standard deviation of the independent Gaussian noise on x, y [m] and vx, vy [m/s].
    dropout : float
        Probability in [0, 1] that an obstacle is missing from this feed message.

    Returns
    -------
    ndarray of OBSTACLE_DTYPE
        The surviving rows, in order, noisy; the radius is exact.

    """
    for name, value, hi in (('position_std', position_std, math.inf),
                            ('velocity_std', velocity_std, math.inf), ('dropout', dropout, 1.0)):
        if not (math.isfinite(value) and 0.0 <= value <= hi):
            raise ValueError(f'{name} must be in [0, {hi}], got {value!r}')
    out = np.array(states, dtype=OBSTACLE_DTYPE, copy=True).reshape(-1)
    if position_std == 0.0 and velocity_std == 0.0 and dropout == 0.0:
        return out
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f'rng must be a numpy.random.Generator for a noisy feed, got {rng!r}')
    noise = rng.standard_normal((out.size, 4))
    keep = rng.random(out.size) >= dropout
    out['x'] += position_std * noise[:, 0]
    out['y'] += position_std * noise[:, 1]
    out['vx'] += velocity_std * noise[:, 2]
    out['vy'] += velocity_std * noise[:, 3]
    return out[keep]


@dataclass(frozen=True)
class MissionSpec:
    """
    What ends a mission.

    Attributes
    ----------
    goal : tuple of float
        Goal position (x, y) [m], frame ``map``.
    goal_tolerance : float
        Radius around the goal within which the goal counts as reached [m], > 0.
    safety_radius : float
        R_s, the UAV's safety circle [m], >= 0.
    timeout : float
        Simulated time at which a running mission times out [s], > 0.

    """

    goal: tuple
    goal_tolerance: float
    safety_radius: float
    timeout: float

    def __post_init__(self):
        goal = tuple(float(g) for g in self.goal)
        if len(goal) != 2 or not all(math.isfinite(g) for g in goal):
            raise ValueError(f'goal must be two finite numbers [m], got {self.goal!r}')
        object.__setattr__(self, 'goal', goal)
        for name, lo in (('goal_tolerance', 0.0), ('timeout', 0.0)):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > lo):
                raise ValueError(f'{name} must be finite and > {lo}, got {value!r}')
        if not (math.isfinite(self.safety_radius) and self.safety_radius >= 0.0):
            raise ValueError(f'safety_radius must be finite and >= 0 [m], '
                             f'got {self.safety_radius!r}')


@dataclass(frozen=True)
class MissionStatus:
    """
    Status of a mission after the latest sample.

    Attributes
    ----------
    outcome : str
        One of :data:`OUTCOMES`.
    t : float
        Simulated time of the latest sample, or of the event that ended the mission [s].
    goal_distance : float
        Distance from the UAV to the goal at ``t`` [m].
    min_center_distance : float
        Minimum over the run of the distance from the UAV to any obstacle centre [m]; inf with
        no obstacles.
    min_clearance : float
        Minimum over the run of centre distance - (R_i + R_s) [m]; < 0 means the circles met.
    closest_obstacle_id : int
        Obstacle of ``min_clearance``; -1 with no obstacles.
    collision_t : float
        Time the safety circles first met [s]; NaN-free: -1.0 when no collision.
    collision_xy : tuple of float
        UAV centre at ``collision_t`` [m]; () when no collision.
    collision_obstacle_xy : tuple of float
        Obstacle centre at ``collision_t`` [m]; () when no collision.
    collision_obstacle_id : int
        Obstacle hit; -1 when no collision.

    """

    outcome: str
    t: float
    goal_distance: float
    min_center_distance: float
    min_clearance: float
    closest_obstacle_id: int
    collision_t: float = -1.0
    collision_xy: tuple = ()
    collision_obstacle_xy: tuple = ()
    collision_obstacle_id: int = -1

    @property
    def finished(self):
        return self.outcome != RUNNING


def first_entry(r0, r1, radius):
    """
    First s in [0, 1] with |r0 + s (r1 - r0)| <= radius, or None; r0, r1 shape (2,).

    Also returns the minimum of |r0 + s (r1 - r0)| over [0, 1] (plain floats: the monitor
    calls it per obstacle and for the goal on every step).

    """
    x0, y0 = float(r0[0]), float(r0[1])
    dx, dy = float(r1[0]) - x0, float(r1[1]) - y0
    a = dx * dx + dy * dy
    b = x0 * dx + y0 * dy
    c = x0 * x0 + y0 * y0
    s_min = min(1.0, max(0.0, -b / a)) if a > 0.0 else 0.0
    dist_min = math.hypot(x0 + s_min * dx, y0 + s_min * dy)
    r2 = radius * radius
    if c <= r2:
        return 0.0, dist_min
    if dist_min > radius:
        return None, dist_min
    disc = max(b * b - a * (c - r2), 0.0)
    q = -(b - math.sqrt(disc))
    s = (c - r2) / q if q != 0.0 else s_min
    return min(max(s, 0.0), 1.0), dist_min


class MissionMonitor:
    """
    Watch the UAV and the obstacles sample by sample and decide the outcome.

    Parameters
    ----------
    spec : MissionSpec
    t : float
        Time of the first sample [s].
    uav_xy : array_like, shape (2,)
        UAV centre at ``t`` [m].
    obstacles : ndarray of OBSTACLE_DTYPE
        True obstacle states at ``t``.

    Notes
    -----
    Between samples k and k+1 the UAV and each obstacle are interpolated linearly (the error is
    O(v dt² ω) for a turning UAV: 0.01 m at 50 m/s, ω = 0.5 rad/s, dt = 0.02 s). Collision is
    distance < R_i + R_s; the goal counts at distance <= tolerance. When two events fall in the
    same step the earlier one wins, and a collision wins a tie. Timeout is checked last, at the
    sample time. Once finished, the status no longer changes.

    """

    def __init__(self, spec, t, uav_xy, obstacles):
        self.spec = spec
        self._t = float(t)
        self._uav = np.asarray(uav_xy, dtype=float).reshape(2).copy()
        self._obst = np.array(obstacles, dtype=OBSTACLE_DTYPE, copy=True).reshape(-1)
        self._min_center = math.inf
        self._min_clear = math.inf
        self._closest = -1
        self._status = None
        self._account(self._obst, self._uav)
        self._status = self._running_status()
        self._check_start()

    @property
    def status(self):
        return self._status

    def _goal_distance(self, xy):
        return float(math.hypot(xy[0] - self.spec.goal[0], xy[1] - self.spec.goal[1]))

    def _running_status(self):
        return MissionStatus(RUNNING, self._t, self._goal_distance(self._uav), self._min_center,
                             self._min_clear, self._closest)

    def _account(self, obst, uav):
        for row in obst:
            d = float(math.hypot(row['x'] - uav[0], row['y'] - uav[1]))
            self._note(d, float(row['radius']), int(row['id']))

    def _note(self, d, radius, oid):
        clear = d - (radius + self.spec.safety_radius)
        if d < self._min_center:
            self._min_center = d
        if clear < self._min_clear:
            self._min_clear, self._closest = clear, int(oid)

    def _check_start(self):
        for row in self._obst:
            big_r = float(row['radius']) + self.spec.safety_radius
            if math.hypot(row['x'] - self._uav[0], row['y'] - self._uav[1]) < big_r:
                self._end_collision(self._t, self._uav, row, (row['x'], row['y']))
                return
        if self._goal_distance(self._uav) <= self.spec.goal_tolerance:
            self._status = MissionStatus(GOAL_REACHED, self._t, self._goal_distance(self._uav),
                                         self._min_center, self._min_clear, self._closest)

    def _end_collision(self, t, uav, row, obst_xy):
        self._status = MissionStatus(
            COLLISION, float(t), self._goal_distance(uav), self._min_center, self._min_clear,
            self._closest, collision_t=float(t), collision_xy=(float(uav[0]), float(uav[1])),
            collision_obstacle_xy=(float(obst_xy[0]), float(obst_xy[1])),
            collision_obstacle_id=int(row['id']))

    def update(self, t, uav_xy, obstacles):
        """
        Take the next sample and return the MissionStatus.

        Parameters
        ----------
        t : float
            Sample time [s], > the previous one.
        uav_xy : array_like, shape (2,)
            UAV centre [m].
        obstacles : ndarray of OBSTACLE_DTYPE
            True obstacle states at ``t``; obstacles are matched to the previous sample by id
            (an obstacle new at this sample is only checked at this sample).

        Returns
        -------
        MissionStatus

        """
        if self._status.finished:
            return self._status
        t = float(t)
        if not t > self._t:
            raise ValueError(f't={t} must be later than the previous sample t={self._t}')
        uav1 = np.asarray(uav_xy, dtype=float).reshape(2)
        obst1 = np.array(obstacles, dtype=OBSTACLE_DTYPE, copy=True).reshape(-1)
        uav0, t0 = self._uav, self._t
        first = None  # (s, kind, row, obstacle position at s)
        if obst1.size:
            # Plain floats: a handful of obstacles per step costs less than numpy's overhead.
            ux0, uy0, ux1, uy1 = float(uav0[0]), float(uav0[1]), float(uav1[0]), float(uav1[1])
            prev = {r[0]: (r[1], r[2]) for r in self._obst.tolist()}
            r_s = self.spec.safety_radius
            for i, (oid, x1, y1, _, _, radius) in enumerate(obst1.tolist()):
                x0, y0 = prev.get(oid, (x1, y1))
                big_r = radius + r_s
                s, d_min = first_entry((x0 - ux0, y0 - uy0), (x1 - ux1, y1 - uy1), big_r)
                self._note(d_min, radius, oid)
                if s is not None and big_r > 0.0 and d_min < big_r and \
                        (first is None or s < first[0]):
                    first = (s, COLLISION, obst1[i], (x0 + s * (x1 - x0), y0 + s * (y1 - y0)))
        g = np.asarray(self.spec.goal)
        s_goal, _ = first_entry(uav0 - g, uav1 - g, self.spec.goal_tolerance)
        if s_goal is not None and (first is None or s_goal < first[0]):
            first = (s_goal, GOAL_REACHED, None, None)
        self._t, self._uav, self._obst = t, uav1.copy(), obst1
        if first is not None:
            s, kind, row, obst_xy = first
            te = t0 + s * (t - t0)
            xy = uav0 + s * (uav1 - uav0)
            if kind == COLLISION:
                self._end_collision(te, xy, row, obst_xy)
            else:
                self._status = MissionStatus(GOAL_REACHED, te, self._goal_distance(xy),
                                             self._min_center, self._min_clear, self._closest)
        elif t >= self.spec.timeout:
            self._status = MissionStatus(TIMEOUT, t, self._goal_distance(uav1), self._min_center,
                                         self._min_clear, self._closest)
        else:
            self._status = self._running_status()
        return self._status
