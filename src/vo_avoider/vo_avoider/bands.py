"""
Conflict-free heading bands: which "turn at the flyable rate, then straight" manoeuvres clear.

The model is DAIDALUS's kinematic ownship (Muñoz, Narkawicz, Hagen et al., "DAIDALUS:
Detect and Avoid Alerting Logic for Unmanned Systems", DASC 2015): from the current state the
UAV turns at a constant rate omega in one sense until its heading has changed by the turn
amount a, then flies straight; every obstacle in range moves at its constant velocity. For
each turn amount a = k * step (k = 0 .. K - 1, K = 2 pi / step) and each sense (+1
anticlockwise, -1 clockwise; a 270 deg right turn is not a 90 deg left one) the predicted
minimum of distance_j - R_j over the lookahead is computed, and the heading is *free* when it
is at least ``margin`` for every obstacle.

- **Straight part**, closed form: the relative motion is linear, so its closest point of
  approach (CPA) on [t_k, T] is t* = clip(-r.w / |w|^2, 0, T - t_k).
- **Arc part**, sampled with a proven bound: the turn is sampled at every ``step`` of heading
  (h = step / omega apart in time); the relative offset d(t) = p(t) - o_j(t) has
  |d''| = |p''| = V omega (a circle at air speed V; the obstacle is unaccelerated), so the
  piecewise-linear interpolant is within e = h^2 V omega / 8 of d, and the distance from the
  obstacle to each interpolating chord, minus e, is a lower bound of the true distance on that
  piece. The arc minimum for amount a_k is the running minimum over the first k pieces (one
  cumulative minimum serves every amount). So a heading reported free really is free in the
  model; a conflicting one has a conflict up to e (sub-millimetre at 1 deg, 50 m/s,
  0.5 rad/s). ``tests/vo_avoider/test_bands.py`` checks both against a dense simulation.

Turn entry (issue 18). With a yaw-acceleration limit alpha (``accel`` > 0: a roll-limited
vehicle, docs/uav_sim.md) the turn rate is not reached at once: it ramps from the current rate
omega0 (``rate0``) to +-omega at alpha, then stays (DAIDALUS's model, with the roll-in added;
the roll-out at the end of the turn is not modelled). The course change is then
A(t) = a1 t + a2 t^2 / 2 during the ramp (a1 = s omega0, a2 = +-alpha) and linear after it;
each amount is reached at the last time A(t) = a_k (when the UAV turns the other way at first,
the part before A returns to 0 is sampled as well: it is flown by every manoeuvre of that
sense). Positions: 16-point Gauss-Legendre on the ramp part (its phase is quadratic: exact to
rounding for ramps of a few seconds), closed form on the arc after it. The sampling bound
holds as before with omega replaced by max(|omega0|, omega), the largest turn rate flown, and
each piece's own time step. ``accel`` = 0 is the instant entry above, unchanged.

Wind: the turn is a turn of the *air* velocity (air speed V = |ground velocity - wind|), so
the ground track is a trochoid, in closed form; the reported heading change is the change of
the ground course. With zero wind (what the nodes know) the two are the same.
"""

from dataclasses import dataclass, field
from functools import cached_property
import math

import numpy as np

#: Turn senses, in the order of the first axis of every (2, K) array: anticlockwise, clockwise.
SENSES = (1, -1)
TWO_PI = 2.0 * math.pi
#: [m] an obstacle whose closest approach to the straight leg is beyond R_j + margin + this
#: does not count for the passing time (it passes far from the UAV).
PASS_BAND = 40.0
#: Default heading step [rad]: 1 deg (the issue's bound).
BAND_STEP = math.radians(1.0)
#: Samples of the part of a ramped turn entry that goes the wrong way first.
WRONG_WAY_SAMPLES = 16
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


