"""Collision cones, time to collision and turn angles (vo_avoider.cones)."""

import math

from hypothesis import assume, event, example, given
from hypothesis import strategies as st
import numpy as np
import pytest
from vo_tolerances import ATOL_ANGLE, ATOL_TIME, RTOL_ALGEBRA

from vo_avoider.cones import (
    ConeStatus,
    boundary_offset,
    collision_cones,
    heading_velocity,
    turn_angles,
)


def _scene(pu, heading, speed, pos, vel, radius):
    vu = heading_velocity(speed, heading)
    rep = collision_cones(pu, vu, [pos], [vel], [radius])
    psi, phi = turn_angles(speed, heading, [pos], [vel], rep)
    return rep, float(psi[0]), float(phi[0])


def _brute_turn(speed, heading, pos, vel, radius, sign, n=200001):
    """Independent check: first heading on a fine grid where the straight-line miss >= R."""
    deltas = np.linspace(0.0, math.pi, n)
    for d in deltas[1:]:
        h = heading + sign * d
        w = heading_velocity(speed, h) - np.asarray(vel)
        p = np.asarray(pos)
        pw = p @ w
        miss = abs(p[0] * w[1] - p[1] * w[0]) / np.linalg.norm(w)
        if pw <= 0 or miss >= radius:
            return d
    return math.inf


def test_head_on_is_colliding_with_exact_time_and_symmetric_turns():
    rep, psi, phi = _scene((0, 0), 0.0, 50.0, (1000.0, 0.0), (-30.0, 0.0), 40.0)
    assert rep.status[0] == ConeStatus.COLLIDING
    assert rep.time_to_collision[0] == pytest.approx((1000.0 - 40.0) / 80.0, rel=RTOL_ALGEBRA)
    assert rep.miss_distance[0] == pytest.approx(0.0, abs=1e-9)
    assert psi == pytest.approx(phi, abs=ATOL_ANGLE)
    assert psi == pytest.approx(_brute_turn(50.0, 0.0, (1000, 0), (-30, 0), 40.0, 1),
                                abs=2e-5)


@pytest.mark.parametrize('side', [1.0, -1.0])
def test_crossing_from_either_side_turns_behind_the_obstacle_with_less_angle(side):
    # obstacle crossing the UAV's track towards -side*y; passing behind it is the smaller turn
    # only when the obstacle is slow; here we only check the mirror relation and exactness.
    pos, vel = (600.0, side * 300.0), (0.0, -side * 25.0)
    rep, psi, phi = _scene((0, 0), 0.0, 50.0, pos, vel, 30.0)
    assert rep.status[0] == ConeStatus.COLLIDING
    for angle, sign in ((psi, 1), (phi, -1)):
        assert abs(boundary_offset(50.0, sign * angle, vel, rep.bearing[0],
                                   rep.half_angle[0])) <= ATOL_ANGLE
        assert angle == pytest.approx(_brute_turn(50.0, 0.0, pos, vel, 30.0, sign), abs=2e-5)


def test_overtaking_slower_obstacle_collides_and_parallel_track_does_not():
    rep, psi, phi = _scene((0, 0), 0.0, 50.0, (300.0, 0.0), (20.0, 0.0), 25.0)
    assert rep.status[0] == ConeStatus.COLLIDING
    assert rep.time_to_collision[0] == pytest.approx(275.0 / 30.0, rel=RTOL_ALGEBRA)
    assert psi == pytest.approx(phi, abs=ATOL_ANGLE)
    rep, psi, phi = _scene((0, 0), 0.0, 50.0, (300.0, 100.0), (20.0, 0.0), 25.0)
    assert rep.status[0] == ConeStatus.CLEAR
    assert rep.miss_distance[0] == pytest.approx(100.0, rel=RTOL_ALGEBRA)
    assert math.isinf(rep.time_to_collision[0]) and psi == phi == 0.0


