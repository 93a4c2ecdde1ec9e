"""
Parameter schema of the ``uav_sim`` node: one frozen dataclass for ROS and for the tests.

Every field has a default, a description with its unit and, for numbers, a range. Field names
are the ROS parameter names, except the obstacle arrays, whose ROS names are dotted
(``obstacles.x`` is field ``obstacles_x``; see :data:`ROS_NAMES`), so that a params file can
nest them under ``obstacles:``.

Obstacle encoding (flat double arrays, n obstacles, obstacle i has id i):

- ``obstacles.x``, ``obstacles.y`` [m]: start positions, at t = 0;
- ``obstacles.vx``, ``obstacles.vy`` [m/s]: velocities;
- ``obstacles.radius`` [m]: radii (> 0);
- ``obstacles.waypoints``: flat triples ``i, x, y`` [-, m, m]. An obstacle that has waypoints
  is scripted: it leaves its start at t = 0, goes through its waypoints in the order given at
  the speed hypot(vx_i, vy_i) (> 0 required) and stays at the last one. An obstacle without
  waypoints moves at the constant velocity (vx_i, vy_i).
"""

from dataclasses import dataclass
import math
import re

import numpy as np

from uav_common import facts, schema
from uav_common.schema import choice, flag, number, numbers, strings, text
from uav_sim.dynamics import MAX_DT_OVER_TAU, VehicleModel
from uav_sim.scenario import MissionSpec, constant_velocity, scripted

MODES = ('realtime', 'lockstep')


