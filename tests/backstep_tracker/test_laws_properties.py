"""
The virtual-target laws one evaluation at a time, against forms re-derived here (issue 17).

Every expected value is computed in this file from the paper's equations or from the design
identities they imply, by an independent route: the error kinematics (9), (10) corrected, (11)
written out again, partial derivatives and time derivatives by central differences, the
lambda of (8) by Gauss-Legendre quadrature of its integral, the Lyapunov identities
V2' = -lambda1 z1^2 - lambda2 z2^2 (paper) and V2' = -k x1^2 - v x2 sin psi_d - (lambda2 /
gamma) z2^2 (tuned law, LSP) by differentiating V2 numerically along the error dynamics
driven by the law's own output. Nothing here calls the law's helpers.
"""

import cmath
import math

from hypothesis import example, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from backstep_tracker.config import LAWS, TrackerConfig
from backstep_tracker.laws import (
    L1Guidance,
    LapierreSoetantoPascoal,
    Law,
    LawOutput,
    PaperBackstepping,
    PurePursuit,
    TunedBackstepping,
    VehicleState,
    make_law,
)
from backstep_tracker.reference import CircleCurve, ExactPath, LineCurve
from uav_common.angles import wrap_angle

TAU_NODES, TAU_WEIGHTS = np.polynomial.legendre.leggauss(24)
TAU_NODES, TAU_WEIGHTS = 0.5 * (TAU_NODES + 1.0), 0.5 * TAU_WEIGHTS   # on [0, 1]

x1s = st.floats(-80.0, 80.0)
x2s = st.floats(-80.0, 80.0)
x3s = st.floats(-3.0, 3.0)
curvatures = st.floats(-0.02, 0.02)
speeds = st.floats(5.0, 80.0)
beta_dots = st.floats(-0.3, 0.3)


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


#: [rad] absolute rounding of _wrap: (a + pi) % (2 pi) - pi rounds at the scale of pi (one ulp
#: of pi is 4.4e-16), however small a is; a gain times it is the rounding of a gain z2 term.
WRAP_ROUNDING = 2.0 * math.ulp(math.pi)


def _lam(a, b):
    """(8): lambda = int_0^1 cos(b + tau (a - b)) dtau, by 24-point Gauss-Legendre."""
    return float(np.sum(TAU_WEIGHTS * np.cos(b + TAU_NODES * (a - b))))


def _rates(x1, x2, x3, c, s_dot, v, omega, beta_dot):
    """Error kinematics (9), (10) as corrected in ERRATA, (11)."""
    return (s_dot - x2 * c * s_dot - v * math.cos(x3),
            x1 * c * s_dot - v * math.sin(x3),
            c * s_dot - omega - beta_dot)


def _flow_derivative(f, x, rate, scale):
    """d/dt f(x(t)) along x' = rate, by a central difference with a step of about 1e-6."""
    h = 1e-6 / (1.0 + scale * max(abs(r) for r in rate))
    plus = f(*(xi + h * ri for xi, ri in zip(x, rate, strict=True)))
    minus = f(*(xi - h * ri for xi, ri in zip(x, rate, strict=True)))
    return (plus - minus) / (2.0 * h)


def _state(v, beta_dot=0.0):
    return VehicleState(0.0, 0.0, 0.0, v, beta_dot)


# --- the paper's law (20), completed per ERRATA ---------------------------------------------

