"""Laws and tracker: explicit psi_d, feed-forward, convergence, Lyapunov, limits, join, end."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.integrate import simpson
from tracker_tolerances import (
    ATOL_FEEDFORWARD,
    ATOL_LYAPUNOV,
    CONVERGED_CROSS_TRACK,
    CONVERGED_HEADING,
    POLYLINE_VS_EXACT,
)

from backstep_tracker.closed_loop import fly
from backstep_tracker.config import LAWS, TrackerConfig
from backstep_tracker.laws import PaperBackstepping, Tracker, VehicleState
from backstep_tracker.reference import CircleCurve, ExactPath, LineCurve, PolylinePath

V = 50.0          # [m/s] speed of every run
OMEGA_MAX = 0.5   # [rad/s] yaw-rate limit: minimum turn radius V / OMEGA_MAX = 100 m
DT = 0.02         # [s]
RADIUS = 300.0    # [m] circle radius, above V / OMEGA_MAX
LINE = ExactPath(LineCurve((0.0, 0.0), 0.0, 6000.0))
CIRCLE = ExactPath(CircleCurve(radius=RADIUS, phase=-0.5, turns=2.0))
GOOD_LAWS = ('backstepping_tuned', 'lsp', 'l1', 'pure_pursuit')


def _config(law, **kw):
    return TrackerConfig(**{'law': law, 'cruise_speed': V, 'yaw_rate_limit': OMEGA_MAX, **kw})


# --- psi_d of (14) -------------------------------------------------------------------------

@given(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0), st.floats(-3.0, 3.0),
       st.floats(0.0, 60.0), st.floats(10.0, 60.0))
def test_explicit_psi_d_solves_the_implicit_14(x1, x2, x3, s_dot, v):
    """ERRATA: z2 = x1 s' - v x1 cos x3 - v x2 sin x3 + l1 z1, psi_d = x3 - z2 solves (14)."""
    if abs(x2) < 1e-3:
        return
    lam1 = 0.01
    z1 = x1 * x1 + x2 * x2
    z2 = x1 * s_dot - v * x1 * math.cos(x3) - v * x2 * math.sin(x3) + lam1 * z1
    psi_d = x3 - z2
    tau = np.linspace(0.0, 1.0, 200001)  # lambda of (8) by quadrature, not the closed form
    lam = simpson(np.cos(psi_d + tau * (x3 - psi_d)), x=tau)
    if abs(lam) < 1e-6:
        return
    rhs = (-x1 * s_dot + v * x1 * math.cos(x3) + v * x2 * math.sin(psi_d)
           + v * lam * x2 * x3 - lam1 * z1 + z2) / (v * lam * x2)
    assert abs(rhs - psi_d) <= 1e-6 * (1.0 + abs(psi_d))


def test_law_terms_match_the_definition():
    cfg = _config('backstepping')
    t = PaperBackstepping.terms(3.0, -4.0, 0.2, 0.001, V, cfg)
    s_dot = V * math.cos(0.2) - cfg.k_s * 3.0
    assert t['s_dot'] == s_dot
    assert t['z1'] == 25.0
    assert abs(t['z2'] - (3.0 * s_dot - V * 3.0 * math.cos(0.2) + V * 4.0 * math.sin(0.2)
                          + 0.25)) < 1e-12


# --- zero error: feed-forward ----------------------------------------------------------

@pytest.mark.parametrize('law', ['backstepping', 'backstepping_tuned', 'lsp'])
@pytest.mark.parametrize('method', ['solve', 'filter'])
def test_zero_error_gives_the_curvature_feedforward(law, method):
    tracker = Tracker(_config(law, psi_d_dot_method=method), CIRCLE)
    for k in range(3):  # the UAV flies exactly along the path, the target keeps pace
        x, y, h, c = (float(v) for v in CIRCLE.evaluate(100.0 + V * k * DT))
        cmd = tracker.step(VehicleState(x, y, h, V), k * DT)
    assert abs(cmd.omega - V / RADIUS) <= ATOL_FEEDFORWARD
    assert abs(cmd.omega - c * V) <= ATOL_FEEDFORWARD


