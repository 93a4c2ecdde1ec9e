"""
Heading bands: the outputs the first mutation run found unchecked (issue 17).

Position, wind, every ramped entry (also one faster than the flyable rate), the turn times,
end points, headings, the arc-only clearance, the worst obstacle, the passing and conflict
times: each against a dense flight simulated here, or a closed form derived in the test. The
interval helpers of ``Bands`` against a plain scan of ``free``; the named validation errors.
"""

from dataclasses import replace
import math

from hypothesis import event, example, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from vo_avoider.bands import SENSES, WRONG_WAY_SAMPLES, heading_bands, lookahead_for

#: [s] step of the dense flight; relative speeds stay below 160 m/s, so a sampled distance
#: is within 160 * DT / 2 of the distance between samples.
DT = 0.001
SAMPLING = 160.0 * DT / 2.0
#: [m] error of the dense flight's trapezoid positions (a bound, measured ~1e-5 m).
FLIGHT_ATOL = 1e-3


def _fly(p0, course, speed, wind, rate, accel, rate0, sense, amount, horizon):
    """
    Fly one manoeuvre densely: the air heading turns at a rate ramped (at accel) or stepped.

    The rate ramps from rate0 towards sense * rate (instant when accel == 0), the turn ends
    at the last time the signed change of the air heading is below ``amount``, then the air
    heading stays; ground velocity = air velocity + wind, integrated by the trapezoid rule.
    Return t, x, y, the turn's end time, its end point, the ground velocity after it and
    the signed change of the air heading at every sample.
    """
    air = speed * np.array([math.cos(course), math.sin(course)]) - np.asarray(wind)
    v_air, psi0 = math.hypot(*air), math.atan2(air[1], air[0])
    n = int(round(horizon / DT)) + 1
    t = np.arange(n) * DT
    target = sense * rate
    if accel > 0.0:
        omega = np.clip(rate0 + np.sign(target - rate0) * accel * t,
                        min(rate0, target), max(rate0, target))
    else:
        omega = np.full(n, target)
    change = sense * np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * DT)])
    below = np.flatnonzero(change < amount - 1e-12)
    if below.size == 0:
        t_end = 0.0
    else:
        k = int(below[-1])
        assert k + 1 < n, 'the dense flight is too short for this turn'
        # the rate is linear within a step, so the change is a quadratic there: its last root
        c = [sense * (omega[k + 1] - omega[k]) / (2.0 * DT), sense * omega[k],
             change[k] - amount]
        roots = [r.real for r in np.roots(c) if abs(r.imag) < 1e-12 and
                 -1e-12 <= r.real <= DT + 1e-12] if c[0] != 0.0 else []
        tau = max(roots) if roots else DT * (amount - change[k]) / (change[k + 1] - change[k])
        t_end = t[k] + tau
    psi = psi0 + sense * np.where(t < t_end, change, amount)
    vx = v_air * np.cos(psi) + wind[0]
    vy = v_air * np.sin(psi) + wind[1]
    x = p0[0] + np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * DT)])
    y = p0[1] + np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * DT)])
    end = np.array([np.interp(t_end, t, x), np.interp(t_end, t, y)])
    g_after = v_air * np.array([math.cos(psi0 + sense * amount),
                                math.sin(psi0 + sense * amount)]) + np.asarray(wind)
    return t, x, y, t_end, end, g_after, change


def _sample_times(t, change, step, n_amounts):
    """Return the times of the samples a lower bound of the turn may use (amounts, way back)."""
    lo = int(np.argmin(change))              # after it the change only grows
    rising = change[lo:]
    levels = np.arange(n_amounts) * step
    times = np.interp(levels, rising, t[lo:]) if rising[-1] > rising[0] else np.zeros(1)
    t_zero = times[0]
    back = np.linspace(0.0, t_zero, WRONG_WAY_SAMPLES + 1) if t_zero > 0.0 else np.zeros(1)
    return np.concatenate([back, times])


