"""rclpy QoS profiles built from the plain descriptions in :mod:`uav_common.topics`."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from uav_common import topics

_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
                'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
               'volatile': DurabilityPolicy.VOLATILE}


def profile(kind):
    """Return the QoSProfile for a description dict of :mod:`uav_common.topics`."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=kind['depth'],
                      reliability=_RELIABILITY[kind['reliability']],
                      durability=_DURABILITY[kind['durability']])


LATCHED_QOS = profile(topics.LATCHED)
STATE_QOS = profile(topics.STATE)
COMMAND_QOS = profile(topics.COMMAND)
STATUS_QOS = profile(topics.STATUS)
SENSOR_QOS = profile(topics.SENSOR)
