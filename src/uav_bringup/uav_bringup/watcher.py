"""
``uav-mission``'s watcher: one rclpy node that stores what it hears of the mission.

It subscribes to every vehicle's odometry, tracking errors, paths, interrupts and statuses, the
obstacle feed, the mission status and the recorder's counts; publishes the start and the
lifecycle heartbeat; and turns what it stored into the result dictionary (:meth:`Watcher.result`).
It steers nothing (the orchestrator reads it) and decides nothing: the result's ``paper_method``
(the paper's printed decision at the first detection) is what the avoider's status says
(:mod:`uav_common.avoider_status`).
"""

import json
import math
import signal
import threading
import time

from uav_common import topics
from uav_common.angles import wrap_angle
from uav_common.avoider_status import from_status_values
from uav_common.flight_metrics import FlightMetrics, flight_end

START_TOPIC = topics.START
#: The simulator's lockstep counts (mission status) copied into the result's ``lockstep``.
LOCKSTEP_COUNTS = ('lockstep_matched', 'lockstep_fallbacks', 'stale_commands', 'acks',
                   'stale_acks', 'interrupt_steps', 'foreign', 'intent_acks')
POLL_S = 0.02            # [s] main-loop spin timeout
#: The FlightMetrics figures the result carries (per vehicle too, for a fleet).
RESULT_FLIGHT_FIGURES = ('cross_track_rms_m', 'cross_track_max_m', 'max_command_step',
                         'flown_length_m', 'nominal_length_m', 'overhead')


def stamp_ns(stamp):
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class _Stop(threading.Event):
    """The stop asked by a signal (which one is ``reason``), checked between callbacks."""

    reason = ''

    def set_from_signal(self, signum, _frame):
        self.reason = self.reason or signal.Signals(signum).name
        self.set()


STOP = _Stop()


#: [s] period of uav-mission's heartbeat on /uav_mission/heartbeat (scenario.heartbeat_timeout)
HEARTBEAT_PERIOD_S = 0.5


