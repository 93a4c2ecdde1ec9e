"""
``uav-bag record``: a node that writes every matching topic into a rosbag2 (v9, MCAP) bag.

- Topics are discovered as they appear (the graph is polled every ``discovery_period``); a topic
  is subscribed once it has a publisher, with reliability and durability matched to the
  publishers' offers (the ``ros2 bag`` rule in :func:`uav_bringup.msgtypes.adapted_qos`), so
  latched (transient-local) topics are recorded, history included.
- Subscriptions are raw: the CDR bytes go to the bag without deserialization.
- The bag is written through ``rosbags`` (rosbag2 format version 9, MCAP storage). The offered
  QoS profiles of each topic go into the metadata (``offered_qos_profiles``), so that playback
  re-offers transient-local topics as latched.
- Each message is stamped with its receive time on the node's clock: wall time, or ``/clock``
  with ``use_sim_time`` (messages received before the first ``/clock`` are stamped 0).

Crash safety
------------
``rosbags`` keeps the open MCAP chunk in memory and writes it at 1 MiB, and writes the summary
and ``metadata.yaml`` at close. The recorder also closes the chunk and flushes the file every
``flush_interval`` seconds (default 1 s), so a SIGKILL loses at most the messages received in the
last ``flush_interval`` (and the summary and metadata.yaml, which ``uav-bag reindex`` rebuilds).
The file is not fsync'ed: a power loss may lose what the OS had not written yet. The flush uses
``rosbags.rosbag2.storage_mcap.McapWriter.close_chunk`` (rosbags 0.11.9); without it the bound is
one 1 MiB chunk.
"""

from dataclasses import dataclass
import json
from pathlib import Path
import re
import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from uav_bringup.bag_info import flush_writer
from uav_bringup.cli_common import (
    COUNTS_PERIOD_S,
    COUNTS_TOPIC,
    RECORDER_NODE,
    ToolError,
    absolute_topic,
    make_executor,
    records_topic,
    spin_until,
    stop_on_signals,
)
from uav_bringup.msgtypes import MessageTypeError, adapted_qos, get_message_class, qos_to_dict
from uav_common.qos_ros import LATCHED_QOS

#: Queue depth of each recording subscription (a burst larger than this is dropped).
DEFAULT_DEPTH = 1000


@dataclass
class RecordOptions:
    """
    What and how to record (the command-line options of ``uav-bag record``).

    Attributes
    ----------
    output : Path
        Bag directory to create (must not exist).
    topics : tuple of str
        Topics to record; empty with ``all_topics``.
    all_topics : bool
        Record every topic (hidden ones only with ``include_hidden``).
    exclude : str or None
        Regular expression (``re.search``) of topic names not to record.
    use_sim_time : bool
        Stamp messages with ``/clock`` time.
    duration : float or None
        Stop after this many seconds [s] of wall time.
    max_messages : int or None
        Stop after this many messages in total.
    flush_interval : float
        Period [s] of the chunk flush that bounds SIGKILL losses.
    depth : int
        Subscription queue depth.
    discovery_period, progress_period : float
        Graph polling and progress-line periods [s].

    """

    output: Path
    topics: tuple = ()
    all_topics: bool = False
    exclude: str = None
    include_hidden: bool = False
    use_sim_time: bool = False
    duration: float = None
    max_messages: int = None
    flush_interval: float = 1.0
    depth: int = DEFAULT_DEPTH
    discovery_period: float = 0.2
    progress_period: float = 1.0
    quiet: bool = False

    def __post_init__(self):
        self.output = Path(self.output)
        if not self.all_topics and not self.topics:
            raise ToolError('give topics to record, or -a for all topics')
        if self.flush_interval <= 0.0:
            raise ToolError(f'--flush-interval must be > 0, got {self.flush_interval}')
        if self.depth < 1:
            raise ToolError(f'--qos-depth must be >= 1, got {self.depth}')
        if self.output.exists():
            raise ToolError(f'output {self.output} exists already; rosbag2 never overwrites')
        try:
            self._exclude = re.compile(self.exclude) if self.exclude else None
        except re.error as err:
            raise ToolError(f'--exclude {self.exclude!r} is not a regular expression: '
                            f'{err}') from None
        self.topics = tuple(absolute_topic(t) for t in self.topics)

    def wants(self, topic):
        """Return True when ``topic`` (absolute name) is to be recorded."""
        return records_topic(topic, self.topics, self.all_topics, self._exclude,
                             self.include_hidden)


