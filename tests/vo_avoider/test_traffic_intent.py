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
turn = st.floats(-1.0, 1.0)
# a path: start near the origin, goal 300-800 m away in any direction, start and goal
# headings within 1 rad of that bearing (one quintic within kappa_max: curved, not a loop)
route = st.tuples(st.floats(-150, 150), st.floats(-150, 150), angle, st.floats(300, 800),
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
                               speed=SPEED, traffic_intent=intent_on))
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
