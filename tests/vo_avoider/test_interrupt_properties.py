"""
The printed decision and the interrupt point Q (issue 17, mutation testing of interrupt.py).

Expected values are computed here: the time to collision from the quadratic |p - w t| = R
solved with numpy.roots, the turn angles by a brute-force scan of UAV headings (a heading is
safe when the closest approach of the straight-line relative motion is at least R), Q from
the section 2.3 formula written out with cos/sin of pi + theta_o.
"""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from vo_avoider.config import AvoiderConfig
from vo_avoider.interrupt import (
    ANTICLOCKWISE,
    CLOCKWISE,
    NO_SIDE,
    PARALLEL_SIN,
    STATIC_SPEED,
    choose_side,
    decide,
    interrupt_point,
    q_heading_for,
    velocity_side,
    wrap_angle,
)

CFG = AvoiderConfig(safety_radius=0.0)
SPEED = 50.0


def _ttc(pu, vu, o, vo, r):
    """First t >= 0 with |(o + vo t) - (pu + vu t)| = r, or inf (numpy.roots of the quadratic)."""
    p = np.asarray(o, float) - np.asarray(pu, float)
    w = np.asarray(vo, float) - np.asarray(vu, float)
    roots = np.roots([w @ w, 2 * (p @ w), p @ p - r * r])
    real = sorted(x.real for x in roots if abs(x.imag) < 1e-9 and x.real >= 0)
    return real[0] if real else math.inf


def _misses(heading, o, vo, r, speed=SPEED):
    """Return True when flying ``heading`` at ``speed`` keeps r from the obstacle (t >= 0)."""
    w = speed * np.array([math.cos(heading), math.sin(heading)]) - np.asarray(vo, float)
    p = np.asarray(o, float)
    ww = w @ w
    t = max(0.0, (p @ w) / ww) if ww > 0 else 0.0
    return np.hypot(*(p - w * t)) >= r * (1 - 1e-12)


def _brute_turn(heading, obstacles, side, n=200001):
    """Smallest rotation on ``side`` (0..pi) that misses all obstacles (brute-force scan)."""
    deltas = np.linspace(0.0, math.pi, n)
    for d in deltas:
        h = heading + side * d
        if all(_misses(h, o, vo, r) for o, vo, r in obstacles):
            return d
    return math.inf


def _on_course(vo, t=12.0, offset=(0.0, 10.0)):
    """Obstacle position that meets a UAV flying +x at SPEED from the origin at time t."""
    return np.array([SPEED * t, 0.0]) - t * np.asarray(vo, float) + np.asarray(offset)


def _q_printed(o_hat, vo, r):
    theta_o = math.atan2(vo[1], vo[0])
    return np.asarray(o_hat) + r * np.array([math.cos(math.pi + theta_o),
                                             math.sin(math.pi + theta_o)])


# ---- velocity_side, choose_side, wrap_angle --------------------------------------------------

@given(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi), st.floats(0.5, 80.0))
def test_velocity_side_turns_away_from_the_obstacle_velocity(heading, course, speed_o):
    vo = speed_o * np.array([math.cos(course), math.sin(course)])
    rel = wrap_angle(course - heading)            # obstacle course seen from the UAV heading
    side = velocity_side(heading, vo)
    if abs(math.sin(rel)) <= 1e-6:
        return
    # the obstacle moves to the UAV's left (0 < rel < pi): turning away is clockwise
    assert side == (CLOCKWISE if rel > 0 else ANTICLOCKWISE)
    # and turning to that side by a small angle increases the angle to v_o
    d = 0.5 * min(abs(rel), math.pi - abs(rel))     # stays clear of 0 and pi
    before = abs(wrap_angle(course - heading))
    after = abs(wrap_angle(course - (heading + side * d)))
    assert after > before


