"""
The intent of cooperative traffic as a node receives it: stamped paths, kept per vehicle.

Pure (numpy only, no ROS). Over DDS a vehicle's planner publishes each plan's exact segments
on ``planned_path/ph`` (nav_msgs/Path of the control points, stamped as the plan: a replan
carries the stamp of the interrupt it answers). :class:`TrafficPaths` keeps the recent ones of
each of the fleet's vehicles and answers, for a decision on the odometry stamped t, which path
of each vehicle the avoider predicts it along.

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

import numpy as np

#: Paths kept per vehicle: the rule needs the newest and the one before it.
KEEP = 4


class TrafficPaths:
    """
    Keep each vehicle's stamped paths; pick the intent for a time.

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
        self._held = {int(i): [] for i in ids}            # [(stamp ns, path)], by arrival

    def add(self, oid, stamp_ns, control_points):
        """
        Take a stamped plan of ``oid``; return its (stamp ns, path).

        Raises
        ------
        ValueError
            The control points are not (n >= 1, 6, 2) finite values, or ``build`` refuses
            them.

        """
        cp = np.asarray(control_points, dtype=float)
        if cp.ndim != 3 or cp.shape[1:] != (6, 2) or cp.shape[0] < 1 or \
                not np.all(np.isfinite(cp)):
            raise ValueError(f'control points of shape {cp.shape} are not (n >= 1, 6, 2) '
                             'finite values')
        path = self._build(cp)
        held = self._held[oid]
        held.append((int(stamp_ns), path))
        del held[:-KEEP]
        return int(stamp_ns), path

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
