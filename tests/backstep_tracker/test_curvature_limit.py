"""The tracker's curvature limit (issue 18): the UAV never flies beyond the planner's bound."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import Tracker, VehicleState
from backstep_tracker.reference import PolylinePath

DT = 0.02
KMAX = 0.01


def _circle(radius, n=2000):
    a = np.linspace(0.0, 1.5 * math.pi, n)
    return PolylinePath(np.stack([radius * np.sin(a), radius * (1 - np.cos(a))], 1))


@settings(deadline=None, max_examples=60)
@given(x=st.floats(-150.0, 150.0), y=st.floats(-150.0, 250.0),
       psi=st.floats(-math.pi, math.pi), v=st.floats(20.0, 60.0))
def test_the_command_never_asks_for_more_curvature_than_the_limit(x, y, psi, v):
    limit = 0.995 * KMAX
    t = Tracker(TrackerConfig(curvature_limit=limit, yaw_rate_limit=0.5), _circle(100.0))
    free = Tracker(TrackerConfig(yaw_rate_limit=0.5), _circle(100.0))
    s = VehicleState(x, y, psi, v)
    cmd, raw = t.step(s, 0.0), free.step(s, 0.0)
    assert abs(cmd.omega) <= limit * v * (1 + 1e-12)
    lim = min(0.5, limit * v)
    assert cmd.omega_raw == raw.omega_raw       # the law itself is not changed
    if abs(raw.omega_raw) <= lim:               # where the law asks for less: untouched
        assert cmd.omega == raw.omega_raw and not cmd.saturated
    else:                                       # else the limit, in the law's sense
        assert cmd.omega == pytest.approx(math.copysign(lim, raw.omega_raw), rel=1e-12)
        assert cmd.saturated


def test_a_flight_with_the_limit_flies_within_it_and_stays_on_a_gentler_circle():
    # fly (a plain kinematic step, independent of uav_sim) a 150 m circle from 30 m off it
    limit = 0.995 * KMAX
    t = Tracker(TrackerConfig(curvature_limit=limit), _circle(150.0))
    x, y, psi, v = 0.0, -30.0, 0.0, 45.0
    worst, errs = 0.0, []
    for k in range(500):
        cmd = t.step(VehicleState(x, y, psi, v), k * DT)
        worst = max(worst, abs(cmd.omega) / v)
        errs.append(abs(cmd.y_e))
        x += v * math.cos(psi) * DT
        y += v * math.sin(psi) * DT
        psi += cmd.omega * DT
    assert worst <= limit * (1 + 1e-12)
    assert worst > 0.9 * limit                  # the limit was reached (it mattered)
    assert max(errs[-50:]) < 0.1 * errs[0]      # and it converges to the circle (kappa 0.0067)


def test_the_limit_is_validated():
    with pytest.raises(ValueError, match='curvature_limit'):
        TrackerConfig(curvature_limit=-1.0)
