"""
Dubins paths: the shortest curvature-bounded path between two poses, as via poses for PH paths.

A Dubins path (L. E. Dubins, Amer. J. Math. 79, 1957) joins two poses with at most three
pieces, each a left turn (L), a right turn (R) at radius r, or a straight line (S); the
shortest one is among LSL, RSR, LSR, RSL, RLR and LRL. Formulas of A. M. Shkel and
V. Lumelsky, "Classification of the Dubins set", Robotics and Autonomous Systems 34 (2001),
in normalized coordinates (d = D / r, alpha and beta the headings relative to the chord).

The planner uses it to place via poses where a single PH quintic between two poses cannot meet
kappa_max (a turn back towards a goal behind the UAV): a Dubins path at a radius somewhat
larger than 1 / kappa_max is cut into pieces of at most a quarter turn, and consecutive poses
are joined by PH quintics, each of which then turns by at most 90 deg over a chord that allows
it (``tests/ph_planner/test_dubins.py`` checks the end poses and the lengths).
"""

import math

import numpy as np

TWO_PI = 2.0 * math.pi
WORDS = ('LSL', 'RSR', 'LSR', 'RSL', 'RLR', 'LRL')


def _mod(a):
    return a % TWO_PI


def _words(alpha, beta, d):
    """Yield (word, t, p, q) of every feasible Dubins word (normalized lengths)."""
    sa, ca, sb, cb = math.sin(alpha), math.cos(alpha), math.sin(beta), math.cos(beta)
    cab = math.cos(alpha - beta)
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
    if p2 >= 0.0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        yield 'LSL', _mod(-alpha + tmp), math.sqrt(p2), _mod(beta - tmp)
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
    if p2 >= 0.0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        yield 'RSR', _mod(alpha - tmp), math.sqrt(p2), _mod(-beta + tmp)
    p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
    if p2 >= 0.0:
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        yield 'LSR', _mod(-alpha + tmp), p, _mod(-_mod(beta) + tmp)
    p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)
    if p2 >= 0.0:
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        yield 'RSL', _mod(alpha - tmp), p, _mod(beta - tmp)
    tmp = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1.0:
        p = _mod(TWO_PI - math.acos(tmp))
        t = _mod(alpha - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
        yield 'RLR', t, p, _mod(alpha - beta - t + p)
    tmp = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if abs(tmp) <= 1.0:
        p = _mod(TWO_PI - math.acos(tmp))
        t = _mod(-alpha - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
        yield 'LRL', t, p, _mod(_mod(beta) - alpha - t + p)


def _advance(pose, kind, length, radius):
    """Pose after flying ``length`` [m] of piece ``kind`` ('L', 'R', 'S') from ``pose``."""
    x, y, h = pose
    if kind == 'S':
        return (x + length * math.cos(h), y + length * math.sin(h), h)
    s = 1.0 if kind == 'L' else -1.0
    dh = s * length / radius
    return (x + s * radius * (math.sin(h + dh) - math.sin(h)),
            y + s * radius * (-math.cos(h + dh) + math.cos(h)), h + dh)


def shortest(start, goal, radius):
    """
    Return the shortest Dubins path from ``start`` to ``goal`` (poses x, y, heading).

    Returns
    -------
    (str, tuple of float)
        The word ('LSR', ...) and the three piece lengths [m]; their sum is the length.

    Raises
    ------
    ValueError
        Non-finite poses or radius <= 0.

    """
    x0, y0, h0 = (float(v) for v in start)
    x1, y1, h1 = (float(v) for v in goal)
    if not all(math.isfinite(v) for v in (x0, y0, h0, x1, y1, h1)):
        raise ValueError(f'start={start!r} and goal={goal!r} must be finite poses')
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f'radius={radius!r} must be a finite value > 0 [m]')
    dx, dy = x1 - x0, y1 - y0
    d = math.hypot(dx, dy) / radius
    theta = _mod(math.atan2(dy, dx)) if d > 0.0 else 0.0
    alpha, beta = _mod(h0 - theta), _mod(h1 - theta)
    best = None
    for word, t, p, q in _words(alpha, beta, d):
        total = t + p + q
        if best is None or total < best[1]:
            best = (word, total, (t * radius, p * radius, q * radius))
    if best is None:       # cannot happen for finite input (LSL or RSR always exists)
        raise ValueError('no Dubins word found')
    return best[0], best[2]


#: Via poses closer than this fraction of the turn radius (along the Dubins path) to the
#: previous one or to the goal are dropped: their leg would be a few metres long, too short
#: for a curvature ramp (a G2 join needs ~10 m at the default kappa_rate_max), and the PH
#: segment across the merged pieces turns at most a little more than ``max_turn``.
MIN_GAP_FRACTION = 0.25


def via_poses(start, goal, radius, max_turn=math.pi / 2.0, min_piece=1e-6, min_gap=None):
    """
    Return the poses strictly between ``start`` and ``goal`` along their shortest Dubins path.

    Each turn is cut into pieces of at most ``max_turn`` [rad]; every piece end (turn ends,
    straight ends) is a pose, shape (m, 3). Pieces shorter than ``min_piece`` [m] are merged,
    and a pose less than ``min_gap`` [m] of path after the previous pose (or the start) or
    before the goal is left out (default MIN_GAP_FRACTION x ``radius``).

    """
    gap = MIN_GAP_FRACTION * float(radius) if min_gap is None else float(min_gap)
    word, lengths = shortest(start, goal, radius)
    total = float(sum(lengths))
    pose = tuple(float(v) for v in start)
    out = []
    done = last = 0.0
    for kind, length in zip(word, lengths, strict=True):
        if length <= min_piece:
            continue
        if kind == 'S':
            pieces = 1
        else:
            pieces = max(1, int(math.ceil(length / radius / max_turn - 1e-9)))
        for _ in range(pieces):
            pose = _advance(pose, kind, length / pieces, radius)
            done += length / pieces
            if done - last >= gap and total - done >= max(gap, min_piece):
                out.append(pose)
                last = done
    arr = np.array(out, dtype=float).reshape(-1, 3)
    arr[:, 2] = np.arctan2(np.sin(arr[:, 2]), np.cos(arr[:, 2]))
    return arr


def end_pose(start, word, lengths, radius):
    """Fly a Dubins path from ``start``; return its end pose (a check of :func:`shortest`)."""
    pose = tuple(float(v) for v in start)
    for kind, length in zip(word, lengths, strict=True):
        pose = _advance(pose, kind, length, radius)
    return pose


def turning(word, lengths, radius):
    """Return the total turning |angle| of a Dubins path's arcs [rad]."""
    return sum(length / radius for kind, length in zip(word, lengths, strict=True)
               if kind != 'S')


#: [rad] total turning of a leg's shortest Dubins path beyond which :func:`route_poses`
#: inserts via poses (its default; the avoider's screening prices first legs by the same rule).
ROUTE_SINGLE_TURN = math.pi / 2.0


def route_poses(poses, radius, max_single_turn=ROUTE_SINGLE_TURN, return_index=False):
    """
    Insert Dubins via poses between consecutive ``poses`` (n, 3) where one PH segment may fail.

    A leg whose shortest Dubins path at ``radius`` turns by more than ``max_single_turn`` in
    total gets the via poses of :func:`via_poses`; other legs are left as they are. Returns
    the poses with the vias inserted, shape (m, 3), first and last unchanged, and with
    ``return_index`` also where each of the given poses now is (n,).

    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    out = [poses[0]]
    where = [0]
    for a, b in zip(poses[:-1], poses[1:], strict=True):
        word, lengths = shortest(a, b, radius)
        if turning(word, lengths, radius) > max_single_turn:
            out.extend(via_poses(a, b, radius))
        where.append(len(out))
        out.append(b)
    arr = np.array(out, dtype=float)
    return (arr, np.array(where)) if return_index else arr


def sample(start, word, lengths, radius, spacing):
    """
    Return points (m, 2) every ``spacing`` metres along a Dubins path, and their arc lengths.

    The last point is the path's end.

    """
    total = float(sum(lengths))
    s = np.append(np.arange(0.0, total, float(spacing)), total)
    out = np.empty((s.size, 2))
    x, y, h = (float(v) for v in start)
    done = 0.0
    for kind, length in zip(word, lengths, strict=True):
        m = (s >= done) & (s <= done + length)
        u = s[m] - done
        if kind == 'S':
            out[m, 0] = x + u * math.cos(h)
            out[m, 1] = y + u * math.sin(h)
        else:
            sgn = 1.0 if kind == 'L' else -1.0
            hh = h + sgn * u / radius
            out[m, 0] = x + sgn * radius * (np.sin(hh) - math.sin(h))
            out[m, 1] = y + sgn * radius * (math.cos(h) - np.cos(hh))
        x, y, h = _advance((x, y, h), kind, length, radius)
        done += length
    return out, s