def test_zero_relative_velocity_moving_away_and_inside_are_explicit_values():
    rep, psi, phi = _scene((0, 0), 0.0, 40.0, (100.0, 0.0), (40.0, 0.0), 20.0)
    assert rep.status[0] == ConeStatus.NO_RELATIVE_MOTION
    assert rep.miss_distance[0] == 100.0 and math.isinf(rep.time_to_collision[0])
    rep, psi, phi = _scene((0, 0), math.pi, 40.0, (100.0, 0.0), (0.0, 0.0), 20.0)
    assert rep.status[0] == ConeStatus.RECEDING and psi == phi == 0.0
    rep, psi, phi = _scene((0, 0), 0.0, 40.0, (10.0, 0.0), (0.0, 0.0), 20.0)
    assert rep.status[0] == ConeStatus.INSIDE and rep.time_to_collision[0] == 0.0
    # half-plane escape: a quarter turn either way stops the approach
    assert psi == pytest.approx(math.pi / 2, abs=ATOL_ANGLE)
    assert phi == pytest.approx(math.pi / 2, abs=ATOL_ANGLE)
    for arr in (rep.distance, rep.half_angle, rep.miss_distance, rep.time_closest):
        assert not np.any(np.isnan(arr))


def test_obstacle_faster_than_uav_from_behind_cannot_be_escaped():
    # the whole circle of reachable relative velocities lies inside the cone
    rep, psi, phi = _scene((0, 0), 0.0, 20.0, (-150.0, 0.0), (60.0, 0.0), 80.0)
    assert rep.status[0] == ConeStatus.COLLIDING
    assert math.isinf(psi) and math.isinf(phi)


def test_obstacle_faster_than_uav_can_leave_one_side_unescapable():
    # searched example: escape anticlockwise would need more than a half-turn
    found = False
    rng = np.random.default_rng(5)
    for _ in range(4000):
        pos = rng.uniform(-300, 300, 2)
        vel = rng.uniform(-80, 80, 2)
        rep, psi, phi = _scene((0, 0), 0.0, 30.0, pos, vel, 40.0)
        if rep.status[0] == ConeStatus.COLLIDING and math.isinf(psi) != math.isinf(phi):
            found = True
            assert np.linalg.norm(vel) > 30.0     # only a faster obstacle can do this
            finite = phi if math.isinf(psi) else psi
            sign = -1 if math.isinf(psi) else 1
            assert abs(boundary_offset(30.0, sign * finite, vel, rep.bearing[0],
                                       rep.half_angle[0])) <= ATOL_ANGLE
    assert found


def test_several_obstacles_are_independent_rows():
    pos = [(1000.0, 0.0), (300.0, 100.0), (10.0, 0.0)]
    vel = [(-30.0, 0.0), (20.0, 0.0), (0.0, 0.0)]
    rad = [40.0, 25.0, 20.0]
    vu = heading_velocity(50.0, 0.0)
    rep = collision_cones((0, 0), vu, pos, vel, rad)
    assert rep.status.tolist() == [ConeStatus.COLLIDING, ConeStatus.CLEAR, ConeStatus.INSIDE]
    for j in range(3):
        one = collision_cones((0, 0), vu, [pos[j]], [vel[j]], [rad[j]])
        assert one.status[0] == rep.status[j]
        assert one.time_to_collision[0] == rep.time_to_collision[j]


def test_bad_input_names_the_argument():
    vu = heading_velocity(50.0, 0.0)
    with pytest.raises(ValueError, match='radii'):
        collision_cones((0, 0), vu, [(1, 1)], [(0, 0)], [-1.0])
    with pytest.raises(ValueError, match='positions'):
        collision_cones((0, 0), vu, [(np.nan, 1)], [(0, 0)], [1.0])
    with pytest.raises(ValueError, match='uav_velocity'):
        collision_cones((0, 0), (np.inf, 0), [(1, 1)], [(0, 0)], [1.0])
    with pytest.raises(ValueError, match='speed'):
        turn_angles(0.0, 0.0, [(1, 1)], [(0, 0)], collision_cones((0, 0), vu, [(1, 1)],
                                                                  [(0, 0)], [1.0]))


coord = st.floats(-800.0, 800.0)
speed_o = st.floats(0.0, 80.0)
angle = st.floats(-math.pi, math.pi)


