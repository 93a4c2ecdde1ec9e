"""uav-topic over real DDS (echo, hz, pub, list, info, errors) and its message <-> dict code."""

import os
import re
import time

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
import pytest
from rclpy.clock import Clock, ClockType
from std_msgs.msg import String
import yaml

from uav_bringup.msgtypes import (
    MessageTypeError,
    dict_to_message,
    get_field,
    get_message_class,
    message_to_dict,
    to_yaml,
)
from uav_common import topics
from uav_common.convert_ros import path_message, pose_stamped, seconds_to_stamp
from uav_common.qos_ros import LATCHED_QOS, STATE_QOS

pytestmark = pytest.mark.ros

DEADLINE = 30.0          # [s] process start and discovery on a loaded machine
RATE = 20.0              # [Hz] known publishing rate for hz
RTOL_HZ = 0.05           # the bound on the measured rate
HZ_LINE = re.compile(r'average rate: ([0-9.]+)')
# Private topic names: another test session that drew the same random domain cannot interfere.
NS = f'/topictest{os.getpid()}'
ODOM, GOAL, PATH, HZ = (f'{NS}/{t}' for t in (topics.ODOM, topics.GOAL_POSE,
                                                topics.PLANNED_PATH, 'hz_test'))


def _odom():
    msg = Odometry()
    msg.header.stamp = seconds_to_stamp(12.25)
    msg.header.frame_id = 'map'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x = 215.0
    msg.pose.pose.position.y = -0.1
    msg.pose.pose.orientation.w = 1.0
    msg.pose.covariance[0] = 0.5
    msg.pose.covariance[35] = 1e-9
    msg.twist.twist.linear.x = 50.0
    msg.twist.twist.angular.z = -0.3
    return msg


def _yaml_docs(text):
    return [yaml.safe_load(doc) for doc in re.split(r'^---$', text, flags=re.M) if doc.strip()]


# --- message <-> dict (no DDS) ---------------------------------------------------------------

def test_message_dict_round_trip_on_nested_arrays_and_sequences():
    path = path_message([[0.0, 0.0, 0.1], [1.0, 2.0, 0.2]], seconds_to_stamp(3.5))
    for msg in (_odom(), path):
        d = message_to_dict(msg)
        assert list(d) == list(type(msg).get_fields_and_field_types())   # declaration order
        back = dict_to_message(type(msg), yaml.safe_load(to_yaml(msg)))
        assert back == msg
    assert message_to_dict(_odom())['pose']['covariance'][:2] == [0.5, 0.0]
    assert get_field(path, 'poses.1.pose.position.y') == 2.0


def test_bad_types_and_fields_are_clear_errors():
    with pytest.raises(MessageTypeError, match='not a message type name'):
        get_message_class('Odometry')
    with pytest.raises(MessageTypeError, match='cannot be imported'):
        get_message_class('no_such_msgs/msg/X')
    with pytest.raises(MessageTypeError, match='has no message'):
        get_message_class('nav_msgs/msg/NoSuch')
    with pytest.raises(ValueError, match='no field'):
        dict_to_message(String, {'dta': 'x'})
    with pytest.raises(ValueError, match='expects double'):
        dict_to_message(PoseStamped, {'pose': {'position': {'x': 'a'}}})
    assert get_message_class('nav_msgs/Odometry') is Odometry


# --- over DDS ------------------------------------------------------------------------------

def test_echo_once_prints_yaml_equal_to_the_published_message(start_node, probe):
    pub = probe.node.create_publisher(Odometry, ODOM, STATE_QOS)
    msg = _odom()
    probe.node.create_timer(0.05, lambda: pub.publish(msg),
                            clock=Clock(clock_type=ClockType.STEADY_TIME))
    echo = start_node('uav-topic', 'echo', ODOM, '--once', '--spin-time', '20')
    assert probe.spin_until(lambda: echo.poll() is not None, timeout=DEADLINE), echo.output()
    assert echo.proc.returncode == 0, echo.output()
    docs = _yaml_docs(echo.output())
    assert len(docs) == 1 and echo.output().rstrip().endswith('---')
    assert dict_to_message(Odometry, docs[0]) == msg
    assert docs[0]['twist']['twist']['angular']['z'] == -0.3          # independent of our code
    assert docs[0]['pose']['covariance'][35] == 1e-9 and len(docs[0]['pose']['covariance']) == 36

    field = start_node('uav-topic', 'echo', ODOM, '--once', '--field',
                       'pose.pose.position', '--spin-time', '20', name='echo-field')
    assert probe.spin_until(lambda: field.poll() is not None, timeout=DEADLINE)
    assert _yaml_docs(field.output()) == [{'x': 215.0, 'y': -0.1, 'z': 0.0}]


