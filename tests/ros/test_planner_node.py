"""ph_planner node over real DDS, the planner in its own process."""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest

from ph_planner.path import PHPath
from uav_common import convert_ros, topics
from uav_common.qos_ros import LATCHED_QOS

pytestmark = pytest.mark.ros

START = (0.0, 0.0, math.pi / 9)
GOAL = (200.0, 500.0, 17 * math.pi / 18)
KAPPA_MAX = 0.01


class Listener:
    """Collects the planner's latched outputs on one probe node."""

    def __init__(self, probe):
        self.paths, self.segments, self.status = [], [], []
        n = probe.node
        n.create_subscription(Path, topics.PLANNED_PATH, self.paths.append, LATCHED_QOS)
        n.create_subscription(Path, topics.PLANNED_PATH_PH, self.segments.append, LATCHED_QOS)
        n.create_subscription(DiagnosticArray, topics.PLANNER_STATUS, self.status.append,
                              LATCHED_QOS)

    def last_status(self):
        """Return (level, message, values) of the latest status; (None, '', {}) before any."""
        if not self.status:     # its reader can match after the path's (waited on first)
            return None, '', {}
        st = self.status[-1].status[0]
        level = st.level if isinstance(st.level, int) else ord(st.level)   # byte field
        return level, st.message, {kv.key: kv.value for kv in st.values}


def _odom(x, y, yaw, speed, yaw_rate, stamp_s):
    msg = Odometry()
    msg.header.stamp = convert_ros.seconds_to_stamp(stamp_s)
    msg.header.frame_id = 'map'
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
    msg.pose.pose.orientation = convert_ros.yaw_to_quaternion(yaw)
    msg.twist.twist.linear.x = float(speed)
    msg.twist.twist.angular.z = float(yaw_rate)
    return msg


@pytest.fixture
def planner(start_node):
    return start_node('ph_planner_node', '--ros-args', '-p', f'kappa_max:={KAPPA_MAX}',
                      '-p', 'sample_spacing:=2.0')


def test_latched_path_reaches_a_subscriber_and_a_late_one(planner, probe):
    first = Listener(probe)
    assert probe.spin_until(lambda: first.paths and first.segments and first.status, 30.0), \
        planner.output()
    path = first.paths[0]
    assert path.header.frame_id == 'map' and len(path.poses) > 100
    xyz = convert_ros.path_to_array(path)
    assert np.allclose(xyz[0], START, atol=1e-9) and np.allclose(xyz[-1, :2], GOAL[:2],
                                                                 atol=1e-9)
    # each pose's orientation is the path heading: compare with the chord directions
    chord = np.arctan2(np.diff(xyz[:, 1]), np.diff(xyz[:, 0]))
    mid = 0.5 * (xyz[:-1, 2] + xyz[1:, 2])
    assert np.max(np.abs(np.angle(np.exp(1j * (chord - mid))))) < 2e-3
    exact = PHPath.from_control_points(convert_ros.msg_to_segments(first.segments[0]))
    assert exact.max_abs_curvature() <= KAPPA_MAX
    # the exact segments carry their plan's header: the sampled path's stamp and frame
    assert first.segments[0].header == path.header
    level, _, values = first.last_status()
    assert level == 0 and float(values['length']) == pytest.approx(exact.length, rel=1e-9)
    # a subscriber that joins later still gets the same path
    late = Listener(probe)
    assert probe.spin_until(lambda: late.paths and late.segments, 30.0)
    assert len(late.paths[0].poses) == len(path.poses)