def _closest_ahead(pos, w, t_max=1e4, n=200001):
    """Return min over t in [0, t_max] of |pos - w t|, by a dense scan (not the closed form)."""
    t = np.linspace(0.0, t_max, n)
    d = np.hypot(pos[0] - w[0] * t, pos[1] - w[1] * t)
    i = int(np.argmin(d))
    lo, hi = t[max(i - 1, 0)], t[min(i + 1, n - 1)]      # refine the bracket of the minimum
    t = np.linspace(lo, hi, 2001)
    return float(np.min(np.hypot(pos[0] - w[0] * t, pos[1] - w[1] * t)))


@given(coord, coord, speed_o, angle, st.floats(10.0, 70.0), angle, st.floats(5.0, 60.0),
       st.booleans(), st.floats(0.5, 30.0), st.floats(-0.95, 0.95))
# grazing lines (miss exactly R, decided by rounding), found by a review
@example(1.0, 5.0, 1.2262890021269968, 0.0, 15.0, 0.0, 5.0, False, 1.0, 0.0)
@example(-800.0, 5.0, 0.0, 0.0, 10.0, math.pi, 5.0, False, 1.0, 0.0)
def test_random_encounters(x, y, so, tho, v, th, radius, on_course, horizon, frac):
    # Half the examples are put on a collision course by construction (a uniformly random
    # scene is COLLIDING in about 2 % of draws); every example checks its status against an
    # independent dense scan of the relative motion. Equal speeds put the cone's apex on the
    # circle of reachable relative velocities (see _colliding_obstacle): excluded.
    assume(abs(v - so) > 1e-6 * v)
    vel = so * np.array([math.cos(tho), math.sin(tho)])
    pos = _colliding_obstacle(v, th, vel, radius, horizon, frac) if on_course \
        else np.array([x, y])
    rep, psi, phi = _scene((0, 0), th, v, pos, vel, radius)
    assert not np.isnan([psi, phi, rep.time_to_collision[0], rep.miss_distance[0]]).any()
    status = ConeStatus(int(rep.status[0]))
    event(f'status {status.name}')
    w = heading_velocity(v, th) - vel
    d0 = float(np.linalg.norm(pos))
    if status == ConeStatus.INSIDE:
        assert d0 <= radius * (1 + 1e-12)
        return
    assert d0 > radius
    if status == ConeStatus.RECEDING:
        assert pos @ w <= 0.0                 # the distance does not decrease
        return
    closest = _closest_ahead(pos, w, t_max=4.0 * d0 / float(np.linalg.norm(w)))
    if status == ConeStatus.CLEAR:
        assert pos @ w > 0.0 and closest >= radius * (1 - 1e-6)
        return
    # a line that grazes the disc is decided by rounding (miss - R ~ -1e-15 m): the scan
    # resolves about 1e-11 m, so COLLIDING is checked to a relative 1e-9
    assert status == ConeStatus.COLLIDING and closest < radius * (1 + 1e-9)
    # t_c is a root of |p - w t| = R, and the distance is larger before it
    tc = rep.time_to_collision[0]
    assert np.linalg.norm(pos - w * tc) == pytest.approx(radius, rel=1e-9)
    assert np.linalg.norm(pos - w * 0.5 * tc) > radius - 1e-9
    assert rep.miss_distance[0] < radius
    # a relative velocity on the cone's edge (the UAV grazing the circle, e.g. 9 mm outside a
    # 55 m one, abeam) needs no turn: a = 0 is then right; the interesting case is inside
    assume(boundary_offset(v, th, vel, rep.bearing[0], rep.half_angle[0]) < -ATOL_ANGLE)
    for a, sign in ((psi, 1), (phi, -1)):
        if math.isinf(a):
            continue
        assert 0.0 < a <= math.pi
        wn = np.linalg.norm(heading_velocity(v, th + sign * a) - vel)
        assume(wn > 1e-3 * v)     # the boundary direction is ill-defined when w ~ 0
        assert abs(boundary_offset(v, th + sign * a, vel, rep.bearing[0],
                                   rep.half_angle[0])) <= ATOL_ANGLE
        # just before the exit the relative velocity is still inside the cone
        before = th + sign * a * (1.0 - 1e-6)
        assert boundary_offset(v, before, vel, rep.bearing[0], rep.half_angle[0]) < 0.0
        # and, without the cone's own bearing and half-angle: after the turn the relative
        # line passes at R, and every heading of a dense scan before it is still on a
        # collision course (so a is the first exit)
        wa = heading_velocity(v, th + sign * a) - vel
        miss = abs(pos[0] * wa[1] - pos[1] * wa[0]) / np.linalg.norm(wa)
        assert miss == pytest.approx(radius, abs=1e-6 * (d0 + radius) * v / np.linalg.norm(wa))
        scan = th + sign * np.linspace(0.0, a * (1.0 - 1e-5), 4001)
        ws = np.column_stack([v * np.cos(scan) - vel[0], v * np.sin(scan) - vel[1]])
        lines = np.abs(pos[0] * ws[:, 1] - pos[1] * ws[:, 0]) / np.hypot(ws[:, 0], ws[:, 1])
        assert np.all((ws @ pos > 0.0) & (lines < radius * (1 + 1e-9)))


