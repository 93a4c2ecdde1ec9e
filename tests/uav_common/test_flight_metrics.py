"""The flight figures, against sums written out by hand and the rules of the module."""

import math

from hypothesis import given
from hypothesis import strategies as st
import numpy as np
import pytest

from uav_common.flight_metrics import STAMP_TOL, FlightMetrics, max_step

finite = st.floats(-1e3, 1e3, allow_nan=False)


@given(st.lists(st.tuples(finite, finite, st.booleans()), min_size=1, max_size=40))
def test_cross_track_and_command_step_equal_numpy_over_the_counted_steps(rows):
    m = FlightMetrics()
    for k, (y_e, omega, at_goal) in enumerate(rows):
        m.command(0.02 * k, y_e, omega, at_goal)
    counted = np.array([y for y, _, g in rows if not g])
    f = m.figures()
    if counted.size:
        assert f['cross_track_rms_m'] == pytest.approx(math.sqrt(np.mean(counted ** 2)),
                                                       rel=1e-12, abs=1e-300)
        assert f['cross_track_max_m'] == np.max(np.abs(counted))
    else:
        assert f['cross_track_rms_m'] is None and f['cross_track_max_m'] is None
    assert f['cross_track_steps'] == counted.size
    omegas = np.array([w for _, w, _ in rows])
    want = float(np.max(np.abs(np.diff(omegas)))) if len(rows) > 1 else None
    assert f['max_command_step'] == want


def test_commands_at_or_after_the_end_event_are_not_counted():
    m = FlightMetrics(end_time=0.05)
    # 0.04 counts; 0.05 (at the event, to within the stamp tolerance) and 0.06 do not
    for t, y_e, omega in ((0.0, 1.0, 0.0), (0.04, 3.0, 0.5),
                          (0.05 - STAMP_TOL / 2, 100.0, 9.0), (0.06, 100.0, -9.0)):
        m.command(t, y_e, omega)
    f = m.figures()
    assert f['cross_track_steps'] == 2
    assert f['cross_track_rms_m'] == pytest.approx(math.sqrt(5.0), rel=1e-15)
    assert f['cross_track_max_m'] == 3.0
    assert f['max_command_step'] == 0.5


def test_a_non_finite_command_is_skipped_and_the_step_taken_across_it():
    m = FlightMetrics()
    for k, omega in enumerate((0.1, math.nan, 0.4, math.inf, 0.3)):
        m.command(k * 0.02, math.nan if k == 1 else 0.0, omega)
    f = m.figures()
    assert f['max_command_step'] == pytest.approx(0.3, abs=1e-15)
    assert f['cross_track_steps'] == 4           # the NaN y_e is not counted
    assert max_step([0.1, math.nan, 0.4]) == pytest.approx(0.3, abs=1e-15)
    assert max_step([1.0]) is None


def test_flown_length_and_overhead():
    m = FlightMetrics()
    for x, y in ((0.0, 0.0), (3.0, 4.0), (3.0, 10.0)):
        m.position(x, y)
    assert m.figures()['flown_length_m'] == 11.0
    # (flown + left to the goal) / nominal - 1, only for a reached goal
    assert m.figures(10.0, 1.0, reached=True)['overhead'] == pytest.approx(0.2, rel=1e-15)
    assert m.figures(10.0, 1.0, reached=False)['overhead'] is None
    assert m.figures(None, 1.0, reached=True)['overhead'] is None
    assert m.figures(10.0, 1.0, reached=True)['nominal_length_m'] == 10.0


def test_flight_end_reads_a_vehicle_s_end_from_the_mission_status():
    from uav_common.flight_metrics import flight_end
    status = {'outcome': 'goal_reached', 'event_time': '25.03', 'goal_distance': '9.5',
              'uav2.outcome': 'running', 'uav2.event_time': '12.0', 'uav2.goal_distance': 'x'}
    assert flight_end(status) == ('goal_reached', 25.03, 9.5)
    assert flight_end(status, 'uav2') == ('running', None, None)   # still flying; unreadable
    assert flight_end({}) == (None, None, None)
