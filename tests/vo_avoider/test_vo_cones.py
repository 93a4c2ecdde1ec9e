"""Collision cones, time to collision and turn angles (vo_avoider.cones)."""

import math

from hypothesis import assume, given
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


@given(coord, coord, speed_o, angle, st.floats(10.0, 70.0), angle, st.floats(5.0, 60.0))
def test_random_encounters(x, y, so, tho, v, th, radius):
    # equal speeds put the cone's apex on the circle of reachable relative velocities (see
    # _colliding_obstacle): the turn to it is decided by rounding
    assume(abs(v - so) > 1e-6 * v)
    pos = np.array([x, y])
    vel = so * np.array([math.cos(tho), math.sin(tho)])
    rep, psi, phi = _scene((0, 0), th, v, pos, vel, radius)
    assert not np.isnan([psi, phi, rep.time_to_collision[0], rep.miss_distance[0]]).any()
    if rep.status[0] != ConeStatus.COLLIDING:
        return
    # t_c is a root of |p - w t| = R, and the distance is larger before it
    w = heading_velocity(v, th) - vel
    tc = rep.time_to_collision[0]
    assert np.linalg.norm(pos - w * tc) == pytest.approx(radius, rel=1e-9)
    assert np.linalg.norm(pos - w * 0.5 * tc) > radius - 1e-9
    assert rep.miss_distance[0] < radius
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