@settings(max_examples=100)
@given(x1s, x2s, x3s, curvatures, speeds, st.floats(0.0, 5.0), st.floats(1e-3, 2.0))
def test_paper_terms_are_the_closed_forms(x1, x2, x3, c, v, k, lam1):
    cfg = TrackerConfig(law='backstepping', k_s=k, lambda1=lam1)
    t = PaperBackstepping.terms(x1, x2, x3, c, v, cfg)

    def z2f(a1, a2, a3):   # (14) made explicit, with s_dot substituted (ERRATA)
        return (lam1 - k) * a1 * a1 + lam1 * a2 * a2 - v * a2 * math.sin(a3)

    s_dot = v * math.cos(x3) - k * x1
    z1 = x1 * x1 + x2 * x2
    z2 = z2f(x1, x2, x3)
    x1_dot, x2_dot, _ = _rates(x1, x2, x3, c, s_dot, v, 0.0, 0.0)

    def size(a1, a2):    # magnitude of the terms of z2 (rounding scale, with s_dot expanded)
        return (k + lam1) * a1 * a1 + lam1 * a2 * a2 + v * (abs(a2) + 2.0 * abs(a1)) + 1.0

    # A: derivative of z2 along (x1', x2') with x3 held; z2 is quadratic in (x1, x2), so a
    # central difference of any step is exact up to rounding
    h = 0.5
    plus = z2f(x1 + h * x1_dot, x2 + h * x2_dot, x3)
    minus = z2f(x1 - h * x1_dot, x2 - h * x2_dot, x3)
    a = (plus - minus) / (2.0 * h)
    a_tol = 1e-14 * (size(x1 + h * x1_dot, x2 + h * x2_dot)
                     + size(x1 - h * x1_dot, x2 - h * x2_dot)) / h \
        + 1e-13 * (abs(k - lam1) * abs(x1) + lam1 * abs(x2) + v) * (abs(x1_dot) + abs(x2_dot)
                                                                     + 3.0 * v)
    # B = -dz2/dx3, by a central difference in x3
    hb = 1e-5
    b = -(z2f(x1, x2, x3 + hb) - z2f(x1, x2, x3 - hb)) / (2.0 * hb)
    z_scale = size(x1, x2)
    assert t['s_dot'] == pytest.approx(s_dot, rel=1e-12, abs=1e-9)
    assert t['z1'] == pytest.approx(z1, rel=1e-14, abs=1e-300)
    assert abs(t['z2'] - z2) <= 1e-13 * z_scale
    assert abs(t['psi_d'] - (x3 - z2)) <= 1e-13 * (z_scale + 3.0)
    assert abs(t['A'] - a) <= a_tol
    assert abs(t['B'] - b) <= 1e-10 * z_scale + 1e-9 * v * abs(x2)
    assert abs(t['V2'] - (0.25 * z1 * z1 + 0.5 * z2 * z2)) <= 1e-12 * (z1 * z1 + z_scale ** 2)
    assert set(t) == {'s_dot', 'z1', 'z2', 'psi_d', 'A', 'B', 'V2'}


@settings(max_examples=100)
@given(x1s, x2s, x3s, curvatures, speeds, beta_dots, st.booleans(),
       st.floats(0.0, 5.0), st.floats(1e-3, 2.0), st.floats(0.1, 50.0), st.floats(0.01, 10.0))