@dataclass(frozen=True, eq=False)
class Bands:
    """
    Conflict status of every turn-then-straight manoeuvre of one state.

    Attributes
    ----------
    step : float
        Heading step [rad].
    rate : float
        Turn rate omega [rad/s].
    lookahead : float
        Time horizon T [s].
    margin : float
        Required clearance beyond R_j [m].
    course : float
        Ground course at the start [rad].
    amounts : ndarray, shape (K,)
        Turn amounts a_k = k step in [0, 2 pi) [rad].
    turn_times : ndarray, shape (2, K)
        Time at which each turn ends [s] (a_k / omega with an instant entry).
    headings : ndarray, shape (2, K)
        Ground course after the turn, per sense [rad], wrapped to (-pi, pi].
    ends : ndarray, shape (2, K, 2)
        UAV position at the end of each turn [m].
    clearance : ndarray, shape (2, K)
        Lower bound of min over obstacles and [0, T] of (distance - R_j) [m].
    worst : ndarray of int, shape (2, K)
        Obstacle that sets ``clearance`` (-1 without obstacles).
    passing_time : ndarray, shape (2, K)
        Latest closest-approach time along the straight part over the obstacles that are
        still approaching when the turn ends and come within ``PASS_BAND`` of R_j + margin
        [s] (the turn's end time when none does): after it every such obstacle is receding
        from the straight line flown.
    arc_clearance : ndarray, shape (2, K)
        Lower bound of min over obstacles of (distance - R_j) during the turn alone [m].
    velocities : ndarray, shape (2, K, 2)
        Ground velocity after each turn [m/s].

    """

    step: float
    rate: float
    lookahead: float
    margin: float
    course: float
    amounts: np.ndarray
    turn_times: np.ndarray
    headings: np.ndarray
    ends: np.ndarray
    clearance: np.ndarray
    worst: np.ndarray
    passing_time: np.ndarray
    arc_clearance: np.ndarray
    velocities: np.ndarray
    _inputs: dict = field(default=None, repr=False)

    @cached_property
    def time_to_conflict(self):
        """
        First time [s] the distance to some obstacle falls below R_j + margin, shape (2, K).

        inf where the manoeuvre is free; conservative (early) on the arc. Computed on first
        use (the decision itself needs only the clearance).

        """
        n_amounts = self.amounts.size
        if self._inputs is None:
            return np.full((2, n_amounts), math.inf)
        return _time_to_conflict(self.margin, self.turn_times, n_amounts, **self._inputs)

    @property
    def free(self):
        """Boolean (2, K): the manoeuvre keeps every clearance >= margin."""
        return self.clearance >= self.margin

    @property
    def any_free(self):
        return bool(np.any(self.free))

    def heading_change(self, sense_index, k):
        """Course change [rad] in (-pi, pi] of manoeuvre (sense index, k)."""
        d = self.headings[sense_index, k] - self.course
        return math.atan2(math.sin(d), math.cos(d))

    def first_free_interval(self, sense_index):
        """
        Return (k_lo, k_hi) of the first free run of turn amounts in this sense, or None.

        Turning further than this run would sweep through a conflict band (ICAROUS refuses
        such turns), so only the first run counts as reachable.

        """
        free = self.free[sense_index]
        idx = np.flatnonzero(free)
        if idx.size == 0:
            return None
        lo = int(idx[0])
        blocked = np.flatnonzero(~free[lo:])
        hi = lo + int(blocked[0]) - 1 if blocked.size else free.size - 1
        return lo, hi

    def intervals(self, sense_index):
        """All free runs (k_lo, k_hi) of turn amounts in one sense, in order of turn amount."""
        free = self.free[sense_index].astype(np.int8)
        edges = np.diff(np.concatenate([[0], free, [0]]))
        starts = np.flatnonzero(edges == 1)
        ends = np.flatnonzero(edges == -1) - 1
        return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]

    def conflict_intervals(self):
        """
        Free intervals as heading changes, for display: list of (sense, delta_lo, delta_hi).

        ``delta`` [rad] is the course change of the interval's ends.

        """
        out = []
        for i, sense in enumerate(SENSES):
            for a, b in self.intervals(i):
                out.append((sense, self.heading_change(i, a), self.heading_change(i, b)))
        return out


