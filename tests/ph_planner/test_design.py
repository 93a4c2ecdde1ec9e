"""Curvature-bounded design, multi-segment paths and the exact safety checks."""

import math

from hypothesis import assume, given
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from ph_planner.design import (
    InfeasibleCurvatureError,
    design_segment,
    design_segment_g2,
    start_curvature,
)
from ph_planner.path import PHPath, plan_path
from ph_planner.quintic import DegenerateCurveError, ph_hermite
from ph_planner.safety import (
    min_distance_to_circle,
    min_distance_to_moving_circle,
    min_separation,
)

PAPER_START = (0.0, 0.0, math.pi / 9)
PAPER_GOAL = (200.0, 500.0, 17 * math.pi / 18)

coord = st.floats(-400.0, 400.0)
heading = st.floats(-math.pi, math.pi)


@given(st.tuples(coord, coord, heading), st.tuples(coord, coord, heading),
       st.floats(0.002, 0.05))
def test_returned_curves_never_break_the_bound(start, goal, kappa_max):
    assume(math.hypot(goal[0] - start[0], goal[1] - start[1]) > 5.0)
    try:
        r = design_segment(start, goal, kappa_max)
    except InfeasibleCurvatureError as err:
        assert err.best_curvature > kappa_max
        # raised where it should be: an independent scan of the same box finds nothing either
        chord = math.hypot(goal[0] - start[0], goal[1] - start[1])
        scan = np.geomspace(0.1 * chord, 3.0 * chord, 9)
        best = min(ph_hermite(start, goal, a, b).max_abs_curvature()[0]
                   for a in scan for b in scan)
        assert best > kappa_max
        # the reported best is what the grid-and-zoom search reached: within 1 % of the scan
        assert err.best_curvature <= best * 1.01
        return
    assert r.curve.max_abs_curvature()[0] <= kappa_max
    assert r.max_curvature == pytest.approx(r.curve.max_abs_curvature()[0], rel=1e-12)
    dense = np.max(np.abs(r.curve.curvature(np.linspace(0, 1, 2001))))
    assert dense <= kappa_max * (1 + 1e-12)


def test_paper_poses_with_a_100_m_turn_radius():
    r = design_segment(PAPER_START, PAPER_GOAL, 0.01)
    assert r.max_curvature <= 0.01
    # the bound is active: the shortest flyable curve turns as hard as allowed
    assert r.max_curvature > 0.0099
    # a much looser bound gives a shorter curve
    assert design_segment(PAPER_START, PAPER_GOAL, 0.05).length < r.length


def test_infeasible_goal_raises_with_the_best_curvature_reached():
    # a U-turn into a goal 10 m to the side cannot be flown with a 100 m radius
    with pytest.raises(InfeasibleCurvatureError, match='best is') as exc:
        design_segment((0.0, 0.0, 0.0), (10.0, 0.0, math.pi), 0.01)
    err = exc.value
    assert err.best_curvature > 0.01
    # and the best reached is really (close to) the minimum over the box
    grid = [ph_hermite((0.0, 0.0, 0.0), (10.0, 0.0, math.pi), a, b).max_abs_curvature()[0]
            for a in np.geomspace(1.0, 30.0, 15) for b in np.geomspace(1.0, 30.0, 15)]
    assert err.best_curvature <= min(grid) * 1.0001


def test_max_curvature_is_u_shaped_in_eps_so_the_search_is_two_dimensional():
    """ERRATA: max|kappa| is not monotone in eps; a bisection on one eps would be wrong."""
    ks = [ph_hermite(PAPER_START, PAPER_GOAL, e, e).max_abs_curvature()[0]
          for e in np.geomspace(30.0, 3000.0, 40)]
    i = int(np.argmin(ks))
    assert 0 < i < len(ks) - 1
    assert ks[0] > ks[i] and ks[-1] > ks[i]


def test_design_is_near_optimal_against_a_dense_scan():
    r = design_segment(PAPER_START, PAPER_GOAL, 0.01)
    es = np.geomspace(0.1 * 538.5, 3 * 538.5, 60)
    best = math.inf
    for a in es:
        for b in es:
            c = ph_hermite(PAPER_START, PAPER_GOAL, a, b)
            if c.max_abs_curvature()[0] <= 0.01:
                best = min(best, c.length)
    assert r.length <= best * 1.005   # grid-and-zoom search, documented as within 0.5 %


def test_bending_energy_objective_gives_a_lower_energy():
    a = design_segment(PAPER_START, PAPER_GOAL, 0.02, objective='length')
    b = design_segment(PAPER_START, PAPER_GOAL, 0.02, objective='bending_energy')
    assert b.curve.bending_energy <= a.curve.bending_energy
    assert a.length <= b.length


@pytest.mark.parametrize('kwargs,match', [
    ({'kappa_max': 0.0}, 'kappa_max'),
    ({'kappa_max': float('nan')}, 'kappa_max'),
    ({'eps_bounds': (10.0, 5.0)}, 'eps_bounds'),
    ({'objective': 'beauty'}, 'objective'),
    ({'goal': (0.0, float('nan'), 0.0)}, 'finite'),
])
def test_bad_design_input_is_named(kwargs, match):
    args = {'start': PAPER_START, 'goal': PAPER_GOAL, 'kappa_max': 0.01}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        design_segment(**args)