def test_paper_solve_is_the_regularized_solution_of_20(x1, x2, x3, c, v, beta_dot, use_beta,
                                                        k, lam1, lam2, eps):
    """U = c s' - beta' - (A + z1 + lambda2 z2) B / (B^2 + eps^2), A and B re-derived."""
    cfg = TrackerConfig(law='backstepping', k_s=k, lambda1=lam1, lambda2=lam2,
                        solve_epsilon=eps, use_beta_dot=use_beta)
    out = PaperBackstepping().command(_state(v, beta_dot), None, 0.0, cfg,
                                      errors=(x1, x2, x3, c))
    bd = beta_dot if use_beta else 0.0
    s_dot = v * math.cos(x3) - k * x1
    z1 = x1 * x1 + x2 * x2
    z2 = (lam1 - k) * x1 * x1 + lam1 * x2 * x2 - v * x2 * math.sin(x3)
    x1_dot, x2_dot, _ = _rates(x1, x2, x3, c, s_dot, v, 0.0, 0.0)
    a = 2.0 * (lam1 - k) * x1 * x1_dot + (2.0 * lam1 * x2 - v * math.sin(x3)) * x2_dot
    b = v * x2 * math.cos(x3)
    residual = a + z1 + lam2 * z2
    u = c * s_dot - bd - residual * b / (b * b + eps * eps)
    z_size = (k + lam1) * x1 * x1 + lam1 * x2 * x2 + v * (abs(x2) + 2.0 * abs(x1)) + 1.0
    r_size = (2.0 * (lam1 + k) * abs(x1) + 2.0 * lam1 * abs(x2) + v) * (3.0 * v + 2.0) \
        + z1 + lam2 * z_size
    tol = 1e-13 * r_size * abs(b) / (b * b + eps * eps) + 1e-12
    assert abs(out.omega - u) <= tol
    assert out.s_dot == pytest.approx(s_dot, rel=1e-12, abs=1e-9)
    d = out.diagnostics
    assert set(d) == {'z1', 'z2', 'psi_d', 'B', 'V2', 'psi_d_dot'}
    # (20) holds with the reported psi_d_dot
    assert abs(out.omega - (c * s_dot - bd - d['psi_d_dot'] + z1 + lam2 * z2)) \
        <= 2.0 * tol + 1e-13 * (z1 + lam2 * z_size)
    assert d['z1'] == pytest.approx(z1, rel=1e-14, abs=1e-300)
    assert abs(d['z2'] - z2) <= 1e-13 * z_size
    assert abs(d['psi_d'] - (x3 - z2)) <= 1e-13 * (z_size + 3.0)
    assert abs(d['B'] - b) <= 1e-13 * (abs(b) + 1.0)
    assert abs(d['V2'] - (0.25 * z1 * z1 + 0.5 * z2 * z2)) <= 1e-12 * (z1 + z_size) ** 2


@settings(max_examples=80)
@given(x1s, st.floats(1.0, 60.0), st.sampled_from([-1.0, 1.0]), st.floats(-1.2, 1.2),
       curvatures, speeds, beta_dots, st.floats(0.0, 5.0), st.floats(1e-3, 2.0),
       st.floats(0.1, 50.0))
def test_paper_solve_makes_v2_decay_as_designed(x1, size, sign, x3, c, v, beta_dot, k, lam1,
                                                lam2):
    """
    Away from B = 0 and with eps -> 0, (21): z1' = 2 (z2 - lambda1 z1), z2' = -z1 - lambda2 z2.

    Both rates are differentiated numerically along the error kinematics flown with the law's
    u and s_dot (and the true sideslip rate, which the law feeds forward). Together they give
    V2' = -lambda1 z1^2 - lambda2 z2^2 for V2 = z1^2/4 + z2^2/2.

    """
    x2 = sign * size
    cfg = TrackerConfig(law='backstepping', k_s=k, lambda1=lam1, lambda2=lam2,
                        solve_epsilon=1e-6, use_beta_dot=True)
    out = PaperBackstepping().command(_state(v, beta_dot), None, 0.0, cfg,
                                      errors=(x1, x2, x3, c))
    rate = _rates(x1, x2, x3, c, out.s_dot, v, out.omega, beta_dot)

    def z1f(a1, a2, a3):
        return a1 * a1 + a2 * a2

    def z2f(a1, a2, a3):
        return (lam1 - k) * a1 * a1 + lam1 * a2 * a2 - v * a2 * math.sin(a3)

    z1, z2 = z1f(x1, x2, x3), z2f(x1, x2, x3)
    scale = (k + lam1) * x1 * x1 + lam1 * x2 * x2 + v * abs(x2) + z1 + 1.0
    z1_dot = _flow_derivative(z1f, (x1, x2, x3), rate, 1.0)
    z2_dot = _flow_derivative(z2f, (x1, x2, x3), rate, 1.0)
    tol = 1e-6 * scale * (1.0 + max(abs(r) for r in rate))
    assert abs(z1_dot - 2.0 * (z2 - lam1 * z1)) <= tol
    assert abs(z2_dot - (-z1 - lam2 * z2)) <= tol


