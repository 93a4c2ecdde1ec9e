"""
Message classes from type names, messages <-> plain dicts and YAML, QoS <-> plain data.

``rosidl_runtime_py`` is not installable here (../shared/TOOLCHAIN.md), so this module does what
``ros2 topic`` uses it for: find a message class from ``pkg/msg/Name`` with importlib, turn a
message into an ordered dict (fields in declaration order, nested, arrays as lists) and back, and
print it as ``ros2 topic echo`` does (YAML, block style, ``---`` after each message). It works on
any message type the Python environment can import, not only the ones of this project.
"""

import array
import importlib
import math
import re

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
import yaml

#: rosidl basic types by the Python type their fields hold.
_FLOAT_TYPES = frozenset({'float', 'double', 'float32', 'float64', 'long double'})
_INT_TYPES = frozenset({'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64',
                        'uint64', 'char', 'octet'})
_STRING_TYPES = frozenset({'string', 'wstring'})
_TYPE_RE = re.compile(r'^(?P<pkg>[A-Za-z_][\w]*)/(?:(?P<kind>msg|srv|action)/)?(?P<name>\w+)$')
_SEQUENCE_RE = re.compile(r'^sequence<(?P<inner>.+?)(?:,\s*\d+)?>$')
_ARRAY_RE = re.compile(r'^(?P<inner>.+)\[(?P<size>\d+)\]$')
_BOUNDED_STR_RE = re.compile(r'^(?P<inner>w?string)<\d+>$')


class MessageTypeError(ValueError):
    """A type name that is malformed or whose class cannot be imported."""


def normalize_type_name(type_name):
    """
    Return ``pkg/msg/Name`` for ``pkg/msg/Name`` or ``pkg/Name``.

    Raises
    ------
    MessageTypeError
        The name has not the form ``pkg/msg/Name`` or ``pkg/Name``.

    """
    match = _TYPE_RE.match(str(type_name).strip())
    if not match:
        raise MessageTypeError(f'type={type_name!r} is not a message type name '
                               f'(expected pkg/msg/Name, e.g. nav_msgs/msg/Odometry)')
    return f'{match["pkg"]}/{match["kind"] or "msg"}/{match["name"]}'


def get_message_class(type_name):
    """
    Import and return the message class of a type name (``nav_msgs/msg/Odometry``).

    Raises
    ------
    MessageTypeError
        The name is malformed, the package is not installed or has no such message.

    """
    full = normalize_type_name(type_name)
    pkg, kind, name = full.split('/')
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
    except ImportError as err:
        raise MessageTypeError(f'type={type_name!r}: package {pkg!r} cannot be imported '
                               f'({err})') from None
    cls = getattr(module, name, None)
    if cls is None or not hasattr(cls, 'get_fields_and_field_types'):
        raise MessageTypeError(f'type={type_name!r}: {pkg}.{kind} has no message {name!r}')
    return cls


