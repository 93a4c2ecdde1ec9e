"""
The simulator's one step: a command in, the next state and its odometry sample out (pure).

:class:`Vehicle` holds one UAV of :mod:`uav_sim.dynamics` with its disturbances (constant wind,
Gauss-Markov gust, sideslip) and advances it one fixed step at a time with the held command
(zero-order hold), exactly as the ``uav_sim`` node does on each lockstep step. The node, the
batch evaluation and the tracker's closed-loop simulation all fly this object, so a DDS run and
a batch run of the same encounter integrate the same numbers.

Order within a step k -> k + 1 (the node's): the odometry of step k is built from the state and
the gust of step k; the state is integrated with RK4 over [t_k, t_k + dt] with the wind
``wind + gust_k``; then the gust advances to k + 1.
"""

from dataclasses import dataclass
import math

import numpy as np

from uav_sim.disturbances import gust_initial, gust_step, sideslip
from uav_sim.dynamics import initial_state, rk4_step


@dataclass(frozen=True)
class OdometrySample:
    """
    What the simulator publishes on ``uav/odom`` for one step (REP-103, frame ``map``).

    Attributes
    ----------
    t : float
        Stamp [s].
    x, y : float
        Position [m].
    yaw : float
        Body (``base_link``) heading psi - beta [rad].
    vx, vy : float
        Ground velocity [m/s], frame ``map`` (the message carries it in the body frame).
    yaw_rate : float
        Body yaw rate omega [rad/s].

    """

    t: float
    x: float
    y: float
    yaw: float
    vx: float
    vy: float
    yaw_rate: float

    @property
    def course(self):
        """Direction of the ground velocity [rad]."""
        return math.atan2(self.vy, self.vx)

    @property
    def ground_speed(self):
        return math.hypot(self.vx, self.vy)

    @property
    def curvature(self):
        """Curvature flown, yaw rate / ground speed [1/m] (0 when not moving)."""
        v = self.ground_speed
        return self.yaw_rate / v if v > 1e-6 else 0.0


class Vehicle:
    """
    One simulated UAV and its disturbances, stepped with the held command.

    Parameters
    ----------
    model : VehicleModel
        Limits, lag and sideslip.
    pose : (float, float, float)
        Initial (x [m], y [m], psi [rad]); psi is the course of the air velocity.
    speed : float
        Initial air-speed command [m/s].
    dt : float
        Step [s], > 0.
    wind : (float, float)
        Constant wind [m/s].
    gust_std, gust_tau : float
        Gust sigma [m/s] and correlation time [s].
    rng : numpy.random.Generator, optional
        Gust randomness (needed when gust_std > 0).
    t0 : float
        Time of step 0 [s].

    """

    def __init__(self, model, pose, speed, dt, wind=(0.0, 0.0), gust_std=0.0, gust_tau=2.0,
                 rng=None, t0=0.0):
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'dt={dt!r} must be a finite value > 0 [s]')
        self.model = model
        self.dt = float(dt)
        self.t0 = float(t0)
        self.k = 0
        self.state = initial_state(pose[0], pose[1], pose[2])
        self.wind = np.asarray(wind, dtype=float).reshape(2).copy()
        self.gust_std, self.gust_tau, self.rng = float(gust_std), float(gust_tau), rng
        self.gust = gust_initial((2,), self.gust_std, rng)
        self.omega_cmd = 0.0
        self.speed_cmd = float(speed)

    @property
    def t(self):
        return self.t0 + self.k * self.dt

    def air_speed(self):
        """Return the air speed flown for the held command [m/s]."""
        m = self.model
        return (1.0 + m.speed_error) * min(max(self.speed_cmd, m.speed_min), m.speed_max)

    def odometry(self):
        """Return the :class:`OdometrySample` of the current step."""
        t = self.t
        m = self.model
        beta, _ = sideslip(t, m.sideslip_amplitude, m.sideslip_frequency, m.sideslip_phase)
        psi = float(self.state[2])
        v_air = self.air_speed()
        vx = v_air * math.cos(psi) + float(self.wind[0]) + float(self.gust[0])
        vy = v_air * math.sin(psi) + float(self.wind[1]) + float(self.gust[1])
        return OdometrySample(t, float(self.state[0]), float(self.state[1]), psi - float(beta),
                              vx, vy, float(self.state[3]))

    def hold(self, omega_cmd, speed_cmd=None):
        """Hold a new command (yaw rate [rad/s], air speed [m/s]) from this step on."""
        if not math.isfinite(omega_cmd) or (speed_cmd is not None
                                            and not math.isfinite(speed_cmd)):
            raise ValueError(f'command ({omega_cmd!r}, {speed_cmd!r}) must be finite')
        self.omega_cmd = float(omega_cmd)
        if speed_cmd is not None:
            self.speed_cmd = float(speed_cmd)

    def advance(self):
        """Integrate step k -> k + 1 with the held command; return the new odometry."""
        self.state = rk4_step(self.t, self.state, self.dt, self.omega_cmd, self.speed_cmd,
                              self.wind + self.gust, self.model)
        self.gust = gust_step(self.gust, self.dt, self.gust_std, self.gust_tau, self.rng)
        self.k += 1
        return self.odometry()

    def step(self, omega_cmd, speed_cmd=None):
        """Hold the command and advance one step (:meth:`hold` then :meth:`advance`)."""
        self.hold(omega_cmd, speed_cmd)
        return self.advance()