def _scene(rng):
    n = int(rng.integers(1, 4))
    speed = float(rng.uniform(20.0, 50.0))
    rate = min(0.5, 0.01 * speed) * float(rng.uniform(0.5, 1.0))
    course = float(rng.uniform(-math.pi, math.pi))
    p0 = rng.uniform(-500.0, 500.0, 2)
    wind = rng.uniform(-8.0, 8.0, 2) if rng.random() < 0.6 else np.zeros(2)
    kind = int(rng.integers(0, 4))     # instant; ramp from straight; from a turn; faster turn
    accel = 0.0 if kind == 0 else float(rng.uniform(0.2, 2.0))
    rate0 = {0: 0.0, 1: 0.0, 2: float(rng.uniform(-rate, rate)),
             3: float(rng.choice([-1.0, 1.0]) * rng.uniform(1.1, 1.6) * rate)}[kind]
    # obstacles 60-250 m away at any bearing (some during the wrong-way part of a ramp)
    rng_d = rng.uniform(60.0, 250.0, n)
    bearing = rng.uniform(-math.pi, math.pi, n)
    pos = p0 + rng_d[:, None] * np.column_stack([np.cos(bearing), np.sin(bearing)])
    heading_o = rng.uniform(-math.pi, math.pi, n)
    vel = rng.uniform(0.0, 50.0, n)[:, None] * np.column_stack([np.cos(heading_o),
                                                                  np.sin(heading_o)])
    rad = rng.uniform(10.0, 30.0, n)
    horizon = float(rng.uniform(6.0, 20.0))
    return dict(p0=p0, course=course, speed=speed, wind=wind, rate=rate, accel=accel,
                rate0=rate0, pos=pos, vel=vel, rad=rad, margin=5.0, horizon=horizon,
                kind=kind)


