"""
ROS 2 node ``vo_avoider``: obstacle states and odometry in, interrupt points and status out.

Subscribes ``uav/odom`` (nav_msgs/Odometry; the course and ground speed come from its twist),
``obstacles`` (sensor_msgs/PointCloud2, layout in :mod:`uav_common.obstacles_ros`) and
``planned_path/ph`` (the exact PH segments being flown; the goal is their end). Publishes
``interrupt_point`` (nav_msgs/Path in ``map``, latched, stamped with the odometry the decision
was made on; layout in :mod:`uav_common.convert_ros`) and ``vo_avoider/status``
(DiagnosticArray). Every decision is :class:`vo_avoider.avoider.Avoider`'s; this file converts
messages. Every decision is made on an odometry message, with the obstacle states of
the same stamp (or, if they do not come within ``pair_wait`` wall seconds, the latest ones
propagated to its stamp at their constant velocities; counted as ``unpaired``).

Fleet intent (``traffic_vehicles``, with ``traffic_intent``): subscribes every other vehicle's
``/<name>/planned_path/ph`` (the exact segments, stamped as the plan), keeps its recent plans
(:class:`vo_avoider.intent.TrafficPaths`), acknowledges each path held on
``vo_avoider/intent`` (std_msgs/Header, frame_id the vehicle's name, stamped as the path;
reliable, transient local) and predicts that vehicle along the path whose stamp is the latest
before the odometry decided on.

Lockstep: after each decision it publishes a std_msgs/Header on ``vo_avoider/step`` stamped
with the odometry it answered, frame_id ``interrupt`` when it issued an interrupt point on that
step, so that the simulator can wait for it (docs/uav_bringup.md (uav-mission)).
"""

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header

from ph_planner.path import PHPath
from uav_common import topics
from uav_common.avoider_status import format_free_bands, status_values
from uav_common.convert_ros import (
    interrupt_message,
    msg_to_segments,
    odometry_course,
    refusal,
    stamp_to_seconds,
)
from uav_common.managed_ros import ManagedNode
from uav_common.node_main_ros import run_node
from uav_common.obstacles import TRAFFIC_ID_BASE, count_bad, split_valid
from uav_common.obstacles_ros import cloud_to_obstacles
from uav_common.params_ros import check_parameters, declare_from_schema
from uav_common.qos_ros import (
    INTENT_ACK_QOS,
    LATCHED_QOS,
    LATCHED_SUB_QOS,
    SENSOR_QOS,
    STATE_QOS,
    STATUS_QOS,
)
from vo_avoider.avoider import Avoider, ObstacleSet, Status, UavState
from vo_avoider.cones import ConeStatus
from vo_avoider.config import AvoiderConfig
from vo_avoider.intent import TrafficPaths

_SIDE_NAME = {1: 'anticlockwise', -1: 'clockwise', 0: 'none'}
#: [s] of wall time an odometry message waits for the planner's first path.
PATH_WAIT_S = 5.0
#: Obstacle clouds kept to pair with odometry.
CLOUD_HISTORY = 50
INTERRUPT_FRAME = topics.INTERRUPT_FRAME


def _kv(key, value):
    if isinstance(value, float):
        value = f'{value:.6g}'
    return KeyValue(key=key, value=str(value))


