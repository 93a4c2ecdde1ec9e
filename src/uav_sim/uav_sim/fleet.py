"""
Several UAVs in one simulated world: the separation between vehicles (constraint 2).

Section 2.1 of the paper states the problem for the i-th UAV of several: the safety circles of
two UAVs (radius R_s each) must never intersect, i.e. their centres stay >= 2 R_s apart.
:class:`SeparationMonitor` watches that sample by sample the way
:class:`uav_sim.obstacles.MissionMonitor` watches the obstacles: between samples k and k+1
both centres move linearly, so the relative position does too and its minimum over the step
is exact for that interpolation (the same O(v dt^2 omega) error as the monitor's).

A vehicle that reached its goal has landed: it leaves the world (it is no longer stepped,
published or checked). Pure (numpy only); the simulator node calls it every step.
"""

from dataclasses import dataclass
import math

import numpy as np

from uav_common.obstacles import OBSTACLE_DTYPE, TRAFFIC_ID_BASE
from uav_sim.obstacles import first_entry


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
