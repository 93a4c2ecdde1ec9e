"""
Collision cones of section 2.3: the collision test, t_c, the miss distance and the turn angles.

Conventions (REP-103, world ``map``): positions [m], velocities [m/s], angles [rad] measured
anticlockwise from +x. For obstacle i seen from the UAV:

- p_i = O_i - P_u, the obstacle's position relative to the UAV, d_i = |p_i|;
- w_i = v_u - v_oi, the UAV's velocity relative to the obstacle (the relative motion is
  p_i(t) = p_i - w_i t);
- R_i = R_obstacle + R_s, the combined radius (section 2.1, constraint 3);
- the collision cone is the set of relative velocities whose ray from the UAV meets the disc of
  radius R_i about O_i: the cone of axis p_i and half-angle gamma_i = asin(R_i / d_i).

Every array function is vectorized over the obstacles (shape (n,)), so that 1000 obstacles cost
one numpy pass.
"""

from dataclasses import dataclass
import enum
import math

import numpy as np

from uav_common.angles import wrap_angle

TWO_PI = 2.0 * math.pi

#: |w| below this fraction of (|v_u| + |v_o|) counts as zero relative velocity.
REL_SPEED_EPS = 1e-12


class ConeStatus(enum.IntEnum):
    """
    Outcome of the collision-cone test for one obstacle (explicit cases, never NaN).

    COLLIDING: the relative velocity is strictly inside the cone; t_c is finite and > 0.
    CLEAR: approaching, but the relative-motion line passes at >= R_i (a grazing line, exactly
    on the cone boundary, counts as clear).
    RECEDING: the distance does not decrease (p . w <= 0).
    NO_RELATIVE_MOTION: w = 0; the distance stays d_i forever.
    INSIDE: d_i <= R_i already; the cone is undefined (its half-angle would be >= pi/2).
    """

    COLLIDING = 0
    CLEAR = 1
    RECEDING = 2
    NO_RELATIVE_MOTION = 3
    INSIDE = 4


def _readonly(a):
    a = np.array(a, dtype=float, copy=True)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class ConeReport:
    """
    Collision-cone quantities of n obstacles, each an array of shape (n,).

    Attributes
    ----------
    status : ndarray of int
        :class:`ConeStatus` per obstacle.
    distance : ndarray
        d_i = |O_i - P_u| [m].
    bearing : ndarray
        Direction of p_i, the cone axis [rad].
    half_angle : ndarray
        gamma_i = asin(R_i / d_i) [rad]; pi/2 for INSIDE (the cone becomes the half-plane of
        approaching relative velocities, used for the turn angles).
    time_to_collision : ndarray
        t_ci [s]: first root of |p_rel + v_rel t| = R_i for COLLIDING, 0 for INSIDE, inf
        otherwise.
    miss_distance : ndarray
        Closest-approach distance over t >= 0 [m]: the distance of the relative-motion line
        when approaching, d_i when receding or without relative motion.
    time_closest : ndarray
        Time of the closest approach [s] (0 when receding or without relative motion).

    """

    status: np.ndarray
    distance: np.ndarray
    bearing: np.ndarray
    half_angle: np.ndarray
    time_to_collision: np.ndarray
    miss_distance: np.ndarray
    time_closest: np.ndarray

    @property
    def colliding(self):
        """Boolean mask of the COLLIDING obstacles."""
        return self.status == ConeStatus.COLLIDING


def _vec2(value, name):
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be a finite (x, y) pair, got {np.asarray(value)!r}')
    return arr


