"""
PH quintics (issue 17, mutation testing): properties against computations written here.

Every expected value comes from this file, never from ph_planner.quintic's helpers: the curve
from the hodograph integrated in power form (numpy.polynomial on complex coefficients), the
arc length from Gauss-Legendre quadrature of |w(t)|^2 (exact: a quartic), tangent and
curvature from finite differences of the evaluated curve, the turning from a dense unwrapped
heading, roots of hand-made polynomials from their factors.
"""

import cmath
import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.integrate import quad

from ph_planner import poly
from ph_planner.quintic import (
    PHQuintic,
    candidates,
    parameter_at,
    ph_hermite,
    select_interpolant,
)
from ph_planner.quintic_batch import (
    PHBatch,
    batch_bending_energy,
    batch_max_abs_curvature,
    batch_total_turning,
    batch_turning,
    ph_hermite_batch,
)

P = np.polynomial.polynomial
GL_X, GL_W = np.polynomial.legendre.leggauss(8)   # exact for the quartic sigma(t)

# parts below 1e-6 become exact zeros (a part of 1e-30 or a subnormal next to O(1) ones is
# test_max_curvature_with_a_tiny_imaginary_part's case, kept out of the generic properties)
_part = st.floats(-4.0, 4.0).map(lambda x: 0.0 if abs(x) < 1e-6 else x)
cplx = st.builds(complex, _part, _part)


# ---- independent constructions ---------------------------------------------------------------

def _w_power(w0, w1, w2):
    """Power coefficients (low first) of w(t) = w0 (1-t)^2 + 2 w1 (1-t) t + w2 t^2."""
    return np.array([w0, 2 * (w1 - w0), w0 - 2 * w1 + w2], dtype=complex)


def _curve_power(p0, w0, w1, w2):
    """Power coefficients of r(t) = p0 + integral of w(t)^2 (complex)."""
    a = _w_power(w0, w1, w2)
    r = np.zeros(6, dtype=complex)
    sq = P.polyint(P.polymul(a, a))                 # polymul trims trailing zeros
    r[:sq.size] = sq
    r[0] += p0
    return r


def _control_points(p0, w0, w1, w2):
    """Bézier control points from the power form: b_j = sum_k C(j,k)/C(5,k) a_k."""
    a = _curve_power(p0, w0, w1, w2)
    b = [sum(math.comb(j, k) / math.comb(5, k) * a[k] for k in range(j + 1)) for j in range(6)]
    return np.array([[z.real, z.imag] for z in b])


def _sigma(w0, w1, w2, t):
    return np.abs(P.polyval(t, _w_power(w0, w1, w2))) ** 2


def _arc_gl(w0, w1, w2, t):
    """Integral of sigma from 0 to t by 8-point Gauss-Legendre (exact for a quartic)."""
    t = np.asarray(t, dtype=float)[..., None]
    nodes = 0.5 * t * (GL_X + 1.0)
    return np.sum(0.5 * t * GL_W * _sigma(w0, w1, w2, nodes), axis=-1)


def _de_casteljau(cp, t):
    pts = np.array(cp, dtype=float)
    while len(pts) > 1:
        pts = (1 - t) * pts[:-1] + t * pts[1:]
    return pts[0]


def _fd_curvature(curve, t, h=1e-5):
    p_m, p_0, p_p = curve.point(t - h), curve.point(t), curve.point(t + h)
    d1 = (p_p - p_m) / (2 * h)
    d2 = (p_p - 2 * p_0 + p_m) / h ** 2
    return (d1[0] * d2[1] - d1[1] * d2[0]) / np.hypot(*d1) ** 3


def _dense_kappa(w0, w1, w2, n=20001):
    """|kappa| on a dense grid from the curve's power form (first and second derivatives)."""
    r = _curve_power(0.0, w0, w1, w2)
    t = np.linspace(0.0, 1.0, n)
    d1, d2 = P.polyval(t, P.polyder(r)), P.polyval(t, P.polyder(r, 2))
    return t, (d1.conjugate() * d2).imag / np.abs(d1) ** 3


def _dense_turning(w0, w1, w2, n=20001):
    """(signed, absolute) turning from the unwrapped direction of r'(t) on a dense grid."""
    r = _curve_power(0.0, w0, w1, w2)
    h = P.polyval(np.linspace(0.0, 1.0, n), P.polyder(r))
    dth = np.diff(np.unwrap(np.angle(h)))
    return float(np.sum(dth)), float(np.sum(np.abs(dth)))


def _energy_quad(w0, w1, w2):
    """Bending energy: adaptive quadrature of kappa^2 |r'| from the power form."""
    r = _curve_power(0.0, w0, w1, w2)
    r1, r2 = P.polyder(r), P.polyder(r, 2)

    def f(tt):
        d1, d2 = P.polyval(tt, r1), P.polyval(tt, r2)
        return float(((d1.conjugate() * d2).imag) ** 2 / abs(d1) ** 5)

    return quad(f, 0.0, 1.0, epsabs=0.0, epsrel=1e-12, limit=200)[0]


def _random_w(rng, m):
    return [rng.normal(size=m) + 1j * rng.normal(size=m) for _ in range(3)]


# ---- construction from control points --------------------------------------------------------