def test_velocity_side_thresholds_are_relative_to_the_obstacle_speed():
    # a fast obstacle almost parallel: |sin| = 1e-10 < PARALLEL_SIN names no side ...
    assert velocity_side(0.0, (1000.0, 1000.0 * 1e-10)) == NO_SIDE
    assert velocity_side(0.0, (1000.0, -1000.0 * 1e-10)) == NO_SIDE
    # ... and |sin| = 1e-8 does, at any obstacle speed
    for s in (1e-3, 1.0, 1000.0):
        assert velocity_side(0.0, (s, s * 1e-8)) == CLOCKWISE
        assert velocity_side(0.0, (-s, -s * 1e-8)) == ANTICLOCKWISE
    assert velocity_side(0.0, (0.0, 1e-10)) == NO_SIDE            # static (|v_o| <= 1e-9)
    assert velocity_side(0.0, (0.0, 3e-9)) == CLOCKWISE           # slow but moving
    assert velocity_side(0.0, (0.0, -STATIC_SPEED)) == NO_SIDE
    assert velocity_side(0.0, (1.0, PARALLEL_SIN)) == NO_SIDE     # the threshold itself
    assert velocity_side(math.pi / 2, (-1.0, 0.0)) == CLOCKWISE
    assert velocity_side(math.pi / 2, [1.0, 0.0]) == ANTICLOCKWISE


@pytest.mark.parametrize('a,want', [(0.0, 0.0), (math.pi, -math.pi), (3 * math.pi, -math.pi),
                                    (3 * math.pi / 2, -math.pi / 2), (7.0, 7.0 - 2 * math.pi),
                                    (-7.0, -7.0 + 2 * math.pi), (100.0, 100.0 - 32 * math.pi)])
def test_wrap_angle(a, want):
    assert wrap_angle(a) == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize('psi,phi,rule,heading,vo,pref,want', [
    (0.3, 0.5, 'less_angle', 0.0, (0.0, 1.0), NO_SIDE, (ANTICLOCKWISE, 0.3, False)),
    (0.5, 0.3, 'less_angle', 0.0, (0.0, -1.0), NO_SIDE, (CLOCKWISE, 0.3, False)),
    (0.4, 0.4, 'less_angle', 0.0, (0.0, 1.0), NO_SIDE, (ANTICLOCKWISE, 0.4, False)),   # tie
    # the obstacle moves left (+y): away from it is clockwise, even when that is larger
    (0.3, 0.5, 'opposite_obstacle_velocity', 0.0, (0.0, 1.0), NO_SIDE, (CLOCKWISE, 0.5, False)),
    (0.5, 0.3, 'opposite_obstacle_velocity', 0.0, (0.0, -1.0), NO_SIDE,
     (ANTICLOCKWISE, 0.5, False)),
    # head-on (parallel): the rule names no side and falls back to the smaller angle
    (0.5, 0.3, 'opposite_obstacle_velocity', 0.0, (-1.0, 0.0), NO_SIDE, (CLOCKWISE, 0.3, False)),
    (0.3, 0.5, 'opposite_obstacle_velocity', 0.0, (0.0, 0.0), NO_SIDE,
     (ANTICLOCKWISE, 0.3, False)),
    # the rule's side cannot escape: the other side, flagged
    (math.inf, 0.5, 'opposite_obstacle_velocity', 0.0, (0.0, -1.0), NO_SIDE,
     (CLOCKWISE, 0.5, True)),
    (0.2, math.inf, 'opposite_obstacle_velocity', 0.0, (0.0, 1.0), NO_SIDE,
     (ANTICLOCKWISE, 0.2, True)),
    # neither side escapes: the side stays, alpha is inf, no fallback
    (math.inf, math.inf, 'opposite_obstacle_velocity', 0.0, (0.0, 1.0), NO_SIDE,
     (CLOCKWISE, math.inf, False)),
    (math.inf, math.inf, 'less_angle', 0.0, (0.0, 1.0), NO_SIDE, (ANTICLOCKWISE, math.inf, False)),
    # a preferred side is kept when it can escape, whatever the rule says ...
    (0.3, 0.5, 'less_angle', 0.0, (0.0, 1.0), CLOCKWISE, (CLOCKWISE, 0.5, False)),
    (0.5, 0.3, 'opposite_obstacle_velocity', 0.0, (0.0, -1.0), CLOCKWISE,
     (CLOCKWISE, 0.3, False)),
    (0.5, 0.3, 'less_angle', 0.0, (0.0, 1.0), ANTICLOCKWISE, (ANTICLOCKWISE, 0.5, False)),
    # ... and dropped when it cannot
    (0.5, math.inf, 'less_angle', 0.0, (0.0, 1.0), CLOCKWISE, (ANTICLOCKWISE, 0.5, True)),
    # an invalid preferred side is ignored
    (0.5, 0.3, 'less_angle', 0.0, (0.0, 1.0), 2, (CLOCKWISE, 0.3, False)),
])
def test_choose_side(psi, phi, rule, heading, vo, pref, want):
    assert choose_side(psi, phi, rule, heading, vo, pref) == want


