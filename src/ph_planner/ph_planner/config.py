"""
Parameter schema of the PH planner node (one schema for ROS, the CLI and the tests).

Every field has a default, a range (or choices) and a description with its unit; the node
declares its ROS parameters from it, and a bad value is refused with a message naming it.
"""

from dataclasses import dataclass
import math

from ph_planner.design import OBJECTIVES
from uav_common import facts, schema
from uav_common.schema import choice, flag, number, numbers, text


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of the PH planner (SI units; headings REP-103, from +x anticlockwise)."""

    start_x: float = number(0.0, -1e7, 1e7, 'start x [m] (used unless start_from_odom)')
    start_y: float = number(0.0, -1e7, 1e7, 'start y [m]')
    start_yaw: float = number(math.pi / 9, -10.0, 10.0, 'start heading [rad]')
    start_from_odom: bool = flag(False, 'take the start pose from the first odometry')
    goal_x: float = number(200.0, -1e7, 1e7, 'goal x [m]')
    goal_y: float = number(500.0, -1e7, 1e7, 'goal y [m]')
    goal_yaw: float = number(17 * math.pi / 18, -10.0, 10.0, 'goal heading [rad]')
    plan_on_start: bool = flag(True, 'plan start -> goal as soon as the node is up')
    nominal_eps_start: float = number(0.0, 0.0, 1e6,
                                      'fixed start tangent length of the first plan [m] '
                                      '(0: searched; give both)')
    nominal_eps_goal: float = number(0.0, 0.0, 1e6,
                                     'fixed goal tangent length of the first plan [m] '
                                     '(0: searched)')
    via_x: tuple = numbers((), "via poses of the first plan, x [m] (a fleet plan's, "
                                   'ph-plan --fleet); empty = start -> goal')
    via_y: tuple = numbers((), 'via poses of the first plan, y [m]')
    via_yaw: tuple = numbers((), 'via poses of the first plan, heading [rad]')
    kappa_max: float = facts.kappa_max()
    cruise_speed: float = facts.cruise_speed()
    yaw_rate_limit: float = facts.yaw_rate_limit(
        doc="the vehicle's yaw-rate limit: kappa_max cruise_speed must not exceed it")
    eps_min_ratio: float = number(0.1, 0.01, 10.0, 'smallest tangent length / chord [-]')
    eps_max_ratio: float = number(3.0, 0.02, 50.0, 'largest tangent length / chord [-]')
    objective: str = choice('length', OBJECTIVES, 'what the eps search minimizes')
    g2_replan: bool = flag(True, 'match the current curvature when replanning (G2)')
    kappa_rate_max: float = number(1e-3, 0.0, 10.0,
                                   'curvature-rate bound of the transition segment that makes a '
                                   'replan G2 at its start and every join [1/m^2] (0: first '
                                   'segment only, no transition)')
    first_plan_g2: bool = flag(False, 'the first plan starts straight (kappa 0, as the '
                                            'simulated UAV does) and is G2, with transitions '
                                            '(a roll-limited vehicle cannot fly a jump at '
                                            'the start); off: its start curvature is free')
    g2_join_cost: float = number(1e9, 0.0, 1e9,
                                 'a join of a replan at Q is made G2 only when that lengthens '
                                 'its leg by at most this fraction (1e9, the default: always; '
                                 'a G2 join costs 0.03 % of its leg at the median) [-]')
    bound_segment_rates: bool = flag(False, 'every segment, not only the transitions, '
                                                  'keeps max |dkappa/ds| <= kappa_rate_max '
                                                  'where the design finds one (a roll-limited '
                                                  'vehicle); off: transitions only')
    sample_spacing: float = number(2.0, 0.01, 1000.0, 'arc-length spacing of planned_path [m]')
    max_path_poses: int = number(20000, 100, 1000000,
                                 'most poses in planned_path: a longer path is sampled more '
                                 'coarsely (the exact segments go on planned_path/ph)')
    frame_id: str = text('map', 'frame of the published path')
    obstacles_x: tuple = numbers((), 'known static obstacle centres x [m]')
    obstacles_y: tuple = numbers((), 'known static obstacle centres y [m]')
    obstacles_radius: tuple = numbers((), 'known static obstacle radii R_obstacle [m]')
    safety_radius: float = facts.safety_radius()

    def __post_init__(self):
        schema.validate(self)
        facts.check_turn_rate(self.kappa_max, self.cruise_speed, self.yaw_rate_limit)
        if (self.nominal_eps_start > 0) != (self.nominal_eps_goal > 0):
            raise ValueError('give both nominal_eps_start and nominal_eps_goal (> 0), or '
                             f'neither; got {self.nominal_eps_start} and {self.nominal_eps_goal}')
        if not len(self.via_x) == len(self.via_y) == len(self.via_yaw):
            raise ValueError('via_x, via_y and via_yaw must have one length, got '
                             f'{len(self.via_x)}, {len(self.via_y)}, {len(self.via_yaw)}')
        if self.via_x and self.nominal_eps_start > 0:
            raise ValueError('nominal_eps_start/goal fix the tangent lengths of a path start -> '
                             f'goal; they cannot be combined with {len(self.via_x)} via pose(s)')
        if self.eps_min_ratio >= self.eps_max_ratio:
            raise ValueError(f'eps_min_ratio={self.eps_min_ratio} must be < eps_max_ratio='
                             f'{self.eps_max_ratio}')
        n = {len(self.obstacles_x), len(self.obstacles_y), len(self.obstacles_radius)}
        if len(n) != 1:
            raise ValueError('obstacles_x, obstacles_y and obstacles_radius must have one '
                             f'length, got {len(self.obstacles_x)}, {len(self.obstacles_y)}, '
                             f'{len(self.obstacles_radius)}')
        if any(r < 0 for r in self.obstacles_radius):
            raise ValueError(f'obstacles_radius={self.obstacles_radius} must be >= 0 [m]')

    @property
    def start(self):
        return (self.start_x, self.start_y, self.start_yaw)

    @property
    def goal(self):
        return (self.goal_x, self.goal_y, self.goal_yaw)

    @property
    def via(self):
        """Via poses (x, y, heading) of the first plan [m, m, rad]."""
        return [tuple(p) for p in zip(self.via_x, self.via_y, self.via_yaw, strict=True)]

    def eps_bounds(self, chord):
        """Tangent-length search box [m] for a segment of this chord length [m]."""
        return (self.eps_min_ratio * chord, self.eps_max_ratio * chord)

    @property
    def obstacles(self):
        """Known static obstacles as (x, y, radius) tuples [m]."""
        return list(zip(self.obstacles_x, self.obstacles_y, self.obstacles_radius, strict=True))

    def planning(self):
        """Return the :class:`ph_planner.replan.PlanningConfig` of these parameters."""
        from ph_planner.replan import PlanningConfig
        return PlanningConfig(kappa_max=self.kappa_max, objective=self.objective,
                              eps_min_ratio=self.eps_min_ratio, eps_max_ratio=self.eps_max_ratio,
                              g2_replan=self.g2_replan, kappa_rate_max=self.kappa_rate_max,
                              g2_join_cost=self.g2_join_cost,
                              bound_segment_rates=self.bound_segment_rates,
                              safety_radius=self.safety_radius, obstacles=tuple(self.obstacles))

    def updated(self, changes):
        """Return a validated copy; names this schema does not own are ignored."""
        return schema.updated(self, changes)
