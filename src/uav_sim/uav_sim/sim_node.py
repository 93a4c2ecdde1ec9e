"""
ROS 2 node ``uav_sim``: the kinematic UAV, the moving obstacles and the simulated clock.

The node owns simulated time: sim time is k·dt for step k, every output is stamped with it, and
the node publishes ``/clock`` itself. It never steps on sim time; its own timers run on the
steady (wall) clock, so ``use_sim_time`` has no effect on it.

Modes
-----
- ``realtime``: a wall timer of period dt advances one step per tick with the latest command.
- ``lockstep``: step k's outputs (``/clock``, ``uav/odom``, ``obstacles``) are published, then
  the step to k+1 happens as soon as a ``uav/cmd`` whose header stamp equals step k's stamp
  arrives (event driven, from the command callback), or after ``lockstep_timeout`` wall seconds
  with the last command held (a counted *fallback*). Commands with another stamp are counted as
  stale and ignored.
- lockstep handshake across nodes (``lockstep_wait_topics``, ``lockstep_path_topic``): every
  node that acts on the odometry publishes a std_msgs/Header acknowledgement stamped with the
  odometry stamp it processed, with frame_id ``'step'``. Step k -> k+1 happens when the command
  stamped t_k *and* one ack stamped t_k on every wait topic have arrived. A command or an ack
  without a frame_id is a stranger's (an unset stamp is step 0's) and is counted ``foreign``.
  An ack with frame_id ``'interrupt'`` (the avoider issued an interrupt point on step k) makes
  the step also wait for an ack with frame_id ``'path'`` stamped t_k on
  ``lockstep_path_topic`` (the tracker holds the replanned path, whose stamp is the
  interrupt's), so that the command of step k+1 deterministically uses the new path. The
  same ``lockstep_timeout`` bounds the whole wait (a counted fallback). In a fleet with
  ``lockstep_intent_topic`` (the avoiders predict the other vehicles along their paths), that
  step also waits for every other flying vehicle's avoider to acknowledge the new path there
  (frame_id the interrupting vehicle's name, stamp t_k), so that every avoider uses it from
  step k+1 on (vo_avoider.intent).

Start: with ``start_when_subscribed`` the clock is held at 0 until ``uav/odom`` has a
subscriber (and, in lockstep, ``uav/cmd`` a publisher, every wait topic a publisher and, with
``lockstep_path_topic``, one ``'path'`` ack has arrived: the tracker holds its first path; with
``lockstep_intent_topic``, every vehicle's avoider holds every other vehicle's first path). With
``start_topic`` it is also held until a std_msgs/Empty arrives there (the orchestrator's go,
once it sees every node in the graph). The run stops stepping when the mission
ends (goal reached, collision, timeout) and keeps re-publishing the final status once a second.

Fleet: with ``fleet.names`` the node simulates one vehicle per name (``uav_sim.fleet``): its
odometry on ``<name>/uav/odom``, its command on ``<name>/uav/cmd``, its acknowledgements on
``<name>/<wait topic>``; ``/clock``, ``obstacles``, the markers and the mission status stay
global. A step waits for every vehicle still flying. A vehicle that reached its goal lands (it
leaves the world); the mission ends with goal_reached when every vehicle has, with collision
when one hits an obstacle or two safety circles meet (``collision_pair``), and reports
``min_pair_separation`` (minimum over pairs and time of centre distance - 2 R_s).

Command: ``uav/cmd`` angular.z is the yaw-rate command [rad/s]; linear.x is the speed command
[m/s] when ``speed_from_cmd`` is true and is ignored otherwise (the paper flies at constant
speed). Both are held over the step (zero-order hold). Before the first command the yaw rate
is 0.
"""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Empty, Header
from visualization_msgs.msg import Marker, MarkerArray

from uav_common import topics
from uav_common.convert_ros import seconds_to_stamp, yaw_to_quaternion
from uav_common.managed_ros import ManagedNode
from uav_common.node_main_ros import run_node
from uav_common.obstacles_ros import obstacles_to_cloud
from uav_common.params_ros import check_parameters, declare_from_schema
from uav_common.qos_ros import (
    COMMAND_QOS,
    INTENT_ACK_QOS,
    LATCHED_QOS,
    SENSOR_PUB_QOS,
    STATE_PUB_QOS,
    STATE_QOS,
)
from uav_sim.config import SimConfig, ros_name
from uav_sim.fleet import World
from uav_sim.scenario import (
    COLLISION,
    RUNNING,
    TIMEOUT,
    measure,
)
from uav_sim.stepper import Vehicle

