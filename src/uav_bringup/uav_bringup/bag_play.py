"""
``uav-bag play``: republish a bag's messages raw, with their original timing and QoS.

- Each topic gets one publisher of its recorded type, with the QoS rebuilt from the recorded
  offers (:func:`uav_bringup.msgtypes.adapted_qos`): reliable if every recorded publisher was
  reliable; transient-local (latched) if every one was, with a depth of at least the largest
  offered depth, so a subscriber that joins after the message was played still receives it.
- Message ``i`` is published at wall time ``t0 + (stamp_i - stamp_0) / rate`` (``stamp`` = the
  bag's receive time); the loop sleeps in between.
- ``--clock`` publishes ``/clock`` (rosgraph_msgs/Clock) with the bag time at ``clock_rate`` Hz
  of wall time and at each message; ``/clock`` messages in the bag are then not replayed.
- At the end the player waits (at most 2 s) until reliable subscribers acknowledged everything.
"""

from dataclasses import dataclass
from pathlib import Path
import sys
import time

from rclpy.duration import Duration
from rclpy.node import Node
from rosbags.rosbag2 import Reader

from uav_bringup.bag_info import BagError, check_bag
from uav_bringup.cli_common import ToolError, absolute_topic
from uav_bringup.msgtypes import MessageTypeError, adapted_qos, get_message_class, qos_profile

CLOCK_TOPIC = '/clock'


@dataclass
class PlayOptions:
    """
    Options of ``uav-bag play``.

    Attributes
    ----------
    bag : Path
        Bag directory.
    rate : float
        Playback speed factor (> 0; 2.0 plays twice as fast).
    topics : tuple of str
        Topics to play; all when empty.
    loop : bool
        Play again from the start at the end, until SIGINT.
    clock : bool
        Publish ``/clock`` from the bag time.
    clock_rate : float
        ``/clock`` rate [Hz] of wall time.
    delay : float
        Wait before the first message [s] (lets subscribers discover the player).

    """

    bag: Path
    rate: float = 1.0
    topics: tuple = ()
    loop: bool = False
    clock: bool = False
    clock_rate: float = 40.0
    delay: float = 0.0
    quiet: bool = False

    def __post_init__(self):
        self.bag = Path(self.bag)
        if not self.rate > 0.0:
            raise ToolError(f'--rate must be > 0, got {self.rate}')
        if not self.clock_rate > 0.0:
            raise ToolError(f'--clock-rate must be > 0, got {self.clock_rate}')
        if self.delay < 0.0:
            raise ToolError(f'--delay must be >= 0, got {self.delay}')
        self.topics = tuple(absolute_topic(t) for t in self.topics)


def _qos_names(profiles):
    return [{'reliability': q.reliability.name.lower(), 'durability': q.durability.name.lower(),
             'depth': int(q.depth)} for q in profiles]


class Player:
    """Publishers for a bag's topics and the timed replay loop."""

    def __init__(self, node, options):
        self.node = node
        self.opt = options
        self.published = 0
        try:
            check_bag(options.bag)
            self._reader = Reader(options.bag)
            self._reader.open()
        except BagError as err:
            raise ToolError(str(err)) from None
        except Exception as err:  # noqa: BLE001 - rosbags raises several error types
            raise ToolError(f'cannot read bag {options.bag}: {err}') from None
        self._pubs = {}
        known = {c.topic for c in self._reader.connections}
        missing = [t for t in options.topics if t not in known]
        if missing:
            raise ToolError(f'topic(s) {missing} are not in the bag; it has {sorted(known)}')
        self._conns = []
        for conn in self._reader.connections:
            if options.topics and conn.topic not in options.topics:
                continue
            if options.clock and conn.topic == CLOCK_TOPIC:
                continue
            if conn.topic in self._pubs:
                self._conns.append(conn)
                continue
            try:
                cls = get_message_class(conn.msgtype)
            except MessageTypeError as err:
                self.say(f'warning: not playing {conn.topic}: {err}')
                continue
            offered = _qos_names(conn.ext.offered_qos_profiles)
            depth = max([10] + [p['depth'] for p in offered])
            qos = adapted_qos(offered, depth=depth) if offered else qos_profile(depth=depth)
            self._pubs[conn.topic] = self.node.create_publisher(cls, conn.topic, qos)
            self._conns.append(conn)
        self._clock_pub = None
        if options.clock:
            from rosgraph_msgs.msg import Clock
            self._clock_cls = Clock
            self._clock_pub = self.node.create_publisher(Clock, CLOCK_TOPIC, qos_profile())

    def say(self, text):
        if not self.opt.quiet:
            print(f'[uav-bag play] {text}', file=sys.stderr, flush=True)

    def _publish_clock(self, bag_ns):
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self._clock_pub.publish(msg)

    def _wait_until(self, wall_target, bag_at):
        """Sleep until ``wall_target`` (monotonic [s]); publish /clock on the way."""
        period = 1.0 / self.opt.clock_rate
        while True:
            now = time.monotonic()
            if now >= wall_target:
                return
            if self._clock_pub is not None:
                self._publish_clock(bag_at(now))
                time.sleep(min(period, wall_target - now))
            else:
                time.sleep(min(0.5, wall_target - now))

    def play_once(self):
        """Play the bag once; return the number of messages published."""
        rate = self.opt.rate
        wall0 = bag0 = None
        count = 0
        for conn, stamp, data in self._reader.messages(connections=self._conns):
            if wall0 is None:
                wall0, bag0 = time.monotonic(), stamp
                self.say(f'playing {self.opt.bag} at rate {rate}')

            def bag_at(now, wall0=wall0, bag0=bag0):
                return bag0 + int((now - wall0) * rate * 1e9)

            self._wait_until(wall0 + (stamp - bag0) / 1e9 / rate, bag_at)
            if self._clock_pub is not None:
                self._publish_clock(stamp)
            self._pubs[conn.topic].publish(bytes(data))
            count += 1
            self.published += 1
        return count

    def wait_acked(self, timeout=2.0):
        for pub in self._pubs.values():
            try:
                pub.wait_for_all_acked(Duration(seconds=timeout))
            except Exception:  # noqa: BLE001 - best effort at exit
                pass

    def close(self):
        self._reader.close()


def play(options):
    """Play the bag (``--loop``: forever); return the exit status."""
    node = Node('uav_bag_player', enable_rosout=False, start_parameter_services=False)
    player = None
    try:
        player = Player(node, options)
        if options.delay:
            time.sleep(options.delay)
        while True:
            n = player.play_once()
            if not options.loop or n == 0:
                break
        player.wait_acked()
        player.say(f'done: {player.published} messages')
    finally:
        if player is not None:
            player.close()
        node.destroy_node()
    return 0