def test_choose_side_refuses_an_unknown_rule_by_name():
    with pytest.raises(ValueError, match=r"^rule='left' must be 'less_angle' or "
                                         r"'opposite_obstacle_velocity'$"):
        choose_side(0.1, 0.2, 'left', 0.0, (1.0, 0.0))


# ---- the interrupt point ---------------------------------------------------------------------

@given(st.floats(-500, 500), st.floats(-500, 500), st.floats(-math.pi, math.pi),
       st.floats(0.5, 60.0), st.floats(0.0, 80.0), st.floats(-math.pi, math.pi),
       st.sampled_from([ANTICLOCKWISE, CLOCKWISE]))
def test_printed_q_is_behind_the_obstacle_whatever_the_side(x, y, course, speed_o, radius,
                                                            heading, side):
    vo = speed_o * np.array([math.cos(course), math.sin(course)])
    q = interrupt_point((x, y), vo, radius, heading, side)
    assert np.allclose(q, _q_printed((x, y), vo, radius), rtol=0, atol=1e-9)
    assert np.allclose(interrupt_point((x, y), vo, radius, heading, side, printed=True), q)
    assert np.hypot(q[0] - x, q[1] - y) == pytest.approx(radius, abs=1e-9)


@given(st.floats(-500, 500), st.floats(-500, 500), st.floats(0.0, 80.0),
       st.floats(-math.pi, math.pi), st.sampled_from([ANTICLOCKWISE, CLOCKWISE]))
def test_static_obstacle_q_is_on_the_normal_of_the_turn_side(x, y, radius, heading, side):
    q = interrupt_point((x, y), (0.0, 0.0), radius, heading, side)
    # the normal on the turn side: the heading rotated by side * 90 deg
    n = np.array([math.cos(heading + side * math.pi / 2), math.sin(heading + side * math.pi / 2)])
    assert np.allclose(q, np.array([x, y]) + radius * n, rtol=0, atol=1e-9)
    slow = interrupt_point((x, y), (1e-10, 0.0), radius, heading, side, printed=False)
    assert np.allclose(slow, q, rtol=0, atol=1e-9)
    # |v_o| = STATIC_SPEED itself still counts as static
    edge = interrupt_point((x, y), (STATIC_SPEED, 0.0), radius, heading, side)
    assert np.allclose(edge, q, rtol=0, atol=1e-9)


@pytest.mark.parametrize('heading,vo,side,where', [
    (0.0, (0.0, -20.0), ANTICLOCKWISE, 'behind'),    # obstacle moves right, turn left: away
    (0.0, (0.0, -20.0), CLOCKWISE, 'ahead'),         # turning towards its velocity
    (0.0, (0.0, 20.0), CLOCKWISE, 'behind'),
    (0.0, (0.0, 20.0), ANTICLOCKWISE, 'ahead'),
    (0.0, (-20.0, 0.0), ANTICLOCKWISE, 'normal'),    # head-on: no side, offset sideways
    (0.0, (20.0, 0.0), CLOCKWISE, 'normal'),         # overtaking
    (1.0, (20.0 * math.cos(1.0), 20.0 * math.sin(1.0)), ANTICLOCKWISE, 'normal'),
])
def test_q_on_the_side_of_the_turn(heading, vo, side, where):
    o, r = np.array([300.0, 40.0]), 35.0
    q = interrupt_point(o, vo, r, heading, side, printed=False)
    u = np.asarray(vo) / np.hypot(*vo)
    n = side * np.array([-math.sin(heading), math.cos(heading)])
    want = {'behind': o - r * u, 'ahead': o + r * u, 'normal': o + r * n}[where]
    assert np.allclose(q, want, rtol=0, atol=1e-9)


def test_q_heading_rules():
    pu, q = np.array([10.0, -5.0]), np.array([310.0, 295.0])
    assert q_heading_for('turned', pu, 3.0, ANTICLOCKWISE, 0.5, q) == \
        pytest.approx(3.5 - 2 * math.pi, abs=1e-12)            # wrapped to (-pi, pi]
    assert q_heading_for('turned', pu, -3.0, CLOCKWISE, 0.5, q) == \
        pytest.approx(-3.5 + 2 * math.pi, abs=1e-12)
    assert q_heading_for('turned', pu, 0.2, CLOCKWISE, 0.5, q) == pytest.approx(-0.3, abs=1e-12)
    chord = math.atan2(300.0, 300.0)
    assert q_heading_for('chord', pu, 0.2, CLOCKWISE, 0.5, q) == pytest.approx(chord, abs=1e-12)
    assert q_heading_for('turned', pu, 0.2, CLOCKWISE, math.inf, q) == \
        pytest.approx(chord, abs=1e-12)
    assert q_heading_for('chord', [0, 0], 0.0, 1, 0.1, [-1.0, -1e-3]) == \
        pytest.approx(math.atan2(-1e-3, -1.0), abs=1e-12)


