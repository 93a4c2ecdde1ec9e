"""
The intent of cooperative traffic as a node receives it: stamped paths, paired and kept.

Pure (numpy only, no ROS). Over DDS a vehicle's planner publishes each path twice: the
stamped polyline ``planned_path`` (nav_msgs/Path; a replan carries the stamp of the interrupt
it answers) and then its exact segments ``planned_path/ph`` (Float64MultiArray, no stamp).
:class:`TrafficPaths` pairs the two halves of each of the fleet's vehicles and answers, for a
decision on the odometry stamped t, which path of each vehicle the avoider predicts it along.

The rule (issue 13, intent over DDS): **a path stamped S is the intent of decisions on
odometry stamped after S**; before any path of a vehicle is that old, its earliest one (the
first plan, stamped at or before the start). It is the batch evaluation's order
(:func:`uav_eval.fleet.run_fleet_encounter` gives each avoider the paths as they were when the
step began: a replan on step k is seen from step k + 1), and it makes lockstep runs
deterministic whatever the arrival order: a replan answering an interrupt on step k reaches
another vehicle's avoider after that vehicle's step k odometry (the interrupt was decided on
it) and, since the simulator waits for the avoider's acknowledgement of it (``uav_sim``
``lockstep_intent_topic``), before its step k + 1 odometry; either way it is used from step
k + 1 on.
"""

from collections import deque

import numpy as np

#: Paths kept per vehicle: the rule needs the newest and the one before it.
KEEP = 4
#: [m] the two halves of one plan start and end at the same point (the polyline's first and
#: last samples are the exact path's ends); a pair farther apart is not one plan.
PAIR_TOL = 1e-6


class TrafficPaths:
    """
    Pair each vehicle's stamped polyline with its exact segments; pick the intent for a time.

    Parameters
    ----------
    ids : sequence of int
        The obstacle id of each vehicle the caller follows (its traffic id).
    build : callable
        Control points, shape (n, 6, 2) -> the path object (e.g.
        ``ph_planner.path.PHPath.from_control_points``); may raise ValueError.

    """

    def __init__(self, ids, build):
        self._build = build
        self._stamps = {int(i): deque() for i in ids}     # (stamp ns, first xy, last xy)
        self._segments = {int(i): deque() for i in ids}   # control points
        self._held = {int(i): [] for i in ids}            # [(stamp ns, path)], by arrival

    def add_stamp(self, oid, stamp_ns, first_xy, last_xy):
        """Take the stamped half of a plan of ``oid``; return its (stamp, path) once paired."""
        self._stamps[oid].append((int(stamp_ns), np.asarray(first_xy, dtype=float),
                                  np.asarray(last_xy, dtype=float)))
        return self._pair(oid)

    def add_segments(self, oid, control_points):
        """Take the exact half of a plan of ``oid`` (checked); return (stamp, path) if paired."""
        cp = np.asarray(control_points, dtype=float)
        if cp.ndim != 3 or cp.shape[1:] != (6, 2) or cp.shape[0] < 1 or \
                not np.all(np.isfinite(cp)):
            raise ValueError(f'control points of shape {cp.shape} are not (n >= 1, 6, 2) '
                             'finite values')
        self._segments[oid].append(cp)
        return self._pair(oid)

    def _pair(self, oid):
        stamps, segments = self._stamps[oid], self._segments[oid]
        while len(stamps) > 2 * KEEP:        # halves that never found their other half
            stamps.popleft()
        while len(segments) > 2 * KEEP:
            segments.popleft()
        # the first stamped half that has its exact half; a half before it never gets its
        # other one (each topic is delivered in order: a reader that joined between the two
        # halves of a plan holds one of them alone), so it is dropped
        match = next(((i, j) for i in range(len(stamps)) for j in range(len(segments))
                      if _same_plan(stamps[i], segments[j])), None)
        if match is not None:
            for _ in range(match[0]):
                stamps.popleft()
            for _ in range(match[1]):
                segments.popleft()
            stamp = stamps.popleft()[0]
            cp = segments.popleft()
            path = self._build(cp)
            held = self._held[oid]
            held.append((stamp, path))
            del held[:-KEEP]
            return stamp, path
        return None

    def intent_at(self, t_ns):
        """
        Return {traffic id: path} for a decision on the odometry stamped ``t_ns``.

        Per vehicle the path with the latest stamp before ``t_ns`` (of two with one stamp, the
        later arrival); when none is that old, the earliest stamped (the first plan); vehicles
        with no path yet are left out.
        """
        out = {}
        for oid, held in self._held.items():
            if not held:
                continue
            before = [(s, k) for k, (s, _) in enumerate(held) if s < t_ns]
            k = max(before)[1] if before else min((s, k) for k, (s, _) in enumerate(held))[1]
            out[oid] = held[k][1]
        return out


def _same_plan(stamped, cp):
    """Say whether a stamped half (stamp, first, last) and control points are one plan."""
    _, first, last = stamped
    return max(np.max(np.abs(cp[0, 0] - first)), np.max(np.abs(cp[-1, 5] - last))) <= PAIR_TOL
