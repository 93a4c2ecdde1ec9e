"""
The Tracker around the laws, step by step (issue 17): virtual target, end of path, limits.

Paths are straight lines, so every expected arc length, error and command is worked out here
by hand from the Tracker's documented rules (its class docstring); a stub law with a chosen
output isolates the saturation, slew and non-finite handling from the laws themselves.
"""

from dataclasses import replace
import math

import numpy as np
import pytest

from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import (
    LapierreSoetantoPascoal,
    Law,
    LawOutput,
    PaperBackstepping,
    PurePursuit,
    Tracker,
    TunedBackstepping,
    VehicleState,
)
from backstep_tracker.reference import ExactPath, LineCurve, PolylinePath

ATOL_S = 1e-7     # [m] a Newton-refined projection onto a line


def _line(x0=0.0, y0=0.0, heading=0.0, length=1000.0):
    return ExactPath(LineCurve((x0, y0), heading, length))


class StubLaw(Law):
    """A law whose output is set by the test; it records what the tracker passed in."""

    name = 'stub'

    def __init__(self, omega=0.0, s_dot=0.0, diagnostics=None, uses_projection=False):
        self.omega, self.s_dot = omega, s_dot
        self.diagnostics = {} if diagnostics is None else diagnostics
        self.uses_projection = uses_projection
        self.calls = []

    def command(self, state, path, s, config, dt=0.0, errors=None):
        self.calls.append((s, dt, errors))
        return LawOutput(self.omega, self.s_dot, dict(self.diagnostics))


def _stub_tracker(cfg=None, **stub):
    tracker = Tracker(TrackerConfig() if cfg is None else cfg, _line())
    tracker.law = StubLaw(**stub)
    return tracker


# --- construction and bad input ----------------------------------------------------------------

def test_a_new_tracker_has_the_default_config_and_no_path():
    tracker = Tracker()
    assert tracker.config == TrackerConfig()
    assert isinstance(tracker.law, TunedBackstepping)
    assert tracker.path is None and tracker.s == 0.0 and tracker.goal_reached is False
    with pytest.raises(ValueError, match=r'^no path: call set_path first$'):
        tracker.step(VehicleState(0.0, 0.0, 0.0, 30.0), 0.0)
    path = _line()
    assert Tracker(path=path).path is path


@pytest.mark.parametrize('t', [math.nan, math.inf, -math.inf])
def test_a_non_finite_time_is_refused(t):
    tracker = Tracker(TrackerConfig(), _line())
    with pytest.raises(ValueError, match=rf'^t must be finite \[s\], got {t!r}$'):
        tracker.step(VehicleState(10.0, 1.0, 0.0, 30.0), t)


# --- the virtual target ----------------------------------------------------------------------

def test_first_step_projects_then_s_integrates_the_law_s_dot():
    theta, k, v = 0.4, 0.7, 40.0
    path = _line(5.0, -3.0, theta, 2000.0)
    cfg = TrackerConfig(law='backstepping_tuned', k_s=k, cruise_speed=45.0)
    tracker = Tracker(cfg, path)
    tx, ty = math.cos(theta), math.sin(theta)

    def at(along, left):
        return 5.0 + along * tx - left * ty, -3.0 + along * ty + left * tx

    x, y = at(300.0, 12.0)
    cmd = tracker.step(VehicleState(x, y, 0.1, v), 10.0)
    assert cmd.s == pytest.approx(300.0, abs=ATOL_S)
    assert cmd.x_e == pytest.approx(0.0, abs=ATOL_S)
    assert cmd.y_e == pytest.approx(12.0, abs=1e-9)      # y_e > 0: the UAV is left
    assert cmd.psi_e == pytest.approx(theta - 0.1, abs=1e-12)
    assert cmd.curvature == 0.0
    assert cmd.speed == 45.0 and cmd.law == 'backstepping_tuned' and cmd.warnings == ()
    assert cmd.goal_reached is False and cmd.rate_limited is False
    s_dot = v * math.cos(theta - 0.1) - k * cmd.x_e      # s' = v cos psi_e - k x_e
    # the next step (0.25 s later) moves the target by s_dot * dt, whatever the UAV does now
    x, y = at(280.0, -5.0)
    cmd2 = tracker.step(VehicleState(x, y, -0.2, v), 10.25)
    assert cmd2.s == pytest.approx(300.0 + 0.25 * s_dot, abs=1e-9)
    assert cmd2.x_e == pytest.approx(cmd2.s - 280.0, abs=1e-9)
    s_dot2 = v * math.cos(theta + 0.2) - k * cmd2.x_e
    # the same time again, or an earlier one, counts as dt = 0
    assert tracker.step(VehicleState(x, y, -0.2, v), 10.25).s == cmd2.s
    assert tracker.step(VehicleState(x, y, -0.2, v), 9.0).s == cmd2.s
    # and the clock restarts from the latest time seen
    cmd3 = tracker.step(VehicleState(x, y, -0.2, v), 9.5)
    assert cmd3.s == pytest.approx(cmd2.s + 0.5 * s_dot2, abs=1e-9)


