"""
The ROS side of ``uav-view`` (:mod:`uav_bringup.view`): discovery, raw forwarding, the scene.

Forwarding follows the recorder (:mod:`uav_bringup.bag_record`): a topic is advertised as a
channel once it has a publisher, with the ``ros2msg`` schema rosbags generates for an MCAP
bag, and subscribed raw (the CDR bytes as they arrived) with a QoS every publisher offers
(:func:`uav_bringup.msgtypes.adapted_qos`, so latched topics arrive too). **On demand**: a
topic is subscribed only while a client subscribes to its channel (:class:`Demand`, the
server's listener), and always the few the scene is drawn from; so a fast topic nobody
watches costs the bridge nothing (issue 15: a 1 kHz topic slowed the lockstep mission 1.8x
when every topic was taken).
"""

import threading
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosbags.typesys import Stores, get_typestore

from uav_bringup.bag_record import ensure_type
from uav_bringup.msgtypes import MessageTypeError, adapted_qos, get_message_class, qos_to_dict
from uav_bringup.view import (
    DISCOVERY_PERIOD_S,
    SCENE_PERIOD_S,
    SCENE_TOPIC,
    SceneState,
    build_scene,
)
from uav_common import topics
from uav_common.avoider_status import parse_free_bands
from uav_common.convert_ros import interrupt_q, odometry_course, path_to_array
from uav_common.obstacles_ros import cloud_to_obstacles

#: [s] how soon a client's subscription makes the bridge subscribe the ROS topic.
DEMAND_PERIOD_S = 0.05


#: The topics (relative names) the scene is drawn from, in every namespace.
SCENE_TOPICS = (topics.ODOM, topics.PLANNED_PATH, topics.OBSTACLES, topics.INTERRUPT_POINT,
                topics.AVOIDER_STATUS)