@pytest.mark.parametrize('law', ['l1', 'pure_pursuit'])
def test_lookahead_laws_are_exact_on_a_circle(law):
    tracker = Tracker(_config(law), CIRCLE)
    x, y, h, _ = (float(v) for v in CIRCLE.evaluate(100.0))
    cmd = tracker.step(VehicleState(x, y, h, V), 0.0)
    assert abs(cmd.omega - V / RADIUS) < 1e-6


# --- convergence -----------------------------------------------------------------------

STARTS_LINE = [(0.0, 50.0, 0.0), (0.0, -50.0, 0.5 * math.pi), (0.0, 50.0, -0.5 * math.pi),
               (0.0, 30.0, 0.5 * math.pi)]
STARTS_CIRCLE = [(RADIUS + 50.0, 0.0, 0.5 * math.pi), (RADIUS - 50.0, 0.0, math.pi),
                 (RADIUS + 30.0, 20.0, 0.0)]


def _assert_converged(result, after):
    m = (result.t >= after) & ~result.goal_reached
    assert np.any(m)
    assert np.max(np.abs(result.y_e[m])) < CONVERGED_CROSS_TRACK
    assert np.max(np.abs(result.psi_e[m])) < CONVERGED_HEADING


@pytest.mark.parametrize('law', GOOD_LAWS)
@pytest.mark.parametrize('start', STARTS_LINE + [('circle', s) for s in STARTS_CIRCLE])
def test_convergence_from_50_m_and_90_deg(law, start):
    path, start = (CIRCLE, start[1]) if start[0] == 'circle' else (LINE, start)
    result = fly(Tracker(_config(law), path), start, 60.0, dt=DT)
    assert np.all(np.abs(result.omega) <= OMEGA_MAX)
    _assert_converged(result, after=40.0)


@pytest.mark.parametrize('start', STARTS_LINE[:3] + [('circle', STARTS_CIRCLE[0])])
def test_paper_law_converges_slowly_where_it_converges(start):
    """The completed paper law (exact solve): the slow mode leaves metres after 40 s."""
    path, start = (CIRCLE, start[1]) if start[0] == 'circle' else (LINE, start)
    result = fly(Tracker(_config('backstepping'), path), start, 70.0, dt=DT)
    d = np.hypot(result.x_e, result.y_e)
    assert d[-1] < 1.0
    assert d[-1] < 0.05 * d[int(10.0 / DT)]


# --- Lyapunov ----------------------------------------------------------------------------

@settings(max_examples=20)
@given(st.floats(-20.0, 20.0), st.floats(-0.3, 0.3))
def test_v2_does_not_increase_while_unsaturated_tuned(offset, heading):
    tracker = Tracker(_config('backstepping_tuned'), LINE)
    result = fly(tracker, (100.0, offset, heading), 20.0, dt=DT)
    ok = ~result.saturated[:-1] & ~result.saturated[1:]
    inc = np.diff(result.v2)[ok]
    assert np.all(inc <= ATOL_LYAPUNOV * (1.0 + result.v2[:-1][ok]))


@settings(max_examples=10)
@given(st.floats(1.0, 3.0), st.sampled_from([-1.0, 1.0]), st.floats(-0.05, 0.05))
def test_v2_of_16_does_not_increase_where_the_derivation_applies(size, sign, heading):
    """
    Paper law, exact solve: V2 = z1^2/4 + z2^2/2 along runs without saturation.

    The derivation needs B = v y_e cos psi_e away from 0, so the runs start off the path
    (|y_e| >= 1 m); then y_e keeps its sign while it decays.

    """
    offset = sign * size
    cfg = _config('backstepping', yaw_rate_limit=5.0, solve_epsilon=1e-6)
    result = fly(Tracker(cfg, CIRCLE), (RADIUS + offset, 0.0, 0.5 * math.pi + heading),
                      10.0, dt=DT)
    ok = ~result.saturated[:-1] & ~result.saturated[1:]
    v2 = result.v2
    rel = np.diff(v2)[ok] / (1e-12 + v2[:-1][ok])
    assert np.all(rel <= ATOL_LYAPUNOV)
    assert v2[-1] <= v2[0] + 1e-9


