"""
vo_avoider.intent: the two halves of each plan paired, and the path a decision predicts along.

The rule under test (issue 13, intent over DDS): a path stamped S is the intent of decisions
on odometry stamped after S; before any is that old, the earliest stamped. It must give the
batch evaluation's order (a replan on step k is seen from step k + 1) whatever order the two
halves and the odometry arrive in.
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


def _halves(traffic, oid, stamp_ns, cp):
    return [lambda: traffic.add_stamp(oid, stamp_ns, cp[0, 0], cp[-1, 5]),
            lambda: traffic.add_segments(oid, cp)]


def test_a_path_stamped_s_is_the_intent_after_s_only():
    traffic = TrafficPaths([7], lambda cp: cp)
    first, replan = _plan(0.0, 0.0), _plan(100.0, 5.0)
    for add in _halves(traffic, 7, 0, first):
        add()
    assert traffic.intent_at(0)[7] is first            # step 0: the first plan
    for add in _halves(traffic, 7, 200 * MS, replan):  # an interrupt on the step at 0.2 s
        add()
    assert traffic.intent_at(200 * MS)[7] is first     # that step itself: the old one
    assert traffic.intent_at(220 * MS)[7] is replan    # the next step on: the new one
    assert traffic.intent_at(10 * MS)[7] is first


@pytest.mark.parametrize('order', list(itertools.permutations(range(4))))
def test_every_arrival_order_of_the_halves_gives_the_same_answer(order):
    traffic = TrafficPaths([1, 2], lambda cp: cp)
    a, b = _plan(0.0, 0.0), _plan(0.0, 300.0)
    steps = _halves(traffic, 1, 0, a) + _halves(traffic, 2, 40 * MS, b)
    paired = [steps[i]() for i in order]
    assert sum(p is not None for p in paired) == 2     # each plan acknowledged once
    got = traffic.intent_at(60 * MS)
    assert got[1] is a and got[2] is b
    assert set(traffic.intent_at(40 * MS)) == {1, 2}   # b is 1's... and 2's earliest


def test_a_reader_that_joined_between_the_halves_pairs_the_next_plans_right():
    """It holds an older plan's exact half without its stamped half: that one is dropped."""
    traffic = TrafficPaths([3], lambda cp: cp)
    old, new, later = _plan(0.0, 0.0), _plan(50.0, 1.0), _plan(80.0, 2.0)
    assert traffic.add_segments(3, old) is None          # latched: the old plan's exact half
    assert traffic.add_stamp(3, 100 * MS, new[0, 0], new[-1, 5]) is None
    stamp, path = traffic.add_segments(3, new)
    assert stamp == 100 * MS and path is new
    for add in _halves(traffic, 3, 300 * MS, later):
        add()
    assert traffic.intent_at(320 * MS)[3] is later
    assert traffic.intent_at(120 * MS)[3] is new


def test_a_lone_half_on_each_side_does_not_block_the_plan_after_them():
    traffic = TrafficPaths([3], lambda cp: cp)
    lone_a, lone_b, plan = _plan(1.0, 0.0), _plan(2.0, 0.0), _plan(3.0, 0.0)
    traffic.add_stamp(3, 20 * MS, lone_a[0, 0], lone_a[-1, 5])
    traffic.add_segments(3, lone_b)
    traffic.add_stamp(3, 40 * MS, plan[0, 0], plan[-1, 5])
    stamp, path = traffic.add_segments(3, plan)
    assert (stamp, path) == (40 * MS, plan)
    assert traffic.intent_at(10**12)[3] is plan and len(traffic._held[3]) == 1


def test_two_plans_from_the_same_start_are_paired_in_order():
    """A replan on step 0 starts where the first plan starts: order, not position, pairs."""
    traffic = TrafficPaths([4], lambda cp: cp)
    first, replan = _plan(0.0, 0.0, 500.0, 0.0), _plan(0.0, 0.0, 500.0, 0.0, n=3)
    traffic.add_stamp(4, 0, first[0, 0], first[-1, 5])
    traffic.add_stamp(4, 0, replan[0, 0], replan[-1, 5])
    assert traffic.add_segments(4, first)[1] is first
    assert traffic.add_segments(4, replan)[1] is replan
    assert traffic.intent_at(20 * MS)[4] is replan      # one stamp: the later arrival


def test_only_a_few_paths_are_kept_and_a_vehicle_without_one_is_left_out():
    traffic = TrafficPaths([5, 6], lambda cp: cp)
    plans = [_plan(float(k), 0.0) for k in range(KEEP + 3)]
    for k, cp in enumerate(plans):
        for add in _halves(traffic, 5, k * 20 * MS, cp):
            add()
    assert len(traffic._held[5]) == KEEP
    assert 6 not in traffic.intent_at(10**12)
    assert traffic.intent_at(10**12)[5] is plans[-1]
    # older than every path kept: the earliest of them
    assert traffic.intent_at(0)[5] is plans[-KEEP]


@pytest.mark.parametrize('bad', [np.zeros((0, 6, 2)), np.zeros((2, 5, 2)),
                                 np.full((1, 6, 2), np.nan)])
def test_malformed_segments_are_refused_with_their_shape(bad):
    traffic = TrafficPaths([1], lambda cp: cp)
    with pytest.raises(ValueError, match='control points of shape'):
        traffic.add_segments(1, bad)
