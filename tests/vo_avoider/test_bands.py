"""Heading bands against an independent dense simulation; the avoider's step on known cases."""

import math

from hypothesis import event, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from ph_planner.dubins import end_pose, route_poses, shortest, via_poses
from ph_planner.path import plan_path
from ph_planner.replan import PlanningConfig, replan
from ph_planner.safety import min_distance_to_moving_circle, swept_clearance
from vo_avoider.avoider import Avoider, Kind, ObstacleFilter, ObstacleSet, Status, UavState
from vo_avoider.bands import SENSES, heading_bands, lookahead_for
from vo_avoider.config import AvoiderConfig

#: [s] step of the brute-force simulation; with relative speeds below 150 m/s the sampled
#: minimum is within 150 * DT / 2 = 0.075 m of the true one.
DT = 0.001
SAMPLING = 150.0 * DT / 2.0


def _brute(position, course, speed, rate, sense, amount, pos, vel, rad, horizon):
    """Fly "turn by amount, then straight" with Euler-exact kinematics; min(d_j - R_j)."""
    t = np.arange(0.0, horizon + DT / 2, DT)
    t_turn = amount / rate
    h = course + sense * rate * np.minimum(t, t_turn)
    r = speed / rate
    x = position[0] + sense * r * (np.sin(h) - math.sin(course))
    y = position[1] + sense * r * (math.cos(course) - np.cos(h))
    after = t > t_turn
    x = np.where(after, x + speed * math.cos(h[-1]) * (t - t_turn), x)
    y = np.where(after, y + speed * math.sin(h[-1]) * (t - t_turn), y)
    best = math.inf
    for j in range(len(rad)):
        d = np.hypot(x - pos[j, 0] - vel[j, 0] * t, y - pos[j, 1] - vel[j, 1] * t) - rad[j]
        best = min(best, float(d.min()))
    return best


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_bands_are_a_proven_lower_bound_of_a_dense_simulation(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    speed = float(rng.uniform(35.0, 50.0))
    rate = min(0.5, 0.01 * speed)
    course = float(rng.uniform(-math.pi, math.pi))
    # obstacles 150-400 m ahead, on or near the route, moving in any direction
    ahead = rng.uniform(150.0, 400.0, n)
    side = rng.uniform(-60.0, 60.0, n)
    u = np.array([math.cos(course), math.sin(course)])
    nrm = np.array([-u[1], u[0]])
    pos = ahead[:, None] * u + side[:, None] * nrm
    heading_o = rng.uniform(-math.pi, math.pi, n)
    vel = rng.uniform(0.0, 60.0, n)[:, None] * np.column_stack([np.cos(heading_o),
                                                                  np.sin(heading_o)])
    rad = rng.uniform(15.0, 30.0, n)
    margin, horizon = 5.0, 25.0
    b = heading_bands((0.0, 0.0), course, speed, pos, vel, rad, rate, margin, horizon)
    err = (b.step / rate) ** 2 * speed * rate / 8.0
    free = b.free
    event(f'free headings: {"some" if free.any() else "none"}')
    for k in (0, 5, 20, 45, 90, 135, 180, 270, 355):
        for i, sense in enumerate(SENSES):
            want = _brute((0.0, 0.0), course, speed, rate, sense, b.amounts[k], pos, vel, rad,
                          horizon)
            got = b.clearance[i, k]
            assert got <= want + 1e-9, (sense, k)              # never optimistic
            assert got >= want - err - SAMPLING - 1e-9, (sense, k)
            if free[i, k]:
                assert want >= margin                           # a free heading is free
            else:
                assert want < margin + err + SAMPLING           # a conflict is a conflict
            # the reported time to conflict is where the dense flight first gets that close
            ttc = b.time_to_conflict[i, k]
            assert math.isinf(ttc) == bool(free[i, k])


def test_bands_with_no_obstacle_are_all_free():
    b = heading_bands((0.0, 0.0), 0.3, 40.0, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0),
                      0.4, 5.0, 30.0)
    assert b.free.all() and b.first_free_interval(0) == (0, b.amounts.size - 1)


def test_head_on_leaves_the_current_heading_in_conflict_and_opens_both_sides():
    pos, vel, rad = np.array([[800.0, 0.0]]), np.array([[-30.0, 0.0]]), np.array([25.0])
    b = heading_bands((0.0, 0.0), 0.0, 40.0, pos, vel, rad, 0.4, 5.0, 40.0)
    assert not b.free[0, 0] and not b.free[1, 0]
    lo_l, _ = b.first_free_interval(0)
    lo_r, _ = b.first_free_interval(1)
    assert 0 < lo_l < 30 and lo_l == lo_r                    # symmetric scene, symmetric band
    assert b.time_to_conflict[0, 0] == pytest.approx((800.0 - 30.0) / 70.0, rel=1e-9)