# --- limits, bad input, polyline ---------------------------------------------------------

@settings(max_examples=25)
@given(st.sampled_from(LAWS), st.floats(-60.0, 60.0), st.floats(-math.pi, math.pi))
def test_saturation_is_respected_and_commands_are_finite(law, offset, heading):
    tracker = Tracker(_config(law), CIRCLE)
    result = fly(tracker, (RADIUS + offset, 0.0, heading), 6.0, dt=DT)
    assert np.all(np.isfinite(result.omega_raw))
    assert np.all(np.abs(result.omega) <= OMEGA_MAX)
    assert np.array_equal(result.saturated, np.abs(result.omega_raw) > OMEGA_MAX)


@pytest.mark.parametrize('name, value', [('lambda1', -1.0), ('lambda2', 0.0),
                                         ('yaw_rate_limit', 0.0), ('lsp_theta_a', 2.0),
                                         ('l1_distance', math.nan), ('k_s', 100.0)])
def test_bad_gains_are_refused_naming_the_gain(name, value):
    with pytest.raises(ValueError, match=name):
        TrackerConfig(**{name: value})


def test_the_frame_must_be_named():
    with pytest.raises(ValueError, match="frame_id=''"):
        TrackerConfig(frame_id='')
    assert TrackerConfig().frame_id == 'map'


def test_unknown_law_is_refused():
    with pytest.raises(ValueError, match='law'):
        TrackerConfig(law='mpc')
    with pytest.raises(ValueError, match='psi_d_dot_method'):
        TrackerConfig(psi_d_dot_method='guess')
    with pytest.raises(ValueError, match='no path'):
        Tracker(TrackerConfig()).step(VehicleState(0.0, 0.0, 0.0, V), 0.0)


@pytest.mark.parametrize('law', ['backstepping_tuned', 'lsp', 'l1'])
def test_polyline_path_gives_nearly_the_exact_result(law):
    curve = CircleCurve(radius=RADIUS, phase=-0.5, turns=1.0)
    s = np.linspace(0.0, curve.length, int(curve.length) + 1)
    x, y, h, _ = curve.evaluate(s)
    poly = PolylinePath(np.column_stack([x, y, h]))
    exact = ExactPath(curve)
    start = (RADIUS + 30.0, 0.0, 0.5 * math.pi)
    r_exact = fly(Tracker(_config(law), exact), start, 30.0, dt=DT)
    r_poly = fly(Tracker(_config(law), poly), start, 30.0, dt=DT)
    assert np.max(np.abs(r_exact.y_e - r_poly.y_e)) < POLYLINE_VS_EXACT


# --- join and end ------------------------------------------------------------------------

@pytest.mark.parametrize('law', LAWS)
def test_join_of_the_same_geometry_mid_flight_does_not_jump(law):
    tracker = Tracker(_config(law), CIRCLE)
    result = fly(tracker, (RADIUS + 20.0, 0.0, 0.5 * math.pi + 0.2), 5.0, dt=DT)
    state = VehicleState(float(result.x[-1]), float(result.y[-1]), float(result.psi[-1]), V)
    t = float(result.t[-1]) + DT
    # the replanned path: the same circle, starting 50 m behind the virtual target
    s0 = float(result.s[-1]) - 50.0
    before = tracker.step(state, t).omega
    tracker.set_path(ExactPath(CircleCurve(radius=RADIUS, phase=-0.5 + s0 / RADIUS,
                                           turns=1.5)), state)
    after = tracker.step(state, t).omega
    assert abs(after - before) < 0.02


@pytest.mark.parametrize('law', LAWS)
def test_end_of_path_reports_the_goal_and_holds_the_final_heading(law):
    path = ExactPath(LineCurve((0.0, 0.0), 0.3, 500.0))
    tracker = Tracker(_config(law), path)
    result = fly(tracker, (0.0, 10.0, 0.3), 20.0, dt=DT)
    assert result.goal_reached[-1]
    first = int(np.argmax(result.goal_reached))
    assert abs(result.t[first] * V - 500.0) < 30.0
    assert np.all(np.abs(result.psi[-50:] - 0.3) < 0.01)
