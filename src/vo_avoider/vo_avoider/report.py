"""
The paper's printed decision of section 2.3 at one instant, as plain values (for reports).

What ``uav-mission`` writes under ``paper_method`` in its result: the printed decision
(:func:`vo_avoider.interrupt.decide`) and the predicted clearance of its path
(:func:`vo_avoider.verify.verify_decision`) at the first detection, whatever decision rule the
avoider actually flies. Plain floats, lists and strings only.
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


def format_free_bands(intervals):
    """
    Text of the free heading bands for the avoider's status (``free_bands`` value).

    ``intervals`` is :meth:`vo_avoider.bands.Bands.conflict_intervals`: (sense, delta_lo,
    delta_hi) with sense +1 anticlockwise (L) or -1 clockwise (R) and the course changes [rad].
    Written as ``L+0..+120;R-5..-90`` (degrees); :func:`parse_free_bands` reads it back.

    """
    return ';'.join(f'{"L" if s > 0 else "R"}{math.degrees(a):+.0f}..{math.degrees(b):+.0f}'
                    for s, a, b in intervals)


def parse_free_bands(text):
    """Inverse of :func:`format_free_bands`: list of (sense, delta_lo, delta_hi) [rad]."""
    out = []
    for item in (text or '').split(';'):
        item = item.strip()
        if len(item) < 2 or item[0] not in 'LR' or '..' not in item:
            continue
        lo, _, hi = item[1:].partition('..')
        try:
            a, b = math.radians(float(lo)), math.radians(float(hi))
        except ValueError:
            continue
        if math.isfinite(a) and math.isfinite(b):
            out.append((1 if item[0] == 'L' else -1, a, b))
    return out
