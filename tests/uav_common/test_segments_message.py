"""planned_path/ph: PH control points as a stamped nav_msgs/Path, exact both ways."""

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from uav_common.convert_ros import msg_to_segments, seconds_to_stamp, segments_to_msg


def test_round_trip_is_bit_exact_and_carries_the_header():
    rng = np.random.default_rng(3)
    cp = rng.normal(scale=1e3, size=(4, 6, 2))
    cp[0, 0] = (1e-300, -0.1)
    stamp = seconds_to_stamp(5.16)
    msg = segments_to_msg(cp, stamp, 'map')
    assert msg.header.stamp == stamp and msg.header.frame_id == 'map'
    assert len(msg.poses) == 24 and all(p.header == msg.header for p in msg.poses)
    # pose 6 k + j is P_j of segment k
    assert (msg.poses[6 * 2 + 3].pose.position.x, msg.poses[6 * 2 + 3].pose.position.y) == \
        tuple(cp[2, 3])
    np.testing.assert_array_equal(msg_to_segments(msg), cp)


def test_a_bag_of_the_earlier_float64multiarray_form_still_reads():
    cp = np.arange(24.0).reshape(2, 6, 2)
    old = Float64MultiArray()
    old.layout.dim = [MultiArrayDimension(label='segments', size=2, stride=24),
                      MultiArrayDimension(label='control_points', size=6, stride=12),
                      MultiArrayDimension(label='xy', size=2, stride=2)]
    old.data = cp.ravel().tolist()
    np.testing.assert_array_equal(msg_to_segments(old), cp)


@pytest.mark.parametrize('n', [0, 5, 7, 13])
def test_not_six_points_per_segment_is_refused_naming_the_count(n):
    msg = segments_to_msg(np.zeros((3, 6, 2)))
    msg.poses = msg.poses[:n]
    with pytest.raises(ValueError, match=f'{n} poses'):
        msg_to_segments(msg)


def test_non_finite_points_and_bad_shapes_are_refused():
    msg = segments_to_msg(np.zeros((1, 6, 2)))
    msg.poses[4].pose.position.y = float('nan')
    with pytest.raises(ValueError, match='finite'):
        msg_to_segments(msg)
    with pytest.raises(ValueError, match=r'\(n, 6, 2\)'):
        segments_to_msg(np.zeros((2, 5, 2)))