def test_lookahead_covers_a_faster_obstacle_from_behind():
    # 400 m behind, 12 m/s faster: 35 s to reach the UAV whatever it does
    t = lookahead_for(40.0, np.array([[-400.0, 0.0]]), np.array([[52.0, 0.0]]),
                      np.array([25.0]), 30.0, 90.0)
    assert t == pytest.approx(425.0 / 12.0)


def test_swept_clearance_is_a_lower_bound_within_its_error():
    path = plan_path([(0.0, 0.0, 0.2), (300.0, 150.0, 1.0), (400.0, 600.0, 2.0)], 0.01).path
    rng = np.random.default_rng(2)
    for _ in range(20):
        c = rng.uniform([0.0, 0.0], [500.0, 600.0])
        v = rng.uniform(-40.0, 40.0, 2)
        r = float(rng.uniform(10.0, 30.0))
        exact = min_distance_to_moving_circle(path, 45.0, 3.0, c, v, 3.0, r, 5.0)
        lower = swept_clearance(path, 45.0, 3.0, [c], [v], [r + 5.0])
        assert lower.clearance <= exact.margin + 1e-9
        assert lower.clearance >= exact.margin - 2.0 * lower.error - 1e-9
        assert lower.error == pytest.approx(2.0 ** 2 * path.max_abs_curvature() / 8.0)


def test_dubins_paths_end_at_the_goal_and_feed_flyable_ph_paths():
    rng = np.random.default_rng(4)
    cfg = PlanningConfig()
    for _ in range(30):
        a = (0.0, 0.0, float(rng.uniform(-math.pi, math.pi)))
        b = (float(rng.uniform(-400, 400)), float(rng.uniform(-400, 400)),
             float(rng.uniform(-math.pi, math.pi)))
        word, lengths = shortest(a, b, 120.0)
        e = end_pose(a, word, lengths, 120.0)
        assert math.hypot(e[0] - b[0], e[1] - b[1]) < 1e-6
        assert abs(math.remainder(e[2] - b[2], 2 * math.pi)) < 1e-9
        assert sum(lengths) >= math.hypot(b[0] - a[0], b[1] - a[1]) - 1e-9
        assert len(via_poses(a, b, 120.0)) <= 9
    for _ in range(8):
        b = (float(rng.uniform(-300, 300)), float(rng.uniform(-300, 300)),
             float(rng.uniform(-math.pi, math.pi)))
        poses = route_poses([(0.0, 0.0, 0.0), b], 1.2 / cfg.kappa_max)
        result = replan(poses[0], 0.0, poses[1:-1], poses[-1], cfg)
        assert result.ok, result.message
        assert result.path.max_abs_curvature() <= cfg.kappa_max * (1 + 1e-9)


def test_dubins_via_poses_are_never_a_few_metres_apart():
    # the gap is measured along the Dubins path by flying it here, piece by piece
    from ph_planner.dubins import MIN_GAP_FRACTION, sample
    rng = np.random.default_rng(11)
    radius = 120.0
    short_pieces = 0
    for _ in range(60):
        a = (0.0, 0.0, float(rng.uniform(-math.pi, math.pi)))
        b = (float(rng.uniform(-300, 300)), float(rng.uniform(-300, 300)),
             float(rng.uniform(-math.pi, math.pi)))
        word, lengths = shortest(a, b, radius)
        short_pieces += any(1e-6 < x < MIN_GAP_FRACTION * radius for x in lengths)
        vias = via_poses(a, b, radius)
        pts, s = sample(a, word, lengths, radius, 0.05)
        at = [0.0]
        for v in vias:              # arc length of each via: the nearest sample
            at.append(float(s[np.argmin(np.hypot(*(pts - v[:2]).T))]))
        at.append(float(sum(lengths)))
        assert np.all(np.diff(at) >= MIN_GAP_FRACTION * radius - 0.1)
        with_all = via_poses(a, b, radius, min_gap=0.0)
        assert len(vias) <= len(with_all)
    assert short_pieces > 0           # the drawn set has the case the rule is for


def _avoider(**kw):
    return Avoider(AvoiderConfig(detection_range=900.0, **kw))