@settings(max_examples=60)
@given(cplx, cplx, cplx, cplx)
def test_from_control_points_recovers_any_ph_quintic(p0, w0, w1, w2):
    if abs(w0) < 0.5 * (abs(w1) + abs(w2)) + 0.1:     # w1 = 5 (P2 - P1) / w0: keep it
        w0 = w0 + abs(w1) + abs(w2) + 0.5             # well conditioned
    p0 = 100.0 * p0 + complex(300.0, -200.0)         # far from the origin
    cp = _control_points(p0, w0, w1, w2)
    c = PHQuintic.from_control_points(cp)
    sign = 1.0 if abs(c.w0 - w0) <= abs(c.w0 + w0) else -1.0    # w and -w: the same curve
    scale = 1.0 + abs(w0) + abs(w1) + abs(w2)
    assert abs(c.p0 - p0) <= 1e-12 * (1 + abs(p0))
    for got, want in ((c.w0, w0), (c.w1, w1), (c.w2, w2)):
        assert abs(got - sign * want) <= 1e-9 * scale
    assert np.allclose(c.control_points, cp, rtol=0, atol=1e-9 * (abs(p0) + scale ** 2))


def _off_by(cp, row, amount):
    bad = cp.copy()
    bad[row, 1] += amount
    return bad


@pytest.mark.parametrize('p0,w,rel', [
    (0j, (0.3 + 0j, 4.0 + 1j, 3.0 - 1j), 'chord'),          # short start tangent: the chord
    (0j, (3.0 + 0j, -4.5 + 3j, 3.0 + 0j), 'tangent'),       # a loop: short chord, the tangent
    (4e4 + 3e4j, (2.0 + 0.5j, 3.0 - 1j, 2.5 + 0j), 'chord'),   # far from the origin
    (0j, (0.01 + 0j, 0.012 + 0.003j, 0.009 - 0.002j), 'chord'),   # a curve of 1e-4 m
])
def test_from_control_points_tolerance_is_relative_to_the_curve_size(p0, w, rel):
    """Accepted within 1e-9 of max(chord, |P1 - P0|), refused beyond, wherever the curve is."""
    cp = _control_points(p0, *w)
    chord = math.hypot(*(cp[5] - cp[0]))
    tangent = math.hypot(*(cp[1] - cp[0]))
    scale = max(chord, tangent)
    assert (chord if rel == 'chord' else tangent) == scale
    assert min(chord, tangent) < 0.5 * scale or abs(p0) > 1e4 or scale < 1e-3
    # (the far curve: 1e-9 of |p0| would accept it; the tiny one: 1e-9 m would)
    for row in (4, 5):
        PHQuintic.from_control_points(_off_by(cp, row, 0.5e-9 * scale))
        with pytest.raises(ValueError, match=r'not a PH quintic \(mismatch [0-9.e-]+ m\)$'):
            PHQuintic.from_control_points(_off_by(cp, row, 3e-9 * scale))


def test_from_control_points_refuses_bad_input_by_name():
    with pytest.raises(ValueError, match=r'finite \(6, 2\) array, got shape \(5, 2\)$'):
        PHQuintic.from_control_points(np.zeros((5, 2)))
    bad = _control_points(0j, 1 + 0j, 1 + 0j, 1 + 0j)
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match=r'got shape \(6, 2\) with non-finite entries$'):
        PHQuintic.from_control_points(bad)
    bad[2, 0] = 1.0
    bad[2, 0] = bad[2, 0]
    flat = np.zeros((6, 2))
    flat[1:] = 1.0
    flat[1] = flat[0] = [3.0, 4.0]                    # P1 == P0 away from the origin
    with pytest.raises(ValueError, match=r'^control_points: P1 == P0, the start tangent is zero$'):
        PHQuintic.from_control_points(flat)


# ---- evaluation -----------------------------------------------------------------------------

@settings(max_examples=60)
@given(cplx, cplx, cplx)
def test_point_tangent_and_speed_against_the_integrated_hodograph(w0, w1, w2):
    if abs(w0) + abs(w2) < 0.1:
        w0 = w0 + 1.0
    p0 = complex(12.0, -7.0)
    c = PHQuintic(p0, w0, w1, w2)
    t = np.array([0.0, 0.17, 0.5, 0.83, 1.0])
    r = P.polyval(t, _curve_power(p0, w0, w1, w2))
    scale = 1.0 + abs(w0) ** 2 + abs(w1) ** 2 + abs(w2) ** 2
    assert np.allclose(c.point(t), np.c_[r.real, r.imag], rtol=0, atol=1e-12 * scale + 1e-12 * 14)
    assert np.allclose(c.point([0.3, 0.6]), [_de_casteljau(c.control_points, 0.3),
                                             _de_casteljau(c.control_points, 0.6)],
                       rtol=0, atol=1e-12 * scale + 1e-11)
    d = P.polyval(t, P.polyder(_curve_power(p0, w0, w1, w2)))
    ok = np.abs(d) > 1e-6 * scale
    ut = c.unit_tangent(t)
    assert ut.shape == (5, 2)
    assert np.allclose(ut[ok], np.c_[(d / np.abs(d)).real, (d / np.abs(d)).imag][ok], atol=1e-9)
    assert np.allclose(c.sigma(t), np.abs(d), rtol=0, atol=1e-12 * scale)
    assert np.allclose(c.arc_length(t), _arc_gl(w0, w1, w2, t), rtol=0, atol=1e-12 * scale)
    assert c.length == pytest.approx(float(_arc_gl(w0, w1, w2, 1.0)), rel=1e-12, abs=1e-14)


def test_unit_tangent_of_one_parameter_is_a_pair():
    c = PHQuintic(0j, 1 + 0.5j, 0.3 - 1j, -0.7 + 0.2j)
    for t in (0.0, 0.4, 1.0):
        h = c.hodograph(t)
        assert c.unit_tangent(t).shape == (2,)
        assert np.allclose(c.unit_tangent(t), h / np.hypot(*h), atol=1e-15)


