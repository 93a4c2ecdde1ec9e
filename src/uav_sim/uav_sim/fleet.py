"""
Several UAVs in one simulated world: the separation between vehicles (constraint 2).

Section 2.1 of the paper states the problem for the i-th UAV of several: the safety circles of
two UAVs (radius R_s each) must never intersect, i.e. their centres stay >= 2 R_s apart.
:class:`SeparationMonitor` watches that sample by sample the way
:class:`uav_sim.scenario.MissionMonitor` watches the obstacles: between samples k and k+1
both centres move linearly, so the relative position does too and its minimum over the step
is exact for that interpolation (the same O(v dt^2 omega) error as the monitor's).

A vehicle that reached its goal has landed: it leaves the world (it is no longer stepped,
published or checked). :class:`World` is the world's step, written once: every vehicle still
flying advanced with its held command, the obstacles moved, each vehicle's monitor and the
separation updated, the mission's outcome aggregated. The simulator node and the fleet
evaluation (``uav_eval.fleet``) both step it. Pure (numpy only).
"""

from dataclasses import dataclass
import math

import numpy as np

from uav_common.obstacles import OBSTACLE_DTYPE, TRAFFIC_ID_BASE
from uav_sim.scenario import (
    COLLISION,
    GOAL_REACHED,
    RUNNING,
    TIMEOUT,
    MissionMonitor,
    MissionStatus,
    first_entry,
    obstacle_states,
)


def traffic_rows(states, active, radius):
    """
    Return each vehicle's traffic: every other flying vehicle as a constant-velocity obstacle.

    What an ADS-B receiver would give it: position and ground velocity of the others, exact,
    with radius R_s (so that the avoider's R_i + R_s is the 2 R_s of constraint 2), id
    :data:`TRAFFIC_ID_BASE` + the vehicle's index.

    Parameters
    ----------
    states : array_like, shape (n, 4)
        x, y [m], vx, vy [m/s] (ground velocity) of every vehicle.
    active : array_like of bool, shape (n,)
        Vehicles still flying (the others are not traffic).
    radius : float
        R_s [m].

    Returns
    -------
    list of ndarray of OBSTACLE_DTYPE
        For vehicle i the rows of the flying vehicles j != i.

    """
    states = np.asarray(states, dtype=float).reshape(-1, 4)
    active = np.asarray(active, dtype=bool).reshape(len(states))
    rows = np.zeros(len(states), dtype=OBSTACLE_DTYPE)
    rows['id'] = TRAFFIC_ID_BASE + np.arange(len(states))
    rows['x'], rows['y'], rows['vx'], rows['vy'] = states.T
    rows['radius'] = float(radius)
    return [rows[active & (np.arange(len(states)) != i)] for i in range(len(states))]


@dataclass(frozen=True)
class SeparationLoss:
    """The first time two safety circles met: time [s], the pair, both centres [m]."""

    t: float
    pair: tuple
    xy: tuple


