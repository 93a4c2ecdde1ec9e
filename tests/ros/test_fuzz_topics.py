"""
Property-based fuzzing of every subscribed topic over real DDS (issue 14).

The tracker, the avoider and the planner run as their own processes; hypothesis builds hostile
messages (non-finite and huge numbers, empty and oversized arrays, wrong frames, stamps far in
the past or future, control polygons of the wrong size and malformed point clouds) and a probe
publishes them on each topic the nodes subscribe. Properties: every node stays alive, never
publishes a non-finite number on any of its outputs, and afterwards still answers a valid
input (the tracker a finite command, the planner a new path to a valid goal).
"""

import math
import os
from pathlib import Path as FsPath
import sys

from geometry_msgs.msg import PoseStamped
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry, Path
import pytest
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Float64MultiArray

from tests.ros.conftest import Probe
from uav_common import topics
from uav_common.convert_ros import pose_stamped, seconds_to_stamp, yaw_to_quaternion
from uav_common.procs import Child, clean_orphan_shm
from uav_common.qos_ros import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS, STATE_QOS

pytestmark = pytest.mark.ros

BIN = FsPath(sys.executable).parent
OUT = 'fuzz_out/'
# the nodes' outputs on the topics the probe also fuzzes are remapped under fuzz_out/, so that
# the probe never reads its own hostile messages back as a node's output
NODES = (('backstep_tracker_node', ()),
         ('vo_avoider_node', ('-r', f'interrupt_point:={OUT}interrupt_point')),
         ('ph_planner_node', ('-r', f'planned_path:={OUT}planned_path',
                              '-r', f'planned_path/ph:={OUT}planned_path/ph')))

NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, 1e6, -1e6]))
FRAME_NAMES = ('', 'map', 'odom', 'base_link', 'x' * 300)
FRAMES = st.sampled_from(FRAME_NAMES)
STAMPS = st.tuples(st.integers(-2**31, 2**31 - 1), st.integers(0, 2**32 - 1))


def _stamp(msg, frame, stamp):
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp


@st.composite
def odometries(draw):
    msg = Odometry()
    _stamp(msg, draw(FRAMES), draw(STAMPS))
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = draw(NUMBERS), draw(NUMBERS), draw(NUMBERS)
    q.x, q.y, q.z, q.w = (draw(NUMBERS) for _ in range(4))
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    v.x, v.y, w.z = draw(NUMBERS), draw(NUMBERS), draw(NUMBERS)
    return topics.ODOM, msg


@st.composite
def paths(draw):
    msg = Path()
    frame = draw(FRAMES)
    _stamp(msg, frame, draw(STAMPS))
    n = draw(st.sampled_from([0, 1, 2, 6, 7, 12, 2000]))   # 6 k: a PH control polygon
    x, y = draw(NUMBERS), draw(NUMBERS)
    poses = []
    for i in range(n):
        ps = PoseStamped()
        ps.header.frame_id = frame
        ps.pose.position.x = x + i
        ps.pose.position.y = y if i % 3 else draw(NUMBERS)
        ps.pose.orientation.w = draw(NUMBERS) if i == 0 else 1.0
        poses.append(ps)
    msg.poses = poses
    return draw(st.sampled_from([topics.PLANNED_PATH, topics.INTERRUPT_POINT,
                                 topics.PLANNED_PATH_PH])), msg


@st.composite
def clouds(draw):
    msg = PointCloud2()
    _stamp(msg, draw(FRAMES), draw(STAMPS))
    names = draw(st.lists(st.sampled_from(['x', 'y', 'vx', 'vy', 'radius', 'id', 'z', '']),
                          max_size=7))
    msg.fields = [PointField(name=n, offset=draw(st.integers(0, 64)),
                             datatype=draw(st.integers(0, 9)), count=draw(st.integers(0, 3)))
                  for n in names]
    msg.point_step = draw(st.integers(0, 64))
    msg.width, msg.height = draw(st.integers(0, 50)), draw(st.integers(0, 2))
    msg.row_step = msg.point_step * msg.width
    msg.data = draw(st.binary(max_size=512))
    msg.is_bigendian = draw(st.booleans())
    return topics.OBSTACLES, msg


@st.composite
def goals(draw):
    msg = PoseStamped()
    _stamp(msg, draw(FRAMES), draw(STAMPS))
    msg.pose.position.x, msg.pose.position.y = draw(NUMBERS), draw(NUMBERS)
    q = msg.pose.orientation
    q.z, q.w = draw(NUMBERS), draw(NUMBERS)
    return topics.GOAL_POSE, msg


MESSAGES = st.one_of(odometries(), paths(), clouds(), goals())
QOS = {topics.ODOM: STATE_QOS, topics.PLANNED_PATH: LATCHED_QOS,
       topics.INTERRUPT_POINT: LATCHED_QOS, topics.PLANNED_PATH_PH: LATCHED_QOS,
       topics.OBSTACLES: SENSOR_QOS, topics.GOAL_POSE: COMMAND_QOS}