@given(st.floats(10.0, 70.0), angle, speed_o, angle, st.floats(5.0, 60.0),
       st.floats(0.5, 30.0), st.floats(-0.95, 0.95))
def test_turn_angles_put_relative_velocity_on_the_boundary(v, th, so, tho, radius, horizon,
                                                           frac):
    vel = so * np.array([math.cos(tho), math.sin(tho)])
    pos = _colliding_obstacle(v, th, vel, radius, horizon, frac)
    rep, psi, phi = _scene((0, 0), th, v, pos, vel, radius)
    assert rep.status[0] == ConeStatus.COLLIDING
    if np.linalg.norm(vel) < v:      # slower obstacle: both sides always escape
        assert math.isfinite(psi) or math.isfinite(phi)
    for a, sign in ((psi, 1), (phi, -1)):
        if math.isinf(a):
            continue
        wn = np.linalg.norm(heading_velocity(v, th + sign * a) - vel)
        assume(wn > 1e-3 * v)
        assert abs(boundary_offset(v, th + sign * a, vel, rep.bearing[0],
                                   rep.half_angle[0])) <= ATOL_ANGLE


def _colliding_obstacle(v, th, vel, radius, horizon, frac):
    """Return an obstacle position whose relative-motion line passes frac * R from the UAV."""
    # Equal speeds put the cone's apex (zero relative velocity) on the circle of reachable
    # relative velocities: the turn to the apex is then decided by rounding, on either side.
    assume(abs(v - float(np.linalg.norm(vel))) > 1e-6 * v)
    w = heading_velocity(v, th) - vel
    wn = np.linalg.norm(w)
    assume(wn > 1.0 and wn * horizon > 2.0 * radius)
    n = np.array([-w[1], w[0]]) / wn
    return w * horizon + frac * radius * n


@given(st.floats(10.0, 70.0), angle, speed_o, angle, st.floats(5.0, 60.0),
       st.floats(0.5, 30.0), st.floats(-0.95, 0.95), angle)
def test_mirrored_and_rotated_scenes(v, th, so, tho, radius, horizon, frac, rot):
    vel = so * np.array([math.cos(tho), math.sin(tho)])
    pos = _colliding_obstacle(v, th, vel, radius, horizon, frac)
    rep, psi, phi = _scene((0, 0), th, v, pos, vel, radius)
    assert rep.status[0] == ConeStatus.COLLIDING
    # mirror in the x axis: psi and phi swap
    mrep, mpsi, mphi = _scene((0, 0), -th, v, pos * [1, -1], vel * [1, -1], radius)
    assert mrep.status[0] == rep.status[0]
    for a, b in ((psi, mphi), (phi, mpsi)):
        assert (math.isinf(a) and math.isinf(b)) or abs(a - b) <= ATOL_ANGLE * 10
    c, s = math.cos(rot), math.sin(rot)
    rmat = np.array([[c, -s], [s, c]])
    rrep, rpsi, rphi = _scene((0, 0), th + rot, v, rmat @ pos, rmat @ vel, radius)
    assert rrep.status[0] == rep.status[0]
    assert rrep.time_to_collision[0] == pytest.approx(rep.time_to_collision[0], rel=1e-9,
                                                      abs=ATOL_TIME)
    for a, b in ((psi, rpsi), (phi, rphi)):
        assert (math.isinf(a) and math.isinf(b)) or abs(a - b) <= ATOL_ANGLE * 10


