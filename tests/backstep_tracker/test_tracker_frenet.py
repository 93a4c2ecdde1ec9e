"""Serret-Frenet error model (9), (10) corrected, (11) against finite differences."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from tracker_tolerances import ATOL_POSITION, RTOL_FINITE_DIFFERENCE

from backstep_tracker.frenet import error_rates, frenet_errors, paper_heading_to_rep103, wrap_angle
from backstep_tracker.reference import CircleCurve, ExactPath, LemniscateCurve, LineCurve

H = 1e-3  # [s] central-difference step


def _flight(path, start, v, s0):
    """Dense flight with a varying yaw rate, sideslip rate and virtual-target speed."""

    def omega(t):
        return 0.2 * math.sin(0.3 * t)

    def beta_dot(t):
        return 0.02 * math.cos(0.7 * t)

    def s_dot(t):
        return 0.8 * v + 5.0 * math.cos(t)

    def rhs(t, z):
        return [v * math.cos(z[2]), v * math.sin(z[2]), omega(t) + beta_dot(t), s_dot(t)]

    sol = solve_ivp(rhs, (0.0, 12.0), [*start, s0], rtol=1e-12, atol=1e-10, dense_output=True)
    return sol.sol, omega, beta_dot, s_dot


@pytest.mark.parametrize('curve, start, s0', [
    (LineCurve((0.0, 0.0), 0.3, 3000.0), (10.0, 40.0, 1.0), 0.0),
    (CircleCurve(radius=400.0, turns=1.0), (380.0, -30.0, 2.0), 0.0),
    (LemniscateCurve(a=800.0), (30.0, -20.0, 0.2), 20.0),
])
def test_error_model_matches_finite_differences(curve, start, s0):
    path = ExactPath(curve)
    v = 50.0
    sol, omega, beta_dot, s_dot = _flight(path, start, v, s0)
    worst = 0.0
    for t in np.linspace(0.5, 11.5, 23):
        errs = []
        for tt in (t - H, t + H):
            x, y, psi, s = sol(tt)
            errs.append(np.array(frenet_errors((x, y), psi, path, s)[:3], dtype=float))
        fd = (errs[1] - errs[0]) / (2.0 * H)
        fd[2] = float(wrap_angle(errs[1][2] - errs[0][2])) / (2.0 * H)
        x, y, psi, s = sol(t)
        x_e, y_e, psi_e, c = frenet_errors((x, y), psi, path, s)
        model = np.array(error_rates(x_e, y_e, psi_e, c, s_dot(t), v, omega(t), beta_dot(t)))
        worst = max(worst, float(np.max(np.abs(model - fd) / (1.0 + np.abs(model)))))
    assert worst < RTOL_FINITE_DIFFERENCE


def test_printed_10_is_wrong_and_corrected_10_is_right():
    """ERRATA (10): the printed form counts -v sin(psi_d) twice; it fails the check."""
    path = ExactPath(CircleCurve(radius=400.0))
    v = 50.0
    sol, omega, beta_dot, s_dot = _flight(path, (380.0, -30.0, 2.0), v, 0.0)
    t = 3.0
    ys = [frenet_errors(sol(tt)[:2], sol(tt)[2], path, sol(tt)[3])[1] for tt in (t - H, t + H)]
    fd = (ys[1] - ys[0]) / (2.0 * H)
    x, y, psi, s = sol(t)
    x_e, y_e, psi_e, c = frenet_errors((x, y), psi, path, s)
    psi_d = 0.3 * psi_e  # any psi_d: (8) makes sin psi_d + lam (psi_e - psi_d) = sin psi_e
    printed = x_e * c * s_dot(t) - v * math.sin(psi_d) - v * math.sin(psi_e)
    assert abs(error_rates(x_e, y_e, psi_e, c, s_dot(t), v, 0.0)[1] - fd) < 1e-4 * abs(fd) + 1e-6
    assert abs(printed - fd) > 1.0


def test_error_signs_follow_rep103():
    path = ExactPath(LineCurve((0.0, 0.0), 0.0, 100.0))  # along +x
    x_e, y_e, psi_e, c = frenet_errors((40.0, 5.0), 0.1, path, 50.0)
    assert (x_e, y_e) == (10.0, 5.0)           # target ahead, UAV left of the path
    assert abs(psi_e + 0.1) <= ATOL_POSITION    # psi_e = psi_path - psi
    assert c == 0.0


def test_paper_heading_conversion():
    # gamma from the eta (north) axis towards xi (east): gamma = 0 is north = psi pi/2
    assert abs(paper_heading_to_rep103(0.0) - 0.5 * math.pi) <= ATOL_POSITION
    assert abs(paper_heading_to_rep103(0.5 * math.pi)) <= ATOL_POSITION
    g = 0.7
    psi = paper_heading_to_rep103(g)
    assert abs(math.sin(g) - math.cos(psi)) <= ATOL_POSITION
    assert abs(math.cos(g) - math.sin(psi)) <= ATOL_POSITION


def test_vectorized_errors_equal_the_errors_computed_one_by_one_from_the_geometry():
    # many UAVs at once (the evaluation's and the plots' path) against an independent
    # computation per row: the target point and tangent from a central difference of the
    # path's own positions, the errors by projection on that tangent and its left normal
    path = ExactPath(LemniscateCurve(a=300.0))
    rng = np.random.default_rng(5)
    n = 40
    s = rng.uniform(10.0, path.length - 10.0, n)
    xy = np.column_stack([rng.uniform(-350, 350, n), rng.uniform(-200, 200, n)])
    psi = rng.uniform(-3 * math.pi, 3 * math.pi, n)
    x_e, y_e, psi_e, c = frenet_errors(xy, psi, path, s)
    assert x_e.shape == y_e.shape == psi_e.shape == c.shape == (n,)
    h = 1e-4
    for k in range(n):
        pa = np.array(path.evaluate(float(s[k] - h))[:2], dtype=float)
        pb = np.array(path.evaluate(float(s[k] + h))[:2], dtype=float)
        p0 = np.array(path.evaluate(float(s[k]))[:2], dtype=float)
        t = (pb - pa) / np.linalg.norm(pb - pa)
        d = p0 - xy[k]
        assert x_e[k] == pytest.approx(d @ t, abs=1e-6)
        assert y_e[k] == pytest.approx(d[0] * t[1] - d[1] * t[0], abs=1e-6)
        want = math.remainder(math.atan2(t[1], t[0]) - psi[k], 2 * math.pi)
        assert abs(math.remainder(psi_e[k] - want, 2 * math.pi)) < 1e-6
        assert -math.pi <= psi_e[k] < math.pi
        one = frenet_errors((float(xy[k, 0]), float(xy[k, 1])), float(psi[k]), path, float(s[k]))
        assert np.allclose([x_e[k], y_e[k], psi_e[k], c[k]], one, rtol=0, atol=1e-12)


@pytest.mark.parametrize('angle, wrapped', [(2.5 * math.pi, 0.5 * math.pi),
                                            (-1.5 * math.pi, 0.5 * math.pi),
                                            (7.0, 7.0 - 2 * math.pi), (-4.0, 2 * math.pi - 4.0),
                                            (math.pi, -math.pi), (0.25, 0.25)])
def test_wrap_angle_far_outside_the_interval(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped, abs=1e-12)
    arr = wrap_angle(np.array([angle, angle + 4 * math.pi]))
    np.testing.assert_allclose(arr, [wrapped, wrapped], rtol=0, atol=1e-12)


def test_error_rates_default_sideslip_rate_is_zero():
    args = (3.0, -2.0, 0.4, 0.01, 45.0, 50.0, 0.3)
    dx, dy, dpsi = error_rates(*args)
    assert dpsi == pytest.approx(0.01 * 45.0 - 0.3, abs=1e-15)     # c s' - omega
    assert (dx, dy, dpsi) == error_rates(*args, beta_dot=0.0)
    assert error_rates(*args, beta_dot=0.05)[2] == pytest.approx(dpsi - 0.05, abs=1e-15)


def test_one_uav_at_one_arc_length_gets_python_floats():
    # the tracker's step (one position, one course, one arc length) takes the scalar path and
    # gets plain floats back (the node copies them into messages and JSON without conversion)
    path = ExactPath(CircleCurve((0.0, 0.0), 300.0))
    out = frenet_errors((310.0, 20.0), 1.4, path, 35.0)
    assert [type(v) for v in out] == [float, float, float, float]
    geo = frenet_errors(np.array([[310.0, 20.0]]), np.array([1.4]), path, np.array([35.0]))
    np.testing.assert_allclose(out, [g[0] for g in geo], rtol=0, atol=1e-12)


@pytest.mark.parametrize('form', ['one position, many arc lengths',
                                  'two positions, one course, one arc length',
                                  'one position, many courses and arc lengths'])
def test_broadcast_forms_equal_the_scalar_calls(form):
    # every documented mix of scalar and array arguments broadcasts, row by row, to the scalar
    # call (the scalar fast path must not capture a call that has an array in it)
    path = ExactPath(LemniscateCurve(a=300.0))
    if form == 'one position, many arc lengths':
        xy, psi, s = np.array([40.0, -15.0]), 0.3, np.array([20.0, 250.0, 700.0])
        rows = [((40.0, -15.0), 0.3, float(v)) for v in s]
    elif form == 'two positions, one course, one arc length':
        xy, psi, s = np.array([[40.0, -15.0], [-120.0, 60.0]]), 0.3, 250.0
        rows = [((float(p[0]), float(p[1])), 0.3, 250.0) for p in xy]
    else:
        xy, psi, s = [40.0, -15.0], np.array([0.3, -2.0]), np.array([20.0, 700.0])
        rows = [((40.0, -15.0), float(p), float(v)) for p, v in zip(psi, s, strict=True)]
    got = [np.broadcast_to(v, (len(rows),)) for v in frenet_errors(xy, psi, path, s)]
    for k, (q, p, v) in enumerate(rows):
        one = frenet_errors(q, p, path, v)
        np.testing.assert_allclose([g[k] for g in got], one, rtol=0, atol=1e-12)


def test_single_precision_input_is_computed_in_double():
    # float32 positions and courses (a logged or GPU-side array) are converted, not computed in
    # float32: the errors equal those of the same values given as float64
    path = ExactPath(LemniscateCurve(a=300.0))
    xy32 = np.array([[310.3, 20.7], [-120.1, 60.2]], dtype=np.float32)
    for psi32 in (np.float32(1.4), np.array([1.4, -2.1], dtype=np.float32)):
        got = frenet_errors(xy32, psi32, path, 35.0)
        want = frenet_errors(xy32.astype(float), np.asarray(psi32, dtype=float), path, 35.0)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_allclose(g, w, rtol=0, atol=1e-12)
    g32 = np.float32(0.7)
    assert paper_heading_to_rep103(g32) == pytest.approx(0.5 * math.pi - float(g32), abs=1e-15)