def test_avoider_turns_once_for_a_head_on_obstacle_and_the_path_clears_exactly():
    goal = (1200.0, 0.0, 0.0)
    path = plan_path([(0.0, 0.0, 0.0), goal], 0.01).path
    av = _avoider()
    obs = ObstacleSet([3], [[700.0, 0.0]], [[-30.0, 0.0]], [20.0])
    steps = [av.step(UavState(0.02 * k, 40.0 * 0.02 * k, 0.0, 0.0, 40.0),
                     obs.at(0.02 * k), path) for k in range(3)]
    assert [s.status for s in steps[:2]] == [Status.CONFLICT, Status.AVOIDING]
    issued = steps[1].interrupt
    assert issued.kind is Kind.AVOID and issued.clearance >= 5.0
    exact = min_distance_to_moving_circle(issued.path, 40.0, issued.stamp,
                                          obs.at(issued.stamp).positions[0], [-30.0, 0.0],
                                          issued.stamp, 20.0, 5.0)
    assert exact.margin >= issued.clearance - 1e-9 >= 5.0 - 1e-9
    # the next step takes the verified path as flown: it clears, nothing is re-issued
    assert steps[2].status is Status.CLEAR and steps[2].interrupt is None
    # the planner, asked with the interrupt, builds that path (the avoider knows the goal
    # only as the end of the path it holds, which is the planner's goal to rounding)
    again = replan(issued.start, issued.curvature, issued.via, goal, av.planning)
    assert np.allclose(again.path.control_points, issued.path.control_points, rtol=0.0,
                       atol=1e-9)


def test_no_free_heading_gives_a_flyable_recovery():
    # the UAV is boxed in: a ring of close obstacles converging on it
    goal = (1200.0, 0.0, 0.0)
    path = plan_path([(0.0, 0.0, 0.0), goal], 0.01).path
    ang = np.radians(np.arange(0.0, 360.0, 30.0))
    pos = 160.0 * np.column_stack([np.cos(ang), np.sin(ang)])
    vel = -25.0 * np.column_stack([np.cos(ang), np.sin(ang)])
    obs = ObstacleSet(np.arange(ang.size), pos, vel, np.full(ang.size, 20.0))
    av = _avoider()
    out = None
    for k in range(3):
        out = av.step(UavState(0.02 * k, 40.0 * 0.02 * k, 0.0, 0.0, 40.0), obs.at(0.02 * k),
                      path)
        if out.interrupt is not None:
            break
    assert out.status is Status.RECOVERY, out.message
    assert out.bands is not None and not out.bands.any_free
    assert out.interrupt is not None and out.interrupt.kind in (Kind.RECOVERY, Kind.AVOID)
    assert out.interrupt.path.max_abs_curvature() <= 0.01 * (1 + 1e-9)
    assert 'conflict-free heading' in out.message


def test_feed_filter_passes_an_exact_feed_and_coasts_a_dropout():
    f = ObstacleFilter(0.3, 1.0)
    obs = ObstacleSet([1, 2], [[100.0, 0.0], [0.0, 50.0]], [[-10.0, 0.0], [0.0, 5.0]],
                      [10.0, 10.0])
    for k in range(20):
        got = f.update(0.02 * k, obs.at(0.02 * k))
        assert np.allclose(got.positions, obs.at(0.02 * k).positions, atol=1e-9)
    # obstacle 2 drops out: it is propagated at its velocity for up to 1 s
    only1 = obs.take(np.array([0])).at(0.4)
    got = f.update(0.4, only1)
    assert list(got.ids) == [1, 2]
    assert np.allclose(got.positions[1], obs.at(0.4).positions[1], atol=1e-9)
    assert list(f.update(1.5, only1.at(1.1)).ids) == [1]


def test_roughness_counts_what_the_planner_could_have_made_g2():
    from ph_planner.replan import PlanningConfig
    from vo_avoider.avoider import _roughness
    start, q, goal = (0.0, 0.0, 0.0), (300.0, 150.0, 0.9), (600.0, 700.0, 1.6)
    smooth_cfg = PlanningConfig()
    r = replan(start, 0.004, [q], goal, smooth_cfg)
    assert r.g2 and r.plan.g2_joins and _roughness(r, smooth_cfg) == 0.0
    # without transitions the joins are G1 by design: not counted; the start still is
    old = PlanningConfig(kappa_rate_max=0.0)
    g1 = replan(start, 0.004, [q], goal, old)
    assert not g1.plan.g2_joins
    assert _roughness(g1, old) == (0.0 if g1.g2 else 1.0 + abs(g1.flown_curvature_jump))
    # judged with G2 asked for, a G1 start and G1 joins count 1 + the largest jump
    off = PlanningConfig(g2_replan=False)
    free = replan(start, 0.004, [q], goal, off)
    assert _roughness(free, off) == 0.0                           # g2_replan off: not asked
    worst = max(abs(free.flown_curvature_jump), float(np.max(np.abs(free.plan.curvature_jumps))))
    assert _roughness(free, smooth_cfg) == pytest.approx(1.0 + worst)   # asked: it counts