# -- scenes the first mutation run found untested (docs/mutation_survivors.md) ---------------

def _report_tuple(rep):
    return (rep.status, rep.distance, rep.bearing, rep.half_angle, rep.time_to_collision,
            rep.miss_distance, rep.time_closest)


def _random_scene(rng, n):
    pos = rng.uniform(-400.0, 400.0, (n, 2))
    vel = rng.uniform(-40.0, 40.0, (n, 2))
    rad = rng.uniform(10.0, 60.0, n)
    return pos, vel, rad


def test_the_report_and_turn_angles_do_not_depend_on_where_the_scene_is():
    rng = np.random.default_rng(21)
    for _ in range(20):
        pos, vel, rad = _random_scene(rng, 4)
        heading, speed = rng.uniform(-math.pi, math.pi), 40.0
        vu = heading_velocity(speed, heading)
        shift = rng.uniform(-5000.0, 5000.0, 2)
        a = collision_cones((0.0, 0.0), vu, pos, vel, rad)
        b = collision_cones(shift, vu, pos + shift, vel, rad)
        for x, y in zip(_report_tuple(a), _report_tuple(b), strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-9)
        pa = turn_angles(speed, heading, pos, vel, a)
        pb = turn_angles(speed, heading, pos + shift, vel, b)
        np.testing.assert_allclose(pa, pb, rtol=1e-9, atol=1e-9)


def test_turn_angles_of_several_obstacles_equal_those_of_each_alone():
    # one a turn escapes, one no turn escapes (faster, from behind), one clear, one inside
    speed, heading = 40.0, 0.0
    vu = heading_velocity(speed, heading)
    pos = np.array([[600.0, 10.0], [-300.0, 0.0], [300.0, 400.0], [5.0, 3.0]])
    vel = np.array([[-30.0, 0.0], [70.0, 0.0], [0.0, 0.0], [-10.0, 0.0]])
    rad = np.array([30.0, 200.0, 20.0, 15.0])   # 200 m at 300 m: asin(2/3) > asin(40/70)
    rep = collision_cones((0.0, 0.0), vu, pos, vel, rad)
    assert rep.status.tolist() == [ConeStatus.COLLIDING, ConeStatus.COLLIDING,
                                   ConeStatus.CLEAR, ConeStatus.INSIDE]
    psi, phi = turn_angles(speed, heading, pos, vel, rep)
    assert psi.shape == phi.shape == (4,)
    for i in range(4):
        one = collision_cones((0.0, 0.0), vu, pos[i:i + 1], vel[i:i + 1], rad[i:i + 1])
        p1, f1 = turn_angles(speed, heading, pos[i:i + 1], vel[i:i + 1], one)
        assert (psi[i], phi[i]) == (p1[0], f1[0])
    assert 0.0 < psi[0] < math.pi and 0.0 < phi[0] < math.pi
    assert psi[1] == math.inf and phi[1] == math.inf     # no turn outruns it
    assert psi[2] == 0.0 and phi[2] == 0.0               # not colliding: no turn


