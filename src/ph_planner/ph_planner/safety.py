"""
Safety constraints of section 2.1, evaluated exactly on PH paths.

- Constraint 3), a known circular obstacle: d(obstacle, UAV) >= R_obstacle + R_s. The squared
  distance |r(t) - c|^2 is a polynomial of degree 10 on each segment, so its minimum is at an end
  or at a real root of its degree-9 derivative 2 Re((r - c) conj(r')).
- A moving obstacle seen by a UAV flying the path at constant speed v from time t0: the UAV is at
  arc length s at time t0 + s / v, and s(t) is itself a quintic in the curve parameter, so the
  obstacle's position c0 + v_o (t0 + s(t) / v - t_ref) is a quintic too, and the same root test
  is exact (this is what the avoider's space-time verification uses).
- Constraint 2), two UAVs on two time-parametrized paths: R_si and R_sj must not meet. The two
  parameters are related through the inverse arc-length maps, which are not polynomial, so the
  separation is bracketed on a time grid fine enough that no local minimum can hide between
  nodes, and every bracket is refined with Brent's method to 1e-9 s.
"""

from dataclasses import dataclass
import math

import numpy as np
from numpy.polynomial import polynomial as P
from scipy.optimize import minimize_scalar

from ph_planner.poly import B2M_5

_ROOT_IMAG_TOL = 1e-7


@dataclass(frozen=True)
class Clearance:
    """
    Closest approach between a path and an obstacle or another path.

    Attributes
    ----------
    distance : float
        Minimum centre distance [m].
    required : float
        R_obstacle + R_s (or R_si + R_sj) [m].
    s : float
        Arc length on the (first) path where it occurs [m].
    time : float
        Time at which it occurs [s] (NaN-free: 0.0 for static obstacles).
    point : tuple of float
        (x, y) of the UAV there [m].
    other : tuple of float
        (x, y) of the obstacle centre (or the other UAV) then [m].

    """

    distance: float
    required: float
    s: float
    time: float
    point: tuple
    other: tuple

    @property
    def margin(self):
        """Distance - required [m]; negative where the constraint is violated."""
        return self.distance - self.required

    @property
    def violated(self):
        return self.distance < self.required


def _segment_power(curve):
    """Complex power coefficients (low first) of r(t) and of s(t) (real) on one segment."""
    cp = curve.control_points
    z = cp[:, 0] + 1j * cp[:, 1]
    return B2M_5 @ z, B2M_5 @ curve.arc_length_coefficients


def _min_of_poly_distance(d):
    """
    Minimum of |d(t)| over [0, 1] for a complex power polynomial d; return (value, t).

    Candidates: the ends and the real roots in (0, 1) of d/dt |d|^2 = 2 Re(d conj(d')).

    """
    dd = P.polyder(d)
    g = P.polymul(d, np.conj(dd)).real
    ts = [0.0, 1.0]
    g = np.trim_zeros(g, 'b')
    if g.size > 1:
        r = np.roots(g[::-1])
        r = r[np.abs(r.imag) <= _ROOT_IMAG_TOL * (1.0 + np.abs(r.real))].real
        ts += [t for t in r if 0.0 < t < 1.0]
    ts = np.array(ts)
    vals = np.abs(P.polyval(ts, d))
    i = int(np.argmin(vals))
    return float(vals[i]), float(ts[i])


def min_distance_to_circle(path, center, radius_obstacle, radius_safety):
    """
    Exact minimum distance from a PH path to a static obstacle centre (constraint 3).

    Parameters
    ----------
    path : PHPath
        The planned path.
    center : array_like, shape (2,)
        Obstacle centre [m].
    radius_obstacle, radius_safety : float
        R_obstacle and R_s [m], >= 0.

    Returns
    -------
    Clearance

    """
    c = _point(center, 'center')
    required = _radius_sum(radius_obstacle, radius_safety)
    best = None
    for k, seg in enumerate(path.segments):
        r, _ = _segment_power(seg)
        d = r.copy()
        d[0] -= c
        val, t = _min_of_poly_distance(d)
        if best is None or val < best[0]:
            best = (val, k, t)
    val, k, t = best
    s = path.breaks[k] + float(path.segments[k].arc_length(t))
    x, y = path.segments[k].point(t)
    return Clearance(val, required, s, 0.0, (float(x), float(y)), (c.real, c.imag))


