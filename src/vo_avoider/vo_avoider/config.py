"""
Parameter schema of the VO avoider, and the completed section 5 scenario of the paper.

Every field has a default, a range (numbers) or a set of choices (strings), and a description
with its unit. The node declares its ROS parameters from this schema (HOUSE_STYLE section 3);
config/vo_avoider.yaml holds the same names.
"""

from dataclasses import dataclass
import math

from ph_planner.design import OBJECTIVES
from uav_common import facts, schema
from uav_common.schema import choice, flag, number, strings, text
from uav_common.topics import MAP_FRAME

#: Turn-side rules of section 2.3 (ERRATA "Two turn-side rules").
TURN_SIDE_RULES = ('less_angle', 'opposite_obstacle_velocity')
#: Who gives way to cooperative traffic (obstacle ids >= uav_common.obstacles.TRAFFIC_ID_BASE).
TRAFFIC_RULES = ('right', 'none')
#: Heading given to the UAV at the interrupt point Q.
Q_HEADINGS = ('turned', 'chord')
#: Decision rules: conflict-free heading bands (ours, the default) or the paper's section 2.3.
DECISIONS = ('bands', 'paper')


@dataclass(frozen=True)
class AvoiderConfig:
    """Detection, decision, verification and hysteresis settings of the avoider (SI units)."""

    decision: str = choice('bands', DECISIONS,
                            'decision rule: conflict-free heading bands, or the paper (2.3)')
    detection_range: float = number(100.0, 1.0, 1.0e5, 'sensor detection range r [m]')
    safety_radius: float = facts.safety_radius()
    kappa_max: float = facts.kappa_max()
    yaw_rate_limit: float = facts.yaw_rate_limit(
        doc="the vehicle's yaw-rate limit: turns at min(it, kappa_max v)")
    cruise_speed: float = facts.cruise_speed(
        doc='the UAV speed used when odometry reports less than min_speed')
    min_speed: float = number(1.0, 0.0, 500.0,
                              'odometry speed below this is replaced by cruise_speed [m/s]')
    # the planner's path shaping, which the avoider needs to verify exactly the planner's path
    objective: str = choice('length', OBJECTIVES,
                             "planner's tangent-length objective (must equal ph_planner's)")
    eps_min_ratio: float = number(0.1, 0.01, 10.0,
                                  "planner's smallest tangent length / chord (= ph_planner's)")
    eps_max_ratio: float = number(3.0, 0.02, 50.0,
                                  "planner's largest tangent length / chord (= ph_planner's)")
    g2_replan: bool = flag(True, "replans match the flown curvature (= ph_planner's)")
    kappa_rate_max: float = number(1e-3, 0.0, 10.0,
                                   "planner's transition curvature-rate bound [1/m^2] "
                                   "(= ph_planner's)")
    g2_join_cost: float = number(1e9, 0.0, 1e9,
                                 "planner's price limit of a G2 join at Q [-] (= ph_planner's)")
    bound_segment_rates: bool = flag(False, "planner's curvature-rate bound on every segment "
                                             "(= ph_planner's)")
    clearance_margin: float = number(
        5.0, 0.0, 1.0e4, 'a chosen heading and its verified path must clear R_i by this, to '
        'leave room for tracking error [m]')
    # bands decision
    alert_margin: float = number(
        2.5, -1.0e4, 1.0e4, 'bands: the flown path is in conflict when its predicted '
        'clearance beyond R_i falls below this [m] (hysteresis under clearance_margin)')
    alert_m: int = number(2, 1, 100, 'bands: alert on M conflicting steps ...')
    alert_n: int = number(3, 1, 100, '... out of the last N steps')
    yaw_accel_limit: float = number(
        0.0, 0.0, 1000.0, "bands: the vehicle's yaw-acceleration limit (roll-in); the turn "
        'rate ramps to the flyable rate at it from the one flown; 0 = the ideal vehicle: the '
        "planner's curvature-transition ramp with G2 replans, else instant [rad/s^2]")
    band_step: float = number(math.radians(1.0), math.radians(0.05), math.radians(1.0),
                              'bands: heading step [rad]')
    band_lookahead: float = number(30.0, 1.0, 600.0, 'bands: shortest lookahead T [s]')
    band_lookahead_max: float = number(
        90.0, 1.0, 600.0, 'bands: longest lookahead [s] (T covers (d + R) / ||v_o| - V|)')
    band_buffer: float = number(math.radians(5.0), 0.0, math.radians(90.0),
                                'bands: turn this far into a free band past its edge [rad]')
    pending_timeout: float = number(
        1.0, 0.0, 60.0, 'bands: an interrupt whose path has not arrived after this is '
        'decided again [s]')
    resume: bool = flag(True, 'bands: go straight back to the goal once every obstacle '
                         'recedes and the direct path is verified clear')
    track_tau: float = number(0.3, 0.0, 10.0,
                              'obstacle feed smoothing time constant, 0 = off [s]')
    track_timeout: float = number(1.0, 0.0, 60.0,
                                  'an obstacle missing from the feed is coasted this long [s]')
    max_obstacles: int = number(20, 1, 10000,
                                'nearest obstacles in range considered per step (cap)')
    # paper decision (section 2.3) and its verification ladder
    q_margin: float = number(0.0, -1.0e4, 1.0e4,
                             'paper: R of the interrupt point Q is max(R_i + q_margin, 0) [m]')
    turn_side_rule: str = choice('opposite_obstacle_velocity', TURN_SIDE_RULES,
                                  'paper: turn side, smaller angle or away from the obstacle '
                                  'velocity')
    traffic_rule: str = choice(
        'right', TRAFFIC_RULES, "bands: when cooperative traffic (another vehicle of the "
        "fleet) is in the conflict, 'right' tries right (clockwise) turns first, as the rules "
        "of the air have both aircraft of a head-on or converging pair alter course to the "
        "right; 'none' treats it as any obstacle")
    traffic_intent: bool = flag(
        True, 'bands: the re-check of the flown path predicts cooperative traffic along its '
        'published path (intent) where one is known and the vehicle flies it (within '
        'INTENT_OFFSET_MAX of it and INTENT_COURSE_MAX of its tangent), not in a straight '
        'line; the decision itself keeps the straight line (conservative). The evaluation '
        'passes the paths; the node subscribes to those of traffic_vehicles')
    traffic_vehicles: tuple = strings(
        (), "node: the fleet's vehicles (namespaces) in fleet order: entry i's planned_path/ph "
        '(stamped exact segments) is the intent of traffic id 1000000 + i; the own entry is '
        'empty. '
        'Each path held is acknowledged on vo_avoider/intent (frame_id the vehicle, stamped '
        "as the path) for the simulator's lockstep; a path stamped S is used from the "
        "odometry after S on (vo_avoider.intent). uav-mission sets it when the scenario has "
        'traffic', read_only=True)
    resume_sense: int = number(
        0, -1, 1, 'bands: turn sense in force at the start (+1 anticlockwise, -1 clockwise, 0 '
        'none): the persistence of the last decision. uav-mission sets it when it respawns '
        "the avoider, from the turn_sense of the dead node's last status", read_only=True)
    q_heading: str = choice('turned', Q_HEADINGS,
                             'paper: heading at Q, UAV heading rotated by alpha, or the chord '
                             'P_d->Q')
    max_turn: float = number(math.pi, 0.01, math.pi,
                             'paper: largest usable turn per side; beyond it the side is inf '
                             '[rad]')
    verify: bool = flag(True, 'paper: space-time verification of the replanned path')
    margin_step: float = number(20.0, 0.0, 1.0e4,
                                'paper verification: step of the extra margin added to R [m]')
    later_step: float = number(0.25, 0.0, 10.0,
                               'paper verification: step of the later guidance time, fraction '
                               'of t')
    publish_unverified: bool = flag(
        True, 'paper: when no candidate clears, publish the least-violating one (flagged)')
    maneuver_speed: float = number(2.0, 0.0, 1.0e3,
                                   'paper hysteresis: obstacle velocity change that reissues '
                                   '[m/s]')
    maneuver_distance: float = number(10.0, 0.0, 1.0e5,
                                      'paper hysteresis: drift from predicted position that '
                                      'reissues [m]')
    report_printed: bool = flag(
        True, "take the paper's printed decision (section 2.3) at the first detection, "
        'whatever the decision rule, for reports: the status gives it as the paper_* values '
        "and uav-mission's result as paper_method (vo_avoider.report.FirstDetection); a "
        'decision per step with an obstacle in range until one is needed, then one '
        'verification')
    status_period: float = number(0.5, 0.0, 60.0,
                                  'minimum period of the status message [s] (0: every odom)')
    warn_period: float = number(2.0, 0.0, 60.0, 'throttle of bad-detection warnings [s]')
    frame_id: str = text(MAP_FRAME, 'node: frame of the odometry and obstacle clouds taken; a '
                                "message in another frame (or none) is refused as a "
                                "stranger's (counted in the status)", read_only=True)
    pair_wait: float = number(0.05, 0.0, 60.0,
                              'node: wall time an odometry message waits for the obstacle '
                              'cloud of its own stamp before the latest one is used [s]; in '
                              'lockstep give it the lockstep timeout, so that a late cloud '
                              'under load cannot change the decision')

    def __post_init__(self):
        schema.validate(self)
        if not self.frame_id:
            raise ValueError("frame_id='' must name a frame (e.g. 'map')")
        if self.alert_m > self.alert_n:
            raise ValueError(f'alert_m={self.alert_m} must be <= alert_n={self.alert_n}')
        if self.band_lookahead > self.band_lookahead_max:
            raise ValueError(f'band_lookahead={self.band_lookahead} must be <= '
                             f'band_lookahead_max={self.band_lookahead_max}')
        if self.eps_min_ratio >= self.eps_max_ratio:
            raise ValueError(f'eps_min_ratio={self.eps_min_ratio} must be < eps_max_ratio='
                             f'{self.eps_max_ratio}')

    def planning(self, obstacles=()):
        """Return the planner's :class:`ph_planner.replan.PlanningConfig` these values give."""
        from ph_planner.replan import PlanningConfig
        return PlanningConfig(kappa_max=self.kappa_max, objective=self.objective,
                              eps_min_ratio=self.eps_min_ratio, eps_max_ratio=self.eps_max_ratio,
                              g2_replan=self.g2_replan, kappa_rate_max=self.kappa_rate_max,
                              g2_join_cost=self.g2_join_cost,
                              bound_segment_rates=self.bound_segment_rates,
                              safety_radius=self.safety_radius, obstacles=tuple(obstacles))

    def flyable_rate(self, speed):
        """Return the flyable turn rate min(omega_max, kappa_max v) [rad/s] at ``speed`` [m/s]."""
        return min(self.yaw_rate_limit, self.kappa_max * float(speed))

    def updated(self, changes):
        """Return a validated copy; names this schema does not own are ignored."""
        return schema.updated(self, changes)