@settings(max_examples=60)
@given(cplx, cplx, cplx)
def test_curvature_against_finite_differences(w0, w1, w2):
    if abs(w0) < 0.3:
        w0 = w0 + 1.0
    c = PHQuintic(complex(-3.0, 8.0), w0, w1, w2)
    if min(_sigma(w0, w1, w2, np.linspace(0, 1, 11))) < 1e-6:
        w2 = w2 + 0.5j                                 # keep sigma > 0 on the grid
        c = PHQuintic(complex(-3.0, 8.0), w0, w1, w2)
    tt, kd = _dense_kappa(w0, w1, w2, n=11)
    scale = 1.0 + abs(w0) ** 2 + abs(w1) ** 2 + abs(w2) ** 2
    kappa = c.curvature(tt)
    regular = _sigma(w0, w1, w2, tt) > 1e-3 * scale     # rounding grows as 1 / sigma^2
    assert np.allclose(kappa[regular], kd[regular], rtol=1e-9, atol=1e-9)
    for t in (0.2, 0.5, 0.8):
        if float(c.sigma(t)) < 0.05 * scale:
            continue                                   # near a cusp: FD is meaningless
        assert float(c.curvature(t)) == pytest.approx(_fd_curvature(c, t, h=1e-4), rel=1e-4,
                                                      abs=1e-4 * scale)


def test_max_abs_curvature_on_random_curves_against_a_refined_dense_search():
    rng = np.random.default_rng(11)
    ws = _random_w(rng, 60)
    for w0, w1, w2 in zip(*ws, strict=True):
        c = PHQuintic(0j, w0, w1, w2)
        t, k = _dense_kappa(w0, w1, w2)
        kmax, tmax = c.max_abs_curvature()
        i = int(np.argmax(np.abs(k)))
        assert kmax >= abs(k[i]) * (1 - 1e-9)
        assert kmax <= abs(k[i]) * (1 + 1e-3) + 1e-9
        assert abs(float(c.curvature(tmax))) == pytest.approx(kmax, rel=1e-9)


def test_cusp_gives_infinite_max_curvature_at_the_cusp():
    # w(t) = (1 - 2t)(1 + i t) vanishes at t = 1/2: r'(1/2) = 0, a cusp
    c = PHQuintic(5 + 5j, 1 + 0j, 0.5j, -1 - 1j)
    assert _sigma(c.w0, c.w1, c.w2, 0.5) == 0.0
    kmax, tmax = c.max_abs_curvature()
    assert math.isinf(kmax) and tmax == pytest.approx(0.5, abs=1e-4)
    kb = batch_max_abs_curvature([1 + 0j, 2 + 0j], [0.5j, 2 + 0j], [-1 - 1j, 2 + 0j])
    assert math.isinf(kb[0]) and kb[1] == 0.0
    # a large curve with a near-cusp well above the threshold stays finite
    big = PHQuintic(0j, 100 + 0j, 0.5j, -100 + 0j)
    assert math.isfinite(big.max_abs_curvature()[0])
    kb = batch_max_abs_curvature([100 + 0j], [0.5j], [-100 + 0j])
    assert math.isfinite(kb[0])
    assert kb[0] == pytest.approx(big.max_abs_curvature()[0], rel=1e-9)


def _near_cusp(eps, lam):
    """w(t) = lam ((1 - 2t)(1 + i t) + i eps): sigma dips to ~(lam eps)^2 near t = 1/2."""
    a0, a1, a2 = 1 + 1j * eps, -2 + 1j, -2j                # power form of w / lam
    return lam * a0, lam * (a0 + a1 / 2), lam * (a0 + a1 + a2)


@pytest.mark.parametrize('lam', [1e-2, 1.0, 1e2])
def test_the_cusp_decision_is_scale_invariant(lam):
    """A dip of sigma to 2e-12 of the length is a cusp, one to 2e-6 is not, at any size."""
    t = np.linspace(0.0, 1.0, 200001)
    for eps, cusp in ((1e-6, True), (1e-3, False)):
        w = _near_cusp(eps, lam)
        ratio = _sigma(*w, t).min() / float(_arc_gl(*w, 1.0))
        assert (ratio < 1e-11) if cusp else (ratio > 1e-7)
        ks = PHQuintic(0j, *w).max_abs_curvature()[0]
        kb = batch_max_abs_curvature([w[0], 30 + 0j], [w[1], 31 + 0j], [w[2], 29 + 5j])
        assert math.isinf(ks) == cusp and math.isinf(kb[0]) == cusp
        assert math.isfinite(kb[1])          # a large regular curve beside it changes nothing
        if not cusp:
            _, k = _dense_kappa(*w, n=200001)
            assert ks >= float(np.max(np.abs(k))) * (1 - 1e-6)
            assert kb[0] == pytest.approx(ks, rel=1e-6)


@pytest.mark.parametrize('tiny', [1e-30, 7.905741220338743e-241])
def test_max_curvature_with_a_tiny_imaginary_part(tiny):
    """
    w1 = 1 + 1e-30 i is the curve of w1 = 1 to 1e-30; its max |kappa| is 11.6368.

    Found by hypothesis during the mutation work of issue 17: a negligible but nonzero leading
    coefficient of the critical quintic was not trimmed before np.roots (10.4 and 4.0).
    """
    w = (1 + 0j, complex(1.0, tiny), 1j)
    _, k = _dense_kappa(*w, n=400001)
    want = float(np.max(np.abs(k)))
    assert want == pytest.approx(11.636763, rel=1e-6)
    assert PHQuintic(0j, *w).max_abs_curvature()[0] == pytest.approx(want, rel=1e-6)
    assert batch_max_abs_curvature(*([x] for x in w))[0] == pytest.approx(want, rel=1e-6)