def test_the_virtual_target_stays_on_the_path():
    cfg = TrackerConfig(law='backstepping_tuned', k_s=1.0)
    # behind the start: s = 0, x_e = 100 > 0 gives s' = 50 - 100 < 0, and s stays at 0
    tracker = Tracker(cfg, _line(length=500.0))
    assert tracker.step(VehicleState(-100.0, 0.0, 0.0, 50.0), 0.0).s == 0.0
    cmd = tracker.step(VehicleState(-100.0, 0.0, 0.0, 50.0), 1.0)
    assert cmd.s == 0.0 and cmd.x_e == 100.0
    # near the end: s + s' dt beyond the length is clamped to it
    tracker = Tracker(cfg, _line(length=500.0))
    tracker.step(VehicleState(480.0, 30.0, 0.0, 50.0), 0.0)
    cmd = tracker.step(VehicleState(480.0, 30.0, 0.0, 50.0), 1.0)
    assert cmd.s == 500.0


@pytest.mark.parametrize('name', ['l1', 'pure_pursuit'])
def test_look_ahead_laws_project_the_uav_every_step(name):
    tracker = Tracker(TrackerConfig(law=name), _line(0.0, 0.0, -0.3, 3000.0))
    tx, ty = math.cos(-0.3), math.sin(-0.3)
    for k, (along, left) in enumerate([(100.0, 20.0), (140.0, 15.0), (210.0, -10.0),
                                       (190.0, 5.0)]):
        x, y = along * tx - left * ty, along * ty + left * tx
        cmd = tracker.step(VehicleState(x, y, 0.0, 50.0), 0.5 * k)
        assert cmd.s == pytest.approx(along, abs=ATOL_S)
        assert cmd.x_e == pytest.approx(0.0, abs=ATOL_S)


def _hairpin():
    """East along y = 0 for 1000 m, a half turn of radius 20 m, back west along y = 40."""
    a = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 181)
    turn = np.column_stack([1000.0 + 20.0 * np.cos(a), 20.0 + 20.0 * np.sin(a)])
    return PolylinePath(np.vstack([[[0.0, 0.0]], turn, [[0.0, 40.0]]]))


@pytest.mark.parametrize('name', ['l1', 'pure_pursuit'])
def test_look_ahead_laws_search_locally_on_a_self_approaching_path(name):
    """Near the other branch of a hairpin, s stays on the branch flown (local projection)."""
    path = _hairpin()
    tracker = Tracker(TrackerConfig(law=name), path)
    assert tracker.step(VehicleState(500.0, 5.0, 0.0, 50.0), 0.0).s == pytest.approx(
        500.0, abs=1e-6)
    # 25 m off the first branch, 15 m from the second: the global closest point is there
    assert path.project((501.0, 25.0)) > 1500.0
    for t in (0.02, 0.02, 0.04):                 # the same time again: dt = 0
        cmd = tracker.step(VehicleState(501.0, 25.0, 0.0, 50.0), t)
        assert cmd.s == pytest.approx(501.0, abs=1e-6)
        assert cmd.y_e == pytest.approx(25.0, abs=1e-6)


# --- end of the path ---------------------------------------------------------------------------