class SeparationMonitor:
    """
    Minimum over pairs and time of (centre distance - 2 R_s), and the first loss of separation.

    Parameters
    ----------
    names : sequence of str
        Vehicle names, in the order of the positions given to :meth:`update`.
    safety_radius : float
        R_s of every vehicle [m], >= 0.
    t : float
        Time of the first sample [s].
    xy : array_like, shape (n, 2)
        Centres at ``t`` [m].

    Attributes
    ----------
    min_separation : float
        Minimum so far of centre distance - 2 R_s over every pair of active vehicles [m]
        (inf with fewer than two vehicles); < 0 means two circles met.
    closest_pair : tuple of str
        The pair of ``min_separation`` (() before any pair).
    loss : SeparationLoss or None
        The first loss of separation.

    """

    def __init__(self, names, safety_radius, t, xy):
        self.names = tuple(names)
        if not (math.isfinite(safety_radius) and safety_radius >= 0.0):
            raise ValueError(f'safety_radius={safety_radius!r} must be a finite value >= 0 [m]')
        self.radius = float(safety_radius)
        self._t = float(t)
        self._xy = np.asarray(xy, dtype=float).reshape(len(self.names), 2).copy()
        self.min_separation = math.inf
        self.closest_pair = ()
        self.loss = None
        active = np.ones(len(self.names), dtype=bool)
        for i, j in self._pairs(active):
            d = float(np.hypot(*(self._xy[i] - self._xy[j])))
            self._note(d, i, j)
            if d < 2.0 * self.radius and self.loss is None:
                self.loss = SeparationLoss(self._t, (self.names[i], self.names[j]),
                                           (tuple(self._xy[i]), tuple(self._xy[j])))

    def _pairs(self, active):
        idx = np.flatnonzero(active)
        return [(int(a), int(b)) for n, a in enumerate(idx) for b in idx[n + 1:]]

    def _note(self, d, i, j):
        sep = d - 2.0 * self.radius
        if sep < self.min_separation:
            self.min_separation, self.closest_pair = sep, (self.names[i], self.names[j])

    def update(self, t, xy, active):
        """
        Take the next sample of every vehicle; return the first SeparationLoss or None.

        Parameters
        ----------
        t : float
            Sample time [s], later than the previous one.
        xy : array_like, shape (n, 2)
            Centres [m] (rows of inactive vehicles are ignored).
        active : array_like of bool, shape (n,)
            Vehicles still flying over the whole step.

        """
        t = float(t)
        if not t > self._t:
            raise ValueError(f't={t} must be later than the previous sample t={self._t}')
        xy1 = np.asarray(xy, dtype=float).reshape(len(self.names), 2)
        active = np.asarray(active, dtype=bool).reshape(len(self.names))
        first = None
        for i, j in self._pairs(active):
            r0, r1 = self._xy[i] - self._xy[j], xy1[i] - xy1[j]
            s, d_min = first_entry(r0, r1, 2.0 * self.radius)
            self._note(d_min, i, j)
            if s is not None and d_min < 2.0 * self.radius and (first is None or s < first[0]):
                first = (s, i, j)
        if first is not None and self.loss is None:
            s, i, j = first
            a = self._xy[i] + s * (xy1[i] - self._xy[i])
            b = self._xy[j] + s * (xy1[j] - self._xy[j])
            self.loss = SeparationLoss(self._t + s * (t - self._t),
                                       (self.names[i], self.names[j]), (tuple(a), tuple(b)))
        self._t = t
        self._xy = np.where(active[:, None], xy1, self._xy)
        return self.loss


