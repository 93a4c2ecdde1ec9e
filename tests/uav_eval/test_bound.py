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