class Watcher:
    """
    The orchestrator's own rclpy node: graph checks, the start signal, and what the result needs.

    All message callbacks only store data; :meth:`result` computes the figures at the end.
    ``reference`` is the mission's ``reference`` (the paper's printed Q and alpha, copied beside
    the avoider's report in ``paper_method``; None without one).

    """

    def __init__(self, goal, namespaces=('',), reference=None):
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from nav_msgs.msg import Path as PathMsg
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from sensor_msgs.msg import PointCloud2
        from std_msgs.msg import Empty, Float64MultiArray

        from uav_common import topics
        from uav_common.qos_ros import LATCHED_QOS, STATE_QOS, profile

        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('uav_mission', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.goal = goal
        self.reference = dict(reference or {})
        # Deep queues: the orchestrator is not in the lockstep handshake and must lose nothing.
        deep = profile(topics.STATE, 100000)
        self.odom_wall = []
        self.by_stamp = {}        # stamp ns -> [odom row or None, obstacle rows or None]
        self.interrupts = []      # (stamp ns, x, y, yaw, wall, vehicle namespace)
        self.paths = []           # (stamp ns, wall, n poses, first xy, last xy, namespace)
        self.raise_on_stop = True  # spin_once ends the run once SIGINT/SIGTERM came (STOP)
        self.ignored_paths = 0    # planned_path messages refused (convert_ros.refusal)
        self.ignored_odometry = 0  # odometry messages refused (no or another frame)
        self.planner_status = []
        self.nominal_length = {}  # vehicle namespace -> length of its first plan [m]
        self.avoider_status = []
        self.avoider_last = {}    # vehicle namespace -> its avoider's latest status values
        self.status = None        # latest mission status values
        self.closest = math.inf   # current centre distance to the closest obstacle
        self.min_center_own = math.inf
        self.first_wall = None
        # a fleet: each vehicle's topics under its namespace; the first one is the main vehicle
        self.namespaces = tuple(namespaces)
        self.fleet = {ns: {'odom': [], 'errors': []} for ns in self.namespaces}
        # the main vehicle's odometry (t, x, y, yaw, speed, yaw_rate) and tracker errors
        # (t, y_e, omega) are its fleet entry's lists (one list, appended once)
        self.odom = self.fleet[self.namespaces[0]]['odom']
        self.errors = self.fleet[self.namespaces[0]]['errors']
        self.stamps = set()       # odometry stamps seen, every vehicle
        n = self.node

        def mine(ns, topic):
            return f'{ns}/{topic}' if ns else topic

        # each vehicle's topics: (type, topic, callback(msg, namespace), QoS), in this order
        per_vehicle = (
            (Odometry, topics.ODOM, self._on_odom, deep),
            (Float64MultiArray, topics.TRACKING_ERROR, self._on_error,
             profile(topics.RECORD, 100000)),
            (PathMsg, topics.INTERRUPT_POINT, self._on_interrupt, profile(topics.LATCHED, 100)),
            (PathMsg, topics.PLANNED_PATH, self._on_path, profile(topics.LATCHED, 100)),
            (DiagnosticArray, topics.PLANNER_STATUS, self._on_planner_status,
             profile(topics.LATCHED, 100)),
            (DiagnosticArray, topics.AVOIDER_STATUS, self._on_avoider_status,
             profile(topics.STATUS, 1000)),
        )
        for ns in self.namespaces:
            for msg_type, topic, on_msg, qos in per_vehicle:
                n.create_subscription(msg_type, mine(ns, topic),
                                      lambda m, ns=ns, on_msg=on_msg: on_msg(m, ns), qos)
        n.create_subscription(PointCloud2, topics.OBSTACLES, self._on_obstacles,
                              profile(topics.SENSOR, 100000))
        n.create_subscription(DiagnosticArray, topics.MISSION_STATUS, self._on_status,
                              LATCHED_QOS)
        from std_msgs.msg import String

        from uav_bringup.cli_common import COUNTS_TOPIC
        self.recorder_counts = None   # {topic: messages} the recorder says it has written
        n.create_subscription(String, COUNTS_TOPIC, self._on_recorder_counts, LATCHED_QOS)
        self._start_pub = n.create_publisher(Empty, START_TOPIC, LATCHED_QOS)
        self._empty = Empty
        # the bond (uav_common.managed_ros): the nodes end themselves when these stop
        from std_msgs.msg import Header
        beat_pub = n.create_publisher(Header, topics.HEARTBEAT, STATE_QOS)
        n.create_timer(HEARTBEAT_PERIOD_S, lambda: beat_pub.publish(
            Header(stamp=n.get_clock().now().to_msg(), frame_id='uav_mission')))

    # -- graph and start ------------------------------------------------------------------

    def spin_once(self, timeout=POLL_S):
        """Spin once; raise KeyboardInterrupt here, between callbacks, once a stop was asked."""
        self.executor.spin_once(timeout_sec=timeout)
        if STOP.is_set() and self.raise_on_stop:
            raise KeyboardInterrupt

    def drain(self, quiet=0.3, limit=3.0):
        """Take what is queued: spin until no odometry came for ``quiet`` s (at most ``limit``)."""
        end = time.monotonic() + limit
        count, since = len(self.stamps), time.monotonic()
        while time.monotonic() < end and time.monotonic() - since < quiet:
            self.spin_once(0.02)
            if len(self.stamps) != count:
                count, since = len(self.stamps), time.monotonic()

    def visible_nodes(self):
        return set(self.visible_node_list())

    def visible_node_list(self):
        return [f'{ns.rstrip("/")}/{name}'
                for name, ns in self.node.get_node_names_and_namespaces()]

    def unrecorded_topics(self, wants):
        """
        Return the topics the recorder does not subscribe to yet (sorted).

        Those that ``wants(topic)`` and that have a publisher, as this node's graph sees them.
        """
        from uav_bringup.cli_common import RECORDER_NODE

        out = []
        for topic, _types in self.node.get_topic_names_and_types():
            if not wants(topic) or not self.node.get_publishers_info_by_topic(topic):
                continue
            if not any(i.node_name == RECORDER_NODE
                       for i in self.node.get_subscriptions_info_by_topic(topic)):
                out.append(topic)
        return sorted(out)

    def send_start(self):
        self._start_pub.publish(self._empty())

    def close(self):
        try:
            self.executor.shutdown()
            self.node.destroy_node()
        finally:
            self._rclpy.try_shutdown(context=self.context)

    # -- callbacks (store only) -----------------------------------------------------------

    @staticmethod
    def _values(msg):
        out = {}
        for st in msg.status:
            for kv in st.values:
                out[kv.key] = kv.value
            out.setdefault('message', st.message)
        return out

    def _on_recorder_counts(self, msg):
        try:
            counts = json.loads(msg.data)['topics']
            self.recorder_counts = {str(k): int(v) for k, v in counts.items()}
        except (ValueError, TypeError, KeyError, AttributeError):
            pass                             # not the recorder's (a stranger's message)

    def _on_odom(self, msg, ns=''):
        from uav_common.convert_ros import odometry_to_state, refusal
        if refusal(msg, frame=topics.MAP_FRAME):
            self.ignored_odometry += 1       # a stranger's message, not the simulator's
            return
        row = tuple(float(v) for v in odometry_to_state(msg))
        self.stamps.add(stamp_ns(msg.header.stamp))
        self.fleet[ns]['odom'].append(row)
        if ns != self.namespaces[0]:
            return
        if self.first_wall is None:
            self.first_wall = time.monotonic()
        self.odom_wall.append(time.monotonic())
        self._pair(stamp_ns(msg.header.stamp), 0, row)

    def _on_obstacles(self, msg):
        from uav_common.obstacles import split_valid
        from uav_common.obstacles_ros import cloud_to_obstacles
        try:
            rows, _ = cloud_to_obstacles(msg)
            good = split_valid(rows)[0] if len(rows) else rows
        except (ValueError, TypeError, IndexError):
            return
        self._pair(stamp_ns(msg.header.stamp), 1, good)

    def _pair(self, stamp, slot, value):
        entry = self.by_stamp.setdefault(stamp, [None, None])
        entry[slot] = value
        if entry[0] is None or entry[1] is None:
            return
        del self.by_stamp[stamp]
        if len(self.by_stamp) > 1000:   # feed dropouts leave unpaired odometry behind
            for k in sorted(self.by_stamp)[:-100]:
                del self.by_stamp[k]
        odom, obs = entry
        if len(obs) == 0:
            self.closest = math.inf
            return
        d = [math.hypot(float(o['x']) - odom[1], float(o['y']) - odom[2]) for o in obs]
        self.closest = min(d)
        self.min_center_own = min(self.min_center_own, self.closest)

    def _on_status(self, msg):
        self.status = self._values(msg)

    def _on_planner_status(self, msg, ns):
        values = self._values(msg)
        self.planner_status.append(values)
        if ns not in self.nominal_length and 'length' in values:
            try:                       # the first plan: the path the overhead is measured on
                self.nominal_length[ns] = float(values['length'])
            except ValueError:
                pass

    def _on_avoider_status(self, msg, ns):
        values = self._values(msg)
        self.avoider_status.append(values)
        self.avoider_last[ns] = values

    def _on_error(self, msg, ns=''):
        from uav_common.convert_ros import msg_to_record
        try:
            rec = msg_to_record(msg)
            row = (float(rec['t']), float(rec['y_e']), float(rec.get('omega', math.nan)),
                   float(rec.get('goal_reached', 0.0)) != 0.0)
        except (KeyError, ValueError, IndexError):
            return
        self.fleet[ns]['errors'].append(row)

    def _on_interrupt(self, msg, ns=''):
        from uav_common.convert_ros import interrupt_q
        q = interrupt_q(msg)     # a back-to-the-route interrupt has only the detection pose
        if q is None:
            return
        x, y, yaw = (float(v) for v in q)
        key = (stamp_ns(msg.header.stamp), x, y)
        if not any(i[:3] == key for i in self.interrupts):
            self.interrupts.append((*key, yaw, time.monotonic(), ns))

    def _on_path(self, msg, ns=''):
        from uav_common.convert_ros import refusal
        if refusal(msg, min_poses=2):
            self.ignored_paths += 1      # a stranger's message: the tracker refuses it too
            return
        poses = msg.poses
        first = [poses[0].pose.position.x, poses[0].pose.position.y] if poses else None
        last = [poses[-1].pose.position.x, poses[-1].pose.position.y] if poses else None
        self.paths.append((stamp_ns(msg.header.stamp), time.monotonic(), len(poses), first, last,
                           ns))

    # -- figures --------------------------------------------------------------------------

    def finished(self):
        return self.status is not None and self.status.get('outcome') not in (None, 'running')

    def sim_time(self):
        return self.odom[-1][0] if self.odom else 0.0

    def real_time_factor(self):
        if len(self.odom) < 2:
            return 0.0
        wall = self.odom_wall[-1] - self.odom_wall[0]
        return (self.odom[-1][0] - self.odom[0][0]) / wall if wall > 0 else 0.0

    def goal_distance(self):
        if not self.odom or self.goal is None:
            return math.nan
        return math.hypot(self.odom[-1][1] - self.goal[0], self.odom[-1][2] - self.goal[1])

    def result(self):
        s = self.status or {}

        def num(key):
            try:
                return float(s[key])
            except (KeyError, ValueError):
                return None

        t_odom = {ns: {round(r[0] * 1e9): r for r in self.fleet[ns]['odom']}
                  for ns in self.namespaces}
        turn = []
        for stamp, _x, _y, yaw, _w, ns in self.interrupts:
            at = t_odom[ns].get(stamp)        # the yaw of the vehicle that turns
            turn.append(math.degrees(wrap_angle(yaw - at[3])) if at else None)
        latencies = []
        for stamp, _x, _y, _yaw, wall, ns in self.interrupts:
            seen = [p[1] for p in self.paths if p[0] == stamp and p[5] == ns]
            latencies.append((seen[0] - wall) * 1e3 if seen else None)
        flights = self.vehicle_flights()
        flight = self.mission_flight_figures(flights)
        kappa_flown = [abs(r[5] / r[4]) for ns in self.namespaces
                       for r in self.fleet[ns]['odom'] if r[4] > 1e-6]
        planned = [float(v['max_curvature']) for v in self.planner_status
                   if 'max_curvature' in v]
        ok_lat = [v for v in latencies if v is not None]
        return {
            'outcome': s.get('outcome', 'running'),
            'interrupt_points': [[i[1], i[2]] for i in self.interrupts],
            'turn_angles_deg': turn,
            'paper_method': self.paper_method(),
            'min_center_distance_m': num('min_center_distance'),
            'min_clearance_m': num('min_clearance'),
            'min_center_distance_seen_m': (self.min_center_own
                                           if math.isfinite(self.min_center_own) else None),
            **{k: flight[k] for k in RESULT_FLIGHT_FIGURES},
            'max_curvature_planned': max(planned, default=None),
            'max_start_curvature_jump': max(
                (abs(float(v['start_curvature_jump'])) for v in self.planner_status
                 if 'start_curvature_jump' in v), default=None),
            'max_join_curvature_jump': max(
                (abs(float(j)) for v in self.planner_status
                 for j in (v.get('curvature_jumps') or '').split(';') if j), default=None),
            'g1_replans': len({v.get('plans') for v in self.planner_status
                               if v.get('g2_start') == 'false' and 'start_curvature_jump' in v}),
            'max_curvature_flown': max(kappa_flown, default=None),
            'replan_latency_ms': ok_lat[0] if ok_lat else None,
            'replan_latencies_ms': latencies,
            'real_time_factor': self.real_time_factor(),
            'sim_time_s': num('sim_time'),
            'event_time_s': num('event_time'),
            'steps': len(self.odom),
            'planned_paths': len(self.paths),
            'ignored_planned_paths': self.ignored_paths,
            'ignored_odometry': self.ignored_odometry,
            'path_changed': len({(p[0], tuple(p[4] or ())) for p in self.paths}) > 1,
            'lockstep': {k: count_value(s.get(k)) for k in LOCKSTEP_COUNTS if k in s},
            'collision': ({'time': num('collision_time'), 'x': num('collision_x'),
                           'y': num('collision_y')} if s.get('outcome') == 'collision'
                          else None),
            'avoider_status_first_colliding': next(
                (v for v in self.avoider_status if v.get('colliding', '0') not in ('0', '')),
                None),
            'avoider_status_last': self.avoider_status[-1] if self.avoider_status else None,
            'trajectory': [[r[0], r[1], r[2], r[3]] for r in self.odom],
            **self._fleet_result(num, flights),
        }

    def flight_figures(self, ns, vehicle=''):
        """
        Return a vehicle's :class:`uav_common.flight_metrics.FlightMetrics` figures.

        Fed as the evaluation feeds it: every tracker command (time order) and every odometry
        position, to the end event the mission status gives (its ``<vehicle>.`` keys for a
        fleet's vehicle, :func:`uav_common.flight_metrics.flight_end`).
        """
        outcome, end, goal_distance = flight_end(self.status or {}, vehicle)
        metrics = FlightMetrics(end)
        for t, y_e, omega, at_goal in sorted(self.fleet[ns]['errors']):
            metrics.command(t, y_e, omega, at_goal)
        for row in sorted(self.fleet[ns]['odom']):
            metrics.position(row[1], row[2])
        return metrics.figures(self.nominal_length.get(ns), goal_distance,
                               outcome == 'goal_reached')

    def vehicle_flights(self):
        """
        Return {vehicle namespace: its flight figures} (:meth:`flight_figures`).

        One vehicle (with or without a namespace) reads the mission status' own keys, a
        fleet's vehicles their ``<name>.`` keys (each to its own end event).
        """
        if len(self.namespaces) == 1:
            return {self.namespaces[0]: self.flight_figures(self.namespaces[0])}
        return {ns: self.flight_figures(ns, ns.strip('/')) for ns in self.namespaces}

    def mission_flight_figures(self, flights):
        """
        Return the result's top-level flight figures from :meth:`vehicle_flights`.

        One vehicle: its figures. A fleet: the first vehicle's, but the cross-track RMS and
        maximum over every vehicle's counted steps (docs/uav_bringup.md, fleet missions).
        """
        per = [flights[ns] for ns in self.namespaces]
        out = dict(per[0])
        if len(per) == 1:
            return out
        steps = sum(f['cross_track_steps'] for f in per)
        out['cross_track_rms_m'] = (math.sqrt(sum(f['cross_track_sum_sq'] for f in per) / steps)
                                    if steps else None)
        out['cross_track_max_m'] = max((f['cross_track_max_m'] for f in per
                                        if f['cross_track_max_m'] is not None), default=None)
        return out

    def paper_method(self):
        """Return the main vehicle's avoider's printed decision report (None without one)."""
        out = from_status_values(self.avoider_last.get(self.namespaces[0], {}))
        if out is not None:
            q = self.reference.get('interrupt_point')
            out.update({'paper_interrupt_point': list(q) if q is not None else None,
                        'paper_turn_angle_deg': self.reference.get('turn_angle_deg')})
        return out

    def _fleet_result(self, num, flights):
        """Return the fleet's figures (none for one vehicle): per vehicle, the closest pair."""
        if self.namespaces == ('',):
            return {}
        s = self.status or {}
        out = {}
        for ns in self.namespaces:
            name, data = ns.strip('/'), self.fleet[ns]
            flight = flights[ns]
            out[name] = {
                'outcome': s.get(f'{name}.outcome', 'running'),
                'event_time_s': num(f'{name}.event_time'),
                'min_clearance_m': num(f'{name}.min_clearance'),
                'goal_distance_m': num(f'{name}.goal_distance'),
                **{k: flight[k] for k in RESULT_FLIGHT_FIGURES},
                'steps': len(data['odom']),
                'trajectory': [[r[0], r[1], r[2], r[3]] for r in data['odom']],
            }
        pair = s.get('closest_pair', '')
        return {'vehicles': out, 'min_pair_separation_m': num('min_pair_separation'),
                'interrupt_vehicles': [i[5].strip('/') for i in self.interrupts],
                'closest_pair': pair.split(',') if pair else [],
                'collision_pair': (s.get('collision_pair') or '').split(',')
                if s.get('collision_pair') else None}


def count_value(text):
    """Return a DiagnosticStatus count value as an int (the text when it is not one)."""
    try:
        return int(text)
    except (TypeError, ValueError):
        return text


