"""
Cooperative traffic predicted along its published path (intent, issue 13).

Two vehicles merging onto neighbouring lanes fly fleet-planned paths that stay apart, while the
straight lines along their current courses cross: predicted in a straight line each sees the
other in conflict, turns, and (measured in ``uav-eval --fleet``) they re-converge and meet.
Predicted along the other's path, there is no conflict to avoid.
"""

import math

from hypothesis import given, note, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from ph_planner.fleet import Vehicle, plan_fleet
from ph_planner.path import plan_path
from ph_planner.safety import paths_clearance
from uav_common.obstacles import TRAFFIC_ID_BASE
from vo_avoider.avoider import INTENT_OFFSET_MAX, Avoider, ObstacleSet, Status, UavState
from vo_avoider.config import AvoiderConfig

SPEED = 40.0
R_S = 5.0
KAPPA = 0.01


def _dense_min(path_a, va, sa, path_b, vb, sb, horizon, n=8001):
    """Return min |r_a - r_b| over the common flight (exact evaluation, dense time grid)."""
    t_end = min((path_a.length - sa) / va, (path_b.length - sb) / vb, horizon)
    t = np.linspace(0.0, t_end, n)
    xa, ya, _, _ = path_a.evaluate(sa + va * t)
    xb, yb, _, _ = path_b.evaluate(sb + vb * t)
    d = np.hypot(xa - xb, ya - yb)
    # between dense nodes the distance changes by at most (va + vb) dt / 2 below the nodes
    return float(d.min()), (va + vb) * (t[1] - t[0]) / 2.0


angle = st.floats(-math.pi, math.pi)
turn = st.floats(-0.5, 0.5)
# a path: start near the origin, goal 400-800 m away in any direction, start and goal
# headings within 0.5 rad of that bearing (one quintic within kappa_max: 6 tan(0.5) / 400 m
# is 0.0082 1/m for the S-shaped extreme; curved, not a loop)
route = st.tuples(st.floats(-150, 150), st.floats(-150, 150), angle, st.floats(400, 800),
                  turn, turn)


def _route_path(r):
    x, y, bearing, d, h0, h1 = r
    return plan_path([(x, y, bearing + h0),
                      (x + d * math.cos(bearing), y + d * math.sin(bearing), bearing + h1)],
                     KAPPA).path


@settings(max_examples=25, deadline=None)
@given(route, route, st.floats(20.0, 60.0), st.floats(20.0, 60.0), st.floats(0.0, 0.5),
       st.floats(0.0, 0.5), st.floats(5.0, 40.0))
def test_paths_clearance_is_a_tight_lower_bound(ra, rb, va, vb, fa, fb, horizon):
    pa, pb = _route_path(ra), _route_path(rb)
    sa, sb = fa * pa.length, fb * pb.length
    radius = 2 * R_S
    got = paths_clearance(pa, va, sa, pb, vb, sb, radius, horizon=horizon)
    dense, slack = _dense_min(pa, va, sa, pb, vb, sb, horizon)
    note(f'bound {got.clearance:.4f}, dense {dense - radius:.4f}, error {got.error:.4f}')
    # never above the exact minimum, and below it by no more than its own error bound
    assert got.clearance <= dense - radius + slack + 1e-9
    assert got.clearance >= dense - radius - 2.0 * got.error - slack - 1e-6
    # where it puts the closest approach is a closest approach (within the same bounds)
    xa, ya, _, _ = pa.evaluate(min(sa + va * got.time, pa.length))
    xb, yb, _, _ = pb.evaluate(min(sb + vb * got.time, pb.length))
    assert math.hypot(xa - xb, ya - yb) - radius <= got.clearance + 2.0 * got.error + 1e-6


