"""Heading bands with a roll-limited turn entry (issue 18), against a dense Euler simulation."""

import math

from hypothesis import event, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from vo_avoider.bands import SENSES, heading_bands

DT = 0.0005
SAMPLING = 150.0 * DT / 2.0          # relative speeds < 150 m/s: sampled min within this


def _brute(course, speed, rate, rate0, accel, sense, amount, pos, vel, rad, horizon):
    """
    Fly a ramped turn then straight, densely, and return min(d_j - R_j).

    The rate ramps from rate0 towards sense * rate at accel; the turn lasts until the course
    has changed by ``amount`` in ``sense`` (the last time it does); then straight. Euler
    integration of the rate itself, with no use of the bands' formulas.
    """
    n = int(horizon / DT) + 1
    t = np.arange(n) * DT
    target = sense * rate
    omega = np.clip(rate0 + np.sign(target - rate0) * accel * t,
                    min(rate0, target), max(rate0, target))
    change = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * DT)])
    signed = sense * change
    reached = np.flatnonzero(signed < amount - 1e-12)
    k_end = int(reached[-1]) + 1 if reached.size else 0          # last time below the amount
    k_end = min(k_end, n - 1)
    heading = course + np.where(np.arange(n) <= k_end, change, change[k_end])
    if k_end < n - 1:                       # exactly the amount after the turn
        heading[k_end:] = course + sense * amount
    vx, vy = speed * np.cos(heading), speed * np.sin(heading)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * DT)])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * DT)])
    d = np.hypot(x[None] - pos[:, :1] - vel[:, :1] * t[None],
                 y[None] - pos[:, 1:] - vel[:, 1:] * t[None]) - rad[:, None]
    return float(d.min())


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_ramped_bands_are_a_proven_lower_bound_of_a_dense_simulation(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 3))
    speed = float(rng.uniform(35.0, 50.0))
    rate = min(0.5, 0.01 * speed)
    rate0 = float(rng.choice([0.0, rng.uniform(-rate, rate)]))
    accel = float(rng.uniform(0.3, 3.0))
    course = float(rng.uniform(-math.pi, math.pi))
    ahead = rng.uniform(100.0, 300.0, n)
    side = rng.uniform(-50.0, 50.0, n)
    u = np.array([math.cos(course), math.sin(course)])
    nrm = np.array([-u[1], u[0]])
    pos = ahead[:, None] * u + side[:, None] * nrm
    heading_o = rng.uniform(-math.pi, math.pi, n)
    vel = rng.uniform(0.0, 50.0, n)[:, None] * np.column_stack([np.cos(heading_o),
                                                                  np.sin(heading_o)])
    rad = rng.uniform(15.0, 30.0, n)
    margin, horizon = 5.0, 20.0
    b = heading_bands((0.0, 0.0), course, speed, pos, vel, rad, rate, margin, horizon,
                      accel=accel, rate0=rate0)
    event(f'rate0 {"0" if rate0 == 0 else "!= 0"}')
    omega_b = max(rate, abs(rate0))
    for k in (0, 3, 10, 30, 90, 180, 300):
        for i, sense in enumerate(SENSES):
            want = _brute(course, speed, rate, rate0, accel, sense, b.amounts[k], pos, vel, rad,
                          horizon)
            got = b.clearance[i, k]
            assert got <= want + 0.01, (sense, k, got, want)            # never optimistic
            h = np.diff(b._inputs['times'][i]).max()
            assert got >= want - h * h * speed * omega_b / 8 - SAMPLING - 0.01, (sense, k)
            if b.free[i, k]:
                assert want >= margin - 0.01                            # free is free


def test_instant_entry_is_unchanged_by_a_zero_accel():
    pos, vel, rad = np.array([[200.0, 10.0]]), np.array([[-40.0, 0.0]]), np.array([25.0])
    a = heading_bands((0.0, 0.0), 0.0, 50.0, pos, vel, rad, 0.5, 5.0, 20.0)
    b = heading_bands((0.0, 0.0), 0.0, 50.0, pos, vel, rad, 0.5, 5.0, 20.0, accel=0.0,
                      rate0=0.3)
    assert np.array_equal(a.clearance, b.clearance) and np.array_equal(a.ends, b.ends)


def test_a_slow_roll_in_delays_the_turn():
    # head-on at 300 m: an instant 90 deg turn ends 3.1 s later; ramped at 0.3 rad/s^2 from
    # straight flight, ~1.7 s of ramp first (0.5 rad/s needs 1.67 s) -> ends ~0.8 s later
    pos, vel, rad = np.array([[300.0, 0.0]]), np.array([[-40.0, 0.0]]), np.array([25.0])
    k = 90
    fast = heading_bands((0.0, 0.0), 0.0, 50.0, pos, vel, rad, 0.5, 5.0, 20.0)
    slow = heading_bands((0.0, 0.0), 0.0, 50.0, pos, vel, rad, 0.5, 5.0, 20.0, accel=0.3)
    ramp = 0.5 / 0.3
    # after the ramp the course lags the instant turn's by half the ramp time
    assert abs(slow.turn_times[0, k] - fast.turn_times[0, k] - ramp / 2) < 1e-9
    # the ramped turn ends farther ahead (it turned later), so closer to the obstacle's path
    assert slow.ends[0, k, 0] > fast.ends[0, k, 0]


