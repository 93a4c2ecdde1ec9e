"""
``uav-mission``: run a mission file, one process per node, supervise it, report the result.

Steps: validate the mission file (nothing starts on an error), pick a ROS_DOMAIN_ID, start every
node with :class:`uav_common.procs.Child` in an environment from
:func:`uav_common.ros_env.ros_environment` (loopback discovery unless ``--discovery-range``),
wait until each node is in the ROS graph, give the simulator its go on ``uav_sim/start``, watch
the mission status, the nodes and the signals, stop everything (SIGINT, wait, escalate; clean
/dev/shm), print the result table and write the result JSON. docs/uav_bringup.md documents
the command line, the mission file, the exit codes and the result keys.
"""

import argparse
import datetime
import json
import math
import os
from pathlib import Path
import random
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

from uav_bringup import mission as mission_mod
from uav_bringup.mission import (
    MissionError,
    load_mission,
    node_overrides,
    node_parameters,
    overrides_yaml,
)
from uav_common import topics
from uav_common.angles import wrap_angle
from uav_common.procs import Child, clean_orphan_shm, settle_orphan_shm
from uav_common.ros_env import (
    DEFAULT_DISCOVERY_RANGE,
    DISCOVERY_RANGES,
    MAX_DOMAIN_ID,
    ros_environment,
)

EXIT_CODES = {'goal_reached': 0, 'collision': 1, 'usage': 2, 'timeout': 3, 'node_failed': 4,
              'startup_failed': 5, 'interrupted': 130}
CONFIG_ENV = 'UAV_CONFIG_DIR'
DEFAULT_MISSION = 'mission_paper.yaml'
START_TOPIC = topics.START
POLL_S = 0.02            # [s] main-loop spin timeout
CRASH_TAIL = 15          # log lines shown for a crashed node
PROGRESS_TTY_S = 0.2     # [s] progress refresh on a terminal
PROGRESS_PLAIN_S = 5.0   # [s] progress line period otherwise
DRAIN_S = 10.0           # [s] wall, longest wait for queued odometry after the mission end
BAG_CATCH_UP_S = 20.0    # [s] wall, longest wait at the end for the recorder to write every step
BAG_CATCH_UP_INTERRUPTED_S = 3.0   # [s] the same after Ctrl-C or SIGTERM
PAPER_Q = (215.0, 200.0)
PAPER_ALPHA_DEG = 76.4


def config_dirs():
    """Folders searched for mission files: $UAV_CONFIG_DIR, the repository's, the share one."""
    out = []
    if os.environ.get(CONFIG_ENV):
        out.append(Path(os.environ[CONFIG_ENV]))
    out.append(Path(__file__).resolve().parents[3] / 'config')
    out.append(Path(sys.prefix) / 'share' / 'uav_bringup' / 'config')
    return out


def find_mission(name):
    """Return the mission file path: ``name`` as given, else in :func:`config_dirs`."""
    if name is not None and Path(name).is_file():
        return Path(name)
    target = name or DEFAULT_MISSION
    for d in config_dirs():
        if (d / target).is_file():
            return d / target
    raise MissionError(f'mission file {target!r} not found (looked in the current folder and '
                       f'{", ".join(str(d) for d in config_dirs())})')


def build_parser():
    p = argparse.ArgumentParser(
        prog='uav-mission',
        description='Run a mission: start each node of the mission file as its own process on '
                    'one ROS domain, wait for the graph, run the clock, supervise, and report '
                    'the result (table + JSON). Exit 0 on goal reached; 1 collision, 2 bad '
                    'command line or mission file, 3 timeout, 4 a node failed, 5 start-up '
                    'failed, 130 interrupted.')
    p.add_argument('mission', nargs='?', default=None,
                   help=f'mission YAML (default: {DEFAULT_MISSION} from config/, '
                        f'${CONFIG_ENV} or the installed share folder)')
    rec = p.add_mutually_exclusive_group()
    rec.add_argument('--record', metavar='DIR', help='record a bag into DIR (default: on, '
                                                     'into <run folder>/bag)')
    rec.add_argument('--no-record', action='store_true', help='do not record')
    p.add_argument('--result', metavar='FILE.json', help='result JSON (default: '
                                                         '<run folder>/result.json)')
    mode = p.add_mutually_exclusive_group()
    mode.add_argument('--realtime', action='store_const', const='realtime', dest='mode',
                      help='simulator on a wall timer')
    mode.add_argument('--lockstep', action='store_const', const='lockstep', dest='mode',
                      help='simulator steps when every node has acted (deterministic)')
    p.add_argument('--discovery-range', choices=sorted(DISCOVERY_RANGES),
                   default=DEFAULT_DISCOVERY_RANGE,
                   help='ROS_AUTOMATIC_DISCOVERY_RANGE of every node (default: localhost)')
    p.add_argument('--domain-id', type=int, metavar='N',
                   help="ROS_DOMAIN_ID (default: the environment's ROS_DOMAIN_ID if set, "
                        'else random in [10, 99], printed)')
    p.add_argument('--log-dir', metavar='DIR',
                   help='run folder: node logs, generated params, result, bag (default: '
                        'runs/<timestamp>)')
    p.add_argument('--view', nargs='?', type=int, const=8765, default=None, metavar='PORT',
                   help='also run the Foxglove bridge uav-view on 127.0.0.1:PORT (default '
                        '8765): open Foxglove, Open connection, Foxglove WebSocket')
    proc = p.add_mutually_exclusive_group()
    proc.add_argument('--process', choices=mission_mod.PROCESS_MODES, default=None,
                      help="nodes per process (default: the mission file's process, else "
                           'per_node): per_node, per_vehicle (the simulator alone, one '
                           'process per vehicle) or single (all in one uav-container)')
    proc.add_argument('--compose', action='store_const', const='single', dest='process',
                      help='all nodes in one process on one executor (= --process single)')
    p.add_argument('--quiet', action='store_true', help='do not echo node log lines')
    p.add_argument('--no-progress', action='store_true', help='no progress line')
    p.add_argument('--check', action='store_true',
                   help='validate the mission file and exit (0 if valid)')
    p.add_argument('--encounter', metavar='SEED:INDEX',
                   help='fly encounter INDEX of the uav-eval seed SEED on the nodes instead of '
                        'a mission file (the mission is written by `uav-eval --replay` into '
                        'the run folder)')
    p.add_argument('--encounter-config', default='bands', metavar='NAME',
                   help='uav-eval configuration of the replayed encounter (default bands; '
                        'paper_verified, paper_printed, paper_verified/<law>)')
    return p


