"""The tracker's command slew limit (issue 18): no yaw-rate step a roll-limited UAV cannot fly."""

import math

import numpy as np
import pytest

from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import Tracker, VehicleState
from backstep_tracker.paths import PolylinePath

DT = 0.02


def _circle(radius, n=2000, sense=1.0):
    a = np.linspace(0.0, 1.5 * math.pi, n)
    return PolylinePath(np.stack([radius * np.sin(a), sense * radius * (1 - np.cos(a))], 1))


@pytest.mark.parametrize('accel', [0.5, 2.0])
def test_consecutive_commands_differ_by_at_most_the_limit_times_dt(accel):
    # start far off a tight circle and switch mid-flight to the mirrored circle: without the
    # limit the command jumps by about 2 omega_max; with it every step is <= accel * dt
    cfg = TrackerConfig(yaw_accel_limit=accel)
    free = Tracker(TrackerConfig(), _circle(100.0))
    limited = Tracker(cfg, _circle(100.0))
    x, y, psi = 0.0, -40.0, 0.0
    steps_free, steps_lim, last_free, last_lim, held = [], [], None, None, 0
    for k in range(400):
        if k == 200:
            state = VehicleState(x, y, psi, 50.0)
            free.set_path(_circle(100.0, sense=-1.0), state)
            limited.set_path(_circle(100.0, sense=-1.0), state)
        state = VehicleState(x, y, psi, 50.0)
        a = free.step(state, k * DT).omega
        b = limited.step(state, k * DT)
        if last_free is not None:
            steps_free.append(abs(a - last_free))
            steps_lim.append(abs(b.omega - last_lim))
        last_free, last_lim = a, b.omega
        held += b.rate_limited
        # fly the limited command (a plain kinematic step; independent of uav_sim)
        x += 50.0 * math.cos(psi) * DT
        y += 50.0 * math.sin(psi) * DT
        psi += b.omega * DT
    assert max(steps_free) > 0.5                        # the law alone does jump
    assert max(steps_lim) <= accel * DT * (1 + 1e-12)
    assert held > 0                                     # and the limit was what held it
    assert math.hypot(x, y) < 400.0                     # still flying the path, not lost


def test_zero_limit_is_the_unlimited_tracker():
    a = Tracker(TrackerConfig(), _circle(100.0))
    b = Tracker(TrackerConfig(yaw_accel_limit=0.0), _circle(100.0))
    for k in range(50):
        s = VehicleState(5.0 * k, -30.0 + k, 0.1 * k, 50.0)
        assert a.step(s, k * DT).omega == b.step(s, k * DT).omega


def test_the_limit_is_validated():
    with pytest.raises(ValueError, match='yaw_accel_limit'):
        TrackerConfig(yaw_accel_limit=-0.1)