def _first_interrupt(av, speed, kappa):
    """
    Fly east at ``kappa`` towards an obstacle ahead and to the left until the avoider interrupts.

    At most 3 steps; return that step and the obstacles.
    """
    from ph_planner.path import plan_path
    from vo_avoider.avoider import ObstacleSet, Status, UavState

    path = plan_path([(0.0, 0.0, 0.0), (1500.0, 0.0, 0.0)], 0.01).path
    obs = ObstacleSet([3], [[520.0, 15.0]], [[-30.0, 0.0]], [20.0])
    out = None
    for k in range(3):
        t = 0.02 * k
        out = av.step(UavState(t, speed * t, 0.0, 0.0, speed, kappa), obs.at(t), path)
        if out.interrupt is not None:
            break
    assert out.status is Status.AVOIDING and out.interrupt is not None, out.message
    return out, obs

def test_ideal_vehicle_bands_model_the_planners_curvature_transition():
    # The ideal vehicle (no roll limit) with G2 replans turns in along the planner's curvature
    # transition, a ramp at TRANSITION_RATE_FRACTION kappa_rate_max per metre: the bands use
    # that entry (yaw acceleration 0.9 kappa_rate_max v^2 from the flown rate), so the heading
    # they choose has a G2 path that reaches it. Flying left (kappa +0.004), an obstacle ahead
    # and to the left: the avoider turns right with a path that starts at +0.004.
    from ph_planner.replan import PlanningConfig
    from vo_avoider.avoider import Avoider
    from vo_avoider.config import AvoiderConfig

    speed, kappa = 40.0, 0.004
    planning = PlanningConfig()
    av = Avoider(AvoiderConfig(detection_range=900.0), planning)
    out, obs = _first_interrupt(av, speed, kappa)
    issued = out.interrupt
    # the bands of the decision, computed independently with the transition's entry model
    accel = 0.9 * planning.kappa_rate_max * speed ** 2
    cfg = av.config
    t = issued.stamp
    want = heading_bands((0.0, 0.0), 0.0, speed, obs.at(t).positions - [speed * t, 0.0],
                         obs.at(t).velocities, obs.at(t).radii + planning.safety_radius,
                         cfg.flyable_rate(speed), cfg.clearance_margin, out.bands.lookahead,
                         cfg.band_step, accel=accel, rate0=kappa * speed)
    assert np.array_equal(out.bands.clearance, want.clearance)
    assert issued.heading_change < 0.0 and issued.clearance >= cfg.clearance_margin
    # G2 at the start, from the published control points: kappa(0) of a degree-5 Bezier is
    # (4/5) cross(P1 - P0, P2 - P1) / |P1 - P0|^3
    p = np.asarray(issued.path.control_points[0], dtype=float)
    d0, d1 = p[1] - p[0], p[2] - p[1]
    k0 = 0.8 * (d0[0] * d1[1] - d0[1] * d1[0]) / math.hypot(*d0) ** 3
    assert abs(k0 - kappa) <= 1e-9


def test_roll_limited_bands_keep_slack_under_both_bounds():
    # A roll-limited vehicle's manoeuvres are planned at 0.9 of its flyable rate and of its yaw
    # acceleration: a PH leg cannot follow a ramp and an arc sitting exactly on kappa_max and
    # on the curvature-rate bound, and came back breaking the rate bound (issue 18).
    from ph_planner.replan import PlanningConfig
    from vo_avoider.avoider import Avoider
    from vo_avoider.config import AvoiderConfig

    speed, accel = 40.0, 0.616
    planning = PlanningConfig(kappa_rate_max=accel / speed ** 2, bound_segment_rates=True)
    cfg = AvoiderConfig(detection_range=900.0, yaw_accel_limit=accel,
                        kappa_rate_max=planning.kappa_rate_max, bound_segment_rates=True)
    av = Avoider(cfg, planning)
    out, obs = _first_interrupt(av, speed, 0.0)
    rate = min(cfg.yaw_rate_limit, cfg.kappa_max * speed)
    assert out.bands.rate == pytest.approx(0.9 * rate, rel=1e-12)
    t = out.interrupt.stamp
    want = heading_bands((0.0, 0.0), 0.0, speed, obs.at(t).positions - [speed * t, 0.0],
                         obs.at(t).velocities, obs.at(t).radii + planning.safety_radius,
                         0.9 * rate, cfg.clearance_margin, out.bands.lookahead,
                         cfg.band_step, accel=0.9 * accel, rate0=0.0)
    assert np.array_equal(out.bands.clearance, want.clearance)
    # what it flies keeps the rate bound (the planner's sampled check)
    assert out.interrupt.roughness == 0.0
    assert out.interrupt.path.max_abs_curvature() <= cfg.kappa_max * (1 + 1e-9)