def min_distance_to_moving_circle(path, speed, t0, center, velocity, t_ref, radius_obstacle,
                                  radius_safety, s0=0.0):
    """
    Exact minimum separation between a UAV flying ``path`` and a constant-velocity obstacle.

    Parameters
    ----------
    path : PHPath
        The path the UAV flies.
    speed : float
        UAV ground speed along the path [m/s], > 0.
    t0 : float
        Time at which the UAV is at arc length ``s0`` [s].
    center, velocity : array_like, shape (2,)
        Obstacle position at time ``t_ref`` [m] and its velocity [m/s].
    t_ref : float
        Time of ``center`` [s].
    radius_obstacle, radius_safety : float
        R_obstacle and R_s [m].
    s0 : float
        Arc length where the UAV is at t0 [m]; the part of the path before it is ignored.

    Returns
    -------
    Clearance
        With ``time`` the instant of closest approach.

    Notes
    -----
    On segment k the UAV is at r_k(t) at time t0 + (S_k + s_k(t) - s0) / v, so the offset
    r_k(t) - c0 - v_o (t0 - t_ref + (S_k + s_k(t) - s0) / v) is a complex quintic in t.

    """
    speed = float(speed)
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f'speed={speed!r} must be a finite value > 0 [m/s]')
    c = _point(center, 'center')
    vo = _point(velocity, 'velocity')
    required = _radius_sum(radius_obstacle, radius_safety)
    best = None
    for k, seg in enumerate(path.segments):
        lo_s, hi_s = path.breaks[k], path.breaks[k + 1]
        if hi_s <= s0:
            continue
        r, sp = _segment_power(seg)
        # obstacle position as a polynomial in the segment parameter
        tau = sp / speed                                 # time since segment start, as poly
        tau = tau.astype(complex)
        tau[0] += float(t0) - float(t_ref) + (lo_s - s0) / speed
        d = r - vo * tau
        d[0] -= c
        if lo_s < s0:   # partial segment: restrict to t >= t(s0)
            t_lo = float(seg.parameter_at(s0 - lo_s))
            val, t = _min_on_interval(d, t_lo)
        else:
            val, t = _min_of_poly_distance(d)
        if best is None or val < best[0]:
            best = (val, k, t, d)
    if best is None:
        raise ValueError(f's0={s0} is beyond the end of the path (length {path.length} m)')
    val, k, t, d = best
    seg = path.segments[k]
    s = path.breaks[k] + float(seg.arc_length(t))
    time = float(t0) + (s - s0) / speed
    x, y = seg.point(t)
    o = c + vo * (time - float(t_ref))
    return Clearance(val, required, s, time, (float(x), float(y)), (o.real, o.imag))


def _min_on_interval(d, t_lo):
    dd = P.polyder(d)
    g = np.trim_zeros(P.polymul(d, np.conj(dd)).real, 'b')
    ts = [t_lo, 1.0]
    if g.size > 1:
        r = np.roots(g[::-1])
        r = r[np.abs(r.imag) <= _ROOT_IMAG_TOL * (1.0 + np.abs(r.real))].real
        ts += [t for t in r if t_lo < t < 1.0]
    ts = np.array(ts)
    vals = np.abs(P.polyval(ts, d))
    i = int(np.argmin(vals))
    return float(vals[i]), float(ts[i])


