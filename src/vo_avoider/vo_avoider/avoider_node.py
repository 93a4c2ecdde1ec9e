"""
ROS 2 node ``vo_avoider``: obstacle states and odometry in, interrupt points and status out.

Subscribes ``uav/odom`` (nav_msgs/Odometry), ``obstacles`` (sensor_msgs/PointCloud2, layout in
:mod:`uav_common.obstacles_ros`), ``planned_path`` (nav_msgs/Path, for the goal) and
``planned_path/ph`` (exact PH segments). Publishes ``interrupt_point`` (PoseStamped in ``map``,
latched, stamped with the odometry the decision was made on) and ``vo_avoider/status``
(DiagnosticArray). Every decision is made on an odometry message, with the obstacle states of
the same stamp (or, if they do not come within ``pair_wait`` wall seconds, the latest ones
propagated to its stamp at their constant velocities; counted as ``unpaired``).

Lockstep: after each decision it publishes a std_msgs/Header on ``vo_avoider/step`` stamped
with the odometry it answered, frame_id ``interrupt`` when it issued an interrupt point on that
step, so that the simulator can wait for it (README.md (uav-mission)).
"""

from dataclasses import fields
import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64MultiArray, Header

from ph_planner.path import PHPath
from uav_common import topics
from uav_common.convert_ros import (
    msg_to_segments,
    odometry_to_state,
    path_to_array,
    pose_stamped,
    stamp_to_seconds,
)
from uav_common.node_main_ros import run_node
from uav_common.obstacles import OBSTACLE_FRAME, count_bad, split_valid
from uav_common.obstacles_ros import cloud_to_obstacles
from uav_common.params_ros import check_parameters
from uav_common.qos_ros import LATCHED_QOS, SENSOR_QOS, STATE_QOS, STATUS_QOS
from vo_avoider.cones import ConeStatus
from vo_avoider.config import AvoiderConfig
from vo_avoider.threats import ThreatTracker

_SIDE_NAME = {1: 'anticlockwise', -1: 'clockwise', 0: 'none'}
#: [s] of wall time an odometry message waits for the obstacle cloud of its own stamp.
PAIR_WAIT_S = 0.05
#: Obstacle clouds kept to pair with odometry.
CLOUD_HISTORY = 50
INTERRUPT_FRAME = 'interrupt'
#: [m] sample spacing of the cached path used to locate the UAV on the path.
LOCATE_SPACING = 1.0


def _kv(key, value):
    if isinstance(value, float):
        value = f'{value:.6g}'
    return KeyValue(key=key, value=str(value))