# Scenes with wind for each branch of a ramped entry: a current rate of -0.78 and +0.79 of
# the flyable rate (in each, one sense first turns the other way and comes back during the
# ramp), and of +1.32 and -1.14 (faster than the rate: the ramp slows the turn down, and the
# way back ends after the ramp). The first mutation run found these untested.
@example(40)
@example(52)
@example(5)
@example(17)
# derandomized: with seed 44129 (a fresh clone's random example) the turn from rate0 = 7.7e-5
# rad/s, ramped the other way, first dips the wrong way for 2 rate0 / accel = 0.36 ms; bands
# gives that time for the zero-amount turn (right), but the dip is shorter than DT, so this
# reference says 0. Until _fly solves the wrong-way return in closed form, fixed examples.
@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1))
def test_every_output_matches_a_dense_flight_with_position_wind_and_ramps(seed):
    s = _scene(np.random.default_rng(seed))
    event(f'entry kind {s["kind"]}')
    p0, wind, rate, accel, rate0 = s['p0'], s['wind'], s['rate'], s['accel'], s['rate0']
    pos, vel, rad, margin, horizon = s['pos'], s['vel'], s['rad'], s['margin'], s['horizon']
    b = heading_bands(p0, s['course'], s['speed'], pos, vel, rad, rate, margin, horizon,
                      wind=wind, accel=accel, rate0=rate0)
    n_amounts = b.amounts.size
    assert n_amounts == 360 and b.rate == rate and b.lookahead == horizon
    v_air = math.hypot(*(s['speed'] * np.array([math.cos(s['course']),
                                                 math.sin(s['course'])]) - wind))
    omega_b = max(rate, abs(rate0))
    # inf exactly where free, over every manoeuvre (also those of a turn longer than T)
    assert np.array_equal(np.isinf(b.time_to_conflict), b.free)
    checked = 0
    for k in (0, 1, 7, 30, 90, 200, 330, 359):
        for i, sense in enumerate(SENSES):
            amount = b.amounts[k]
            # fly long enough for the whole turn, however long the horizon
            long = max(horizon, 2.0 * math.pi / rate + 20.0)
            t, x, y, t_end, end, g_after, change = _fly(
                p0, s['course'], s['speed'], wind, rate, accel, rate0, sense, amount, long)
            assert b.turn_times[i, k] == pytest.approx(t_end, abs=1e-5), (sense, k)
            assert np.allclose(b.ends[i, k], end, rtol=0.0, atol=FLIGHT_ATOL), (sense, k)
            assert np.allclose(b.velocities[i, k], g_after, rtol=0.0, atol=1e-9)
            d_course = b.headings[i, k] - math.atan2(g_after[1], g_after[0])
            assert abs(math.remainder(d_course, 2.0 * math.pi)) < 1e-9
            # the error bound of the chords, from this flight's own sample times
            h = np.diff(_sample_times(t, change, b.step, n_amounts)).max() + 2 * DT
            err = h * h * v_air * omega_b / 8.0
            dist = np.hypot(x[None] - pos[:, :1] - vel[:, :1] * t[None],
                            y[None] - pos[:, 1:] - vel[:, 1:] * t[None])      # (n, time)
            in_turn = t <= t_end
            arc = float(np.min(dist[:, in_turn] - rad[:, None]))
            assert b.arc_clearance[i, k] <= arc + FLIGHT_ATOL, (sense, k)
            assert b.arc_clearance[i, k] >= arc - 2.0 * err - SAMPLING - FLIGHT_ATOL
            in_horizon = t <= horizon + 1e-9
            per_obstacle = np.min(dist[:, in_horizon], axis=1) - rad
            want = float(per_obstacle.min())
            got = b.clearance[i, k]
            assert got <= want + FLIGHT_ATOL, (sense, k, got, want)        # never optimistic
            if t_end > horizon - 1e-6:
                continue                    # the bound then covers the whole turn, past T
            checked += 1
            tol = 2.0 * err + SAMPLING + FLIGHT_ATOL
            assert got >= want - tol, (sense, k, got, want)
            # the obstacle named worst is within the bound's error of the closest one
            assert per_obstacle[b.worst[i, k]] <= want + tol, (sense, k)
            # time to conflict: not later than the flight's, early by at most one piece
            rho = rad[:, None] + margin
            inside = np.any(dist[:, in_horizon] < rho, axis=0)
            near = np.any(dist[:, in_horizon] < rho + tol + SAMPLING, axis=0)
            ttc = b.time_to_conflict[i, k]
            if inside.any():
                assert ttc <= t[np.argmax(inside)] + 1e-9, (sense, k)
            if not near.any():
                assert math.isinf(ttc)
            else:
                assert ttc >= t[np.argmax(near)] - h - DT, (sense, k)
            # passing time: the latest closest approach on the straight leg of the obstacles
            # approaching at its start that pass within PASS_BAND of R + margin
            leg = (t >= t_end) & in_horizon
            t_leg, d_leg = t[leg], dist[:, leg]
            latest = t_end
            for j in range(rad.size):
                if d_leg.shape[1] < 3 or d_leg[j, 1] >= d_leg[j, 0]:
                    continue                                     # not approaching
                if d_leg[j].min() - rad[j] < margin + 40.0:
                    latest = max(latest, float(t_leg[np.argmin(d_leg[j])]))
            assert b.passing_time[i, k] == pytest.approx(latest, abs=3 * DT), (sense, k)
    assert checked > 0


P0, COURSE, SPEED, RATE = np.array([120.0, -40.0]), 0.7, 40.0, 0.4
R_TURN = SPEED / RATE
STEP = math.radians(1.0)
GAP = 30.0                 # [m] from the turn circle to the obstacle's centre (R_j = 10 m)