def lookahead_for(speed, positions, velocities, radii, minimum, maximum):
    """
    Return the lookahead [s] that covers every obstacle's encounter.

    At least ``minimum``; for each obstacle the time (d_j + R_j) / ||v_j| - V|, the longest it
    can take to reach the UAV whatever heading the UAV flies (the whole faster-from-behind
    case, and range / closing speed for every other one); at most ``maximum``.

    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    if pos.shape[0] == 0:
        return float(minimum)
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    d = np.hypot(pos[:, 0], pos[:, 1])
    closing = np.maximum(np.abs(np.hypot(vel[:, 0], vel[:, 1]) - speed), 1e-3)
    need = float(np.max((d + rad) / closing))
    return float(min(max(minimum, need), maximum))


def heading_bands(position, course, speed, positions, velocities, radii, rate, margin,
                  lookahead, step=BAND_STEP, wind=(0.0, 0.0), accel=0.0, rate0=0.0):
    """
    Compute the conflict bands of every turn-then-straight manoeuvre.

    Parameters
    ----------
    position : array_like, shape (2,)
        UAV position [m].
    course : float
        Ground course [rad].
    speed : float
        Ground speed [m/s], > 0.
    positions, velocities : array_like, shape (n, 2)
        Obstacle centres [m] and constant velocities [m/s], at the same instant.
    radii : array_like, shape (n,)
        Combined radii R_j = R_obstacle + R_s [m].
    rate : float
        Turn rate omega [rad/s], > 0 (the flyable rate min(omega_max, kappa_max V)).
    margin : float
        Extra clearance a free heading must keep [m], >= 0.
    lookahead : float
        Horizon T [s], > 0 (see :func:`lookahead_for`).
    step : float
        Heading step [rad], in (0, 1 deg].
    wind : array_like, shape (2,)
        Wind estimate [m/s] (the turn is a turn of the air velocity).
    accel : float
        Yaw-acceleration limit [rad/s^2] of the turn entry, >= 0; 0 = instant entry.
    rate0 : float
        Current turn rate of the air velocity [rad/s] (anticlockwise positive), where the
        ramp starts (used when ``accel`` > 0).

    Returns
    -------
    Bands

    Raises
    ------
    ValueError
        Non-finite or out-of-range arguments (named).

    """
    p0 = np.asarray(position, dtype=float).reshape(-1)
    w = np.asarray(wind, dtype=float).reshape(-1)
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    for name, value in (('position', p0), ('wind', w)):
        if value.shape != (2,) or not np.all(np.isfinite(value)):
            raise ValueError(f'{name} must be a finite (x, y) pair, got {value!r}')
    for name, value, lo in (('speed', speed, 0.0), ('rate', rate, 0.0),
                            ('lookahead', lookahead, 0.0)):
        if not (math.isfinite(value) and value > lo):
            raise ValueError(f'{name}={value!r} must be a finite value > 0')
    if not (math.isfinite(margin) and margin >= 0.0):
        raise ValueError(f'margin={margin!r} must be a finite value >= 0 [m]')
    if not (math.isfinite(course)):
        raise ValueError(f'course={course!r} must be finite [rad]')
    if not (0.0 < step <= math.radians(1.0) + 1e-12):
        raise ValueError(f'step={step!r} must be in (0, 1 deg] [rad]')
    if not (math.isfinite(accel) and accel >= 0.0 and math.isfinite(rate0)):
        raise ValueError(f'accel={accel!r} must be a finite value >= 0 [rad/s^2] and '
                         f'rate0={rate0!r} finite [rad/s]')
    n = rad.shape[0]
    if pos.shape != (n, 2) or vel.shape != (n, 2):
        raise ValueError(f'positions, velocities and radii must have shapes (n, 2), (n, 2), '
                         f'(n,); got {pos.shape}, {vel.shape}, {rad.shape}')
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)) and np.all(rad > 0)):
        raise ValueError('obstacle positions and velocities must be finite and radii > 0')
    n_amounts = int(round(TWO_PI / step))
    step = TWO_PI / n_amounts
    g0 = speed * np.array([math.cos(course), math.sin(course)])
    air = g0 - w
    v_air = float(np.hypot(air[0], air[1]))
    if not v_air > 0.0:
        raise ValueError(f'ground speed {speed} and wind {w.tolist()} leave no air speed')
    psi0 = math.atan2(air[1], air[0])
    k = np.arange(n_amounts + 1)
    amounts = k * step                                     # (K + 1,)
    senses = np.array(SENSES, dtype=float)[:, None]        # (2, 1)
    psi = psi0 + senses * amounts[None, :]                 # (2, K + 1)
    if accel > 0.0:
        extra, times, px, py = _ramped_turns(p0, w, v_air, psi0, rate, accel, float(rate0),
                                             amounts)
        omega_bound = max(rate, abs(float(rate0)))
    else:
        extra = 0
        times = np.broadcast_to(amounts / rate, (2, n_amounts + 1))
        radius_turn = v_air / rate
        # p(t) = p0 + w t + (V / (s omega)) (sin psi - sin psi0, -cos psi + cos psi0)
        px = p0[0] + w[0] * times + senses * radius_turn * (np.sin(psi) - math.sin(psi0))
        py = p0[1] + w[1] * times + senses * radius_turn * (-np.cos(psi) + math.cos(psi0))
        omega_bound = rate
    gx = v_air * np.cos(psi) + w[0]                        # ground velocity after the turn
    gy = v_air * np.sin(psi) + w[1]
    headings = np.arctan2(gy, gx)[:, :n_amounts]
    g_after = np.stack([gx[:, :n_amounts], gy[:, :n_amounts]], axis=-1)
    ends = np.stack([px[:, extra:extra + n_amounts], py[:, extra:extra + n_amounts]], axis=-1)
    turn_times = np.array(times[:, extra:extra + n_amounts])
    if n == 0:
        inf = np.full((2, n_amounts), math.inf)
        return Bands(step, rate, lookahead, margin, course, amounts[:n_amounts], turn_times,
                     headings, ends, inf, np.full((2, n_amounts), -1),
                     np.broadcast_to(turn_times, (2, n_amounts)).copy(), inf.copy(), g_after)
    # Obstacle axis first, turn amounts last (contiguous): arrays are (n, 2, E + K + 1), the
    # E samples of a wrong-way ramp first (E = 0 without one).
    # Relative offsets d[j, s, k] = p_s(t_k) - o_j(t_k).
    dx = px[None] - (pos[:, 0, None, None] + vel[:, 0, None, None] * times[None])
    dy = py[None] - (pos[:, 1, None, None] + vel[:, 1, None, None] * times[None])
    if accel > 0.0:
        h = np.diff(times, axis=1)                        # each piece's time step (2, P)
        err = h * h * v_air * omega_bound / 8.0
    else:
        h = step / rate
        err = h * h * v_air * rate / 8.0
    # distance from the obstacle to each interpolating chord of the arc, minus the bound
    ax, ay = dx[..., :-1], dy[..., :-1]
    ex, ey = dx[..., 1:] - ax, dy[..., 1:] - ay
    ee = ex * ex + ey * ey
    u = np.clip(-(ax * ex + ay * ey) / np.maximum(ee, 1e-300), 0.0, 1.0)
    lower = np.hypot(ax + u * ex, ay + u * ey) - err                    # (n, 2, E + K)
    start = np.hypot(dx[..., 0], dy[..., 0])                             # (n, 2)
    arc_min = np.empty((n, 2, n_amounts))
    # the turn of amount k flies pieces 0 .. E + k - 1
    if extra:
        run = np.minimum(start[..., None],
                         np.minimum.accumulate(lower[..., :extra + n_amounts - 1], axis=2))
        arc_min[...] = run[..., extra - 1:]
    else:
        arc_min[..., 0] = start
        if n_amounts > 1:
            arc_min[..., 1:] = np.minimum(
                start[..., None], np.minimum.accumulate(lower[..., :n_amounts - 1], axis=2))
    # straight part from t_k over [0, T - t_k]
    rx, ry = dx[..., extra:extra + n_amounts], dy[..., extra:extra + n_amounts]
    wx = gx[None, :, :n_amounts] - vel[:, 0, None, None]
    wy = gy[None, :, :n_amounts] - vel[:, 1, None, None]
    w2 = wx * wx + wy * wy
    rw = rx * wx + ry * wy
    span = np.maximum(lookahead - turn_times, 0.0)
    t_star = np.clip(-rw / np.maximum(w2, 1e-300), 0.0, span)
    straight_min = np.hypot(rx + wx * t_star, ry + wy * t_star)
    best = np.minimum(arc_min, straight_min) - rad[:, None, None]       # (n, 2, K)
    worst = np.argmin(best, axis=0)
    clearance = np.min(best, axis=0)
    # passing: the latest closest approach of the obstacles that come near the straight leg
    near_leg = straight_min - rad[:, None, None] < margin + PASS_BAND
    t_pass = np.where((rw < 0.0) & near_leg, t_star, 0.0)
    passing_time = turn_times + np.max(t_pass, axis=0)
    inputs = dict(rad=rad, lower=lower, start=start, rx=rx, ry=ry, wx=wx, wy=wy, rw=rw,
                  w2=w2, span=span, times=times, extra=extra)
    arc_clearance = np.min(arc_min - rad[:, None, None], axis=0)
    return Bands(step, rate, lookahead, margin, course, amounts[:n_amounts], turn_times,
                 headings, ends, clearance, worst, passing_time, arc_clearance, g_after, inputs)


def _time_to_conflict(margin, turn_times, n_amounts, rad, lower, start, rx, ry, wx, wy, rw, w2,
                      span, times, extra=0):
    # time to conflict: first arc piece below R + margin, else the straight-line entry time
    rho = (rad + margin)[:, None]
    pieces = extra + n_amounts - 1
    below = lower[..., :pieces] < rho[..., None]
    first = np.where(np.any(below, axis=2), np.argmax(below, axis=2) + 1, pieces + 1)  # (n, 2)
    first = np.where(start < rho, 0, first)
    # piece m - 1 (first = m >= 1) lies in the turn of amount a_k iff m <= E + k
    arc_conflict = first[..., None] <= extra + np.arange(n_amounts)
    idx = np.minimum(np.maximum(first - 1, 0), times.shape[1] - 1)
    arc_time = np.take_along_axis(np.broadcast_to(times, (first.shape[0],) + times.shape),
                                  idx[..., None], axis=2)[..., 0]       # (n, 2)
    c0 = rx * rx + ry * ry - (rho * rho)[..., None]
    disc = rw * rw - w2 * c0
    t_in = (-rw - np.sqrt(np.maximum(disc, 0.0))) / np.maximum(w2, 1e-300)
    entering = (disc >= 0.0) & (rw < 0.0) & (t_in <= span)
    entry = np.where(c0 < 0.0, 0.0, np.where(entering, t_in, math.inf))
    ttc_j = np.where(arc_conflict, arc_time[..., None], turn_times + entry)
    time_to_conflict = np.min(ttc_j, axis=0)
    return time_to_conflict


def _ramped_turns(p0, w, v_air, psi0, rate, accel, rate0, amounts):
    """
    Sample times and positions of ramped turn entries, per sense (module docstring).

    Returns (E, times, px, py): E wrong-way samples first (the same E for both senses; a sense
    without a wrong-way part repeats t = 0), then one sample per amount; arrays (2, E + K + 1).
    """
    extra = WRONG_WAY_SAMPLES if abs(rate0) > 0.0 else 0
    n = amounts.size
    times = np.empty((2, extra + n))
    px = np.empty((2, extra + n))
    py = np.empty((2, extra + n))
    for i, s in enumerate(SENSES):
        a1 = s * rate0                              # initial rate in this sense's frame
        a2 = math.copysign(accel, rate - a1)
        tau = abs(rate - a1) / accel
        a_tau = a1 * tau + 0.5 * a2 * tau * tau
        if a1 < 0.0:          # turning the other way first: back through A = 0 at t_zero
            t_zero = -2.0 * a1 / a2 if -2.0 * a1 / a2 <= tau else tau - a_tau / rate
        else:
            t_zero = 0.0
        disc = np.sqrt(np.maximum(a1 * a1 + 2.0 * a2 * amounts, 0.0))
        if a1 >= 0.0:
            in_ramp = 2.0 * amounts / np.maximum(a1 + disc, 1e-300)
        else:
            in_ramp = (-a1 + disc) / a2
        t_amt = np.where(amounts <= a_tau, in_ramp, tau + (amounts - a_tau) / rate)
        if a1 < 0.0:
            t_amt = np.maximum(t_amt, t_zero)
        t_all = np.concatenate([np.linspace(0.0, t_zero, extra + 1)[:extra] if extra else
                                np.empty(0), t_amt])
        times[i] = t_all
        # ramp part [0, min(t, tau)] by Gauss-Legendre, arc part after tau in closed form
        t_r = np.minimum(t_all, tau)
        nodes = 0.5 * t_r[:, None] * (_GL_X[None, :] + 1.0)
        psi_r = psi0 + s * (a1 * nodes + 0.5 * a2 * nodes * nodes)
        wgt = 0.5 * t_r[:, None] * _GL_W[None, :]
        ix = v_air * np.sum(wgt * np.cos(psi_r), axis=1)
        iy = v_air * np.sum(wgt * np.sin(psi_r), axis=1)
        psi_tau = psi0 + s * a_tau
        psi_t = psi0 + s * (a_tau + rate * np.maximum(t_all - tau, 0.0))
        after = t_all > tau
        r = v_air / (s * rate)
        ix = ix + np.where(after, r * (np.sin(psi_t) - math.sin(psi_tau)), 0.0)
        iy = iy + np.where(after, r * (-np.cos(psi_t) + math.cos(psi_tau)), 0.0)
        px[i] = p0[0] + w[0] * t_all + ix
        py[i] = p0[1] + w[1] * t_all + iy
    return extra, times, px, py