class AvoiderNode(Node):

    def __init__(self):
        super().__init__('vo_avoider')
        self._config = AvoiderConfig(**self._declare_from(AvoiderConfig()))
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._tracker = ThreatTracker(self._config)
        self._obstacles = None          # (good rows, stamp [s]) of the latest cloud
        self._clouds = {}               # stamp [ns] -> good rows
        self._pending = []              # (wall time [s], odometry) waiting for their cloud
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._unpaired = 0
        self._path = None
        self._path_samples = None
        self._path_fresh = False     # a path arrived after the last interrupt point
        self._goal = None
        self._dropped = {'non_finite': 0, 'bad_radius': 0, 'unknown_frame': 0,
                         'malformed': 0}
        self._last_status = -math.inf
        self._issued = 0
        self._last_step = None
        self._q_pub = self.create_publisher(PoseStamped, topics.INTERRUPT_POINT,
                                            LATCHED_QOS)
        self._status_pub = self.create_publisher(DiagnosticArray, topics.AVOIDER_STATUS,
                                                 STATUS_QOS)
        self._step_pub = self.create_publisher(Header, topics.AVOIDER_STEP, STATE_QOS)
        # a steady-clock timer: sim time stands still while the simulator waits for our ack
        self.create_timer(0.01, self._on_pair_timeout, clock=self._wall)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, STATE_QOS)
        self.create_subscription(PointCloud2, topics.OBSTACLES, self._on_obstacles, SENSOR_QOS)
        self.create_subscription(Path, topics.PLANNED_PATH, self._on_path, LATCHED_QOS)
        self.create_subscription(Float64MultiArray, topics.PLANNED_PATH_PH, self._on_ph,
                                 LATCHED_QOS)

    # -- parameters ---------------------------------------------------------------------
    def _declare_from(self, defaults):
        values = {}
        for f in fields(defaults):
            doc = f.metadata['doc']
            kwargs = {'description': doc, 'read_only': f.metadata['read_only']}
            if 'range' in f.metadata:
                lo, hi = f.metadata['range']
                kwargs['floating_point_range'] = [FloatingPointRange(from_value=float(lo),
                                                                     to_value=float(hi))]
            elif 'choices' in f.metadata:
                kwargs['description'] = f'{doc}; one of {", ".join(f.metadata["choices"])}'
            values[f.name] = self.declare_parameter(
                f.name, getattr(defaults, f.name), ParameterDescriptor(**kwargs)).value
        return values

    def _check_parameters(self, params):
        return check_parameters(self._config, params)

    def _apply_parameters(self, params):
        self._config = self._config.updated({p.name: p.value for p in params})
        self._tracker.config = self._config

    # -- inputs -------------------------------------------------------------------------
    def _on_obstacles(self, msg):
        try:
            array, frame = cloud_to_obstacles(msg)
        except ValueError as err:
            self._dropped['malformed'] += 1
            self.get_logger().warn(f'obstacle cloud dropped: {err}',
                                   throttle_duration_sec=self._config.warn_period)
            return
        if frame != OBSTACLE_FRAME:
            self._dropped['unknown_frame'] += int(array.size)
            self.get_logger().warn(f'obstacle cloud in frame {frame!r} dropped (expected '
                                   f'{OBSTACLE_FRAME!r})',
                                   throttle_duration_sec=self._config.warn_period)
            return
        good, bad = split_valid(array)
        if bad.size:
            counts = count_bad(bad)
            self._dropped['non_finite'] += counts['non_finite']
            self._dropped['bad_radius'] += counts['bad_radius']
            self.get_logger().warn(f'{bad.size} bad obstacle row(s) dropped (ids '
                                   f'{bad["id"].tolist()}): NaN/inf or radius <= 0',
                                   throttle_duration_sec=self._config.warn_period)
        stamp = stamp_to_seconds(msg.header.stamp)
        self._obstacles = (good, stamp)
        self._clouds[_ns(msg.header.stamp)] = good
        while len(self._clouds) > CLOUD_HISTORY:
            self._clouds.pop(min(self._clouds))
        self._run_pending(timeout=False)

    def _on_path(self, msg):
        if msg.poses:
            self._goal = path_to_array(msg)[-1]

    def _on_ph(self, msg):
        try:
            path = PHPath.from_control_points(msg_to_segments(msg))
        except ValueError as err:
            self.get_logger().warn(f'planned_path/ph ignored: {err}',
                                   throttle_duration_sec=self._config.warn_period)
            return
        self._path = path
        self._path_samples = path.sample(LOCATE_SPACING)
        self._path_fresh = True
        self._goal = path.end_pose()

    def _on_odom(self, msg):
        self._pending.append((self._wall.now().nanoseconds * 1e-9, msg))
        self._run_pending(timeout=False)

    def _on_pair_timeout(self):
        if self._pending:
            self._run_pending(timeout=True)

    def _run_pending(self, timeout):
        """Decide on the waiting odometry, in order, once its own cloud is here (or waited)."""
        now = self._wall.now().nanoseconds * 1e-9
        while self._pending:
            t_wall, msg = self._pending[0]
            rows = self._clouds.get(_ns(msg.header.stamp))
            if rows is None and self._obstacles is not None and \
                    not (timeout and now - t_wall >= PAIR_WAIT_S):
                return
            self._pending.pop(0)
            if rows is not None:
                cloud = (rows, stamp_to_seconds(msg.header.stamp))
            else:
                cloud = self._obstacles
                if cloud is not None:
                    self._unpaired += 1
            issued = False
            try:
                issued = self._decide(msg, cloud)
            except Exception as err:  # noqa: BLE001 - never end the spin; the step is acked
                self.get_logger().error(f'decision skipped: {err!r}',
                                        throttle_duration_sec=self._config.warn_period)
            self._step_pub.publish(Header(stamp=msg.header.stamp,
                                          frame_id=INTERRUPT_FRAME if issued else ''))

    def _locate(self, x, y):
        """Arc length [m] of the cached path's point nearest (x, y) (1 m samples, refined)."""
        smp = self._path_samples
        i = int(np.argmin((smp[:, 1] - x) ** 2 + (smp[:, 2] - y) ** 2))
        best = smp[i, 0]
        for j in (i - 1, i):   # project onto the two neighbouring chords
            if 0 <= j < len(smp) - 1:
                a, b = smp[j, 1:3], smp[j + 1, 1:3]
                d = b - a
                u = float(np.clip(np.dot((x, y) - a, d) / max(np.dot(d, d), 1e-300), 0, 1))
                q = a + u * d
                s = smp[j, 0] + u * (smp[j + 1, 0] - smp[j, 0])
                if math.hypot(q[0] - x, q[1] - y) < math.hypot(
                        *(self._path.evaluate(best)[:2] - np.array([x, y]))):
                    best = s
        return float(best)

    # -- decision -----------------------------------------------------------------------
    def _decide(self, msg, cloud):
        """Decide on one odometry message; return True when an interrupt point was issued."""
        cfg = self._config
        t, x, y, yaw, speed, yaw_rate = odometry_to_state(msg)
        if not np.all(np.isfinite([t, x, y, yaw, speed, yaw_rate])):
            raise ValueError('odometry holds a non-finite value')
        if speed < cfg.min_speed:
            speed = cfg.speed
        if cloud is None:
            return False
        obs, stamp = cloud
        dt = t - stamp
        pos = np.stack([obs['x'] + obs['vx'] * dt, obs['y'] + obs['vy'] * dt], axis=1)
        vel = np.stack([obs['vx'], obs['vy']], axis=1)
        rad = obs['radius'] + cfg.safety_radius
        path, path_s = None, 0.0
        if self._path is not None:
            path = self._path
            path_s = self._locate(x, y)
        step = self._tracker.step(t, (x, y, yaw), speed, obs['id'], pos, vel, rad,
                                  goal=self._goal, kappa_start=yaw_rate / speed, path=path,
                                  path_time=math.inf if self._path_fresh else -math.inf,
                                  path_s=path_s)
        self._last_step = step
        if step.issued is not None:
            q, hq = step.issued.q, step.issued.q_heading
            self._q_pub.publish(pose_stamped(q[0], q[1], hq, msg.header.stamp, 'map'))
            self._issued += 1
            self._path_fresh = False
            self.get_logger().info(
                f'interrupt point ({q[0]:.1f}, {q[1]:.1f}) heading {math.degrees(hq):.1f} deg, '
                f'{_SIDE_NAME[step.issued.side]}, reason {step.reason}, clearance '
                f'{step.issued.clearance:.2f} m')
        if step.issued is not None or t - self._last_status >= cfg.status_period:
            self._last_status = t
            self._status_pub.publish(self._status(msg, step, obs['id'], pos))
        return step.issued is not None

    def _status(self, msg, step, ids, pos):
        cfg = self._config
        d = step.decision
        out = DiagnosticArray()
        out.header.stamp = msg.header.stamp
        mask = np.hypot(pos[:, 0] - msg.pose.pose.position.x,
                        pos[:, 1] - msg.pose.pose.position.y) <= cfg.detection_range
        in_ids = np.asarray(ids)[mask]
        rep = d.report
        for j, oid in enumerate(in_ids):
            st = DiagnosticStatus(name=f'vo_avoider: obstacle {int(oid)}', hardware_id='')
            status = ConeStatus(int(rep.status[j]))
            st.level = DiagnosticStatus.WARN if status in (ConeStatus.COLLIDING,) else \
                DiagnosticStatus.ERROR if status == ConeStatus.INSIDE else DiagnosticStatus.OK
            st.message = status.name.lower()
            st.values = [_kv('time_to_collision', float(rep.time_to_collision[j])),
                         _kv('miss_distance', float(rep.miss_distance[j])),
                         _kv('psi_i', float(d.psi_i[j])), _kv('phi_i', float(d.phi_i[j]))]
            out.status.append(st)
        top = DiagnosticStatus(name='vo_avoider: decision', hardware_id='')
        v = step.verification
        active = step.active
        top.level = DiagnosticStatus.OK
        if d.needed and (v is None or not v.cleared):
            top.level = DiagnosticStatus.WARN
        top.message = step.reason
        values = [_kv('obstacles_in_range', int(in_ids.size)),
                  _kv('colliding', int(np.count_nonzero(rep.status == ConeStatus.COLLIDING))),
                  _kv('guidance_time', float(d.guidance_time)), _kv('alpha', float(d.alpha)),
                  _kv('side', _SIDE_NAME[d.side]), _kv('rule', d.rule),
                  _kv('interrupt_points_issued', self._issued)]
        if v is not None:
            values += [_kv('printed_clearance', float(v.printed.clearance)),
                       _kv('printed_flyable', v.printed.flyable),
                       _kv('verified', v.cleared),
                       _kv('verified_clearance', float(v.best.clearance)),
                       _kv('verified_candidate', v.best.label)]
        elif active is not None:
            values += [_kv('verified', active.cleared),
                       _kv('verified_clearance', active.clearance),
                       _kv('active_side', _SIDE_NAME[active.side])]
        values += [_kv(f'dropped_{k}', n) for k, n in self._dropped.items()]
        values.append(_kv('unpaired', self._unpaired))
        top.values = values
        out.status.append(top)
        return out


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def main(args=None):
    return run_node(AvoiderNode, args, name='vo_avoider', description=__doc__,
                    schema=AvoiderConfig)
