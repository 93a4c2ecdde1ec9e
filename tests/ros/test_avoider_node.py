"""vo_avoider over real DDS: a colliding obstacle gives one verified interrupt; bad rows go."""

import math

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2

from ph_planner.path import plan_path
from ph_planner.replan import PlanningConfig, replan
from ph_planner.safety import min_distance_to_moving_circle
from uav_common import topics
from uav_common.convert_ros import (
    interrupt_from_message,
    seconds_to_stamp,
    segments_to_msg,
    yaw_to_quaternion,
)
from uav_common.obstacles import make_obstacles
from uav_common.obstacles_ros import obstacles_to_cloud
from uav_common.qos_ros import LATCHED_QOS, SENSOR_QOS, STATE_QOS, STATUS_QOS

pytestmark = pytest.mark.ros

SPEED = 50.0


def _odom(t, x, y, yaw):
    msg = Odometry()
    msg.header.stamp = seconds_to_stamp(t)
    msg.header.frame_id = 'map'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
    msg.pose.pose.orientation = yaw_to_quaternion(yaw)
    msg.twist.twist.linear.x = SPEED
    return msg


def _fly(probe, cloud_pub, odom_pub, obstacles, t0, steps, dt):
    """Publish the obstacles moved to each step's time, then the UAV flying east at SPEED."""
    for k in range(steps):
        t = t0 + dt * k
        moved = obstacles.copy()
        moved['x'] += moved['vx'] * (t - t0)
        moved['y'] += moved['vy'] * (t - t0)
        cloud_pub.publish(obstacles_to_cloud(moved, seconds_to_stamp(t), 'map'))
        probe.spin_for(0.02)
        odom_pub.publish(_odom(t, SPEED * (t - t0), 0.0, 0.0))
        probe.spin_for(0.05)


def test_one_verified_interrupt_per_threat_and_bad_rows_dropped(start_node, probe):
    node = probe.node
    got, status = [], []
    ph_pub = node.create_publisher(Path, topics.PLANNED_PATH_PH, LATCHED_QOS)
    planning = PlanningConfig()       # the avoider's defaults: kappa_max 0.01, R_s 5 m, ...
    goal = (1500.0, 0.0, 0.0)

    def on_interrupt(msg):            # play the planner: publish the path the request asks for
        got.append(msg)
        _, start, kappa, via = interrupt_from_message(msg)
        result = replan(start, kappa, via, goal, planning)
        if result.ok:
            ph_pub.publish(segments_to_msg(result.path.control_points))

    node.create_subscription(Path, topics.INTERRUPT_POINT, on_interrupt, LATCHED_QOS)
    node.create_subscription(DiagnosticArray, topics.AVOIDER_STATUS, status.append, STATUS_QOS)
    odom_pub = node.create_publisher(Odometry, topics.ODOM, STATE_QOS)
    cloud_pub = node.create_publisher(PointCloud2, topics.OBSTACLES, SENSOR_QOS)
    start_node('vo_avoider_node', '--ros-args', '-p', 'detection_range:=2000.0',
               '-p', 'status_period:=0.0')
    assert probe.spin_until(lambda: odom_pub.get_subscription_count() > 0
                            and cloud_pub.get_subscription_count() > 0
                            and ph_pub.get_subscription_count() > 0, timeout=30.0)
    plan = plan_path([(0.0, 0.0, 0.0), goal], 0.01)
    ph_pub.publish(segments_to_msg(plan.path.control_points))
    probe.spin_for(0.5)
    t0 = 100.0
    # obstacle 7 crosses the track (collides at ~14 s); row 9 has a NaN and row 11 a bad radius
    pos = np.array([[700.0, 350.0], [np.nan, 0.0], [100.0, 100.0]])
    vel = np.array([[0.0, -25.0], [0.0, 0.0], [0.0, 0.0]])
    rad = np.array([30.0, 5.0, -1.0])
    obstacles = make_obstacles([7, 9, 11], pos, vel, rad)
    _fly(probe, cloud_pub, odom_pub, obstacles, t0, steps=30, dt=0.05)
    assert probe.spin_until(lambda: len(got) >= 1, timeout=20.0)
    probe.spin_for(1.0)
    assert len(got) == 1, [interrupt_from_message(m) for m in got]
    msg = got[0]
    assert msg.header.frame_id == 'map'
    stamp, start, kappa, via = interrupt_from_message(msg)
    assert t0 - 1e-6 <= stamp <= t0 + 0.05 * 30 and len(via) >= 1
    assert start[1] == pytest.approx(0.0, abs=1e-9) and kappa == pytest.approx(0.0, abs=1e-12)
    # independent check: the requested path clears the obstacle by clearance_margin (5 m), by
    # the exact root-based separation, flown at 50 m/s from the decision stamp
    path = replan(start, kappa, via, goal, planning).path
    exact = min_distance_to_moving_circle(path, SPEED, stamp, pos[0] + vel[0] * (stamp - t0),
                                          vel[0], stamp, rad[0], 5.0)
    assert exact.margin >= 5.0
    assert path.max_abs_curvature() <= 0.01 * (1 + 1e-9)
    assert probe.spin_until(lambda: any(
        kv.key == 'dropped_non_finite' and int(kv.value) >= 1
        for m in status for s in m.status for kv in s.values), timeout=10.0)
    last = {kv.key: kv.value for s in status[-1].status if s.name == 'vo_avoider: decision'
            for kv in s.values}
    assert int(last['dropped_bad_radius']) >= 1
    assert int(last['interrupt_points_issued']) == 1
    assert int(last['path_mismatches']) == 0
    assert math.isfinite(float(last['predicted_clearance']))