def test_paths_clearance_of_a_head_on_pair_is_the_closed_form():
    # two straight paths on parallel lines 30 m apart, head-on at 40 and 30 m/s, 1000 m apart:
    # the closest approach is 30 m at t = 1000 / 70 s (straight lines: no curvature error)
    pa = plan_path([(0.0, 0.0, 0.0), (2000.0, 0.0, 0.0)], KAPPA).path
    pb = plan_path([(1000.0, 30.0, math.pi), (-1000.0, 30.0, math.pi)], KAPPA).path
    got = paths_clearance(pa, 40.0, 0.0, pb, 30.0, 0.0, 10.0, dt=0.3)
    assert got.error == pytest.approx(0.0, abs=1e-9)
    assert got.clearance == pytest.approx(20.0, abs=1e-6)
    assert got.time == pytest.approx(1000.0 / 70.0, abs=1e-3)
    # the horizon ends before they meet: the clearance is the distance then
    early = paths_clearance(pa, 40.0, 0.0, pb, 30.0, 0.0, 10.0, horizon=10.0)
    assert early.clearance == pytest.approx(math.hypot(300.0, 30.0) - 10.0, abs=1e-6)


def _merging_pair():
    """Two vehicles merging onto lanes 30 m apart (uav_eval.fleet 'merging'), fleet planned."""
    radius = 500.0
    vehicles = []
    for i, a in enumerate((math.pi - math.pi / 3, math.pi + math.pi / 3)):
        vehicles.append(Vehicle(f'uav{i + 1}', (radius * math.cos(a), radius * math.sin(a),
                                                math.remainder(a + math.pi, 2 * math.pi)),
                                (600.0, (0.5 - i) * 30.0, 0.0), SPEED))
    plan = plan_fleet(vehicles, KAPPA, R_S, margin=6.0)
    assert plan.separated
    return plan.paths


def _fly(intent_on, shift=0.0):
    """Vehicle 1's avoider while both fly their plans; shift moves vehicle 2 off its path."""
    mine, other = _merging_pair()
    av = Avoider(AvoiderConfig(detection_range=600.0, safety_radius=R_S, kappa_max=KAPPA,
                               cruise_speed=SPEED, traffic_intent=intent_on))
    statuses, clearances = [], []
    dt = 0.1
    for k in range(int(min(mine.length, other.length) / SPEED / dt)):
        t = k * dt
        x, y, h, kappa = mine.evaluate(SPEED * t)
        ox, oy, oh, _ = other.evaluate(SPEED * t)
        ox, oy = ox - shift * math.sin(oh), oy + shift * math.cos(oh)
        traffic = ObstacleSet([TRAFFIC_ID_BASE + 1], [[ox, oy]],
                              [[SPEED * math.cos(oh), SPEED * math.sin(oh)]], [R_S])
        out = av.step(UavState(t, float(x), float(y), float(h), SPEED, float(kappa)), traffic,
                      mine, intent={TRAFFIC_ID_BASE + 1: other})
        if out.interrupt is not None:
            statuses.append(out.status)
            break
        statuses.append(out.status)
        clearances.append(out.clearance)
    return statuses, clearances


def test_merging_on_planned_paths_is_no_conflict_along_the_intent():
    line, _ = _fly(False)
    # the straight-line prediction alerts and turns away from a plan that was separated ...
    assert Status.CONFLICT in line and line[-1] is Status.AVOIDING
    along, clear = _fly(True)
    # ... the prediction along the other's path does not (and the clearance it sees is the
    # fleet plan's: 2 R_s + 6 m margin between centres, less the 5 m clearance margin's room)
    assert Status.CONFLICT not in along and Status.AVOIDING not in along
    assert min(clear) >= 0.0


def test_traffic_off_its_path_is_predicted_in_a_straight_line():
    # 2 x INTENT_OFFSET_MAX off its path: the intent is not trusted, the line decides
    assert _fly(True, shift=2 * INTENT_OFFSET_MAX) == _fly(False, shift=2 * INTENT_OFFSET_MAX)


def test_intent_is_a_documented_parameter_on_by_default():
    assert AvoiderConfig().traffic_intent is True


@settings(max_examples=30, deadline=None)
@given(route, st.floats(0.0, 1.0), st.floats(-20.0, 20.0), st.floats(-0.9, 0.9))
def test_a_warm_started_projection_is_the_projection(r, f, offset, guess):
    # the point at ``offset`` [m] beside arc f L: Newton from a guess within 0.9 m of the
    # answer gives the table-and-Newton answer (the one the avoider's hint would give)
    path = _route_path(r)
    s_true = f * path.length
    x, y, h, _ = path.evaluate(s_true)
    q = (float(x - offset * math.sin(h)), float(y + offset * math.cos(h)))
    cold = path.project(q)
    warm = path.project(q, s_hint=cold, window=20.0, start=cold + guess)
    assert abs(warm - cold) <= 1e-8
    # and a guess that is no guess (past the end) still finds it, through the table
    assert abs(path.project(q, start=path.length + 100.0) - cold) <= 1e-8


