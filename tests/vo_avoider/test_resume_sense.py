"""
The turn sense carried over a respawn (``resume_sense``, issue 14: respawn that resumes).

uav-mission passes the dead avoider's last ``turn_sense`` to the new one; the bands decision
then keeps that sense where it has a verified manoeuvre, as the old node would have.
"""

import pytest

from ph_planner.path import plan_path
from uav_bringup.orchestrator import avoider_sense
from vo_avoider.avoider import Avoider, ObstacleSet, Status, UavState
from vo_avoider.config import AvoiderConfig

SPEED = 40.0


def _first_turn(resume_sense, side=1):
    """First turn sense against an obstacle crossing from ``side``, starting with a sense."""
    goal = (600.0, 0.0, 0.0)
    path = plan_path([(-300.0, 0.0, 0.0), goal], 0.01).path
    av = Avoider(AvoiderConfig(detection_range=900.0, traffic_rule='none',
                               resume_sense=resume_sense))
    assert av.sense == resume_sense
    other = ObstacleSet([7], [[0.0, -side * 300.0]], [[0.0, side * SPEED]], [5.0])
    for k in range(20):
        t = 0.02 * k
        out = av.step(UavState(t, -300.0 + SPEED * t, 0.0, 0.0, SPEED), other.at(t), path)
        if out.interrupt is not None:
            assert out.status is Status.AVOIDING, out.message
            return out.interrupt.sense
    raise AssertionError(f'no interrupt: {out.message}')


@pytest.mark.parametrize('side', [1, -1])
def test_a_resumed_sense_is_kept_where_it_has_a_verified_manoeuvre(side):
    free = _first_turn(0, side)               # what a fresh avoider picks by geometry alone
    assert _first_turn(free, side) == free
    assert _first_turn(-free, side) == -free  # the other sense also avoids this crossing


def test_the_status_value_is_read_leniently():
    assert [avoider_sense({'turn_sense': v}) for v in ('1', '-1', '0', '2', 'x', '')] == \
        [1, -1, 0, 0, 0, 0]
    assert avoider_sense(None) == 0 and avoider_sense({}) == 0


def test_resume_sense_is_range_checked():
    with pytest.raises(ValueError, match='resume_sense'):
        AvoiderConfig(resume_sense=2)