def test_ph_cubic_and_straight_segments_in_a_batch():
    """Degree-elevated PH cubics (w linear) and lines lower the critical polynomial's degree."""
    lines = [(1 + 0j, 1 + 0j, 1 + 0j), (2j, 2j, 2j)]
    cubics = [(a, 0.5 * (a + b), b) for a, b in ((1 + 0.3j, 0.8 - 0.6j), (2 + 0j, 1 + 1.5j),
                                                (0.9 - 1.1j, 1.4 + 0.2j))]
    generic = [(1 + 0.2j, -0.4 + 0.9j, 0.6 - 0.8j)]
    rows = lines + cubics + generic
    w0, w1, w2 = (np.array(col) for col in zip(*rows, strict=True))
    kb = batch_max_abs_curvature(w0, w1, w2)
    for i, (a, b, c) in enumerate(rows):
        _, k = _dense_kappa(a, b, c)
        want = float(np.max(np.abs(k)))
        assert kb[i] == pytest.approx(want, rel=1e-3, abs=1e-12)
        assert kb[i] >= want * (1 - 1e-9) - 1e-12
        scalar = PHQuintic(0j, a, b, c).max_abs_curvature()[0]
        assert scalar == pytest.approx(want, rel=1e-3, abs=1e-12)


# ---- the inverse arc-length map -------------------------------------------------------------

@settings(max_examples=60)
@given(cplx, cplx, cplx, st.lists(st.floats(-0.2, 1.2), min_size=1, max_size=6))
def test_parameter_at_inverts_the_quadrature_arc_length(w0, w1, w2, fractions):
    if abs(w0) + abs(w2) < 0.2:
        w0 = w0 + 1.0
    c = PHQuintic(1 + 1j, w0, w1, w2)
    total = float(_arc_gl(w0, w1, w2, 1.0))
    s = np.array(fractions) * total
    t = c.parameter_at(s)
    assert t.shape == s.shape
    assert np.all((t >= 0.0) & (t <= 1.0))
    want = np.clip(s, 0.0, total)
    assert np.allclose(_arc_gl(w0, w1, w2, t), want, rtol=0, atol=1e-11 * total)
    assert float(c.parameter_at(0.0)) == 0.0 and np.shape(c.parameter_at(0.0)) == ()


def test_parameter_at_is_newton_fast_and_handles_several_segments():
    """Quadratic convergence: 6 steps from the chord start reach 1e-12 of the length."""
    rng = np.random.default_rng(5)
    ws = _random_w(rng, 40)
    rows = [PHQuintic(0j, a, b, c) for a, b, c in zip(*ws, strict=True)
            if min(_sigma(a, b, c, np.linspace(0, 1, 201))) > 0.02 * (abs(a) ** 2 + abs(c) ** 2)]
    assert len(rows) >= 10
    coeffs = np.array([c.arc_length_coefficients for c in rows])
    totals = np.array([float(_arc_gl(c.w0, c.w1, c.w2, 1.0)) for c in rows])
    frac = np.array([0.0, 0.1, 0.37, 0.5, 0.71, 0.999, 1.0])
    targets = totals[:, None] * frac[None, :]
    for iterations in (8, 60):
        t = parameter_at(coeffs, targets, iterations=iterations)
        assert t.shape == targets.shape
        for i, c in enumerate(rows):
            got = _arc_gl(c.w0, c.w1, c.w2, t[i])
            assert np.allclose(got, targets[i], rtol=0, atol=1e-12 * totals[i])
    # iterations=0 leaves the chord-proportional start s / length
    t0 = parameter_at(coeffs, targets, iterations=0)
    assert np.allclose(t0, np.broadcast_to(frac, t0.shape), atol=1e-15)


@pytest.mark.parametrize('lam', [1e-3, 1.0, 1e3])
def test_parameter_at_is_accurate_relative_to_the_length_at_any_size(lam):
    """t(s) of the lam-scaled curve (length x lam^2) at lam^2 s is t(s) of the original."""
    rng = np.random.default_rng(8)
    ws = _random_w(rng, 12)
    frac = np.linspace(0.0, 1.0, 21)
    for w in zip(*ws, strict=True):
        w = tuple(lam * x for x in w)
        c = PHQuintic(0j, *w)
        total = float(_arc_gl(*w, 1.0))
        t = c.parameter_at(frac * total)
        assert np.allclose(_arc_gl(*w, t), frac * total, rtol=0, atol=1e-12 * total)


def test_parameter_at_of_a_zero_length_segment_is_zero():
    coeffs = np.array([[0.0] * 6, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]])   # a point, and s(t) = t
    t = parameter_at(coeffs, np.array([[0.0, 0.5], [0.25, 0.5]]))
    assert np.all(np.isfinite(t))
    assert np.array_equal(t[0], [0.0, 0.0])
    assert np.allclose(t[1], [0.25, 0.5], atol=1e-15)
    short = np.array([[0.0, 0.02, 0.04, 0.06, 0.08, 0.1]])          # s(t) = 0.1 t, length < 1
    assert np.allclose(parameter_at(short, np.array([[0.03]]), iterations=1), 0.3, atol=1e-15)


def test_parameter_at_of_a_very_uneven_speed():
    # sigma ranges over 4 orders of magnitude: Newton overshoots and the bracket must hold it
    w0, w1, w2 = 0.01 + 0j, 3 + 0j, 0.01 + 0.01j
    c = PHQuintic(0j, w0, w1, w2)
    total = float(_arc_gl(w0, w1, w2, 1.0))
    s = np.linspace(0.0, total, 41)
    t = c.parameter_at(s)
    assert np.all(np.diff(t) > 0)
    assert np.allclose(_arc_gl(w0, w1, w2, t), s, rtol=0, atol=1e-12 * total)


