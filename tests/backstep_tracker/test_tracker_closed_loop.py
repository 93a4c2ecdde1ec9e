"""The small closed-loop simulator: straight flight, circles, wind, RK4 order, bad input."""

import math

import numpy as np
import pytest

from backstep_tracker.closed_loop import fly
from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import LawOutput, Tracker
from backstep_tracker.reference import ExactPath, LineCurve


class _ConstantLaw:
    name = 'constant'
    uses_projection = True

    def __init__(self, omega):
        self.omega = omega

    def rebase(self):
        pass

    def command(self, state, path, s, config, dt=0.0, errors=None):
        return LawOutput(self.omega, 0.0, {})


def _tracker(omega):
    tracker = Tracker(TrackerConfig(cruise_speed=50.0, yaw_rate_limit=0.5),
                      ExactPath(LineCurve((0.0, 0.0), 0.0, 1e5)))
    tracker.law = _ConstantLaw(omega)
    return tracker


def test_zero_yaw_rate_flies_straight_at_speed():
    r = fly(_tracker(0.0), (0.0, 0.0, 0.3), 10.0)
    assert abs(r.x[-1] - 500.0 * math.cos(0.3)) < 1e-9
    assert abs(r.y[-1] - 500.0 * math.sin(0.3)) < 1e-9


def test_constant_yaw_rate_flies_a_circle_of_radius_v_over_omega():
    r = fly(_tracker(0.25), (0.0, 0.0, 0.0), 20.0)
    radius = 50.0 / 0.25
    assert np.max(np.abs(np.hypot(r.x, r.y - radius) - radius)) < 1e-6


def test_yaw_rate_limit_and_wind_drift():
    r = fly(_tracker(3.0), (0.0, 0.0, 0.0), 5.0, wind=(0.0, 0.0))
    assert np.all(r.omega == 0.5)
    r = fly(_tracker(0.0), (0.0, 0.0, 0.0), 10.0, wind=(0.0, 5.0))
    assert abs(r.y[-1] - 50.0) < 1e-9


def test_rk4_order_with_sideslip():
    def run(dt):
        r = fly(_tracker(0.1), (0.0, 0.0, 0.0), 10.0, dt=dt,
                sideslip=(0.05, 1.0 / (2.0 * math.pi), 0.0))
        return np.array([r.x[-1], r.y[-1]])

    ref = run(0.0025)
    ratio = np.linalg.norm(run(0.04) - ref) / np.linalg.norm(run(0.02) - ref)
    assert 12.0 < ratio < 20.0


@pytest.mark.parametrize('kw, match', [({'dt': 0.0}, 'dt'), ({'speed_error': 1.5}, 'speed_error'),
                                       ({'wind': (1.0,)}, 'wind')])
def test_bad_simulation_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        fly(_tracker(0.0), (0.0, 0.0, 0.0), 1.0, **kw)


def test_the_closed_loop_flies_the_simulators_vehicle():
    # one stepper (issue 11): the same commands through uav_sim's Vehicle, as the sim node and
    # the evaluation step it, give the same states to the bit, wind and sideslip included
    from uav_sim.dynamics import VehicleModel
    from uav_sim.stepper import Vehicle

    r = fly(_tracker(0.3), (5.0, -2.0, 0.4), 4.0, wind=(1.0, -2.0), sideslip=(0.05, 0.3, 0.2),
            speed_error=0.1)
    model = VehicleModel(yaw_rate_limit=0.5, speed_error=0.1, sideslip_amplitude=0.05,
                         sideslip_frequency=0.3, sideslip_phase=0.2)
    vehicle = Vehicle(model, (5.0, -2.0, 0.4), 50.0, 0.02, wind=(1.0, -2.0))
    for k in range(len(r.t)):
        odom = vehicle.odometry()
        assert (odom.t, odom.x, odom.y, float(vehicle.state[2])) == \
            (r.t[k], r.x[k], r.y[k], r.psi[k])
        vehicle.step(0.3)
    assert r.omega.max() == 0.3
    # a command beyond the limit is applied at the limit, as the vehicle does
    assert np.all(fly(_tracker(2.0), (0.0, 0.0, 0.0), 1.0).omega == 0.5)


def test_the_tracker_state_from_odometry_is_the_twist_course_and_its_sideslip_rate():
    from backstep_tracker.laws import odometry_state

    # course from the twist, not the yaw; beta wraps across +-pi; its rate by difference
    s0, b0 = odometry_state(0.0, 1.0, 2.0, math.pi - 0.01, -math.pi + 0.01, 40.0)
    assert (s0.x, s0.y, s0.psi, s0.v, s0.beta_dot) == (1.0, 2.0, -math.pi + 0.01, 40.0, 0.0)
    assert b0 == pytest.approx(0.02, abs=1e-12)
    s1, b1 = odometry_state(0.02, 1.0, 2.0, math.pi - 0.01, -math.pi + 0.03, 40.0, (0.0, b0))
    assert b1 == pytest.approx(0.04, abs=1e-12)
    assert s1.beta_dot == pytest.approx(1.0, abs=1e-9)            # 0.02 rad in 0.02 s
    # the same stamp again gives no rate (no division by zero)
    assert odometry_state(0.02, 0.0, 0.0, 0.0, 0.1, 1.0, (0.02, 0.0))[0].beta_dot == 0.0