class Demand:
    """
    The foxglove server listener: how many client subscriptions each channel's topic has.

    The server calls it from its own thread; :meth:`wanted` is read from the ROS executor's.
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._count = {}

    def on_subscribe(self, client, channel):
        with self._lock:
            self._count[channel.topic] = self._count.get(channel.topic, 0) + 1

    def on_unsubscribe(self, client, channel):
        with self._lock:
            n = self._count.get(channel.topic, 0) - 1
            if n > 0:
                self._count[channel.topic] = n
            else:
                self._count.pop(channel.topic, None)

    def wanted(self):
        """Return the topics at least one client subscribes to."""
        with self._lock:
            return set(self._count)


class ViewNode(Node):
    """Forward every topic to foxglove channels (on demand) and publish the scene channel."""

    def __init__(self, safety_radius, demand=None):
        super().__init__('uav_view', enable_rosout=False, start_parameter_services=False)
        import foxglove
        from foxglove.channels import SceneUpdateChannel

        self._foxglove = foxglove
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self.channels = {}            # topic -> (subscription or None, channel)
        self._subscribe = {}          # topic -> a function that subscribes it
        self._drawn = set()           # the topics the scene is drawn from (always subscribed)
        self._skipped = set()
        self._demand = demand         # None: every topic is subscribed (no listener)
        self.forwarded = 0
        self._safety_radius = float(safety_radius)
        self.states = {'': SceneState(safety_radius)}    # namespace -> what the scene shows
        self._scene = SceneUpdateChannel(SCENE_TOPIC)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(DISCOVERY_PERIOD_S, self._discover, clock=steady)
        self.create_timer(SCENE_PERIOD_S, self._publish_scene, clock=steady)
        if demand is not None:
            self.create_timer(DEMAND_PERIOD_S, self._follow_demand, clock=steady)
        self._discover()

    @property
    def state(self):
        """The root namespace's scene state (the single vehicle's)."""
        return self.states['']

    def _needed(self, topic):
        return self._demand is None or topic in self._drawn or topic in self._demand.wanted()

    def _follow_demand(self):
        wanted = self._demand.wanted()
        for topic, (sub, channel) in list(self.channels.items()):
            need = topic in wanted or topic in self._drawn
            if need and sub is None:
                self.channels[topic] = (self._subscribe[topic](), channel)
            elif not need and sub is not None:
                self.destroy_subscription(sub)
                self.channels[topic] = (None, channel)

    # -- forwarding ---------------------------------------------------------------------------

    def _discover(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self.channels or topic in self._skipped:
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if infos:
                self._forward(topic, types[0], infos)

    def _forward(self, topic, type_name, infos):
        try:
            cls = get_message_class(type_name)
            ensure_type(self._typestore, type_name)
            text, _ = self._typestore.generate_msgdef(type_name, ros_version=2)
        except (MessageTypeError, ValueError, KeyError) as err:
            self.get_logger().warning(f'not forwarding {topic}: {err}')
            self._skipped.add(topic)
            return
        fg = self._foxglove
        channel = fg.Channel(topic, message_encoding='cdr',
                             schema=fg.Schema(name=type_name, encoding='ros2msg',
                                              data=text.encode()))
        offered = [qos_to_dict(i.qos_profile) for i in infos if i.topic_type == type_name]
        qos = adapted_qos(offered, depth=max([10] + [p['depth'] for p in offered]))
        decode = self._decoder(topic)
        if decode is not None:
            self._drawn.add(topic)

        def on_data(data, channel=channel, cls=cls, decode=decode):
            channel.log(bytes(data), log_time=time.time_ns())
            self.forwarded += 1
            if decode is not None:
                try:
                    from rclpy.serialization import deserialize_message

                    decode(deserialize_message(data, cls))
                except Exception as err:  # noqa: BLE001 - a bad message must not stop the view
                    self.get_logger().warning(f'{topic}: not drawn: {err}',
                                              throttle_duration_sec=5.0)

        def subscribe():
            return self.create_subscription(cls, topic, on_data, qos, raw=True)

        self._subscribe[topic] = subscribe
        self.channels[topic] = (subscribe() if self._needed(topic) else None, channel)

    # -- the scene ----------------------------------------------------------------------------

    def _decoder(self, topic):
        """
        Return the scene's decoder of ``topic``, or None (the topic is not drawn).

        A topic is drawn when it is one of the scene's names under a namespace (a fleet
        vehicle's ``/uav1/uav/odom``, ...) or at the root; the obstacles only at the root (the
        world's feed; a vehicle's own feed holds the other vehicles, drawn as UAVs).
        """
        name = topic.strip('/')
        for suffix in SCENE_TOPICS:
            if name == suffix or (name.endswith('/' + suffix) and suffix != topics.OBSTACLES):
                ns = '/' + name[:-len(suffix) - 1] if name != suffix else ''
                if ns not in self.states:
                    self.states[ns] = SceneState(self._safety_radius)
                return scene_decoders(self.states[ns])[suffix]
        return None

    def _publish_scene(self):
        try:
            self._scene.log(build_scene(self.states, time.time_ns()), log_time=time.time_ns())
        except Exception as err:  # noqa: BLE001
            self.get_logger().warning(f'scene not published: {err}', throttle_duration_sec=5.0)


def scene_decoders(s):
    """Return {relative topic: function(message)} that update the SceneState ``s``."""

    def odom(msg):
        _, x, y, course, _, _ = odometry_course(msg)
        s.on_odom(float(x), float(y), float(course))

    def path(msg):
        s.on_path(path_to_array(msg)[:, :2])

    def obstacles(msg):
        rows, _frame = cloud_to_obstacles(msg)
        s.on_obstacles([(r['x'], r['y'], r['radius']) for r in rows])

    def interrupt(msg):
        q = interrupt_q(msg)
        if q is not None:
            s.q = (float(q[0]), float(q[1]))

    def avoider_status(msg):
        for st in msg.status:
            for kv in st.values:
                if kv.key == 'free_bands':
                    s.bands = parse_free_bands(kv.value)
                    return
        s.bands = []

    return {topics.ODOM: odom, topics.PLANNED_PATH: path, topics.OBSTACLES: obstacles,
            topics.INTERRUPT_POINT: interrupt, topics.AVOIDER_STATUS: avoider_status}