def _turn_scene(sense, ramped, m=40, margin=5.0, horizon=40.0):
    """Build a UAV turning on a circle, a still obstacle outside it beyond a chord's middle."""
    nrm = sense * np.array([-math.sin(COURSE), math.cos(COURSE)])
    centre = P0 + R_TURN * nrm
    # radially beyond the middle of piece m (between amounts m and m + 1 deg)
    theta = math.atan2(-nrm[1], -nrm[0]) + sense * (m + 0.5) * STEP
    obstacle = centre + (R_TURN + GAP) * np.array([math.cos(theta), math.sin(theta)])
    kw = dict(accel=1.0, rate0=sense * RATE) if ramped else {}
    b = heading_bands(P0, COURSE, SPEED, [obstacle], [[0.0, 0.0]], [10.0], RATE, margin,
                      horizon, **kw)
    return b, GAP - 10.0, STEP * STEP * R_TURN / 8.0, m, centre, obstacle


@pytest.mark.parametrize('ramped', [False, True])
@pytest.mark.parametrize('sense_index', [0, 1])
def test_the_chord_bound_is_tight_beyond_the_middle_of_a_chord(sense_index, ramped):
    # On the circle the distance to a still point outside it is at least |centre - O| - r, met
    # where the radius towards O crosses the circle (the middle of piece m here); once the turn
    # has flown that piece the clearance is that, less at most twice the sagitta bound
    # e = h^2 V omega / 8 = step^2 r / 8 (the chord bulges away by up to e, minus e again).
    # Before, the straight leg is tangent and recedes (the obstacle is behind it), so the
    # reported value is a lower bound of it within 2 e, never above it.
    b, true, e, m, _, _ = _turn_scene(SENSES[sense_index], ramped)
    for k in range(m + 1, m + 120):
        assert b.clearance[sense_index, k] <= true + 1e-9, k
        assert b.clearance[sense_index, k] >= true - 2.0 * e - 1e-9, k
        assert b.arc_clearance[sense_index, k] <= true + 1e-9, k
        assert b.arc_clearance[sense_index, k] >= true - 2.0 * e - 1e-9, k


@pytest.mark.parametrize('m', [9, 40])
@pytest.mark.parametrize('sense_index', [0, 1])
def test_a_conflict_on_the_arc_is_reported_early_by_at_most_one_piece(sense_index, m):
    # The same circle, margin 25 m: rho = R + margin = 35 m. On the circle, the distance to
    # the obstacle at angle phi from its radius is sqrt(r^2 + D^2 - 2 r D cos phi) (D = r +
    # 30 m), below rho for |phi| < phi_c: the turn enters the conflict at the heading change
    # (m + 1/2) step - phi_c (0.43 deg for m = 9), at t_c = that / omega. A turn that gets
    # there reports a time in [t_c - step / omega, t_c]. A shorter one flies its tangent, and
    # enters at the smaller root of |P_k + V T_k s - O| = rho, here by the quadratic formula.
    sense = SENSES[sense_index]
    b, _, _, m, centre, obstacle = _turn_scene(sense, False, m=m, margin=25.0)
    rho, d_far = 35.0, R_TURN + GAP
    phi_c = math.acos((R_TURN ** 2 + d_far ** 2 - rho ** 2) / (2.0 * R_TURN * d_far))
    theta_c = (m + 0.5) * STEP - phi_c
    t_c = theta_c / RATE
    theta0 = math.atan2(*(P0 - centre)[::-1])
    for k in range(0, m + 30):
        ttc = b.time_to_conflict[sense_index, k]
        if k * STEP > theta_c:
            assert t_c - STEP / RATE - 1e-9 <= ttc <= t_c + 1e-9, k
            continue
        ang = theta0 + sense * k * STEP
        pk = centre + R_TURN * np.array([math.cos(ang), math.sin(ang)])
        tk = sense * np.array([-math.sin(ang), math.cos(ang)])
        q = pk - obstacle
        # |q + V tk s|^2 = rho^2: V^2 s^2 + 2 V (q . tk) s + |q|^2 - rho^2 = 0
        half_b, c = SPEED * float(q @ tk), float(q @ q) - rho ** 2
        disc = half_b ** 2 - SPEED ** 2 * c
        s_in = (-half_b - math.sqrt(disc)) / SPEED ** 2 if disc >= 0.0 else math.inf
        want = k * STEP / RATE + (s_in if s_in >= 0.0 else math.inf)
        assert ttc == pytest.approx(want, rel=1e-9, abs=1e-9), k