class World:
    """
    Every vehicle and obstacle of one simulated world, stepped together (the node's step).

    Parameters
    ----------
    names : sequence of str
        Vehicle names ('' for the one vehicle of a mission without a fleet).
    vehicles : sequence of uav_sim.stepper.Vehicle
        The vehicles, at step ``k``.
    specs : sequence of uav_sim.scenario.MissionSpec
        Each vehicle's goal, tolerance, safety radius and timeout.
    tracks : sequence of ObstacleTrack
        The obstacles.
    safety_radius : float
        R_s [m] of the separation between vehicles (constraint 2).
    dt : float
        Step [s]; the time of step k is ``k * dt``.
    k : int
        Index of the current step (> 0 for a simulator resumed mid-flight).
    fleet : bool
        Several vehicles (watch their separation; aggregate the outcome, :meth:`aggregate`);
        without, the outcome is the one vehicle's.
    fly_through : bool
        The evaluation's reading: a vehicle flies on after an obstacle collision until it
        reaches its goal or times out (``flights`` watch that, without obstacles), so that
        every vehicle's goal and clearance are measured; ``monitors`` still record the
        collision. Without (the node), a vehicle stops when its monitor finishes.

    Attributes
    ----------
    truth : ndarray of OBSTACLE_DTYPE
        The obstacles' true states at the current step.
    monitors : list of MissionMonitor
        Each vehicle against the obstacles.
    flights : list of MissionMonitor or None
        With ``fly_through``: each vehicle's flight to its goal, without obstacles.
    separation : SeparationMonitor or None
        With ``fleet``.
    status : MissionStatus
        The aggregated outcome at the current step.

    """

    def __init__(self, names, vehicles, specs, tracks, safety_radius, dt, k=0, fleet=False,
                 fly_through=False):
        self.names = tuple(names)
        self.vehicles = list(vehicles)
        if not len(self.names) == len(self.vehicles) == len(specs) >= 1:
            raise ValueError(f'{len(self.names)} names, {len(self.vehicles)} vehicles and '
                             f'{len(specs)} mission specs: one of each per vehicle, >= 1')
        self.tracks = list(tracks)
        self.dt, self.k = float(dt), int(k)
        t = self.t
        self.truth = obstacle_states(self.tracks, t)
        self.monitors = [MissionMonitor(spec, t, v.state[:2], self.truth)
                         for v, spec in zip(self.vehicles, specs, strict=True)]
        self.flights = [MissionMonitor(spec, t, v.state[:2], self.truth[:0])
                        for v, spec in zip(self.vehicles, specs, strict=True)] \
            if fly_through else None
        self.fleet = bool(fleet)
        self.separation = SeparationMonitor(self.names, safety_radius, t,
                                            [v.state[:2] for v in self.vehicles]) \
            if self.fleet else None
        self.radius = float(safety_radius)
        self.status = self.aggregate()

    @property
    def t(self):
        """Time of the current step [s]."""
        return self.k * self.dt

    def flying(self):
        """Return, per vehicle, whether it is still in the world (list of bool)."""
        watch = self.flights if self.flights is not None else self.monitors
        return [not m.status.finished for m in watch]

    def samples(self):
        """Return every vehicle's odometry sample of the current step (take it once a step)."""
        return [v.odometry() for v in self.vehicles]

    def traffic(self, samples, flying):
        """Return each vehicle's traffic rows (:func:`traffic_rows`) from ``samples``."""
        return traffic_rows([(o.x, o.y, o.vx, o.vy) for o in samples], flying, self.radius)

    def advance(self):
        """
        Integrate step k -> k + 1 for every vehicle still flying; return which ones flew.

        Then the obstacles move to k + 1, each vehicle that flew is checked against them over
        the step (and, with ``fly_through``, against its goal), the separation of the vehicles
        is checked over the step, and :attr:`status` is aggregated.
        """
        flying = self.flying()
        for v, f in zip(self.vehicles, flying, strict=True):
            if f:
                v.advance()
        self.k += 1
        t = self.t
        self.truth = obstacle_states(self.tracks, t)
        for i, f in enumerate(flying):
            if f:
                xy = self.vehicles[i].state[:2]
                self.monitors[i].update(t, xy, self.truth)
                if self.flights is not None:
                    self.flights[i].update(t, xy, self.truth[:0])
        if self.separation is not None:
            self.separation.update(t, [v.state[:2] for v in self.vehicles], flying)
        self.status = self.aggregate()
        return flying

    def aggregate(self):
        """
        Return the mission status of the whole world (without a fleet: the one vehicle's).

        Fleet: a separation loss or an obstacle collision ends it as collision (the earlier),
        goal_reached once every vehicle has landed at its goal (at the last one's time),
        timeout when the vehicles still flying time out; the distances are the minima over
        the vehicles, the goal distance the largest.
        """
        if not self.fleet:
            return self.monitors[0].status
        st = [m.status for m in self.monitors]
        best = min(range(len(st)), key=lambda i: st[i].min_clearance)
        base = dict(t=max(x.t for x in st), goal_distance=max(x.goal_distance for x in st),
                    min_center_distance=min(x.min_center_distance for x in st),
                    min_clearance=st[best].min_clearance,
                    closest_obstacle_id=st[best].closest_obstacle_id)
        hits = [x for x in st if x.outcome == COLLISION]
        loss = self.separation.loss
        first = min(hits, key=lambda x: x.collision_t, default=None)
        if loss is not None and (first is None or loss.t <= first.collision_t):
            return MissionStatus(COLLISION, **{**base, 't': loss.t}, collision_t=loss.t,
                                 collision_xy=tuple(float(v) for v in loss.xy[0]),
                                 collision_obstacle_xy=tuple(float(v) for v in loss.xy[1]))
        if first is not None:
            return MissionStatus(COLLISION, **{**base, 't': first.t},
                                 collision_t=first.collision_t, collision_xy=first.collision_xy,
                                 collision_obstacle_xy=first.collision_obstacle_xy,
                                 collision_obstacle_id=first.collision_obstacle_id)
        if all(x.outcome == GOAL_REACHED for x in st):
            return MissionStatus(GOAL_REACHED, **base)
        if all(x.outcome in (GOAL_REACHED, TIMEOUT) for x in st):
            return MissionStatus(TIMEOUT, **base)
        return MissionStatus(RUNNING, **base)
