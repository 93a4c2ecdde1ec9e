"""
The printed decision of section 2.3: guidance time, turn side, turn angle alpha, interrupt point Q.

Choices where the paper is silent (ERRATA "Section 2.3"; docs/vo_avoider.md lists them all):

- **Which obstacle decides Q**: the one that sets the guidance time t = min t_ci (the most
  imminent collision). The turn angle still covers all colliding obstacles (psi = max psi_i).
- **Which R**: R = R_i + q_margin of the deciding obstacle, R_i = R_obstacle + R_s (the radius
  the cone is built with); q_margin = 0 by default.
- **Heading at Q**: the turned velocity direction theta_u + side * alpha ('turned', the
  paper's "Q should be on the direction of the turn angle alpha"), or the chord from the
  detection point to Q ('chord').
- **Static obstacle** (theta_oi undefined): Q = O_i + R n, n the unit normal of the UAV
  velocity on the turn side.
- **INSIDE obstacles** (already within R_i) get turn angles (half-plane) and are reported, but
  they neither set the guidance time nor trigger a decision: a Q with t = 0 is meaningless.
"""

from dataclasses import dataclass
import math

import numpy as np

from uav_common.angles import wrap_angle
from vo_avoider.cones import (
    ConeStatus,
    check_obstacles,
    collision_cones,
    heading_velocity,
    turn_angles,
)

ANTICLOCKWISE = 1
CLOCKWISE = -1
NO_SIDE = 0

#: |v_o| below this [m/s] counts as a static obstacle (theta_o undefined).
STATIC_SPEED = 1e-9
#: |sin| of the angle between v_u and v_o below this: the obstacle velocity names no side.
PARALLEL_SIN = 1e-9


@dataclass(frozen=True, eq=False)
class Decision:
    """
    Outcome of the printed method at one detection instant.

    Attributes
    ----------
    needed : bool
        True when at least one obstacle is COLLIDING.
    report : ConeReport
        Cone test of every obstacle given.
    psi_i, phi_i : ndarray, shape (n,)
        Anticlockwise / clockwise turn angles [rad] (0 if not colliding, inf if that side
        cannot escape).
    psi, phi : float
        max psi_i and max phi_i over the colliding obstacles [rad] (0 when none).
    side : int
        +1 anticlockwise, -1 clockwise, 0 when no decision is needed.
    alpha : float
        Turn angle of the chosen side [rad]; inf when neither side escapes.
    escapable : bool
        False when both psi and phi are inf.
    side_fallback : bool
        True when the rule's side could not escape and the other side was taken.
    rule : str
        The turn-side rule used.
    guidance_time : float
        t = min t_ci [s] (inf when no decision is needed).
    deciding : int
        Index of the obstacle that sets t and Q (-1 when none).
    obstacle_at_t : ndarray, shape (2,)
        O_hat of the deciding obstacle after t [m].
    radius_q : float
        R used for Q [m].
    q : ndarray, shape (2,)
        Interrupt point Q [m].
    q_heading : float
        Heading given to the UAV at Q [rad].

    """

    needed: bool
    report: object
    psi_i: np.ndarray
    phi_i: np.ndarray
    psi: float
    phi: float
    side: int
    alpha: float
    escapable: bool
    side_fallback: bool
    rule: str
    guidance_time: float
    deciding: int
    obstacle_at_t: np.ndarray
    radius_q: float
    q: np.ndarray
    q_heading: float


def velocity_side(uav_heading, obstacle_velocity):
    """
    Return the side that turns the UAV velocity away from the obstacle velocity (0 if none).

    Notes
    -----
    Section 2.3: "the turn direction of the UAV velocity ... should be opposite to the obstacle
    velocity to avoid the second collision". Rotating v_u towards -v_o is anticlockwise when
    v_u x (-v_o) > 0, i.e. side = -sign(v_u x v_o). Parallel or static: 0 (no side named).

    """
    vo = np.asarray(obstacle_velocity, dtype=float)
    speed_o = float(np.hypot(vo[0], vo[1]))
    if speed_o <= STATIC_SPEED:
        return NO_SIDE
    cross = (math.cos(uav_heading) * vo[1] - math.sin(uav_heading) * vo[0]) / speed_o
    if abs(cross) <= PARALLEL_SIN:
        return NO_SIDE
    return ANTICLOCKWISE if cross < 0.0 else CLOCKWISE


def choose_side(psi, phi, rule, uav_heading, obstacle_velocity, preferred_side=NO_SIDE):
    """
    Pick the turn side; return (side, alpha, side_fallback).

    Parameters
    ----------
    psi, phi : float
        Anticlockwise and clockwise angles [rad] (inf: that side cannot escape).
    rule : {'less_angle', 'opposite_obstacle_velocity'}
        ERRATA "Two turn-side rules". 'less_angle' is alpha = min(psi, phi), ties going
        anticlockwise; 'opposite_obstacle_velocity' uses :func:`velocity_side` of the deciding
        obstacle and falls back to 'less_angle' when that names no side.
    uav_heading : float
        theta_u [rad].
    obstacle_velocity : array_like, shape (2,)
        Velocity of the deciding obstacle [m/s].
    preferred_side : int
        A side to keep (hysteresis: no flip-flopping), used when it can escape.

    """
    if rule not in ('less_angle', 'opposite_obstacle_velocity'):
        raise ValueError(f"rule={rule!r} must be 'less_angle' or 'opposite_obstacle_velocity'")
    angle = {ANTICLOCKWISE: psi, CLOCKWISE: phi}
    side = NO_SIDE
    if preferred_side in angle:
        side = preferred_side
    elif rule == 'opposite_obstacle_velocity':
        side = velocity_side(uav_heading, obstacle_velocity)
    if side == NO_SIDE:
        side = ANTICLOCKWISE if psi <= phi else CLOCKWISE
    fallback = False
    if math.isinf(angle[side]) and not math.isinf(angle[-side]):
        side, fallback = -side, True
    return side, angle[side], fallback


