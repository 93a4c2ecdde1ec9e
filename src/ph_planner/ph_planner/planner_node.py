"""
ROS 2 node ``ph_planner``: curvature-bounded PH paths on ``planned_path`` and ``planned_path/ph``.

Subscribes ``goal_pose`` (plan from the current pose to a new goal), ``interrupt_point``
(nav_msgs/Path: replan detection pose -> via poses -> goal, layout in
:mod:`uav_common.convert_ros`) and ``uav/odom`` (the current pose, for a new goal). Publishes,
latched: the sampled path (nav_msgs/Path), the exact segments (nav_msgs/Path of the control
points, stamped as the sampled path) and a DiagnosticArray status. Every decision is
:class:`ph_planner.replan.Planner`'s; this file converts messages. A request that cannot be
planned keeps the last good path and says why on the status.
"""


from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
import numpy as np

from ph_planner.config import PlannerConfig
from ph_planner.replan import Planner
from ph_planner.safety import min_distance_to_circle
from uav_common import topics
from uav_common.convert_ros import (
    interrupt_from_message,
    odometry_course,
    path_message,
    pose_stamped_to_array,
    segments_to_msg,
)
from uav_common.managed_ros import ManagedNode
from uav_common.node_main_ros import run_node
from uav_common.params_ros import check_parameters, declare_from_schema
from uav_common.qos_ros import COMMAND_QOS, LATCHED_QOS, LATCHED_SUB_QOS, STATE_QOS

#: [m] odometry farther from the origin is dropped: the range of start_x, goal_x (config.py).
POSITION_LIMIT = 1e7


