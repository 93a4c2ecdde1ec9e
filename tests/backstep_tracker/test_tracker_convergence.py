"""
Each virtual-target law from several offsets and headings on a line, a circle and a PH path.

What the laws guarantee (docs/backstep_tracker.md): the tuned law and LSP are Lyapunov-stable
with V2' <= 0 and converge to the path; the paper's completed law has V2' <= 0 too but, with the
paper's gains, a slow mode (it gets within a few metres, then creeps). Every expected value is
measured on the closed loop, never recomputed from the law's own terms.
"""

import math

import numpy as np
import pytest

from backstep_tracker.closed_loop import fly
from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import Tracker
from backstep_tracker.reference import CircleCurve, ExactPath, LineCurve

CURVES = {
    'line': lambda: LineCurve((0.0, 0.0), 0.0, 4000.0),
    'circle': lambda: CircleCurve(radius=300.0, turns=2.0),
    'circle_cw': lambda: CircleCurve(radius=300.0, turns=2.0, direction=-1),
}
#: start poses (x, y, course) per curve: 20-40 m off, heading errors up to about 45 degrees,
#: each beside the curve after its start (before s = 0 the virtual target cannot follow)
STARTS = {
    'line': [(0.0, 30.0, -0.5), (20.0, -40.0, 0.8), (0.0, 25.0, 0.3)],
    'circle': [(330.0, 20.0, math.pi / 2),
               (270.0 * math.cos(0.5), 270.0 * math.sin(0.5), 0.5 + math.pi / 2 - 0.4),
               (320.0 * math.cos(1.0), 320.0 * math.sin(1.0), 1.0 + math.pi / 2 + 0.6)],
    'circle_cw': [(330.0, -20.0, -math.pi / 2),
                  (270.0 * math.cos(0.5), -270.0 * math.sin(0.5), -0.5 - math.pi / 2 + 0.4),
                  (320.0 * math.cos(1.0), -320.0 * math.sin(1.0), -1.0 - math.pi / 2 - 0.6)],
}
CASES = [(c, s) for c in CURVES for s in STARTS[c]]


def _run(law, curve, start, duration=40.0):
    tracker = Tracker(TrackerConfig(cruise_speed=50.0, yaw_rate_limit=0.5, law=law),
                      ExactPath(CURVES[curve]()))
    return fly(tracker, start, duration)


def _distance_to_curve(curve, x, y):
    """Distance of (x, y) to the curve by a dense scan of it (independent of the projection)."""
    c = CURVES[curve]()
    s = np.linspace(0.0, c.length, 200001)
    px, py, _, _ = c.evaluate(s)
    return float(np.min(np.hypot(px - x, py - y)))


@pytest.mark.parametrize('law', ['backstepping_tuned', 'lsp'])
@pytest.mark.parametrize('curve,start', CASES)
def test_bounded_laws_converge_to_the_path(law, curve, start):
    r = _run(law, curve, start)
    assert _distance_to_curve(curve, r.x[-1], r.y[-1]) < 0.01
    assert abs(r.psi_e[-1]) < 1e-3
    # V2' <= 0 (the Lyapunov function reported by the law never grows, to rounding)
    assert np.max(np.diff(r.v2)) <= 1e-6 * max(1.0, float(r.v2[0]))


@pytest.mark.parametrize('curve,start', CASES)
def test_paper_law_approaches_the_path_and_its_v2_decreases(curve, start):
    r = _run('backstepping', curve, start)
    d0 = _distance_to_curve(curve, *start[:2])
    d = _distance_to_curve(curve, r.x[-1], r.y[-1])
    # the paper's gains: within a few metres after 40 s (the slow mode), from 20-40 m
    assert d < 3.0 and d < 0.15 * d0
    unsat = ~r.saturated[:-1]
    assert np.max(np.diff(r.v2)[unsat]) <= 1e-6 * float(r.v2[0])
    assert r.v2[-1] < 0.01 * r.v2[0]


@pytest.mark.parametrize('curve,start', [CASES[0], CASES[3], CASES[7]])
def test_paper_law_makes_z2_follow_its_design_rate(curve, start):
    # (20) completed (docs/backstep_tracker.md): u is chosen so that z2' = -(z1 + lambda2 z2)
    # wherever B = v x2 cos x3 is well away from 0. z2 is recomputed here from the errors the
    # closed loop flew, by the closed form z2 = (lambda1 - k) x1^2 + lambda1 x2^2 - v x2 sin x3,
    # and differentiated numerically.
    cfg = TrackerConfig(cruise_speed=50.0, yaw_rate_limit=0.5, law='backstepping')
    dt = 0.005
    r = fly(Tracker(cfg, ExactPath(CURVES[curve]())), start, 8.0, dt=dt)
    x1, x2, x3 = r.x_e, r.y_e, r.psi_e
    lam1, lam2, k, v = cfg.lambda1, cfg.lambda2, cfg.k_s, cfg.cruise_speed
    z1 = x1 ** 2 + x2 ** 2
    z2 = (lam1 - k) * x1 ** 2 + lam1 * x2 ** 2 - v * x2 * np.sin(x3)
    rate = np.gradient(z2, dt)
    want = -(z1 + lam2 * z2)
    b = v * x2 * np.cos(x3)
    ok = (np.abs(b) > 20.0 * cfg.solve_epsilon) & ~r.saturated
    ok[:2] = ok[-2:] = False
    assert ok.sum() > 200
    err = np.abs(rate - want)[ok] / (np.abs(want[ok]) + 1.0)
    assert np.percentile(err, 95) < 0.05