def interrupt_point(obstacle_at_t, obstacle_velocity, radius, uav_heading, side, printed=True):
    """
    Return Q for the deciding obstacle.

    Parameters
    ----------
    obstacle_at_t : array_like, shape (2,)
        O_hat_i, the obstacle centre after the guidance time [m].
    obstacle_velocity : array_like, shape (2,)
        v_oi [m/s].
    radius : float
        R [m].
    uav_heading : float
        theta_u [rad] (used for static obstacles and for ``printed=False``).
    side : int
        Turn side, +1 or -1.
    printed : bool
        True: the paper's formula, Q behind the obstacle whatever the side. False: Q on the
        side of the turn: behind the obstacle when the turn is away from its velocity, ahead of
        it otherwise (used by the verification for the other side).

    Notes
    -----
    Section 2.3, the equation for (x_hat_u, y_hat_u):
    Q = O_hat_i + R (cos(pi + theta_oi), sin(pi + theta_oi)) = O_hat_i - R v_oi / |v_oi|.
    The paper gives no equation number. A static obstacle has no theta_oi: Q = O_hat_i + R n
    with n the unit normal of v_u on the turn side (our completion).

    """
    o = np.asarray(obstacle_at_t, dtype=float)
    vo = np.asarray(obstacle_velocity, dtype=float)
    speed_o = float(np.hypot(vo[0], vo[1]))
    normal = side * np.array([-math.sin(uav_heading), math.cos(uav_heading)])
    if speed_o <= STATIC_SPEED:
        return o + radius * normal
    behind = -vo / speed_o
    if printed:
        return o + radius * behind
    vside = velocity_side(uav_heading, vo)
    if vside == NO_SIDE:     # head-on or overtaking: offset sideways on the turn side
        return o + radius * normal
    return o + radius * (behind if vside == side else -behind)


def decide(uav_position, uav_heading, speed, positions, velocities, radii, config,
           preferred_side=NO_SIDE):
    """
    Apply the printed method of section 2.3 to one scene.

    Parameters
    ----------
    uav_position : array_like, shape (2,)
        P_u at the detection instant [m].
    uav_heading : float
        theta_u [rad].
    speed : float
        UAV speed v [m/s], > 0.
    positions, velocities : array_like, shape (n, 2)
        Obstacles in range [m], [m/s], at the same instant.
    radii : array_like, shape (n,)
        Combined radii R_i = R_obstacle + R_s [m].
    config : AvoiderConfig
        turn_side_rule, q_margin, q_heading, max_turn.
    preferred_side : int
        Side to keep if it can escape (hysteresis).

    Returns
    -------
    Decision

    Notes
    -----
    Section 2.3: guidance time t = min(t_c1, ..., t_cm) over the m colliding obstacles;
    psi = max psi_i, phi = max phi_i, alpha = min(psi, phi) ('less_angle'); O_hat_i = O_i +
    v_oi t; Q from :func:`interrupt_point`.

    """
    pos, vel, rad = check_obstacles(positions, velocities, radii)
    pu = np.asarray(uav_position, dtype=float)
    speed = float(speed)
    if not (math.isfinite(speed) and speed > 0.0):
        raise ValueError(f'speed={speed!r} must be a finite value > 0 [m/s]')
    heading = float(uav_heading)
    report = collision_cones(pu, heading_velocity(speed, heading), pos, vel, rad)
    psi_i, phi_i = turn_angles(speed, heading, pos, vel, report, config.max_turn)
    colliding = report.status == ConeStatus.COLLIDING
    if not np.any(colliding):
        nan2 = np.zeros(2)
        return Decision(False, report, psi_i, phi_i, 0.0, 0.0, NO_SIDE, 0.0, True, False,
                        config.turn_side_rule, math.inf, -1, nan2, 0.0, pu.copy(), heading)
    psi = float(np.max(psi_i[colliding]))
    phi = float(np.max(phi_i[colliding]))
    ttc = np.where(colliding, report.time_to_collision, math.inf)
    k = int(np.argmin(ttc))
    t = float(ttc[k])
    side, alpha, fallback = choose_side(psi, phi, config.turn_side_rule, heading, vel[k],
                                        preferred_side)
    o_hat = pos[k] + vel[k] * t
    radius_q = max(float(rad[k] + config.q_margin), 0.0)
    q = interrupt_point(o_hat, vel[k], radius_q, heading, side, printed=True)
    escapable = not math.isinf(alpha)
    q_heading = q_heading_for(config.q_heading, pu, heading, side, alpha, q)
    return Decision(True, report, psi_i, phi_i, psi, phi, side, alpha, escapable, fallback,
                    config.turn_side_rule, t, k, o_hat, radius_q, q, q_heading)


def q_heading_for(rule, uav_position, uav_heading, side, alpha, q):
    """
    Return the heading at Q [rad] for a heading rule ('turned' or 'chord').

    'turned' is theta_u + side * alpha (the turned velocity); it becomes 'chord' when alpha is
    inf (no escaping turn).

    """
    if rule == 'turned' and math.isfinite(alpha):
        return wrap_angle(uav_heading + side * alpha)
    d = np.asarray(q, dtype=float) - np.asarray(uav_position, dtype=float)
    return math.atan2(d[1], d[0])