def qos_dict_to_rosbags(d):
    """Convert a :func:`uav_bringup.msgtypes.qos_to_dict` dict to a rosbags ``Qos``."""

    def _enum(cls, name):
        return cls.__members__.get(str(name).upper(), cls.UNKNOWN)

    def _time(t):
        return QosTime(int(t['sec']), int(t['nsec']))

    return Qos(_enum(QosHistory, d['history']), int(d['depth']),
               _enum(QosReliability, d['reliability']), _enum(QosDurability, d['durability']),
               _time(d['deadline']), _time(d['lifespan']),
               _enum(QosLiveliness, d['liveliness']), _time(d['liveliness_lease_duration']),
               bool(d['avoid_ros_namespace_conventions']))


# --- message definitions of types the typestore does not know ------------------------------

_BASIC_MSG = {'boolean': 'bool', 'octet': 'byte', 'float': 'float32', 'double': 'float64',
              'long double': 'float64'}


def _msg_field_type(field_type):
    """Translate a rosidl field type (``sequence<pkg/Name, 3>``) to .msg syntax."""
    m = re.match(r'^sequence<(.+?)(?:,\s*(\d+))?>$', field_type)
    if m:
        inner = _msg_field_type(m[1].strip())
        return f'{inner}[<={m[2]}]' if m[2] else f'{inner}[]'
    m = re.match(r'^(.+)\[(\d+)\]$', field_type)
    if m:
        return f'{_msg_field_type(m[1].strip())}[{m[2]}]'
    m = re.match(r'^(w?string)<(\d+)>$', field_type)
    if m:
        return f'{m[1]}<={m[2]}'
    return _BASIC_MSG.get(field_type, field_type)


def ensure_type(typestore, type_name):
    """
    Register ``type_name`` (and the message types it uses) in ``typestore`` if it is unknown.

    The definition is rebuilt from the Python class (field names and types; constants, which
    do not change the serialization, are left out).

    Raises
    ------
    MessageTypeError
        The class cannot be imported.

    """
    if type_name in typestore.fielddefs:
        return
    cls = get_message_class(type_name)
    lines, nested = [], []
    for name, ftype in cls.get_fields_and_field_types().items():
        lines.append(f'{_msg_field_type(ftype)} {name}')
        base = re.sub(r'^sequence<(.+?)(?:,\s*\d+)?>$|\[\d+\]$', r'\1', ftype).strip()
        if '/' in base:
            pkg, msg = base.split('/')[0], base.split('/')[-1]
            nested.append(f'{pkg}/msg/{msg}')
    for sub in nested:
        ensure_type(typestore, sub)
    typestore.register(get_types_from_msg('\n'.join(lines), type_name))


