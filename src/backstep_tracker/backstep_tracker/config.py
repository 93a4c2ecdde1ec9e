"""
Parameter schema of the tracker: one frozen dataclass for the node, the tests and the YAML.

Every field has a default, a range (floats) or a set of choices (strings), and a description
with its unit. The node declares its ROS parameters from this schema (HOUSE_STYLE section 3).
"""

from dataclasses import dataclass

from uav_common import facts, schema
from uav_common.schema import choice, flag, number, text
from uav_common.topics import MAP_FRAME, TRACKER_STEP

#: Names of the selectable laws (see :mod:`backstep_tracker.laws`).
LAWS = ('backstepping', 'backstepping_tuned', 'lsp', 'l1', 'pure_pursuit')
#: Ways to obtain psi_d' in the paper's law (20).
PSI_D_DOT_METHODS = ('solve', 'filter')
#: Which of the planner's two path topics the node follows.
PATH_SOURCES = ('auto', 'ph', 'polyline')


@dataclass(frozen=True)
class TrackerConfig:
    """Gains, limits and node settings of the path tracker (SI units)."""

    law: str = choice('backstepping_tuned', LAWS, 'path-following law')
    cruise_speed: float = facts.cruise_speed(doc='the speed command')
    yaw_rate_limit: float = facts.yaw_rate_limit(doc='the command saturation, |omega| <= it')
    curvature_limit: float = number(0.0, 0.0, 10.0,
                                    'largest ground curvature commanded, |omega| <= limit v '
                                    "(v the ground speed): set a little under the planner's "
                                    'kappa_max and the UAV never flies beyond it, so a replan '
                                    'can always start G2; 0 = none [1/m]')
    yaw_accel_limit: float = number(0.0, 0.0, 1000.0,
                                    'largest change of the command per second, |omega_k - '
                                    "omega_k-1| <= limit dt (the roll-limited vehicle's "
                                    'yaw_accel_limit); 0 = none [rad/s^2]')
    yaw_accel_preview: float = number(3.0, 0.0, 30.0,
                                      'with yaw_accel_limit > 0: look this far ahead along '
                                      "the path and keep the command where every coming "
                                      "curvature's yaw rate kappa v stays reachable at that "
                                      'limit (the slew starts before a curvature change '
                                      'instead of after it; the feed-forward of dkappa/ds); '
                                      '0 = no preview [s]')
    k_s: float = number(1.0, 0.0, 20.0,
                        'virtual-target gain k of s_dot = v cos psi_e - k x_e [1/s]')
    # The paper's law (20), completed per ERRATA.
    lambda1: float = number(0.01, 1e-6, 100.0, 'paper lambda1 of (15), weight of z1 [1/s]')
    lambda2: float = number(17.0, 1e-3, 100.0, 'paper lambda2 of (20), gain on z2 [1/s]')
    psi_d_dot_method: str = choice('solve', PSI_D_DOT_METHODS,
                                    'paper law: psi_d_dot by exact solve or filtered derivative')
    solve_epsilon: float = number(1.0, 1e-6, 1e6,
                                  'regularization of the exact solve, b/(b^2+eps^2) [m^2/s]')
    filter_tau: float = number(0.1, 1e-3, 10.0, 'time constant of the filtered psi_d_dot [s]')
    # Our documented improvement of the paper's backstepping.
    tuned_lookahead: float = number(150.0, 1.0, 5000.0,
                                    'tuned backstepping: Delta of psi_d = atan(y_e/Delta) [m]')
    tuned_gamma: float = number(2e-5, 0.0, 1.0,
                                'tuned backstepping: weight 1/gamma of z2^2/2 in V2 [1/m^2]')
    tuned_lambda2: float = number(3.0, 1e-3, 100.0, 'tuned backstepping: gain on z2 [1/s]')
    # Lapierre-Soetanto-Pascoal.
    lsp_theta_a: float = number(0.8, 0.01, 1.5707963267948966,
                                'LSP approach angle theta_a [rad]')
    lsp_k_delta: float = number(0.01, 1e-5, 10.0, 'LSP k_delta of tanh(k_delta y_e) [1/m]')
    lsp_gamma: float = number(2e-5, 0.0, 1.0, 'LSP gamma of the cross term [1/m^2]')
    lsp_k2: float = number(3.0, 1e-3, 100.0, 'LSP heading gain k2 [1/s]')
    # L1 and pure pursuit.
    l1_distance: float = number(120.0, 1.0, 5000.0, 'L1 guidance distance L1 [m]')
    pp_lookahead: float = number(120.0, 1.0, 5000.0, 'pure pursuit look-ahead arc length [m]')
    # End of path, sideslip.
    hold_gain: float = number(1.0, 0.0, 50.0, 'heading-hold gain after the goal [1/s]')
    use_beta_dot: bool = flag(False, 'feed the measured sideslip rate beta_dot forward')
    polyline_chord: float = number(5.0, 0.1, 500.0,
                                   'chord h of the polyline curvature estimate [m]')
    path_source: str = choice('auto', PATH_SOURCES,
                               "path followed: 'auto' the exact PH segments when a "
                               "planned_path/ph publisher is seen, else the planned_path "
                               "polyline; 'ph' only the exact segments (planned_path gives "
                               "their stamp; deterministic start-up in lockstep); 'polyline' "
                               "only planned_path", read_only=True)
    # Node.
    rate: float = number(50.0, 1.0, 500.0, 'command rate of the timer [Hz]', read_only=True)
    odom_timeout: float = number(0.5, 0.01, 60.0,
                                 'odometry older than this gives the safe command [s]')
    command_on_odom: bool = flag(True, 'also publish a command on every odometry message '
                                  '(lockstep); the timer then only runs the watchdog')
    plain_twist: bool = flag(False, 'publish geometry_msgs/Twist instead of TwistStamped',
                              read_only=True)
    frame_id: str = text(MAP_FRAME, 'frame of the odometry and planned_path taken; a message in '
                                    "another frame (or none) is refused as a stranger's",
                         read_only=True)
    step_topic: str = text(TRACKER_STEP, "lockstep acknowledgement topic (std_msgs/Header: "
                                            "stamp of each odometry answered, frame_id 'step'; "
                                            "frame_id 'path' with a new path's stamp); '' = "
                                            "none",
                            read_only=True)

    def __post_init__(self):
        schema.validate(self)
        if not self.frame_id:
            raise ValueError("frame_id='' must name a frame (e.g. 'map')")

    def updated(self, changes):
        """Return a validated copy; names this schema does not own are ignored."""
        return schema.updated(self, changes)
