"""uav_sim node over real DDS: lockstep circle, /clock, feed, mission status, real-time rate."""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

from uav_common import topics
from uav_common.convert_ros import odometry_to_state, stamp_to_seconds
from uav_common.obstacles_ros import cloud_to_obstacles
from uav_common.qos_ros import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS, STATE_QOS

pytestmark = pytest.mark.ros

ATOL_CIRCLE_DDS = 1e-6   # [m] RK4 at dt = 0.02 s on a 250 m circle (pure test: ~1e-10)
V, OMEGA, DT = 50.0, 0.2, 0.02
OBSTACLE = {'x': 400.0, 'y': -300.0, 'vx': -10.0, 'vy': 5.0, 'radius': 20.0}


def _args(**params):
    out = ['--ros-args']
    for k, v in params.items():
        out += ['-p', f'{k}:={v}']
    return out


class _Recorder:
    """Probe subscriptions; answers each odom with a constant yaw rate when ``respond``."""

    def __init__(self, probe, respond):
        node = probe.node
        self.odoms, self.clocks, self.clouds, self.status = [], [], [], {}
        self.marker_ns = set()
        self.arrivals = []
        self.cmd_pub = node.create_publisher(TwistStamped, topics.CMD, COMMAND_QOS)
        self._respond = respond
        node.create_subscription(Clock, topics.CLOCK,
                                 lambda m: self.clocks.append(stamp_to_seconds(m.clock)),
                                 STATE_QOS)
        node.create_subscription(PointCloud2, topics.OBSTACLES, self._on_cloud, SENSOR_QOS)
        node.create_subscription(DiagnosticArray, topics.MISSION_STATUS, self._on_status,
                                 LATCHED_QOS)
        node.create_subscription(MarkerArray, topics.MARKERS, self._on_markers, STATE_QOS)
        self._node = node

    def subscribe_odom(self):
        self._node.create_subscription(Odometry, topics.ODOM, self._on_odom, STATE_QOS)

    def _on_odom(self, msg):
        self.odoms.append((msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                           odometry_to_state(msg)))
        self.arrivals.append(time.monotonic())
        if self._respond:
            cmd = TwistStamped()
            cmd.header.stamp = msg.header.stamp
            cmd.header.frame_id = 'base_link'       # a lockstep command names its frame
            cmd.twist.linear.x = V
            cmd.twist.angular.z = OMEGA
            self.cmd_pub.publish(cmd)

    def _on_cloud(self, msg):
        arr, frame = cloud_to_obstacles(msg)
        self.clouds.append((stamp_to_seconds(msg.header.stamp), frame, arr))

    def _on_markers(self, msg):
        self.marker_ns.update((m.ns, m.id) for m in msg.markers)

    def _on_status(self, msg):
        self.status = {kv.key: kv.value for kv in msg.status[0].values}


