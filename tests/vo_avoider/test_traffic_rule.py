"""
Who gives way between two vehicles of a fleet: the traffic rule of the bands decision.

A crossing pair is mirror-symmetric: without a convention each vehicle's best turn is the
mirror of the other's, so both turn towards the other's tail and meet again (measured over DDS
before the rule: a collision, docs/uav_bringup.md). With ``traffic_rule: right`` both turn
right, whichever side the other comes from. The turn sense a respawned avoider resumes with
(``resume_sense``) is tested here too, on the same crossing.
"""

import pytest

from ph_planner.path import plan_path
from uav_common.obstacles import TRAFFIC_ID_BASE
from vo_avoider.avoider import Avoider, ObstacleSet, Status, UavState
from vo_avoider.config import AvoiderConfig

SPEED = 40.0
R_S = 5.0


def _first_turn(obstacle_id, side, rule, resume_sense=0):
    """
    Return the first turn sense against a vehicle crossing from ``side`` (+1: left).

    ``resume_sense``: the turn sense the avoider starts with (a respawned node's).
    """
    goal = (600.0, 0.0, 0.0)
    path = plan_path([(-300.0, 0.0, 0.0), goal], 0.01).path
    av = Avoider(AvoiderConfig(detection_range=900.0, traffic_rule=rule,
                               resume_sense=resume_sense))
    assert av.sense == resume_sense
    # the other vehicle crosses the route at right angles and meets us at (0, 0) at t = 7.5 s
    other = ObstacleSet([obstacle_id], [[0.0, -side * 300.0]], [[0.0, side * SPEED]], [R_S])
    for k in range(20):
        t = 0.02 * k
        out = av.step(UavState(t, -300.0 + SPEED * t, 0.0, 0.0, SPEED), other.at(t), path)
        if out.interrupt is not None:
            assert out.status is Status.AVOIDING, out.message
            return out.interrupt.sense
    raise AssertionError(f'no interrupt: {out.message}')


@pytest.mark.parametrize('side', [1, -1])
def test_both_vehicles_of_a_crossing_pair_turn_right(side):
    assert _first_turn(TRAFFIC_ID_BASE + 1, side, 'right') == -1


def test_without_the_rule_the_choice_is_the_mirror_image():
    # the same geometry seen by the other vehicle of the pair is its mirror image: a rule that
    # decides by geometry alone answers with opposite senses, i.e. into each other
    senses = {side: _first_turn(TRAFFIC_ID_BASE + 1, side, 'none') for side in (1, -1)}
    assert senses[1] == -senses[-1]


def test_the_rule_leaves_non_cooperative_obstacles_alone():
    for side in (1, -1):
        assert _first_turn(7, side, 'right') == _first_turn(7, side, 'none')


def test_the_rule_is_a_documented_parameter():
    with pytest.raises(ValueError, match='traffic_rule'):
        AvoiderConfig(traffic_rule='left')
    assert AvoiderConfig().traffic_rule == 'right'


@pytest.mark.parametrize('side', [1, -1])
def test_a_resumed_sense_is_kept_where_it_has_a_verified_manoeuvre(side):
    """
    The turn sense carried over a respawn (``resume_sense``, issue 14: respawn that resumes).

    uav-mission passes the dead avoider's last ``turn_sense`` to the new one; the bands
    decision then keeps that sense where it has a verified manoeuvre, as the old node would.
    """
    free = _first_turn(7, side, 'none')          # what a fresh avoider picks by geometry alone
    assert _first_turn(7, side, 'none', free) == free
    assert _first_turn(7, side, 'none', -free) == -free     # the other sense avoids it too


def test_the_resumed_sense_is_read_leniently_and_range_checked():
    from uav_bringup.orchestrator import avoider_sense

    assert [avoider_sense({'turn_sense': v}) for v in ('1', '-1', '0', '2', 'x', '')] == \
        [1, -1, 0, 0, 0, 0]
    assert avoider_sense(None) == 0 and avoider_sense({}) == 0
    with pytest.raises(ValueError, match='resume_sense'):
        AvoiderConfig(resume_sense=2)