def test_coincident_points_are_degenerate():
    with pytest.raises(DegenerateCurveError, match='coincide'):
        design_segment((1.0, 2.0, 0.0), (1.0, 2.0, 1.0), 0.01)


def test_g2_start_matches_the_given_curvature():
    r = design_segment_g2(PAPER_START, PAPER_GOAL, 0.01, 0.004)
    assert r is not None
    assert start_curvature(r.curve) == pytest.approx(0.004, rel=1e-9)
    assert float(r.curve.curvature(0.0)) == pytest.approx(0.004, rel=1e-9)
    assert r.max_curvature <= 0.01
    assert design_segment_g2(PAPER_START, PAPER_GOAL, 0.01, 0.02) is None


# ---- multi-segment paths -----------------------------------------------------------------

VIA = (215.0, 200.0, math.pi / 9 + 1.0)


def _plan(**kw):
    return plan_path([PAPER_START, VIA, PAPER_GOAL], 0.02, **kw)


def test_path_is_tangent_continuous_and_reports_curvature_jumps():
    plan = _plan()
    p = plan.path
    assert len(p.segments) == 2
    assert np.max(np.abs(p.heading_jumps())) < 1e-12
    jumps = p.curvature_jumps()
    assert jumps.shape == (1,)
    assert jumps[0] == pytest.approx(float(p.segments[1].curvature(0.0)
                                           - p.segments[0].curvature(1.0)))
    assert plan.curvature_jumps[0] == jumps[0]
    assert p.max_abs_curvature() <= 0.02
    x, y, h, _ = p.evaluate(np.array([0.0, p.breaks[1], p.length]))
    assert np.allclose([x[1], y[1]], VIA[:2], atol=1e-9)
    assert math.remainder(h[1] - VIA[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_global_arc_length_sampling_is_uniform_to_1e_9():
    p = _plan().path
    samples = p.sample(2.5)
    s = samples[:, 0]
    assert s[-1] == pytest.approx(p.length)
    assert np.allclose(np.diff(s[:-1]), 2.5, rtol=0, atol=1e-12)
    # the arc length between samples, recomputed per segment from t, agrees to 1e-9
    k, t = p.locate(s)
    back = p.breaks[k] + np.array([float(p.segments[j].arc_length(tt))
                                   for j, tt in zip(k, t, strict=True)])
    assert np.allclose(back, s, rtol=1e-9, atol=1e-9 * p.length)
    # chords never exceed the spacing and fall short of it by at most the circular-arc bound
    # 2.5 (2.5 kappa)^2 / 24 at kappa_max = 0.02 1/m
    chords = np.hypot(np.diff(samples[:-1, 1]), np.diff(samples[:-1, 2]))
    assert np.all(chords <= 2.5 + 1e-9)
    assert np.all(chords >= 2.5 * (1 - 1.01 * (2.5 * 0.02) ** 2 / 24))


def test_g2_at_the_first_join_when_the_start_curvature_is_given():
    plan = _plan(kappa_start=0.005)
    assert plan.g2_start
    assert plan.start_curvature_jump == pytest.approx(0.0, abs=1e-9)
    plain = _plan()
    assert plain.start_curvature_jump is None and not plain.g2_start


def test_infeasible_segment_is_named():
    with pytest.raises(InfeasibleCurvatureError, match='Segment 1 of 2'):
        plan_path([PAPER_START, (215.0, 200.0, 1.68), PAPER_GOAL], 0.01)


def test_control_point_round_trip_rebuilds_the_same_path():
    p = _plan().path
    q = PHPath.from_control_points(p.control_points)
    assert q.length == pytest.approx(p.length, rel=1e-12)
    s = np.linspace(0, p.length, 50)
    assert np.allclose(np.stack(q.evaluate(s)), np.stack(p.evaluate(s)), atol=1e-9)


def test_disjoint_segments_are_refused():
    a = ph_hermite((0, 0, 0), (100, 0, 0), 100, 100)
    b = ph_hermite((101, 0, 0), (200, 0, 0), 100, 100)
    with pytest.raises(ValueError, match='segment 1 starts'):
        PHPath([a, b])


# ---- safety constraints ------------------------------------------------------------------

def _dense_min(p, f, n=200001):
    s = np.linspace(0, p.length, n)
    x, y, _, _ = p.evaluate(s)
    d = f(s, x, y)
    i = int(np.argmin(d))
    return d[i], s[i]


@pytest.mark.parametrize('center', [(150.0, 150.0), (215.0, 260.0), (-50.0, 10.0)])
def test_static_clearance_is_exact(center):
    p = _plan().path
    c = min_distance_to_circle(p, center, 20.0, 5.0)
    dense, s_dense = _dense_min(p, lambda s, x, y: np.hypot(x - center[0], y - center[1]))
    assert c.distance <= dense + 1e-9
    assert c.distance == pytest.approx(dense, abs=1e-6)
    assert c.required == 25.0 and c.violated == (c.distance < 25.0)
    x, y, _, _ = p.evaluate(c.s)
    assert math.hypot(x - center[0], y - center[1]) == pytest.approx(c.distance, abs=1e-9)


def test_moving_obstacle_clearance_is_exact_in_space_and_time():
    p = _plan().path
    v, vo = 50.0, 40.0 * np.array([math.cos(math.radians(6.6)), math.sin(math.radians(6.6))])
    c0 = np.array([60.0, 90.0])
    c = min_distance_to_moving_circle(p, v, 2.0, c0, vo, 0.0, 20.0, 5.0)

    def dist(s, x, y):
        t = 2.0 + s / v
        return np.hypot(x - c0[0] - vo[0] * t, y - c0[1] - vo[1] * t)

    dense, s_dense = _dense_min(p, dist)
    assert c.distance <= dense + 1e-9
    assert c.distance == pytest.approx(dense, abs=1e-6)
    assert c.time == pytest.approx(2.0 + c.s / v, rel=1e-12)
    # from s0 onwards only
    later = min_distance_to_moving_circle(p, v, 2.0, c0, vo, 0.0, 20.0, 5.0, s0=400.0)
    assert later.s >= 400.0 - 1e-9


def test_two_uav_separation_against_a_brute_force_minimum():
    a = _plan().path
    b = plan_path([(300.0, 0.0, 2.0), (0.0, 450.0, 2.5)], 0.02).path
    c = min_separation(a, 50.0, b, 40.0, 10.0, 10.0)

    def d(t):
        xa, ya, _, _ = a.evaluate(min(t * 50.0, a.length))
        xb, yb, _, _ = b.evaluate(min(t * 40.0, b.length))
        return float(math.hypot(xa - xb, ya - yb))

    t_end = max(a.length / 50.0, b.length / 40.0)
    ts = np.linspace(0, t_end, 40001)
    vals = np.array([d(t) for t in ts[::20]])
    i = int(np.argmin(vals))
    ref = minimize_scalar(d, bounds=(ts[max(20 * i - 40, 0)], ts[min(20 * i + 40, 40000)]),
                          method='bounded', options={'xatol': 1e-10})
    assert c.distance == pytest.approx(ref.fun, abs=1e-6)
    assert c.required == 20.0


def test_safety_input_errors_name_the_value():
    p = _plan().path
    with pytest.raises(ValueError, match='center'):
        min_distance_to_circle(p, (1.0, float('nan')), 1.0, 1.0)
    with pytest.raises(ValueError, match='radii'):
        min_distance_to_circle(p, (1.0, 1.0), -1.0, 1.0)
    with pytest.raises(ValueError, match='speed'):
        min_distance_to_moving_circle(p, 0.0, 0.0, (0, 0), (0, 0), 0.0, 1.0, 1.0)


def test_scalar_and_array_evaluation_agree():
    p = _plan().path
    s = np.linspace(-5.0, p.length + 5.0, 501)
    arrays = np.stack(p.evaluate(s))
    scalars = np.array([p.evaluate(float(v)) for v in s]).T
    assert np.allclose(scalars[:2], arrays[:2], rtol=0, atol=1e-9 * p.length)
    assert np.allclose(scalars[2:], arrays[2:], rtol=0, atol=1e-12)
    assert all(isinstance(v, float) for v in p.evaluate(12.5))


#: A straight leg of a replan of encounter 1:2 (detection pose -> Q, both on their chord), and
#: the same leg as the nodes over DDS computed it (the last bits differ).
TIE_LEG = ((75.87875077080767, 263.939501119661, 0.9009178977417308),
           (202.41889527297917, 423.7010567227054, 0.9009178977417308))
TIE_LEG_DDS = ((75.87875077080763, 263.939501119661, 0.9009178977417323),
               (202.41889527297903, 423.70105672270574, 0.9009178977417323))


@pytest.mark.parametrize('objective', ['length', 'bending_energy'])
def test_a_flat_objective_is_decided_by_the_tie_break_not_by_rounding(objective):
    # every tangent length gives that line: before the tie-break the two picked 20/20 m and
    # 63/40 m; now both the tangent lengths closest to the chord (|r'| of uniform speed)
    a = design_segment(*TIE_LEG, 0.01, objective=objective)
    b = design_segment(*TIE_LEG_DDS, 0.01, objective=objective)
    chord = math.dist(TIE_LEG[0][:2], TIE_LEG[1][:2])
    assert a.eps_start == pytest.approx(b.eps_start, rel=1e-9)
    assert a.eps_goal == pytest.approx(b.eps_goal, rel=1e-9)
    assert a.eps_start == pytest.approx(chord, rel=0.01)
    assert a.eps_goal == pytest.approx(chord, rel=0.01)
    assert np.allclose(a.curve.control_points, b.curve.control_points, atol=1e-9)
    # and what the tie-break costs a length objective: nothing measurable (a line is a line)
    assert a.length == pytest.approx(chord, rel=1e-12)