def test_evaluate_against_independent_arc_length_and_finite_differences():
    c = ph_hermite((10.0, -20.0, 0.4), (310.0, 180.0, 2.2), 200.0, 260.0)
    total = float(_arc_gl(c.w0, c.w1, c.w2, 1.0))
    s = np.array([-5.0, 0.0, 0.2 * total, 0.5 * total, 0.9 * total, total, total + 7.0])
    x, y, hd, k = c.evaluate(s)
    assert x.shape == s.shape
    for i, si in enumerate(np.clip(s, 0.0, total)):
        lo, hi = 0.0, 1.0                              # bisection on the quadrature length
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _arc_gl(c.w0, c.w1, c.w2, mid) < si else (lo, mid)
        t = 0.5 * (lo + hi)
        r = P.polyval(t, _curve_power(c.p0, c.w0, c.w1, c.w2))
        d = P.polyval(t, P.polyder(_curve_power(c.p0, c.w0, c.w1, c.w2)))
        assert x[i] == pytest.approx(r.real, abs=1e-9 * total)
        assert y[i] == pytest.approx(r.imag, abs=1e-9 * total)
        assert hd[i] == pytest.approx(math.atan2(d.imag, d.real), abs=1e-9)
        d2 = P.polyval(t, P.polyder(_curve_power(c.p0, c.w0, c.w1, c.w2), 2))
        assert k[i] == pytest.approx((d.conjugate() * d2).imag / abs(d) ** 3, rel=1e-7)
        if 1e-3 < t < 1 - 1e-3:
            assert k[i] == pytest.approx(_fd_curvature(c, t, h=1e-4), rel=1e-3)


# ---- turning, energy and selection ----------------------------------------------------------

def test_batch_turning_and_energy_against_dense_sampling_and_quadrature():
    rng = np.random.default_rng(17)
    w0, w1, w2 = _random_w(rng, 40)
    signed, absolute = batch_turning(w0, w1, w2)
    total = batch_total_turning(w0, w1, w2)
    energy = batch_bending_energy(w0, w1, w2)
    b = PHBatch(np.zeros(40), w0, w1, w2)
    checked = 0
    for i in range(40):
        sig = _sigma(w0[i], w1[i], w2[i], np.linspace(0, 1, 2001))
        if sig.min() < 1e-2 * sig.max():
            continue                                  # too close to a cusp for the grid
        ds, da = _dense_turning(w0[i], w1[i], w2[i])
        assert signed[i] == pytest.approx(ds, abs=1e-4)
        assert total[i] == signed[i] and b.total_turning[i] == signed[i]
        assert absolute[i] == pytest.approx(da, abs=1e-4)
        assert b.rotation_indices[i] == pytest.approx(da / (2 * math.pi), abs=1e-4)
        c = PHQuintic(0j, w0[i], w1[i], w2[i])
        assert c.total_turning == pytest.approx(ds, abs=1e-4)
        assert c.absolute_turning == pytest.approx(da, abs=1e-4)
        if sig.min() < 0.05 * sig.max():
            continue      # the 48-point rule loses digits there (0.5 % at a ratio of 1 %)
        want = _energy_quad(w0[i], w1[i], w2[i])
        assert energy[i] == pytest.approx(want, rel=1e-8)
        assert c.bending_energy == pytest.approx(want, rel=1e-8)
        checked += 1
    assert checked >= 15
    # a point (w = 0): no regular curve, infinite energy; and a straight line: zero
    e = batch_bending_energy([0j, 1 + 1j], [0j, 1 + 1j], [0j, 1 + 1j])
    assert math.isinf(e[0]) and e[1] == 0.0
    assert math.isinf(PHQuintic(0j, 0j, 0j, 0j).bending_energy)


def test_turning_of_curves_that_cross_the_real_axis_and_inflect():
    # w(t) crosses the real axis (the arg branch changes) and N(t) changes sign (inflection)
    rows = [(1 + 1j, 0.2 - 1.5j, -1 + 0.5j), (-1 + 0.1j, 0.3 - 0.2j, 1 + 0.1j),
            (1 - 0.5j, 1 + 0.5j, 1 - 0.5j), (0.5 + 2j, -2 + 0j, 0.4 - 2j),
            (1 + 0j, 1 + 1j, 1 + 0j)]
    w0, w1, w2 = (np.array(c) for c in zip(*rows, strict=True))
    signed, absolute = batch_turning(w0, w1, w2)
    for i, (a, b, c) in enumerate(rows):
        ds, da = _dense_turning(a, b, c)
        q = PHQuintic(0j, a, b, c)
        assert q.total_turning == pytest.approx(ds, abs=1e-5)
        assert q.absolute_turning == pytest.approx(da, abs=1e-5)
        assert signed[i] == pytest.approx(ds, abs=1e-5)
        assert absolute[i] == pytest.approx(da, abs=1e-5)


def _tie_problems():
    """Hermite data symmetric under a reflection: interpolants come in tied pairs."""
    return [((0.0, 0.0, 0.0), (100.0, 0.0, math.pi), 50.0, 50.0),
            ((0.0, 0.0, math.pi / 2), (0.0, 100.0, math.pi / 2), 400.0, 400.0),
            ((0.0, 0.0, 0.3), (200.0, 0.0, -0.3), 150.0, 150.0),
            ((0.0, 0.0, 0.0), (-100.0, 0.0, 0.0), 300.0, 300.0)]