def min_separation(path_a, speed_a, path_b, speed_b, radius_a, radius_b, t_start_b=0.0):
    """
    Minimum separation of two UAVs flying two PH paths at constant speeds (constraint 2).

    UAV a starts its path at time 0, UAV b at ``t_start_b``; each holds its end point after
    arriving. Returns the Clearance (``s`` on path a) against R_si + R_sj.

    Notes
    -----
    The time grid has spacing h = min(1, R / (v_a + v_b)) / 4 with R the smaller of the two
    radii and 1 m, so that the distance changes by at most R/4 between nodes; every local
    minimum on the grid that can still hold the global one (its node value within (v_a + v_b) h
    of the best found) is refined with Brent's method (xtol 1e-9 s).

    """
    grid = _SeparationGrid(path_a, speed_a, path_b, speed_b, radius_a, radius_b, t_start_b)
    times, dvals, n = grid.times, grid.dvals, grid.times.size
    cands = [int(np.argmin(dvals))]
    interior = np.flatnonzero((dvals[1:-1] <= dvals[:-2]) & (dvals[1:-1] <= dvals[2:])) + 1
    cands += interior.tolist()
    best_t = times[cands[0]]
    # the distance changes by at most (v_a + v_b) h between nodes, so a bracket whose node is
    # farther than that above the best value found cannot hold the minimum: it is skipped
    best_d = float(grid.dist(best_t))
    slack = (speed_a + speed_b) * grid.h + 2.0 * grid.chord_err
    for i in sorted(set(cands), key=lambda k: dvals[k]):
        if dvals[i] - slack > best_d:
            break
        lo, hi = times[max(i - 1, 0)], times[min(i + 1, n - 1)]
        if hi <= lo:
            continue
        res = minimize_scalar(lambda t: float(grid.dist(t)), bounds=(lo, hi), method='bounded',
                              options={'xatol': 1e-9})
        if res.fun < best_d:
            best_t, best_d = float(res.x), float(res.fun)
    xa, ya, xb, yb = (float(v) for v in grid.positions(best_t))
    return Clearance(float(best_d), grid.required, float(min(best_t * speed_a, path_a.length)),
                     float(best_t), (xa, ya), (xb, yb))


def separation_margin_bound(path_a, speed_a, path_b, speed_b, radius_a, radius_b,
                            t_start_b=0.0):
    """
    Return a proven lower bound of ``min_separation(...).margin`` [m], from its grid alone.

    The grid of :func:`min_separation` (node spacing at most h, each value within the chord
    error of the exact distance) without the refinement: between two nodes the distance
    changes by at most (v_a + v_b) h / 2 from the nearer one, so the exact minimum is at least
    the smallest node value less that and twice the chord error (the slack the refinement
    uses). It costs the grid alone (about 0.35 ms against 1.2-1.6 ms for a refined pair in
    a profile of the 8-vehicle circle swap); the fleet planner asks it first and refines only
    the pairs it cannot prove clear
    (:func:`ph_planner.fleet.plan_fleet`).
    """
    grid = _SeparationGrid(path_a, speed_a, path_b, speed_b, radius_a, radius_b, t_start_b)
    return float(np.min(grid.dvals) - 0.5 * (speed_a + speed_b) * grid.h
                 - 2.0 * grid.chord_err - grid.required)