@pytest.mark.parametrize('law', ['backstepping_tuned', 'l1'])
def test_at_the_end_the_goal_latches_and_the_final_heading_is_held(law):
    cfg = TrackerConfig(law=law, hold_gain=2.0)
    tracker = Tracker(cfg, _line(0.0, 0.0, 0.3, 500.0))
    ex, ey = 500.0 * math.cos(0.3), 500.0 * math.sin(0.3)
    # exactly at the end point: x_e = 0 counts as reached
    cmd = tracker.step(VehicleState(ex, ey, 0.45, 40.0), 0.0)
    assert cmd.goal_reached and cmd.s == pytest.approx(500.0, abs=ATOL_S)
    assert cmd.omega == pytest.approx(2.0 * (0.3 - 0.45), rel=1e-12)
    assert cmd.omega_raw == cmd.omega and cmd.diagnostics == {}
    # latched: back before the end (x_e > 0), still holding, the target does not move
    cmd = tracker.step(VehicleState(ex - 50.0, ey, 0.3 + 7.0, 40.0), 1.0)
    assert cmd.goal_reached
    assert cmd.omega == pytest.approx(-0.5, abs=1e-12)       # 2 wrap(-7) = -1.43, clipped
    assert cmd.omega_raw == pytest.approx(2.0 * (-7.0 + 2.0 * math.pi), rel=1e-12)
    assert cmd.saturated
    # a new path (or a reset) clears it
    tracker.set_path(_line(0.0, 0.0, 0.3, 2000.0))
    assert not tracker.goal_reached
    assert not tracker.step(VehicleState(ex, ey, 0.3, 40.0), 2.0).goal_reached
    tracker.set_path(_line(0.0, 0.0, 0.3, 500.0))
    assert tracker.step(VehicleState(ex + 1.0, ey, 0.3, 40.0), 3.0).goal_reached
    tracker.reset()
    assert not tracker.goal_reached


def test_after_the_goal_the_virtual_target_does_not_move_on_a_new_path():
    """At the goal the law is not run: no s' is left over to move the target of the next path."""
    cfg = TrackerConfig(law='backstepping_tuned', k_s=0.0)
    tracker = Tracker(cfg, _line(length=500.0))
    state = VehicleState(510.0, 2.0, 0.0, 40.0)
    assert tracker.step(state, 0.0).goal_reached
    assert tracker.step(state, 0.5).goal_reached
    tracker.set_path(_line(0.0, 0.0, 0.0, 2000.0), state)   # target kept: s = 500
    assert tracker.s == pytest.approx(500.0, abs=ATOL_S)
    cmd = tracker.step(state, 1.0)
    assert cmd.s == pytest.approx(500.0, abs=ATOL_S) and not cmd.goal_reached


def test_just_before_the_end_the_goal_is_not_reached():
    tracker = Tracker(TrackerConfig(law='backstepping_tuned'), _line(length=500.0))
    cmd = tracker.step(VehicleState(500.0 - 1e-3, 0.0, 0.0, 40.0), 0.0)
    assert not cmd.goal_reached and cmd.s == pytest.approx(500.0 - 1e-3, abs=ATOL_S)
    # at s = length but with the UAV still behind the target (x_e > 0): not yet
    tracker = Tracker(TrackerConfig(law='backstepping_tuned', k_s=0.0), _line(length=500.0))
    tracker.step(VehicleState(499.0, 0.0, 0.0, 40.0), 0.0)
    cmd = tracker.step(VehicleState(499.0, 0.0, 0.0, 40.0), 1.0)
    assert cmd.s == 500.0 and cmd.x_e == 1.0 and not cmd.goal_reached


# --- what leaves the tracker: non-finite outputs, saturation, slew ------------------------------

def test_non_finite_law_outputs_become_zero_with_warnings():
    tracker = _stub_tracker(omega=math.nan, s_dot=math.inf,
                            diagnostics={'a': math.nan, 'b': 1, 'c': -math.inf})
    cmd = tracker.step(VehicleState(200.0, 10.0, 0.0, 40.0), 0.0)
    assert cmd.omega == 0.0 and cmd.omega_raw == 0.0 and not cmd.saturated
    assert cmd.warnings == ('stub gave a non-finite yaw rate; commanding 0',
                            'non-finite virtual-target speed; holding s')
    assert cmd.diagnostics == {'b': 1.0} and type(cmd.diagnostics['b']) is float
    s0 = cmd.s
    assert tracker.step(VehicleState(200.0, 10.0, 0.0, 40.0), 1.0).s == s0
    tracker.law.omega, tracker.law.s_dot = -math.inf, 3.0
    cmd = tracker.step(VehicleState(200.0, 10.0, 0.0, 40.0), 2.0)
    assert cmd.omega == 0.0 and cmd.warnings == ('stub gave a non-finite yaw rate; commanding 0',)
    assert tracker.step(VehicleState(200.0, 10.0, 0.0, 40.0), 3.0).s == s0 + 3.0


def test_the_tracker_passes_its_errors_and_dt_to_the_law():
    tracker = _stub_tracker(s_dot=10.0)
    tracker.step(VehicleState(200.0, 10.0, 0.2, 40.0), 1.0)
    tracker.step(VehicleState(205.0, -10.0, 0.2, 40.0), 1.5)
    (s0, dt0, e0), (s1, dt1, e1) = tracker.law.calls
    assert (dt0, dt1) == (0.0, 0.5)
    assert s0 == pytest.approx(200.0, abs=ATOL_S) and s1 == pytest.approx(s0 + 5.0, abs=1e-12)
    assert e1 == pytest.approx((s1 - 205.0, -10.0, -0.2, 0.0), abs=1e-9)   # right: y_e < 0