# ---- the whole decision ----------------------------------------------------------------------

def _scene(rng, n):
    pos = np.c_[rng.uniform(150.0, 900.0, n), rng.uniform(-400.0, 400.0, n)]
    course = rng.uniform(-math.pi, math.pi, n)
    speed = rng.uniform(0.0, 35.0, n)
    vel = speed[:, None] * np.c_[np.cos(course), np.sin(course)]
    rad = rng.uniform(15.0, 60.0, n)
    return pos, vel, rad


def _check_decision(d, pu, heading, pos, vel, rad, cfg):
    vu = SPEED * np.array([math.cos(heading), math.sin(heading)])
    ttc = np.array([_ttc(pu, vu, o, v, r) for o, v, r in zip(pos, vel, rad, strict=True)])
    inside = np.hypot(*(pos - pu).T) <= rad
    ttc[inside] = math.inf                         # INSIDE obstacles never decide
    if not np.any(np.isfinite(ttc)):
        assert not d.needed and d.side == NO_SIDE and d.deciding == -1
        assert math.isinf(d.guidance_time) and d.alpha == 0.0 and d.escapable
        assert np.array_equal(d.q, pu) and d.q_heading == heading and d.radius_q == 0.0
        assert d.psi == 0.0 and d.phi == 0.0 and not d.side_fallback
        assert d.rule == cfg.turn_side_rule
        return False
    k = int(np.argmin(ttc))
    assert d.needed and d.deciding == k
    assert d.guidance_time == pytest.approx(ttc[k], rel=1e-9, abs=1e-9)
    o_hat = pos[k] + vel[k] * ttc[k]
    assert np.allclose(d.obstacle_at_t, o_hat, rtol=0, atol=1e-6)
    r_q = max(rad[k] + cfg.q_margin, 0.0)
    assert d.radius_q == pytest.approx(r_q, abs=1e-12)
    if np.hypot(*vel[k]) > STATIC_SPEED:
        want_q = _q_printed(o_hat, vel[k], r_q)
    else:
        n = d.side * np.array([-math.sin(heading), math.cos(heading)])
        want_q = o_hat + r_q * n
    assert np.allclose(d.q, want_q, rtol=0, atol=1e-6)
    col = d.report.colliding
    assert d.psi == np.max(d.psi_i[col]) and d.phi == np.max(d.phi_i[col])
    assert d.alpha == (d.psi if d.side == ANTICLOCKWISE else d.phi)
    assert d.escapable == math.isfinite(d.alpha)
    assert d.rule == cfg.turn_side_rule
    if cfg.q_heading == 'turned' and math.isfinite(d.alpha):
        assert d.q_heading == pytest.approx(wrap_angle(heading + d.side * d.alpha), abs=1e-12)
    else:
        assert d.q_heading == pytest.approx(math.atan2(*(d.q - pu)[::-1]), abs=1e-12)
    return True


@settings(max_examples=40)
@given(st.integers(0, 2 ** 31), st.integers(1, 4), st.floats(-math.pi, math.pi),
       st.sampled_from(['less_angle', 'opposite_obstacle_velocity']),
       st.sampled_from(['turned', 'chord']), st.floats(-40.0, 10.0))
def test_decision_against_independent_collision_times_and_q(seed, n, heading, rule, qh,
                                                            margin):
    rng = np.random.default_rng(seed)
    pos, vel, rad = _scene(rng, n)
    # aim the first obstacle at the UAV so that most scenes need a decision
    pu = np.array([rng.uniform(-50, 50), rng.uniform(-50, 50)])
    meet = rng.uniform(4.0, 12.0)
    vu = SPEED * np.array([math.cos(heading), math.sin(heading)])
    pos[0] = pu + vu * meet - vel[0] * meet + rng.uniform(-10, 10, 2)
    cfg = CFG.updated({'turn_side_rule': rule, 'q_heading': qh, 'q_margin': margin})
    d = decide(pu, heading, SPEED, pos, vel, rad, cfg)
    _check_decision(d, pu, heading, pos, vel, rad, cfg)