class Recorder(Node):
    """The recording node; :meth:`close` finalizes the bag (metadata.yaml, MCAP summary)."""

    def __init__(self, options):
        overrides = [Parameter('use_sim_time', Parameter.Type.BOOL, True)] \
            if options.use_sim_time else []
        super().__init__(RECORDER_NODE, enable_rosout=False,
                         start_parameter_services=False, parameter_overrides=overrides)
        self._opt = options
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(options.output, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._subs = {}              # topic -> (subscription, connection, type)
        self._skipped = set()        # topics that cannot be recorded (warned once)
        self.counts = {}             # topic -> messages written
        self.total = 0
        self.flushed = 0             # messages known to be on disk (closed chunks)
        self._bytes = 0
        self.done = False
        self._closed = False
        self._started = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(options.discovery_period, self._discover, clock=steady)
        self.create_timer(options.flush_interval, self.flush, clock=steady)
        self.create_timer(options.progress_period, self._progress, clock=steady)
        if options.duration is not None:
            self.create_timer(options.duration, self.stop, clock=steady)
        from std_msgs.msg import String
        self._string = String
        self._counts_pub = self.create_publisher(String, COUNTS_TOPIC, LATCHED_QOS)
        self._counts_sent = -1
        self.create_timer(COUNTS_PERIOD_S, self._publish_counts, clock=steady)
        self._discover()

    # -- discovery --------------------------------------------------------------------------

    def _discover(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subs or topic in self._skipped or not self._opt.wants(topic):
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue  # only subscribers so far: wait for a publisher's QoS offer
            self._subscribe(topic, types, infos)

    def _subscribe(self, topic, types, infos):
        type_name = types[0]
        if len(types) > 1:
            self._say(f'warning: {topic} has several types {types}; recording {type_name}')
        try:
            cls = get_message_class(type_name)
            ensure_type(self._typestore, type_name)
        except (MessageTypeError, ValueError, KeyError) as err:
            self._say(f'warning: not recording {topic}: {err}')
            self._skipped.add(topic)
            return
        offered = [qos_to_dict(i.qos_profile) for i in infos if i.topic_type == type_name]
        depth = max([self._opt.depth] + [p['depth'] for p in offered])
        qos = adapted_qos(offered, depth=depth)
        conn = self._writer.add_connection(
            topic, type_name, typestore=self._typestore,
            offered_qos_profiles=[qos_dict_to_rosbags(p) for p in offered])
        sub = self.create_subscription(cls, topic, lambda data, c=conn: self._on_data(c, data),
                                       qos, raw=True)
        self._subs[topic] = (sub, conn, type_name)
        self.counts[topic] = 0

    # -- writing ----------------------------------------------------------------------------

    def _on_data(self, conn, data):
        if self._closed or self.done:
            return
        try:
            self._writer.write(conn, self.get_clock().now().nanoseconds, data)
        except Exception as err:  # noqa: BLE001 - a callback must not end the spin
            self._say(f'error: cannot write {conn.topic}: {err}')
            return
        self.counts[conn.topic] += 1
        self.total += 1
        self._bytes += len(data)
        if self._opt.max_messages is not None and self.total >= self._opt.max_messages:
            self.stop()

    def flush(self):
        """Write the open MCAP chunk to the file now (bounds what SIGKILL can lose)."""
        if flush_writer(self._writer):
            self.flushed = self.total

    def _publish_counts(self):
        """Say what is written so far on COUNTS_TOPIC (only when it changed)."""
        if self.total == self._counts_sent or self._closed:
            return
        self._counts_sent = self.total
        self._counts_pub.publish(self._string(data=json.dumps(
            {'total': self.total, 'topics': self.counts})))

    def stop(self):
        """Ask the spin loop to end (the bag is finalized by :meth:`close`)."""
        self.done = True

    def _progress(self):
        if self._opt.quiet:
            return
        self._say(f'recording: {len(self._subs)} topics, {self.total} messages, '
                  f'{self.flushed} on disk, {self._bytes / 2**20:.2f} MiB, '
                  f'{time.monotonic() - self._started:.1f} s')

    def _say(self, text):
        print(f'[uav-bag record] {text}', file=sys.stderr, flush=True)

    def close(self):
        """Finalize the bag: last chunk, MCAP summary and metadata.yaml. Idempotent."""
        if self._closed:
            return
        self._closed = True
        for sub, _, _ in self._subs.values():
            self.destroy_subscription(sub)
        self._writer.close()
        self.flushed = self.total
        self._say(f'bag written: {self._opt.output} ({len(self._subs)} topics, '
                  f'{self.total} messages)')
        for topic, count in sorted(self.counts.items()):
            self._say(f'  {topic}: {count}')


def record(options):
    """Record until SIGINT/SIGTERM, ``--duration`` or ``--max-messages``; finalize the bag."""
    node = Recorder(options)
    stop_on_signals(node.stop)
    try:
        node._say(f'recording into {options.output} (SIGINT to stop)')
        spin_until(make_executor(node), lambda: node.done)
    finally:
        node.close()
        node.destroy_node()
    return 0
