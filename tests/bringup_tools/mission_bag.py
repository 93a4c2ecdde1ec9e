"""
A synthetic mission bag written with rosbags (no ROS graph): the topics ``uav-bag plot`` reads.

The numbers are made up but shaped like the paper's section 5 mission: a planned path, a
replanned one through Q = (215, 200), a flown path, one moving obstacle, an interrupt point and
tracker error records. Every value is kept so that tests can compare the tool's output with it.
"""

from dataclasses import dataclass
import math

import numpy as np
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from uav_common.obstacles import OBSTACLE_DTYPE

ERROR_NAMES = ('t', 'x_e', 'y_e', 'psi_e', 's', 'omega')
DT = 0.1            # [s] odometry and error period
N_STEPS = 120
T_INTERRUPT = 4.0   # [s] an odometry sample time, so the detection point is that sample


def _qos(durability):
    inf = QosTime(9223372036, 854775807)
    return Qos(QosHistory.KEEP_LAST, 1 if durability == 'latched' else 10,
               QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if durability == 'latched'
               else QosDurability.VOLATILE, inf, inf, QosLiveliness.AUTOMATIC, inf, False)


@dataclass
class MissionTruth:
    planned: np.ndarray      # (n, 3) x, y, yaw
    replanned: np.ndarray
    odom: np.ndarray         # (m, 4) t, x, y, yaw
    obstacles: np.ndarray    # (k, 5) t, id, x, y, radius
    interrupt: np.ndarray    # (3,) t, x, y
    errors: np.ndarray       # (m, 6) rows in ERROR_NAMES order
    counts: dict


def _path(p0, p1, n):
    s = np.linspace(0.0, 1.0, n)
    xy = np.outer(1 - s, p0) + np.outer(s, p1) + np.column_stack([30 * np.sin(math.pi * s),
                                                                  np.zeros(n)])
    d = np.gradient(xy, axis=0)
    return np.column_stack([xy, np.arctan2(d[:, 1], d[:, 0])])


