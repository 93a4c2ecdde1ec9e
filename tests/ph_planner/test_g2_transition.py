"""
G2 replans (issue 18): the flown curvature at the start, no jump at any join, bounded rates.

Every expected value is computed here from the published control points alone (Bezier
derivatives and a dense arc-length sampling), not with the planner's PH formulas.
"""

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from ph_planner.design import design_transition, ramp_end
from ph_planner.replan import PlanningConfig, replan

KMAX = 0.01
RATE = 1e-3

# Three replans of `uav-eval --seed 0` (bands): the detection pose, the curvature flown
# there, Q and the goal. Each needs an immediate turn at about kappa_max from nearly
# straight flight, which no single PH quintic can start with the flown curvature.
EVAL_REPLANS = [
    ((344.8974889035451, -487.8225374878914, -1.0378171869227906), 5.167545448362132e-05,
     (461.1970789767655, -617.8764175144378, -0.8283776766834711),
     (589.9850129385543, -847.7571549757824, -0.6142311543283627)),
    ((-19.002081409276958, 89.31675527965038, 2.074679464996677), -0.0008265471651531416,
     (-126.41616276276707, 209.39406642705183, 2.319025560275883),
     (-409.9526927984549, 755.4773427890648, 2.2816234714664803)),
    ((-225.32971968106887, -141.11203851380156, 2.972655134482465), -0.0003957222568303591,
     (-471.1655050971164, -54.80322100590601, 2.7981222092830325),
     (-974.1188573864447, 12.043525160739819, 2.8064083380910136)),
]


def _bezier_derivatives(cp, t):
    """r', r'' of a quintic Bezier curve with control points cp (6, 2) at parameters t."""
    t = np.asarray(t, dtype=float)[:, None]
    d1 = 5.0 * np.diff(cp, axis=0)                 # quartic hodograph control points
    d2 = 4.0 * np.diff(d1, axis=0)                 # cubic
    b4 = [math.comb(4, k) * (1 - t) ** (4 - k) * t ** k for k in range(5)]
    b3 = [math.comb(3, k) * (1 - t) ** (3 - k) * t ** k for k in range(4)]
    r1 = sum(b * p for b, p in zip(b4, d1, strict=True))
    r2 = sum(b * p for b, p in zip(b3, d2, strict=True))
    return r1, r2


def _kappa(cp, t):
    r1, r2 = _bezier_derivatives(cp, t)
    return (r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]) / np.hypot(r1[:, 0], r1[:, 1]) ** 3


def _kappa_ends(cp):
    k = _kappa(cp, [0.0, 1.0])
    return float(k[0]), float(k[1])


def _curvature_rate(cp, n=20001):
    """Return max |d kappa / ds| densely: kappa from Bezier derivatives, s by trapezoid."""
    t = np.linspace(0.0, 1.0, n)
    r1, _ = _bezier_derivatives(cp, t)
    speed = np.hypot(r1[:, 0], r1[:, 1])
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    return float(np.max(np.abs(np.diff(_kappa(cp, t)) / np.diff(s))))


def _check_g2_path(result, kappa_flown, kmax=KMAX, rate=RATE):
    segments = result.path.control_points            # (m, 6, 2), what the planner publishes
    assert _kappa_ends(segments[0])[0] == pytest.approx(kappa_flown, abs=1e-9)
    for a, b in zip(segments[:-1], segments[1:], strict=True):
        assert np.allclose(a[-1], b[0], atol=1e-9)                        # G0
        assert _kappa_ends(a)[1] == pytest.approx(_kappa_ends(b)[0], abs=1e-9)   # G2
    for cp, is_transition in zip(segments, result.plan.transition, strict=True):
        k = _kappa(cp, np.linspace(0.0, 1.0, 4001))
        assert np.max(np.abs(k)) <= kmax * (1 + 1e-9)
        if is_transition:
            assert _curvature_rate(cp) <= rate * (1 + 1e-6)


@pytest.mark.parametrize('start, kappa_flown, q, goal', EVAL_REPLANS)
def test_an_immediate_turn_from_straight_flight_is_replanned_g2(start, kappa_flown, q, goal):
    cfg = PlanningConfig(kappa_max=KMAX, kappa_rate_max=RATE, g2_join_cost=1e9)
    r = replan(start, kappa_flown, [q], goal, cfg)
    assert r.ok and r.g2 and r.plan.g2_joins
    assert r.plan.transition[0]                      # it needed the transition segment
    _check_g2_path(r, kappa_flown)
    # the same request without transitions starts G1 with a jump of about kappa_max
    old = replan(start, kappa_flown, [q], goal, PlanningConfig(kappa_max=KMAX, kappa_rate_max=0))
    assert old.ok and not old.g2 and abs(old.flown_curvature_jump) > 0.5 * KMAX


