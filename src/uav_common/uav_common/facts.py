"""
The mission facts: the four numbers several nodes must share, declared once (pure).

R_s, kappa_max, the cruise speed and the yaw-rate limit describe the vehicle and its mission,
not one node. Each node's schema takes the ones it uses from the factories below, so a fact has
one name, one unit, one range and one description in the whole stack, and a mission sets them
once for every node in a ROS params file with a ``/**`` section (``uav-mission``'s ``facts:``
key; for nodes started by hand, pass it first as ``--params-file``):

==============  ======  ======================================  ===============================
name            unit    meaning                                 read by
==============  ======  ======================================  ===============================
safety_radius   m       UAV safety radius R_s                   uav_sim, ph_planner, vo_avoider
kappa_max       1/m     curvature bound of every planned path   ph_planner, vo_avoider
cruise_speed    m/s     the UAV's speed along its path          all four nodes
yaw_rate_limit  rad/s   the vehicle's yaw-rate limit omega_max  all four nodes
==============  ======  ======================================  ===============================

``yaw_rate_limit`` is read by all four nodes: the simulator flies it, the tracker saturates its
command at it, the avoider turns at min(yaw_rate_limit, kappa_max v), and the planner refuses a
``kappa_max`` whose tightest turn, kappa_max v, the vehicle cannot fly (:func:`check_turn_rate`).
A node ignores a fact it does not read, as ROS does with a ``/**`` parameter a node does not
declare; any other unknown parameter stays an error.
"""

from uav_common.schema import number

#: The fact names, in the order of the table.
FACTS = ('safety_radius', 'kappa_max', 'cruise_speed', 'yaw_rate_limit')

#: Parameter names the facts replaced (a params file that still has one is told the new name).
RENAMED = {'speed': 'cruise_speed', 'omega_max': 'yaw_rate_limit'}


def safety_radius(default=5.0):
    """Declare the UAV safety radius R_s [m]: R_i = R_obstacle + R_s."""
    return number(default, 0.0, 1.0e4,
                  'UAV safety radius R_s; R_i = R_obstacle + R_s (a mission fact) [m]')


def kappa_max(default=0.01):
    """Declare the curvature bound kappa_max [1/m] of every planned path (turn radius 1/kappa)."""
    return number(default, 1e-5, 10.0,
                  'curvature bound of every planned path, turn radius 1/kappa (a mission '
                  'fact) [1/m]')


def cruise_speed(default=50.0, doc='the UAV speed along its path'):
    """Declare the cruise speed v [m/s]; ``doc`` says what this node does with it."""
    return number(default, 0.1, 500.0, f'{doc} (a mission fact) [m/s]')


def yaw_rate_limit(default=0.5, doc="the vehicle's yaw-rate limit, |omega| <= it"):
    """Declare the yaw-rate limit omega_max [rad/s]; ``doc`` says what this node does with it."""
    return number(default, 1e-3, 10.0, f'{doc} (a mission fact) [rad/s]')


def check_turn_rate(kappa_max, cruise_speed, yaw_rate_limit, where=''):
    """
    Refuse a curvature bound whose tightest turn the vehicle cannot fly: kappa_max v <= omega.

    A path of curvature kappa_max flown at the cruise speed v asks for a yaw rate kappa_max v
    (the paper mission: 0.01 1/m x 50 m/s = 0.5 rad/s within 0.6). Raises ValueError naming
    the three numbers and the kappa_max that would fit; ``where`` prefixes the message.
    """
    rate = float(kappa_max) * float(cruise_speed)
    if rate > float(yaw_rate_limit) * (1.0 + 1e-9):
        raise ValueError(
            f'{where}kappa_max {kappa_max:g} 1/m at cruise_speed {cruise_speed:g} m/s plans '
            f'turns of {rate:g} rad/s, more than the yaw_rate_limit {yaw_rate_limit:g} rad/s; '
            f'lower kappa_max to <= {float(yaw_rate_limit) / float(cruise_speed):.6g} or raise '
            'the limit')


def renamed_hint(name):
    """Return ' (renamed NEW)' for a parameter name a fact replaced, else ''."""
    new = RENAMED.get(name)
    return f' (renamed {new})' if new else ''