def test_no_free_heading_publishes_a_flyable_recovery_and_says_so(start_node, probe):
    node = probe.node
    got, status = [], []
    ph_pub = node.create_publisher(Path, topics.PLANNED_PATH_PH, LATCHED_QOS)
    node.create_subscription(Path, topics.INTERRUPT_POINT, got.append, LATCHED_QOS)
    node.create_subscription(DiagnosticArray, topics.AVOIDER_STATUS, status.append, STATUS_QOS)
    odom_pub = node.create_publisher(Odometry, topics.ODOM, STATE_QOS)
    cloud_pub = node.create_publisher(PointCloud2, topics.OBSTACLES, SENSOR_QOS)
    start_node('vo_avoider_node', '--ros-args', '-p', 'detection_range:=900.0',
               '-p', 'status_period:=0.0')
    assert probe.spin_until(lambda: odom_pub.get_subscription_count() > 0
                            and cloud_pub.get_subscription_count() > 0
                            and ph_pub.get_subscription_count() > 0, timeout=30.0)
    goal = (1200.0, 0.0, 0.0)
    ph_pub.publish(segments_to_msg(plan_path([(0.0, 0.0, 0.0), goal], 0.01).path
                                   .control_points))
    probe.spin_for(0.5)
    # a ring of twelve obstacles converging on the UAV: no heading is free
    ang = np.radians(np.arange(0.0, 360.0, 30.0))
    pos = 160.0 * np.column_stack([np.cos(ang), np.sin(ang)])
    vel = -25.0 * np.column_stack([np.cos(ang), np.sin(ang)])
    obstacles = make_obstacles(list(range(12)), pos, vel, np.full(12, 20.0))
    t0 = 50.0
    _fly(probe, cloud_pub, odom_pub, obstacles, t0, steps=6, dt=0.02)
    assert probe.spin_until(lambda: got and any(
        st.message.startswith('RECOVERY') for m in status for st in m.status), timeout=30.0)
    _, start, kappa, via = interrupt_from_message(got[0])
    path = replan(start, kappa, via, goal, PlanningConfig()).path
    assert path is not None and path.max_abs_curvature() <= 0.01 * (1 + 1e-9)
    rec = [st for m in status for st in m.status if st.message.startswith('RECOVERY')][0]
    level = rec.level if isinstance(rec.level, int) else ord(rec.level)     # a byte field
    assert 'conflict-free heading' in rec.message and level == 2
