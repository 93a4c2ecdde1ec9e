"""
The paper's printed decision of section 2.3 at one instant, as plain values (for reports).

What ``uav-mission`` writes under ``paper_method`` in its result: the printed decision
(:func:`vo_avoider.interrupt.decide`) and the predicted clearance of its path
(:func:`vo_avoider.verify.verify_decision`) at the first detection, whatever decision rule the
avoider actually flies. The avoider keeps it (:class:`FirstDetection`) and publishes it in its
status (``paper_*`` values, :mod:`uav_common.avoider_status`). Plain floats, lists and
strings only.
"""

import math

import numpy as np

from vo_avoider.interrupt import decide
from vo_avoider.verify import verify_decision

_SIDES = {1: 'anticlockwise', -1: 'clockwise'}


def printed_decision(pose, speed, positions, velocities, radii, config, goal=None,
                     kappa_start=0.0, t=0.0):
    """
    Return the printed method's decision at ``pose`` as a dict of plain values.

    Parameters
    ----------
    pose : (float, float, float)
        UAV (x [m], y [m], heading [rad]).
    speed : float
        UAV speed [m/s], > 0.
    positions, velocities : array_like, shape (n, 2)
        Obstacles in range [m], [m/s].
    radii : array_like, shape (n,)
        R_i = R_obstacle + R_s [m].
    config : AvoiderConfig
        turn_side_rule, q_margin, q_heading and the verification settings.
    goal : (float, float, float), optional
        Mission goal; with it the printed path's predicted clearance is computed.
    kappa_start : float
        Curvature flown [1/m].
    t : float
        Time of the state [s].

    Returns
    -------
    dict
        ``needed``, ``interrupt_point`` [x, y], ``turn_angle_deg`` (None if inf), ``side``,
        ``predicted_clearance_m`` (None without a goal), or ``error`` with the reason.

    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    x, y, heading = (float(v) for v in pose)
    try:
        d = decide((x, y), heading, speed, pos, vel, rad, config)
    except ValueError as err:
        return {'error': str(err)}
    out = {'needed': bool(d.needed), 'interrupt_point': [float(v) for v in d.q],
           'turn_angle_deg': math.degrees(d.alpha) if math.isfinite(d.alpha) else None,
           'side': _SIDES.get(d.side, 'none'), 'predicted_clearance_m': None}
    if d.needed and goal is not None:
        try:
            v = verify_decision(d, (x, y, heading), speed, t, goal, pos, vel, rad, config,
                                kappa_start=kappa_start)
            out['predicted_clearance_m'] = float(v.printed.clearance)
        except (ValueError, ArithmeticError) as err:
            out['verify_error'] = str(err)
    return out


class FirstDetection:
    """
    The printed decision at the first detection, for reports (one per avoider, kept).

    The first detection is the first step with an obstacle in range whose printed decision
    says an avoidance is needed (a collision course, section 2.3); until then the decision is
    taken again at every step with an obstacle in range (``needed`` false), and
    ``first_in_range_time_s`` is the first of those steps. Whatever decision rule the avoider
    flies, this is what the paper's method would have decided there (``uav-mission``'s
    result ``paper_method``, read from the avoider's status).

    Attributes
    ----------
    report : dict or None
        :func:`printed_decision`'s values plus ``detection_time_s``, ``detection_point`` [x, y]
        [m] and ``first_in_range_time_s``; None before any obstacle was in range.

    """

    def __init__(self):
        self.report = None

    def update(self, t, pose, speed, positions, velocities, radii, config, goal=None,
               kappa_start=0.0):
        """
        Take one step with obstacles in range (arguments of :func:`printed_decision`).

        Returns
        -------
        bool
            True for the first report and for the one that says an avoidance is needed (the
            moments a reader must hear of; the steps between only move the detection on).

        """
        if self.report is not None and self.report.get('needed', True):
            return False
        new = self.report is None
        first = t if new else self.report['first_in_range_time_s']
        out = {'detection_time_s': float(t), 'detection_point': [float(pose[0]),
                                                                 float(pose[1])]}
        out.update(printed_decision(pose, speed, positions, velocities, radii, config,
                                    goal=goal, kappa_start=kappa_start, t=t))
        out['first_in_range_time_s'] = float(first)
        self.report = out
        return new or bool(out.get('needed', True))