def _expected_choice(four, by='rotation_index'):
    """Index of the interpolant the rule picks, from dense turning and quadrature energy."""
    e = [_energy_quad(c.w0, c.w1, c.w2) for c in four]
    if by == 'bending_energy':
        return int(np.argmin(e))
    ri = [_dense_turning(c.w0, c.w1, c.w2)[1] / (2 * math.pi) for c in four]
    tied = [i for i in range(4) if ri[i] <= min(ri) + 1e-4]
    return min(tied, key=lambda i: e[i]), len(tied)


def _same_curve(a, b):
    return np.allclose(a.control_points, b.control_points, rtol=0, atol=1e-9 * (1 + b.length))


@pytest.mark.parametrize('start,goal,es,eg', [
    *_tie_problems(),
    ((0.0, 0.0, math.pi / 9), (200.0, 500.0, 17 * math.pi / 18), 300.0, 300.0),
    ((10.0, -20.0, 0.4), (310.0, 180.0, 2.2), 200.0, 260.0),
    ((0.0, 0.0, 2.5), (50.0, 400.0, -2.0), 900.0, 100.0),
])
def test_selection_rules_against_independent_turning_and_energy(start, goal, es, eg):
    p0, p5 = complex(*start[:2]), complex(*goal[:2])
    d0, d1 = es * cmath.exp(1j * start[2]), eg * cmath.exp(1j * goal[2])
    four = candidates(p0, d0, p5, d1)
    want, _ = _expected_choice(four)
    assert _same_curve(select_interpolant(four), four[want])
    assert _same_curve(ph_hermite(start, goal, es, eg), four[want])
    assert _same_curve(select_interpolant([four[2]]), four[2])
    want_e = _expected_choice(four, 'bending_energy')
    assert _same_curve(select_interpolant(four, 'bending_energy'), four[want_e])
    assert _same_curve(ph_hermite(start, goal, es, eg, select='bending_energy'), four[want_e])
    batch = ph_hermite_batch(np.array([start, start]), np.array([goal, goal]), es, eg)
    assert len(batch) == 2
    assert _same_curve(batch[1], four[want])


def test_tie_problems_do_tie():
    ties = 0
    for start, goal, es, eg in _tie_problems():
        p0, p5 = complex(*start[:2]), complex(*goal[:2])
        four = candidates(p0, es * cmath.exp(1j * start[2]), p5, eg * cmath.exp(1j * goal[2]))
        ties += _expected_choice(four)[1] > 1
    assert ties >= 2


def test_batch_selection_over_mixed_problems_matches_the_rule_per_problem():
    probs = [*_tie_problems(),
             ((0.0, 0.0, math.pi / 9), (200.0, 500.0, 17 * math.pi / 18), 300.0, 300.0),
             ((5.0, 5.0, -1.0), (-300.0, 90.0, 1.0), 80.0, 500.0)]
    start = np.array([p[0] for p in probs])
    goal = np.array([p[1] for p in probs])
    es = np.array([p[2] for p in probs])
    eg = np.array([p[3] for p in probs])
    batch = ph_hermite_batch(start, goal, es, eg)
    for i, (s, g, a, b) in enumerate(probs):
        four = candidates(complex(*s[:2]), a * cmath.exp(1j * s[2]), complex(*g[:2]),
                          b * cmath.exp(1j * g[2]))
        want, _ = _expected_choice(four)
        assert _same_curve(batch[i], four[want]), i
        assert batch[i].p0 == complex(*s[:2])


def test_a_tie_in_rotation_index_goes_to_the_least_bending_energy():
    """A curve and its double (w scaled by sqrt 2): one rotation index, a quarter... the energy."""
    base = PHQuintic(0j, 1 + 0.2j, -0.4 + 0.9j, 0.6 - 0.8j)
    double = PHQuintic(0j, *(math.sqrt(2) * w for w in (base.w0, base.w1, base.w2)))
    other = PHQuintic(0j, 1 + 0j, -3 + 0.5j, 1 + 0.3j)          # a loop: a larger index
    e_base, e_double = (_energy_quad(c.w0, c.w1, c.w2) for c in (base, double))
    assert e_double == pytest.approx(0.5 * e_base, rel=1e-9)   # energy scales as 1 / size
    assert _dense_turning(other.w0, other.w1, other.w2)[1] > \
        _dense_turning(base.w0, base.w1, base.w2)[1] + 1.0
    for order in ([base, double, other], [double, base, other], [other, base, double]):
        assert select_interpolant(order) is double
    assert select_interpolant([other, base]) is base
    assert select_interpolant([base, other], 'bending_energy') is base
    # a large loop: the larger rotation index, yet the least energy: the two rules disagree
    big = PHQuintic(0j, *(30.0 * w for w in (other.w0, other.w1, other.w2)))
    assert _energy_quad(big.w0, big.w1, big.w2) < _energy_quad(base.w0, base.w1, base.w2)
    for order in ([base, big], [big, base]):
        assert select_interpolant(order) is base
        assert select_interpolant(order, 'rotation_index') is base
        assert select_interpolant(order, 'bending_energy') is big


def test_select_interpolant_refuses_an_unknown_rule_by_name():
    four = candidates(0j, 100 + 0j, 300 + 0j, 100 + 0j)
    with pytest.raises(ValueError, match=r"select='x' is not one of \('rotation_index', "
                                         r"'bending_energy'\)"):
        select_interpolant(four, 'x')
    with pytest.raises(ValueError, match='select'):
        ph_hermite((0, 0, 0), (300, 0, 0), 100.0, 100.0, select='x')


