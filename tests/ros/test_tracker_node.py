"""backstep_tracker node over real DDS: odometry in -> commands at the rate; stale -> safe."""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray

from uav_common import convert_ros, topics
from uav_common.qos_ros import COMMAND_QOS, LATCHED_QOS, STATE_QOS, STATUS_QOS

pytestmark = pytest.mark.ros

RADIUS = 300.0


def _circle_path_msg(stamp):
    a = np.linspace(0.0, 1.5 * math.pi, 1500)
    samples = np.column_stack([RADIUS * np.cos(a), RADIUS * np.sin(a), a + 0.5 * math.pi])
    return convert_ros.path_message(samples, stamp)


def _odom(x, y, yaw, speed, stamp):
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = 'map'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
    msg.pose.pose.orientation = convert_ros.yaw_to_quaternion(yaw)
    msg.twist.twist.linear.x = float(speed)
    return msg


def _setup(probe):
    node = probe.node
    cmds, status, errors = [], [], []
    node.create_subscription(TwistStamped, topics.CMD,
                             lambda m: cmds.append((time.monotonic(), m)), COMMAND_QOS)
    node.create_subscription(DiagnosticArray, topics.TRACKER_STATUS, status.append, STATUS_QOS)
    node.create_subscription(Float64MultiArray, topics.TRACKING_ERROR, errors.append,
                             STATUS_QOS)
    path_pub = node.create_publisher(convert_ros.Path, topics.PLANNED_PATH, LATCHED_QOS)
    odom_pub = node.create_publisher(Odometry, topics.ODOM, STATE_QOS)
    path_pub.publish(_circle_path_msg(node.get_clock().now().to_msg()))
    return cmds, status, errors, odom_pub


def _wait_for_tracker(probe, odom_pub, cmds):
    def ping():
        odom_pub.publish(_odom(RADIUS, 0.0, 0.5 * math.pi, 50.0,
                               probe.node.get_clock().now().to_msg()))
        return bool(cmds)
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and not ping():
        probe.spin_for(0.1)
    assert cmds, 'no command from the tracker'


def test_commands_at_rate_then_safe_command_when_odometry_stops(start_node, probe):
    start_node('backstep_tracker_node', '--ros-args', '-p', 'command_on_odom:=false',
               '-p', 'rate:=50.0', '-p', 'odom_timeout:=0.3')
    cmds, status, errors, odom_pub = _setup(probe)
    _wait_for_tracker(probe, odom_pub, cmds)
    # odometry at 20 Hz on the circle; the timer must still publish at 50 Hz
    cmds.clear()
    t0 = time.monotonic()
    sent = []
    while time.monotonic() - t0 < 2.0:  # fly the circle at 50 m/s
        a = 50.0 * (time.monotonic() - t0) / RADIUS
        odom_pub.publish(_odom(RADIUS * math.cos(a), RADIUS * math.sin(a), a + 0.5 * math.pi,
                               50.0, probe.node.get_clock().now().to_msg()))
        sent.append(time.monotonic())
        probe.spin_for(0.05)
    window = [c for c in cmds if c[0] >= t0 + 0.5]
    # timer-driven, not odometry-driven: more commands than odometry messages in the same
    # window (a count, not a rate: no wall-clock threshold on a shared machine)
    assert len(window) > sum(1 for t in sent if t >= t0 + 0.5)
    assert all(math.isfinite(m.twist.angular.z) for _, m in cmds)
    assert any(abs(m.twist.angular.z - 50.0 / RADIUS) < 0.05 for _, m in window)
    assert errors and convert_ros.msg_to_record(errors[-1]).keys() >= {'y_e', 'omega'}
    # stop odometry: safe command (zero yaw rate at cruise speed) and a warning
    cmds.clear()
    assert probe.spin_until(lambda: any(m.twist.angular.z == 0.0 for _, m in cmds), 10.0)
    safe = [m for _, m in cmds if m.twist.angular.z == 0.0][-1]
    assert safe.twist.linear.x == 50.0
    assert probe.spin_until(lambda: any(
        s.status and 'odometry' in s.status[0].message for s in status), 10.0)


def test_command_on_every_odometry_message_with_its_stamp(start_node, probe):
    start_node('backstep_tracker_node', '--ros-args', '-p', 'law:=lsp')
    cmds, status, errors, odom_pub = _setup(probe)
    _wait_for_tracker(probe, odom_pub, cmds)
    cmds.clear()
    stamps = []
    for k in range(20):
        stamp = convert_ros.seconds_to_stamp(1000.0 + 0.02 * k)
        stamps.append((stamp.sec, stamp.nanosec))
        odom_pub.publish(_odom(RADIUS, 0.0, 0.5 * math.pi, 50.0, stamp))
        n = len(cmds)
        assert probe.spin_until(lambda n=n: len(cmds) > n, 10.0)

    def all_answered():
        return set(stamps) <= {(m.header.stamp.sec, m.header.stamp.nanosec) for _, m in cmds}
    assert probe.spin_until(all_answered, 10.0)


def test_path_source_ph_flies_only_the_exact_segments(start_node, probe):
    """
    ``path_source: ph``: a planned_path alone is never flown (it only stamps the segments).

    With 'auto' the tracker follows the circle polyline as soon as it arrives (the tests above);
    here it gives the safe command (zero yaw rate) until the segments come, then follows them
    and acknowledges the path with the segments' own stamp (they carry their plan's header).
    """
    from std_msgs.msg import Header

    from ph_planner.path import plan_path
    from uav_common.convert_ros import segments_to_msg
    start_node('backstep_tracker_node', '--ros-args', '-p', 'path_source:=ph')
    node = probe.node
    acks = []
    node.create_subscription(Header, topics.TRACKER_STEP, acks.append, LATCHED_QOS)
    cmds, status, _errors, odom_pub = _setup(probe)
    _wait_for_tracker(probe, odom_pub, cmds)

    def kind():
        vals = [{kv.key: kv.value for kv in m.status[0].values} for m in status if m.status]
        return vals[-1].get('path_kind') if vals else None
    assert probe.spin_until(lambda: kind() is not None, 10.0)
    assert kind() == 'none'
    assert all(m.twist.angular.z == 0.0 for _, m in cmds)
    assert not [a for a in acks if a.frame_id == 'path']
    # a left turn of 300 m radius from the odometry pose: the exact path is flown once it comes
    plan = plan_path([(RADIUS, 0.0, 0.5 * math.pi), (0.0, RADIUS, math.pi)], 1.0 / 250.0)
    ph_pub = node.create_publisher(Path, topics.PLANNED_PATH_PH, LATCHED_QOS)
    stamp = node.get_clock().now().to_msg()
    ph_pub.publish(segments_to_msg(plan.path.control_points, stamp, 'map'))
    assert probe.spin_until(lambda: kind() == 'exact', 10.0)
    assert probe.spin_until(lambda: any(a.frame_id == 'path' for a in acks), 10.0)
    assert [a.stamp for a in acks if a.frame_id == 'path'] == [stamp]
    cmds.clear()
    odom_pub.publish(_odom(RADIUS, 0.0, 0.5 * math.pi, 50.0, node.get_clock().now().to_msg()))
    assert probe.spin_until(lambda: bool(cmds), 10.0)
    assert cmds[-1][1].twist.angular.z > 0.05       # turning left onto the path


def test_bad_law_is_refused_at_start(start_node):
    child = start_node('backstep_tracker_node', '--ros-args', '-p', 'law:=mpc')
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and child.proc.poll() is None:
        time.sleep(0.1)
    assert child.proc.poll() == 2
    assert 'law' in child.output()