class _SeparationGrid:
    """The time grid of :func:`min_separation` and the exact distance (one place for both)."""

    def __init__(self, path_a, speed_a, path_b, speed_b, radius_a, radius_b, t_start_b):
        for name, v in (('speed_a', speed_a), ('speed_b', speed_b)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f'{name}={v!r} must be a finite value > 0 [m/s]')
        self.required = _radius_sum(radius_a, radius_b)
        self.path_a, self.speed_a, self.path_b, self.speed_b = path_a, speed_a, path_b, speed_b
        self.t_start_b = t_start_b
        t_end = max(path_a.length / speed_a, t_start_b + path_b.length / speed_b)
        scale = max(min(radius_a, radius_b), 1.0)
        self.h = min(1.0, scale / (speed_a + speed_b)) / 4.0
        n = int(math.ceil(t_end / self.h)) + 1
        self.times = times = np.linspace(0.0, t_end, n)
        # grid values from each path's 1 m arc-length samples, linearly interpolated: a chord
        # of length l deviates from the curve by at most l^2 kappa / 8 (the swept bound), so
        # each grid value is within ``chord_err`` of the exact one; the refinement is exact
        spacing = 1.0
        self.chord_err = spacing ** 2 * (path_a.max_abs_curvature()
                                         + path_b.max_abs_curvature()) / 8.0

        def grid_positions(path, s):
            table = path.samples(spacing)
            return (np.interp(s, table[:, 0], table[:, 1]),
                    np.interp(s, table[:, 0], table[:, 2]))

        xa, ya = grid_positions(path_a, np.clip(times * speed_a, 0, path_a.length))
        xb, yb = grid_positions(path_b, np.clip((times - t_start_b) * speed_b, 0,
                                                path_b.length))
        self.dvals = np.hypot(xa - xb, ya - yb)

    def positions(self, t):
        t = np.asarray(t, dtype=float)
        xa, ya, _, _ = self.path_a.evaluate(np.clip(t * self.speed_a, 0, self.path_a.length))
        xb, yb, _, _ = self.path_b.evaluate(np.clip((t - self.t_start_b) * self.speed_b, 0,
                                                    self.path_b.length))
        return xa, ya, xb, yb

    def dist(self, t):
        xa, ya, xb, yb = self.positions(t)
        return np.hypot(xa - xb, ya - yb)


def _point(value, name):
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be a finite (x, y) pair, got {np.asarray(value)!r}')
    return complex(arr[0], arr[1])


def _radius_sum(a, b):
    a, b = float(a), float(b)
    if not (math.isfinite(a) and math.isfinite(b) and a >= 0 and b >= 0):
        raise ValueError(f'radii must be finite and >= 0, got {a} and {b} [m]')
    return a + b


#: Arc-length spacing [m] of :func:`swept_clearance`: with kappa <= 0.01 1/m its proven error
#: bound spacing^2 kappa_max / 8 is 5 mm.
SWEPT_SPACING = 2.0


@dataclass(frozen=True, eq=False)
class SweptClearance:
    """
    Lower bound of the space-time clearance of a path flown against moving circles.

    Attributes
    ----------
    clearance : float
        min over the obstacles and the flight of (distance - radius_j), minus ``error`` [m]: a
        value no larger than the exact minimum (inf without obstacles).
    error : float
        The proven bound subtracted [m] (spacing^2 max|kappa| / 8).
    worst : int
        Index of the obstacle that sets it (-1 without obstacles).
    time : float
        Time of the closest approach [s] (of the sampled, piecewise-linear flight).
    s : float
        Arc length there [m].
    per_obstacle : ndarray, shape (n,)
        Lower bound of each obstacle's clearance [m].

    """

    clearance: float
    error: float
    worst: int
    time: float
    s: float
    per_obstacle: np.ndarray


def segment_distances(a, b):
    """
    Return the distance from the origin to each segment [a, b] and the parameter u of it.

    ``a``, ``b``: arrays (..., 2). u in [0, 1] is where on the segment the minimum lies.

    """
    d = b - a
    dd = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
    ad = a[..., 0] * d[..., 0] + a[..., 1] * d[..., 1]
    u = np.clip(np.where(dd > 0.0, -ad / np.where(dd > 0.0, dd, 1.0), 0.0), 0.0, 1.0)
    return np.hypot(a[..., 0] + u * d[..., 0], a[..., 1] + u * d[..., 1]), u


