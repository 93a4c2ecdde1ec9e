"""The one replan function: the G2 gate and what it reports against the curvature flown."""

import math

import numpy as np
import pytest

from ph_planner.replan import PlanningConfig, Refusal, replan

START = (0.0, 0.0, 0.0)
GOAL = (600.0, 150.0, 0.3)
Q = (200.0, 60.0, 0.5)


def _k0(result):
    """kappa(0) of the path, by finite differences of the sampled heading (independent)."""
    path = result.path
    step = 1e-2
    _, _, h, _ = path.evaluate(np.array([0.0, step, 2 * step]))
    d1, d2 = np.diff(np.unwrap(h)) / step        # slopes at s = step/2 and 3 step/2
    return float((3.0 * d1 - d2) / 2.0)         # extrapolated to s = 0 (error O(step^2))


def test_g2_replan_starts_with_the_flown_curvature():
    cfg = PlanningConfig(kappa_max=0.01)
    r = replan(START, 0.002, [Q], GOAL, cfg)
    assert r.ok and r.g2
    assert r.flown_curvature_jump == pytest.approx(0.0, abs=1e-9)
    assert _k0(r) == pytest.approx(0.002, abs=2e-6)


@pytest.mark.parametrize('kappa_flown', [0.0105, -0.02])
def test_beyond_the_bound_starts_at_the_bound_and_reports_the_excess(kappa_flown):
    # flown beyond kappa_max (wind): no path within the bound starts G2; it starts at
    # +-kappa_max, the nearest curvature it may have, and the jump the UAV meets is reported
    cfg = PlanningConfig(kappa_max=0.01)
    r = replan(START, kappa_flown, [Q], GOAL, cfg)
    assert r.ok and not r.g2
    assert r.kappa_start == math.copysign(0.01, kappa_flown) and r.kappa_flown == kappa_flown
    assert _k0(r) == pytest.approx(math.copysign(0.01, kappa_flown), abs=2e-6)
    assert r.flown_curvature_jump == pytest.approx(math.copysign(0.01, kappa_flown)
                                                   - kappa_flown, abs=1e-9)
    assert r.path.max_abs_curvature() <= 0.01 * (1 + 1e-12)


def test_g1_fallback_is_not_called_g2():
    # turning right at 0.99 kappa_max, Q to the left: no G2 first segment within the bound,
    # the start falls back to G1 and the result says so (the planner node's WARN status)
    cfg = PlanningConfig(kappa_max=0.01)
    q = (120.0 * math.cos(0.4), 120.0 * math.sin(0.4), 0.6)
    r = replan(START, -0.0099, [q], GOAL, cfg)
    assert r.ok and r.kappa_start == pytest.approx(-0.0099)
    assert not r.plan.g2_start and not r.g2
    assert r.flown_curvature_jump == pytest.approx(_k0(r) + 0.0099, abs=2e-6)
    assert r.flown_curvature_jump > 0.01            # the right turn becomes a left one


def test_g2_off_and_no_flown_curvature():
    r = replan(START, 0.002, [Q], GOAL, PlanningConfig(g2_replan=False))
    assert r.ok and not r.g2 and r.flown_curvature_jump is not None
    r = replan(START, None, [Q], GOAL, PlanningConfig())
    assert r.ok and not r.g2 and r.flown_curvature_jump is None
    r = replan(START, math.nan, [Q], GOAL, PlanningConfig())
    assert r.ok and r.flown_curvature_jump is None
    assert replan(START, 0.0, [(math.nan, 0, 0)], GOAL, PlanningConfig()).refusal \
        is Refusal.NOT_FINITE


# ---- constraint 3: known obstacles planned around ------------------------------------------

def _dense_clearance(path, centre, required):
    """Min distance to the centre by dense sampling of the path, minus R_obstacle + R_s."""
    s = np.linspace(0.0, path.length, 200001)
    x, y, _, _ = path.evaluate(s)
    return float(np.min(np.hypot(np.asarray(x) - centre[0], np.asarray(y) - centre[1]))) \
        - required


@pytest.mark.parametrize('centre', [(300.0, 0.0), (300.0, 6.0), (250.0, -15.0)])
def test_a_known_obstacle_on_the_way_is_planned_around(centre):
    obstacle = (*centre, 30.0)
    cfg = PlanningConfig(kappa_max=0.01, safety_radius=5.0, obstacles=(obstacle,))
    straight = replan((0.0, 0.0, 0.0), None, [], (700.0, 0.0, 0.0), PlanningConfig())
    assert _dense_clearance(straight.path, centre, 35.0) < 0      # the direct path hits it
    r = replan((0.0, 0.0, 0.0), None, [], (700.0, 0.0, 0.0), cfg)
    assert r.ok, r.message
    assert len(r.poses) == 3                                       # one via pose added
    dense = _dense_clearance(r.path, centre, 35.0)
    assert dense >= -1e-6                                          # clear, independently
    assert r.path.max_abs_curvature() <= 0.01 * (1 + 1e-9)
    assert r.path.length < 1.5 * 700.0


def test_two_known_obstacles_in_a_row():
    obstacles = ((250.0, 0.0, 25.0), (500.0, 10.0, 25.0))
    cfg = PlanningConfig(kappa_max=0.01, safety_radius=5.0, obstacles=obstacles)
    r = replan((0.0, 0.0, 0.0), None, [], (800.0, 0.0, 0.0), cfg)
    assert r.ok, r.message
    for x, y, rad in obstacles:
        assert _dense_clearance(r.path, (x, y), rad + 5.0) >= -1e-6


def test_an_obstacle_on_the_goal_is_refused_with_the_reason():
    cfg = PlanningConfig(kappa_max=0.01, safety_radius=5.0, obstacles=((700.0, 0.0, 20.0),))
    r = replan((0.0, 0.0, 0.0), None, [], (700.0, 0.0, 0.0), cfg)
    assert r.refusal is Refusal.KNOWN_OBSTACLE
    assert 'no detour' in r.message and '(700.0, 0.0)' in r.message


def test_a_route_beyond_the_work_bound_is_refused_before_any_design():
    from ph_planner.replan import MAX_ROUTE_LENGTH_M

    # a via pose that is plannable (a long straight-ish route) but beyond the bound
    far = (0.8 * MAX_ROUTE_LENGTH_M, 0.0, 0.0)
    ok = replan(START, 0.0, [(0.3 * MAX_ROUTE_LENGTH_M, 0.0, 0.0)], GOAL, PlanningConfig())
    assert ok.ok
    r = replan(START, 0.0, [far], GOAL, PlanningConfig())
    assert r.refusal is Refusal.TOO_FAR and 'more than' in r.message and r.plan is None