class Terminal:
    """
    Node log lines prefixed with the node's name, and one progress line.

    A closed output (``uav-mission | head -3``) is not an error: the terminal goes quiet and
    the mission runs to its end, stops its nodes and writes its result as usual.

    """

    def __init__(self, quiet=False, progress=True, stream=None):
        self.stream = stream or sys.stdout
        self.tty = self.stream.isatty()
        self.quiet = quiet
        self.progress_on = progress
        self.closed = False
        self._lock = threading.Lock()
        self._progress_shown = False
        self._last_plain = 0.0

    def _write(self, text, flush=True):
        if self.closed:
            return
        try:
            self.stream.write(text)
            if flush:
                self.stream.flush()
        except (BrokenPipeError, ValueError, OSError):
            self._close()

    def _close(self):
        """Write nowhere from now on: the reader went away (and the exit flush must succeed)."""
        self.closed = True
        devnull = open(os.devnull, 'w')  # noqa: SIM115 - lives until the process exits
        if self.stream is sys.stdout:
            try:
                os.dup2(devnull.fileno(), sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            sys.stdout = devnull
        self.stream = devnull

    def _clear(self):
        if self._progress_shown:
            self._write('\r\033[K', flush=False)
            self._progress_shown = False

    def say(self, text):
        with self._lock:
            self._clear()
            self._write(text + '\n')

    def echo(self, name, line):
        if not self.quiet:
            self.say(f'[{name}] {line}')

    def progress(self, text, force=False):
        if not self.progress_on:
            return
        with self._lock:
            if self.tty:
                self._write('\r\033[K' + text)
                self._progress_shown = True
            elif force or time.monotonic() - self._last_plain >= PROGRESS_PLAIN_S:
                self._last_plain = time.monotonic()
                self._write(text + '\n')

    def done(self):
        with self._lock:
            if self._progress_shown:
                self._progress_shown = False
                self._write('\n')


def _ns(stamp):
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

    """

    def __init__(self, goal, detection, avoider_config, namespaces=('',)):
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from nav_msgs.msg import Path as PathMsg
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from rclpy.signals import SignalHandlerOptions
        from sensor_msgs.msg import PointCloud2
        from std_msgs.msg import Empty, Float64MultiArray

        from uav_common import topics
        from uav_common.qos_ros import LATCHED_QOS, SENSOR_QOS, STATE_QOS, STATUS_QOS

        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('uav_mission', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.goal = goal
        self.detection_range, self.avoider_config = detection, avoider_config
        # Deep queues: the orchestrator is not in the lockstep handshake and must lose nothing.
        deep = QoSProfile(depth=100000, reliability=STATE_QOS.reliability,
                          durability=STATE_QOS.durability)
        self.odom_wall = []
        self.by_stamp = {}        # stamp ns -> [odom row or None, obstacle rows or None]
        self.interrupts = []      # (stamp ns, x, y, yaw, wall, vehicle namespace)
        self.paths = []           # (stamp ns, wall, n poses, first xy, last xy, namespace)
        self.raise_on_stop = True  # spin_once ends the run once SIGINT/SIGTERM came (STOP)
        self.ignored_paths = 0    # planned_path messages refused (convert_ros.refusal)
        self.ignored_odometry = 0  # odometry messages refused (no or another frame)
        self.planner_status = []
        self.avoider_status = []
        self.status = None        # latest mission status values
        self.closest = math.inf   # current centre distance to the closest obstacle
        self.min_center_own = math.inf
        self.paper = None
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

        for ns in self.namespaces:
            n.create_subscription(Odometry, mine(ns, topics.ODOM),
                                  lambda m, ns=ns: self._on_odom(m, ns), deep)
            n.create_subscription(Float64MultiArray, mine(ns, topics.TRACKING_ERROR),
                                  lambda m, ns=ns: self._on_error(m, ns),
                                  QoSProfile(depth=100000, reliability=STATUS_QOS.reliability,
                                             durability=STATUS_QOS.durability))
            n.create_subscription(PathMsg, mine(ns, topics.INTERRUPT_POINT),
                                  lambda m, ns=ns: self._on_interrupt(m, ns),
                                  QoSProfile(depth=100, reliability=LATCHED_QOS.reliability,
                                             durability=LATCHED_QOS.durability))
            n.create_subscription(PathMsg, mine(ns, topics.PLANNED_PATH),
                                  lambda m, ns=ns: self._on_path(m, ns),
                                  QoSProfile(depth=100, reliability=LATCHED_QOS.reliability,
                                             durability=LATCHED_QOS.durability))
            n.create_subscription(DiagnosticArray, mine(ns, topics.PLANNER_STATUS),
                                  lambda m: self.planner_status.append(self._values(m)),
                                  QoSProfile(depth=100, reliability=LATCHED_QOS.reliability,
                                             durability=LATCHED_QOS.durability))
            n.create_subscription(DiagnosticArray, mine(ns, topics.AVOIDER_STATUS),
                                  lambda m: self.avoider_status.append(self._values(m)),
                                  QoSProfile(depth=1000, reliability=STATUS_QOS.reliability,
                                             durability=STATUS_QOS.durability))
        n.create_subscription(PointCloud2, topics.OBSTACLES, self._on_obstacles,
                              QoSProfile(depth=100000, reliability=SENSOR_QOS.reliability,
                                         durability=SENSOR_QOS.durability))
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
        self.stamps.add(_ns(msg.header.stamp))
        self.fleet[ns]['odom'].append(row)
        if ns != self.namespaces[0]:
            return
        if self.first_wall is None:
            self.first_wall = time.monotonic()
        self.odom_wall.append(time.monotonic())
        self._pair(_ns(msg.header.stamp), 0, row)

    def _on_obstacles(self, msg):
        from uav_common.obstacles import split_valid
        from uav_common.obstacles_ros import cloud_to_obstacles
        try:
            rows, _ = cloud_to_obstacles(msg)
            good = split_valid(rows)[0] if len(rows) else rows
        except (ValueError, TypeError, IndexError):
            return
        self._pair(_ns(msg.header.stamp), 1, good)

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
        if self.avoider_config is not None and self.closest <= self.detection_range and (
                self.paper is None or not self.paper.get('needed', True)):
            # the first detection: the first step with an obstacle in range on a collision
            # course (the avoider's definition, vo_avoider.threats.first_detection)
            first_in_range = (self.paper or {}).get('first_in_range_time_s', odom[0])
            self.paper = self._paper_method(odom, obs, d)
            self.paper['first_in_range_time_s'] = first_in_range

    def _paper_method(self, odom, obs, dist):
        """Return what the printed method of section 2.3 decides at the first detection."""
        import numpy as np
        try:
            from vo_avoider.report import printed_decision
        except ImportError as err:
            return {'error': f'vo_avoider not importable: {err}'}
        cfg = self.avoider_config
        inr = [i for i, d in enumerate(dist) if d <= self.detection_range]
        pos = np.array([[float(obs[i]['x']), float(obs[i]['y'])] for i in inr])
        vel = np.array([[float(obs[i]['vx']), float(obs[i]['vy'])] for i in inr])
        rad = np.array([float(obs[i]['radius']) + cfg.safety_radius for i in inr])
        t, x, y, yaw, speed, yaw_rate = odom
        speed = speed if speed >= cfg.min_speed else cfg.speed
        out = {'detection_time_s': t, 'detection_point': [x, y],
               'paper_interrupt_point': list(PAPER_Q), 'paper_turn_angle_deg': PAPER_ALPHA_DEG}
        out.update(printed_decision((x, y, yaw), speed, pos, vel, rad, cfg, goal=self.goal,
                                    kappa_start=yaw_rate / speed, t=t))
        return out

    def _on_status(self, msg):
        self.status = self._values(msg)

    def _on_error(self, msg, ns=''):
        from uav_common.convert_ros import msg_to_record
        try:
            rec = msg_to_record(msg)
            row = (float(rec['t']), float(rec['y_e']), float(rec.get('omega', math.nan)))
        except (KeyError, ValueError, IndexError):
            return
        self.fleet[ns]['errors'].append(row)

    def _on_interrupt(self, msg, ns=''):
        from uav_common.convert_ros import interrupt_q
        q = interrupt_q(msg)     # a back-to-the-route interrupt has only the detection pose
        if q is None:
            return
        x, y, yaw = (float(v) for v in q)
        key = (_ns(msg.header.stamp), x, y)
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
        self.paths.append((_ns(msg.header.stamp), time.monotonic(), len(poses), first, last,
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
        ye = [e[1] for ns in self.namespaces for e in self.fleet[ns]['errors']]
        kappa_flown = [abs(r[5] / r[4]) for ns in self.namespaces
                       for r in self.fleet[ns]['odom'] if r[4] > 1e-6]
        planned = [float(v['max_curvature']) for v in self.planner_status
                   if 'max_curvature' in v]
        ok_lat = [v for v in latencies if v is not None]
        return {
            'outcome': s.get('outcome', 'running'),
            'interrupt_points': [[i[1], i[2]] for i in self.interrupts],
            'turn_angles_deg': turn,
            'paper_method': self.paper,
            'min_center_distance_m': num('min_center_distance'),
            'min_clearance_m': num('min_clearance'),
            'min_center_distance_seen_m': (self.min_center_own
                                           if math.isfinite(self.min_center_own) else None),
            'cross_track_rms_m': (math.sqrt(sum(v * v for v in ye) / len(ye)) if ye else None),
            'cross_track_max_m': max((abs(v) for v in ye), default=None),
            'max_curvature_planned': max(planned, default=None),
            'max_command_step': _max_step([e[2] for e in sorted(self.errors)]),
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
            'lockstep': {k: _count(s.get(k)) for k in ('lockstep_matched', 'lockstep_fallbacks',
                                                        'stale_commands', 'acks', 'stale_acks',
                                                        'interrupt_steps', 'foreign',
                                                        'intent_acks') if k in s},
            'collision': ({'time': num('collision_time'), 'x': num('collision_x'),
                           'y': num('collision_y')} if s.get('outcome') == 'collision'
                          else None),
            'avoider_status_first_colliding': next(
                (v for v in self.avoider_status if v.get('colliding', '0') not in ('0', '')),
                None),
            'avoider_status_last': self.avoider_status[-1] if self.avoider_status else None,
            'trajectory': [[r[0], r[1], r[2], r[3]] for r in self.odom],
            **self._fleet_result(num),
        }

    def _fleet_result(self, num):
        """Return the fleet's figures (none for one vehicle): per vehicle, the closest pair."""
        if self.namespaces == ('',):
            return {}
        s = self.status or {}
        out = {}
        for ns in self.namespaces:
            name, data = ns.strip('/'), self.fleet[ns]
            ye = [e[1] for e in data['errors']]
            out[name] = {
                'outcome': s.get(f'{name}.outcome', 'running'),
                'event_time_s': num(f'{name}.event_time'),
                'min_clearance_m': num(f'{name}.min_clearance'),
                'goal_distance_m': num(f'{name}.goal_distance'),
                'cross_track_rms_m': (math.sqrt(sum(v * v for v in ye) / len(ye))
                                      if ye else None),
                'max_command_step': _max_step([e[2] for e in sorted(data['errors'])]),
                'steps': len(data['odom']),
                'trajectory': [[r[0], r[1], r[2], r[3]] for r in data['odom']],
            }
        pair = s.get('closest_pair', '')
        return {'vehicles': out, 'min_pair_separation_m': num('min_pair_separation'),
                'interrupt_vehicles': [i[5].strip('/') for i in self.interrupts],
                'closest_pair': pair.split(',') if pair else [],
                'collision_pair': (s.get('collision_pair') or '').split(',')
                if s.get('collision_pair') else None}


def _count(text):
    """Return a DiagnosticStatus count value as an int (the text when it is not one)."""
    try:
        return int(text)
    except (TypeError, ValueError):
        return text


def _max_step(values):
    """Largest |change| between consecutive finite values (None for fewer than two)."""
    v = [x for x in values if math.isfinite(x)]
    return max((abs(b - a) for a, b in zip(v, v[1:], strict=False)), default=None)


def _fmt(v, unit='', digits=3):
    if v is None:
        return '-'
    if isinstance(v, float):
        return f'{v:.{digits}f}{unit}'
    return f'{v}{unit}'


def result_table(res):
    """Return the result as an aligned text table (the JSON has everything)."""
    pm = res.get('paper_method') or {}
    rows = [
        ('outcome', res['outcome']),
        ('interrupt points', ', '.join(f'({x:.1f}, {y:.1f})' for x, y in
                                       res['interrupt_points']) or 'none'),
        ('turn angles', ', '.join(_fmt(a, ' deg', 1) for a in res['turn_angles_deg']) or '-'),
        ('paper method: Q', (f'({pm["interrupt_point"][0]:.1f}, {pm["interrupt_point"][1]:.1f})'
                             if pm.get('interrupt_point') else '-') + f'  (paper {PAPER_Q})'),
        ('paper method: alpha', f'{_fmt(pm.get("turn_angle_deg"), " deg", 1)} '
                                f'{pm.get("side", "")}  (paper {PAPER_ALPHA_DEG} deg)'),
        ('paper method: predicted clearance', _fmt(pm.get('predicted_clearance_m'), ' m', 2)),
        ('min centre distance', _fmt(res['min_center_distance_m'], ' m', 2)),
        ('min clearance (- R_obstacle - R_s)', _fmt(res['min_clearance_m'], ' m', 2)),
        ('cross-track RMS / max', f'{_fmt(res["cross_track_rms_m"], " m")} / '
                                  f'{_fmt(res["cross_track_max_m"], " m")}'),
        ('max curvature planned / flown', f'{_fmt(res["max_curvature_planned"], " 1/m", 5)} / '
                                          f'{_fmt(res["max_curvature_flown"], " 1/m", 5)}'),
        ('replan latency', _fmt(res['replan_latency_ms'], ' ms', 2)),
        ('real-time factor', _fmt(res['real_time_factor'], 'x', 1)),
        ('sim time / steps', f'{_fmt(res["sim_time_s"], " s", 2)} / {res["steps"]}'),
        ('lockstep', ', '.join(f'{k} {v}' for k, v in res['lockstep'].items()) or '-'),
    ]
    if res.get('vehicles'):
        rows.insert(1, ('vehicles', ', '.join(f'{k} {v["outcome"]}'
                                              for k, v in res['vehicles'].items())))
        rows.insert(2, ('min pair separation (- 2 R_s)',
                        f'{_fmt(res.get("min_pair_separation_m"), " m", 2)} '
                        f'({" / ".join(res.get("closest_pair") or [])})'))
    if res.get('failed_node'):
        fn = res['failed_node']
        rows.insert(1, ('failed node', f'{fn["name"]} (refused {fn["transition"]}: '
                        f'{fn["reason"]})' if fn.get('transition') else
                        f'{fn["name"]} (exit {fn["exit_code"]})'))
    width = max(len(k) for k, _ in rows)
    return '\n'.join(f'  {k:<{width}}  {v}' for k, v in rows)


class Orchestrator:
    """One run of a mission (see the module docstring)."""

    def __init__(self, args, mission, term):
        self.args, self.mission, self.term = args, mission, term
        self.mode = args.mode or mission.scenario.mode
        stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S-%f')
        self.run_dir = Path(args.log_dir) if args.log_dir else Path('runs') / stamp
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / 'logs').mkdir(exist_ok=True)
        (self.run_dir / 'params').mkdir(exist_ok=True)
        self.domain_id = mission_domain(args.domain_id, os.environ)
        self.env = ros_environment(domain_id=self.domain_id,
                                   discovery_range=args.discovery_range,
                                   log_dir=self.run_dir / 'ros_log')
        self.process = args.process or mission.process
        self.groups = dict(mission.process_groups(self.process))
        self.children = {}
        self.respawns = {}
        self.recorder = None
        self.viewer = None
        self.failed = None
        self.startup_failed = False
        self.bag_dir = None
        self.recorder_exit = None
        self.watcher = None
        self.bag_repair = None
        self.stopping = False
        self.bin = Path(sys.executable).parent
        self.lifecycle = None       # LifecycleManager, once the watcher is up
        self.brought_up = False     # every managed node was configured and activated
        self.lifecycle_end = None   # {fqn: state} after the way out

    # -- processes ------------------------------------------------------------------------

    def _exe(self, package, executable):
        exe = self.bin / executable
        if not exe.exists():
            # a colcon/ament install: <prefix>/lib/<package>/<executable> on AMENT_PREFIX_PATH
            prefixes = [Path(sys.prefix)] + [Path(p) for p in os.environ.get(
                'AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
            for prefix in prefixes:
                alt = prefix / 'lib' / package / executable
                if alt.exists():
                    exe = alt
                    break
        return exe

    def _node_args(self, spec):
        """Return the ROS arguments of a node: its own, then the mission's overrides file."""
        extra = []
        values = node_overrides(self.mission, spec, self.mode)
        if spec.package in mission_mod.SCHEMAS:
            values['autostart'] = False         # a lifecycle node: uav-mission manages it
            values['heartbeat_timeout'] = self.mission.scenario.heartbeat_timeout
        if spec.name == self.mission.scenario.sim_node and not spec.vehicle and \
                self._recorder_reads_odometry():
            # the clock starts once the recorder reads every odometry: the bag has step 0
            from uav_bringup.cli_common import RECORDER_NODE
            values['start_readers'] = [RECORDER_NODE]
        if values:
            f = self.run_dir / 'params' / f'{spec.label}_mission.yaml'
            f.write_text(overrides_yaml(values))
            extra.append(f)
        return spec.ros_arguments(extra)

    def _recorded(self):
        """Return the predicate topic -> whether the mission's recording takes it."""
        from uav_bringup.cli_common import absolute_topic, records_topic

        rec = self.mission.recording
        chosen = tuple(absolute_topic(t) for t in rec.topics)
        exclude = re.compile(rec.exclude) if rec.exclude else None
        return lambda topic: records_topic(topic, chosen, not chosen, exclude)

    def _recorder_reads_odometry(self):
        """Say whether a recorder runs and records every vehicle's odometry topic."""
        if self.recorder is None:
            return False
        wants = self._recorded()
        names = [v.name for v in self.mission.vehicles] or ['']
        return all(wants(f'/{n}/{topics.ODOM}' if n else f'/{topics.ODOM}') for n in names)

    def _argv(self, label, resume=None):
        """
        Return the command line of a process: a node's, or uav-container with its spec.

        ``resume`` ({node label: parameters}, a respawn) adds each node's parameters that
        pick the mission up where it was, last on its line.
        """
        specs = self.groups[label]

        def args(spec):
            out = self._node_args(spec)
            values = (resume or {}).get(spec.label)
            if values:
                f = self.run_dir / 'params' / \
                    f'{spec.label}_resume{self.respawns.get(label, 0)}.yaml'
                f.write_text(overrides_yaml(values))
                out += ['--ros-args', '--params-file', str(f)]
            return out

        if self.process == 'per_node':
            spec = specs[0]
            return [str(self._exe(spec.package, spec.executable)), *args(spec)]
        f = self.run_dir / 'params' / f'container_{label}.json'
        f.write_text(json.dumps({'name': label, 'nodes': [
            {'label': n.label, 'package': n.package, 'executable': n.executable,
             'args': args(n)} for n in specs]}, indent=1))
        return [str(self._exe('uav_bringup', 'uav-container')), str(f)]

    def _start(self, label, resume=None):
        argv = self._argv(label, resume)
        child = Child(label, argv, env=self.env, echo=self.term.echo,
                      log_path=self.run_dir / 'logs' / f'{label}.log')
        self.children[label] = child
        what = '' if self.process == 'per_node' else \
            f' ({", ".join(n.label for n in self.groups[label])})'
        self.term.say(f'[uav-mission] started {label}{what} (pid {child.pid}): {" ".join(argv)}')
        return child

    def _start_recorder(self):
        rec = self.mission.recording
        if self.args.no_record or (not rec.enabled and not self.args.record):
            return None
        exe = self.bin / 'uav-bag'
        if not exe.exists():
            self.term.say('[uav-mission] warning: uav-bag is not installed; not recording')
            return None
        out = Path(self.args.record) if self.args.record else (
            Path(rec.dir) if rec.dir else self.run_dir / 'bag')
        argv = [str(exe), 'record', '-o', str(out)]
        argv += list(rec.topics) if rec.topics else ['-a']
        if rec.exclude:
            argv += ['--exclude', rec.exclude]
        self.bag_dir = out
        self.recorder = Child('uav_bag', argv, env=self.env, echo=self.term.echo,
                              log_path=self.run_dir / 'logs' / 'uav_bag.log')
        self.term.say(f'[uav-mission] started uav_bag (pid {self.recorder.pid}): '
                      f'{" ".join(argv)}')
        return self.recorder

    def _start_viewer(self):
        if self.args.view is None:
            return None
        exe = self.bin / 'uav-view'
        if not exe.exists():
            self.term.say('[uav-mission] warning: uav-view is not installed; no live view')
            return None
        argv = [str(exe), '--port', str(self.args.view)]
        self.viewer = Child('uav_view', argv, env=self.env, echo=self.term.echo,
                            log_path=self.run_dir / 'logs' / 'uav_view.log')
        self.term.say(f'[uav-mission] live view: ws://127.0.0.1:{self.args.view} (Foxglove: '
                      'Open connection > Foxglove WebSocket; layout '
                      'config/foxglove/paper_mission.json)')
        return self.viewer

    def stop_all(self):
        """SIGINT every child at once (each escalates on its own), the recorder last."""
        self.stopping = True
        threads = [threading.Thread(target=c.stop, daemon=True)
                   for c in self.children.values()]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=30.0)
        if self.recorder is not None:
            self.recorder_exit = self.recorder.stop(grace=10.0)
            self._finalize_bag()
        if self.viewer is not None:
            self.viewer.stop()
        clean_orphan_shm()

    def _finalize_bag(self):
        """
        Make sure the bag opens: reindex it when the recorder did not finish it.

        A recorder that was killed (or crashed) leaves its .mcap without a summary and no
        metadata.yaml; ``uav-bag reindex``'s function rebuilds both from the complete records,
        so the result never points at a bag ``uav-bag info`` cannot open.
        """
        bag = self.bag_dir
        if bag is None or not bag.is_dir():
            return
        if self.recorder_exit == 0 and (bag / 'metadata.yaml').is_file():
            return
        if not any(bag.glob('*.mcap')):
            return
        from uav_bringup.bag_info import BagError, reindex
        try:
            done = reindex(bag)
        except (BagError, OSError, ValueError) as exc:
            self.bag_repair = {'reindexed': False, 'error': str(exc)}
            self.term.say(f'[uav-mission] warning: the recorder exited with '
                          f'{self.recorder_exit} and its bag {bag} could not be reindexed: {exc}')
            return
        self.bag_repair = {'reindexed': True, 'messages': done.message_count,
                           'truncated': done.truncated}
        self.term.say(f'[uav-mission] the recorder exited with {self.recorder_exit}; bag {bag} '
                      f'reindexed ({done.message_count} messages'
                      f'{", the last record was cut" if done.truncated else ""})')

    def _odometry_topics(self, watcher):
        """Return {vehicle namespace: its odometry topic (absolute)}."""
        return {ns: f'{ns}/{topics.ODOM}' if ns else f'/{topics.ODOM}' for ns in watcher.fleet}

    def _wait_for_bag(self, watcher, outcome):
        """
        Hold the stop until the recorder has written every odometry step the mission heard.

        The recorder is not in the lockstep and may lag (a busy machine; a CI run's bag missed
        51 steps): a reliable writer repairs what a reader missed only while it exists, so the
        nodes are stopped once the recorder's counts (COUNTS_TOPIC) reach the watcher's, or
        after BAG_CATCH_UP_S (BAG_CATCH_UP_INTERRUPTED_S after Ctrl-C) with a warning;
        ``bag_lost`` in the result says what the bag misses.
        """
        if self.recorder is None or not self._recorder_reads_odometry():
            return
        limit = BAG_CATCH_UP_INTERRUPTED_S if outcome == 'interrupted' else BAG_CATCH_UP_S
        end = time.monotonic() + limit
        odom = self._odometry_topics(watcher)
        while self.recorder.poll() is None:
            written = watcher.recorder_counts or {}
            behind = sum(max(0, len(watcher.fleet[ns]['odom']) - written.get(t, 0))
                         for ns, t in odom.items())
            if not behind:
                return
            if time.monotonic() > end:
                self.term.say(f'[uav-mission] warning: the recorder is still {behind} odometry '
                              f'messages behind after {limit:g} s; stopping anyway')
                return
            self.term.progress(f'waiting for the recorder: {behind} odometry messages to '
                               'write')
            watcher.spin_once(0.05)

    def _bag_lost(self):
        """
        Return {odometry topic: messages the bag misses} against what the watcher heard.

        The watcher's queues are deep and it is not in the lockstep, so it hears every step; a
        recorder that lagged further than the writers' history (``topics.WRITER_DEPTH``) lost
        the overwritten samples. Empty when the bag has every step (or none is recorded: None).
        """
        if self.recorder is None or self.watcher is None or not self._recorder_reads_odometry():
            return None
        from uav_bringup.bag_info import BagError, summarize
        try:
            counts = {t.name: t.count for t in summarize(self.bag_dir).topics}
        except (BagError, OSError, ValueError) as exc:
            self.term.say(f"[uav-mission] warning: cannot count the bag's messages: {exc}")
            return None
        lost = {}
        for ns, topic in self._odometry_topics(self.watcher).items():
            data = self.watcher.fleet[ns]
            missing = len(data['odom']) - counts.get(topic, 0)
            if missing > 0:
                lost[topic] = missing
                self.term.say(f'[uav-mission] warning: the bag misses {missing} of the '
                              f'{len(data["odom"])} {topic} messages the mission heard (its '
                              'recorder lagged further than the writers keep, or past '
                              'their end)')
        return lost

    def _check_children(self):
        """Return a failure dict for a node that exited, after a respawn if allowed."""
        for name, child in list(self.children.items()):
            code = child.poll()
            if code is None:
                continue
            child.wait_for_line(lambda _line: False, 0.5)   # drain its last lines
            specs = self.groups[name]
            tail = child.tail(CRASH_TAIL)
            # a process is respawned when every node in it asks for it, at most as often as
            # the strictest of them allows
            limit = min(s.respawn_max for s in specs)
            if all(s.respawn for s in specs) and self.respawns.get(name, 0) < limit:
                self.respawns[name] = self.respawns.get(name, 0) + 1
                what = 'node' if self.process == 'per_node' else 'process'
                self.term.say(f'[uav-mission] {what} {name} exited with {code}; respawning '
                              f'({self.respawns[name]}/{limit})')
                child.stop()
                resume = {}
                for spec in specs:
                    values, note = self._resume_parameters(spec, specs)
                    if values:
                        resume[spec.label] = values
                    if note:
                        self.term.say(f'[uav-mission] {spec.label} resumes {note}')
                self._start(name, resume)
                if self.brought_up:         # configure and activate it again, now
                    refused = self._bring_up(specs)
                    if refused:
                        return refused
                continue
            return {'name': name, 'exit_code': code, 'last_lines': tail,
                    'nodes': [n.label for n in specs],
                    'log': str(self.run_dir / 'logs' / f'{name}.log')}
        rec = self.recorder
        if rec is not None and not self.stopping and rec.poll() is not None:
            # the recorder is supervised like a node: a mission whose bag stopped is failed
            from uav_bringup.cli_common import RECORDER_NODE
            rec.wait_for_line(lambda _line: False, 0.5)
            return {'name': 'uav_bag', 'exit_code': rec.poll(),
                    'last_lines': rec.tail(CRASH_TAIL), 'nodes': [RECORDER_NODE],
                    'log': str(self.run_dir / 'logs' / 'uav_bag.log')}
        return None

    def _resume_parameters(self, spec, together=()):
        """
        Return (parameters, note) a respawned node resumes the mission with (({}, '') if none).

        Only once the flight has started (before it, a new start is the resume):

        - the simulator: the clock must go on (the other nodes ignore a clock that goes back),
          so it starts at the step after the last odometry the orchestrator heard, every
          vehicle there, advanced one step along its heading at its speed;
        - the planner: no new first plan (the tracker and the avoider hold the path being
          flown; a first plan from the start would replace it); interrupts are planned as
          before. When its vehicle's tracker is respawned with it (``together``: one process
          holds them, ``per_vehicle`` or ``single``), the path died with them: it plans anew
          from the first odometry it takes to the goal, through the via poses of its plan
          still ahead of the vehicle (:func:`vias_ahead`).

        What is not taken over (a gust's state, a lagging yaw rate, the minimum clearance so
        far, which the orchestrator keeps) is said in docs/uav_bringup.md.
        """
        m = self.mission
        if self.watcher is None:
            return {}, ''

        def heard():
            return {ns: self.watcher.fleet[ns]['odom'] for ns in m.namespaces}
        if not all(heard().values()):
            return {}, ''
        if spec.package == 'ph_planner':
            if not any(s.package == 'backstep_tracker' and s.vehicle == spec.vehicle
                       for s in together):
                return {'plan_on_start': False}, 'without a new first plan'
            row = heard().get(spec.namespace) or next(iter(heard().values()))
            x, y, yaw = row[-1][1:4]
            params = node_parameters(m, spec, self.mode)
            vias = vias_ahead(list(zip(params.get('via_x', []), params.get('via_y', []),
                                       params.get('via_yaw', []), strict=True)), (x, y, yaw))
            return ({'plan_on_start': True, 'start_from_odom': True,
                     'via_x': [v[0] for v in vias], 'via_y': [v[1] for v in vias],
                     'via_yaw': [v[2] for v in vias]},
                    f'with a new plan from where the vehicle is ({x:.1f}, {y:.1f}), '
                    f'{len(vias)} via pose(s) ahead')
        if spec.label != m.scenario.sim_node:
            return {}, ''
        self.watcher.drain()      # the last odometry the dead simulator sent: go on from there
        rows = heard()
        dt = float(node_parameters(m, spec, self.mode).get('dt', 0.02))
        last = max(r[-1][0] for r in rows.values())

        def ahead(row):
            _t, x, y, yaw, speed = row[:5]
            return x + speed * dt * math.cos(yaw), y + speed * dt * math.sin(yaw), yaw
        step = int(round(last / dt)) + 1
        out = {'start_step': step}
        poses = [ahead(rows[ns][-1]) for ns in m.namespaces]
        if m.vehicles:
            out['fleet.x0'] = [p[0] for p in poses]
            out['fleet.y0'] = [p[1] for p in poses]
            out['fleet.yaw0'] = [p[2] for p in poses]
        else:
            out['x0'], out['y0'], out['yaw0'] = poses[0]
        return out, f'at step {step} (t = {step * dt:.2f} s)'

    def _managed(self, specs=None):
        """Return the fully qualified names of the lifecycle nodes (of ``specs``; all)."""
        specs = self.mission.nodes if specs is None else specs
        return [n.fqn for n in specs if n.package in mission_mod.SCHEMAS]

    def _bring_up(self, specs=None):
        """
        Configure and activate the lifecycle nodes (of ``specs``; all): None, or the failure.

        The failure names the node, the transition and the node's reason (the line it logs
        when it refuses, e.g. ``configure failed: ... kappa_max out of range``).
        """
        fqns = self._managed(specs)
        if not fqns:
            return None
        refused = self.lifecycle.bring_up(fqns, self.mission.scenario.startup_timeout)
        if refused is None:
            return None
        fqn, transition, answer = refused
        label = next(n.label for n in self.mission.nodes if n.fqn == fqn)
        group = next(g for g, members in self.groups.items()
                     if any(n.fqn == fqn for n in members))
        child = self.children[group]
        name = fqn.rsplit('/', 1)[-1]
        mark = f'{transition} failed: '
        line = child.wait_for_line(lambda ln: mark in ln and name in ln, 1.0) \
            if answer is False else None
        reason = line.split(mark, 1)[1].strip() if line else (
            f'no answer to {transition} within {self.mission.scenario.startup_timeout} s'
            if answer is None else 'refused (no reason logged)')
        return {'name': label, 'exit_code': child.poll(), 'transition': transition,
                'reason': reason, 'node': fqn, 'last_lines': child.tail(CRASH_TAIL),
                'nodes': [n.label for n in self.groups[group]],
                'log': str(self.run_dir / 'logs' / f'{group}.log')}

    def _bring_down(self):
        """Deactivate and clean up every lifecycle node still alive (the way out)."""
        if self.lifecycle is None:
            return
        alive = [n for g, members in self.groups.items() for n in members
                 if g in self.children and self.children[g].poll() is None]
        fqns = self._managed(alive)
        if fqns:
            self.lifecycle_end = self.lifecycle.bring_down(fqns)

    def _report_failure(self, failure):
        if failure.get('transition'):
            self.term.say(f'[uav-mission] node {failure["node"]} refused the lifecycle '
                          f'transition {failure["transition"]}: {failure["reason"]}')
            return
        self.term.say(f'[uav-mission] node {failure["name"]} died (exit code '
                      f'{failure["exit_code"]}); its last log lines:')
        for line in failure['last_lines']:
            self.term.say(f'[uav-mission]   | {line}')

    # -- run ------------------------------------------------------------------------------

    def run(self):
        m = self.mission
        sim = m.node(m.scenario.sim_node)
        sim_params = node_parameters(m, sim, self.mode)
        goal = (float(sim_params.get('goal_x', 200.0)), float(sim_params.get('goal_y', 500.0)))
        planner = [n for n in m.nodes if n.package == 'ph_planner']
        if planner:
            pp = node_parameters(m, planner[0])
            goal3 = (float(pp.get('goal_x', goal[0])), float(pp.get('goal_y', goal[1])),
                     float(pp.get('goal_yaw', 17.0 * math.pi / 18.0)))
        else:
            goal3 = (*goal, 17.0 * math.pi / 18.0)
        avoider_cfg, detection = self._avoider_config()
        for k, v in self.env.items():
            if k.startswith('ROS_') or k == 'PYTHONUNBUFFERED':
                os.environ[k] = v
        self.term.say(f'[uav-mission] mission {m.name} ({m.path}), mode {self.mode}, '
                      f'ROS_DOMAIN_ID={self.domain_id}, discovery {self.args.discovery_range}, '
                      f'run folder {self.run_dir}')
        watcher = Watcher(goal3, detection, avoider_cfg, m.namespaces)
        self.watcher = watcher
        from uav_bringup.lifecycle import LifecycleManager
        self.lifecycle = LifecycleManager(watcher.node, watcher.spin_once)
        t0 = time.monotonic()
        outcome, reason = None, ''
        try:
            self._start_recorder()
            self._start_viewer()
            for label in self.groups:
                self._start(label)
            outcome, reason = self._startup(watcher, t0)
            if outcome is None:
                outcome, reason = self._supervise(watcher)
        except KeyboardInterrupt:
            outcome, reason = 'interrupted', STOP.reason or 'Ctrl-C'
        finally:
            watcher.raise_on_stop = False     # a second signal must not cut the way out short
            self.term.done()
            self.term.say(f'[uav-mission] stopping ({reason or outcome})')
            try:
                for _ in range(5):
                    watcher.spin_once(0.01)   # take what is already queued
            except Exception:  # noqa: BLE001 - shutting down anyway
                pass
            try:
                self._wait_for_bag(watcher, outcome)
            except Exception as err:  # noqa: BLE001 - the way out goes on
                self.term.say(f'[uav-mission] warning: waiting for the recorder: {err}')
            try:
                self._bring_down()
            except Exception as err:  # noqa: BLE001 - the processes are stopped anyway
                self.term.say(f'[uav-mission] warning: lifecycle shutdown: {err}')
            self.stop_all()
            res = watcher.result()
            watcher.close()
            # the segments the children shared with the watcher's participant are unmapped
            # only now (a normal mission left 2-6 fastrtps_port* files in /dev/shm); the port
            # files of a node that died are spared at first for their age (the others wrote to
            # them until they stopped): settle cleans them once they are old enough
            settle_orphan_shm()
        res = self._finish(res, outcome, reason, time.monotonic() - t0)
        return res['exit_code']

    def _avoider_config(self):
        av = [n for n in self.mission.nodes if n.package == 'vo_avoider']
        try:
            from vo_avoider.config import AvoiderConfig, paper_scenario
        except ImportError:
            return None, math.inf
        if not av:
            cfg = paper_scenario().config
        else:
            values = node_parameters(self.mission, av[0])
            cfg = AvoiderConfig().updated(
                {k: v for k, v in values.items() if k not in mission_mod.COMMON_PARAMETERS})
        return cfg, cfg.detection_range

    def _startup(self, watcher, t0):
        m = self.mission
        want = {n.fqn for n in m.nodes}
        deadline = t0 + m.scenario.startup_timeout
        while True:
            watcher.spin_once(0.05)
            fail = self._check_children()
            if fail:
                self.failed = fail
                self._report_failure(fail)
                return 'node_failed', f'{fail["name"]} died during start-up'
            missing = want - watcher.visible_nodes()
            if not missing:
                break
            if time.monotonic() > deadline:
                self.startup_failed = True
                return 'node_failed', (f'nodes not in the ROS graph after '
                                       f'{m.scenario.startup_timeout} s: {sorted(missing)}')
            self.term.progress(f'waiting for nodes: {", ".join(sorted(missing))}')
        seen = watcher.visible_node_list()
        # another mission on this domain shows our node names twice; other nodes (a user's
        # uav-topic processes, all named uav_topic) are no conflict
        twice = sorted(n for n in want | {'/uav_mission'} if seen.count(n) > 1)
        if twice:
            self.startup_failed = True
            return 'node_failed', (f'another ROS graph shares ROS_DOMAIN_ID={self.domain_id} '
                                   f'(nodes seen twice: {twice}); use another --domain-id')
        refused = self._bring_up()
        if refused:
            self.failed = refused
            self._report_failure(refused)
            return 'node_failed', (f'{refused["node"]} refused {refused["transition"]}: '
                                   f'{refused["reason"]}')
        self.brought_up = True
        self._wait_for_recorder(watcher, deadline)
        self.term.say(f'[uav-mission] all {len(want)} nodes are up and active after '
                      f'{time.monotonic() - t0:.1f} s; starting the clock')
        watcher.send_start()
        return None, ''

    def _wait_for_recorder(self, watcher, deadline):
        """
        Hold the start until the recorder subscribes to every topic it records.

        Every topic with a publisher, so the bag holds the flight from its first step (a busy
        machine discovers late: 14 of 703 odometry messages were once missing). Past the
        start-up deadline the mission starts anyway, with a warning naming the topics.
        """
        if self.recorder is None:
            return
        wants = self._recorded()
        missing = watcher.unrecorded_topics(wants)
        while missing and time.monotonic() < deadline:
            if self.recorder.poll() is not None:
                return           # the recorder died: supervision reports it
            self.term.progress(f'waiting for the recorder: {", ".join(missing[:4])}'
                               + (' ...' if len(missing) > 4 else ''))
            watcher.spin_once(0.05)
            missing = watcher.unrecorded_topics(wants)
        if missing:
            self.term.say(f'[uav-mission] warning: the recorder has not subscribed to '
                          f'{missing} yet; their first messages may be missing from the bag')

    def _supervise(self, watcher):
        m = self.mission
        deadline = time.monotonic() + m.scenario.wall_timeout
        last = 0.0
        while True:
            watcher.spin_once(POLL_S)
            fail = self._check_children()
            if fail:
                self.failed = fail
                self.term.done()
                self._report_failure(fail)
                if fail.get('transition'):     # a respawned node that refused to come back
                    return 'node_failed', (f'{fail["node"]} refused {fail["transition"]} '
                                           f'after its respawn: {fail["reason"]}')
                return 'node_failed', f'{fail["name"]} died'
            if watcher.finished():
                # Take the backlog: every odometry up to the final step (0..step) is on its way.
                try:
                    final = int(watcher.status.get('step', '0')) + 1
                except ValueError:
                    final = 0
                drain = time.monotonic() + DRAIN_S
                while len(watcher.stamps) < final and time.monotonic() < drain:
                    watcher.spin_once(0.01)
                for _ in range(10):
                    watcher.spin_once(0.005)
                return watcher.status['outcome'], 'mission ended'
            if time.monotonic() > deadline:
                return 'timeout', f'wall timeout {m.scenario.wall_timeout} s'
            now = time.monotonic()
            if now - last >= PROGRESS_TTY_S:
                last = now
                if not watcher.odom:
                    self.term.progress('waiting for the clock to start')
                else:
                    self.term.progress(
                        f't = {watcher.sim_time():7.2f} s  goal {watcher.goal_distance():7.1f} m'
                        f'  closest obstacle {watcher.closest:7.1f} m  '
                        f'{watcher.real_time_factor():5.1f}x real time')

    def _finish(self, res, outcome, reason, wall):
        if outcome in ('node_failed', 'interrupted', 'timeout') or res['outcome'] == 'running':
            res['outcome'] = outcome
        res['reason'] = reason
        res['startup_failed'] = self.startup_failed
        res['failed_node'] = self.failed
        res['lifecycle'] = {'managed': self._managed(), 'active_at_start': self.brought_up,
                            'at_end': self.lifecycle_end}
        res['respawns'] = dict(self.respawns)
        res['mission'] = str(self.mission.path)
        res['mode'] = self.mode
        res['process'] = self.process
        res['processes'] = {label: [n.label for n in specs]
                            for label, specs in self.groups.items()}
        res['domain_id'] = self.domain_id
        res['run_dir'] = str(self.run_dir)
        res['logs'] = {n: str(self.run_dir / 'logs' / f'{n}.log') for n in self.children}
        res['pids'] = {n: int(c.pid) for n, c in self.children.items()}
        for name, child in (('uav_bag', self.recorder), ('uav_view', self.viewer)):
            if child is not None:
                res['pids'][name] = int(child.pid)
        res['bag'] = str(self.bag_dir) if self.recorder is not None else None
        res['bag_repair'] = self.bag_repair
        res['bag_lost'] = self._bag_lost()
        res['wall_time_s'] = wall
        code = EXIT_CODES['startup_failed'] if res['startup_failed'] else \
            EXIT_CODES.get(res['outcome'], EXIT_CODES['node_failed'])
        res['exit_code'] = code
        path = Path(self.args.result) if self.args.result else (
            Path(self.mission.result) if self.mission.result else self.run_dir / 'result.json')
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(_sanitize(res), indent=1, allow_nan=False,
                                   default=_json_default))
        self.term.say('[uav-mission] result:\n' + result_table(res))
        self.term.say(f'[uav-mission] result JSON {path}; node logs {self.run_dir / "logs"}; '
                      f'exit code {code}')
        return res


