"""The tracker's command slew limit (issue 18): no yaw-rate step a roll-limited UAV cannot fly."""

import math

import numpy as np
import pytest

from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import Tracker, VehicleState
from backstep_tracker.reference import PolylinePath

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


# ---- the preview (feed-forward of dkappa/ds) of a yaw-acceleration-limited vehicle ----------

class _StepCurvature:
    """A duck-typed path whose curvature steps from 0 to ``kappa`` at ``s0`` (for the envelope)."""

    def __init__(self, s0, kappa, length=2000.0):
        self.s0, self.kappa, self.length = s0, kappa, length

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        zero = np.zeros_like(s)
        return zero, zero, zero, np.where(s >= self.s0, self.kappa, 0.0)


@pytest.mark.parametrize('kappa', [0.008, -0.006])
@pytest.mark.parametrize('before', [0.0, 5.0, 17.3, 40.0])
def test_the_envelope_against_its_closed_form(kappa, before):
    from backstep_tracker.laws import PREVIEW_DT, reachable_envelope

    v, lim, accel, horizon = 40.0, 0.5, 0.616, 3.0
    path = _StepCurvature(100.0 + before, kappa)
    lo, hi = reachable_envelope(path, 100.0, v, lim, accel, horizon)
    # the first preview sample at or after the step, at t_first = ceil((before / v) / dt) dt
    k_first = max(1, math.ceil(before / v / PREVIEW_DT - 1e-9))
    t_first = k_first * PREVIEW_DT
    w = kappa * v
    before_lo, before_hi = (-accel * PREVIEW_DT, accel * PREVIEW_DT) if k_first > 1 \
        else (-math.inf, math.inf)
    assert lo == pytest.approx(max(before_lo, w - accel * t_first), abs=1e-12)
    assert hi == pytest.approx(min(before_hi, w + accel * t_first), abs=1e-12)


def test_on_an_arc_the_envelope_is_one_step_of_slew_around_its_rate():
    from backstep_tracker.laws import PREVIEW_DT, reachable_envelope

    path = _StepCurvature(-1.0, 0.005)
    lo, hi = reachable_envelope(path, 0.0, 40.0, 0.5, 0.616, 3.0)
    assert (lo, hi) == pytest.approx((0.2 - 0.616 * PREVIEW_DT, 0.2 + 0.616 * PREVIEW_DT),
                                     abs=1e-12)


def _fly_line_then_arc(preview, accel=0.616, v=40.0, radius=150.0):
    """Fly a straight line into a 150 m arc with the slew-limited tracker; return errors."""
    a = np.linspace(0.0, 0.5 * math.pi, 800)
    line = np.stack([np.linspace(-400.0, 0.0, 801)[:-1], np.zeros(800)], 1)
    arc = np.stack([radius * np.sin(a), radius * (1.0 - np.cos(a))], 1)
    path = PolylinePath(np.concatenate([line, arc]), chord=1.0)
    cfg = TrackerConfig(cruise_speed=v, yaw_accel_limit=accel, yaw_accel_preview=preview)
    tracker = Tracker(cfg, path)
    x, y, psi, omega = -400.0, 0.0, 0.0, 0.0
    errors, steps = [], []
    for k in range(int(700.0 / v / DT)):
        cmd = tracker.step(VehicleState(x, y, psi, v), k * DT)
        errors.append(abs(cmd.y_e))
        steps.append(abs(cmd.omega - omega))
        # the vehicle slews its yaw rate at accel too (independent kinematic step)
        omega += min(max(cmd.omega - omega, -accel * DT), accel * DT)
        x += v * math.cos(psi) * DT
        y += v * math.sin(psi) * DT
        psi += omega * DT
    return max(errors), max(steps[1:])


def test_the_preview_halves_the_error_of_a_turn_entry_within_the_slew_limit():
    plain, plain_step = _fly_line_then_arc(0.0)
    ahead, ahead_step = _fly_line_then_arc(3.0)
    assert plain > 1.0                       # entering the arc late: metres off
    assert ahead < 0.5 * plain
    assert max(plain_step, ahead_step) <= 0.616 * DT * (1 + 1e-9)