def _paper_filter_reference(samples, cfg):
    """psi_d' of the filter method: backward Euler of tau r' = d(psi_d)/dt - r, per sample."""
    lam1, k = cfg.lambda1, cfg.k_s
    rates, prev, r = [], None, 0.0
    for (x1, x2, x3, _c, v), dt in samples:
        z2 = (lam1 - k) * x1 * x1 + lam1 * x2 * x2 - v * x2 * math.sin(x3)
        if prev is not None and dt > 0.0:
            # psi_d = x3 - z2; x3 is an angle, so its increment is taken the short way round
            d_psi_d = _wrap(x3 - prev[0]) - (z2 - prev[1])
            r = (cfg.filter_tau * r + dt * (d_psi_d / dt)) / (cfg.filter_tau + dt)
        prev = (x3, z2)
        rates.append(r)
    return rates


def test_paper_filter_method_is_a_first_order_filter_of_the_psi_d_rate():
    cfg = TrackerConfig(law='backstepping', psi_d_dot_method='filter', filter_tau=0.3,
                        k_s=0.7, lambda1=0.05, lambda2=4.0)
    v = 40.0
    # (x1, x2, x3, c, v), dt: a first sample, a zero dt, x3 across +-pi, a long step
    samples = [((3.0, -4.0, 0.2, 0.001, v), 0.0), ((2.5, -3.5, 0.25, 0.001, v), 0.02),
               ((2.4, -3.4, 0.3, 0.001, v), 0.0), ((2.0, -3.0, 0.35, 0.002, v), 0.05),
               ((1.0, 2.0, math.pi - 0.01, 0.0, v), 0.02),
               ((1.1, 2.1, -math.pi + 0.02, 0.0, v), 0.02), ((0.5, 1.0, 0.1, -0.003, v), 0.5)]
    law = PaperBackstepping()
    want = _paper_filter_reference(samples, cfg)
    assert want[1] != 0.0 and want[2] == want[1] and want[3] != want[2]
    for ((x1, x2, x3, c, vv), dt), r in zip(samples, want, strict=True):
        out = law.command(_state(vv), None, 0.0, cfg, dt, errors=(x1, x2, x3, c))
        s_dot = vv * math.cos(x3) - cfg.k_s * x1
        z1 = x1 * x1 + x2 * x2
        z2 = (cfg.lambda1 - cfg.k_s) * x1 * x1 + cfg.lambda1 * x2 * x2 - vv * x2 * math.sin(x3)
        assert out.diagnostics['psi_d_dot'] == pytest.approx(r, rel=1e-9, abs=1e-12)
        u = c * s_dot - out.diagnostics['psi_d_dot'] + z1 + cfg.lambda2 * z2
        assert out.omega == pytest.approx(u, rel=1e-12, abs=1e-12)
        assert out.s_dot == pytest.approx(s_dot, rel=1e-12)


def test_paper_filter_rebase_keeps_the_rate_and_reset_forgets_it():
    cfg = TrackerConfig(law='backstepping', psi_d_dot_method='filter', filter_tau=0.1)
    law = PaperBackstepping()
    e0, e1, e2 = (3.0, -4.0, 0.2, 0.0), (2.0, -3.0, 0.4, 0.0), (50.0, 40.0, -1.0, 0.0)
    law.command(_state(50.0), None, 0.0, cfg, 0.02, errors=e0)
    r1 = law.command(_state(50.0), None, 0.0, cfg, 0.02, errors=e1).diagnostics['psi_d_dot']
    assert r1 != 0.0
    law.rebase()          # a new path: no difference across the switch, the estimate stays
    r2 = law.command(_state(50.0), None, 0.0, cfg, 0.02, errors=e2).diagnostics['psi_d_dot']
    assert r2 == r1
    law.reset()           # a new flight: the estimate is forgotten too
    r3 = law.command(_state(50.0), None, 0.0, cfg, 0.02, errors=e1).diagnostics['psi_d_dot']
    assert r3 == 0.0
    # and a zero dt neither updates nor divides
    r4 = law.command(_state(50.0), None, 0.0, cfg, 0.0, errors=e0).diagnostics['psi_d_dot']
    assert r4 == 0.0