def vias_ahead(vias, pose):
    """
    Return the via poses (x, y, heading) still ahead of a vehicle at ``pose`` (x, y, course).

    Ahead: in front of the line through the vehicle across its course, and the ones after
    the first such via in the route's order (a route does not come back to a via it left).
    """
    x, y, yaw = (float(v) for v in pose)
    c, s = math.cos(yaw), math.sin(yaw)
    for i, (vx, vy, _h) in enumerate(vias):
        if (float(vx) - x) * c + (float(vy) - y) * s > 0.0:
            return [tuple(float(u) for u in v) for v in vias[i:]]
    return []


def mission_domain(option, environ):
    """
    Return the ROS_DOMAIN_ID of a run: ``--domain-id``, else the environment's, else random.

    A random id in [10, 99] (printed by the run) keeps two runs started from shells without
    ROS_DOMAIN_ID apart; a shell that sets it gets its own domain, so its ``uav-topic`` and
    ``uav-param`` see the mission without options.

    Raises
    ------
    ValueError
        The option or the environment's value is not an integer in [0, 101].

    """
    if option is not None:
        if not 0 <= int(option) <= MAX_DOMAIN_ID:
            raise ValueError(f'--domain-id {option} is outside [0, {MAX_DOMAIN_ID}]')
        return int(option)
    text = environ.get('ROS_DOMAIN_ID', '').strip()
    if not text:
        return random.SystemRandom().randint(10, 99)
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise ValueError(f'ROS_DOMAIN_ID={text[:40]!r} in the environment is not an integer in '
                         f'[0, {MAX_DOMAIN_ID}]; unset it or pass --domain-id')
    return value