def test_a_short_horizon_stops_the_straight_leg():
    # Straight at 40 m/s towards a still obstacle 80 m ahead (R 20 m): over T = 0.5 s the
    # closest point is at T, 80 - 20 - 40 * 0.5 = 40 m; it passes within PASS_BAND + margin,
    # approaching, so the passing time is T.
    b = heading_bands((0.0, 0.0), 0.0, 40.0, [[80.0, 0.0]], [[0.0, 0.0]], [20.0], 0.4, 5.0,
                      0.5)
    assert np.allclose(b.clearance[:, 0], 40.0, rtol=0.0, atol=1e-9)
    assert np.allclose(b.passing_time[:, 0], 0.5, rtol=0.0, atol=1e-12)
    # every turn clears (the circles pass 28 m from its centre): no time to conflict at all
    assert b.free.all() and np.all(np.isinf(b.time_to_conflict))


def test_the_first_chord_of_a_slow_roll_in_is_never_optimistic():
    # Rolling in from straight flight at alpha = 0.2 rad/s^2, the first 1 deg of heading takes
    # t1 = sqrt(2 step / alpha) = 0.42 s, and the path bends away from its chord by ~4.7 cm
    # (y = V alpha t^3 / 6), ten times what a chord of the full-rate arc does. A still obstacle
    # 30 m beyond that bulge, on the convex side: the 1 deg manoeuvre passes it at the
    # distance of a dense flight (dt = 10 us, positions by the trapezoid rule), never closer
    # in the bands, and lower by at most twice h^2 V omega / 8 with h = t1.
    speed, rate, accel, step = 50.0, 0.5, 0.2, math.radians(1.0)
    t1 = math.sqrt(2.0 * step / accel)
    dt = 1e-5
    t = np.arange(0.0, 3.0 + dt / 2, dt)
    change = np.where(t < t1, 0.5 * accel * t * t, step)
    x = np.concatenate([[0.0], np.cumsum(0.5 * dt * speed * (np.cos(change[1:]) +
                                                              np.cos(change[:-1])))])
    y = np.concatenate([[0.0], np.cumsum(0.5 * dt * speed * (np.sin(change[1:]) +
                                                              np.sin(change[:-1])))])
    k1 = int(np.searchsorted(t, t1))
    chord = np.array([x[k1], y[k1]]) / math.hypot(x[k1], y[k1])
    km = int(np.searchsorted(t, t1 / math.sqrt(3.0)))         # where the bulge is largest
    obstacle = np.array([x[km], y[km]]) + 30.0 * np.array([chord[1], -chord[0]])
    true = float(np.min(np.hypot(x - obstacle[0], y - obstacle[1]))) - 10.0
    b = heading_bands((0.0, 0.0), 0.0, speed, [obstacle], [[0.0, 0.0]], [10.0], rate, 5.0,
                      3.0, accel=accel)
    assert b.clearance[0, 1] <= true + 1e-6
    assert b.clearance[0, 1] >= true - 2.0 * t1 * t1 * speed * rate / 8.0