def test_paper_filter_without_a_dt_does_not_update():
    """Dt defaults to 0 (the Law interface): a caller that gives none gets no derivative."""
    cfg = TrackerConfig(law='backstepping', psi_d_dot_method='filter')
    law = PaperBackstepping()
    for errors in [(3.0, -4.0, 0.2, 0.0), (2.0, -3.0, 0.4, 0.0), (1.0, -2.0, 0.6, 0.0)]:
        out = law.command(_state(50.0), None, 0.0, cfg, errors=errors)
        assert out.diagnostics['psi_d_dot'] == 0.0


@pytest.mark.parametrize('method', ['solve', 'filter'])
def test_paper_law_on_the_path_gives_the_feedforward_exactly(method):
    cfg = TrackerConfig(law='backstepping', psi_d_dot_method=method)
    out = PaperBackstepping().command(_state(42.0), None, 0.0, cfg, 0.02,
                                      errors=(0.0, 0.0, 0.0, 0.004))
    assert out.omega == 0.004 * 42.0
    assert out.s_dot == 42.0


# --- the tuned law and LSP (psi_d of the position error) ------------------------------------

def _tuned_psi_d(cfg):
    d = cfg.tuned_lookahead
    return lambda y: cmath.atan(y / d) if isinstance(y, complex) else math.atan(y / d)


def _lsp_psi_d(cfg):
    th, kd = cfg.lsp_theta_a, cfg.lsp_k_delta
    return lambda y: th * (cmath.tanh(kd * y) if isinstance(y, complex) else math.tanh(kd * y))


def _slope(f, y):
    """df/dy by the complex step f'(y) = Im f(y + i h) / h: exact to rounding, no cancellation."""
    h = 1e-30
    return f(complex(y, h)).imag / h


BOUNDED = {
    'backstepping_tuned': (TunedBackstepping, _tuned_psi_d, 'tuned_gamma', 'tuned_lambda2'),
    'lsp': (LapierreSoetantoPascoal, _lsp_psi_d, 'lsp_gamma', 'lsp_k2'),
}


def _bounded_config(name, k, gain, gamma, shape, use_beta):
    kw = {'law': name, 'k_s': k, 'use_beta_dot': use_beta}
    if name == 'lsp':
        kw.update(lsp_gamma=gamma, lsp_k2=gain, lsp_theta_a=shape[0], lsp_k_delta=shape[1])
    else:
        kw.update(tuned_gamma=gamma, tuned_lambda2=gain, tuned_lookahead=shape[2])
    return TrackerConfig(**kw)


shapes = st.tuples(st.floats(0.1, 1.5), st.floats(1e-3, 0.1), st.floats(5.0, 500.0))


@settings(max_examples=100)
@given(st.sampled_from(sorted(BOUNDED)), x1s, x2s, x3s, curvatures, speeds, beta_dots,
       st.booleans(), st.floats(0.0, 5.0), st.floats(0.1, 20.0), st.floats(1e-6, 1e-2), shapes)
# a z2 of 1e-6 rad with a gain of 12: the omega difference is the wrap's rounding (found by the
# derandomized examples of a mutation run; 1e-12 relative alone failed it by 1.3 %)
@example('lsp', 0.0, 0.00390625, 0.0, 0.0, 5.0, 0.0, False, 0.0, 12.0, 0.0078125,
         (0.25, 0.001, 5.0))