def test_the_kept_pair_clearance_never_exceeds_a_fresh_one():
    # the merging pair, flown with speed jitter and along-track error: at every step the
    # avoider's kept value (less its deduction) is at most the fresh lower bound of that step
    mine, other = _merging_pair()
    av = Avoider(AvoiderConfig(detection_range=600.0, safety_radius=R_S, kappa_max=KAPPA,
                               cruise_speed=SPEED))
    rng = np.random.default_rng(3)
    s_a = s_b = 0.0
    kept, fresh, loss = 0, 0, []
    dt = 0.02
    for k in range(int(0.8 * min(mine.length, other.length) / SPEED / dt)):
        t = k * dt
        va, vb = SPEED + rng.normal(0, 0.002), SPEED + rng.normal(0, 0.002)
        s_a += va * dt + rng.normal(0, 0.002)
        s_b += vb * dt + rng.normal(0, 0.002)
        lookahead = 30.0
        got = av._intent_clearance(7, t, mine, va, s_a, other, vb, s_b, 2 * R_S, lookahead)
        want = paths_clearance(mine, va, s_a, other, vb, s_b, 2 * R_S, horizon=lookahead)
        assert got <= want.clearance + 1e-9, (t, got, want.clearance)
        if av._intent_cache[7][2] == t:         # computed on this step
            fresh += 1
        else:
            kept += 1
            loss.append(want.clearance - got)
    # kept most of the time, and not much more pessimistic than a fresh call
    assert kept > 5 * fresh, (kept, fresh)
    assert float(np.median(loss)) <= 0.5, float(np.median(loss))


@pytest.mark.parametrize('case', ['crossing_with_drift', 'path_end_moves_later'])
def test_the_kept_pair_clearance_holds_where_drift_and_path_ends_matter(case):
    """
    Straight paths whose clearance depends on where each vehicle is along its path.

    crossing_with_drift: B crosses 20 m behind A, and flies 1.5 % faster than it reports, so
    it is ahead of every kept prediction (the drift term). path_end_moves_later: A's path ends
    while B comes head-on, and A is 1.5 % slower than it reports, so A's path end, where the
    window ends, moves later (the term for the part of the window beyond the kept one).
    """
    if case == 'crossing_with_drift':
        mine = plan_path([(0.0, 0.0, 0.0), (2000.0, 0.0, 0.0)], KAPPA).path
        other = plan_path([(600.0, -620.0, math.pi / 2), (600.0, 1400.0, math.pi / 2)],
                          KAPPA).path
        rate_a, rate_b, v_b = 1.0, 1.015, SPEED
    else:
        # B at twice A's speed: what it closes in the later part outweighs A's own drift
        mine = plan_path([(0.0, 0.0, 0.0), (600.0, 0.0, 0.0)], KAPPA).path
        other = plan_path([(2000.0, 12.0, math.pi), (-700.0, 12.0, math.pi)], KAPPA).path
        rate_a, rate_b, v_b = 0.985, 1.0, 2 * SPEED
    av = Avoider(AvoiderConfig(detection_range=600.0, safety_radius=R_S, kappa_max=KAPPA,
                               cruise_speed=SPEED))
    s_a = s_b = 0.0
    dt, kept = 0.02, 0
    for k in range(int(14.0 / dt)):
        t = k * dt
        got = av._intent_clearance(7, t, mine, SPEED, s_a, other, v_b, s_b, 2 * R_S, 30.0)
        want = paths_clearance(mine, SPEED, s_a, other, v_b, s_b, 2 * R_S, horizon=30.0)
        assert got <= want.clearance + 1e-9, (t, got, want.clearance)
        kept += av._intent_cache[7][2] < t
        s_a += rate_a * SPEED * dt
        s_b += rate_b * v_b * dt
    assert kept > 200