def swept_clearance(path, speed, t0, positions, velocities, radii, s0=0.0, horizon=math.inf,
                    spacing=SWEPT_SPACING, stride=1):
    """
    Lower bound of the clearance of a UAV flying ``path`` from arc ``s0`` at time ``t0``.

    Parameters
    ----------
    path : PHPath
        The path; the UAV flies it at constant ``speed`` from ``s0`` (the part before ``s0``
        is ignored) and stops being checked at its end.
    speed : float
        Ground speed along the path [m/s], > 0.
    t0 : float
        Time at which the UAV is at ``s0`` [s]; the obstacle positions hold at ``t0``.
    positions, velocities : array_like, shape (n, 2)
        Obstacle centres at ``t0`` [m] and their constant velocities [m/s].
    radii : array_like, shape (n,)
        Required centre distances R_obstacle + R_s (+ any margin) [m].
    s0 : float
        Arc length of the UAV at ``t0`` [m].
    horizon : float
        Only the next ``horizon`` seconds of the flight are checked [s].
    spacing : float
        Arc-length spacing of the path's cached samples [m].
    stride : int
        Use every ``stride``-th sample (the bound is then that of spacing * stride): a cheap
        check that shares the samples of a fine one.

    Returns
    -------
    SweptClearance

    Notes
    -----
    The offset d(t) = r(s0 + v (t - t0)) - o_j(t) has d'' = v^2 r''(s), |r''(s)| = |kappa|, so
    between samples h = spacing / v apart the piecewise-linear interpolant of d is within
    h^2 max|d''| / 8 = spacing^2 max|kappa| / 8 of it. The distance from the origin to each
    interpolating segment is closed form, so the bound returned is at most that much below the
    exact minimum of :func:`min_distance_to_moving_circle` and never above it (a test checks
    both against the exact root-based value).

    """
    speed = float(speed)
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f'speed={speed!r} must be a finite value > 0 [m/s]')
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    n = rad.size
    if n == 0:
        return SweptClearance(math.inf, 0.0, -1, float(t0), float(s0), np.zeros(0))
    smp = path.samples(spacing)
    if stride > 1:
        smp = smp[::int(stride)]
    s_all = smp[:, 0]
    s0 = min(max(float(s0), 0.0), path.length)
    s_end = min(path.length, s0 + speed * horizon) if math.isfinite(horizon) else path.length
    i0 = int(np.searchsorted(s_all, s0, side='right'))
    i1 = int(np.searchsorted(s_all, s_end, side='left'))
    hx, hy, _, _ = path.evaluate(s0)
    tx, ty, _, _ = path.evaluate(s_end)
    s = np.concatenate(([s0], s_all[i0:i1], [s_end]))
    x = np.concatenate(([hx], smp[i0:i1, 1], [tx]))
    y = np.concatenate(([hy], smp[i0:i1, 2], [ty]))
    tau = ((s - s0) / speed)[:, None]                               # (m, 1)
    rx = x[:, None] - (pos[:, 0] + vel[:, 0] * tau)                  # (m, n)
    ry = y[:, None] - (pos[:, 1] + vel[:, 1] * tau)
    ax, ay = rx[:-1], ry[:-1]
    ex, ey = rx[1:] - ax, ry[1:] - ay
    ee = ex * ex + ey * ey
    u = -(ax * ex + ay * ey) / np.maximum(ee, 1e-300)
    np.clip(u, 0.0, 1.0, out=u)
    seg = np.sqrt((ax + u * ex) ** 2 + (ay + u * ey) ** 2) - rad    # (m - 1, n)
    step = spacing * max(int(stride), 1)
    error = step * step * path.max_abs_curvature() / 8.0
    i = seg.argmin(axis=0)
    per = seg[i, np.arange(n)] - error
    j = int(per.argmin())
    k = int(i[j])
    t_best = float(tau[k, 0] + u[k, j] * (tau[k + 1, 0] - tau[k, 0]))
    return SweptClearance(float(per[j]), float(error), j, float(t0) + float(t_best),
                          s0 + speed * float(t_best), per)