def test_bounded_laws_are_the_backstepping_design(name, x1, x2, x3, c, v, beta_dot, use_beta,
                                                  k, gain, gamma, shape):
    """Omega = c s' - beta' - psi_d' - gamma v lambda x2 + gain z2, each term re-derived."""
    cls, psi_d_of, _, _ = BOUNDED[name]
    cfg = _bounded_config(name, k, gain, gamma, shape, use_beta)
    out = cls().command(_state(v, beta_dot), None, 0.0, cfg, errors=(x1, x2, x3, c))
    psi_d_f = psi_d_of(cfg)
    bd = beta_dot if use_beta else 0.0
    s_dot = v * math.cos(x3) - k * x1
    _, x2_dot, _ = _rates(x1, x2, x3, c, s_dot, v, 0.0, 0.0)
    psi_d_dot = _slope(psi_d_f, x2) * x2_dot
    psi_d = psi_d_f(x2)
    z2 = _wrap(x3 - psi_d)
    lam = _lam(psi_d + z2, psi_d)
    omega = c * s_dot - bd - psi_d_dot - gamma * v * lam * x2 + gain * z2
    d = out.diagnostics
    assert set(d) == {'z2', 'psi_d', 'psi_d_dot', 'lambda', 'V2'}
    assert out.s_dot == pytest.approx(s_dot, rel=1e-12, abs=1e-9)
    assert d['psi_d'] == pytest.approx(psi_d, rel=1e-12, abs=1e-15)
    assert d['z2'] == pytest.approx(z2, rel=1e-12, abs=1e-12)
    assert d['lambda'] == pytest.approx(lam, rel=1e-12, abs=1e-12)
    x2_dot_size = abs(x1 * c * s_dot) + v
    # rounding: relative to the slope, and to its value on the path (tanh' = 1 - tanh^2 loses
    # the digits of the saturated tanh)
    slope_tol = (1e-12 * abs(_slope(psi_d_f, x2)) + 1e-15 * _slope(psi_d_f, 0.0)) * x2_dot_size
    assert abs(d['psi_d_dot'] - psi_d_dot) <= slope_tol
    size = abs(c * s_dot) + abs(bd) + abs(psi_d_dot) + gamma * v * abs(lam * x2) \
        + gain * abs(z2) + 1e-3
    assert abs(out.omega - omega) <= 1e-12 * size + slope_tol + gain * WRAP_ROUNDING
    v2 = 0.5 * (x1 * x1 + x2 * x2) + 0.5 * z2 * z2 / gamma
    assert d['V2'] == pytest.approx(v2, rel=1e-12)


@settings(max_examples=100)
@given(st.sampled_from(sorted(BOUNDED)), x1s, x2s, x3s, curvatures, speeds, beta_dots,
       st.floats(0.0, 5.0), st.floats(0.1, 20.0), st.floats(1e-5, 1e-2), shapes)
def test_bounded_laws_make_v2_decay_at_the_designed_rate(name, x1, x2, x3, c, v, beta_dot,
                                                         k, gain, gamma, shape):
    """V2' = -k x1^2 - v x2 sin(psi_d) - (gain / gamma) z2^2 along the flown error dynamics."""
    cls, psi_d_of, _, _ = BOUNDED[name]
    cfg = _bounded_config(name, k, gain, gamma, shape, True)
    out = cls().command(_state(v, beta_dot), None, 0.0, cfg, errors=(x1, x2, x3, c))
    psi_d_f = psi_d_of(cfg)
    rate = _rates(x1, x2, x3, c, out.s_dot, v, out.omega, beta_dot)

    def v2f(a1, a2, a3):
        z = _wrap(a3 - psi_d_f(a2))     # continuous but where x3 - psi_d = +-pi
        return 0.5 * (a1 * a1 + a2 * a2) + 0.5 * z * z / gamma

    psi_d = psi_d_f(x2)
    z2 = _wrap(x3 - psi_d)
    want = -k * x1 * x1 - v * x2 * math.sin(psi_d) - gain / gamma * z2 * z2
    got = _flow_derivative(v2f, (x1, x2, x3), rate, 1.0)
    scale = (abs(x1) + abs(x2)) * (abs(rate[0]) + abs(rate[1])) \
        + abs(z2) / gamma * (abs(rate[2]) + abs(rate[1]) + 1.0) + 1.0
    assert abs(got - want) <= 1e-6 * scale
    assert out.diagnostics['V2'] == pytest.approx(v2f(x1, x2, x3), rel=1e-9)