def test_most_random_scenes_need_a_decision_and_all_are_checked():
    rng = np.random.default_rng(7)
    needed = 0
    for i in range(60):
        n = 1 + i % 4
        pos, vel, rad = _scene(rng, n)
        heading = rng.uniform(-math.pi, math.pi)
        pu = rng.uniform(-50, 50, 2)
        vu = SPEED * np.array([math.cos(heading), math.sin(heading)])
        meet = rng.uniform(4.0, 12.0)
        pos[0] = pu + vu * meet - vel[0] * meet
        if i % 5 == 0:
            vel[0] = 0.0                                # a static obstacle decides
            pos[0] = pu + vu * meet
        rule = ('less_angle', 'opposite_obstacle_velocity')[i % 2]
        cfg = CFG.updated({'turn_side_rule': rule, 'q_heading': ('turned', 'chord')[i % 3 == 0],
                           'q_margin': (0.0, 7.5, -100.0)[i % 3]})
        d = decide(pu, heading, SPEED, pos, vel, rad, cfg)
        needed += _check_decision(d, pu, heading, pos, vel, rad, cfg)
    assert needed >= 50


@pytest.mark.parametrize('vo', [(0.0, -25.0), (0.0, 25.0), (-20.0, 5.0), (0.0, 0.0)])
def test_turn_angles_are_the_smallest_escaping_rotations(vo):
    o, r = _on_course(vo), 40.0
    d = decide((0.0, 0.0), 0.0, SPEED, [o], [vo], [r], CFG)
    assert d.needed
    obstacles = [(o, np.asarray(vo), r)]
    psi = _brute_turn(0.0, obstacles, ANTICLOCKWISE, n=20001)
    phi = _brute_turn(0.0, obstacles, CLOCKWISE, n=20001)
    step = math.pi / 20000
    assert d.psi == pytest.approx(psi, abs=step) and d.phi == pytest.approx(phi, abs=step)
    if np.hypot(*vo) > 0:
        want_side = -np.sign(vo[1]) if vo[1] != 0 else (ANTICLOCKWISE if psi <= phi else
                                                        CLOCKWISE)
    else:
        want_side = ANTICLOCKWISE if psi <= phi else CLOCKWISE
    assert d.side == want_side


def test_the_first_collision_decides_and_the_angles_cover_every_obstacle():
    # obstacle 1 meets the UAV first; obstacle 0 needs the larger clockwise turn
    pos = np.array([[800.0, 60.0], [400.0, -30.0], [-500.0, 0.0]])
    vel = np.array([[-10.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    rad = np.array([120.0, 40.0, 30.0])
    d = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, CFG.updated({'turn_side_rule':
                                                                   'less_angle'}))
    assert d.deciding == 1
    assert d.guidance_time == pytest.approx(_ttc((0, 0), (SPEED, 0), pos[1], vel[1], rad[1]),
                                            rel=1e-12)
    obstacles = [(pos[i], vel[i], rad[i]) for i in (0, 1)]
    phi = _brute_turn(0.0, obstacles, CLOCKWISE, n=20001)
    psi = _brute_turn(0.0, obstacles, ANTICLOCKWISE, n=20001)
    assert d.phi == pytest.approx(phi, abs=math.pi / 20000)
    assert d.psi == pytest.approx(psi, abs=math.pi / 20000)
    assert d.alpha == min(d.psi, d.phi)
    # the static deciding obstacle: Q on the normal of the turn side, R from obstacle 1 only
    n = d.side * np.array([0.0, 1.0])
    assert np.allclose(d.q, pos[1] + 40.0 * n, atol=1e-9)


def test_an_inside_obstacle_is_reported_but_does_not_decide():
    pos = np.array([[10.0, 0.0], [600.0, 0.0]])
    vel = np.array([[0.0, 0.0], [-10.0, 0.0]])
    rad = np.array([30.0, 40.0])
    d = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, CFG)
    assert d.needed and d.deciding == 1
    only_inside = decide((0.0, 0.0), 0.0, SPEED, pos[:1], vel[:1], rad[:1], CFG)
    assert not only_inside.needed and only_inside.deciding == -1


def test_no_decision_keeps_the_uav_position_and_heading():
    pu = np.array([12.0, -3.0])
    cfg = CFG.updated({'turn_side_rule': 'less_angle'})
    d = decide(pu, 0.7, SPEED, [[-500.0, 0.0]], [[0.0, 0.0]], [20.0], cfg)
    assert d.needed is False and d.side == NO_SIDE and d.deciding == -1
    assert d.psi == 0.0 and d.phi == 0.0 and d.alpha == 0.0
    assert type(d.psi) is float and type(d.phi) is float and type(d.alpha) is float
    assert d.escapable is True and d.side_fallback is False and d.rule == 'less_angle'
    assert math.isinf(d.guidance_time) and d.guidance_time > 0
    assert np.array_equal(d.q, pu) and d.q is not pu and d.q_heading == 0.7
    assert np.array_equal(d.obstacle_at_t, [0.0, 0.0]) and d.radius_q == 0.0
    assert d.psi_i.shape == (1,) and d.phi_i.shape == (1,)


def test_negative_margin_clips_r_at_zero_and_q_is_the_obstacle_centre():
    pos, vel, rad = np.array([_on_course((0.0, 10.0))]), np.array([[0.0, 10.0]]), np.array([30.0])
    d = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, CFG.updated({'q_margin': -50.0}))
    assert d.needed and d.radius_q == 0.0
    assert np.allclose(d.q, d.obstacle_at_t, atol=1e-12)
    e = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, CFG.updated({'q_margin': -10.0}))
    assert e.radius_q == pytest.approx(20.0, abs=1e-12)


