"""
The parameter-schema toolkit of every package: field factories and their one validation (pure).

A package's settings are a frozen dataclass (``PlannerConfig``, ``AvoiderConfig``,
``TrackerConfig``, ``SimConfig``, ``VehicleModel``) whose fields are made by the factories
below. Its ``__post_init__`` calls :func:`validate` (then checks what relates several fields)
and its ``updated`` is :func:`updated`. The metadata a factory writes is what the rest of the
stack reads: ``uav_common.params_ros.declare_from_schema`` (ROS type from the default, ranges,
choices, read-only), the nodes' ``--help`` and ``scripts/param_tables.py``:

- ``kind``: one of :data:`KINDS`;
- ``doc``: the description, with its unit; ``read_only``;
- ``range`` (numbers: ``(lo, hi)``, ``integer`` true when the default is an int), ``choices``
  (choices), ``strings`` (string lists; ``nonempty`` when every entry must be non-empty).

A bad value raises ValueError naming the parameter (``name`` maps a field to the name a user
types, e.g. ``obstacles_x`` -> ``obstacles.x``), the value and what was expected. Values are
normalized: numbers to float (int for integer fields; a YAML ``3.0`` is accepted as 3), lists
to tuples.
"""

from dataclasses import field, fields, replace
import math

import numpy as np

NUMBER, CHOICE, FLAG, TEXT, STRINGS, NUMBERS = (
    'number', 'choice', 'flag', 'text', 'strings', 'numbers')
KINDS = (NUMBER, CHOICE, FLAG, TEXT, STRINGS, NUMBERS)


def _meta(kind, doc, read_only, **extra):
    return {'kind': kind, 'doc': doc, 'read_only': bool(read_only), **extra}


def number(default, lo, hi, doc, read_only=False):
    """Declare a number in [lo, hi] (an integer when ``default`` is an int)."""
    integer = isinstance(default, int) and not isinstance(default, bool)
    return field(default=default, metadata=_meta(NUMBER, doc, read_only, range=(lo, hi),
                                                 integer=integer))


def choice(default, choices, doc, read_only=False):
    """Declare one string of ``choices``."""
    return field(default=default, metadata=_meta(CHOICE, doc, read_only,
                                                 choices=tuple(choices)))


def flag(default, doc, read_only=False):
    """Declare a bool."""
    return field(default=bool(default), metadata=_meta(FLAG, doc, read_only))


def text(default, doc, read_only=False):
    """Declare a string."""
    return field(default=default, metadata=_meta(TEXT, doc, read_only))


def strings(default, doc, read_only=False, nonempty=False):
    """Declare a list of strings (a tuple in the config; a ROS string array)."""
    return field(default=tuple(default), metadata=_meta(STRINGS, doc, read_only, strings=True,
                                                        nonempty=bool(nonempty)))


def numbers(default, doc, read_only=False):
    """Declare a list of finite numbers (a tuple of floats; a ROS double array)."""
    return field(default=tuple(float(v) for v in default),
                 metadata=_meta(NUMBERS, doc, read_only))


def validate(config, name=None):
    """
    Check and normalize every factory-made field of a frozen dataclass, in place.

    Parameters
    ----------
    config : dataclass instance
        Called from its ``__post_init__``.
    name : callable, optional
        Field name -> the parameter's name in messages (default: the field name).

    Raises
    ------
    ValueError
        The first bad field, named with its value and what was expected.

    """
    for f in fields(config):
        kind = f.metadata.get('kind')
        if kind is None:
            continue
        label = name(f.name) if name is not None else f.name
        value = check(f, getattr(config, f.name), label)
        object.__setattr__(config, f.name, value)


def check(f, value, label=None):
    """Return ``value`` normalized for the field ``f``, or raise ValueError naming ``label``."""
    m = f.metadata
    kind = m['kind']
    label = f.name if label is None else label
    if kind == NUMBER:
        return _number(value, m, label)
    if kind == CHOICE:
        if isinstance(value, str) and value in m['choices']:
            return value
        raise ValueError(f'{label}={value!r} is not one of {m["choices"]}')
    if kind == FLAG:
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        raise ValueError(f'{label}={value!r} must be a bool')
    if kind == TEXT:
        if isinstance(value, str):
            return value
        raise ValueError(f'{label}={value!r} must be a string')
    if kind == STRINGS:
        if isinstance(value, str) or not isinstance(value, (list, tuple)) or \
                not all(isinstance(v, str) for v in value):
            raise ValueError(f'{label}={value!r} must be a list of strings')
        if m.get('nonempty') and not all(value):
            raise ValueError(f'{label}={list(value)!r} must be non-empty strings')
        return tuple(value)
    if kind == NUMBERS:
        items = () if value is None else value
        try:
            if isinstance(items, (str, bytes)):
                raise TypeError
            vals = tuple(_real(v) for v in items)
        except (TypeError, ValueError, OverflowError):
            raise ValueError(f'{label}={value!r} must be a list of numbers') from None
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f'{label}={list(vals)!r} must be finite')
        return vals
    raise ValueError(f'{label}: unknown schema kind {kind!r} (one of {KINDS})')


def _real(v):
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer,
                                                               np.floating)):
        raise TypeError(v)
    return float(v)


def _number(value, m, label):
    lo, hi = m['range']
    if isinstance(value, (bool, np.bool_)) or \
            not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f'{label}={value!r} must be a number in [{lo}, {hi}]')
    try:
        x = float(value)
    except OverflowError:       # an integer beyond any float
        x = math.inf if value > 0 else -math.inf
    if not (math.isfinite(x) and lo <= x <= hi):
        raise ValueError(f'{label}={_shown(value)} is outside [{lo}, {hi}]')
    if m.get('integer'):
        if x != int(x):
            raise ValueError(f'{label}={value!r} must be an integer in [{lo}, {hi}]')
        return int(x)
    return x


def _shown(value, limit=40):
    """Repr of a value, cut when long (a 400-digit integer is not echoed whole)."""
    r = repr(value)
    return r if len(r) <= limit else f'{r[:12]}... ({len(r)} characters)'


def updated(config, changes, field_names=None):
    """
    Return a validated copy of ``config`` with ``changes`` applied.

    Parameters
    ----------
    config : dataclass instance
        A frozen config whose ``__post_init__`` validates.
    changes : dict
        Parameter name -> new value; names the schema does not own are ignored (a node's
        ``use_sim_time``, another package's parameters in a shared file).
    field_names : dict, optional
        Parameter name -> field name where they differ (e.g. ``obstacles.x`` ->
        ``obstacles_x``).

    """
    own = {f.name for f in fields(config)}
    out = {}
    for key, value in changes.items():
        name = field_names.get(key, key) if field_names else key
        if name in own:
            out[name] = value
    return replace(config, **out)
