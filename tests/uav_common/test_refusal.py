"""convert_ros.refusal: the one rule that keeps a stranger's message out of a lockstep stream."""

from nav_msgs.msg import Odometry, Path
import numpy as np

from uav_common.convert_ros import path_message, refusal, seconds_to_stamp


def _path(n, frame='map', t=1.0):
    return path_message(np.zeros((n, 3)), seconds_to_stamp(t), frame)


def test_the_stack_s_own_messages_are_taken():
    assert refusal(_path(5), min_poses=2) == ''
    assert refusal(_path(5), min_poses=2, frame='map') == ''
    odom = Odometry()
    odom.header.frame_id = 'map'
    assert refusal(odom, frame='map') == ''
    assert refusal(_path(5, t=2.0), last_ns=2_000_000_000) == ''   # an equal stamp is next


def test_a_stranger_s_message_is_refused_with_its_reason():
    assert refusal(Path(), min_poses=2) == '0 poses (at least 2 expected)'  # uav-topic '{}'
    assert refusal(Path(), frame='map') == 'no frame_id'
    assert refusal(Odometry(), frame='map') == 'no frame_id'
    assert refusal(_path(1), min_poses=2) == '1 poses (at least 2 expected)'
    assert refusal(_path(5, 'odom'), frame='map') == "frame 'odom' is not 'map'"
    assert 'older than the last one taken' in refusal(_path(5, t=1.0), last_ns=1_500_000_000)