@dataclass(frozen=True)
class SimConfig:
    """Initial pose, vehicle, disturbances, mission, obstacles and timing of the simulator."""

    # Initial pose: the paper's section 5 start (0, 0, pi/9).
    x0: float = number(0.0, -1e5, 1e5, 'initial x [m], frame map', read_only=True)
    y0: float = number(0.0, -1e5, 1e5, 'initial y [m], frame map', read_only=True)
    yaw0: float = number(math.pi / 9.0, -2 * math.pi, 2 * math.pi,
                         'initial course psi [rad], from +x anticlockwise', read_only=True)
    # Vehicle.
    cruise_speed: float = facts.cruise_speed(doc='air speed v (the paper: 50)')
    speed_from_cmd: bool = flag(False, 'use uav/cmd linear.x as the speed command, clipped '
                                         'to [speed_min, speed_max]; else fly at cruise_speed')
    speed_min: float = number(10.0, 0.1, 500.0, 'lowest speed command [m/s]')
    speed_max: float = number(100.0, 0.1, 500.0, 'highest speed command [m/s]')
    yaw_rate_limit: float = facts.yaw_rate_limit()
    yaw_rate_tau: float = number(0.0, 0.0, 10.0, 'yaw-rate first-order lag tau, 0 = none [s]')
    yaw_accel_limit: float = number(0.0, 0.0, 1000.0,
                                    'yaw-acceleration limit (roll-in: alpha_max = g p_max / v '
                                    'for a roll-rate limit p_max), 0 = none, the ideal vehicle '
                                    '[rad/s^2]')
    # Disturbances.
    wind_x: float = number(0.0, -100.0, 100.0, 'constant wind x [m/s], frame map')
    wind_y: float = number(0.0, -100.0, 100.0, 'constant wind y [m/s], frame map')
    gust_std: float = number(0.0, 0.0, 50.0, 'gust standard deviation per axis [m/s]')
    gust_tau: float = number(2.0, 0.01, 1000.0, 'gust correlation time [s]')
    sideslip_amplitude: float = number(0.0, 0.0, 0.5, 'sideslip amplitude A [rad]')
    sideslip_frequency: float = number(0.0, 0.0, 10.0, 'sideslip frequency f [Hz]')
    sideslip_phase: float = number(0.0, -2 * math.pi, 2 * math.pi, 'sideslip phase [rad]')
    speed_error: float = number(0.0, -0.9, 1.0, 'speed error e: flown speed (1+e) v [-]')
    seed: int = number(0, 0, 2**31 - 1, 'seed of every random stream (gusts, feed) [-]',
                    read_only=True)
    # Mission.
    goal_x: float = number(200.0, -1e5, 1e5, 'goal x [m] (the paper: 200)')
    goal_y: float = number(500.0, -1e5, 1e5, 'goal y [m] (the paper: 500)')
    goal_tolerance: float = number(10.0, 0.01, 1e4, 'goal reached within this distance [m]')
    safety_radius: float = facts.safety_radius()
    timeout: float = number(60.0, 0.1, 1e5, 'mission timeout, simulated time [s]')
    # Obstacles and their feed.
    obstacles_x: tuple = numbers((), 'obstacle start x [m], one per obstacle')
    obstacles_y: tuple = numbers((), 'obstacle start y [m]')
    obstacles_vx: tuple = numbers((), 'obstacle velocity x [m/s] (speed if scripted)')
    obstacles_vy: tuple = numbers((), 'obstacle velocity y [m/s] (speed if scripted)')
    obstacles_radius: tuple = numbers((), 'obstacle radius [m], > 0')
    obstacles_waypoints: tuple = numbers((), 'flat triples i, x, y [-, m, m] of scripted '
                                            'obstacles')
    # A fleet (uav_sim.fleet): one entry per vehicle; empty = the single UAV above.
    fleet_names: tuple = strings((), 'fleet: vehicle names = their namespaces (topics '
                                      '<name>/uav/odom, <name>/uav/cmd, <name>/<ack topic>); '
                                      'empty = one UAV on the topics without a prefix',
                                  read_only=True, nonempty=True)
    fleet_x0: tuple = numbers((), 'fleet: initial x of each vehicle [m]', read_only=True)
    fleet_y0: tuple = numbers((), 'fleet: initial y [m]', read_only=True)
    fleet_yaw0: tuple = numbers((), 'fleet: initial course [rad]', read_only=True)
    fleet_speed: tuple = numbers((), 'fleet: air speed of each vehicle [m/s]', read_only=True)
    fleet_goal_x: tuple = numbers((), 'fleet: goal x of each vehicle [m]', read_only=True)
    fleet_goal_y: tuple = numbers((), 'fleet: goal y of each vehicle [m]', read_only=True)
    fleet_traffic: bool = flag(False, 'fleet: also publish each vehicle its own feed '
                                        '<name>/obstacles: the obstacles plus every other '
                                        'flying vehicle (radius R_s, exact, as ADS-B)',
                                 read_only=True)
    feed_position_std: float = number(0.0, 0.0, 100.0, 'feed position noise std [m]')
    feed_velocity_std: float = number(0.0, 0.0, 100.0, 'feed velocity noise std [m/s]')
    feed_dropout: float = number(0.0, 0.0, 1.0, 'probability an obstacle is missing from a feed '
                                                'message [-]')
    # Timing.
    dt: float = number(0.02, 1e-4, 1.0, 'simulation step [s]', read_only=True)
    start_step: int = number(0, 0, 10**9, 'index k0 of the first step: the clock starts at '
                                          'k0 dt with the vehicles at x0, y0, yaw0 (a '
                                          'respawned simulator resumes there; 0 = a new '
                                          'mission)', read_only=True)
    mode: str = choice('realtime', MODES, "'realtime' (wall timer at dt) or 'lockstep'",
                       read_only=True)
    lockstep_timeout: float = number(0.5, 1e-3, 60.0, 'lockstep: wall time to wait for the '
                                                      'command of a step before going on [s]')
    start_when_subscribed: bool = flag(True, 'hold the clock until uav/odom has a subscriber')
    lockstep_wait_topics: tuple = strings(
        (), 'lockstep: std_msgs/Header acknowledgement topics; step k waits for one stamped '
            't_k on each (and for the command), up to lockstep_timeout', read_only=True,
        nonempty=True)
    lockstep_path_topic: str = text(
        '', "lockstep: acknowledgement topic on which frame_id 'path' means 'holds the path "
            "stamped so'; an 'interrupt' ack on step k then also waits for the path ack "
            "stamped t_k, and the clock starts only after one path ack ('' = none)",
        read_only=True)
    lockstep_intent_topic: str = text(
        '', "fleet, lockstep: per vehicle, the avoider's acknowledgements of the other "
            "vehicles' paths (std_msgs/Header, frame_id the vehicle whose path it holds, "
            'stamped as that path); an interrupt of vehicle j on step k then also waits for '
            'every other flying vehicle to hold the path of j stamped t_k, and the clock '
            "starts only once each holds every other vehicle's first path ('' = none)",
        read_only=True)
    start_readers: tuple = strings(
        (), "hold the clock until every node named here reads each vehicle's odometry (and "
            "the simulator's writer matched it): uav-mission names its recorder, so the bag "
            'holds the flight from step 0', read_only=True, nonempty=True)
    start_topic: str = text('', "hold the clock until a std_msgs/Empty arrives on this "
                                  "topic (latched; the orchestrator's go) ('' = do not wait)",
                              read_only=True)
    markers_period: float = number(0.5, 0.0, 60.0, 'marker period, simulated time; 0 = every '
                                                   'step [s]')
    status_period: float = number(0.2, 0.0, 60.0, 'mission status period while running, '
                                                  'simulated time; 0 = every step [s]')

    def __post_init__(self):
        schema.validate(self, ros_name)
        if self.speed_min > self.speed_max:
            raise ValueError(f'speed_min={self.speed_min} must be <= speed_max={self.speed_max}')
        if not self.speed_min <= self.cruise_speed <= self.speed_max:
            raise ValueError(f'cruise_speed={self.cruise_speed} is outside [speed_min, '
                             'speed_max] = '
                             f'[{self.speed_min}, {self.speed_max}]')
        if self.yaw_rate_tau > 0.0 and self.dt > MAX_DT_OVER_TAU * self.yaw_rate_tau:
            raise ValueError(f'dt={self.dt} must be <= {MAX_DT_OVER_TAU} * yaw_rate_tau '
                             f'(= {MAX_DT_OVER_TAU * self.yaw_rate_tau}) for a stable lag')
        n = len(self.obstacles_x)
        for name in ('obstacles_y', 'obstacles_vx', 'obstacles_vy', 'obstacles_radius'):
            if len(getattr(self, name)) != n:
                raise ValueError(f'{ros_name(name)} has {len(getattr(self, name))} values; '
                                 f'obstacles.x has {n}')
        if any(not r > 0.0 for r in self.obstacles_radius):
            raise ValueError(f'obstacles.radius={list(self.obstacles_radius)} must all be > 0')
        nv = len(self.fleet_names)
        if len(set(self.fleet_names)) != nv:
            raise ValueError(f'fleet.names={list(self.fleet_names)} must be unique')
        for name in self.fleet_names:
            if not _VEHICLE_NAME.match(name):
                raise ValueError(f'fleet.names: {name!r} must be letters, digits and _, '
                                 'starting with a letter (it becomes a namespace)')
        for name in FLEET_ARRAYS:
            if len(getattr(self, name)) != nv:
                raise ValueError(f'{ros_name(name)} has {len(getattr(self, name))} values; '
                                 f'fleet.names has {nv}')
        for v in self.fleet_speed:
            if not self.speed_min <= v <= self.speed_max:
                raise ValueError(f'fleet.speed {v} is outside [speed_min, speed_max] = '
                                 f'[{self.speed_min}, {self.speed_max}]')
        wp = self.obstacles_waypoints
        if len(wp) % 3:
            raise ValueError(f'obstacles.waypoints has {len(wp)} values, not a multiple of 3 '
                             f'(triples i, x, y)')
        for i in wp[0::3]:
            if i != int(i) or not 0 <= i < n:
                raise ValueError(f'obstacles.waypoints index {i!r} is not an obstacle index in '
                                 f'[0, {n})')
            if math.hypot(self.obstacles_vx[int(i)], self.obstacles_vy[int(i)]) == 0.0:
                raise ValueError(f'scripted obstacle {int(i)} needs a speed: '
                                 f'hypot(obstacles.vx, obstacles.vy) is 0')

    def updated(self, changes):
        """Return a validated copy; names (ROS or field) this schema does not own are ignored."""
        return schema.updated(self, changes, FIELD_NAMES)

    def vehicle_model(self):
        """Return the :class:`uav_sim.dynamics.VehicleModel` of this configuration."""
        return VehicleModel(
            yaw_rate_limit=self.yaw_rate_limit, yaw_rate_tau=self.yaw_rate_tau,
            yaw_accel_limit=self.yaw_accel_limit,
            speed_min=self.speed_min, speed_max=self.speed_max, speed_error=self.speed_error,
            sideslip_amplitude=self.sideslip_amplitude,
            sideslip_frequency=self.sideslip_frequency, sideslip_phase=self.sideslip_phase)

    def mission_spec(self):
        """Return the :class:`uav_sim.scenario.MissionSpec` of this configuration."""
        return MissionSpec((self.goal_x, self.goal_y), self.goal_tolerance, self.safety_radius,
                           self.timeout)

    def vehicles(self):
        """
        Return [(name, (x0, y0, yaw0), speed, MissionSpec)] of every simulated vehicle.

        Without a fleet: one vehicle named '' (topics without a prefix) from x0, y0, yaw0,
        cruise_speed and goal_x, goal_y.
        """
        if not self.fleet_names:
            return [('', (self.x0, self.y0, self.yaw0), self.cruise_speed,
                     self.mission_spec())]
        return [(name, (self.fleet_x0[i], self.fleet_y0[i], self.fleet_yaw0[i]),
                 self.fleet_speed[i],
                 MissionSpec((self.fleet_goal_x[i], self.fleet_goal_y[i]), self.goal_tolerance,
                             self.safety_radius, self.timeout))
                for i, name in enumerate(self.fleet_names)]

    def obstacle_tracks(self):
        """Return the obstacle tracks, id i for the i-th obstacle (module docstring)."""
        wp = np.asarray(self.obstacles_waypoints, dtype=float).reshape(-1, 3)
        tracks = []
        for i in range(len(self.obstacles_x)):
            start = (self.obstacles_x[i], self.obstacles_y[i])
            vel = (self.obstacles_vx[i], self.obstacles_vy[i])
            mine = wp[wp[:, 0] == i, 1:]
            if mine.size:
                tracks.append(scripted(i, np.vstack([start, mine]), math.hypot(*vel),
                                       self.obstacles_radius[i]))
            else:
                tracks.append(constant_velocity(i, start, vel, self.obstacles_radius[i]))
        return tracks


#: Per-vehicle arrays of a fleet, one value per fleet.names entry.
FLEET_ARRAYS = ('fleet_x0', 'fleet_y0', 'fleet_yaw0', 'fleet_speed', 'fleet_goal_x',
                'fleet_goal_y')
_VEHICLE_NAME = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')

#: Field name -> ROS parameter name, where they differ.
ROS_NAMES = {'fleet_names': 'fleet.names', **{n: n.replace('fleet_', 'fleet.', 1)
                                               for n in FLEET_ARRAYS},
             'obstacles_x': 'obstacles.x', 'obstacles_y': 'obstacles.y',
             'obstacles_vx': 'obstacles.vx', 'obstacles_vy': 'obstacles.vy',
             'obstacles_radius': 'obstacles.radius',
             'obstacles_waypoints': 'obstacles.waypoints'}
#: ROS parameter name -> field name.
FIELD_NAMES = {v: k for k, v in ROS_NAMES.items()}


def ros_name(field_name):
    """Return the ROS parameter name of a schema field."""
    return ROS_NAMES.get(field_name, field_name)