def _json_default(obj):
    raise TypeError(f'not JSON serializable: {obj!r}')


def _sanitize(obj):
    """Replace non-finite floats by None (JSON has no inf/NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _sanitize(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_sanitize(v) for v in obj]
    return obj


def _encounter_mission(args):
    """
    Write the replay mission of ``--encounter SEED:INDEX`` with ``uav-eval --replay``.

    The evaluation is another package's command (``uav_bringup`` imports none of it): it
    writes ``mission_<seed>_<index>.yaml`` into the run folder, whose path is returned.

    """
    m = re.fullmatch(r'\s*(\d+):(\d+)\s*', str(args.encounter))
    if m is None:
        raise MissionError(f"--encounter {args.encounter!r}: expected 'seed:index' (two "
                           'integers >= 0)')
    seed, index = int(m.group(1)), int(m.group(2))
    folder = Path(args.log_dir) if args.log_dir else Path('runs') / f'encounter_{seed}_{index}'
    folder.mkdir(parents=True, exist_ok=True)
    if args.log_dir is None:
        args.log_dir = str(folder)
    here = Path(sys.executable).parent / 'uav-eval'
    exe = str(here) if here.exists() else shutil.which('uav-eval')
    if exe is None:
        raise MissionError('--encounter needs the uav-eval command (package uav_eval)')
    cmd = [exe, '--replay', f'{seed}:{index}', '--configs', args.encounter_config,
           '--out', str(folder)]
    base = next((d for d in config_dirs() if (d / 'paper').is_dir()), None)
    if base is not None:
        cmd += ['--replay-config-dir', str(base)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if run.returncode != 0:
        raise MissionError(f'--encounter {args.encounter!r}: uav-eval --replay failed: '
                           f'{run.stderr.strip()[-500:]}')
    return Path(run.stdout.strip().splitlines()[-1])


def main(argv=None):
    args = build_parser().parse_args(argv)
    term = Terminal(quiet=args.quiet, progress=not args.no_progress)
    try:
        if args.encounter is not None:
            if args.mission is not None:
                raise MissionError('give a mission file or --encounter, not both')
            path = _encounter_mission(args)
        else:
            path = find_mission(args.mission)
        mission = load_mission(path)
        if args.mode:
            mission_mod.check_mission_parameters(mission, args.mode)
    except MissionError as err:
        print(f'uav-mission: error: {err}', file=sys.stderr)
        return EXIT_CODES['usage']
    try:
        mission_domain(args.domain_id, os.environ)
    except ValueError as err:
        print(f'uav-mission: error: {err}', file=sys.stderr)
        return EXIT_CODES['usage']
    if args.check:
        print(f'{path}: valid mission {mission.name!r}, nodes: '
              f'{", ".join(n.label for n in mission.nodes)}')
        return 0
    # SIGINT and SIGTERM only set a flag; the main loop stops at its next poll (a signal raised
    # inside rclpy's C++ code, taking a large message, ended the run with a RuntimeError and
    # no result JSON). Then a clean stop, and the result.
    signal.signal(signal.SIGTERM, STOP.set_from_signal)
    signal.signal(signal.SIGINT, STOP.set_from_signal)
    orch = Orchestrator(args, mission, term)
    return orch.run()


if __name__ == '__main__':
    raise SystemExit(main())
