"""
ROS 2 node ``backstep_tracker``: path in, odometry in, yaw-rate commands out.

Topics (names from :mod:`uav_common.topics`):

- subscribes ``planned_path`` (nav_msgs/Path, latched), ``planned_path/ph``
  (nav_msgs/Path of PH control points, stamped as its planned_path, latched; preferred when
  present) and
  ``uav/odom`` (nav_msgs/Odometry);
- publishes ``uav/cmd`` (geometry_msgs/TwistStamped, or Twist with ``plain_twist``: linear.x
  the speed, angular.z the yaw rate), ``tracker/errors`` (Float64MultiArray record
  t, x_e, y_e, psi_e, s, omega, goal_reached) and ``tracker/status``
  (diagnostic_msgs/DiagnosticArray).

Lockstep acknowledgement (``step_topic``, default ``tracker/step``; '' turns it off): a
std_msgs/Header, reliable and transient-local (depth 10). After each command answering an
odometry message it carries that odometry's stamp (frame_id ``'step'``); when the tracker has
taken a new path it carries the path's header stamp with frame_id ``'path'``. A path stamped S (a
replan answers an interrupt detected at S) is applied only once the odometry stamped S has
been answered, so the command of step S is computed with the old path and every later one with
the new path whatever the arrival order (lockstep determinism, docs/uav_bringup.md).
The exact
segments (``planned_path/ph``) carry the stamp of their plan, as its ``planned_path`` does, so
each is applied and acknowledged by its own stamp. ``path_source`` 'auto' follows the
segments once their publisher is seen; a mission sets 'ph', because at start-up the latched
planned_path can arrive before the graph shows the segments' publisher, and the first steps
would then be flown on the polyline in one run and on the exact path in the next.

Timing: with ``command_on_odom`` (default) one command is published for every odometry
message, stamped with its stamp (lockstep simulators wait for it), and the timer at ``rate``
only runs the watchdog; otherwise the timer publishes the commands. Watchdog: odometry older
than ``odom_timeout`` (node clock, so sim time with ``use_sim_time``) gives the safe command,
zero yaw rate at cruise speed, and a warning. Nothing non-finite is ever published.
"""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, Header

from backstep_tracker.config import TrackerConfig
from backstep_tracker.frenet import wrap_angle
from backstep_tracker.laws import Tracker, odometry_state
from backstep_tracker.reference import ExactPath, PolylinePath
from uav_common import convert_ros, topics
from uav_common.managed_ros import ManagedNode
from uav_common.node_main_ros import run_node
from uav_common.params_ros import check_parameters, declare_from_schema
from uav_common.qos_ros import (
    LATCHED_SUB_QOS,
    RECORD_PUB_QOS,
    STATE_QOS,
    STATUS_QOS,
)

#: tracker/errors: ``goal_reached`` is 1.0 once the tracker holds the end of its path (the
#: steps uav_common.flight_metrics leaves out of the cross-track figures), else 0.0.
ERROR_NAMES = ('t', 'x_e', 'y_e', 'psi_e', 's', 'omega', 'goal_reached')
#: Step acknowledgements (lockstep handshake with uav_sim); transient-local so that the first
#: path ack reaches a simulator that matches later.
STEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
PATH_FRAME = topics.PATH_FRAME

try:  # the exact PH path of the planner, when that package provides it
    from ph_planner.path import PHPath
except ImportError:  # pragma: no cover - depends on the installed planner
    PHPath = None