def test_a_fast_wrong_way_turn_is_sampled_evenly_until_it_turns_back():
    # Turning right at 0.6 rad/s, told to turn left at 0.2 rad/s (alpha = 0.5 rad/s^2): the rate
    # reaches +0.2 at 1.6 s, before the course has come back (-0.32 rad then), and comes back
    # at 3.2 s, which the dense flight finds by itself. Its 16 samples are 0.2 s apart, so
    # with a still obstacle 30 m abeam of the point flown at 3.05 s (the closest approach of
    # the turn) the arc clearance is within 2 h^2 V omega_max / 8 of the flight's.
    speed, rate, rate0, accel = 40.0, 0.2, -0.6, 0.5
    t, x, y, _, _, _, change = _fly((0.0, 0.0), 0.0, speed, np.zeros(2), rate, accel, rate0, 1,
                                    0.0, 40.0)
    j = int(np.searchsorted(t, 3.05))
    v = np.array([x[j + 1] - x[j - 1], y[j + 1] - y[j - 1]])
    obstacle = np.array([x[j], y[j]]) + 30.0 * np.array([v[1], -v[0]]) / math.hypot(*v)
    b = heading_bands((0.0, 0.0), 0.0, speed, [obstacle], [[0.0, 0.0]], [10.0], rate, 5.0,
                      40.0, accel=accel, rate0=rate0)
    for k in (0, 5, 20):
        t, x, y, t_end, _, _, change = _fly((0.0, 0.0), 0.0, speed, np.zeros(2), rate, accel,
                                            rate0, 1, b.amounts[k], 40.0)
        h = np.diff(_sample_times(t, change, b.step, b.amounts.size)).max() + 2 * DT
        err = h * h * speed * abs(rate0) / 8.0
        turn = t <= t_end
        arc = float(np.min(np.hypot(x[turn] - obstacle[0], y[turn] - obstacle[1]))) - 10.0
        assert arc - 2.0 * err - SAMPLING - FLIGHT_ATOL <= b.arc_clearance[0, k], k
        assert b.arc_clearance[0, k] <= arc + FLIGHT_ATOL, k


def test_slow_relative_motion_has_its_closest_point_and_entry_in_closed_form():
    # The obstacle flies nearly the UAV's velocity: relative offset d(t) = (-10, -30) + (0.5,
    # 0) t [m], so |d| is least (30 m) at t = 20 s, and |d| = 30.5 m at (-10 + 0.5 t)^2 = 30.25,
    # t = 9 s. Straight flight (amount 0): clearance 30 - 25 = 5 m < margin 5.5 m.
    p0 = np.array([300.0, -200.0])
    b = heading_bands(p0, 0.0, 40.0, [p0 + [10.0, 30.0]], [[39.5, 0.0]], [25.0], 0.4, 5.5,
                      30.0)
    assert np.allclose(b.clearance[:, 0], 5.0, rtol=0.0, atol=1e-9)
    assert np.allclose(b.time_to_conflict[:, 0], 9.0, rtol=0.0, atol=1e-9)
    assert np.allclose(b.passing_time[:, 0], 20.0, rtol=0.0, atol=1e-9)
    assert np.all(b.worst[:, 0] == 0)


def test_no_obstacle_bands_have_the_documented_fill():
    rate, course = 0.25, -2.0
    b = heading_bands((50.0, 60.0), course, 30.0, np.zeros((0, 2)), np.zeros((0, 2)),
                      np.zeros(0), rate, 5.0, 12.0, step=math.radians(0.5))
    k = np.arange(720)
    assert b.step == pytest.approx(2.0 * math.pi / 720, rel=1e-15)
    assert b.rate == rate and b.lookahead == 12.0 and b.course == course
    assert b.amounts.shape == (720,)
    for name in ('clearance', 'arc_clearance', 'turn_times', 'passing_time', 'worst',
                 'headings', 'time_to_conflict'):
        assert getattr(b, name).shape == (2, 720), name
    assert b.ends.shape == (2, 720, 2) and b.velocities.shape == (2, 720, 2)
    assert np.all(np.isinf(b.clearance)) and np.all(np.isinf(b.arc_clearance))
    assert np.all(b.worst == -1)
    assert np.allclose(b.turn_times, k * b.step / rate, rtol=1e-12, atol=0.0)
    assert np.array_equal(b.passing_time, b.turn_times)
    for i, sense in enumerate(SENSES):
        want = course + sense * k * b.step
        assert np.allclose(b.velocities[i], 30.0 * np.column_stack([np.cos(want),
                                                                      np.sin(want)]),
                           rtol=0.0, atol=1e-9)


def _runs(free):
    """Return the runs of True in a boolean sequence, by a plain scan."""
    out, lo = [], None
    for k, f in enumerate(list(free) + [False]):
        if f and lo is None:
            lo = k
        elif not f and lo is not None:
            out.append((lo, k - 1))
            lo = None
    return out