def write_mission_bag(path):
    """Write the synthetic mission bag to ``path``; return its :class:`MissionTruth`."""
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    Time, Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']
    Point, Quat = T['geometry_msgs/msg/Point'], T['geometry_msgs/msg/Quaternion']
    Pose, PoseStamped = T['geometry_msgs/msg/Pose'], T['geometry_msgs/msg/PoseStamped']
    PoseCov, Twist = T['geometry_msgs/msg/PoseWithCovariance'], T['geometry_msgs/msg/Twist']
    TwistCov, Vec3 = T['geometry_msgs/msg/TwistWithCovariance'], T['geometry_msgs/msg/Vector3']
    Odometry, Path = T['nav_msgs/msg/Odometry'], T['nav_msgs/msg/Path']
    PointCloud2, PointField = T['sensor_msgs/msg/PointCloud2'], T['sensor_msgs/msg/PointField']
    MultiArray = T['std_msgs/msg/Float64MultiArray']
    Layout, Dim = T['std_msgs/msg/MultiArrayLayout'], T['std_msgs/msg/MultiArrayDimension']

    def header(t):
        sec, nsec = divmod(int(round(t * 1e9)), 10**9)
        return Header(stamp=Time(sec=sec, nanosec=nsec), frame_id='map')

    def pose(x, y, yaw):
        return Pose(position=Point(x=float(x), y=float(y), z=0.0),
                    orientation=Quat(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))

    def path_msg(t, rows):
        return Path(header=header(t),
                    poses=[PoseStamped(header=header(t), pose=pose(*r)) for r in rows])

    planned = _path(np.array([0.0, 0.0]), np.array([200.0, 500.0]), 60)
    replanned = _path(np.array([150.0, 180.0]), np.array([200.0, 500.0]), 40)
    replanned[0, :2] = [215.0, 200.0]
    # times as a header stamp decodes them (sec + 1e-9 nanosec), so they round-trip exactly
    ns = np.arange(N_STEPS) * int(round(DT * 1e9))
    t = ns // 10**9 + 1e-9 * (ns % 10**9)
    odom = np.column_stack([t, 2.0 * t**1.5 + 1.0, 40.0 * t, np.full_like(t, 0.3)])
    obstacles, clouds = [], []
    for k in range(0, N_STEPS, 2):
        tk = t[k]
        arr = np.zeros(1, dtype=OBSTACLE_DTYPE)
        arr['id'], arr['x'], arr['y'] = 3, 300.0 - 30.0 * tk, 150.0 + 2.0 * tk
        arr['vx'], arr['vy'], arr['radius'] = -30.0, 2.0, 20.0
        obstacles.append((tk, 3.0, arr['x'][0], arr['y'][0], 20.0))
        fields = [PointField(name=n, offset=OBSTACLE_DTYPE.fields[n][1],
                             datatype=6 if n == 'id' else 8, count=1)
                  for n in OBSTACLE_DTYPE.names]
        clouds.append((tk, PointCloud2(
            header=header(tk), height=1, width=1, fields=fields, is_bigendian=False,
            point_step=OBSTACLE_DTYPE.itemsize, row_step=OBSTACLE_DTYPE.itemsize,
            data=np.frombuffer(arr.tobytes(), dtype=np.uint8), is_dense=True)))
    errors = np.column_stack([t, 0.5 * np.cos(t), 2.0 * np.exp(-t) - 0.1, 0.05 * np.sin(3 * t),
                              50.0 * t, 0.02 * np.cos(2 * t)])
    interrupt = np.array([T_INTERRUPT, 215.0, 200.0])

    counts = {}
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        def conn(topic, typ, durability='state'):
            return w.add_connection(topic, typ, typestore=store,
                                    offered_qos_profiles=[_qos(durability)])

        c_path = conn('/planned_path', 'nav_msgs/msg/Path', 'latched')
        c_odom = conn('/uav/odom', 'nav_msgs/msg/Odometry')
        c_obs = conn('/obstacles', 'sensor_msgs/msg/PointCloud2')
        c_q = conn('/interrupt_point', 'nav_msgs/msg/Path', 'latched')
        c_err = conn('/tracker/errors', 'std_msgs/msg/Float64MultiArray')
        c_other = conn('/uav/cmd', 'geometry_msgs/msg/TwistStamped')

        def put(c, t_s, msg):
            w.write(c, int(round((1000.0 + t_s) * 1e9)),
                    store.serialize_cdr(msg, c.msgtype))
            counts[c.topic] = counts.get(c.topic, 0) + 1

        put(c_path, 0.0, path_msg(0.0, planned))
        clouds_iter = iter(clouds)
        next_cloud = next(clouds_iter, None)
        for i in range(N_STEPS):
            ti = t[i]
            put(c_odom, ti, Odometry(
                header=header(ti), child_frame_id='base_link',
                pose=PoseCov(pose=pose(*odom[i, 1:]), covariance=np.zeros(36)),
                twist=TwistCov(twist=Twist(linear=Vec3(x=50.0, y=0.0, z=0.0),
                                           angular=Vec3(x=0.0, y=0.0, z=0.0)),
                               covariance=np.zeros(36))))
            if next_cloud is not None and next_cloud[0] <= ti:
                put(c_obs, ti, next_cloud[1])
                next_cloud = next(clouds_iter, None)
            put(c_err, ti, MultiArray(
                layout=Layout(dim=[Dim(label=','.join(ERROR_NAMES), size=6, stride=6)],
                              data_offset=0),
                data=errors[i].copy()))
            put(c_other, ti, T['geometry_msgs/msg/TwistStamped'](
                header=header(ti), twist=Twist(linear=Vec3(x=50.0, y=0.0, z=0.0),
                                               angular=Vec3(x=0.0, y=0.0, z=0.1))))
            if abs(ti - T_INTERRUPT) < 1e-9:
                put(c_q, ti, path_msg(ti, [odom[i, 1:], (215.0, 200.0, 1.2)]))
                put(c_path, ti + 1e-3, path_msg(ti, replanned))
    return MissionTruth(planned, replanned, odom, np.array(obstacles), interrupt, errors,
                        counts)