@pytest.mark.parametrize('name', sorted(BOUNDED))
def test_bounded_laws_without_the_cross_term(name):
    """Gamma = 0: V2 is (x1^2 + x2^2)/2 alone and omega has no gamma v lambda x2 term."""
    cls, psi_d_of, _, _ = BOUNDED[name]
    shape = (0.8, 0.02, 100.0)
    cfg = _bounded_config(name, 0.5, 2.0, 0.0, shape, False)
    x1, x2, x3, c, v = 4.0, -30.0, 0.4, 0.003, 45.0
    out = cls().command(_state(v), None, 0.0, cfg, errors=(x1, x2, x3, c))
    psi_d_f = psi_d_of(cfg)
    s_dot = v * math.cos(x3) - 0.5 * x1
    x2_dot = x1 * c * s_dot - v * math.sin(x3)
    psi_d_dot = _slope(psi_d_f, x2) * x2_dot
    z2 = x3 - psi_d_f(x2)
    assert out.diagnostics['V2'] == pytest.approx(0.5 * (x1 * x1 + x2 * x2), rel=1e-14)
    assert out.omega == pytest.approx(c * s_dot - psi_d_dot + 2.0 * z2, rel=1e-13)


@pytest.mark.parametrize('name', sorted(BOUNDED))
@pytest.mark.parametrize('z2', [0.0, 1e-9, -3e-7, 1.5e-6, -1.9e-6, 2.1e-6, 4e-6, 1e-3,
                                -0.3, 1.0, 2.5])
def test_lambda_of_8_is_exact_near_and_away_from_a_equal_b(name, z2):
    """Lambda = (sin a - sin b)/(a - b) of (8), at a = b, across its series branch, and far."""
    cls, psi_d_of, _, _ = BOUNDED[name]
    cfg = _bounded_config(name, 1.0, 3.0, 2e-5, (0.8, 0.01, 150.0), False)
    x2 = 37.0
    psi_d = psi_d_of(cfg)(x2)
    out = cls().command(_state(50.0), None, 0.0, cfg, errors=(1.0, x2, psi_d + z2, 0.0))
    d = out.diagnostics
    assert d['psi_d'] == pytest.approx(psi_d, rel=1e-15)
    assert d['z2'] == pytest.approx(z2, rel=1e-8, abs=1e-15)
    # the quadrature of the integral form, from the law's own z2 and psi_d: exact to rounding
    assert abs(d['lambda'] - _lam(d['psi_d'] + d['z2'], d['psi_d'])) <= 2e-15


# --- shared inputs: state, speed, sideslip rate, errors --------------------------------------

@pytest.mark.parametrize('name', ['x', 'y', 'psi', 'v', 'beta_dot'])
@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_vehicle_state_refuses_non_finite_fields_by_name(name, bad):
    kw = {'x': 1.0, 'y': 2.0, 'psi': 0.5, 'v': 30.0, 'beta_dot': 0.0, name: bad}
    with pytest.raises(ValueError, match=rf'^state\.{name} must be finite, got {bad!r}$'):
        VehicleState(**kw)


def test_vehicle_state_speed_may_be_zero_but_not_negative():
    assert VehicleState(0.0, 0.0, 0.0, 0.0).v == 0.0
    assert VehicleState(0.0, 0.0, 0.0, 5.0).beta_dot == 0.0
    with pytest.raises(ValueError, match=r'^state\.v must be >= 0 \[m/s\], got -1e-09$'):
        VehicleState(0.0, 0.0, 0.0, -1e-9)


def test_law_output_has_its_own_empty_diagnostics():
    a, b = LawOutput(1.0, 2.0), LawOutput(1.0, 2.0)
    assert a.diagnostics == {} and a.diagnostics is not b.diagnostics


@pytest.mark.parametrize('cls', [PaperBackstepping, TunedBackstepping, LapierreSoetantoPascoal,
                                 L1Guidance, PurePursuit])
@pytest.mark.parametrize('v, used', [(0.0, 30.0), (0.99, 30.0), (1.0, 30.0),
                                     (1.0 + 1e-9, 1.0 + 1e-9), (12.0, 12.0)])
def test_laws_use_the_cruise_speed_below_1_m_per_s(cls, v, used):
    """On the path (zero error) every law's virtual-target speed is the speed it used."""
    cfg = TrackerConfig(law=cls.name, cruise_speed=30.0)
    path = ExactPath(LineCurve((0.0, 0.0), 0.0, 1000.0))
    out = cls().command(VehicleState(200.0, 0.0, 0.0, v), path, 200.0, cfg, 0.0,
                        errors=(0.0, 0.0, 0.0, 0.0))
    assert out.s_dot == used
    assert out.omega == 0.0