class PlannerNode(ManagedNode):
    """The planner node: a lifecycle node (:mod:`uav_common.managed_ros`)."""

    def __init__(self, autostart=None, **node_options):
        # node_options (cli_args, context, ...) let uav-container compose several nodes in one
        # process, each with its own ROS arguments
        super().__init__('ph_planner', autostart=autostart, **node_options)

    def _configure(self):
        self._config = PlannerConfig(**declare_from_schema(self, PlannerConfig))
        self._watch_parameters(self._check_parameters, self._apply_parameters)
        cfg = self._config
        nominal = (cfg.nominal_eps_start, cfg.nominal_eps_goal) \
            if cfg.nominal_eps_start > 0 else None
        self._planner = Planner(cfg.planning(), cfg.goal, nominal_eps=nominal,
                                nominal_via=cfg.via,
                                start_curvature=0.0 if cfg.first_plan_g2 else None)
        self._pose = None             # latest odometry pose (x, y, course)
        self._last_error = ''
        self._path_pub = self.create_lifecycle_publisher(Path, topics.PLANNED_PATH, LATCHED_QOS)
        self._ph_pub = self.create_lifecycle_publisher(Path, topics.PLANNED_PATH_PH, LATCHED_QOS)
        self._status_pub = self.create_lifecycle_publisher(DiagnosticArray,
                                                           topics.PLANNER_STATUS, LATCHED_QOS)

    def _activate(self):
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, STATE_QOS)
        # reliable volatile: matches RViz's and uav-topic's volatile publishers as well as a
        # latched one (a transient-local subscription would refuse the volatile ones)
        self.create_subscription(PoseStamped, topics.GOAL_POSE, self._on_goal, COMMAND_QOS)
        self.create_subscription(Path, topics.INTERRUPT_POINT, self._on_interrupt,
                                 LATCHED_SUB_QOS)
        if self._planner.path is not None:
            self._publish_status(DiagnosticStatus.OK, 'active again; holding the last path')
        elif self._config.plan_on_start and not self._config.start_from_odom:
            self._publish(self._planner.plan(self._config.start, self._config.goal),
                          'initial plan')
        else:
            self._publish_status(DiagnosticStatus.OK, 'waiting for odometry to plan from')

    # ---- parameters -------------------------------------------------------------------------

    def _check_parameters(self, params):
        return check_parameters(self._config, params)

    def _apply_parameters(self, params):
        self._config = self._config.updated({p.name: p.value for p in params})
        self._planner.config = self._config.planning()
        names = {p.name for p in params}
        if names & {'goal_x', 'goal_y', 'goal_yaw'}:
            # a new goal by parameter is a new goal: plan to it from where the UAV is
            self._plan_to_goal(np.array(self._config.goal))

    # ---- inputs -----------------------------------------------------------------------------

    def _on_odom(self, msg):
        try:
            t, x, y, course, _, _ = odometry_course(msg)
            if not np.all(np.isfinite([t, x, y, course])):
                self.get_logger().warn('odometry with non-finite values dropped',
                                       throttle_duration_sec=2.0)
                return
            if max(abs(x), abs(y)) > POSITION_LIMIT:
                # a start no planning call would accept (the range of start_x / goal_x)
                self.get_logger().warn(f'odometry at ({x:.3g}, {y:.3g}) m dropped: beyond '
                                       f'{POSITION_LIMIT:g} m of the origin',
                                       throttle_duration_sec=2.0)
                return
            first = self._pose is None
            self._pose = np.array([x, y, course])
            if first and self._planner.path is None and self._config.start_from_odom and \
                    self._config.plan_on_start and not self._last_error:
                self._publish(self._planner.plan(self._pose, self._config.goal),
                              'initial plan from odometry')
        except Exception as err:  # noqa: BLE001 - a callback must never raise
            self.get_logger().error(f'odometry callback failed: {err}')

    def _checked_pose(self, msg, what):
        """Return (x, y, yaw) of a PoseStamped, or None after reporting why it is refused."""
        pose = pose_stamped_to_array(msg)
        if not np.all(np.isfinite(pose)):
            self._fail(f'{what} {pose.tolist()} is not finite; keeping the last path')
            return None
        if not self._frame_ok(msg.header.frame_id, what):
            return None
        return pose

    def _frame_ok(self, frame, what):
        if frame and frame != self._config.frame_id:
            self._fail(f'{what} frame {frame!r} is not {self._config.frame_id!r}; keeping the '
                       'last path')
            return False
        return True

    def _plan_to_goal(self, goal):
        """Plan from the current odometry pose (or the configured start) to a new goal."""
        start = self._pose if self._pose is not None else np.array(self._config.start)
        self._publish(self._planner.plan(start, goal), 'new goal')

    def _on_goal(self, msg):
        try:
            goal = self._checked_pose(msg, 'goal_pose')
            if goal is not None:
                self._plan_to_goal(goal)
        except Exception as err:  # noqa: BLE001
            self._fail(f'goal callback failed: {err}')

    def _on_interrupt(self, msg):
        try:
            if not self._frame_ok(msg.header.frame_id, 'interrupt_point'):
                return
            try:
                _, start, curvature, via = interrupt_from_message(msg)
            except ValueError as err:
                self._fail(f'interrupt_point refused: {err}; keeping the last path')
                return
            # the new path carries the interrupt's stamp: it depends only on stamped inputs
            self._publish(self._planner.replan(start, curvature, via),
                          'replan through interrupt point', stamp=msg.header.stamp)
        except Exception as err:  # noqa: BLE001
            self._fail(f'interrupt callback failed: {err}')

    # ---- publishing -------------------------------------------------------------------------

    def _publish(self, result, why, stamp=None):
        if not result.ok:
            self._fail(f'{why}: {result.refusal.value}: {result.message}; keeping the last path')
            return False
        cfg = self._config
        path = result.path
        samples = path.samples(max(cfg.sample_spacing, path.length / cfg.max_path_poses))
        stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        self._path_pub.publish(path_message(samples[:, 1:4], stamp, cfg.frame_id))
        self._ph_pub.publish(segments_to_msg(path.control_points, stamp, cfg.frame_id))
        self._last_error = ''
        self.get_logger().info(
            f'{why}: {len(path.segments)} segment(s), length {path.length:.2f} m, '
            f'max|kappa| {path.max_abs_curvature():.5f} 1/m')
        clearances = [min_distance_to_circle(path, (x, y), r, cfg.safety_radius)
                      for x, y, r in cfg.obstacles]
        level, jump = DiagnosticStatus.OK, result.flown_curvature_jump
        if jump is not None and not result.g2:      # said, never silently downgraded
            level = DiagnosticStatus.WARN
            why = (f'{why}; G1 start: curvature jump {jump:+.6f} 1/m from the flown '
                   f'{result.kappa_flown:+.6f} 1/m (no G2 start within kappa_max)')
            self.get_logger().warning(why)
        self._publish_status(level, why, clearances)
        return True

    def _fail(self, message):
        self._last_error = message
        self.get_logger().error(message, throttle_duration_sec=1.0)
        self._publish_status(DiagnosticStatus.ERROR, message)

    def _publish_status(self, level, message, clearances=None):
        status = DiagnosticStatus(level=level, name='ph_planner', message=message[:1000],
                                  hardware_id='ph_planner')
        values = {'plans': str(self._planner.plans), 'kappa_max': f'{self._config.kappa_max:.9g}',
                  'error': self._last_error}
        last = self._planner.last
        if last is not None:
            p = last.plan
            values.update({
                'length': repr(float(p.path.length)),   # exact: the result's overhead
                'max_curvature': f'{p.path.max_abs_curvature():.9g}',
                'segments': str(len(p.path.segments)),
                'eps': ';'.join(f'{a:.6g},{b:.6g}' for a, b in p.eps),
                'curvature_jumps': ';'.join(f'{j:.6g}' for j in p.curvature_jumps),
                'g2_start': str(p.g2_start).lower(),
            })
            jump = last.flown_curvature_jump
            if jump is not None:        # against the curvature flown, not the gated request
                values['start_curvature_jump'] = f'{jump:.6g}'
                values['g2_start'] = str(last.g2).lower()
        if clearances:
            worst = min(clearances, key=lambda c: c.margin)
            values['min_clearance'] = f'{worst.margin:.6g}'
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [status]
        self._status_pub.publish(msg)


#: The node class, for uav-container (several nodes in one process).
NODE_CLASS = PlannerNode


def main(args=None):
    return run_node(PlannerNode, args, name='ph_planner', description=__doc__,
                    schema=PlannerConfig)


if __name__ == '__main__':
    raise SystemExit(main())
