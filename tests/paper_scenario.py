"""
The paper's section 5 scenario as the tests and benchmarks use it, read from the mission file.

The completed section 5 numbers (the obstacle's fitted start, R_s, kappa_max, the detection
range, q_margin: ERRATA "Section 2.3") are written once, in ``config/mission_paper.yaml`` (its
``scenario.obstacles``) and ``config/paper/*.yaml``, which ``make demo`` flies. This module
reads them from there, through the orchestrator's own parameter merge, so a test of the
scenario tests the numbers the mission flies.
"""

from dataclasses import dataclass, replace
import math
from pathlib import Path

from uav_bringup.mission import COMMON_PARAMETERS, load_mission, node_parameters
from vo_avoider.config import AvoiderConfig

MISSION = Path(__file__).resolve().parents[1] / 'config' / 'mission_paper.yaml'


@dataclass(frozen=True)
class PaperScenario:
    """
    The section 5 scenario, completed (ERRATA "Section 2.3": start of the obstacle, R, R_s).

    Attributes
    ----------
    start, goal : tuple of float
        (x [m], y [m], heading [rad]) of the UAV's start and goal.
    speed : float
        UAV speed [m/s].
    obstacle_start : tuple of float
        Obstacle centre at t = 0, when the UAV leaves ``start`` [m] (our choice).
    obstacle_velocity : tuple of float
        40 m/s at 6.6 deg [m/s].
    obstacle_radius : float
        R_obstacle [m].
    config : AvoiderConfig
        The mission's avoider: detection_range = 100, kappa_max, safety_radius R_s, q_margin
        (R = R_i + q_margin), turn_side_rule.
    paper_q : tuple of float
        The paper's interrupt point (215, 200) [m] (the mission's ``reference``).
    paper_alpha : float
        The paper's anticlockwise turn angle, 76.4 deg [rad] (the mission's ``reference``).

    """

    start: tuple
    goal: tuple
    speed: float
    obstacle_start: tuple
    obstacle_velocity: tuple
    obstacle_radius: float
    config: AvoiderConfig
    paper_q: tuple
    paper_alpha: float

    @property
    def combined_radius(self):
        """R_i = R_obstacle + R_s [m]."""
        return self.obstacle_radius + self.config.safety_radius


def paper_scenario(turn_side_rule=None, mission=MISSION):
    """
    Return the completed section 5 scenario of ``mission`` (default config/mission_paper.yaml).

    ``turn_side_rule`` replaces the mission avoider's rule when given (one of
    ``vo_avoider.config.TURN_SIDE_RULES``).
    """
    m = load_mission(mission)
    if not {'interrupt_point', 'turn_angle_deg'} <= set(m.reference):
        raise ValueError(f'{mission}: needs reference.interrupt_point and .turn_angle_deg (the '
                         "paper's printed Q and alpha)")
    params = {spec.package: node_parameters(m, spec) for spec in m.nodes}
    planner, sim = params['ph_planner'], params['uav_sim']
    config = AvoiderConfig().updated({k: v for k, v in params['vo_avoider'].items()
                                      if k not in COMMON_PARAMETERS})
    if turn_side_rule is not None:
        config = replace(config, turn_side_rule=turn_side_rule)
    return PaperScenario(
        start=(planner['start_x'], planner['start_y'], planner['start_yaw']),
        goal=(planner['goal_x'], planner['goal_y'], planner['goal_yaw']),
        speed=float(planner['cruise_speed']),
        obstacle_start=(sim['obstacles.x'][0], sim['obstacles.y'][0]),
        obstacle_velocity=(sim['obstacles.vx'][0], sim['obstacles.vy'][0]),
        obstacle_radius=float(sim['obstacles.radius'][0]), config=config,
        paper_q=tuple(m.reference['interrupt_point']),
        paper_alpha=math.radians(m.reference['turn_angle_deg']))