PATTERNS = {
    'none': [],
    'all': [(0, 359)],
    'one': [(7, 7)],
    'ends': [(0, 4), (350, 359)],
    'several': [(3, 10), (12, 12), (100, 250)],
}


@pytest.mark.parametrize('name', sorted(PATTERNS))
def test_intervals_match_a_plain_scan_of_free(name):
    b = heading_bands((0.0, 0.0), 0.7, 40.0, [[500.0, 500.0]], [[0.0, 0.0]], [20.0], 0.4, 5.0,
                      20.0)
    free = np.zeros((2, 360), dtype=bool)
    for lo, hi in PATTERNS[name]:
        free[0, lo:hi + 1] = True
    free[1] = free[0, ::-1]
    b = replace(b, clearance=np.where(free, 10.0, 0.0))
    for i, sense in enumerate(SENSES):
        runs = _runs(free[i])
        assert b.intervals(i) == runs
        assert b.first_free_interval(i) == (runs[0] if runs else None)
        want = [(sense, math.remainder(sense * lo * b.step, 2 * math.pi),
                 math.remainder(sense * hi * b.step, 2 * math.pi)) for lo, hi in runs]
        got = [c for c in b.conflict_intervals() if c[0] == sense]
        assert len(got) == len(want)
        for (s_got, lo_got, hi_got), (_, lo_want, hi_want) in zip(got, want, strict=True):
            assert s_got == sense
            assert abs(math.remainder(lo_got - lo_want, 2 * math.pi)) < 1e-9
            assert abs(math.remainder(hi_got - hi_want, 2 * math.pi)) < 1e-9
    assert b.any_free == bool(PATTERNS[name])


def test_heading_change_is_the_course_change_of_the_manoeuvre():
    b = heading_bands((0.0, 0.0), 0.7, 40.0, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0),
                      0.4, 5.0, 20.0)
    for i, sense in enumerate(SENSES):
        for k in (0, 1, 45, 179, 181, 300):
            want = sense * k * b.step
            got = b.heading_change(i, k)
            assert -math.pi < got <= math.pi
            assert abs(math.remainder(got - want, 2 * math.pi)) < 1e-9


def test_lookahead_for_in_closed_form():
    v = 40.0
    assert lookahead_for(v, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), 30.0, 90.0) == 30.0
    # three obstacles: (d + R) / ||v_j| - V| = 120 / 0.5, 35 / 30, 75 / 10
    pos = np.array([[60.0, 80.0], [-30.0, 0.0], [0.0, 40.0]])
    vel = np.array([[0.0, 40.5], [10.0, 0.0], [-30.0, 0.0]])
    rad = np.array([20.0, 5.0, 35.0])
    assert lookahead_for(v, pos, vel, rad, 1.0, 1000.0) == pytest.approx(240.0, rel=1e-12)
    assert lookahead_for(v, pos[1:], vel[1:], rad[1:], 1.0, 1000.0) == pytest.approx(7.5)
    assert lookahead_for(v, pos[1:], vel[1:], rad[1:], 8.0, 1000.0) == 8.0
    assert lookahead_for(v, pos, vel, rad, 1.0, 100.0) == 100.0
    # an obstacle at the UAV's speed: the closing speed floor 1e-3 m/s
    same = lookahead_for(v, [[100.0, 0.0]], [[0.0, 40.0]], [20.0], 1.0, 1e6)
    assert same == pytest.approx(120.0 / 1e-3, rel=1e-12)
    # radii given as a column are flattened
    assert lookahead_for(v, pos, vel, rad[:, None], 1.0, 1000.0) == pytest.approx(240.0)