#: /clock is reliable (a best-effort subscriber, as rclpy's TimeSource, still matches).
CLOCK_QOS = STATE_QOS
#: Mission status is latched so a late subscriber (the orchestrator) gets the final outcome.
MISSION_STATUS_QOS = LATCHED_QOS
MAP_FRAME = topics.MAP_FRAME
#: Step acknowledgements: reliable volatile for the wait topics (compatible with any reliable
#: publisher), transient-local for the path topic so that the first path ack, sent before the
#: sim's reader matched, is not lost (the tracker publishes it transient-local).
ACK_QOS = STATE_QOS
START_REPORT_PERIOD = 5.0    # [s] wall: how often a waiting start says what it waits for
PATH_ACK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
INTERRUPT_FRAME = topics.INTERRUPT_FRAME
PATH_FRAME = topics.PATH_FRAME
BASE_FRAME = 'base_link'
START_POLL_PERIOD = 0.05   # [s] wall, while waiting for subscribers
FINAL_STATUS_PERIOD = 1.0  # [s] wall, after the mission ended
CIRCLE_POINTS = 37


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class _Slot:
    """One simulated vehicle of the node: stepper, monitor, topics and lockstep handshake."""

    def __init__(self, name, vehicle, monitor):
        self.name, self.vehicle, self.monitor = name, vehicle, monitor
        self.prefix = f'{name}/' if name else ''
        self.odom_pub = None
        self.traffic_pub = None
        self.have_path = False
        self.intent_first = set()   # vehicles whose first path this one's avoider holds
        self.reset()

    def topic(self, base):
        return self.prefix + base

    def reset(self):
        self.cmd_ok = self.interrupted = self.path_ok = False
        self.acked = set()
        self.intent_ok = set()      # vehicles whose path of this step its avoider holds

    @property
    def active(self):
        """Still flying: not landed at its goal, and the mission not ended."""
        return not self.monitor.status.finished