@pytest.mark.parametrize('cls, method', [(PaperBackstepping, 'solve'),
                                         (PaperBackstepping, 'filter'),
                                         (TunedBackstepping, 'solve'),
                                         (LapierreSoetantoPascoal, 'solve')])
@pytest.mark.parametrize('use', [True, False])
def test_sideslip_rate_is_fed_forward_only_when_enabled(cls, method, use):
    cfg = TrackerConfig(law=cls.name, use_beta_dot=use, psi_d_dot_method=method)
    errors = (3.0, -12.0, 0.3, 0.002)
    base = cls().command(VehicleState(0.0, 0.0, 0.0, 40.0, 0.0), None, 0.0, cfg, 0.0,
                         errors=errors).omega
    with_beta = cls().command(VehicleState(0.0, 0.0, 0.0, 40.0, 0.125), None, 0.0, cfg, 0.0,
                              errors=errors).omega
    assert with_beta - base == pytest.approx(-0.125 if use else 0.0, abs=1e-12)


def _circle_errors(x, y, psi, radius, s):
    """Serret-Frenet errors about an anticlockwise circle at the origin, from its geometry."""
    a = s / radius
    px, py, h = radius * math.cos(a), radius * math.sin(a), a + 0.5 * math.pi
    tx, ty = math.cos(h), math.sin(h)       # tangent; the left normal is (-ty, tx)
    dx, dy = px - x, py - y                 # from the UAV to the target
    # psi_e wrapped as the stack wraps (uav_common.angles: exact inside [-pi, pi)); the paper's
    # law amplifies one rounding of psi_e to ~1e-8 rad/s at the circle's centre
    return dx * tx + dy * ty, -(dx * -ty + dy * tx), wrap_angle(h - psi), 1.0 / radius


@settings(max_examples=60)
@given(st.sampled_from(LAWS), st.floats(-400.0, 400.0), st.floats(-400.0, 400.0),
       st.floats(-7.0, 7.0), st.floats(5.0, 60.0), st.floats(0.0, 1500.0))
def test_laws_compute_the_errors_themselves_when_not_given(name, x, y, psi, v, s):
    radius = 250.0
    path = ExactPath(CircleCurve(radius=radius, turns=1.0))
    cfg = TrackerConfig(law=name)
    state = VehicleState(x, y, psi, v)
    errors = _circle_errors(x, y, psi, radius, s)
    own = make_law(name).command(state, path, s, cfg, 0.0)
    given_ = make_law(name).command(state, path, s, cfg, 0.0, errors=errors)
    assert own.omega == pytest.approx(given_.omega, rel=1e-7, abs=1e-9)
    assert own.s_dot == pytest.approx(given_.s_dot, rel=1e-9, abs=1e-9)
    for key, value in given_.diagnostics.items():
        assert own.diagnostics[key] == pytest.approx(value, rel=1e-7, abs=1e-9), key


# --- the law registry and the base class -------------------------------------------------------

def test_make_law_builds_a_fresh_law_of_each_name():
    classes = {'backstepping': PaperBackstepping, 'backstepping_tuned': TunedBackstepping,
               'lsp': LapierreSoetantoPascoal, 'l1': L1Guidance, 'pure_pursuit': PurePursuit}
    for name, cls in classes.items():
        a, b = make_law(name), make_law(name)
        assert type(a) is cls and a.name == name and a is not b
        assert a.uses_projection == (name in ('l1', 'pure_pursuit'))
    with pytest.raises(ValueError, match=r"^law must be one of \('backstepping', .*got 'mpc'$"):
        make_law('mpc')


def test_the_base_law_has_no_command():
    law = Law()
    assert law.reset() is None and law.rebase() is None
    with pytest.raises(NotImplementedError):
        law.command(_state(30.0), None, 0.0, TrackerConfig())
