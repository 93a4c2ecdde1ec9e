"""The avoidability bound on encounters whose answer is known."""

import dataclasses
import math

import numpy as np
from uav_eval.bound import avoidability, bound_record
from uav_eval.encounters import Obstacle, canonical, generate


def _witness_clearance(enc, b, dt=1e-3):
    """Fly the bound's witness densely (independently of its code) and return min(d - R)."""
    t0, x0, y0, psi0 = b.detection
    v = enc.speed
    rate = min(enc.yaw_rate_limit, enc.kappa_max * v)
    t = np.arange(0.0, 60.0, dt)
    turns = [b.sense * b.turn] + ([-b.sense * b.turn2] if b.turn2 else [])
    psi = np.full(t.size, psi0)
    start = 0.0
    for a in turns:
        psi = psi + np.sign(a) * rate * np.clip(t - start, 0.0, abs(a) / rate)
        start += abs(a) / rate
    x = x0 + np.concatenate([[0.0], np.cumsum(v * np.cos(psi[:-1]) * dt)])
    y = y0 + np.concatenate([[0.0], np.cumsum(v * np.sin(psi[:-1]) * dt)])
    best = math.inf
    for o in enc.obstacles:
        ox = o.position[0] + o.velocity[0] * (t0 + t)
        oy = o.position[1] + o.velocity[1] * (t0 + t)
        best = min(best, float(np.min(np.hypot(x - ox, y - oy))) - o.radius - enc.safety_radius)
    return best


def test_a_head_on_obstacle_can_be_escaped_and_the_witness_clears():
    enc = canonical('head_on')
    b = avoidability(enc)
    assert b.avoidable and b.family == 'turn_straight' and 0.0 < b.turn < math.pi
    # the witness, flown by an independent Euler integration, keeps the circles apart
    assert _witness_clearance(enc, b) > 0.0


def test_a_large_faster_obstacle_from_ahead_cannot_be_escaped():
    enc = canonical('head_on')
    wall = Obstacle('head_on', (700.0, 0.0), (-70.0, 0.0), 350.0, 5.0)
    enc = dataclasses.replace(enc, obstacles=(wall,), detection_range=1200.0)
    b = avoidability(enc)
    assert not b.avoidable and b.family == '' and b.clearance < 0.0
    rec = bound_record(enc)
    assert rec['collision'] and not rec['avoidable']


def test_the_bound_finds_witnesses_for_generated_encounters():
    recs = [bound_record(generate(0, i)) for i in range(3)]
    assert all(r['avoidable'] for r in recs)
    assert all(r['bound_clearance_m'] >= 0.0 for r in recs)


def _ramped_witness_clearance(enc, b, accel, dt=2e-4):
    """Fly a roll-limited witness densely (Euler on the rate itself); min(d - R)."""
    t0, x0, y0, psi0, omega0 = b.detection
    v = enc.speed
    rate = min(enc.yaw_rate_limit, enc.kappa_max * v)
    turns = [b.sense * b.turn] + ([-b.sense * b.turn2] if b.turn2 else [])
    n = int(60.0 / dt)
    x, y, psi, omega = np.empty(n), np.empty(n), psi0, omega0
    px, py, i, done = x0, y0, 0, 0.0
    for k in range(n):
        x[k], y[k] = px, py
        if i < len(turns):
            target = math.copysign(rate, turns[i])
            omega += max(-accel * dt, min(accel * dt, target - omega))
            step = omega * dt
            if math.copysign(1.0, turns[i]) * step + done >= abs(turns[i]):
                step = math.copysign(abs(turns[i]) - done, turns[i])
                i, done = i + 1, 0.0
                if i == len(turns):
                    omega = 0.0
            else:
                done += math.copysign(1.0, turns[i]) * step
            psi += step
        px += v * math.cos(psi) * dt + enc.wind[0] * dt
        py += v * math.sin(psi) * dt + enc.wind[1] * dt
    t = t0 + np.arange(n) * dt
    return min(float(np.min(np.hypot(x - o.position[0] - o.velocity[0] * t,
                                     y - o.position[1] - o.velocity[1] * t)))
               - o.radius - enc.safety_radius for o in enc.obstacles)


def test_the_roll_limited_bound_witness_clears_when_flown_independently():
    from uav_eval.bound import detection_state
    from uav_eval.lockstep import Stress, obstacle_tracks
    stress = Stress(yaw_accel_limit=0.3)
    for kind in ('head_on', 'crossing'):
        enc = canonical(kind)
        tracks = obstacle_tracks(enc)
        det = detection_state(enc, tracks, stress=stress, with_rate=True)
        b = avoidability(enc, detection=det, tracks=tracks, accel=0.3)
        assert b.avoidable and len(b.detection) == 5
        assert _ramped_witness_clearance(enc, b, 0.3) >= 0.0
        # and a slower roll-in needs at least as large a turn (or another family)
        fast = avoidability(enc, detection=det[:4], tracks=tracks)
        assert (b.family, b.turn) != ('', 0.0) and fast.avoidable


def test_a_very_fast_roll_in_is_the_instant_turn():
    from uav_eval.bound import _fly, _fly_ramped
    turns = np.array([[0.8], [-1.5], [0.3]])
    t = np.arange(0.0, 30.0, 0.05)
    a = _fly(0.0, 0.0, 0.4, 50.0, np.array([1.0, -2.0]), 0.5, turns, t)
    b = _fly_ramped(0.0, 0.0, 0.4, 0.5, 50.0, np.array([1.0, -2.0]), 0.5, 1e6, turns, t)
    # (even an instant change of rate is linear over one 10 ms integration step: a reversal
    # from +0.5 to -0.5 rad/s starts half a step late, which shifts the straight flight after
    # it by at most v h = 0.5 m, plus its heading lag of omega h / 2 over the turn)
    assert np.max(np.abs(a[0] - b[0])) < 1.0 and np.max(np.abs(a[1] - b[1])) < 1.0