@pytest.mark.parametrize('speed', [0.0, -5.0, math.nan, math.inf])
def test_decide_refuses_a_bad_speed_by_name(speed):
    with pytest.raises(ValueError, match=r'^speed=.* must be a finite value > 0 \[m/s\]$'):
        decide((0, 0), 0.0, speed, [[600.0, 0.0]], [[0.0, 0.0]], [30.0], CFG)


def test_a_slow_uav_is_a_valid_uav():
    # 0.5 m/s: any speed > 0 is accepted; the obstacle 20 m ahead at rest is met at t = 20 s
    d = decide((0.0, 0.0), 0.0, 0.5, [[20.0, 0.0]], [[0.0, 0.0]], [10.0], CFG)
    assert d.needed and d.guidance_time == pytest.approx(20.0, rel=1e-12)


def test_decide_accepts_integer_input():
    a = decide((0, 0), 0, 50, [[600, 310]], [[0, -25]], [40], CFG)
    b = decide((0.0, 0.0), 0.0, 50.0, [[600.0, 310.0]], [[0.0, -25.0]], [40.0], CFG)
    assert a.needed and np.allclose(a.q, b.q) and a.alpha == b.alpha
    assert isinstance(a.q_heading, float) and isinstance(a.guidance_time, float)
    assert isinstance(a.psi, float) and isinstance(a.deciding, int)


def test_preferred_side_is_kept_by_the_decision():
    pos, vel, rad = np.array([[600.0, 310.0]]), np.array([[0.0, -25.0]]), np.array([40.0])
    free = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, CFG)
    assert free.needed
    kept = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, CFG, preferred_side=-free.side)
    assert kept.side == -free.side and kept.side_fallback is False
    assert kept.alpha == (kept.psi if kept.side == ANTICLOCKWISE else kept.phi)


def test_an_unescapable_side_falls_back_and_max_turn_limits_the_angles():
    pos, vel, rad = np.array([_on_course((-10.0, -5.0), offset=(0.0, 0.0))]), \
        np.array([[-10.0, -5.0]]), np.array([60.0])
    free = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, CFG)
    assert free.needed and min(free.psi, free.phi) > 0.05
    small = min(free.psi, free.phi)
    big = max(free.psi, free.phi)
    cfg = CFG.updated({'max_turn': 0.5 * (small + big)})
    d = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, cfg,
               preferred_side=ANTICLOCKWISE if free.psi == big else CLOCKWISE)
    assert d.alpha == pytest.approx(small, abs=1e-12) and d.escapable
    assert math.isinf(max(d.psi, d.phi))
    assert d.side_fallback is True                   # the kept side could not escape
    assert free.side_fallback is False
    cfg = CFG.updated({'max_turn': 0.5 * small})
    d = decide((0.0, 0.0), 0.0, SPEED, pos, vel, rad, cfg)
    assert math.isinf(d.alpha) and not d.escapable and not d.side_fallback
    # no escaping turn: the heading at Q falls back to the chord
    assert d.q_heading == pytest.approx(math.atan2(d.q[1], d.q[0]), abs=1e-12)
