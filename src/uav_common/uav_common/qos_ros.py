"""rclpy QoS profiles built from the plain descriptions in :mod:`uav_common.topics`."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from uav_common import topics

_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
                'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
               'volatile': DurabilityPolicy.VOLATILE}


def profile(kind, depth=None):
    """Return the QoSProfile for a description dict of :mod:`uav_common.topics`."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST,
                      depth=kind['depth'] if depth is None else int(depth),
                      reliability=_RELIABILITY[kind['reliability']],
                      durability=_DURABILITY[kind['durability']])


LATCHED_QOS = profile(topics.LATCHED)
STATE_QOS = profile(topics.STATE)
COMMAND_QOS = profile(topics.COMMAND)
STATUS_QOS = profile(topics.STATUS)
SENSOR_QOS = profile(topics.SENSOR)
INTENT_ACK_QOS = profile(topics.INTENT_ACK)
#: The same for the publishers of the flight's streams (``topics.WRITER_DEPTH``).
STATE_PUB_QOS = profile(topics.STATE, topics.WRITER_DEPTH)
SENSOR_PUB_QOS = profile(topics.SENSOR, topics.WRITER_DEPTH)
RECORD_PUB_QOS = profile(topics.RECORD, topics.WRITER_DEPTH)
#: The readers of the latched streams: deeper than the writers (topics.LATCHED_READER_DEPTH).
#: A reader that joins late gets every writer's last sample at once: with depth 1 one of them
#: can replace another before it is taken (a stranger's latched planned_path took the place of
#: the planner's first plan in the tracker, which then never acknowledged a path: issue 14).
LATCHED_SUB_QOS = profile(topics.LATCHED, topics.LATCHED_READER_DEPTH)