class AvoiderNode(ManagedNode):
    """The avoider node: a lifecycle node (:mod:`uav_common.managed_ros`)."""

    def __init__(self, autostart=None, **node_options):
        # node_options (cli_args, context, ...) let uav-container compose several nodes in one
        # process, each with its own ROS arguments
        super().__init__('vo_avoider', autostart=autostart, **node_options)

    def _configure(self):
        self._config = AvoiderConfig(**declare_from_schema(self, AvoiderConfig))
        self._watch_parameters(self._check_parameters, self._apply_parameters)
        self._avoider = Avoider(self._config)
        self._obstacles = None          # (good rows, stamp [s]) of the latest cloud
        self._clouds = {}               # stamp [ns] -> good rows
        self._pending = []              # (wall time [s], odometry) waiting for their cloud
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._unpaired = 0
        self._path = None
        self._path_fresh = True      # False from an interrupt until its path arrives
        self._dropped = {'non_finite': 0, 'bad_radius': 0, 'unknown_frame': 0,
                         'malformed': 0, 'odometry': 0, 'paths': 0, 'traffic_paths': 0}
        self._last_status = -math.inf
        self._issued = 0
        self._last_step = None
        self._intent_steps = 0       # decisions that predicted traffic along its path
        self._q_pub = self.create_lifecycle_publisher(Path, topics.INTERRUPT_POINT, LATCHED_QOS)
        self._status_pub = self.create_lifecycle_publisher(DiagnosticArray,
                                                           topics.AVOIDER_STATUS, STATUS_QOS)
        self._step_pub = self.create_lifecycle_publisher(Header, topics.AVOIDER_STEP, STATE_QOS)
        # fleet intent: traffic id -> vehicle name, for every other vehicle of the fleet
        c = self._config
        self._traffic_names = {TRAFFIC_ID_BASE + i: name.strip('/')
                               for i, name in enumerate(c.traffic_vehicles)
                               if name.strip('/')} if c.traffic_intent else {}
        self._traffic = TrafficPaths(self._traffic_names, PHPath.from_control_points) \
            if self._traffic_names else None
        self._intent_pub = self.create_lifecycle_publisher(
            Header, topics.AVOIDER_INTENT, INTENT_ACK_QOS) if self._traffic else None

    def _activate(self):
        # a steady-clock timer: sim time stands still while the simulator waits for our ack
        self.create_timer(0.01, self._on_pair_timeout, clock=self._wall)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, STATE_QOS)
        self.create_subscription(PointCloud2, topics.OBSTACLES, self._on_obstacles, SENSOR_QOS)
        self.create_subscription(Path, topics.PLANNED_PATH_PH, self._on_ph, LATCHED_SUB_QOS)
        for oid, name in self._traffic_names.items():
            self.create_subscription(
                Path, f'/{name}/{topics.PLANNED_PATH_PH}',
                lambda msg, oid=oid: self._on_traffic_ph(oid, msg), LATCHED_SUB_QOS)

    # -- parameters ---------------------------------------------------------------------
    def _check_parameters(self, params):
        return check_parameters(self._config, params)

    def _apply_parameters(self, params):
        self._config = self._config.updated({p.name: p.value for p in params})
        self._avoider.configure(self._config)

    # -- inputs -------------------------------------------------------------------------
    def _on_obstacles(self, msg):
        try:
            array, frame = cloud_to_obstacles(msg)
        except ValueError as err:
            self._dropped['malformed'] += 1
            self.get_logger().warn(f'obstacle cloud dropped: {err}',
                                   throttle_duration_sec=self._config.warn_period)
            return
        if frame != self._config.frame_id:
            self._dropped['unknown_frame'] += int(array.size)
            self.get_logger().warn(f'obstacle cloud in frame {frame!r} dropped (expected '
                                   f'{self._config.frame_id!r})',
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

    def _on_ph(self, msg):
        why = refusal(msg, min_poses=6, frame=self._config.frame_id)
        if why:
            self._dropped['paths'] += 1
            self.get_logger().warn(f'planned_path/ph ignored: {why}',
                                   throttle_duration_sec=self._config.warn_period)
            return
        try:
            path = PHPath.from_control_points(msg_to_segments(msg))
        except ValueError as err:
            self._dropped['paths'] += 1
            self.get_logger().warn(f'planned_path/ph ignored: {err}',
                                   throttle_duration_sec=self._config.warn_period)
            return
        self._path = path
        self._path_fresh = True

    def _on_traffic_ph(self, oid, msg):
        why = refusal(msg, min_poses=6, frame=self._config.frame_id)
        try:
            if why:
                raise ValueError(why)
            pair = self._traffic.add(oid, _ns(msg.header.stamp), msg_to_segments(msg))
        except Exception as err:  # noqa: BLE001 - a callback must never end the spin
            self._dropped['traffic_paths'] += 1
            self.get_logger().warn(f'{self._traffic_names[oid]} planned_path/ph ignored: '
                                   f'{err}', throttle_duration_sec=self._config.warn_period)
            return
        self._held_intent(oid, pair)

    def _held_intent(self, oid, pair):
        """Acknowledge another vehicle's path as held (lockstep)."""
        stamp_ns, _path = pair
        stamp = Header().stamp
        stamp.sec, stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        self._intent_pub.publish(Header(stamp=stamp, frame_id=self._traffic_names[oid]))

    def _on_odom(self, msg):
        why = refusal(msg, frame=self._config.frame_id)
        if why:                     # a stranger's message must not become a decision step
            self._dropped['odometry'] += 1
            self.get_logger().warn(f'odometry ignored: {why}',
                                   throttle_duration_sec=self._config.warn_period)
            return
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
            waited = now - t_wall
            # every step is decided on its own cloud, and on a path once the planner has one
            # (the simulator waits for our ack in lockstep, so waiting keeps runs
            # deterministic); a feed or a planner that stays silent is waited for only so long
            if rows is None and not (timeout and waited >= self._config.pair_wait):
                return
            if self._path is None and not (timeout and waited >= PATH_WAIT_S):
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
                                          frame_id=INTERRUPT_FRAME if issued
                                          else topics.STEP_FRAME))

    # -- decision -----------------------------------------------------------------------
    def _decide(self, msg, cloud):
        """Decide on one odometry message; return True when an interrupt point was issued."""
        cfg = self._config
        t, x, y, course, speed, yaw_rate = odometry_course(msg)
        if not np.all(np.isfinite([t, x, y, course, speed, yaw_rate])):
            raise ValueError('odometry holds a non-finite value')
        state = UavState(t, x, y, course, speed, yaw_rate / speed if speed > 1e-6 else 0.0)
        if cloud is None:
            obstacles = ObstacleSet.empty()
        else:
            obs, stamp = cloud
            dt = t - stamp         # propagate to the odometry stamp at constant velocity
            obstacles = ObstacleSet(obs['id'], np.stack([obs['x'] + obs['vx'] * dt,
                                                         obs['y'] + obs['vy'] * dt], axis=1),
                                    np.stack([obs['vx'], obs['vy']], axis=1), obs['radius'])
        mismatches = self._avoider.mismatches
        intent = self._traffic.intent_at(_ns(msg.header.stamp)) if self._traffic else None
        step = self._avoider.step(state, obstacles, self._path, self._path_fresh,
                                  intent=intent)
        self._last_step = step
        self._intent_steps += self._avoider.intent_along > 0
        if self._avoider.mismatches > mismatches:
            self.get_logger().warn(
                'the planner published another path than the one verified: check that '
                'ph_planner and vo_avoider share kappa_max, objective, eps_*_ratio, '
                'g2_replan, kappa_rate_max and safety_radius',
                throttle_duration_sec=self._config.warn_period)
        out = step.interrupt
        if out is not None:
            self._q_pub.publish(interrupt_message(msg.header.stamp, out.start, out.curvature,
                                                  out.via, self._config.frame_id, out.q_index))
            self._issued += 1
            self._path_fresh = False
            q = out.q
            self.get_logger().info(
                f'interrupt ({out.kind.value}) Q ({q[0]:.1f}, {q[1]:.1f}) heading '
                f'{math.degrees(out.q_heading):.1f} deg, {_SIDE_NAME[int(out.sense)]}, '
                f'{step.message}')
        reported = self._avoider.take_report()     # after the interrupt is out
        if out is not None or reported or t - self._last_status >= cfg.status_period:
            self._last_status = t
            self._status_pub.publish(self._status(msg, step))
        return out is not None

    def _status(self, msg, step):
        out = DiagnosticArray()
        out.header.stamp = msg.header.stamp
        top = DiagnosticStatus(name='vo_avoider: decision', hardware_id='')
        warn = (Status.CONFLICT, Status.AVOIDING)
        top.level = DiagnosticStatus.ERROR if step.status in (Status.RECOVERY,
                                                              Status.NO_SOLUTION) else \
            DiagnosticStatus.WARN if step.status in warn else DiagnosticStatus.OK
        status = step.status.value
        if step.paper is not None:
            status = f'paper: {step.message}'
        top.message = f'{status.upper()}: {step.message}' if step.paper is None else status
        values = [_kv('status', step.status.value), _kv('decision', self._config.decision),
                  _kv('obstacles_in_range', int(step.in_range)),
                  _kv('predicted_clearance', float(step.clearance)),
                  _kv('alerts', int(step.alerts)),
                  _kv('interrupt_points_issued', self._issued),
                  _kv('path_mismatches', self._avoider.mismatches),
                  _kv('turn_sense', int(self._avoider.sense))]
        if step.interrupt is not None:
            i = step.interrupt
            values += [_kv('kind', i.kind.value), _kv('side', _SIDE_NAME[int(i.sense)]),
                       _kv('heading_change', float(i.heading_change)),
                       _kv('verified_clearance', float(i.clearance)),
                       _kv('q_x', float(i.q[0])), _kv('q_y', float(i.q[1]))]
        if step.bands is not None:
            free = step.bands.conflict_intervals()
            values.append(_kv('free_bands', format_free_bands(free)[:900]))
        paper = step.paper
        if paper is not None:
            d = paper.decision
            values += [_kv('guidance_time', float(d.guidance_time)), _kv('alpha', float(d.alpha)),
                       _kv('side', _SIDE_NAME[d.side]), _kv('rule', d.rule),
                       _kv('colliding', int(np.count_nonzero(
                           d.report.status == ConeStatus.COLLIDING)))]
            v = paper.verification
            if v is not None:
                values += [_kv('printed_clearance', float(v.printed.clearance)),
                           _kv('printed_flyable', v.printed.flyable),
                           _kv('verified', v.cleared),
                           _kv('verified_clearance', float(v.best.clearance)),
                           _kv('verified_candidate', v.best.label)]
            elif paper.active is not None:
                values += [_kv('verified', paper.active.cleared),
                           _kv('verified_clearance', paper.active.clearance),
                           _kv('active_side', _SIDE_NAME[paper.active.side])]
        report = self._avoider.first_detection.report
        if report is not None:
            values += [_kv(k, v) for k, v in status_values(report).items()]
        if self._traffic is not None:
            values += [_kv('intent_vehicles', len(self._traffic.intent_at(
                            _ns(msg.header.stamp)))),
                        _kv('intent_steps', self._intent_steps)]
        values += [_kv(f'dropped_{k}', n) for k, n in self._dropped.items()]
        values.append(_kv('unpaired', self._unpaired))
        top.values = values
        out.status.append(top)
        return out


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


#: The node class, for uav-container (several nodes in one process).
NODE_CLASS = AvoiderNode


def main(args=None):
    return run_node(AvoiderNode, args, name='vo_avoider', description=__doc__,
                    schema=AvoiderConfig)
