"""
Parameter schema of the tracker: one frozen dataclass for the node, the tests and the YAML.

Every field has a default, a range (floats) or a set of choices (strings), and a description
with its unit. The node declares its ROS parameters from this schema (HOUSE_STYLE section 3).
"""

from dataclasses import dataclass, field, fields, replace
import math

from uav_common.topics import TRACKER_STEP

#: Names of the selectable laws (see :mod:`backstep_tracker.laws`).
LAWS = ('backstepping', 'backstepping_tuned', 'lsp', 'l1', 'pure_pursuit')
#: Ways to obtain psi_d' in the paper's law (20).
PSI_D_DOT_METHODS = ('solve', 'filter')
#: Which of the planner's two path topics the node follows.
PATH_SOURCES = ('auto', 'ph', 'polyline')


def _param(default, lo, hi, doc, read_only=False):
    return field(default=default,
                 metadata={'range': (lo, hi), 'doc': doc, 'read_only': read_only})


def _choice(default, choices, doc, read_only=False):
    return field(default=default,
                 metadata={'choices': tuple(choices), 'doc': doc, 'read_only': read_only})


def _text(default, doc, read_only=False):
    return field(default=default, metadata={'doc': doc, 'read_only': read_only, 'text': True})


def _flag(default, doc, read_only=False):
    return field(default=default, metadata={'doc': doc, 'read_only': read_only})


@dataclass(frozen=True)
class TrackerConfig:
    """Gains, limits and node settings of the path tracker (SI units)."""

    law: str = _choice('backstepping_tuned', LAWS, 'path-following law')
    speed: float = _param(50.0, 1.0, 200.0, 'cruise speed command [m/s]')
    omega_max: float = _param(0.5, 0.01, 5.0, 'yaw-rate limit |omega| <= omega_max [rad/s]')
    curvature_limit: float = _param(0.0, 0.0, 10.0,
                                    'largest ground curvature commanded, |omega| <= limit v '
                                    "(v the ground speed): set a little under the planner's "
                                    'kappa_max and the UAV never flies beyond it, so a replan '
                                    'can always start G2; 0 = none [1/m]')
    yaw_accel_limit: float = _param(0.0, 0.0, 1000.0,
                                    'largest change of the command per second, |omega_k - '
                                    "omega_k-1| <= limit dt (the roll-limited vehicle's "
                                    'yaw_accel_limit); 0 = none [rad/s^2]')
    k_s: float = _param(1.0, 0.0, 20.0,
                        'virtual-target gain k of s_dot = v cos psi_e - k x_e [1/s]')
    # The paper's law (20), completed per ERRATA.
    lambda1: float = _param(0.01, 1e-6, 100.0, 'paper lambda1 of (15), weight of z1 [1/s]')
    lambda2: float = _param(17.0, 1e-3, 100.0, 'paper lambda2 of (20), gain on z2 [1/s]')
    psi_d_dot_method: str = _choice('solve', PSI_D_DOT_METHODS,
                                    'paper law: psi_d_dot by exact solve or filtered derivative')
    solve_epsilon: float = _param(1.0, 1e-6, 1e6,
                                  'regularization of the exact solve, b/(b^2+eps^2) [m^2/s]')
    filter_tau: float = _param(0.1, 1e-3, 10.0, 'time constant of the filtered psi_d_dot [s]')
    # Our documented improvement of the paper's backstepping.
    tuned_lookahead: float = _param(150.0, 1.0, 5000.0,
                                    'tuned backstepping: Delta of psi_d = atan(y_e/Delta) [m]')
    tuned_gamma: float = _param(2e-5, 0.0, 1.0,
                                'tuned backstepping: weight 1/gamma of z2^2/2 in V2 [1/m^2]')
    tuned_lambda2: float = _param(3.0, 1e-3, 100.0, 'tuned backstepping: gain on z2 [1/s]')
    # Lapierre-Soetanto-Pascoal.
    lsp_theta_a: float = _param(0.8, 0.01, 1.5707963267948966,
                                'LSP approach angle theta_a [rad]')
    lsp_k_delta: float = _param(0.01, 1e-5, 10.0, 'LSP k_delta of tanh(k_delta y_e) [1/m]')
    lsp_gamma: float = _param(2e-5, 0.0, 1.0, 'LSP gamma of the cross term [1/m^2]')
    lsp_k2: float = _param(3.0, 1e-3, 100.0, 'LSP heading gain k2 [1/s]')
    # L1 and pure pursuit.
    l1_distance: float = _param(120.0, 1.0, 5000.0, 'L1 guidance distance L1 [m]')
    pp_lookahead: float = _param(120.0, 1.0, 5000.0, 'pure pursuit look-ahead arc length [m]')
    # End of path, sideslip.
    hold_gain: float = _param(1.0, 0.0, 50.0, 'heading-hold gain after the goal [1/s]')
    use_beta_dot: bool = _flag(False, 'feed the measured sideslip rate beta_dot forward')
    polyline_chord: float = _param(5.0, 0.1, 500.0,
                                   'chord h of the polyline curvature estimate [m]')
    path_source: str = _choice('auto', PATH_SOURCES,
                               "path followed: 'auto' the exact PH segments when a "
                               "planned_path/ph publisher is seen, else the planned_path "
                               "polyline; 'ph' only the exact segments (planned_path gives "
                               "their stamp; deterministic start-up in lockstep); 'polyline' "
                               "only planned_path", read_only=True)
    # Node.
    rate: float = _param(50.0, 1.0, 500.0, 'command rate of the timer [Hz]', read_only=True)
    odom_timeout: float = _param(0.5, 0.01, 60.0,
                                 'odometry older than this gives the safe command [s]')
    command_on_odom: bool = _flag(True, 'also publish a command on every odometry message '
                                  '(lockstep); the timer then only runs the watchdog')
    plain_twist: bool = _flag(False, 'publish geometry_msgs/Twist instead of TwistStamped',
                              read_only=True)
    step_topic: str = _text(TRACKER_STEP, "lockstep acknowledgement topic (std_msgs/Header: "
                                            "stamp of each odometry answered, frame_id 'step'; "
                                            "frame_id 'path' with a new path's stamp); '' = "
                                            "none",
                            read_only=True)

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if 'range' in f.metadata:
                lo, hi = f.metadata['range']
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ValueError(f'{f.name}={value!r} must be a number in [{lo}, {hi}]')
                if not (math.isfinite(value) and lo <= value <= hi):
                    raise ValueError(f'{f.name}={value!r} is outside [{lo}, {hi}]')
            elif 'choices' in f.metadata:
                if value not in f.metadata['choices']:
                    raise ValueError(f'{f.name}={value!r} is not one of {f.metadata["choices"]}')
            elif f.metadata.get('text'):
                if not isinstance(value, str):
                    raise ValueError(f'{f.name}={value!r} must be a string')
            elif not isinstance(value, bool):
                raise ValueError(f'{f.name}={value!r} must be a bool')

    def updated(self, changes):
        """Return a validated copy; names this schema does not own are ignored."""
        own = {f.name: f for f in fields(self)}
        out = {}
        for k, v in changes.items():
            if k not in own:
                continue
            out[k] = float(v) if 'range' in own[k].metadata and not isinstance(v, bool) \
                and isinstance(v, (int, float)) else v
        return replace(self, **out)