def check_obstacles(positions, velocities, radii):
    """
    Validate obstacle arrays and return them as float arrays of shapes (n, 2), (n, 2), (n,).

    Raises
    ------
    ValueError
        Shapes that do not agree, non-finite entries, or a radius <= 0.

    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    n = pos.shape[0]
    if vel.shape != (n, 2) or rad.shape != (n,):
        raise ValueError(f'positions, velocities and radii must have shapes (n, 2), (n, 2), '
                         f'(n,); got {pos.shape}, {vel.shape}, {rad.shape}')
    for name, arr in (('positions', pos), ('velocities', vel), ('radii', rad)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f'{name} must be finite, got {arr.tolist()}')
    if np.any(rad <= 0.0):
        raise ValueError(f'radii must be > 0 [m], got {rad.tolist()}')
    return pos, vel, rad


def heading_velocity(speed, heading):
    """Return the velocity (v cos theta, v sin theta) [m/s] for a speed and heading."""
    return np.array([speed * math.cos(heading), speed * math.sin(heading)])


def collision_cones(uav_position, uav_velocity, positions, velocities, radii):
    """
    Run the collision-cone test for n obstacles.

    Parameters
    ----------
    uav_position, uav_velocity : array_like, shape (2,)
        P_u [m] and v_u [m/s].
    positions, velocities : array_like, shape (n, 2)
        O_i [m] and v_oi [m/s], at the same instant as P_u.
    radii : array_like, shape (n,)
        Combined radii R_i = R_obstacle + R_s [m], > 0.

    Returns
    -------
    ConeReport

    Raises
    ------
    ValueError
        Bad shapes, non-finite values or non-positive radii.

    Notes
    -----
    Section 2.3 (figure 1): the obstacle is on a collision course when the relative velocity
    w = v_u - v_o lies inside the cone of axis p = O - P_u and half-angle asin(R / d). The time
    to collision is the first root of |p - w t|^2 = R^2,

        t_c = (d^2 - R^2) / (p.w + sqrt((p.w)^2 - |w|^2 (d^2 - R^2))),

    the cancellation-free form of (p.w - sqrt(...)) / |w|^2. The paper's d_i ("the minimum
    distance between the obstacle and the UAV along the relative velocity direction") is the
    miss distance |p x w| / |w|.

    """
    pu = _vec2(uav_position, 'uav_position')
    vu = _vec2(uav_velocity, 'uav_velocity')
    pos, vel, rad = check_obstacles(positions, velocities, radii)
    p = pos - pu
    w = vu - vel
    d = np.hypot(p[:, 0], p[:, 1])
    wn2 = np.einsum('ij,ij->i', w, w)
    wn = np.sqrt(wn2)
    pw = np.einsum('ij,ij->i', p, w)
    cross = p[:, 0] * w[:, 1] - p[:, 1] * w[:, 0]
    scale = np.linalg.norm(vu) + np.hypot(vel[:, 0], vel[:, 1])
    still = wn <= REL_SPEED_EPS * np.maximum(scale, 1.0)
    inside = d <= rad
    safe_wn = np.where(still, 1.0, wn)
    line = np.abs(cross) / safe_wn
    approaching = ~still & (pw > 0.0)
    status = np.full(d.shape, int(ConeStatus.RECEDING))
    status[approaching] = ConeStatus.CLEAR
    colliding = approaching & ~inside & (line < rad)
    status[colliding] = ConeStatus.COLLIDING
    status[still & ~inside] = ConeStatus.NO_RELATIVE_MOTION
    status[inside] = ConeStatus.INSIDE
    c = d * d - rad * rad
    disc = np.maximum(pw * pw - wn2 * c, 0.0)
    ttc = np.full(d.shape, math.inf)
    ttc[colliding] = c[colliding] / (pw[colliding] + np.sqrt(disc[colliding]))
    ttc[inside] = 0.0
    miss = np.where(approaching, line, d)
    t_closest = np.where(approaching, pw / np.where(approaching, wn2, 1.0), 0.0)
    half = np.full(d.shape, 0.5 * math.pi)
    out = ~inside
    half[out] = np.arcsin(rad[out] / d[out])
    bearing = np.arctan2(p[:, 1], p[:, 0])
    return ConeReport(status.astype(int), _readonly(d), _readonly(bearing), _readonly(half),
                      _readonly(ttc), _readonly(miss), _readonly(t_closest))


def _inside_cone(speed, headings, vel, bearing, half):
    """Return True where v(heading) - v_o lies strictly inside the cone; broadcasts."""
    wx = speed * np.cos(headings) - vel[..., 0:1]
    wy = speed * np.sin(headings) - vel[..., 1:2]
    ang = wrap_angle(np.arctan2(wy, wx) - bearing[..., None])
    nonzero = np.hypot(wx, wy) > 0.0
    return nonzero & (np.abs(ang) < half[..., None])


def boundary_headings(speed, vel, bearing, half):
    """
    Return the UAV headings that put the relative velocity on a cone boundary ray.

    Parameters
    ----------
    speed : float
        UAV speed v [m/s], > 0 (held constant: only the heading turns).
    vel : ndarray, shape (n, 2)
        Obstacle velocities [m/s] (held fixed).
    bearing, half : ndarray, shape (n,)
        Cone axis and half-angle [rad].

    Returns
    -------
    ndarray, shape (n, 4)
        Headings [rad] (two per boundary ray); NaN where a ray is not reachable at this speed.

    Notes
    -----
    Completes section 2.3 as ERRATA "Section 2.3" asks: the turn rotates the UAV's own
    velocity, not the relative velocity. With e = (cos eps, sin eps) a boundary ray
    (eps = bearing +- half), w = v (cos h, sin h) - v_o is on the ray when e x w = 0 and
    e . w > 0. The first condition is the trig equation v sin(h - eps) = e x v_o, of the form
    a cos h + b sin h = c, with the closed-form roots h = eps + asin(k), eps + pi - asin(k),
    k = (e x v_o) / v, real when |k| <= 1; the second keeps the roots on the ray, not on its
    opposite.

    """
    out = np.full((bearing.size, 4), np.nan)
    for j, sgn in enumerate((1.0, -1.0)):
        eps = bearing + sgn * half
        ex, ey = np.cos(eps), np.sin(eps)
        k = (ex * vel[:, 1] - ey * vel[:, 0]) / speed
        ok = np.abs(k) <= 1.0
        a = np.arcsin(np.clip(k, -1.0, 1.0))
        for m, h in enumerate((eps + a, eps + math.pi - a)):
            dot = speed * np.cos(h - eps) - (ex * vel[:, 0] + ey * vel[:, 1])
            good = ok & (dot > 0.0)
            out[:, 2 * j + m] = np.where(good, h, np.nan)
    return out


def turn_angles(speed, heading, positions, velocities, report, max_turn=math.pi):
    """
    Return the anticlockwise and clockwise turn angles psi_i and phi_i of every obstacle.

    Parameters
    ----------
    speed : float
        UAV speed v [m/s], > 0.
    heading : float
        UAV heading theta_u [rad].
    positions, velocities : ndarray, shape (n, 2)
        Obstacle positions [m] (unused beyond the report; kept for symmetry) and velocities
        [m/s].
    report : ConeReport
        The cone test of the same scene.
    max_turn : float
        Largest usable rotation per side [rad], in (0, pi].

    Returns
    -------
    psi, phi : ndarray, shape (n,)
        Smallest anticlockwise / clockwise rotation [rad] of the UAV velocity after which the
        relative velocity leaves the cone (it is then on the boundary). 0 for an obstacle that
        is not COLLIDING (and not INSIDE); inf where that side cannot leave the cone within
        ``max_turn``, including when the whole circle of reachable relative velocities lies in
        the cone (an obstacle faster than the UAV, coming from behind).

    Notes
    -----
    The reachable relative velocities form the circle w(delta) = v (cos(theta_u + delta),
    sin(theta_u + delta)) - v_o. Its crossings with the two boundary rays (closed form, see
    :func:`boundary_headings`) split it into arcs; an arc's midpoint tells whether it is inside
    the cone (this also handles tangencies, where a crossing is not an exit). psi_i is the start
    of the first outside arc met turning anticlockwise from delta = 0, phi_i the end of the
    last one (measured clockwise). An exit beyond a half-turn is reported as inf: that heading
    is reached sooner by turning the other way (the other side is then < pi). For INSIDE
    obstacles the cone is replaced by the half-plane p . w > 0 (half-angle pi/2): the turn
    angles then are those that stop the approach.

    """
    speed = float(speed)
    if not (math.isfinite(speed) and speed > 0.0):
        raise ValueError(f'speed={speed!r} must be a finite value > 0 [m/s]')
    if not (0.0 < max_turn <= math.pi):
        raise ValueError(f'max_turn={max_turn!r} must be in (0, pi] [rad]')
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    n = vel.shape[0]
    psi = np.zeros(n)
    phi = np.zeros(n)
    status = report.status
    active = (status == ConeStatus.COLLIDING) | (status == ConeStatus.INSIDE)
    if not np.any(active):
        return psi, phi
    idx = np.flatnonzero(active)
    bearing = np.asarray(report.bearing)[idx]
    half = np.asarray(report.half_angle)[idx]
    v = vel[idx]
    heads = boundary_headings(speed, v, bearing, half)
    delta = np.mod(heads - heading, TWO_PI)
    delta = np.where(np.isnan(delta), TWO_PI, delta)
    delta.sort(axis=1)
    bounds = np.concatenate([np.zeros((idx.size, 1)), delta, np.full((idx.size, 1), TWO_PI)],
                            axis=1)                                   # (m, 6)
    lo, hi = bounds[:, :-1], bounds[:, 1:]
    mid = 0.5 * (lo + hi)
    inside = _inside_cone(speed, heading + mid, v, bearing, half)   # (m, 5)
    outside = ~inside & (hi > lo)
    has = outside.any(axis=1)
    first = np.argmax(outside, axis=1)
    last = outside.shape[1] - 1 - np.argmax(outside[:, ::-1], axis=1)
    rows = np.arange(idx.size)
    psi_a = np.where(has, lo[rows, first], math.inf)
    phi_a = np.where(has, TWO_PI - hi[rows, last], math.inf)
    # An INSIDE obstacle may already have w outside its half-plane (receding): no turn.
    start_in = inside[:, 0] | (hi[:, 0] <= lo[:, 0])
    psi_a = np.where(start_in, psi_a, 0.0)
    phi_a = np.where(start_in, phi_a, 0.0)
    psi_a[psi_a > max_turn] = math.inf
    phi_a[phi_a > max_turn] = math.inf
    psi[idx] = psi_a
    phi[idx] = phi_a
    return psi, phi


def boundary_offset(speed, heading, velocity, bearing, half):
    """
    Return the angle [rad] between w = v_u(heading) - v_o and the nearer cone boundary ray.

    Zero when the relative velocity lies on the boundary; used by the tests to check the turn
    angles (|angle(w) - bearing| - half).

    """
    w = heading_velocity(speed, heading) - np.asarray(velocity)
    ang = math.atan2(w[1], w[0]) - bearing
    ang = math.atan2(math.sin(ang), math.cos(ang))
    return abs(ang) - half