def odometry_to_vehicle(msg, previous):
    """
    Return (t, VehicleState, beta) from nav_msgs/Odometry.

    The course is yaw + atan2(v_y, v_x) of the body twist (the yaw below 0.5 m/s); the state
    is :func:`backstep_tracker.laws.odometry_state`'s (beta and its rate against ``previous``
    (t, beta) when given), as the evaluation builds it.

    """
    t, x, y, yaw, speed, _ = convert_ros.odometry_to_state(msg)
    lin = msg.twist.twist.linear
    course = float(wrap_angle(yaw + math.atan2(lin.y, lin.x))) if speed > 0.5 else yaw
    state, beta = odometry_state(t, x, y, yaw, course, speed, previous)
    return t, state, beta


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class TrackerNode(ManagedNode):
    """The tracker node: a lifecycle node (:mod:`uav_common.managed_ros`)."""

    def __init__(self, autostart=None, **node_options):
        # node_options (cli_args, context, ...) let uav-container compose several nodes in one
        # process, each with its own ROS arguments
        super().__init__('backstep_tracker', autostart=autostart, **node_options)

    def _configure(self):
        self._config = TrackerConfig(**declare_from_schema(self, TrackerConfig))
        self._watch_parameters(self._check_parameters, self._apply_parameters)
        self._tracker = Tracker(self._config)
        self._have_ph = False
        self._state = None          # latest VehicleState
        self._odom_t = None         # its stamp [s]
        self._odom_rx = None        # node-clock time of its reception [s]
        self._beta = None
        self._last = None           # last TrackerCommand
        self._warning = ''
        self._ticks = 0
        self._ignored = {}          # topic -> messages refused (convert_ros.refusal)
        self._refusal_said = {}     # topic -> monotonic time of its last refusal warning
        self._pending = None        # (path, kind, stamp) waiting for the odometry stamped so
        self._odom_ns = None        # stamp of the last odometry answered [ns]
        cmd_type = Twist if self._config.plain_twist else TwistStamped
        # transient local (topics.RECORD): a recorder matched late still gets the first
        # commands; the simulator's reader is volatile and takes only new ones
        self._cmd_pub = self.create_lifecycle_publisher(cmd_type, topics.CMD, RECORD_PUB_QOS)
        self._err_pub = self.create_lifecycle_publisher(Float64MultiArray,
                                                        topics.TRACKING_ERROR, RECORD_PUB_QOS)
        self._status_pub = self.create_lifecycle_publisher(DiagnosticArray,
                                                           topics.TRACKER_STATUS, STATUS_QOS)
        self._step_pub = (self.create_lifecycle_publisher(Header, self._config.step_topic,
                                                          STEP_QOS)
                          if self._config.step_topic else None)

    def _activate(self):
        self.create_subscription(Path, topics.PLANNED_PATH, self._on_path, LATCHED_SUB_QOS)
        self.create_subscription(Path, topics.PLANNED_PATH_PH, self._on_ph, LATCHED_SUB_QOS)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, STATE_QOS)
        self.create_timer(1.0 / self._config.rate, self._on_timer)

    # --- parameters -----------------------------------------------------------------------

    def _check_parameters(self, params):
        return check_parameters(self._config, params)

    def _apply_parameters(self, params):
        self._config = self._config.updated({p.name: p.value for p in params})
        self._tracker.set_config(self._config)

    # --- inputs ---------------------------------------------------------------------------

    def _take_path(self, path, kind, stamp=None):
        """Apply a path now or, once flying, after the odometry stamped ``stamp`` is answered."""
        self._pending = (path, kind, stamp)
        self._apply_pending()

    def _apply_pending(self):
        if self._pending is None:
            return
        path, kind, stamp = self._pending
        flying = self._tracker.path is not None and self._odom_ns is not None
        if flying and (stamp is None or self._odom_ns < _ns(stamp)):
            return  # a replacement: wait for its stamp and for the step it answers
        self._pending = None
        self._tracker.set_path(path, self._state)
        self.get_logger().info(f'new {kind} path, {path.length:.1f} m')
        if stamp is not None:
            self._ack_path(stamp)

    def _on_path(self, msg):
        # a stranger's message (no poses, another frame) is refused and counted; the stamp is
        # not checked (a new mission starts its clock at 0)
        why = convert_ros.refusal(msg, min_poses=2, frame=self._config.frame_id)
        if why:
            self._refuse('planned_path', why)
            return
        if self._follows_ph():
            return          # the exact segments of the same plan are followed, stamped alike
        try:
            samples = convert_ros.path_to_array(msg)
            self._take_path(PolylinePath(samples, chord=self._config.polyline_chord),
                            'polyline', msg.header.stamp)
        except Exception as err:  # noqa: BLE001 - a callback must never end the spin
            self.get_logger().error(f'planned_path ignored: {err}', throttle_duration_sec=2.0)

    def _refuse(self, topic, why):
        """Count and warn about a message of ``topic`` refused by ``convert_ros.refusal``."""
        self._ignored[topic] = self._ignored.get(topic, 0) + 1
        # throttled per topic (rclpy throttles per call site: one topic's warnings would hide
        # the other's)
        now = time.monotonic()
        if now - self._refusal_said.get(topic, -math.inf) >= 2.0:
            self._refusal_said[topic] = now
            self.get_logger().warn(f'{topic} ignored: {why} ({self._ignored[topic]} so far)')

    def _follows_ph(self):
        """Say whether the exact segments are followed (planned_path then only stamps them)."""
        source = self._config.path_source
        return source == 'ph' or (source == 'auto' and (
            self._have_ph or self.count_publishers(topics.PLANNED_PATH_PH) > 0))

    def _on_ph(self, msg):
        if self._config.path_source == 'polyline':
            return
        why = convert_ros.refusal(msg, min_poses=6, frame=self._config.frame_id)
        if why:
            self._refuse('planned_path/ph', why)
            return
        try:
            cp = convert_ros.msg_to_segments(msg)
            if PHPath is None:
                pts = cp.reshape(-1, 2)
                self._take_path(PolylinePath(pts, chord=self._config.polyline_chord),
                                'PH control-polygon (no ph_planner.path)', msg.header.stamp)
                return
            path = ExactPath(PHPath.from_control_points(cp))
            self._take_path(path, 'exact PH', msg.header.stamp)
            self._have_ph = True
        except Exception as err:  # noqa: BLE001 - a callback must never end the spin
            self.get_logger().error(f'planned_path/ph ignored: {err}', throttle_duration_sec=2.0)

    def _on_odom(self, msg):
        why = convert_ros.refusal(msg, frame=self._config.frame_id)
        if why:
            self._refuse('odometry', why)
            return
        try:
            prev = None if self._odom_t is None else (self._odom_t, self._beta)
            t, state, beta = odometry_to_vehicle(msg, prev)
        except Exception as err:  # noqa: BLE001 - a callback must never end the spin
            self.get_logger().error(f'odometry ignored: {err}', throttle_duration_sec=2.0)
            return
        self._state, self._odom_t, self._beta = state, t, beta
        self._odom_rx = self._now()
        if self._config.command_on_odom:
            self._publish(self._compute(t), msg.header.stamp)
            if self._step_pub is not None:
                self._step_pub.publish(Header(stamp=msg.header.stamp, frame_id=topics.STEP_FRAME))
        self._odom_ns = _ns(msg.header.stamp)
        pending = self._pending
        if pending is not None:
            self._apply_pending()

    def _ack_path(self, stamp):
        if self._step_pub is not None:
            self._step_pub.publish(Header(stamp=stamp, frame_id=PATH_FRAME))

    # --- outputs --------------------------------------------------------------------------

    def _now(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _compute(self, t):
        """Return (omega, speed); records the tracker output and warnings."""
        cfg = self._config
        if self._tracker.path is None:
            self._warning = 'no path yet: safe command'
            self.get_logger().warn(self._warning, throttle_duration_sec=2.0)
            return 0.0, cfg.cruise_speed
        try:
            cmd = self._tracker.step(self._state, t)
        except Exception as err:  # noqa: BLE001 - any failure gives the safe command
            self._warning = f'command failed ({err}): safe command'
            self.get_logger().error(self._warning, throttle_duration_sec=1.0)
            return 0.0, cfg.cruise_speed
        self._last = cmd
        self._warning = '; '.join(cmd.warnings)
        row = [t, cmd.x_e, cmd.y_e, cmd.psi_e, cmd.s, cmd.omega, float(cmd.goal_reached)]
        if all(math.isfinite(v) for v in row):
            self._err_pub.publish(convert_ros.record_to_msg(ERROR_NAMES, row))
        return cmd.omega, cmd.speed

    def _publish(self, command, stamp=None):
        omega, speed = command
        if not (math.isfinite(omega) and math.isfinite(speed)):
            omega, speed = 0.0, self._config.cruise_speed
        twist = Twist()
        twist.linear.x = float(speed)
        twist.angular.z = float(omega)
        if self._config.plain_twist:
            self._cmd_pub.publish(twist)
            return
        msg = TwistStamped()
        msg.header.stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        msg.header.frame_id = 'base_link'
        msg.twist = twist
        self._cmd_pub.publish(msg)

    def _on_timer(self):
        try:
            self._ticks += 1
            now = self._now()
            stale = self._odom_rx is not None and now - self._odom_rx > self._config.odom_timeout
            if stale:
                self._warning = (f'odometry {now - self._odom_rx:.2f} s old: safe command '
                                 '(zero yaw rate, cruise speed)')
                self.get_logger().warn(self._warning, throttle_duration_sec=2.0)
                self._publish((0.0, self._config.cruise_speed))
            elif self._state is not None and not self._config.command_on_odom:
                self._publish(self._compute(now))
            if self._ticks % max(1, int(self._config.rate / 5.0)) == 0:
                self._publish_status(stale)
        except Exception as err:  # noqa: BLE001 - a callback must never end the spin
            self.get_logger().error(f'timer: {err}', throttle_duration_sec=1.0)

    def _publish_status(self, stale):
        cmd = self._last
        st = DiagnosticStatus()
        st.name = 'backstep_tracker'
        st.hardware_id = 'uav'
        ok = not stale and self._tracker.path is not None and self._state is not None
        st.level = DiagnosticStatus.OK if ok and not self._warning else DiagnosticStatus.WARN
        st.message = self._warning or ('tracking' if ok else 'waiting for odometry/path')
        values = {'law': self._config.law,
                  'goal_reached': str(bool(cmd and cmd.goal_reached)).lower(),
                  'odom_stale': str(bool(stale)).lower(),
                  'path_kind': 'exact' if self._have_ph else (
                      'polyline' if self._tracker.path is not None else 'none')}
        for topic, n in self._ignored.items():
            values[f'ignored_{topic}'] = str(n)
        if cmd is not None:
            values.update({'saturated': str(cmd.saturated).lower(), 's': f'{cmd.s:.3f}',
                           'y_e': f'{cmd.y_e:.4f}'})
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [st]
        self._status_pub.publish(msg)


#: The node class, for uav-container (several nodes in one process).
NODE_CLASS = TrackerNode


def main(args=None):
    return run_node(TrackerNode, args, name='backstep_tracker', description=__doc__,
                    schema=TrackerConfig)


if __name__ == '__main__':
    raise SystemExit(main())
