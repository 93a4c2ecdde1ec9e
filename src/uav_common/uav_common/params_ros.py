"""The runtime side of every node's parameter schema, shared by the four nodes."""

from rcl_interfaces.msg import SetParametersResult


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


def declare_from_schema(node, schema, skip=()):
    """
    Declare a node's ROS parameters from its config dataclass and return their values.

    Each field gives its default (whose Python type fixes the ROS type: float, int, bool,
    str), its description (``metadata['doc']``), ``read_only``, and its ``range`` (a
    floating-point or integer range) or ``choices`` (listed in the description and the
    additional constraints). A value out of range makes ``declare_parameter`` raise, so a bad
    parameters file stops the node at start with a message naming the parameter.

    """
    from dataclasses import MISSING, fields

    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    values = {}
    for f in fields(schema):
        if f.name in skip:
            continue
        meta = f.metadata
        default = f.default if f.default is not MISSING else f.default_factory()
        doc = meta.get('doc', '')
        kwargs = {'description': doc, 'read_only': bool(meta.get('read_only', False))}
        lo, hi = meta.get('range', (None, None))
        if lo is not None and isinstance(default, bool) is False:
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
        values[f.name] = node.declare_parameter(f.name, default,
                                                ParameterDescriptor(**kwargs)).value
    return values