def type_name_of(msg_or_class):
    """Return the ``pkg/msg/Name`` of a message instance or class."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    pkg = cls.__module__.split('.')[0]
    return f'{pkg}/msg/{cls.__name__}'


def _split_type(field_type):
    """Return (base type, is_array) of a rosidl field type string."""
    m = _SEQUENCE_RE.match(field_type)
    if m:
        return m['inner'].strip(), True
    m = _ARRAY_RE.match(field_type)
    if m:
        return m['inner'].strip(), True
    m = _BOUNDED_STR_RE.match(field_type)
    if m:
        return m['inner'], False
    return field_type, False


def _scalar_to_plain(value):
    if isinstance(value, bytes):
        return value[0] if len(value) == 1 else list(value)
    if hasattr(value, 'item') and not hasattr(value, 'get_fields_and_field_types'):
        return value.item()  # numpy scalar
    return value


def message_to_dict(msg):
    """
    Return a message as a dict of its fields in declaration order, nested.

    Arrays (``array.array``, numpy arrays, lists of messages) become lists; ``byte`` values
    become ints. The result holds only dict, list, int, float, bool and str, so it dumps to YAML
    and JSON as it is.

    """
    out = {}
    for name in msg.get_fields_and_field_types():
        out[name] = _value_to_plain(getattr(msg, name))
    return out


def _value_to_plain(value):
    if hasattr(value, 'get_fields_and_field_types'):
        return message_to_dict(value)
    if isinstance(value, (list, tuple, array.array)) or hasattr(value, 'tolist'):
        if hasattr(value, 'tolist') and not isinstance(value, (list, tuple)):
            return [_scalar_to_plain(v) for v in value.tolist()]
        return [_value_to_plain(v) for v in value]
    if isinstance(value, bytes) and len(value) != 1:
        return list(value)
    return _scalar_to_plain(value)


def _convert_scalar(base, value, where):
    try:
        if base in _FLOAT_TYPES:
            if isinstance(value, bool):
                raise TypeError
            return float(value)
        if base in _INT_TYPES:
            if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                raise TypeError
            return int(value)
        if base == 'boolean':
            if not isinstance(value, bool):
                raise TypeError
            return value
        if base == 'byte':
            return bytes([int(value)]) if not isinstance(value, bytes) else value
        if base in _STRING_TYPES:
            return str(value)
    except (TypeError, ValueError):
        raise ValueError(f'field {where!r} expects {base}, got {value!r}') from None
    raise ValueError(f'field {where!r} has unsupported type {base!r}')


def _convert(field_type, value, where):
    base, is_array = _split_type(field_type)
    is_message = '/' in base
    if is_array:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f'field {where!r} expects a list ({field_type}), got {value!r}')
        return [_convert(base, v, f'{where}[{i}]') for i, v in enumerate(value)]
    if is_message:
        if not isinstance(value, dict):
            raise ValueError(f'field {where!r} expects a mapping ({base}), got {value!r}')
        return dict_to_message(get_message_class(base), value, prefix=f'{where}.')
    return _convert_scalar(base, value, where)


def dict_to_message(cls, values, prefix=''):
    """
    Build a message of class ``cls`` from a (partial) dict of field values.

    Fields not in ``values`` keep their defaults. Numbers are converted to the field's type
    (an int is accepted for a float field, as YAML writes ``1`` for ``1.0``).

    Raises
    ------
    ValueError
        An unknown field name, or a value of the wrong kind for its field.

    """
    if values is None:
        values = {}
    if not isinstance(values, dict):
        raise ValueError(f'values for {type_name_of(cls)} must be a mapping, got {values!r}')
    msg = cls()
    types = cls.get_fields_and_field_types()
    for name, value in values.items():
        if name not in types:
            raise ValueError(f'{type_name_of(cls)} has no field {prefix}{name!r}; it has '
                             f'{list(types)}')
        try:
            setattr(msg, name, _convert(types[name], value, prefix + name))
        except AssertionError as err:  # rclpy setters check bounds with assert
            raise ValueError(f'field {prefix + name!r}: {err}') from None
    return msg


def get_field(msg, path):
    """
    Return the value at a dotted path (``pose.pose.position``) of a message.

    Raises
    ------
    ValueError
        A component of the path is not a field.

    """
    value = msg
    for part in path.split('.'):
        if not part:
            continue
        if part.isdigit() and not hasattr(value, 'get_fields_and_field_types'):
            try:
                value = value[int(part)]
                continue
            except (TypeError, IndexError):
                raise ValueError(f'field path {path!r}: no element {part!r}') from None
        if not hasattr(value, 'get_fields_and_field_types') or \
                part not in value.get_fields_and_field_types():
            raise ValueError(f'field path {path!r}: {part!r} is not a field')
        value = getattr(value, part)
    return value


class _Dumper(yaml.SafeDumper):
    """YAML dumper that keeps dict order and indents lists as ``ros2 topic echo`` does."""


def _represent_float(dumper, value):
    if math.isnan(value):
        return dumper.represent_scalar('tag:yaml.org,2002:float', '.nan')
    if math.isinf(value):
        return dumper.represent_scalar('tag:yaml.org,2002:float',
                                       '.inf' if value > 0 else '-.inf')
    return dumper.represent_scalar('tag:yaml.org,2002:float', repr(float(value)))


_Dumper.add_representer(float, _represent_float)


def to_yaml(value, truncate_length=None):
    """
    Return the YAML text of a message (or of a field value) as ``ros2 topic echo`` prints it.

    ``truncate_length`` shortens strings and arrays longer than that to their first elements
    followed by ``'...'``; None prints everything.

    """
    plain = _value_to_plain(value)
    if truncate_length is not None:
        plain = _truncate(plain, int(truncate_length))
    return yaml.dump(plain, Dumper=_Dumper, default_flow_style=False, sort_keys=False,
                     allow_unicode=True, width=1 << 30)


def _truncate(value, n):
    if isinstance(value, dict):
        return {k: _truncate(v, n) for k, v in value.items()}
    if isinstance(value, list):
        out = [_truncate(v, n) for v in value[:n]]
        return out + ['...'] if len(value) > n else out
    if isinstance(value, str) and len(value) > n:
        return value[:n] + '...'
    return value


# --- QoS <-> plain data (the rosbag2 metadata form) ---------------------------------------

_POLICY_NAMES = {
    'history': {HistoryPolicy.SYSTEM_DEFAULT: 'system_default',
                HistoryPolicy.KEEP_LAST: 'keep_last', HistoryPolicy.KEEP_ALL: 'keep_all'},
    'reliability': {ReliabilityPolicy.SYSTEM_DEFAULT: 'system_default',
                    ReliabilityPolicy.RELIABLE: 'reliable',
                    ReliabilityPolicy.BEST_EFFORT: 'best_effort'},
    'durability': {DurabilityPolicy.SYSTEM_DEFAULT: 'system_default',
                   DurabilityPolicy.TRANSIENT_LOCAL: 'transient_local',
                   DurabilityPolicy.VOLATILE: 'volatile'},
}


def policy_name(kind, value):
    """Return the rosbag2 name (``reliable``, ``transient_local``, ...) of a QoS policy."""
    try:
        return _POLICY_NAMES[kind][value]
    except KeyError:
        return getattr(value, 'name', str(value)).lower()


def qos_to_dict(qos):
    """Return a QoSProfile as the plain dict rosbag2 v9 writes in ``offered_qos_profiles``."""

    def _time(d):
        sec, nsec = divmod(int(d.nanoseconds), 1_000_000_000)
        return {'sec': sec, 'nsec': nsec}

    return {
        'history': policy_name('history', qos.history),
        'depth': int(qos.depth),
        'reliability': policy_name('reliability', qos.reliability),
        'durability': policy_name('durability', qos.durability),
        'deadline': _time(qos.deadline),
        'lifespan': _time(qos.lifespan),
        'liveliness': getattr(qos.liveliness, 'name', str(qos.liveliness)).lower(),
        'liveliness_lease_duration': _time(qos.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions),
    }


def adapted_qos(profiles, depth=10, reliability=None, durability=None):
    """
    Return the QoS a subscriber (or a replaying publisher) should use to match ``profiles``.

    The rule of ``ros2 bag``: reliable if every offer is reliable, else best effort;
    transient-local if every offer is transient-local, else volatile. ``reliability`` and
    ``durability`` (``'reliable'``/``'best_effort'``, ``'transient_local'``/``'volatile'``)
    override the rule. ``profiles`` are QoSProfiles or dicts of :func:`qos_to_dict`.

    """
    rel = [p['reliability'] if isinstance(p, dict) else policy_name('reliability', p.reliability)
           for p in profiles]
    dur = [p['durability'] if isinstance(p, dict) else policy_name('durability', p.durability)
           for p in profiles]
    if reliability is None:
        reliability = 'reliable' if rel and all(r == 'reliable' for r in rel) else 'best_effort'
    if durability is None:
        durability = ('transient_local' if dur and all(d == 'transient_local' for d in dur)
                      else 'volatile')
    return qos_profile(reliability, durability, depth)


def qos_profile(reliability='reliable', durability='volatile', depth=10):
    """
    Return a KEEP_LAST QoSProfile from policy names.

    Raises
    ------
    ValueError
        An unknown policy name or a depth < 1.

    """
    rel = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT}
    dur = {'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
           'volatile': DurabilityPolicy.VOLATILE}
    if reliability not in rel:
        raise ValueError(f'reliability={reliability!r} is not one of {sorted(rel)}')
    if durability not in dur:
        raise ValueError(f'durability={durability!r} is not one of {sorted(dur)}')
    if int(depth) < 1:
        raise ValueError(f'depth={depth} must be >= 1')
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                      reliability=rel[reliability], durability=dur[durability],
                      deadline=Duration(), lifespan=Duration())


def describe_qos(qos):
    """Return a one-line description of a QoSProfile (reliability, durability, history)."""
    d = qos_to_dict(qos)
    return (f"reliability={d['reliability']}, durability={d['durability']}, "
            f"history={d['history']}, depth={d['depth']}")
