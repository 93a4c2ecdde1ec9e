"""The one angle wrap of the stack (uav_common.angles), against math.remainder."""

import math

from hypothesis import given
from hypothesis import strategies as st
import numpy as np
import pytest

from uav_common.angles import wrap_angle


def _reference(a):
    """[-pi, pi) from the exact IEEE remainder (which gives [-pi, pi])."""
    r = math.remainder(a, 2.0 * math.pi)
    return -math.pi if r >= math.pi else r


@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_lies_in_the_half_open_interval_and_is_the_same_direction(a):
    w = wrap_angle(a)
    assert isinstance(w, float)
    assert -math.pi <= w < math.pi
    # same direction as a: the difference is a whole number of turns (to rounding of a)
    assert abs(w - _reference(a)) <= 1e-12 * max(1.0, abs(a)) or \
        abs(abs(w - _reference(a)) - 2.0 * math.pi) <= 1e-12 * max(1.0, abs(a))


@given(st.floats(-math.pi, math.pi, exclude_max=True))
def test_an_angle_inside_comes_back_bit_for_bit(a):
    assert wrap_angle(a) == a
    assert wrap_angle(np.array([a]))[0] == a


@pytest.mark.parametrize('a,want', [(math.pi, -math.pi), (-math.pi, -math.pi),
                                    (3.0 * math.pi, -math.pi), (2.5 * math.pi, 0.5 * math.pi),
                                    (-1.5 * math.pi, 0.5 * math.pi), (7.0, 7.0 - 2 * math.pi)])
def test_known_values(a, want):
    assert wrap_angle(a) == pytest.approx(want, abs=1e-12)


def test_arrays_keep_their_shape_and_match_the_scalars():
    a = np.linspace(-20.0, 20.0, 81).reshape(9, 9)
    w = wrap_angle(a)
    assert w.shape == a.shape
    np.testing.assert_array_equal(w.ravel(), [wrap_angle(float(v)) for v in a.ravel()])
    assert isinstance(wrap_angle(3), float)
    assert math.isnan(wrap_angle(float('nan')))