#: [s] time step of :func:`paths_clearance`: its proven error dt^2 (v_a^2 kappa_a + v_b^2
#: kappa_b) / 8 is 0.2 m for two UAVs at 40 m/s on kappa_max = 0.01 1/m.
PAIR_TIME_STEP = 0.25


def paths_clearance(path_a, speed_a, s0_a, path_b, speed_b, s0_b, radius, horizon=math.inf,
                    spacing=SWEPT_SPACING, dt=PAIR_TIME_STEP):
    """
    Lower bound of the clearance of two UAVs flying two paths at constant speeds (constraint 2).

    At the same instant UAV a is at arc length ``s0_a`` of ``path_a`` and UAV b at ``s0_b`` of
    ``path_b``; both fly on at ``speed_a``, ``speed_b`` [m/s]. Over the next ``horizon``
    seconds, and only while both are on their paths (a UAV at the end of its path lands), the
    return value's ``clearance`` is no larger than min |r_a - r_b| - ``radius`` (R_si + R_sj,
    plus any margin). This is the prediction of cooperative traffic along its published path
    (intent, issue 13) where :func:`swept_clearance` predicts a straight line.

    Returns
    -------
    SweptClearance
        ``worst`` 0 (-1 when no common flight time is left), ``time`` of the closest approach
        from the given instant [s], ``s`` on path a there.

    Notes
    -----
    Positions come from each path's cached arc-length samples, linearly interpolated (a chord of
    length l deviates from the curve by at most l^2 max|kappa| / 8, the bound of
    :func:`swept_clearance`), at times k dt. The offset d(t) = r_a(s0_a + v_a t) - r_b(s0_b +
    v_b t) has |d''| <= v_a^2 max|kappa_a| + v_b^2 max|kappa_b|, so its piecewise-linear
    interpolant between the time nodes is within dt^2 of that over 8; the distance from the
    origin to each interpolating segment is closed form (:func:`segment_distances`). The error
    subtracted is the sum of the three bounds. A test checks the bound against a dense exact
    evaluation of both paths.

    """
    for name, v in (('speed_a', speed_a), ('speed_b', speed_b)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f'{name}={v!r} must be a finite value > 0 [m/s]')
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f'dt={dt!r} must be a finite value > 0 [s]')
    s0_a = min(max(float(s0_a), 0.0), path_a.length)
    s0_b = min(max(float(s0_b), 0.0), path_b.length)
    t_end = min((path_a.length - s0_a) / speed_a, (path_b.length - s0_b) / speed_b,
                float(horizon))
    if not t_end > 0.0:
        return SweptClearance(math.inf, 0.0, -1, 0.0, s0_a, np.zeros(0))
    n = max(int(math.ceil(t_end / dt)), 1)
    step = t_end / n
    t = np.arange(n + 1) * step
    ta, tb = path_a.samples(spacing), path_b.samples(spacing)
    sa, sb = s0_a + speed_a * t, s0_b + speed_b * t
    rel = np.stack([np.interp(sa, ta[:, 0], ta[:, 1]) - np.interp(sb, tb[:, 0], tb[:, 1]),
                    np.interp(sa, ta[:, 0], ta[:, 2]) - np.interp(sb, tb[:, 0], tb[:, 2])],
                   axis=1)
    d, u = segment_distances(rel[:-1], rel[1:])
    ka, kb = path_a.max_abs_curvature(), path_b.max_abs_curvature()
    error = (spacing * spacing * (ka + kb) / 8.0
             + step * step * (speed_a ** 2 * ka + speed_b ** 2 * kb) / 8.0)
    i = int(np.argmin(d))
    clearance = float(d[i]) - float(radius) - error
    t_best = float(t[i] + u[i] * step)
    return SweptClearance(clearance, float(error), 0, t_best, s0_a + speed_a * t_best,
                          np.array([clearance]))
