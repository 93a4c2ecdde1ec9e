"""
uav-view's scene, without DDS: the decoders fill the scene state, the scene names every vehicle.

The scene is a foxglove.SceneUpdate (protobuf); entities are found by their id bytes
(SceneEntity.id is field 3: tag 0x1a, then the length).
"""

import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
import numpy as np
import pytest

from uav_common.obstacles import OBSTACLE_DTYPE
from uav_common.obstacles_ros import obstacles_to_cloud

pytest.importorskip('foxglove')


def _id(name):
    return b'\x1a' + bytes([len(name)]) + name.encode()


def test_the_decoders_fill_the_scene_state_from_each_topic():
    from builtin_interfaces.msg import Time

    from uav_bringup.view import SceneState
    from uav_bringup.view_ros import SCENE_TOPICS, scene_decoders

    s = SceneState(5.0)
    dec = scene_decoders(s)
    assert set(dec) == set(SCENE_TOPICS)
    rows = np.zeros(2, dtype=OBSTACLE_DTYPE)
    rows['id'] = [1, 2]
    rows['x'], rows['y'], rows['radius'] = [10.0, -40.0], [20.0, 5.0], [20.0, 3.0]
    dec['obstacles'](obstacles_to_cloud(rows, Time(sec=3), 'map'))
    assert s.obstacles.tolist() == [[10.0, 20.0, 20.0], [-40.0, 5.0, 3.0]]
    odom = Odometry()
    odom.pose.pose.position.x, odom.pose.pose.position.y = 7.0, -2.0
    odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(0.25), math.cos(0.25)
    odom.twist.twist.linear.x = 40.0
    dec['uav/odom'](odom)
    assert s.uav == pytest.approx((7.0, -2.0, 0.5))
    path = PathMsg()
    for i in range(3):
        p = PoseStamped()
        p.pose.position.x, p.pose.position.y = 10.0 * i, 1.0 * i
        path.poses.append(p)
    dec['planned_path'](path)
    assert s.path.tolist() == [[0.0, 0.0], [10.0, 1.0], [20.0, 2.0]]


def test_a_fleet_scene_names_each_vehicle_and_draws_the_world_once():
    from uav_bringup.view import SceneState, build_scene

    root, a, b = SceneState(5.0), SceneState(5.0), SceneState(5.0)
    root.on_obstacles([(50.0, 50.0, 20.0)])
    a.on_odom(0.0, 0.0, 0.0)
    b.on_odom(100.0, 50.0, 1.0)
    b.on_path([[0.0, 0.0], [10.0, 10.0]])
    data = build_scene({'': root, '/uav1': a, '/uav2': b}, 10**9).encode()
    for name in ('uav1/uav', 'uav2/uav', 'uav2/planned_path', 'obstacles'):
        assert _id(name) in data, name
    assert _id('uav') not in data          # the root has no odometry: no root vehicle
    assert data.count(_id('obstacles')) == 1
    single = build_scene(a, 10**9).encode()     # one vehicle: the plain ids, as before
    assert _id('uav') in single and b'uav1/' not in single
