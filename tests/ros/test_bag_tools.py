"""uav-bag record and play over real DDS: counts, latching, SIGINT and SIGKILL, replay."""

import json
import os
import re
import signal

from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from uav_bringup.bag_info import reindex, summarize
from uav_bringup.cli_common import COUNTS_TOPIC
from uav_common import topics
from uav_common.convert_ros import pose_stamped, seconds_to_stamp
from uav_common.procs import clean_orphan_shm
from uav_common.qos_ros import LATCHED_QOS, STATE_QOS

pytestmark = pytest.mark.ros

#: The test publisher keeps every sample until acknowledged, so only the recorder can drop.
BURST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
PROGRESS = re.compile(r'recording: (\d+) topics, (\d+) messages, (\d+) on disk')
DEADLINE = 30.0   # [s] generous: discovery and process start on a loaded 2-core machine
# Private topic names: another test session that drew the same random domain cannot interfere.
NS = f'/bagtest{os.getpid()}'
PATH_TOPIC, ODOM_TOPIC = f'{NS}/{topics.PLANNED_PATH}', f'{NS}/{topics.ODOM}'


def _progress(line):
    m = PROGRESS.search(line)
    return tuple(int(g) for g in m.groups()) if m else None


def _odom(i):
    msg = Odometry()
    msg.header.stamp = seconds_to_stamp(0.01 * i)
    msg.header.frame_id = 'map'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x = float(i)
    return msg


def _wait_subscribed(probe, *pubs):
    assert probe.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs),
                            timeout=DEADLINE), 'the recorder never subscribed'


def _wait_recorded(probe, rec, predicate):
    found = {}

    def seen():
        for line in rec.tail(5):
            p = _progress(line)
            if p and predicate(p):
                found['p'] = p
                return True
        return rec.poll() is not None

    assert probe.spin_until(seen, timeout=DEADLINE) and 'p' in found, rec.output()
    return found['p']


def test_record_counts_latched_qos_and_sigint_metadata(start_node, probe, tmp_path):
    node = probe.node
    path_pub = node.create_publisher(PoseStamped, PATH_TOPIC, LATCHED_QOS)
    odom_pub = node.create_publisher(Odometry, ODOM_TOPIC, BURST_QOS)
    latched = pose_stamped(3.0, 4.0, 0.5, seconds_to_stamp(1.0))
    path_pub.publish(latched)           # before the recorder exists: must come from history
    out = tmp_path / 'bag'
    rec = start_node('uav-bag', 'record', PATH_TOPIC, ODOM_TOPIC, '-o', out,
                     '--progress-period', '0.2')
    said = []                           # the recorder's COUNTS_TOPIC: what it has written
    node.create_subscription(String, COUNTS_TOPIC, lambda m: said.append(json.loads(m.data)),
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    _wait_subscribed(probe, path_pub, odom_pub)
    n = 300
    for i in range(n):
        odom_pub.publish(_odom(i))
    _wait_recorded(probe, rec, lambda p: p[1] >= n + 1)
    mine = {PATH_TOPIC: 1, ODOM_TOPIC: n}
    assert probe.spin_until(lambda: any({t: c['topics'].get(t) for t in mine} == mine
                                        for c in said), timeout=DEADLINE), said[-3:]
    assert rec.stop() == 0
    assert 'bag written' in rec.output()

    s = summarize(out)                  # metadata.yaml is complete
    counts = {t.name: t.count for t in s.topics}
    assert counts == {PATH_TOPIC: 1, ODOM_TOPIC: n}   # its own counts topic is not recorded
    assert s.message_count == n + 1
    qos = {t.name: t.offered_qos for t in s.topics}
    assert [q.durability for q in qos[PATH_TOPIC]] == [QosDurability.TRANSIENT_LOCAL]
    assert [q.reliability for q in qos[ODOM_TOPIC]] == [QosReliability.RELIABLE]
    types = {t.name: t.type for t in s.topics}
    assert types == {PATH_TOPIC: 'geometry_msgs/msg/PoseStamped',
                     ODOM_TOPIC: 'nav_msgs/msg/Odometry'}

    store = get_typestore(Stores.ROS2_JAZZY)
    xs = []
    with Reader(out) as reader:
        for conn, _, data in reader.messages():
            msg = store.deserialize_cdr(data, conn.msgtype)
            if conn.topic == ODOM_TOPIC:
                xs.append(msg.pose.pose.position.x)
            else:
                assert (msg.pose.position.x, msg.pose.position.y) == (3.0, 4.0)
    assert xs == [float(i) for i in range(n)]          # every message, in order
    with open(next(out.glob('*.mcap')), 'rb') as fh:
        decoded = list(make_reader(fh, decoder_factories=[DecoderFactory()])
                       .iter_decoded_messages())
    assert len(decoded) == n + 1
    assert sorted(m.pose.pose.position.x for _, c, _, m in decoded if c.topic == ODOM_TOPIC) \
        == xs


def test_sigkill_loses_at_most_what_came_after_the_last_flush(start_node, probe, tmp_path):
    odom_pub = probe.node.create_publisher(Odometry, ODOM_TOPIC, BURST_QOS)
    out = tmp_path / 'bag'
    rec = start_node('uav-bag', 'record', ODOM_TOPIC, '-o', out, '--flush-interval', '0.2',
                     '--progress-period', '0.2')
    _wait_subscribed(probe, odom_pub)
    first, extra = 150, 50
    for i in range(first):
        odom_pub.publish(_odom(i))
    on_disk = _wait_recorded(probe, rec, lambda p: p[2] >= first)[2]
    for i in range(first, first + extra):
        odom_pub.publish(_odom(i))      # may or may not reach the disk before the kill
    os.kill(rec.pid, signal.SIGKILL)
    rec.proc.wait()
    clean_orphan_shm()
    assert not (out / 'metadata.yaml').exists()
    res = reindex(out)
    assert on_disk <= res.message_count <= first + extra     # the documented bound
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(out) as reader:
        xs = [store.deserialize_cdr(d, c.msgtype).pose.pose.position.x
              for c, _, d in reader.messages()]
    assert xs == [float(i) for i in range(res.message_count)]   # a prefix, nothing corrupt


def _qos(latched):
    inf = QosTime(9223372036, 854775807)
    return Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               inf, inf, QosLiveliness.AUTOMATIC, inf, False)