def test_time_of_closest_approach_against_a_dense_search():
    rng = np.random.default_rng(8)
    pos, vel, rad = _random_scene(rng, 30)
    vu = heading_velocity(40.0, 0.3)
    rep = collision_cones((0.0, 0.0), vu, pos, vel, rad)
    t = np.linspace(0.0, 200.0, 400001)
    for i in range(30):
        rel = pos[i] - (vu - vel[i]) * t[:, None]
        dist = np.hypot(rel[:, 0], rel[:, 1])
        k = int(np.argmin(dist))
        assert rep.time_closest[i] == pytest.approx(t[k], abs=1e-3)
        assert rep.miss_distance[i] == pytest.approx(dist[k], abs=1e-6)
    # the head-on textbook case: 1000 m apart, closing at 80 m/s
    head = collision_cones((0.0, 0.0), (40.0, 0.0), [[1000.0, 0.0]], [[-40.0, 0.0]], [20.0])
    assert head.time_closest[0] == pytest.approx(12.5, abs=1e-12)
    assert head.time_to_collision[0] == pytest.approx(980.0 / 80.0, abs=1e-12)
    away = collision_cones((0.0, 0.0), (40.0, 0.0), [[-500.0, 0.0]], [[0.0, 0.0]], [20.0])
    assert away.status[0] == ConeStatus.RECEDING and away.time_closest[0] == 0.0
    assert away.miss_distance[0] == 500.0


def test_an_obstacle_inside_that_already_recedes_needs_no_turn():
    # inside R, but the relative velocity points away: the approach has already stopped
    rep = collision_cones((0.0, 0.0), (40.0, 0.0), [[-5.0, 0.0]], [[0.0, 0.0]], [20.0])
    assert rep.status[0] == ConeStatus.INSIDE and rep.time_to_collision[0] == 0.0
    psi, phi = turn_angles(40.0, 0.0, [[-5.0, 0.0]], [[0.0, 0.0]], rep)
    assert (psi[0], phi[0]) == (0.0, 0.0)
    # and one inside that approaches needs a turn on both sides
    rep = collision_cones((0.0, 0.0), (40.0, 0.0), [[5.0, 1.0]], [[0.0, 0.0]], [20.0])
    psi, phi = turn_angles(40.0, 0.0, [[5.0, 1.0]], [[0.0, 0.0]], rep)
    assert 0.0 < psi[0] < math.pi and 0.0 < phi[0] < math.pi


def test_boundary_cases_of_the_cone_test():
    v = (40.0, 0.0)
    on_circle = collision_cones((0.0, 0.0), v, [[20.0, 0.0]], [[0.0, 0.0]], [20.0])
    assert on_circle.status[0] == ConeStatus.INSIDE         # d == R counts as inside
    side = collision_cones((0.0, 0.0), v, [[0.0, 100.0]], [[0.0, 0.0]], [20.0])
    assert side.status[0] == ConeStatus.RECEDING            # p . w == 0: not approaching
    graze = collision_cones((0.0, 0.0), v, [[100.0, 20.0]], [[0.0, 0.0]], [20.0])
    assert graze.status[0] == ConeStatus.CLEAR               # a line at exactly R grazes: clear
    slow = collision_cones((0.0, 0.0), (0.5, 0.0), [[1.0, 100.0]], [[0.0, 0.0]], [20.0])
    assert slow.status[0] == ConeStatus.CLEAR               # p . w = 0.5 > 0: approaching
    assert slow.time_closest[0] == pytest.approx(2.0, abs=1e-12)
    same = collision_cones((0.0, 0.0), v, [[300.0, 0.0]], [[39.5, 0.0]], [20.0])
    assert same.status[0] == ConeStatus.COLLIDING           # 0.5 m/s closing is still motion
    assert same.time_to_collision[0] == pytest.approx(280.0 / 0.5, rel=1e-9)
    rep = collision_cones((0.0, 0.0), v, [[600.0, 10.0]], [[-30.0, 0.0]], [30.0])
    assert rep.status.dtype.kind == 'i'
    for arr in _report_tuple(rep)[1:]:
        with pytest.raises(ValueError):
            arr[0] = 1.0                                    # the report is read-only


