"""
ROS 2 node ``ph_planner``: curvature-bounded PH paths on ``planned_path`` and ``planned_path/ph``.

Subscribes ``goal_pose`` (plan from the current pose to a new goal), ``interrupt_point`` (replan
current pose -> Q -> goal, from the pose at the interrupt's stamp) and ``uav/odom``. Publishes,
latched: the sampled path (nav_msgs/Path), the exact segments (Float64MultiArray of control
points, layout in uav_common.convert_ros) and a DiagnosticArray status. A request that cannot be
planned keeps the last good path and says why on the status.
"""

from collections import deque
from dataclasses import fields

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rcl_interfaces.msg import (
    FloatingPointRange,
    ParameterDescriptor,
    ParameterType,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray

from ph_planner.config import PlannerConfig
from ph_planner.design import InfeasibleCurvatureError
from ph_planner.path import plan_path
from ph_planner.safety import min_distance_to_circle
from uav_common import topics
from uav_common.convert_ros import (
    odometry_to_state,
    path_message,
    pose_stamped_to_array,
    segments_to_msg,
    stamp_to_seconds,
)
from uav_common.node_main_ros import run_node
from uav_common.params_ros import check_parameters
from uav_common.qos_ros import COMMAND_QOS, LATCHED_QOS, STATE_QOS

_TYPES = {float: ParameterType.PARAMETER_DOUBLE, bool: ParameterType.PARAMETER_BOOL,
          str: ParameterType.PARAMETER_STRING, list: ParameterType.PARAMETER_DOUBLE_ARRAY}
ODOM_HISTORY_S = 30.0   # [s] of odometry kept to find the pose at an interrupt's stamp


class PlannerNode(Node):

    def __init__(self):
        super().__init__('ph_planner')
        self._config = PlannerConfig(**self._declare_from(PlannerConfig()))
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._odom = deque()          # (t [s], state array) newest last
        self._goal = np.array(self._config.goal)
        self._plan = None             # last good PathPlan
        self._pending_interrupt = None  # an interrupt newer than the latest odometry
        self._plans = 0
        self._last_error = ''
        self._path_pub = self.create_publisher(Path, topics.PLANNED_PATH, LATCHED_QOS)
        self._ph_pub = self.create_publisher(Float64MultiArray, topics.PLANNED_PATH_PH,
                                             LATCHED_QOS)
        self._status_pub = self.create_publisher(DiagnosticArray, topics.PLANNER_STATUS,
                                                 LATCHED_QOS)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, STATE_QOS)
        # reliable volatile: matches RViz's and uav-topic's volatile publishers as well as a
        # latched one (a transient-local subscription would refuse the volatile ones)
        self.create_subscription(PoseStamped, topics.GOAL_POSE, self._on_goal, COMMAND_QOS)
        self.create_subscription(PoseStamped, topics.INTERRUPT_POINT, self._on_interrupt,
                                 LATCHED_QOS)
        if self._config.plan_on_start and not self._config.start_from_odom:
            self._plan_and_publish([self._config.start, self._goal], 'initial plan')
        else:
            self._publish_status(DiagnosticStatus.OK, 'waiting for odometry to plan from')

    # ---- parameters -------------------------------------------------------------------------

    def _declare_from(self, defaults):
        values = {}
        for f in fields(defaults):
            lo, hi = f.metadata['range']
            kind = _TYPES[f.type]
            descriptor = ParameterDescriptor(
                description=f.metadata['doc'], read_only=f.metadata['read_only'], type=kind)
            if kind == ParameterType.PARAMETER_DOUBLE:
                descriptor.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                                      to_value=float(hi))]
            if f.metadata['choices']:
                descriptor.additional_constraints = f'one of {list(f.metadata["choices"])}'
            default = getattr(defaults, f.name)
            if kind == ParameterType.PARAMETER_DOUBLE_ARRAY:
                # declared by type: an empty list cannot carry a type in rclpy
                value = self.declare_parameter(f.name, Parameter.Type.DOUBLE_ARRAY,
                                               descriptor).value
                values[f.name] = list(value) if value is not None else []
            else:
                values[f.name] = self.declare_parameter(f.name, default, descriptor).value
        return values

    def _check_parameters(self, params):
        return check_parameters(self._config, params)

    def _apply_parameters(self, params):
        self._config = self._config.updated({p.name: p.value for p in params})
        names = {p.name for p in params}
        if names & {'goal_x', 'goal_y', 'goal_yaw'}:
            # a new goal by parameter is a new goal: plan to it from where the UAV is
            self._plan_to_goal(np.array(self._config.goal))

    # ---- inputs -----------------------------------------------------------------------------

    def _on_odom(self, msg):
        try:
            state = odometry_to_state(msg)
            if not np.all(np.isfinite(state)):
                self.get_logger().warn(f'odometry with non-finite values dropped: {state}',
                                       throttle_duration_sec=2.0)
                return
            self._odom.append((state[0], state))
            while self._odom and self._odom[-1][0] - self._odom[0][0] > ODOM_HISTORY_S:
                self._odom.popleft()
            pending = self._pending_interrupt
            if pending is not None and state[0] >= stamp_to_seconds(pending.header.stamp) - 1e-9:
                self._pending_interrupt = None
                self._on_interrupt(pending)
            if self._plan is None and self._config.start_from_odom and \
                    self._config.plan_on_start and self._plans == 0 and not self._last_error:
                self._plan_and_publish([state[1:4], self._goal], 'initial plan from odometry')
        except Exception as err:  # noqa: BLE001 - a callback must never raise
            self.get_logger().error(f'odometry callback failed: {err}')

    def _current_pose(self, stamp=None):
        """Return (pose (x, y, yaw), curvature) from odometry at ``stamp`` or the latest."""
        if not self._odom:
            return None, None
        if stamp is None:
            t, state = self._odom[-1]
        else:
            times = np.array([t for t, _ in self._odom])
            i = int(np.argmin(np.abs(times - stamp)))
            t, state = self._odom[i]
            if abs(t - stamp) > 0.5:
                self.get_logger().warn(
                    f'no odometry near the interrupt stamp {stamp:.3f} s (closest {t:.3f} s); '
                    'replanning from the closest pose', throttle_duration_sec=2.0)
        speed, yaw_rate = state[4], state[5]
        curvature = yaw_rate / speed if speed > 1e-6 else 0.0
        return state[1:4].copy(), float(curvature)

    def _checked_pose(self, msg, what):
        """Return (x, y, yaw) of a PoseStamped, or None after reporting why it is refused."""
        pose = pose_stamped_to_array(msg)
        if not np.all(np.isfinite(pose)):
            self._fail(f'{what} {pose.tolist()} is not finite; keeping the last path')
            return None
        if msg.header.frame_id and msg.header.frame_id != self._config.frame_id:
            self._fail(f'{what} frame {msg.header.frame_id!r} is not '
                       f'{self._config.frame_id!r}; keeping the last path')
            return None
        return pose

    def _plan_to_goal(self, goal):
        """Plan from the current odometry pose (or the configured start) to a new goal."""
        pose, _ = self._current_pose()
        start = pose if pose is not None else np.array(self._config.start)
        if self._plan_and_publish([start, goal], 'new goal'):
            self._goal = goal

    def _on_goal(self, msg):
        try:
            goal = self._checked_pose(msg, 'goal_pose')
            if goal is not None:
                self._plan_to_goal(goal)
        except Exception as err:  # noqa: BLE001
            self._fail(f'goal callback failed: {err}')

    def _on_interrupt(self, msg):
        try:
            q = self._checked_pose(msg, 'interrupt_point')
            if q is None:
                return
            stamp = stamp_to_seconds(msg.header.stamp)
            if not self._odom or self._odom[-1][0] < stamp - 1e-9:
                # Replan from the pose AT the interrupt's stamp (determinism): wait for it.
                self._pending_interrupt = msg
                return
            pose, curvature = self._current_pose(stamp)
            kappa_start = curvature if self._config.g2_replan else None
            if kappa_start is not None and abs(kappa_start) >= self._config.kappa_max:
                kappa_start = None
            self._plan_and_publish([pose, q, self._goal], 'replan through interrupt point',
                                   kappa_start=kappa_start, stamp=msg.header.stamp)
        except Exception as err:  # noqa: BLE001
            self._fail(f'interrupt callback failed: {err}')

    # ---- planning ---------------------------------------------------------------------------

    def _plan_and_publish(self, poses, why, kappa_start=None, stamp=None):
        cfg = self._config
        poses = np.asarray(poses, dtype=float)
        try:
            plan = plan_path(poses, cfg.kappa_max, objective=cfg.objective,
                             kappa_start=kappa_start,
                             eps_ratio=(cfg.eps_min_ratio, cfg.eps_max_ratio))
        except InfeasibleCurvatureError as err:
            self._fail(f'{why}: infeasible: {err}; keeping the last path')
            return False
        except ValueError as err:
            self._fail(f'{why}: {err}; keeping the last path')
            return False
        clearances = [min_distance_to_circle(plan.path, (x, y), r, cfg.safety_radius)
                      for x, y, r in cfg.obstacles]
        hit = [c for c in clearances if c.violated]
        if hit:
            c = min(hit, key=lambda c: c.margin)
            self._fail(f'{why}: the path passes {c.distance:.2f} m from the obstacle at '
                       f'{c.other}, inside R_obstacle + R_s = {c.required:.2f} m (at s = '
                       f'{c.s:.1f} m); keeping the last path')
            return False
        samples = plan.path.sample(cfg.sample_spacing)
        # A replan carries the stamp of the interrupt (the detection time) it answers, so the
        # path depends only on stamped inputs (lockstep determinism); otherwise "now".
        stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        self._path_pub.publish(path_message(samples[:, 1:4], stamp, cfg.frame_id))
        self._ph_pub.publish(segments_to_msg(plan.path.control_points))
        self._plan = plan
        self._plans += 1
        self._last_error = ''
        self.get_logger().info(
            f'{why}: {len(plan.path.segments)} segment(s), length {plan.path.length:.2f} m, '
            f'max|kappa| {plan.path.max_abs_curvature():.5f} 1/m')
        self._publish_status(DiagnosticStatus.OK, why, clearances)
        return True

    def _fail(self, message):
        self._last_error = message
        self.get_logger().error(message, throttle_duration_sec=1.0)
        self._publish_status(DiagnosticStatus.ERROR, message)

    def _publish_status(self, level, message, clearances=None):
        status = DiagnosticStatus(level=level, name='ph_planner', message=message[:1000],
                                  hardware_id='ph_planner')
        values = {'plans': str(self._plans), 'kappa_max': f'{self._config.kappa_max:.9g}',
                  'error': self._last_error}
        if self._plan is not None:
            p = self._plan
            values.update({
                'length': f'{p.path.length:.9g}',
                'max_curvature': f'{p.path.max_abs_curvature():.9g}',
                'segments': str(len(p.path.segments)),
                'eps': ';'.join(f'{a:.6g},{b:.6g}' for a, b in p.eps),
                'curvature_jumps': ';'.join(f'{j:.6g}' for j in p.curvature_jumps),
                'g2_start': str(p.g2_start).lower(),
            })
            if p.start_curvature_jump is not None:
                values['start_curvature_jump'] = f'{p.start_curvature_jump:.6g}'
        if clearances:
            worst = min(clearances, key=lambda c: c.margin)
            values['min_clearance'] = f'{worst.margin:.6g}'
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [status]
        self._status_pub.publish(msg)


def main(args=None):
    return run_node(PlannerNode, args, name='ph_planner', description=__doc__,
                    schema=PlannerConfig)


if __name__ == '__main__':
    raise SystemExit(main())