# ---- Hermite data handling ------------------------------------------------------------------

def test_ph_hermite_accepts_arrays_and_refuses_wrong_shapes_by_name():
    a = ph_hermite(np.array([10.0, 20.0, 0.5]), np.array([[300.0], [-40.0], [1.0]]), 120.0, 90.0)
    b = ph_hermite((10.0, 20.0, 0.5), (300.0, -40.0, 1.0), 120.0, 90.0)
    assert _same_curve(a, b)
    assert a.p0 == complex(10.0, 20.0)
    assert a.end_point == pytest.approx(complex(300.0, -40.0), abs=1e-9)
    with pytest.raises(ValueError, match=r'^start and goal must be \(x, y, heading\) triples, '
                                         r'got \(2,\) and \(3,\)$'):
        ph_hermite((0.0, 0.0), (1.0, 2.0, 3.0), 1.0, 1.0)
    with pytest.raises(ValueError, match=r'start=\(0\.0, 0\.0, 0\.0\), goal=\(1\.0, 2\.0, '
                                         r'inf\), eps=\(1\.0, 1\.0\) must all be finite'):
        ph_hermite((0.0, 0.0, 0.0), (1.0, 2.0, math.inf), 1.0, 1.0)
    with pytest.raises(ValueError, match=r'eps_start=1\.0, eps_goal=0\.0$'):
        ph_hermite((0.0, 0.0, 0.0), (1.0, 2.0, 0.0), 1.0, 0.0)


def test_ph_hermite_batch_validation_and_broadcasting():
    start = np.array([[0.0, 0.0, 0.0], [10.0, 10.0, 1.0]])
    goal = np.array([[300.0, 0.0, 0.0], [10.0, 310.0, 1.0]])
    batch = ph_hermite_batch(start, goal, 100.0, [100.0, 250.0])
    for i in range(2):
        want = ph_hermite(start[i], goal[i], 100.0, [100.0, 250.0][i])
        assert _same_curve(batch[i], want)
        assert np.allclose(batch.control_points[i], _control_points(batch[i].p0, batch[i].w0,
                                                                    batch[i].w1, batch[i].w2),
                           atol=1e-9)
        assert batch.lengths[i] == pytest.approx(float(_arc_gl(batch[i].w0, batch[i].w1,
                                                              batch[i].w2, 1.0)), rel=1e-12)
    one = ph_hermite_batch(start[1], goal[1], 100.0, 250.0)     # a single pose pair, shape (3,)
    assert len(one) == 1 and _same_curve(one[0], batch[1])
    with pytest.raises(ValueError, match=r'start \(2, 3\) and goal \(1, 3\) must have one shape'):
        ph_hermite_batch(start, goal[:1], 1.0, 1.0)
    for name, args in (('start', (np.where(start == 10.0, np.nan, start), goal, 1.0, 1.0)),
                       ('goal', (start, np.where(goal == 300.0, np.inf, goal), 1.0, 1.0)),
                       ('eps_start', (start, goal, [1.0, np.nan], 1.0)),
                       ('eps_goal', (start, goal, 1.0, np.inf))):
        with pytest.raises(ValueError, match=f'^{name} has non-finite entries$'):
            ph_hermite_batch(*args)
    short = ph_hermite_batch(start, goal, 0.5, [0.25, 1.0])    # any eps > 0, also below 1 m
    assert np.allclose(short.control_points[0], ph_hermite(start[0], goal[0], 0.5, 0.25)
                       .control_points, atol=1e-9)
    for es, eg in ((0.0, 1.0), (1.0, [1.0, -1.0]), (1.0, 0.0), ([1.0, -2.0], 1.0)):
        with pytest.raises(ValueError, match=r'^tangent lengths eps_start, eps_goal must be > 0$'):
            ph_hermite_batch(start, goal, es, eg)


def test_batch_holds_read_only_flat_complex_arrays():
    b = PHBatch([[1.0, 2.0]], [[1, 2]], np.array([1j, 2j]), (3.0, 4.0))
    assert len(b) == 2
    for arr in (b.p0, b.w0, b.w1, b.w2):
        assert arr.dtype == complex and arr.shape == (2,) and not arr.flags.writeable
    with pytest.raises(ValueError):
        b.w0[0] = 5.0
    src = np.array([1.0 + 0j, 2.0 + 0j])
    b2 = PHBatch(src, src, src, src)
    src[0] = 99.0                                   # the batch copied its input
    assert b2.p0[0] == 1.0
    q = b[1]
    assert (q.p0, q.w0, q.w1, q.w2) == (2 + 0j, 2 + 0j, 2j, 4 + 0j)
    assert type(q.p0) is complex


# ---- root finders (hand-made polynomials, roots from their factors) -------------------------

def test_real_roots_in_the_open_unit_interval():
    roots = poly.real_roots_01
    # (t - 0.25)(t - 0.5)(t - 2) t : the root at 0 and the one at 2 are outside (0, 1)
    c = P.polyfromroots([0.25, 0.5, 2.0, 0.0])[::-1]
    assert np.allclose(roots(c), [0.25, 0.5], atol=1e-12)
    assert np.allclose(roots(np.r_[0.0, 0.0, c]), [0.25, 0.5], atol=1e-12)   # leading zeros
    assert np.allclose(roots([2.0, -1.0]), [0.5], atol=1e-15)                 # linear
    assert roots([3.0]).size == 0 and roots([0.0, 0.0]).size == 0
    assert roots([]).size == 0                                                # no polynomial
    assert roots(P.polyfromroots([1.0, 0.3])[::-1]).tolist() == pytest.approx([0.3])
    # complex pair 0.5 +- 0.5i: no real root
    assert roots([1.0, -1.0, 0.5]).size == 0


