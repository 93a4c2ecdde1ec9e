"""Moving obstacles, the noisy feed and the mission status (pure, no ROS)."""

import math

from hypothesis import example, given
from hypothesis import strategies as st
import numpy as np
import pytest
from sim_tolerances import ATOL_EVENT_POS, ATOL_EVENT_TIME, RTOL_STATISTICS

from uav_common.obstacles import make_obstacles
from uav_sim.scenario import (
    COLLISION,
    GOAL_REACHED,
    RUNNING,
    TIMEOUT,
    MissionMonitor,
    MissionSpec,
    constant_velocity,
    measure,
    obstacle_states,
    scripted,
)


def test_constant_velocity_obstacle_moves_linearly():
    tr = constant_velocity(4, (10.0, -5.0), (40 * math.cos(0.115), 40 * math.sin(0.115)), 20.0)
    for t in (-1.0, 0.0, 0.5, 3.25, 100.0):
        p, v = tr.state(t)
        assert np.allclose(p, [10.0 + v[0] * t, -5.0 + v[1] * t], rtol=1e-14)
        assert math.hypot(*v) == pytest.approx(40.0, rel=1e-14)


@example([(0.0, 0.0), (0.0, 0.0), (1e-300, 0.0)], 1.0)  # repeated and nearly repeated points
@example([(0.0, 257.0), (0.0, 1e-05), (0.0, 0.0)], 1.0)     # a 10 um segment after 257 m
@given(st.lists(st.tuples(st.floats(-500, 500), st.floats(-500, 500)), min_size=2, max_size=6),
       st.floats(1.0, 80.0))
def test_scripted_obstacle_passes_its_waypoints_at_its_speed(waypoints, speed):
    wp = np.array(waypoints)
    tr = scripted(1, wp, speed, 5.0)
    seg = np.hypot(*np.diff(wp, axis=0).T)
    times = np.concatenate([[0.0], np.cumsum(seg) / speed])
    for t, p_expect in zip(times, wp, strict=True):
        p, _ = tr.state(t)
        assert np.allclose(p, p_expect, rtol=0, atol=1e-9 * (1 + np.abs(wp).max()))
    # Between knots: on the segment, at the speed; after the last: parked.
    for k in np.nonzero(seg > 1e-6)[0]:
        tm = 0.5 * (times[k] + times[k + 1])
        p, v = tr.state(tm)
        assert np.allclose(p, 0.5 * (wp[k] + wp[k + 1]), rtol=0, atol=1e-9 * (1 + seg[k]))
        # the track passes its knots at their (rounded) times, so a segment's speed is its
        # length over a difference of two rounded times: off by up to (k + 2) ulp of the
        # largest time relative to its duration (a 10 um segment after 257 s: 2.5e-9)
        duration = times[k + 1] - times[k]
        ulps = (k + 2) * np.finfo(float).eps * max(times[-1], 1.0) / duration
        assert math.hypot(*v) == pytest.approx(speed, rel=1e-9 + ulps)
    p, v = tr.state(times[-1] + 10.0)
    assert np.allclose(p, wp[-1]) and np.all(v == 0.0)
    p, v = tr.state(-3.0)
    assert np.allclose(p, wp[0]) and np.all(v == 0.0)


def test_scripted_needs_a_speed_and_finite_points():
    with pytest.raises(ValueError, match='speed'):
        scripted(0, [[0.0, 0.0], [1.0, 0.0]], 0.0, 1.0)
    with pytest.raises(ValueError, match='waypoints'):
        scripted(0, [[0.0, math.nan]], 1.0, 1.0)
    with pytest.raises(ValueError, match='radius'):
        constant_velocity(0, (0.0, 0.0), (1.0, 0.0), -2.0)


def test_obstacle_states_layout():
    tracks = [constant_velocity(0, (0.0, 0.0), (1.0, 2.0), 3.0),
              scripted(9, [[0.0, 0.0], [10.0, 0.0]], 5.0, 7.0)]
    s = obstacle_states(tracks, 1.0)
    assert s['id'].tolist() == [0, 9]
    assert s['x'].tolist() == [1.0, 5.0] and s['y'].tolist() == [2.0, 0.0]
    assert s['vx'].tolist() == [1.0, 5.0] and s['radius'].tolist() == [3.0, 7.0]


def _many(n):
    return make_obstacles(np.arange(n), np.zeros((n, 2)), np.zeros((n, 2)), np.ones(n))


def test_feed_without_noise_is_the_truth_and_draws_nothing():
    s = _many(3)
    assert measure(s).tobytes() == s.tobytes()


