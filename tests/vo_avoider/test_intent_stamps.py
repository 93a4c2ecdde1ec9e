"""
vo_avoider.intent: the stamped plans of traffic, and the path a decision predicts along.

The rule under test (issue 13, intent over DDS): a path stamped S is the intent of decisions
on odometry stamped after S; before any is that old, the earliest stamped. It must give the
batch evaluation's order (a replan on step k is seen from step k + 1) whatever order the plans
and the odometry arrive in. Each plan carries its own stamp (``planned_path/ph`` is a stamped
nav_msgs/Path), so nothing is paired.
"""

import itertools

import numpy as np
import pytest

from vo_avoider.intent import KEEP, TrafficPaths

MS = 1_000_000   # [ns]


def _plan(x0, y0, x1=500.0, y1=0.0, n=2):
    """Control points of n straight segments from (x0, y0) to (x1, y1)."""
    pts = np.linspace([x0, y0], [x1, y1], 5 * n + 1)
    return np.stack([pts[5 * i:5 * i + 6] for i in range(n)])


def test_a_path_stamped_s_is_the_intent_after_s_only():
    traffic = TrafficPaths([7], lambda cp: cp)
    first, replan = _plan(0.0, 0.0), _plan(100.0, 5.0)
    assert traffic.add(7, 0, first) == (0, first)
    assert traffic.intent_at(0)[7] is first            # step 0: the first plan
    traffic.add(7, 200 * MS, replan)                   # an interrupt on the step at 0.2 s
    assert traffic.intent_at(200 * MS)[7] is first     # that step itself: the old one
    assert traffic.intent_at(220 * MS)[7] is replan    # the next step on: the new one
    assert traffic.intent_at(10 * MS)[7] is first


@pytest.mark.parametrize('order', list(itertools.permutations(range(4))))
def test_every_arrival_order_gives_the_same_answer(order):
    traffic = TrafficPaths([1, 2], lambda cp: cp)
    a0, a1, b0, b1 = _plan(0.0, 0.0), _plan(9.0, 0.0), _plan(0.0, 300.0), _plan(9.0, 300.0)
    plans = [(1, 0, a0), (1, 100 * MS, a1), (2, 0, b0), (2, 40 * MS, b1)]
    for i in order:
        traffic.add(*plans[i])
    assert traffic.intent_at(0) == {1: a0, 2: b0}
    assert traffic.intent_at(60 * MS) == {1: a0, 2: b1}
    assert traffic.intent_at(120 * MS) == {1: a1, 2: b1}


def test_two_plans_with_one_stamp_the_later_arrival_wins():
    """A replan on step 0 carries the first plan's stamp: the later arrival is the newer."""
    traffic = TrafficPaths([4], lambda cp: cp)
    first, replan = _plan(0.0, 0.0, 500.0, 0.0), _plan(0.0, 0.0, 500.0, 0.0, n=3)
    traffic.add(4, 0, first)
    traffic.add(4, 0, replan)
    assert traffic.intent_at(20 * MS)[4] is replan
    assert traffic.intent_at(0)[4] is first            # none older: the earliest stamped


def test_only_a_few_paths_are_kept_and_a_vehicle_without_one_is_left_out():
    traffic = TrafficPaths([5, 6], lambda cp: cp)
    plans = [_plan(float(k), 0.0) for k in range(KEEP + 3)]
    for k, cp in enumerate(plans):
        traffic.add(5, k * 20 * MS, cp)
    assert 6 not in traffic.intent_at(10**12)
    assert traffic.intent_at(10**12)[5] is plans[-1]
    # older than every path kept: the earliest of them
    assert traffic.intent_at(0)[5] is plans[-KEEP]


@pytest.mark.parametrize('bad', [np.zeros((0, 6, 2)), np.zeros((2, 5, 2)),
                                 np.full((1, 6, 2), np.nan)])
def test_malformed_segments_are_refused_with_their_shape(bad):
    traffic = TrafficPaths([1], lambda cp: cp)
    with pytest.raises(ValueError, match='control points of shape'):
        traffic.add(1, 0, bad)
    assert traffic.intent_at(10**12) == {}


def test_a_plan_the_builder_refuses_is_not_kept():
    def build(cp):
        raise ValueError('not a PH path')
    traffic = TrafficPaths([1], build)
    with pytest.raises(ValueError, match='not a PH path'):
        traffic.add(1, 0, _plan(0.0, 0.0))
    assert traffic.intent_at(10**12) == {}
