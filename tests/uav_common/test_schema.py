"""The one parameter-schema toolkit (uav_common.schema) and the five schemas built on it."""

from dataclasses import dataclass, fields
import math

import numpy as np
import pytest

from uav_common import schema
from uav_common.schema import choice, flag, number, numbers, strings, text


@dataclass(frozen=True)
class _Demo:
    gain: float = number(1.0, 0.0, 10.0, 'a gain [1/s]')
    count: int = number(3, 1, 100, 'a count [-]')
    law: str = choice('a', ('a', 'b'), 'a law')
    on: bool = flag(True, 'a switch')
    frame: str = text('map', 'a frame')
    names: tuple = strings((), 'names', nonempty=True)
    xs: tuple = numbers((), 'x [m]')

    def __post_init__(self):
        schema.validate(self, lambda n: n.replace('_', '.'))


@pytest.mark.parametrize('change, needle', [
    ({'gain': 11.0}, r'gain=11.0 is outside \[0.0, 10.0\]'),
    ({'gain': float('nan')}, 'is outside'),
    ({'gain': True}, 'must be a number in'),
    ({'gain': '1'}, 'must be a number in'),
    ({'gain': 10 ** 400}, r'gain=1\d{11}\.\.\. \(401 characters\) is outside'),
    ({'count': 2.5}, 'must be an integer in'),
    ({'law': 'c'}, r"law='c' is not one of \('a', 'b'\)"),
    ({'law': ['a']}, 'is not one of'),
    ({'on': 1}, 'on=1 must be a bool'),
    ({'frame': 3}, 'must be a string'),
    ({'names': 'ab'}, 'must be a list of strings'),
    ({'names': ['a', '']}, 'must be non-empty strings'),
    ({'xs': [1.0, 'x']}, 'must be a list of numbers'),
    ({'xs': [1.0, math.inf]}, 'must be finite'),
])
def test_a_bad_value_is_named_with_what_was_expected(change, needle):
    with pytest.raises(ValueError, match=needle):
        _Demo(**change)


def test_values_are_normalized():
    d = _Demo(gain=2, count=7.0, on=np.bool_(False), names=['u1', 'u2'], xs=[1, np.float32(2)])
    assert type(d.gain) is float and d.gain == 2.0
    assert type(d.count) is int and d.count == 7
    assert d.on is False
    assert d.names == ('u1', 'u2') and d.xs == (1.0, 2.0)


def test_updated_ignores_names_it_does_not_own_and_maps_field_names():
    d = schema.updated(_Demo(), {'use_sim_time': True, 'g.ain': 4.0}, {'g.ain': 'gain'})
    assert d.gain == 4.0
    with pytest.raises(ValueError, match='gain=20.0 is outside'):
        schema.updated(_Demo(), {'gain': 20.0})


def _schemas():
    from backstep_tracker.config import TrackerConfig
    from ph_planner.config import PlannerConfig
    from uav_sim.config import SimConfig
    from uav_sim.dynamics import VehicleModel
    from vo_avoider.config import AvoiderConfig

    return [PlannerConfig, AvoiderConfig, TrackerConfig, SimConfig, VehicleModel]


@pytest.mark.parametrize('cls', _schemas(), ids=lambda c: c.__name__)
def test_every_field_of_every_schema_comes_from_the_toolkit(cls):
    for f in fields(cls):
        assert f.metadata.get('kind') in schema.KINDS, f.name
        assert f.metadata['doc'], f.name
    cls()       # the defaults validate


@pytest.mark.parametrize('cls', _schemas(), ids=lambda c: c.__name__)
def test_every_number_of_every_schema_refuses_a_value_beyond_its_range(cls):
    for f in fields(cls):
        if f.metadata['kind'] != schema.NUMBER:
            continue
        lo, hi = f.metadata['range']
        with pytest.raises(ValueError, match='is outside'):
            cls(**{f.name: hi + max(1.0, abs(hi))})
        with pytest.raises(ValueError, match='must be a number'):
            cls(**{f.name: 'x'})