def _write_bag(path, n_odom, period_ns):
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    stamp = T['builtin_interfaces/msg/Time'](sec=5, nanosec=0)
    hdr = T['std_msgs/msg/Header'](stamp=stamp, frame_id='map')
    pose = T['geometry_msgs/msg/Pose'](
        position=T['geometry_msgs/msg/Point'](x=215.0, y=200.0, z=0.0),
        orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0))
    path_msg = T['nav_msgs/msg/Path'](
        header=hdr, poses=[T['geometry_msgs/msg/PoseStamped'](header=hdr, pose=pose)] * 3)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        cp = w.add_connection(PATH_TOPIC, 'nav_msgs/msg/Path', typestore=store,
                              offered_qos_profiles=[_qos(True)])
        co = w.add_connection(ODOM_TOPIC, 'nav_msgs/msg/Odometry', typestore=store,
                              offered_qos_profiles=[_qos(False)])
        t0 = 10**9 * 100
        w.write(cp, t0, store.serialize_cdr(path_msg, cp.msgtype))
        odom = T['nav_msgs/msg/Odometry']
        for i in range(n_odom):
            msg = odom(header=hdr, child_frame_id='base_link',
                       pose=T['geometry_msgs/msg/PoseWithCovariance'](
                           pose=pose, covariance=np.zeros(36)),
                       twist=T['geometry_msgs/msg/TwistWithCovariance'](
                           twist=T['geometry_msgs/msg/Twist'](
                               linear=T['geometry_msgs/msg/Vector3'](x=50.0, y=0.0, z=0.0),
                               angular=T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)),
                           covariance=np.zeros(36)))
            w.write(co, t0 + (i + 1) * period_ns, store.serialize_cdr(msg, co.msgtype))
    return t0, t0 + n_odom * period_ns


def test_play_relatches_for_a_late_subscriber_and_publishes_clock(start_node, probe,
                                                                  tmp_path):
    bag = tmp_path / 'bag'
    t_first, t_last = _write_bag(bag, n_odom=400, period_ns=50_000_000)   # 20 s of bag time
    player = start_node('uav-bag', 'play', bag, '--clock')
    assert player.wait_for_line(lambda ln: 'playing' in ln, timeout=DEADLINE), \
        player.output()
    got, clocks = [], []
    probe.node.create_subscription(Path, PATH_TOPIC, got.append, LATCHED_QOS)
    probe.node.create_subscription(
        Clock, topics.CLOCK, lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec),
        STATE_QOS)
    # /clock is a global name: keep only the bag's time range (another session may publish)

    def played():
        return [c for c in clocks if t_first <= c <= t_last]

    assert probe.spin_until(lambda: got and len(played()) >= 3, timeout=DEADLINE), \
        player.output()
    assert [(p.pose.position.x, p.pose.position.y) for p in got[0].poses] == [(215.0, 200.0)] * 3
    assert played() == sorted(played())
    assert player.poll() is None        # the late subscriber joined while playing