@pytest.mark.parametrize('a,b,c,want', [
    (1.0, -0.75, 0.125, [0.25, 0.5]),          # (t - 1/4)(t - 1/2)
    (-2.0, 1.5, -0.25, [0.25, 0.5]),           # the same, scaled by -2
    (1e-300, -0.75e-300, 0.125e-300, [0.25, 0.5]),   # tiny scale
    (0.0, 2.0, -1.0, [0.5]),                   # linear
    (0.0, -4.0, 1.0, [0.25]),
    (0.0, 1.0, -1.5, []),                     # linear, root 1.5 beyond the end
    (1e-16, 2.0, -1.0, [0.5]),                 # a negligible quadratic term
    (0.0, 1e-16, 1.0, []),                     # constant
    (0.0, 0.0, 0.0, []),
    (1.0, -1.0, 0.0, []),                      # roots 0 and 1: the ends are excluded
    (1.0, 1.0, 0.25, []),                      # double root at -1/2
    (1.0, -1.0, 0.25, [0.5, 0.5]),             # double root at 1/2
    (1.0, 0.0, 1.0, []),                       # complex
    (1.0, 0.5, -0.5, [0.5]),                   # roots 1/2 and -1
    (3.0, -3.6, 0.0, [0.2 * 6.0]),             # roots 0 and 1.2: none inside
    (1.0, -2.5, 1.0, [0.5]),                   # roots 1/2 and 2
    (4.0, 0.0, -1.0, [0.5]),                   # b = 0: roots +-1/2
])
def test_quadratic_roots_01(a, b, c, want):
    want = [w for w in want if 0 < w < 1]
    got = poly.quadratic_roots_01(a, b, c)
    assert got == pytest.approx(sorted(want), abs=1e-12)
    out = [0.0, 1.0]
    assert poly.quadratic_roots_01(a, b, c, out) is out
    assert sorted(out[2:]) == pytest.approx(sorted(want), abs=1e-12)
    br = poly.batch_quadratic_roots_01(np.array([a, a]), np.array([b, b]), np.array([c, c]))
    assert len(br) == 2 and br[0].shape == (2,)
    got_b = sorted(float(r[0]) for r in br if not np.isnan(r[0]))
    assert got_b == pytest.approx(sorted(want), abs=1e-12)


def test_batch_roots_of_quintics_and_of_lower_degree_rows():
    rows = [P.polyfromroots([0.1, 0.35, 0.8, 1.5, -2.0]),            # three inside
            2.5 * P.polyfromroots([0.5, 3.0, 4.0, -1.0, -0.5]),       # one inside
            np.r_[P.polyfromroots([0.6, 0.2]), 0.0, 0.0, 0.0],       # degree 2 (lead 0)
            np.r_[P.polyfromroots([0.3, 0.9, 7.0]), 0.0, 0.0],      # degree 3
            np.zeros(6),                                              # nothing at all
            P.polymul([0.5, -1.0, 1.0], P.polyfromroots([0.7, 5.0, -5.0]))]   # 0.5 +- 0.5i
    want = [[0.1, 0.35, 0.8], [0.5], [0.2, 0.6], [0.3, 0.9], [], [0.7]]
    out = poly.batch_roots_01(np.array(rows))
    assert out.shape == (6, 5)
    for i, w in enumerate(want):
        got = np.sort(out[i][~np.isnan(out[i])])
        assert got == pytest.approx(w, abs=1e-9), i


def test_bernstein_to_monomial_matrix():
    rng = np.random.default_rng(2)
    t = np.linspace(0.0, 1.0, 7)
    for n in (1, 2, 4, 5):
        m = poly.bernstein_to_monomial(n)
        b = rng.normal(size=n + 1)
        bern = sum(math.comb(n, k) * (1 - t) ** (n - k) * t ** k * b[k] for k in range(n + 1))
        assert np.allclose(P.polyval(t, m @ b), bern, atol=1e-12)
    assert np.array_equal(poly.B2M_2, poly.bernstein_to_monomial(2))


def test_polyval_rows_is_horner_per_row():
    power = np.array([[1.0, -2.0, 0.5], [0.0, 3.0, 1.0]])
    t = np.array([[0.0, 0.5, 2.0], [1.0, -1.0, 0.25]])
    want = np.array([[P.polyval(x, power[i]) for x in t[i]] for i in range(2)])
    assert np.allclose(poly.polyval_rows(power, t), want, atol=1e-15)
    assert poly.polyval_rows(power[:, :1], t).tolist() == [[1.0] * 3, [0.0] * 3]


@settings(max_examples=60)
@given(cplx, cplx, cplx)
def test_batch_and_scalar_max_curvature_agree_with_the_dense_search(w0, w1, w2):
    if abs(w0) + abs(w2) < 0.2:
        w0 = w0 + 1.0
    t, k = _dense_kappa(w0, w1, w2, n=4001)
    sig = _sigma(w0, w1, w2, t)
    kb = batch_max_abs_curvature([w0], [w1], [w2])[0]
    ks = PHQuintic(0j, w0, w1, w2).max_abs_curvature()[0]
    if sig.min() < 1e-3 * sig.max():
        return                    # a sharp peak: the roots' rounding shows at 1e-7 there
    dense = float(np.max(np.abs(k)))
    assert kb >= dense * (1 - 1e-9) - 1e-12 and ks >= dense * (1 - 1e-9) - 1e-12
    assert kb == pytest.approx(ks, rel=1e-9)
