"""The roll-limited vehicle (issue 18): its yaw rate cannot jump, whatever the command."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from uav_sim.dynamics import VehicleModel, initial_state, rk4_step, simulate

DT = 0.02
commands = st.lists(st.floats(-5.0, 5.0), min_size=1, max_size=60)


@settings(deadline=None, max_examples=60)
@given(cmds=commands, accel=st.floats(0.05, 20.0), tau=st.sampled_from([0.0, 0.05, 0.3]),
       omega0=st.floats(-0.5, 0.5))
def test_the_yaw_rate_never_changes_faster_than_its_limit(cmds, accel, tau, omega0):
    model = VehicleModel(yaw_accel_limit=accel, yaw_rate_tau=tau)
    single = initial_state(0.0, 0.0, 0.3, omega0)
    batch = np.stack([single, single])                 # the array path beside the fast one
    t = 0.0
    for c in cmds:
        new = rk4_step(t, single, DT, c, 50.0, (1.0, -2.0), model)
        new_b = rk4_step(t, batch, DT, np.array([c, c]), 50.0, np.array([1.0, -2.0]), model)
        assert abs(new[3] - single[3]) <= accel * DT * (1 + 1e-12) + 1e-15
        assert abs(new[3]) <= model.yaw_rate_limit
        assert np.allclose(new_b, new, rtol=0, atol=1e-9)          # both paths agree
        single, batch, t = new, new_b, t + DT


def test_a_commanded_reversal_is_a_ramp_and_the_heading_its_exact_integral():
    # omega from +0.5 to -0.5 at 1 rad/s^2: a linear ramp of 1 s; psi is its integral
    accel, n = 1.0, 50
    model = VehicleModel(yaw_accel_limit=accel)
    traj = simulate(initial_state(0.0, 0.0, 0.0, 0.5), DT, n, model, omega_cmd=-0.5,
                    speed=50.0)
    t = traj.t
    omega = np.maximum(0.5 - accel * t, -0.5)
    assert np.allclose(traj.states[:, 3], omega, atol=1e-12)
    psi = 0.5 * t - 0.5 * accel * t ** 2          # before saturation (t <= 1 s)
    assert np.allclose(traj.states[:, 2], psi, atol=1e-12)
    # and the position: the ground track integrates the heading (dense midpoint rule)
    m = 100000
    s = (np.arange(m) + 0.5) * (t[-1] / m)
    th = 0.5 * s - 0.5 * accel * s ** 2
    assert traj.states[-1, 0] == pytest.approx(50.0 * np.sum(np.cos(th)) * t[-1] / m, abs=1e-6)
    assert traj.states[-1, 1] == pytest.approx(50.0 * np.sum(np.sin(th)) * t[-1] / m, abs=1e-6)


def test_zero_keeps_the_ideal_vehicle():
    ideal = simulate(initial_state(0.0, 0.0, 0.0), DT, 50, VehicleModel(), omega_cmd=0.4)
    assert np.all(ideal.states[1:, 3] == 0.4)         # the yaw rate jumps to the command


def test_the_limit_is_validated():
    with pytest.raises(ValueError, match='yaw_accel_limit'):
        VehicleModel(yaw_accel_limit=-1.0)
    with pytest.raises(ValueError, match='yaw_accel_limit'):
        VehicleModel(yaw_accel_limit=math.nan)