TYPES = {topics.ODOM: Odometry, topics.PLANNED_PATH: Path, topics.INTERRUPT_POINT: Path,
         topics.PLANNED_PATH_PH: Path, topics.OBSTACLES: PointCloud2,
         topics.GOAL_POSE: PoseStamped}


def _numbers(msg):
    """Every float of a message, recursively (arrays included)."""
    if isinstance(msg, float):
        yield msg
        return
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == 'array':
        for v in msg:
            yield from _numbers(v)
        return
    if hasattr(msg, 'get_fields_and_field_types'):
        for name in msg.get_fields_and_field_types():
            yield from _numbers(getattr(msg, name))


class World:
    """The three nodes, the probe, its publishers and everything the nodes published."""

    def __init__(self, tmp):
        self.children = [Child(exe, [str(BIN / exe), *(('--ros-args', *remap) if remap else ())],
                               env=dict(os.environ), log_path=tmp / f'{exe}.log')
                         for exe, remap in NODES]
        self.probe = Probe('fuzz_probe')
        n = self.probe.node
        self.pubs = {t: n.create_publisher(TYPES[t], t, QOS[t]) for t in TYPES}
        self.outputs = []
        from geometry_msgs.msg import TwistStamped
        for topic, kind, qos in ((topics.CMD, TwistStamped, COMMAND_QOS),
                                 (topics.TRACKING_ERROR, Float64MultiArray, COMMAND_QOS),
                                 (OUT + topics.INTERRUPT_POINT, Path, LATCHED_QOS),
                                 (OUT + topics.PLANNED_PATH, Path, LATCHED_QOS),
                                 (OUT + topics.PLANNED_PATH_PH, Path, LATCHED_QOS)):
            n.create_subscription(kind, topic,
                                  lambda m, topic=topic: self.outputs.append((topic, m)), qos)

    def close(self):
        self.probe.close()
        for c in self.children:
            c.stop()
        clean_orphan_shm()


@pytest.fixture(scope='module')
def world(tmp_path_factory):
    w = World(tmp_path_factory.mktemp('fuzz'))
    try:
        # every node is up and matched to the probe: the planner's first plan arrives
        assert w.probe.spin_until(lambda: any(t == OUT + topics.PLANNED_PATH
                                              for t, _ in w.outputs), 60.0), \
            [c.output() for c in w.children]
        for pub in w.pubs.values():
            assert w.probe.spin_until(lambda pub=pub: pub.get_subscription_count() > 0, 60.0)
        yield w
    finally:
        w.close()


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(item=MESSAGES)
def test_hostile_messages_never_kill_a_node_nor_put_a_non_finite_number_out(world, item):
    topic, msg = item
    world.pubs[topic].publish(msg)
    world.probe.spin_for(0.02)
    dead = [c.name for c in world.children if c.poll() is not None]
    assert not dead, (dead, [c.output()[-2000:] for c in world.children])
    bad = [(t, v) for t, m in world.outputs for v in _numbers(m) if not math.isfinite(v)]
    assert not bad, bad[:5]


def test_after_the_fuzzing_every_node_still_does_its_job(world):
    """Runs after the property above (same module): valid inputs still get valid answers."""
    odom = Odometry()
    odom.header.frame_id, odom.child_frame_id = 'map', 'base_link'
    odom.header.stamp = seconds_to_stamp(1.0)
    odom.pose.pose.orientation = yaw_to_quaternion(0.3)
    odom.twist.twist.linear.x = 50.0
    n0 = len(world.outputs)

    def to_goal(m):
        end = m.poses[-1].pose.position
        return math.hypot(end.x - 400.0, end.y - 300.0) < 1e-6

    def planned():
        # the planner plans a new goal from the last odometry it took (a fuzzed one, maybe
        # 1e6 m away): a valid odometry first, then the goal, until a path to it comes (a
        # path that arrives meanwhile can be an earlier one: the latched first plan reaches a
        # reader that matched late on a loaded machine)
        world.pubs[topics.ODOM].publish(odom)
        world.probe.spin_for(0.1)
        world.pubs[topics.GOAL_POSE].publish(pose_stamped(400.0, 300.0, 0.5,
                                                          seconds_to_stamp(0.0), 'map'))
        world.probe.spin_for(0.5)
        return any(t == OUT + topics.PLANNED_PATH and to_goal(m)
                   for t, m in world.outputs[n0:])
    assert world.probe.spin_until(planned, 60.0), world.children[2].output()[-3000:]
    n1 = len(world.outputs)

    def answered():
        # the tracker takes odometry in its frame_id ('map') only, whatever the fuzzing sent
        world.pubs[topics.ODOM].publish(odom)
        return any(t == topics.CMD for t, _ in world.outputs[n1:])
    assert world.probe.spin_until(answered, 60.0), world.children[0].output()[-3000:]
    cmd = next(m for t, m in world.outputs[n1:] if t == topics.CMD)
    assert math.isfinite(cmd.twist.angular.z) and math.isfinite(cmd.twist.linear.x)
    assert all(c.poll() is None for c in world.children)