def test_the_transition_only_lengthens_the_path_a_little():
    for start, kappa_flown, q, goal in EVAL_REPLANS:
        full = replan(start, kappa_flown, [q], goal, PlanningConfig(kappa_rate_max=RATE))
        cheap = replan(start, kappa_flown, [q], goal,
                       PlanningConfig(kappa_rate_max=RATE, g2_join_cost=0.001))
        old = replan(start, kappa_flown, [q], goal, PlanningConfig(kappa_rate_max=0))
        # the default: G2 at the start and at Q, and less than 0.5 % longer
        assert full.g2 and full.plan.g2_joins
        assert 0.0 < full.path.length - old.path.length < 0.005 * old.path.length
        # a price limit can only shorten it
        assert cheap.g2 and cheap.path.length <= full.path.length + 1e-9
        # and it still reaches Q: Q is a pose of the path
        d = np.hypot(*(full.path.control_points[:, -1, :] - np.array(q[:2])).T)
        assert np.min(d) < 1e-9


# Legs of `uav-eval --seed 0` (encounters 0-39, bands) whose G2 design by the grid of
# design_segment_g2 (the only one before the near-free design) was 2.4-3.0 % longer than the
# leg's free design: (start, end, curvature flown at the start).
COSTLY_LEGS = [
    ((351.26058608434573, -76.25722884305638, -0.24864287066859359),
     (709.8699570709163, -426.4893610542525, -0.3524376041213273), -8.06086390594137e-05),
    ((-45.899407912372, 81.10624136333134, 2.381976028342072),
     (-491.6152536073812, 273.203807795812, 2.1084541356348825), -1.9828253249378317e-05),
    ((-239.09284369969276, 333.3718753877324, 2.7784947173448344),
     (-571.836048782503, 338.4534471306489, 2.6049096248065946), 2.2396910197334797e-05),
    ((-192.1455404811482, -74.25313251204291, -2.6077595032632344),
     (-409.38312395167964, -602.5135329114552, -2.4549214132013883), 0.0033263752532970087),
]


def _length(cp, n=64):
    """Arc length of a quintic Bezier curve by Gauss-Legendre quadrature of |r'(t)|."""
    x, w = np.polynomial.legendre.leggauss(n)
    r1, _ = _bezier_derivatives(cp, 0.5 * (x + 1.0))
    return float(0.5 * np.sum(w * np.hypot(r1[:, 0], r1[:, 1])))


@pytest.mark.parametrize('a, b, kappa_in', COSTLY_LEGS)
def test_a_g2_leg_costs_little_more_than_the_free_one(a, b, kappa_in):
    from ph_planner.path import plan_path
    g2 = plan_path([a, b], KMAX, kappa_start=kappa_in, kappa_rate_max=RATE)
    free = plan_path([a, b], KMAX)
    assert g2.g2_start
    cps = g2.path.control_points
    assert _kappa_ends(cps[0])[0] == pytest.approx(kappa_in, abs=1e-9)
    for x, y in zip(cps[:-1], cps[1:], strict=True):
        assert _kappa_ends(x)[1] == pytest.approx(_kappa_ends(y)[0], abs=1e-9)
        assert np.allclose(x[-1], y[0], atol=1e-9)
    assert np.allclose(cps[-1][-1], b[:2], atol=1e-9)
    for cp in cps:
        assert np.max(np.abs(_kappa(cp, np.linspace(0.0, 1.0, 4001)))) <= KMAX * (1 + 1e-9)
    # lengths by quadrature of the published control points: within 0.2 % of the free leg
    # (the grid design alone cost 2.4-3.0 % on these legs)
    g2_len = sum(_length(cp) for cp in cps)
    free_len = sum(_length(cp) for cp in free.path.control_points)
    assert g2_len == pytest.approx(g2.path.length, rel=1e-9)
    assert g2_len <= 1.002 * free_len