class SimNode(ManagedNode):
    """The simulator node: a lifecycle node (:mod:`uav_common.managed_ros`)."""

    def __init__(self, autostart=None, **node_options):
        # node_options (cli_args, context, ...) let uav-container compose several nodes in one
        # process, each with its own ROS arguments
        super().__init__('uav_sim', autostart=autostart, **node_options)

    def _configure(self):
        self._config = SimConfig(**declare_from_schema(self, SimConfig, ros_name=ros_name))
        if self.get_parameter('use_sim_time').value:
            self.get_logger().warn('use_sim_time is true: ignored, uav_sim drives /clock itself')
        self._watch_parameters(self._check_parameters, self._apply_parameters)
        c = self._config
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._model = c.vehicle_model()
        gust_seq, feed_seq = np.random.SeedSequence(c.seed).spawn(2)
        self._gust_rng = np.random.default_rng(gust_seq)
        self._feed_rng = np.random.default_rng(feed_seq)
        names, vehicles, specs = [], [], []
        for name, pose, speed, spec in c.vehicles():
            names.append(name)
            specs.append(spec)
            vehicles.append(Vehicle(self._model, pose, speed, c.dt, (c.wind_x, c.wind_y),
                                    c.gust_std, c.gust_tau, self._gust_rng))
        self._fleet = bool(c.fleet_names)
        # the world's step is uav_sim.fleet.World, the one the fleet evaluation steps too
        self._world = World(names, vehicles, specs, c.obstacle_tracks(), c.safety_radius, c.dt,
                            k=c.start_step, fleet=self._fleet)
        self._slots = []
        for name, vehicle, monitor in zip(names, vehicles, self._world.monitors, strict=True):
            slot = _Slot(name, vehicle, monitor)
            # a resumed mission (start_step > 0) is flying a path already; the ack of its
            # first path is no longer in the ack topic's history (step acks came after it)
            slot.have_path = not c.lockstep_path_topic or c.start_step > 0
            self._slots.append(slot)
        self._counts = {'lockstep_matched': 0, 'lockstep_fallbacks': 0, 'stale_commands': 0,
                        'commands': 0, 'acks': 0, 'stale_acks': 0, 'interrupt_steps': 0,
                        'foreign': 0, 'intent_acks': 0}
        self._go = not c.start_topic
        self._started = False
        self._wall_start = None
        self._waiting_since = None
        self._step_timer = None
        self._final_timer = None

        self._clock_pub = self.create_lifecycle_publisher(ClockMsg, topics.CLOCK, CLOCK_QOS)
        self._obst_pub = self.create_lifecycle_publisher(PointCloud2, topics.OBSTACLES,
                                                         SENSOR_PUB_QOS)
        self._marker_pub = self.create_lifecycle_publisher(MarkerArray, topics.MARKERS,
                                                           STATE_QOS)
        self._status_pub = self.create_lifecycle_publisher(DiagnosticArray,
                                                           topics.MISSION_STATUS,
                                                           MISSION_STATUS_QOS)
        for slot in self._slots:
            slot.odom_pub = self.create_lifecycle_publisher(Odometry, slot.topic(topics.ODOM),
                                                            STATE_PUB_QOS)
            if self._fleet and c.fleet_traffic:
                slot.traffic_pub = self.create_lifecycle_publisher(
                    PointCloud2, slot.topic(topics.OBSTACLES), SENSOR_PUB_QOS)

    def _activate(self):
        c = self._config
        ack_topics = list(dict.fromkeys(c.lockstep_wait_topics))
        if c.lockstep_path_topic and c.lockstep_path_topic not in ack_topics:
            ack_topics.append(c.lockstep_path_topic)
        for slot in self._slots:
            self.create_subscription(TwistStamped, slot.topic(topics.CMD),
                                     lambda msg, slot=slot: self._on_cmd(slot, msg),
                                     COMMAND_QOS)
            if c.mode == 'lockstep':
                for topic in ack_topics:
                    qos = PATH_ACK_QOS if topic == c.lockstep_path_topic else ACK_QOS
                    self.create_subscription(
                        Header, slot.topic(topic),
                        lambda msg, slot=slot, topic=topic: self._on_ack(slot, topic, msg), qos)
            if c.mode == 'lockstep' and self._fleet and c.lockstep_intent_topic:
                self.create_subscription(
                    Header, slot.topic(c.lockstep_intent_topic),
                    lambda msg, slot=slot: self._on_intent(slot, msg), INTENT_ACK_QOS)
        if c.start_topic:
            self.create_subscription(Empty, c.start_topic, self._on_go, LATCHED_QOS)
        self._start_timer = self.create_timer(START_POLL_PERIOD, self._on_start_poll,
                                              clock=self._wall)
        where = (f'{len(self._slots)} vehicles ({", ".join(c.fleet_names)})' if self._fleet
                 else f'goal ({c.goal_x}, {c.goal_y})')
        self.get_logger().info(
            f'mode {c.mode}, dt {c.dt} s, {len(self._world.tracks)} obstacle(s), {where}, timeout '
            f'{c.timeout} s; waiting for subscribers'
            if c.start_when_subscribed else f'mode {c.mode}, dt {c.dt} s')

    def _deactivate(self):
        # the timers are gone with the deactivation; activated again, the simulator waits for
        # its subscribers (and the go) once more and goes on from the step it is at
        self._started = self._started and self._status.finished
        self._step_timer = self._final_timer = None
        self._waiting_since = None

    # -- parameters ---------------------------------------------------------------------------

    def _check_parameters(self, params):
        return check_parameters(self._config, params)

    def _apply_parameters(self, params):
        self._config = self._config.updated({p.name: p.value for p in params})
        self._model = self._config.vehicle_model()
        c = self._config
        for slot, (_name, _pose, _speed, spec) in zip(self._slots, c.vehicles(), strict=True):
            v = slot.vehicle
            v.model, v.wind[:] = self._model, (c.wind_x, c.wind_y)
            v.gust_std, v.gust_tau = c.gust_std, c.gust_tau
            slot.monitor.spec = spec
        self._world.tracks = list(self._config.obstacle_tracks())

    # -- start, step, stop --------------------------------------------------------------------

    def _on_start_poll(self):
        try:
            if self._started:
                return
            c = self._config
            if not c.start_when_subscribed and not self._go:
                self._publish_clock()
                return
            if c.start_when_subscribed:
                missing = [why for s in self._slots for why in self._not_ready(s)]
                if missing or not self._go:
                    # say what the start waits for, every few seconds (a silent wait is a
                    # mission that looks hung)
                    self.get_logger().info(
                        'start waits for: ' + ', '.join(
                            missing + ([] if self._go else [f'the go on {c.start_topic}'])),
                        throttle_duration_sec=START_REPORT_PERIOD)
                    self._publish_clock()
                    return
            self.destroy_timer(self._start_timer)
            self._started = True
            self._wall_start = time.monotonic()
            self.get_logger().info('starting the clock')
            self._publish_step(self._slots)
            if self._status.finished:
                self._finish()
            elif c.mode == 'realtime':
                self._step_timer = self.create_timer(c.dt, self._on_realtime_tick,
                                                     clock=self._wall)
            else:
                self._waiting_since = time.monotonic()
                period = min(0.05, max(0.002, 0.1 * c.lockstep_timeout))
                self._step_timer = self.create_timer(period, self._on_lockstep_watchdog,
                                                     clock=self._wall)
        except Exception as err:  # noqa: BLE001 - a callback must never raise
            self.get_logger().error(f'start failed: {err!r}', throttle_duration_sec=1.0)

    def _not_ready(self, slot):
        """Return what the start of ``slot``'s vehicle still waits for (empty: ready)."""
        c = self._config
        odom = slot.topic(topics.ODOM)
        if self.count_subscribers(odom) == 0:
            return [f'a subscriber of {odom}']
        readers = {i.node_name for i in self.get_subscriptions_info_by_topic(odom)}
        waited = [f'{name} reading {odom}' for name in c.start_readers if name not in readers]
        if waited:
            return waited
        if c.mode != 'lockstep':
            return []
        out = [f'a publisher of {slot.topic(t)}' for t in (topics.CMD, *c.lockstep_wait_topics)
               if self.count_publishers(slot.topic(t)) == 0]
        if not slot.have_path:
            out.append(f'the path acknowledgement on {slot.topic(c.lockstep_path_topic)}')
        if self._fleet and c.lockstep_intent_topic and c.start_step == 0:
            others = [o.name for o in self._slots
                      if o is not slot and o.name not in slot.intent_first]
            if others:
                out.append(f'the first path of {", ".join(others)} acknowledged on '
                           f'{slot.topic(c.lockstep_intent_topic)}')
        if not out and not self._listening(slot):
            out.append(f'the readers of {odom} and of the obstacle feed to be matched')
        return out

    def _listening(self, slot):
        """
        Say whether step 0 will reach every node the lockstep waits for.

        A publisher seen in the graph does not mean that its node's odometry reader is matched
        yet: a node answering a step it never heard makes the simulator fall back (a held
        command) and the run differs from the next one. So the commands and every waited-for
        acknowledgement must have a publisher whose node subscribes this vehicle's odometry,
        and every reader the graph knows of the odometry and of the obstacle feed must be
        matched by the simulator's writer. (Publishers that read no odometry are strangers,
        such as ``uav-topic pub``; they are not waited for.)
        """
        odom = slot.topic(topics.ODOM)
        readers = {(i.node_namespace, i.node_name)
                   for i in self.get_subscriptions_info_by_topic(odom)}
        for topic in (topics.CMD, *self._config.lockstep_wait_topics):
            # a publisher that does not read the odometry is a stranger (``uav-topic pub``):
            # it answers no step, so it is not waited for; at least one must read it
            if not any((info.node_namespace, info.node_name) in readers
                       for info in self.get_publishers_info_by_topic(slot.topic(topic))):
                return False
        writers = [(slot.odom_pub, odom), (self._obst_pub, topics.OBSTACLES)]
        if slot.traffic_pub is not None:
            writers.append((slot.traffic_pub, slot.topic(topics.OBSTACLES)))
        return all(pub.get_subscription_count() >= self.count_subscribers(topic)
                   for pub, topic in writers)

    def _on_realtime_tick(self):
        try:
            self._advance()
        except Exception as err:  # noqa: BLE001
            self.get_logger().error(f'step failed: {err!r}', throttle_duration_sec=1.0)

    def _on_lockstep_watchdog(self):
        try:
            if self._status.finished or self._waiting_since is None:
                return
            if time.monotonic() - self._waiting_since >= self._config.lockstep_timeout:
                self._counts['lockstep_fallbacks'] += 1
                self.get_logger().warn(
                    f'no command for step {self._k} within '
                    f'{self._config.lockstep_timeout} s: '
                    f'holding the last one ({self._counts["lockstep_fallbacks"]} fallbacks)',
                    throttle_duration_sec=2.0)
                self._advance()
        except Exception as err:  # noqa: BLE001
            self.get_logger().error(f'step failed: {err!r}', throttle_duration_sec=1.0)

    def _on_cmd(self, slot, msg):
        try:
            omega = float(msg.twist.angular.z)
            speed = float(msg.twist.linear.x)
            if not (math.isfinite(omega) and math.isfinite(speed)):
                self.get_logger().warn('non-finite uav/cmd ignored', throttle_duration_sec=2.0)
                return
            self._counts['commands'] += 1
            c = self._config
            if c.mode == 'lockstep':
                if not msg.header.frame_id:
                    # a stranger's (uav-topic pub uav/cmd ... '{}'): its unset stamp is step 0's
                    self._counts['foreign'] += 1
                    return
                if not self._started or not slot.active or \
                        _ns(msg.header.stamp) != self._stamp_ns():
                    self._counts['stale_commands'] += 1
                    return
                if slot.cmd_ok:
                    return  # a duplicate answer to the same step
                self._hold(slot, omega, speed)
                slot.cmd_ok = True
                self._counts['lockstep_matched'] += 1
                self._advance_if_complete()
            else:
                self._hold(slot, omega, speed)
        except Exception as err:  # noqa: BLE001
            self.get_logger().error(f'command failed: {err!r}', throttle_duration_sec=1.0)

    def _on_go(self, _msg):
        if not self._go:
            self._go = True
            self.get_logger().info(f'start signal on {self._config.start_topic}')

    def _on_ack(self, slot, topic, msg):
        try:
            c = self._config
            if not msg.frame_id:
                self._counts['foreign'] += 1   # a stranger's: its unset stamp is step 0's
                return
            if msg.frame_id == PATH_FRAME and topic == c.lockstep_path_topic:
                if not self._started:
                    slot.have_path = True
                    return
                if self._started and _ns(msg.stamp) == self._stamp_ns():
                    slot.path_ok = True
                    self._advance_if_complete()
                return
            if not self._started or not slot.active or _ns(msg.stamp) != self._stamp_ns():
                self._counts['stale_acks'] += 1
                return
            self._counts['acks'] += 1
            if msg.frame_id == INTERRUPT_FRAME and not slot.interrupted:
                slot.interrupted = True
                self._counts['interrupt_steps'] += 1
            slot.acked.add(topic)
            self._advance_if_complete()
        except Exception as err:  # noqa: BLE001 - a callback must never raise
            self.get_logger().error(f'ack failed: {err!r}', throttle_duration_sec=1.0)

    def _on_intent(self, slot, msg):
        """Take an avoider's acknowledgement that it holds another vehicle's path."""
        try:
            if not msg.frame_id:
                self._counts['foreign'] += 1
            elif not self._started:
                slot.intent_first.add(msg.frame_id)
            elif _ns(msg.stamp) == self._stamp_ns():
                self._counts['intent_acks'] += 1
                slot.intent_ok.add(msg.frame_id)
                self._advance_if_complete()
        except Exception as err:  # noqa: BLE001 - a callback must never raise
            self.get_logger().error(f'intent ack failed: {err!r}', throttle_duration_sec=1.0)

    def _complete(self):
        c = self._config
        intent = self._fleet and c.lockstep_intent_topic
        for s in self._slots:
            if not s.active:
                continue
            if not s.cmd_ok or not s.acked.issuperset(c.lockstep_wait_topics):
                return False
            if s.interrupted and c.lockstep_path_topic and not s.path_ok:
                return False
            if s.interrupted and intent and any(
                    s.name not in o.intent_ok for o in self._slots
                    if o is not s and o.active):
                return False
        return True

    def _advance_if_complete(self):
        if self._complete():
            self._advance()

    def _hold(self, slot, omega, speed):
        slot.vehicle.hold(omega, speed if self._config.speed_from_cmd else None)

    @property
    def _k(self):
        """Index of the current step (the world's)."""
        return self._world.k

    @property
    def _status(self):
        """The mission status of the whole world at the current step."""
        return self._world.status

    def _time(self):
        return self._world.t

    def _stamp_ns(self):
        return _ns(seconds_to_stamp(self._time()))

    def _advance(self):
        """Integrate step k -> k+1 with the held command, then publish step k+1."""
        if self._status.finished:
            return
        flew = self._world.advance()
        flying = [s for s, f in zip(self._slots, flew, strict=True) if f]
        for s in flying:
            s.reset()
        self._publish_step(flying)
        if self._status.finished:
            self._finish()
        else:
            self._waiting_since = time.monotonic()

    def _finish(self):
        if self._step_timer is not None:
            self._step_timer.cancel()
        self._waiting_since = None
        s = self._status
        self.get_logger().info(
            f'mission ended: {s.outcome} at t = {s.t:.3f} s, min centre distance '
            f'{s.min_center_distance:.3f} m, min clearance {s.min_clearance:.3f} m, '
            f'{self._counts["lockstep_fallbacks"]} lockstep fallbacks, real-time factor '
            f'{self._real_time_factor():.1f}')
        self._publish_status()
        self._final_timer = self.create_timer(FINAL_STATUS_PERIOD, self._on_final,
                                              clock=self._wall)

    def _on_final(self):
        try:
            self._publish_clock()
            self._publish_status()
        except Exception as err:  # noqa: BLE001
            self.get_logger().error(f'status failed: {err!r}', throttle_duration_sec=5.0)

    def _real_time_factor(self):
        if self._wall_start is None:
            return 0.0
        wall = time.monotonic() - self._wall_start
        flown = (self._k - self._config.start_step) * self._config.dt
        return flown / wall if wall > 0.0 else 0.0

    # -- publishing ---------------------------------------------------------------------------

    def _every(self, period):
        n = max(1, int(round(period / self._config.dt)))
        return self._k % n == 0

    def _publish_step(self, flying):
        stamp = seconds_to_stamp(self._time())
        self._publish_clock(stamp)
        samples = self._world.samples()                               # once per step
        for slot, o in zip(self._slots, samples, strict=True):
            if slot in flying:
                slot.odom_pub.publish(self._odometry(o, stamp))
        c = self._config
        feed = measure(self._world.truth, self._feed_rng, c.feed_position_std, c.feed_velocity_std,
                       c.feed_dropout)
        if self._fleet and c.fleet_traffic:
            # each vehicle's own feed first: its avoider decides on it (with its odometry)
            # the vehicles in the world now (one that landed this step is no longer traffic)
            traffic = self._world.traffic(samples, self._world.flying())
            for i, slot in enumerate(self._slots):
                if slot in flying:
                    slot.traffic_pub.publish(obstacles_to_cloud(
                        np.concatenate([feed, traffic[i]]), stamp, MAP_FRAME))
        self._obst_pub.publish(obstacles_to_cloud(feed, stamp, MAP_FRAME))
        if self._every(c.markers_period):
            self._marker_pub.publish(self._markers(stamp))
        if self._every(c.status_period):
            self._publish_status(stamp)

    def _publish_clock(self, stamp=None):
        msg = ClockMsg()
        msg.clock = stamp if stamp is not None else seconds_to_stamp(self._time())
        self._clock_pub.publish(msg)

    def _odometry(self, o, stamp):
        """Return the Odometry message of one vehicle's OdometrySample ``o``."""
        ch, sh = math.cos(o.yaw), math.sin(o.yaw)
        msg = Odometry()
        msg.header.stamp = stamp
        msg.header.frame_id = MAP_FRAME
        msg.child_frame_id = BASE_FRAME
        msg.pose.pose.position.x = o.x
        msg.pose.pose.position.y = o.y
        msg.pose.pose.orientation = yaw_to_quaternion(o.yaw)
        # Twist in the child (body) frame: the ground velocity rotated by -heading.
        msg.twist.twist.linear.x = float(ch * o.vx + sh * o.vy)
        msg.twist.twist.linear.y = float(-sh * o.vx + ch * o.vy)
        msg.twist.twist.angular.z = o.yaw_rate
        return msg

    def _circle(self, marker_id, ns, x, y, radius, rgba, stamp):
        m = Marker()
        m.header.stamp = stamp
        m.header.frame_id = MAP_FRAME
        m.ns, m.id, m.type, m.action = ns, marker_id, Marker.LINE_STRIP, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x = 1.0
        m.color.r, m.color.g, m.color.b, m.color.a = rgba
        ang = np.linspace(0.0, 2.0 * math.pi, CIRCLE_POINTS)
        m.points = [Point(x=float(x + radius * math.cos(a)), y=float(y + radius * math.sin(a)))
                    for a in ang]
        return m

    def _markers(self, stamp):
        rs = self._config.safety_radius
        out = MarkerArray()
        for row in self._world.truth:
            i = int(row['id'])
            disc = Marker()
            disc.header.stamp = stamp
            disc.header.frame_id = MAP_FRAME
            disc.ns, disc.id, disc.type, disc.action = 'obstacles', i, Marker.CYLINDER, Marker.ADD
            disc.pose.position.x, disc.pose.position.y = float(row['x']), float(row['y'])
            disc.pose.orientation.w = 1.0
            disc.scale.x = disc.scale.y = 2.0 * float(row['radius'])
            disc.scale.z = 1.0
            disc.color.r, disc.color.a = 0.9, 0.6
            out.markers.append(disc)
            out.markers.append(self._circle(i, 'obstacle_safety', row['x'], row['y'],
                                            float(row['radius']) + rs, (1.0, 0.5, 0.0, 0.9),
                                            stamp))
        for i, slot in enumerate(self._slots):
            if slot.active or i == 0:
                x, y = float(slot.vehicle.state[0]), float(slot.vehicle.state[1])
                out.markers.append(self._circle(i, 'uav_safety', x, y, rs, (0.0, 0.4, 1.0, 0.9),
                                                stamp))
        return out

    def _publish_status(self, stamp=None):
        s = self._status
        stamp = stamp if stamp is not None else seconds_to_stamp(self._time())
        first = self._slots[0].vehicle
        level = {RUNNING: DiagnosticStatus.OK, COLLISION: DiagnosticStatus.ERROR,
                 TIMEOUT: DiagnosticStatus.WARN}.get(s.outcome, DiagnosticStatus.OK)
        values = {
            'outcome': s.outcome, 'sim_time': repr(self._time()), 'event_time': repr(s.t),
            'step': str(self._k), 'goal_distance': repr(s.goal_distance),
            'min_center_distance': repr(s.min_center_distance),
            'min_clearance': repr(s.min_clearance),
            'closest_obstacle_id': str(s.closest_obstacle_id),
            'collision_time': repr(s.collision_t),
            'collision_x': repr(s.collision_xy[0]) if s.collision_xy else '',
            'collision_y': repr(s.collision_xy[1]) if s.collision_xy else '',
            'collision_obstacle_id': str(s.collision_obstacle_id),
            'collision_obstacle_x': (repr(s.collision_obstacle_xy[0])
                                     if s.collision_obstacle_xy else ''),
            'collision_obstacle_y': (repr(s.collision_obstacle_xy[1])
                                     if s.collision_obstacle_xy else ''),
            'x': repr(float(first.state[0])), 'y': repr(float(first.state[1])),
            'mode': self._config.mode, 'real_time_factor': f'{self._real_time_factor():.3f}',
        }
        if self._fleet:
            sep = self._world.separation
            values['vehicles'] = ','.join(slot.name for slot in self._slots)
            values['min_pair_separation'] = repr(sep.min_separation)
            values['closest_pair'] = ','.join(sep.closest_pair)
            values['collision_pair'] = ','.join(sep.loss.pair) if sep.loss else ''
            for slot in self._slots:
                v, m = slot.vehicle, slot.monitor.status
                values.update({f'{slot.name}.outcome': m.outcome,
                               f'{slot.name}.event_time': repr(m.t),
                               f'{slot.name}.goal_distance': repr(m.goal_distance),
                               f'{slot.name}.min_clearance': repr(m.min_clearance),
                               f'{slot.name}.x': repr(float(v.state[0])),
                               f'{slot.name}.y': repr(float(v.state[1]))})
        values.update({k: str(v) for k, v in self._counts.items()})
        msg = DiagnosticArray()
        msg.header.stamp = stamp
        msg.status = [DiagnosticStatus(
            level=level, name='uav_sim: mission', message=s.outcome, hardware_id='uav_sim',
            values=[KeyValue(key=k, value=v) for k, v in values.items()])]
        self._status_pub.publish(msg)


#: The node class, for uav-container (several nodes in one process).
NODE_CLASS = SimNode


def main(args=None):
    return run_node(SimNode, args, name='uav_sim', description=__doc__, schema=SimConfig)


if __name__ == '__main__':
    raise SystemExit(main())