def test_hz_agrees_with_the_rate_measured_independently(start_node, probe):
    # The probe listens too: on a loaded machine the publisher's timer can miss ticks, so the
    # rate hz must report is the one actually published, which the probe measures
    # independently (no threshold on the nominal rate: the machine is shared).
    arrivals = []
    probe.node.create_subscription(String, HZ, lambda _m: arrivals.append(time.monotonic()),
                                   STATE_QOS)
    start_node('uav-topic', 'pub', HZ, 'std_msgs/msg/String', '{data: tick}', '--rate',
               RATE, '-q', name='publisher')
    assert probe.spin_until(lambda: len(arrivals) >= 3, timeout=DEADLINE)
    hz = start_node('uav-topic', 'hz', HZ, '--count', '4', '--spin-time', '20')
    assert probe.spin_until(lambda: hz.poll() is not None, timeout=DEADLINE), hz.output()
    rates = [float(m.group(1)) for m in map(HZ_LINE.search, hz.lines) if m]
    assert rates, hz.output()
    windows = [int(w) for w in re.findall(r'window: (\d+)', hz.output())]
    recent = arrivals[-windows[-1]:]
    published = (len(recent) - 1) / (recent[-1] - recent[0])
    assert abs(rates[-1] - published) <= RTOL_HZ * published, (published, hz.output())
    assert re.search(r'min: [0-9.]+s max: [0-9.]+s std dev: [0-9.]+s window: \d+',
                     hz.output())


def test_pub_once_list_info_and_clear_errors(start_node, probe):
    got = []
    probe.node.create_subscription(PoseStamped, GOAL, got.append, STATE_QOS)
    path_pub = probe.node.create_publisher(Path, PATH, LATCHED_QOS)
    path_pub.publish(path_message([[0.0, 0.0, 0.0]], seconds_to_stamp(0.0)))
    pub = start_node('uav-topic', 'pub', GOAL, 'geometry_msgs/msg/PoseStamped',
                     '{header: {frame_id: map}, pose: {position: {x: 200, y: 500.5}}}',
                     '--once', '--spin-time', '20')
    assert probe.spin_until(lambda: got and pub.poll() is not None, timeout=DEADLINE), \
        pub.output()
    want = pose_stamped(200.0, 500.5, 0.0, seconds_to_stamp(0.0))
    want.pose.orientation.w = 1.0
    assert got == [want] and pub.proc.returncode == 0

    # `list` reports what discovery has seen after --spin-time; on a loaded machine that can
    # be late, so ask again (with a longer wait) until the topic shows or the deadline passes
    deadline = time.monotonic() + DEADLINE
    for attempt in range(10):
        lst = start_node('uav-topic', 'list', '-t', '--spin-time', str(2 + 2 * attempt),
                         name=f'list{attempt}')
        assert probe.spin_until(lambda lst=lst: lst.poll() is not None, timeout=DEADLINE)
        if f'{PATH} [nav_msgs/msg/Path]' in lst.lines or time.monotonic() > deadline:
            break
    info = start_node('uav-topic', 'info', PATH, '--spin-time', '20',
                      name='info')
    missing = start_node('uav-topic', 'echo', 'no/such/topic', '--spin-time', '0.5',
                         name='missing')
    badtype = start_node('uav-topic', 'pub', 'x', 'nav_msgs/msg/NoSuch', '{}', name='badtype')
    children = (lst, info, missing, badtype)
    assert probe.spin_until(lambda: all(c.poll() is not None for c in children),
                            timeout=DEADLINE)
    assert f'{PATH} [nav_msgs/msg/Path]' in lst.lines, lst.output()
    assert 'Type: nav_msgs/msg/Path' in info.lines
    assert re.search(r'Publisher count: [1-9]', info.output())
    assert 'durability=transient_local' in info.output()
    for child, text in ((missing, 'not found'), (badtype, 'has no message')):
        assert child.proc.returncode == 1 and text in child.output(), child.output()
        assert 'Traceback' not in child.output()


def test_list_by_namespace_groups_a_vehicles_topics(start_node, probe):
    """A node under /uav7 (as in a fleet): its topics are grouped and filtered by namespace."""
    node = start_node('ph_planner_node', '--ros-args', '-r', '__ns:=/uav7', name='planner7')
    assert probe.spin_until(lambda: ('ph_planner', '/uav7') in
                            probe.node.get_node_names_and_namespaces(), timeout=DEADLINE), \
        node.output()
    deadline = time.monotonic() + DEADLINE
    for attempt in range(10):
        grouped = start_node('uav-topic', 'list', '--by-namespace', '--spin-time',
                             str(2 + 2 * attempt), name=f'grouped{attempt}')
        assert probe.spin_until(lambda g=grouped: g.poll() is not None, timeout=DEADLINE)
        if '  /uav7/planned_path' in grouped.lines or time.monotonic() > deadline:
            break
    lines = grouped.lines
    assert '/uav7' in lines and '  /uav7/planned_path' in lines, lines
    # the vehicle's group holds only its own topics; the global ones come after it
    group = lines[lines.index('/uav7') + 1:]
    group = group[:next((i for i, x in enumerate(group) if not x.startswith('  ')),
                        len(group))]
    assert group and all(x.startswith('  /uav7/') for x in group)
    only = start_node('uav-topic', 'list', '--namespace', '/uav7', '--spin-time', '5',
                      name='only7')
    assert probe.spin_until(lambda: only.poll() is not None, timeout=DEADLINE)
    assert only.lines and all(x.startswith('/uav7/') for x in only.lines), only.lines
