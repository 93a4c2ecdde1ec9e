"""The runtime side of every node's parameter schema, shared by the four nodes."""

from rcl_interfaces.msg import SetParametersResult

from uav_common.facts import FACTS, renamed_hint


def check_parameters(config, params):
    """
    Validate a runtime parameter change against a schema (``add_on_set_parameters_callback``).

    ``config`` is the node's frozen config dataclass, whose ``updated(changes)`` validates and
    raises ValueError or TypeError naming the bad value. Returns the SetParametersResult: a
    refused change carries the reason, and is never skipped silently.

    """
    try:
        config.updated({p.name: p.value for p in params})
    except (TypeError, ValueError) as err:
        return SetParametersResult(successful=False, reason=str(err))
    return SetParametersResult(successful=True)


def _current(node, name):
    """Return the value of a declared parameter (None when declared by type only, unset)."""
    from rclpy.exceptions import ParameterUninitializedException

    try:
        return node.get_parameter(name).value
    except ParameterUninitializedException:
        return None


def declare_from_schema(node, schema, ros_name=None):
    """
    Declare a node's ROS parameters from its config dataclass and return their values.

    The one declaration of the four nodes. Each field gives its default (whose Python type
    fixes the ROS type: float, int, bool, str; a list, tuple or None default is a double array,
    or a string array with ``metadata['strings']``), its description (``metadata['doc']``),
    ``read_only``, and its ``range`` (a floating-point or integer range) or ``choices``
    (listed in the description and the additional constraints). A value out of range makes
    ``declare_parameter`` raise, so a bad parameters file stops the node at start with a
    message naming the parameter. ``ros_name`` maps a field name to its ROS name (for example
    ``obstacles_x`` -> ``obstacles.x``); returned values are keyed by field name, arrays as
    tuples. An override (``-p`` or a params file) of a parameter the schema does not declare
    raises ValueError naming it (and its new name if it is one a mission fact replaced),
    except a mission fact this node does not read (:mod:`uav_common.facts`: one ``/**`` file
    gives the facts to every node, as ROS ignores a wildcard parameter a node does not
    declare). A parameter already declared (a lifecycle node configured
    again after a cleanup) keeps its declaration and current value.

    """
    from dataclasses import MISSING, fields

    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )
    from rclpy.parameter import Parameter

    values = {}
    for f in fields(schema):
        meta = f.metadata
        if f.default is not MISSING:
            default = f.default
        elif f.default_factory is not MISSING:
            default = f.default_factory()
        else:
            default = None
        name = ros_name(f.name) if ros_name is not None else f.name
        doc = meta.get('doc', '')
        kwargs = {'description': doc, 'read_only': bool(meta.get('read_only', False))}
        lo, hi = meta.get('range') or (None, None)
        if lo is not None and not isinstance(default, bool):
            if isinstance(default, int):
                kwargs['integer_range'] = [IntegerRange(from_value=int(lo), to_value=int(hi),
                                                        step=1)]
            elif isinstance(default, float):
                kwargs['floating_point_range'] = [FloatingPointRange(from_value=float(lo),
                                                                     to_value=float(hi))]
        choices = meta.get('choices')
        if choices:
            kwargs['description'] = f'{doc}; one of {", ".join(choices)}'
            kwargs['additional_constraints'] = f'one of {list(choices)}'
        if default is None or isinstance(default, (list, tuple)):
            strings = bool(meta.get('strings'))
            kwargs['type'] = (ParameterType.PARAMETER_STRING_ARRAY if strings
                              else ParameterType.PARAMETER_DOUBLE_ARRAY)
            kind = Parameter.Type.STRING_ARRAY if strings else Parameter.Type.DOUBLE_ARRAY
            # declared by type when empty: an empty list cannot carry a type in rclpy
            value = _current(node, name) if node.has_parameter(name) else \
                node.declare_parameter(name, list(default) if default else kind,
                                       ParameterDescriptor(**kwargs)).value
            cast = str if strings else float
            values[f.name] = tuple(cast(v) for v in (value if value is not None else ()))
        elif node.has_parameter(name):      # configured again after a cleanup
            values[f.name] = _current(node, name)
        else:
            values[f.name] = node.declare_parameter(name, default,
                                                    ParameterDescriptor(**kwargs)).value
    # a parameter this node does not have (``-p spede:=40``, a typo in a params file) is an
    # error, not a silent no-op; rclpy keeps the overrides in a private attribute only
    overrides = getattr(node, '_parameter_overrides', None) or {}
    unknown = sorted(n for n in overrides if not node.has_parameter(n) and n not in FACTS)
    if unknown:
        known = sorted(ros_name(f.name) if ros_name is not None else f.name
                       for f in fields(schema))
        named = ', '.join(n + renamed_hint(n) for n in unknown)
        raise ValueError(f'unknown parameter(s) {named} for {node.get_name()} '
                         f'(its parameters: {", ".join(known)})')
    return values