@pytest.mark.parametrize('raw, lim, omega, saturated', [
    (0.3, 0.5, 0.3, False), (0.5, 0.5, 0.5, False), (0.7, 0.5, 0.5, True),
    (-0.5, 0.5, -0.5, False), (-2.0, 0.5, -0.5, True)])
def test_saturation_clips_at_omega_max(raw, lim, omega, saturated):
    tracker = _stub_tracker(TrackerConfig(yaw_rate_limit=lim), omega=raw)
    cmd = tracker.step(VehicleState(200.0, 10.0, 0.0, 40.0), 0.0)
    assert cmd.omega == omega and cmd.omega_raw == raw and cmd.saturated == saturated


@pytest.mark.parametrize('v, lim', [(20.0, 0.004 * 20.0), (0.5, 0.004 * 50.0),
                                    (1.0, 0.004 * 50.0), (300.0, 0.5)])
def test_the_curvature_limit_uses_the_speed_the_laws_use(v, lim):
    """|omega| <= min(omega_max, curvature_limit v), v the cruise speed below 1 m/s."""
    cfg = TrackerConfig(yaw_rate_limit=0.5, curvature_limit=0.004, cruise_speed=50.0)
    for raw in (0.9, -0.9):
        tracker = _stub_tracker(cfg, omega=raw)
        cmd = tracker.step(VehicleState(200.0, 10.0, 0.0, v), 0.0)
        assert cmd.omega == pytest.approx(math.copysign(lim, raw), rel=1e-12)
        assert cmd.saturated
    tracker = _stub_tracker(cfg, omega=0.9 * lim)
    cmd = tracker.step(VehicleState(200.0, 10.0, 0.0, v), 0.0)
    assert cmd.omega == 0.9 * lim and not cmd.saturated


@pytest.mark.parametrize('limit, dt', [(2.0, 0.1), (0.5, 0.4)])
def test_the_slew_limit_moves_the_command_by_at_most_limit_dt(limit, dt):
    cfg = TrackerConfig(yaw_rate_limit=0.5, yaw_accel_limit=limit)
    tracker = _stub_tracker(cfg, omega=0.4)
    state = VehicleState(200.0, 10.0, 0.0, 40.0)
    cmd = tracker.step(state, 0.0)
    assert cmd.omega == 0.4 and not cmd.rate_limited          # the first is not limited
    tracker.law.omega = -0.4
    cmd = tracker.step(state, dt)                              # at most 0.2 per step
    assert cmd.omega == pytest.approx(0.2, abs=1e-15) and cmd.rate_limited
    cmd = tracker.step(state, 2.0 * dt)
    assert cmd.omega == pytest.approx(0.0, abs=1e-15) and cmd.rate_limited
    tracker.law.omega = 0.7                                    # saturated first, then slewed
    cmd = tracker.step(state, 4.5 * dt)
    assert cmd.omega == pytest.approx(0.5, abs=1e-15) and not cmd.rate_limited
    assert cmd.saturated
    tracker.law.omega = 0.25
    cmd = tracker.step(state, 4.5 * dt)                        # dt = 0: held
    assert cmd.omega == pytest.approx(0.5, abs=1e-15) and cmd.rate_limited
    tracker.reset()                                            # a new flight: not limited
    tracker.law.omega = -0.5
    cmd = tracker.step(state, 5.0 * dt)
    assert cmd.omega == -0.5 and not cmd.rate_limited


# --- path switch, config change, reset ---------------------------------------------------------

def _tracker_with_target_at(s_target, law='backstepping_tuned', uav=(250.0, 60.0)):
    """Return a tracker on the line y = 40 with its virtual target at (s_target, 40), the UAV."""
    tracker = Tracker(TrackerConfig(law=law, k_s=0.0), _line(0.0, 40.0, 0.0, 2000.0))
    state = VehicleState(uav[0], uav[1], 0.0, 50.0)
    tracker.step(state, 0.0)                      # projects: s = uav x
    tracker.step(state, (s_target - uav[0]) / 50.0)   # s' = v cos 0 - 0 x_e = 50
    assert tracker.s == pytest.approx(s_target, abs=1e-9)
    return tracker, state