@pytest.mark.parametrize('args, match', [
    (([[1.0, 2.0]], [[0.0, 0.0], [1.0, 1.0]], [5.0]), 'must have shapes'),
    (([[1.0, 2.0]], [[0.0, 0.0]], [5.0, 6.0]), 'must have shapes'),
    (([[1.0, math.nan]], [[0.0, 0.0]], [5.0]), '^positions must be finite'),
    (([[1.0, 2.0]], [[math.inf, 0.0]], [5.0]), '^velocities must be finite'),
    (([[1.0, 2.0]], [[0.0, 0.0]], [math.nan]), '^radii must be finite'),
    (([[1.0, 2.0]], [[0.0, 0.0]], [0.0]), r'^radii must be > 0'),
])
def test_bad_obstacles_are_named(args, match):
    with pytest.raises(ValueError, match=match):
        collision_cones((0.0, 0.0), (40.0, 0.0), *args)


def test_bad_uav_state_and_turn_settings_are_named():
    # the message names the value it got
    with pytest.raises(ValueError, match=r'^uav_position must be a finite .*got .*0\., nan'):
        collision_cones((0.0, math.nan), (40.0, 0.0), [[1.0, 2.0]], [[0.0, 0.0]], [5.0])
    got_three = r'^uav_velocity must be a finite .*got .*40\.,\s+0\.,\s+1\.\]'
    with pytest.raises(ValueError, match=got_three):
        collision_cones((0.0, 0.0), (40.0, 0.0, 1.0), [[1.0, 2.0]], [[0.0, 0.0]], [5.0])
    pos, vel = [[600.0, 10.0]], [[-30.0, 0.0]]
    rep = collision_cones((0.0, 0.0), (40.0, 0.0), pos, vel, [30.0])
    for bad in (0.0, -1.0, math.inf):
        with pytest.raises(ValueError, match='^speed='):
            turn_angles(bad, 0.0, pos, vel, rep)
    for bad in (0.0, 4.0):
        with pytest.raises(ValueError, match='^max_turn='):
            turn_angles(40.0, 0.0, pos, vel, rep, max_turn=bad)
    psi, phi = turn_angles(40.0, 0.0, pos, vel, rep)
    small = min(psi[0], phi[0]) / 2.0
    psi_s, phi_s = turn_angles(40.0, 0.0, pos, vel, rep, max_turn=small)
    assert psi_s[0] == math.inf and phi_s[0] == math.inf    # beyond max_turn: unusable
    slow = collision_cones((0.0, 0.0), (0.5, 0.0), [[30.0, 0.5]], [[0.0, 0.0]], [5.0])
    p_slow, f_slow = turn_angles(0.5, 0.0, [[30.0, 0.5]], [[0.0, 0.0]], slow)   # valid
    assert 0.0 < p_slow[0] < math.pi and 0.0 < f_slow[0] < math.pi


def test_random_crowds_give_each_obstacle_its_own_turn_angles():
    # obstacles on or near collision courses from every side, faster and slower than the UAV,
    # several active at once: each row of turn_angles must be that obstacle's own (the rows
    # differ in which arc of the reachable circle is the first or last one outside the cone)
    rng = np.random.default_rng(33)
    active_rows = 0
    for _ in range(400):
        n = int(rng.integers(2, 6))
        speed, heading = 40.0, float(rng.uniform(-math.pi, math.pi))
        vu = heading_velocity(speed, heading)
        ang = rng.uniform(-math.pi, math.pi, n)
        dist = rng.uniform(40.0, 600.0, n)
        pos = np.column_stack([dist * np.cos(ang), dist * np.sin(ang)])
        vel = -pos / dist[:, None] * rng.uniform(0.0, 80.0, n)[:, None] + \
            rng.normal(0.0, 15.0, (n, 2))
        rad = rng.uniform(10.0, 120.0, n)
        rep = collision_cones((0.0, 0.0), vu, pos, vel, rad)
        psi, phi = turn_angles(speed, heading, pos, vel, rep)
        active_rows += int(np.sum(np.isfinite(psi) & (psi > 0.0)))
        for i in range(n):
            one = collision_cones((0.0, 0.0), vu, pos[i:i + 1], vel[i:i + 1], rad[i:i + 1])
            p1, f1 = turn_angles(speed, heading, pos[i:i + 1], vel[i:i + 1], one)
            assert (psi[i], phi[i]) == (p1[0], f1[0])
    assert active_rows >= 100        # many scenes have obstacles that need a turn