def test_feed_noise_and_dropout_statistics_and_seed():
    s = _many(100_000)
    out = measure(s, np.random.default_rng(5), position_std=2.0, velocity_std=0.5, dropout=0.2)
    assert out.size / s.size == pytest.approx(0.8, rel=RTOL_STATISTICS)
    assert np.std(out['x']) == pytest.approx(2.0, rel=RTOL_STATISTICS)
    assert np.std(out['vy']) == pytest.approx(0.5, rel=RTOL_STATISTICS)
    assert np.all(out['radius'] == 1.0)
    again = measure(s, np.random.default_rng(5), position_std=2.0, velocity_std=0.5,
                    dropout=0.2)
    assert again.tobytes() == out.tobytes()
    with pytest.raises(ValueError, match='rng'):
        measure(s, None, position_std=1.0)
    with pytest.raises(ValueError, match='dropout'):
        measure(s, np.random.default_rng(0), dropout=1.5)


def _obst(x, y, vx=0.0, vy=0.0, radius=20.0, oid=0):
    return make_obstacles([oid], [[x, y]], [[vx, vy]], [radius])


def _fly(spec, dt, n, uav, obst_track):
    """Sample a straight UAV (uav(t) -> xy) and one track; return the final status."""
    mon = MissionMonitor(spec, 0.0, uav(0.0), obstacle_states([obst_track], 0.0))
    for k in range(1, n + 1):
        st_ = mon.update(k * dt, uav(k * dt), obstacle_states([obst_track], k * dt))
        if st_.finished:
            break
    return mon.status


def test_head_on_collision_time_and_place_between_samples():
    # UAV east at 50 m/s from 0, obstacle west at 40 m/s from 900: gap closes at 90 m/s.
    spec = MissionSpec((5000.0, 0.0), 10.0, 5.0, 100.0)
    track = constant_velocity(3, (900.0, 0.0), (-40.0, 0.0), 20.0)
    status = _fly(spec, 0.5, 100, lambda t: np.array([50.0 * t, 0.0]), track)
    t_hit = (900.0 - 25.0) / 90.0
    assert status.outcome == COLLISION and status.collision_obstacle_id == 3
    assert status.collision_t == pytest.approx(t_hit, abs=ATOL_EVENT_TIME)
    assert status.collision_xy == pytest.approx((50.0 * t_hit, 0.0), abs=ATOL_EVENT_POS)
    assert status.collision_obstacle_xy == pytest.approx((900.0 - 40.0 * t_hit, 0.0),
                                                         abs=ATOL_EVENT_POS)
    assert status.min_clearance < 0.0


def test_graze_between_samples_is_caught_and_near_miss_is_not_a_collision():
    # The obstacle is passed at closest distance d between two samples 2 s apart.
    for d, outcome in ((24.9, COLLISION), (25.1, TIMEOUT)):
        spec = MissionSpec((1e4, 1e4), 1.0, 5.0, 20.0)
        track = constant_velocity(0, (500.0, d), (0.0, 0.0), 20.0)
        status = _fly(spec, 2.0, 20, lambda t: np.array([50.0 * t - 5.0, 0.0]), track)
        assert status.outcome == outcome
        assert status.min_center_distance == pytest.approx(d, abs=1e-9)
        assert status.min_clearance == pytest.approx(d - 25.0, abs=1e-9)


def test_goal_reached_time_is_interpolated():
    spec = MissionSpec((200.0, 0.0), 10.0, 5.0, 100.0)
    track = constant_velocity(0, (0.0, 900.0), (0.0, 0.0), 20.0)
    status = _fly(spec, 0.3, 100, lambda t: np.array([50.0 * t, 0.0]), track)
    assert status.outcome == GOAL_REACHED
    assert status.t == pytest.approx(190.0 / 50.0, abs=ATOL_EVENT_TIME)
    assert status.goal_distance == pytest.approx(10.0, abs=ATOL_EVENT_POS)
    assert status.collision_t == -1.0 and status.collision_xy == ()
    assert status.min_center_distance == pytest.approx(900.0, abs=1e-9)


def test_timeout_and_final_status_is_frozen():
    spec = MissionSpec((1e4, 0.0), 10.0, 5.0, 2.0)
    mon = MissionMonitor(spec, 0.0, (0.0, 0.0), _obst(500.0, 500.0))
    outcomes = [mon.update(0.5 * k, (float(k), 0.0), _obst(500.0, 500.0)).outcome
                for k in range(1, 6)]
    assert outcomes == [RUNNING, RUNNING, RUNNING, TIMEOUT, TIMEOUT]
    assert mon.status.t == 2.0


def test_collision_at_the_start_and_bad_spec():
    mon = MissionMonitor(MissionSpec((1e3, 0.0), 1.0, 5.0, 10.0), 0.0, (0.0, 0.0),
                         _obst(10.0, 0.0))
    assert mon.status.outcome == COLLISION and mon.status.collision_t == 0.0
    with pytest.raises(ValueError, match='goal_tolerance'):
        MissionSpec((0.0, 0.0), 0.0, 5.0, 10.0)
    with pytest.raises(ValueError, match='safety_radius'):
        MissionSpec((0.0, 0.0), 1.0, -5.0, 10.0)