def test_a_join_at_q_is_g2_only_within_its_price():
    start, kappa_flown, q, goal = EVAL_REPLANS[0]
    made = {}
    for cost in (0.0, 0.001, 0.01, 1e9):
        r = replan(start, kappa_flown, [q], goal,
                   PlanningConfig(kappa_rate_max=RATE, g2_join_cost=cost))
        legs = r.plan.legs
        second = [i for i in range(len(legs)) if legs[i] == 1]
        free = replan(q, None, [], goal, PlanningConfig(kappa_rate_max=0)).path.length
        leg_length = sum(r.path.segments[i].length for i in second)
        jump_at_q = r.plan.curvature_jumps[second[0] - 1]
        made[cost] = abs(jump_at_q) <= 1e-9
        if made[cost]:                        # made G2: then within its price
            assert leg_length <= (1 + cost) * free * (1 + 1e-9)
        else:                                 # left G1: the free leg itself
            assert leg_length == pytest.approx(free, rel=1e-12)
    assert made[1e9] and not made[0.0]        # both happen on this replan


@settings(deadline=None, max_examples=25)
@given(k0=st.floats(-KMAX, KMAX), k1=st.floats(-KMAX, KMAX),
       heading=st.floats(-math.pi, math.pi))
def test_a_transition_matches_both_curvatures_within_both_bounds(k0, k1, heading):
    # a transition is for a change of curvature; between two nearly equal ones at the bound
    # (a PH quintic is not a circle) its interior may pass kappa_max and it is refused
    assume(abs(k1 - k0) >= 1e-3)
    tr = design_transition((10.0, -5.0, heading), k0, k1, KMAX, RATE)
    assert tr is not None
    cp = tr.curve.control_points
    a, b = _kappa_ends(cp)
    assert a == pytest.approx(k0, abs=1e-9) and b == pytest.approx(k1, abs=1e-9)
    assert _curvature_rate(cp) <= RATE * (1 + 1e-6)
    assert np.max(np.abs(_kappa(cp, np.linspace(0, 1, 2001)))) <= KMAX * (1 + 1e-9)
    # it ends where the linear curvature ramp it stands for ends (within a few cm)
    end = ramp_end((10.0, -5.0, heading), k0, k1, max(abs(k1 - k0) / (0.9 * RATE), 1.0))
    assert np.hypot(*(cp[-1] - end[:2])) < 1e-9


def test_ramp_end_against_a_dense_euler_integration():
    k0, k1, length = 0.004, -0.009, 14.0
    n = 200000
    s = (np.arange(n) + 0.5) * (length / n)
    th = 0.3 + k0 * s + (k1 - k0) * s ** 2 / (2 * length)
    x = 1.0 + np.sum(np.cos(th)) * length / n
    y = 2.0 + np.sum(np.sin(th)) * length / n
    end = ramp_end((1.0, 2.0, 0.3), k0, k1, length)
    assert end[0] == pytest.approx(x, abs=1e-8) and end[1] == pytest.approx(y, abs=1e-8)
    assert end[2] == pytest.approx(0.3 + 0.5 * (k0 + k1) * length, abs=1e-12)


@settings(deadline=None, max_examples=30)
@given(kf=st.floats(-KMAX, KMAX), bearing=st.floats(-0.6, 0.6), dist=st.floats(150.0, 400.0),
       turn=st.floats(-0.5, 0.5))
def test_replans_are_g2_wherever_they_say_so(kf, bearing, dist, turn):
    # a detection pose flying kf, Q ahead at a bearing, the goal beyond Q
    start = (0.0, 0.0, 0.0)
    q = (dist * math.cos(bearing), dist * math.sin(bearing), bearing + turn)
    goal = (q[0] + 500 * math.cos(q[2]), q[1] + 500 * math.sin(q[2]), q[2])
    r = replan(start, kf, [q], goal, PlanningConfig(kappa_rate_max=RATE))
    assume(r.ok)                   # some drawn S-turns are too sharp for kappa_max at all
    segments = r.path.control_points
    k_start = _kappa_ends(segments[0])[0]
    if r.g2:                       # what it says, checked independently
        assert k_start == pytest.approx(kf, abs=1e-9)
    else:                          # and a G1 start is reported with its true jump
        assert r.flown_curvature_jump == pytest.approx(k_start - kf, abs=1e-9)
    jumps = [_kappa_ends(b)[0] - _kappa_ends(a)[1] for a, b in zip(segments[:-1], segments[1:],
                                                                    strict=True)]
    assert np.allclose(jumps, r.plan.curvature_jumps, atol=1e-9)
    assert r.path.max_abs_curvature() <= KMAX * (1 + 1e-12)