def test_lockstep_flies_the_commanded_circle_and_drives_the_clock(start_node, probe):
    rec = _Recorder(probe, respond=True)
    sim = start_node('uav_sim_node', *_args(
        mode='lockstep', timeout=6.0, goal_x=1.0e4, goal_y=1.0e4, lockstep_timeout=5.0,
        **{f'obstacles.{k}': f'[{v}]' for k, v in OBSTACLE.items()}))
    # Handshake: subscribe to odom (which starts the sim) only once our command publisher is
    # matched with the sim's subscription, so the command for step 0 cannot be lost.
    assert probe.spin_until(lambda: rec.cmd_pub.get_subscription_count() > 0, timeout=20.0)
    rec.subscribe_odom()
    assert probe.spin_until(lambda: rec.status.get('outcome') == 'timeout', timeout=40.0), \
        sim.output()
    probe.spin_until(lambda: len(rec.odoms) >= 301, timeout=5.0)

    # One odom per step, stamped k * dt, steps 0..300, none after the end.
    stamps = np.array([s for s, _ in rec.odoms])
    assert stamps.tolist() == [round(k * DT * 1e9) for k in range(301)]
    assert rec.status['lockstep_fallbacks'] == '0'
    assert rec.status['lockstep_matched'] == '300'
    assert rec.status['sim_time'] == '6.0'

    # The trajectory is the circle of radius v / omega around the turn centre.
    states = np.array([s for _, s in rec.odoms])
    psi0 = math.pi / 9
    centre = (V / OMEGA) * np.array([-math.sin(psi0), math.cos(psi0)])
    radius = np.hypot(states[:, 1] - centre[0], states[:, 2] - centre[1])
    assert np.max(np.abs(radius - V / OMEGA)) < ATOL_CIRCLE_DDS
    yaw_err = np.angle(np.exp(1j * (states[:, 3] - (psi0 + OMEGA * states[:, 0]))))
    assert np.max(np.abs(yaw_err)) < 1e-9
    assert np.allclose(states[:, 4], V, rtol=1e-12)
    assert np.allclose(states[1:, 5], OMEGA, rtol=1e-12) and states[0, 5] == 0.0

    # /clock advanced with the steps, never backwards, up to the final time.
    clocks = np.array(rec.clocks)
    assert np.all(np.diff(clocks) >= 0.0) and clocks.max() == pytest.approx(6.0, abs=1e-9)
    assert np.count_nonzero(np.diff(clocks) > 0.0) >= 100

    # The feed: the obstacle where its constant velocity puts it, at the cloud's stamp.
    assert len(rec.clouds) >= 100
    for t, frame, arr in rec.clouds:
        assert frame == 'map' and arr['id'].tolist() == [0]
        assert arr['x'][0] == pytest.approx(OBSTACLE['x'] + OBSTACLE['vx'] * t, abs=1e-9)
        assert arr['y'][0] == pytest.approx(OBSTACLE['y'] + OBSTACLE['vy'] * t, abs=1e-9)
        assert arr['radius'][0] == OBSTACLE['radius']

    # Markers: the obstacle, its safety circle and the UAV's.
    assert rec.marker_ns == {('obstacles', 0), ('obstacle_safety', 0), ('uav_safety', 0)}

    # Minimum centre distance: the sampled minimum bounds the status value from above.
    t = states[:, 0]
    d = np.hypot(states[:, 1] - (OBSTACLE['x'] + OBSTACLE['vx'] * t),
                 states[:, 2] - (OBSTACLE['y'] + OBSTACLE['vy'] * t))
    reported = float(rec.status['min_center_distance'])
    assert reported <= d.min() + 1e-9
    assert reported == pytest.approx(d.min(), abs=0.05)


def test_realtime_mode_steps_on_a_wall_timer(start_node, probe):
    rec = _Recorder(probe, respond=False)
    rec.subscribe_odom()
    dt = 0.05
    start_node('uav_sim_node', *_args(mode='realtime', dt=dt, timeout=100.0, goal_x=1.0e4))
    assert probe.spin_until(lambda: len(rec.odoms) >= 30, timeout=30.0)
    stamps = np.array([s for s, _ in rec.odoms])
    # Consecutive steps (reliable, lossless on loopback) stamped k * dt from 0.
    assert np.all(np.diff(stamps) == round(dt * 1e9))
    states = np.array([s for _, s in rec.odoms])
    # No command: a straight line along the initial course at v.
    dist = np.hypot(states[:, 1], states[:, 2])
    assert np.allclose(dist, V * states[:, 0], rtol=1e-9, atol=1e-9)


def test_bad_obstacle_parameters_refuse_to_start(start_node):
    sim = start_node('uav_sim_node', *_args(**{'obstacles.x': '[1.0, 2.0]',
                                               'obstacles.y': '[1.0]'}))
    assert sim.proc.wait(timeout=20.0) == 2
    assert 'obstacles.y' in sim.output()