def test_inputs_of_other_shapes_are_flattened():
    pos, vel = [[200.0, 30.0], [150.0, -60.0]], [[-20.0, 0.0], [0.0, 15.0]]
    a = heading_bands((5.0, 6.0), 0.1, 40.0, pos, vel, [20.0, 25.0], 0.4, 5.0, 20.0,
                      wind=(2.0, -1.0))
    b = heading_bands([[5.0, 6.0]], 0.1, 40.0, pos, vel, [[20.0], [25.0]], 0.4, 5.0, 20.0,
                      wind=[[2.0, -1.0]])
    assert np.array_equal(a.clearance, b.clearance) and np.array_equal(a.ends, b.ends)


_GOOD = dict(position=(0.0, 0.0), course=0.0, speed=40.0, positions=[[300.0, 0.0]],
             velocities=[[-20.0, 0.0]], radii=[20.0], rate=0.4, margin=5.0, lookahead=30.0)


@pytest.mark.parametrize('change, message', [
    (dict(position=(np.nan, 0.0)), r'^position must be a finite \(x, y\) pair'),
    (dict(position=(0.0, 0.0, 0.0)), r'^position must be a finite \(x, y\) pair'),
    (dict(wind=(0.0, np.inf)), r'^wind must be a finite \(x, y\) pair'),
    (dict(wind=(1.0, 2.0, 3.0)), r'^wind must be a finite \(x, y\) pair'),
    (dict(speed=0.0), r'^speed=0.0 must be a finite value > 0'),
    (dict(speed=-1.0), r'^speed=-1.0 must be a finite value > 0'),
    (dict(speed=math.inf), r'^speed=inf must be'),
    (dict(rate=0.0), r'^rate=0.0 must be a finite value > 0'),
    (dict(rate=-0.5), r'^rate=-0.5 must be'),
    (dict(lookahead=0.0), r'^lookahead=0.0 must be a finite value > 0'),
    (dict(lookahead=-3.0), r'^lookahead=-3.0 must be'),
    (dict(margin=-1.0), r'^margin=-1.0 must be a finite value >= 0 \[m\]'),
    (dict(margin=math.nan), r'^margin=nan must be'),
    (dict(course=math.nan), r'^course=nan must be finite \[rad\]'),
    (dict(step=0.0), r'^step=0.0 must be in \(0, 1 deg\] \[rad\]'),
    (dict(step=0.02), r'^step=0.02 must be in'),
    (dict(accel=-1.0), r'^accel=-1.0 must be a finite value >= 0 \[rad/s\^2\] and rate0=0'),
    (dict(accel=math.nan), r'^accel=nan must be'),
    (dict(accel=1.0, rate0=math.inf), r'^accel=1.0 must be .* rate0=inf finite \[rad/s\]'),
    (dict(positions=[[300.0, 0.0], [0.0, 300.0]]),
     r'^positions, velocities and radii must have shapes \(n, 2\), \(n, 2\), \(n,\); '
     r'got \(2, 2\), \(1, 2\), \(1,\)'),
    (dict(velocities=[[1.0, 0.0], [0.0, 1.0]]), r'^positions, velocities and radii must'),
    (dict(radii=[0.0]), r'^obstacle positions and velocities must be finite and radii > 0$'),
    (dict(radii=[-2.0]), r'^obstacle positions and velocities must be finite and radii > 0$'),
    (dict(positions=[[np.nan, 0.0]]), r'^obstacle positions and velocities must be finite'),
    (dict(velocities=[[np.inf, 0.0]]), r'^obstacle positions and velocities must be finite'),
    (dict(wind=(40.0, 0.0)), r'^ground speed 40.0 and wind \[40.0, 0.0\] leave no air speed'),
])
def test_bad_arguments_are_named(change, message):
    with pytest.raises(ValueError, match=message):
        heading_bands(**{**_GOOD, **change})


@pytest.mark.parametrize('change', [
    dict(speed=0.5, rate=0.005), dict(lookahead=0.5), dict(margin=0.0), dict(radii=[0.5]),
    dict(wind=(39.5, 0.0)), dict(step=math.radians(1.0)), dict(rate=0.9),
])
def test_small_but_valid_arguments_are_accepted(change):
    b = heading_bands(**{**_GOOD, **change})
    assert b.clearance.shape == b.turn_times.shape