def test_a_first_plan_from_straight_flight_starts_straight_when_asked():
    from ph_planner.replan import Planner
    start, goal = (0.0, 0.0, math.pi / 9), (200.0, 500.0, 17 * math.pi / 18)   # section 5
    free = Planner(PlanningConfig(), goal).plan(start, goal)
    g2 = Planner(PlanningConfig(), goal, start_curvature=0.0).plan(start, goal)
    assert abs(_kappa_ends(free.path.control_points[0])[0]) > 1e-3      # a jump at t = 0
    assert g2.ok and g2.plan.g2_start and g2.plan.g2_joins
    _check_g2_path(g2, 0.0)
    # one G2 quintic is kept where one exists (no transition): 697 m against 669 m here
    assert g2.path.length < 1.05 * free.path.length


@pytest.mark.parametrize('poses', [
    [(0.0, 0.0, 0.0), (400.0, 150.0, 0.6), (800.0, 0.0, -0.3)],
    [(0.0, 0.0, 0.0), (300.0, -200.0, -1.2)],
])
def test_bound_segment_rates_keeps_every_segment_within_the_roll_limited_rate(poses):
    from ph_planner.path import plan_path
    rate = 2.464e-4           # 0.616 rad/s^2 at 50 m/s (config/mission_paper_roll.yaml)
    free = plan_path(poses, KMAX, kappa_start=0.0, kappa_rate_max=rate, g2_joins=True)
    bounded = plan_path(poses, KMAX, kappa_start=0.0, kappa_rate_max=rate, g2_joins=True,
                        bound_segment_rates=True)
    dense_free = max(_curvature_rate(cp) for cp in free.path.control_points)
    dense = [_curvature_rate(cp) for cp in bounded.path.control_points]
    assert dense_free > 1.5 * rate                 # without it a main segment is too quick
    assert max(dense) <= rate * (1 + 1e-3)         # with it none is (dense, independent)
    assert bounded.max_curvature_rate == pytest.approx(max(dense), rel=1e-3)
    assert bounded.g2_start and bounded.g2_joins
    assert _kappa_ends(bounded.path.control_points[0])[0] == pytest.approx(0.0, abs=1e-9)
    for cp in bounded.path.control_points:
        assert np.max(np.abs(_kappa(cp, np.linspace(0.0, 1.0, 4001)))) <= KMAX * (1 + 1e-9)



def test_the_newton_solver_finds_a_known_root_and_gives_up_outside_its_box():
    from ph_planner.design import _newton_2d

    # x0^2 + x1 - 3 = 0, x0 - x1 + 1 = 0: roots (1, 2) and (-2, -1); from (1.5, 1.5) -> (1, 2)
    def r(x):
        return [x[0] ** 2 + x[1] - 3.0, x[0] - x[1] + 1.0]

    root = _newton_2d(r, 1.5, 1.0)
    assert root is not None and np.allclose(root, [1.0, 2.0], atol=1e-12)
    assert _newton_2d(r, 1.5, 0.1) is None                       # (1, 2) is outside the box
    assert _newton_2d(lambda x: [x[0] ** 2 + 1.0, x[1]], 0.0, 5.0) is None     # no root


@pytest.mark.parametrize('k0, k1', [(0.0, 0.009), (-0.008, 0.004), (0.0095, -0.0095),
                                    (0.002, 0.0035)])
def test_a_transition_is_the_root_the_bounded_least_squares_finds(k0, k1):
    """The Newton-first solve gives the transition scipy's bounded least squares gives."""
    from scipy.optimize import least_squares

    from ph_planner.design import end_curvature, start_curvature
    from ph_planner.quintic import ph_hermite

    start = (3.0, -4.0, 0.7)
    tr = design_transition(start, k0, k1, KMAX, RATE)
    assert tr is not None
    length = max(abs(k1 - k0) / (0.9 * RATE), 1.0)
    end = ramp_end(start, k0, k1, length)

    def residual(le):
        c = ph_hermite(start, end, math.exp(le[0]), math.exp(le[1]))
        return [(start_curvature(c) - k0) * length, (end_curvature(c) - k1) * length]

    g = math.log(length)
    sol = least_squares(residual, [g, g], xtol=1e-15, ftol=1e-15, gtol=1e-15,
                        bounds=([g - 2, g - 2], [g + 2, g + 2]))
    want = ph_hermite(start, end, math.exp(sol.x[0]), math.exp(sol.x[1])).control_points
    assert np.max(np.abs(tr.curve.control_points - want)) < 1e-6