@pytest.mark.parametrize('new, want', [
    # parallel lines `offset` m to the left, from x = 100: the old target (300, 40) projects
    # to s = 200 when within 5 m; else the UAV (250, 60) is projected, s = 150
    ((100.0, 40.0, 0.0), 200.0), ((100.0, 44.99, 0.0), 200.0), ((100.0, 45.0, 0.0), 150.0),
    ((100.0, 10.0, 0.0), 150.0),
    # lines across, at x = 303 or x = 330, from y = -500 north: 3 m or 30 m from the target
    ((303.0, -500.0, 0.5 * math.pi), 540.0), ((330.0, -500.0, 0.5 * math.pi), 560.0)])
def test_set_path_keeps_the_target_on_a_replanned_path_within_5_m(new, want):
    tracker, state = _tracker_with_target_at(300.0)
    path = _line(*new, 1000.0)
    tracker.set_path(path, state)
    assert tracker.path is path and tracker.goal_reached is False
    assert tracker.s == pytest.approx(want, abs=ATOL_S)
    assert tracker.step(state, 1.0).s == tracker.s    # no re-projection (and dt = 0)
    cmd = tracker.step(state, 4.0)                # 3 s on at s' = v cos psi_e - 0 x_e
    assert cmd.s == pytest.approx(want + 50.0 * math.cos(new[2]) * 3.0, abs=1e-6)


def test_set_path_with_a_state_and_no_previous_path_projects_the_uav():
    tracker = Tracker(TrackerConfig(law='backstepping_tuned'))
    tracker.set_path(_line(0.0, 0.0, 0.0, 1000.0), VehicleState(321.0, -40.0, 0.0, 50.0))
    assert tracker.s == pytest.approx(321.0, abs=ATOL_S)
    cmd = tracker.step(VehicleState(330.0, -40.0, 0.0, 50.0), 0.0)
    assert cmd.s == tracker.s                     # kept, not re-projected


def test_set_path_without_a_state_projects_at_the_next_step_and_rebases_the_law():
    cfg = TrackerConfig(law='backstepping', psi_d_dot_method='filter')
    tracker, state = _tracker_with_target_at(300.0, law='backstepping')
    tracker.set_config(cfg)                       # same law: the law object stays
    law = tracker.law
    tracker.step(VehicleState(320.0, 15.0, 0.1, 50.0), 1.5)
    rate = tracker.step(VehicleState(321.0, 14.0, 0.12, 50.0), 1.52).diagnostics['psi_d_dot']
    assert rate != 0.0
    tracker.set_path(_line(0.0, 45.0, 0.0, 2000.0))
    cmd = tracker.step(VehicleState(330.0, 80.0, -0.4, 50.0), 1.54)
    assert tracker.law is law
    assert cmd.s == pytest.approx(330.0, abs=ATOL_S)          # the UAV, projected
    # rebased: no difference across the switch, so the filtered rate is the one before it
    assert cmd.diagnostics['psi_d_dot'] == rate


def test_set_config_keeps_the_law_or_starts_a_new_one():
    tracker, state = _tracker_with_target_at(300.0)
    law = tracker.law
    cfg = replace(tracker.config, tuned_lambda2=5.0)
    tracker.set_config(cfg)
    assert tracker.config is cfg and tracker.law is law
    assert tracker.step(state, 1.0).s == pytest.approx(300.0, abs=1e-9)   # dt = 0, kept
    tracker.set_config(replace(cfg, law='lsp'))
    assert isinstance(tracker.law, LapierreSoetantoPascoal) and tracker.config.law == 'lsp'
    cmd = tracker.step(state, 2.0)
    assert cmd.s == pytest.approx(250.0, abs=ATOL_S) and cmd.law == 'lsp'   # re-projected
    assert cmd.goal_reached is False
    tracker.set_config(replace(cfg, law='pure_pursuit'))
    assert isinstance(tracker.law, PurePursuit)
    tracker.set_config(replace(cfg, law='backstepping'))
    assert isinstance(tracker.law, PaperBackstepping)


def test_reset_forgets_the_flight_but_keeps_the_path():
    tracker, state = _tracker_with_target_at(300.0)
    path = tracker.path
    tracker.reset()
    assert tracker.path is path and tracker.s == 0.0 and not tracker.goal_reached
    far = VehicleState(700.0, 37.0, 0.0, 50.0)
    cmd = tracker.step(far, 100.0)                # projects again; dt = 0 (no previous time)
    assert cmd.s == pytest.approx(700.0, abs=ATOL_S) and cmd.goal_reached is False
    cmd = tracker.step(far, 100.0)
    assert cmd.s == pytest.approx(700.0, abs=ATOL_S)