def test_interrupt_replans_from_its_detection_pose_through_q_g2(planner, probe):
    seen = Listener(probe)
    assert probe.spin_until(lambda: seen.segments, 30.0), planner.output()
    n = probe.node
    q_pub = n.create_publisher(Path, topics.INTERRUPT_POINT, LATCHED_QOS)
    assert probe.spin_until(lambda: n.count_subscribers(topics.INTERRUPT_POINT) > 0, 30.0)
    pose = (40.0, 15.0, math.pi / 9 + 0.05)
    kappa = 0.002                    # flown curvature at the detection pose [1/m]
    q = (215.0, 200.0, math.pi / 9 + 0.9)
    q_pub.publish(convert_ros.interrupt_message(convert_ros.seconds_to_stamp(3.0), pose, kappa,
                                                [q]))
    assert probe.spin_until(lambda: len(seen.segments) >= 2, 30.0), planner.output()
    cp = convert_ros.msg_to_segments(seen.segments[-1])
    assert cp.shape[0] in (2, 3, 4) and cp.shape[1:] == (6, 2)   # + curvature transitions
    # stamped as the interrupt it answers, like the sampled path of the same plan
    assert seen.segments[-1].header.stamp == convert_ros.seconds_to_stamp(3.0)
    assert seen.segments[-1].header == seen.paths[-1].header
    # an independent evaluation of the published control points: Bezier derivatives at t = 0
    p0, p1, p2 = (complex(*c) for c in cp[0, :3])
    d1, d2 = 5.0 * (p1 - p0), 20.0 * (p2 - 2.0 * p1 + p0)
    assert (p0.real, p0.imag) == pytest.approx(pose[:2], abs=1e-9)
    assert math.remainder(math.atan2(d1.imag, d1.real) - pose[2], 2 * math.pi) == \
        pytest.approx(0.0, abs=1e-9)
    kappa0 = (d1.conjugate() * d2).imag / abs(d1) ** 3
    assert kappa0 == pytest.approx(kappa, abs=1e-9)              # G2 at the start

    def end_kappa(c):
        p3, p4, p5 = (complex(*v) for v in c[3:])
        e1, e2 = 5.0 * (p5 - p4), 20.0 * (p5 - 2.0 * p4 + p3)
        return (e1.conjugate() * e2).imag / abs(e1) ** 3

    def start_kappa(c):
        a0, a1, a2 = (complex(*v) for v in c[:3])
        s1, s2 = 5.0 * (a1 - a0), 20.0 * (a2 - 2.0 * a1 + a0)
        return (s1.conjugate() * s2).imag / abs(s1) ** 3

    # every join's curvature jump, computed from the published control points, is the one
    # the planner reports (0 where it made the join G2: g2_join_cost)
    jumps = [start_kappa(b) - end_kappa(a) for a, b in zip(cp[:-1], cp[1:], strict=True)]
    path = PHPath.from_control_points(cp)
    at_q = [k for k in range(1, len(path.breaks) - 1)
            if np.hypot(*(cp[k, 0] - np.array(q[:2]))) < 1e-9]
    assert len(at_q) == 1                                        # Q is a join of the path
    x, y, h, _ = path.evaluate(path.breaks[at_q[0]])
    assert (float(x), float(y)) == pytest.approx(q[:2], abs=1e-9)
    assert math.remainder(float(h) - q[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(path.end_pose()[:2], GOAL[:2], atol=1e-9)
    assert path.max_abs_curvature() <= KAPPA_MAX
    assert np.max(np.abs(path.heading_jumps())) < 1e-9
    assert probe.spin_until(lambda: len(seen.paths) >= 2, 30.0)
    assert convert_ros.stamp_to_seconds(seen.paths[-1].header.stamp) == pytest.approx(3.0)
    assert probe.spin_until(lambda: seen.last_status()[2].get('plans') == '2', 30.0)
    assert seen.last_status()[2]['g2_start'] == 'true'
    reported = [float(j) for j in seen.last_status()[2]['curvature_jumps'].split(';') if j]
    assert np.allclose(jumps, reported, atol=1e-6)


def test_bad_goals_keep_the_old_path_and_report_the_error(planner, probe):
    seen = Listener(probe)
    assert probe.spin_until(lambda: seen.segments and seen.status, 30.0), planner.output()
    n = probe.node
    goal_pub = n.create_publisher(PoseStamped, topics.GOAL_POSE, LATCHED_QOS)
    assert probe.spin_until(lambda: n.count_subscribers(topics.GOAL_POSE) > 0, 30.0)
    before = len(seen.status)
    bad = convert_ros.pose_stamped(float('nan'), 10.0, 0.0, n.get_clock().now().to_msg())
    goal_pub.publish(bad)
    assert probe.spin_until(lambda: len(seen.status) > before, 30.0), planner.output()
    level, message, _ = seen.last_status()
    assert level == 2 and 'not finite' in message
    # infeasible for kappa_max: a U-turn 10 m to the side of the start
    before = len(seen.status)
    goal_pub.publish(convert_ros.pose_stamped(10.0, 0.0, START[2] + math.pi,
                                              n.get_clock().now().to_msg()))
    assert probe.spin_until(lambda: len(seen.status) > before, 30.0), planner.output()
    level, message, values = seen.last_status()
    assert level == 2 and 'infeasible' in message and 'best is' in message
    # nothing new was published on the path topics, and the status still describes the path
    probe.spin_for(0.5)
    assert len(seen.segments) == 1 and len(seen.paths) == 1
    assert int(values['plans']) == 1


@pytest.mark.parametrize('override, named', [
    ('kappa_max:=-1.0', 'kappa_max'),                       # out of range
    ('kapa_max:=0.01', 'unknown parameter(s) kapa_max'),     # a typo: not silently ignored
])
def test_bad_parameter_refuses_to_start(start_node, override, named):
    child = start_node('ph_planner_node', '--ros-args', '-p', override)
    deadline = time.monotonic() + 30.0
    while child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert child.poll() == 2
    assert named in child.output() and 'Traceback' not in child.output()


def test_a_goal_from_a_volatile_publisher_as_rviz_sends_it_is_planned_to(planner, probe):
    from uav_common.qos_ros import COMMAND_QOS

    seen = Listener(probe)
    assert probe.spin_until(lambda: seen.segments, 30.0), planner.output()
    n = probe.node
    goal_pub = n.create_publisher(PoseStamped, topics.GOAL_POSE, COMMAND_QOS)   # volatile
    assert probe.spin_until(lambda: goal_pub.get_subscription_count() > 0, 30.0)
    goal = (350.0, 420.0, 1.2)
    goal_pub.publish(convert_ros.pose_stamped(*goal, n.get_clock().now().to_msg()))
    assert probe.spin_until(lambda: len(seen.segments) >= 2, 30.0), planner.output()
    path = PHPath.from_control_points(convert_ros.msg_to_segments(seen.segments[-1]))
    assert np.allclose(path.end_pose()[:2], goal[:2], atol=1e-9)
    assert math.remainder(path.end_pose()[2] - goal[2], 2 * math.pi) == pytest.approx(0.0,
                                                                                     abs=1e-9)
    # another frame is refused, and the path stays (first let the new goal's status arrive)
    assert probe.spin_until(lambda: seen.last_status()[1] == 'new goal', 30.0)
    before = len(seen.status)
    bad = convert_ros.pose_stamped(10.0, 10.0, 0.0, n.get_clock().now().to_msg(), 'odom')
    goal_pub.publish(bad)
    assert probe.spin_until(lambda: len(seen.status) > before, 30.0)
    level, message, _ = seen.last_status()
    assert level == 2 and "'odom'" in message
    probe.spin_for(0.3)
    assert len(seen.segments) == 2


def test_sigterm_stops_the_node_cleanly(start_node, probe):
    import signal as _signal

    child = start_node('ph_planner_node')
    seen = Listener(probe)
    assert probe.spin_until(lambda: seen.paths, 30.0), child.output()
    child.proc.send_signal(_signal.SIGTERM)
    deadline = time.monotonic() + 30.0
    while child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert child.poll() == 0, child.output()
    assert 'Traceback' not in child.output() and 'FATAL' not in child.output()


def test_a_bad_runtime_parameter_is_refused_with_its_reason(planner, probe):
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    client = probe.node.create_client(SetParameters, '/ph_planner/set_parameters')
    assert probe.spin_until(client.service_is_ready, 30.0), planner.output()

    def set_double(name, value):
        req = SetParameters.Request(parameters=[ParameterMsg(
            name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                            double_value=value))])
        return probe.call(client, req).results[0]

    bad = set_double('kappa_max', -0.5)            # outside the descriptor's range
    assert not bad.successful and 'kappa_max' in bad.reason
    bad = set_double('eps_min_ratio', 5.0)         # in range, but >= eps_max_ratio (schema)
    assert not bad.successful and 'eps_min_ratio' in bad.reason
    bad = set_double('kappa_max', 0.02)            # 1 rad/s at 50 m/s: above yaw_rate_limit
    assert not bad.successful and 'more than the yaw_rate_limit 0.5' in bad.reason
    good = set_double('kappa_max', 0.008)
    assert good.successful, good.reason
