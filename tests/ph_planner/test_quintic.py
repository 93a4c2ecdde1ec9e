"""PH quintic Hermite interpolation: closed forms checked against independent computations."""

import cmath
import math

from hypothesis import assume, example, given
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.integrate import quad

from ph_planner.quintic import (
    DegenerateCurveError,
    PHQuintic,
    candidates,
    ph_hermite,
    select_interpolant,
)
from ph_planner.quintic_batch import PHBatch, ph_hermite_batch
from tests.tolerances import RTOL_ALGEBRA, RTOL_HERMITE, RTOL_QUADRATURE

PAPER_START = (0.0, 0.0, math.pi / 9)
PAPER_GOAL = (200.0, 500.0, 17 * math.pi / 18)

coord = st.floats(-500.0, 500.0)
heading = st.floats(-math.pi, math.pi)
eps = st.floats(20.0, 1500.0)


def _pose():
    return st.tuples(coord, coord, heading)


def _chord(a, b):
    return math.hypot(b[0] - a[0], b[1] - a[1])


def _check_hermite(curve, start, goal, es, eg):
    scale = max(_chord(start, goal), es, eg)
    cp = curve.control_points
    assert np.allclose(cp[0], start[:2], rtol=0, atol=RTOL_HERMITE * scale)
    assert np.allclose(cp[5], goal[:2], rtol=0, atol=RTOL_HERMITE * scale)
    assert np.allclose(curve.hodograph(0.0), es * np.array([math.cos(start[2]),
                                                           math.sin(start[2])]),
                       rtol=0, atol=RTOL_HERMITE * scale)
    assert np.allclose(curve.hodograph(1.0), eg * np.array([math.cos(goal[2]), math.sin(goal[2])]),
                       rtol=0, atol=RTOL_HERMITE * scale)


def test_paper_poses_are_interpolated():
    c = ph_hermite(PAPER_START, PAPER_GOAL, 300.0, 300.0)
    _check_hermite(c, PAPER_START, PAPER_GOAL, 300.0, 300.0)


@given(_pose(), _pose(), eps, eps)
@example((0.0, 0.0, 0.0), (100.0, 0.0, math.pi), 50.0, 50.0)   # U-turn: a tie-prone case
def test_every_interpolant_matches_the_hermite_data(start, goal, es, eg):
    assume(_chord(start, goal) > 1.0)
    p0, p5 = complex(*start[:2]), complex(*goal[:2])
    d0, d1 = es * cmath.exp(1j * start[2]), eg * cmath.exp(1j * goal[2])
    for c in candidates(p0, d0, p5, d1):
        _check_hermite(c, start, goal, es, eg)


def test_the_printed_p3_and_b_break_closure_and_the_corrected_ones_do_not():
    """ERRATA 2.2: the printed 1/5 on the first P3 term moves the end point off the goal."""
    c = ph_hermite(PAPER_START, PAPER_GOAL, 300.0, 300.0)
    w0, w1, w2 = c.w0, c.w1, c.w2
    p2 = c.p0 + w0 * w0 / 5 + w0 * w1 / 5
    printed_p3 = p2 + w1 * w1 / 5 + w0 * w2 / 15
    printed_p5 = printed_p3 + w1 * w2 / 5 + w2 * w2 / 5
    assert abs(printed_p5 - complex(*PAPER_GOAL[:2])) > 1.0
    assert abs(c.end_point - complex(*PAPER_GOAL[:2])) < 1e-12 * 600


@given(_pose(), _pose(), eps, eps)
def test_pythagorean_identity_on_a_grid(start, goal, es, eg):
    assume(_chord(start, goal) > 1.0)
    c = ph_hermite(start, goal, es, eg)
    t = np.linspace(0.0, 1.0, 101)
    h = c.hodograph(t)
    sigma = c.sigma(t)
    # sigma from its own Bernstein coefficients (independent of |w|^2 evaluation)
    b = c.sigma_coefficients
    bern = sum(math.comb(4, k) * (1 - t) ** (4 - k) * t ** k * b[k] for k in range(5))
    scale = max(float(np.max(sigma)), 1e-300)
    assert np.allclose(h[:, 0] ** 2 + h[:, 1] ** 2, sigma ** 2, rtol=0,
                       atol=RTOL_ALGEBRA * scale ** 2 * 10)
    assert np.allclose(bern, sigma, rtol=0, atol=RTOL_ALGEBRA * scale * 10)


@pytest.mark.parametrize('es,eg', [(100.0, 100.0), (300.0, 300.0), (50.0, 900.0)])
def test_closed_form_arc_length_matches_adaptive_quadrature(es, eg):
    c = ph_hermite(PAPER_START, PAPER_GOAL, es, eg)

    def speed(t):   # |r'(t)| from the Bézier derivative, not from w
        cp = c.control_points
        d = 5 * np.diff(cp, axis=0)
        v = sum(math.comb(4, k) * (1 - t) ** (4 - k) * t ** k * d[k] for k in range(5))
        return math.hypot(v[0], v[1])

    total, _ = quad(speed, 0.0, 1.0, epsabs=0, epsrel=1e-13, limit=200)
    assert c.length == pytest.approx(total, rel=RTOL_QUADRATURE)
    for t in (0.13, 0.5, 0.87):
        part, _ = quad(speed, 0.0, t, epsabs=0, epsrel=1e-13, limit=200)
        assert float(c.arc_length(t)) == pytest.approx(part, rel=RTOL_QUADRATURE)


def test_curvature_matches_finite_differences_of_the_point():
    c = ph_hermite(PAPER_START, PAPER_GOAL, 250.0, 400.0)
    h = 1e-4
    for t in np.linspace(0.05, 0.95, 19):
        p_m, p_0, p_p = c.point(t - h), c.point(t), c.point(t + h)
        d1 = (p_p - p_m) / (2 * h)
        d2 = (p_p - 2 * p_0 + p_m) / h ** 2
        kappa_fd = (d1[0] * d2[1] - d1[1] * d2[0]) / np.hypot(*d1) ** 3
        assert float(c.curvature(t)) == pytest.approx(kappa_fd, rel=1e-5, abs=1e-9)


def test_heading_matches_the_hodograph_direction():
    c = ph_hermite(PAPER_START, PAPER_GOAL, 250.0, 400.0)
    t = np.linspace(0, 1, 33)
    h = c.hodograph(t)
    assert np.allclose(c.heading(t), np.arctan2(h[:, 1], h[:, 0]), atol=1e-12)
    assert np.allclose(np.hypot(*c.unit_tangent(t).T), 1.0, atol=1e-15)


@given(_pose(), _pose(), eps, eps)
def test_exact_max_curvature_bounds_a_dense_sample_and_is_attained(start, goal, es, eg):
    assume(_chord(start, goal) > 1.0)
    c = ph_hermite(start, goal, es, eg)
    kmax, tmax = c.max_abs_curvature()
    assume(math.isfinite(kmax) and kmax < 1e3)
    t = np.linspace(0.0, 1.0, 4001)
    dense = float(np.max(np.abs(c.curvature(t))))
    assert dense <= kmax * (1 + 1e-9)
    assert abs(float(c.curvature(tmax))) == pytest.approx(kmax, rel=1e-9)
    # and the dense sample comes close (it misses the peak by at most a grid step)
    assert dense >= kmax * (1 - 0.05)


def test_translation_and_rotation_equivariance():
    start, goal = (10.0, -20.0, 0.4), (310.0, 180.0, 2.2)
    c = ph_hermite(start, goal, 200.0, 260.0)
    angle, shift = 0.77, complex(-45.0, 120.0)
    rot = cmath.exp(1j * angle)

    def move(p):
        z = rot * complex(p[0], p[1]) + shift
        return (z.real, z.imag, p[2] + angle)

    c2 = ph_hermite(move(start), move(goal), 200.0, 260.0)
    z = c.control_points[:, 0] + 1j * c.control_points[:, 1]
    z2 = c2.control_points[:, 0] + 1j * c2.control_points[:, 1]
    assert np.allclose(rot * z + shift, z2, rtol=0, atol=1e-9 * 400)
    assert c2.length == pytest.approx(c.length, rel=RTOL_ALGEBRA)
    assert c2.max_abs_curvature()[0] == pytest.approx(c.max_abs_curvature()[0], rel=1e-9)


@given(_pose(), _pose(), eps, eps)
def test_selected_interpolant_has_the_smallest_rotation_index(start, goal, es, eg):
    assume(_chord(start, goal) > 1.0)
    p0, p5 = complex(*start[:2]), complex(*goal[:2])
    d0, d1 = es * cmath.exp(1j * start[2]), eg * cmath.exp(1j * goal[2])
    four = candidates(p0, d0, p5, d1)
    chosen = ph_hermite(start, goal, es, eg)
    assert chosen.rotation_index <= min(c.rotation_index for c in four) + 1e-9


@given(_pose(), _pose(), eps, eps)
@example((0.0, 0.0, 5e-324), (0.0, 2.0, 0.0), 20.0, 20.0)   # subnormal heading: cmath.phase raised
@example((0.0, 0.0, 0.0), (487.96484375, 296.85546875, -0.99999), 406.3515625, 179.203125)
def test_total_turning_matches_the_integral_of_curvature(start, goal, es, eg):
    """The exact (unwrapped-argument) turning against quadrature of kappa * sigma."""
    assume(_chord(start, goal) > 1.0)
    c = ph_hermite(start, goal, es, eg)
    assume(c.max_abs_curvature()[0] < 1.0)
    # exact: the total turning is the heading change modulo 2 pi
    assert math.remainder(c.total_turning - (goal[2] - start[2]), 2 * math.pi) == \
        pytest.approx(0.0, abs=1e-9)
    # and its winding (the multiple of 2 pi) agrees with quadrature of kappa ds; quad is the
    # less accurate side here (curvature peaks), so the tolerance is 1e-5 rad, far below 2 pi
    val, _ = quad(lambda t: float(c.curvature(t) * c.sigma(t)), 0, 1, limit=400,
                  epsabs=1e-11)
    assert c.total_turning == pytest.approx(val, abs=1e-5)
    # |kappa| has a kink where kappa changes sign: split the quadrature there (sign changes
    # found on a dense grid, independently of the implementation's roots; without the split
    # quad missed 2e-4 rad on the example above)
    tt = np.linspace(0.0, 1.0, 20001)
    kinks = tt[1:][np.diff(np.sign(c.curvature(tt))) != 0]
    absolute, _ = quad(lambda t: float(abs(c.curvature(t)) * c.sigma(t)), 0, 1, limit=400,
                       epsabs=1e-11, points=kinks[:50] if kinks.size else None)
    assert c.absolute_turning == pytest.approx(absolute, abs=1e-5)
    assert c.rotation_index == pytest.approx(absolute / (2 * math.pi), abs=1e-5)


def test_batch_agrees_with_the_scalar_implementation():
    rng = np.random.default_rng(3)
    m = 300
    start = np.c_[rng.uniform(-300, 300, (m, 2)), rng.uniform(-np.pi, np.pi, m)]
    goal = np.c_[rng.uniform(-300, 300, (m, 2)), rng.uniform(-np.pi, np.pi, m)]
    es, eg = rng.uniform(50, 800, m), rng.uniform(50, 800, m)
    batch = ph_hermite_batch(start, goal, es, eg)
    assert isinstance(batch, PHBatch) and len(batch) == m
    kb = batch.max_abs_curvature()
    for i in range(m):
        c = ph_hermite(start[i], goal[i], es[i], eg[i])
        b = batch[i]
        assert b.rotation_index == pytest.approx(c.rotation_index, abs=1e-9)
        assert batch.rotation_indices[i] == pytest.approx(c.rotation_index, abs=1e-9)
        assert batch.lengths[i] == pytest.approx(c.length, rel=RTOL_ALGEBRA)
        assert kb[i] == pytest.approx(c.max_abs_curvature()[0], rel=1e-9)
        assert np.allclose(batch.control_points[i], c.control_points, atol=1e-9 * 1000)


def test_inverse_arc_length_map_is_accurate_to_1e_9_relative():
    c = ph_hermite(PAPER_START, PAPER_GOAL, 150.0, 700.0)
    s = np.linspace(0.0, c.length, 997)
    t = c.parameter_at(s)
    assert np.all(np.diff(t) > 0)
    assert np.allclose(c.arc_length(t), s, rtol=0, atol=1e-9 * c.length)
    assert float(c.parameter_at(0.0)) == 0.0
    assert float(c.parameter_at(c.length)) == pytest.approx(1.0, abs=1e-12)


def test_bending_energy_against_adaptive_quadrature():
    c = ph_hermite(PAPER_START, PAPER_GOAL, 250.0, 400.0)
    val, _ = quad(lambda t: float(c.curvature(t) ** 2 * c.sigma(t)), 0, 1, epsrel=1e-13,
                  limit=200)
    assert c.bending_energy == pytest.approx(val, rel=1e-10)


def test_selection_by_bending_energy_is_an_option():
    four = candidates(0j, 300 * cmath.exp(1j * math.pi / 9), 200 + 500j,
                      300 * cmath.exp(1j * 17 * math.pi / 18))
    by_energy = select_interpolant(four, 'bending_energy')
    assert by_energy.bending_energy == min(c.bending_energy for c in four)
    with pytest.raises(ValueError, match='select'):
        select_interpolant(four, 'prettiest')


def test_straight_line_data_give_the_straight_line():
    """Data on a line, d0 = d1 = p5 - p0: w1 = -3/2 + 5/2 = 1, so r(t) = t exactly."""
    c = ph_hermite((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 1.0, 1.0)
    assert c.w1 == pytest.approx(1.0, abs=1e-15)
    t = np.linspace(0, 1, 11)
    assert np.allclose(c.point(t), np.c_[t, np.zeros_like(t)], atol=1e-15)
    assert c.max_abs_curvature()[0] == pytest.approx(0.0, abs=1e-12)
    assert c.length == pytest.approx(1.0, rel=1e-15)


@pytest.mark.parametrize('a,b', [(1.0 + 0.3j, 0.8 - 0.6j), (2.0 + 0.0j, 1.0 + 1.5j),
                                 (0.9 - 1.1j, 1.4 + 0.2j)])
def test_worked_example_hermite_data_from_a_ph_cubic_are_reproduced(a, b):
    """
    Published property (Farouki & Neff, Math. Comp. 64 (1995), section 4).

    Hermite data sampled from a PH cubic (w(t) linear) are matched by one of the four PH quintic
    interpolants: the degree-elevated cubic itself, which then has the smallest rotation index.
    The cubic is built here independently, from its own control points
    Q1 = Q0 + a^2/3, Q2 = Q1 + ab/3, Q3 = Q2 + b^2/3 (Farouki & Sakkalis 1990).
    """
    q0 = 0.0 + 0.0j
    q1 = q0 + a * a / 3
    q2 = q1 + a * b / 3
    q3 = q2 + b * b / 3
    d0, d1 = 3 * (q1 - q0), 3 * (q3 - q2)
    curve = ph_hermite((q0.real, q0.imag, cmath.phase(d0)), (q3.real, q3.imag, cmath.phase(d1)),
                       abs(d0), abs(d1))
    t = np.linspace(0, 1, 21)
    cubic = ((1 - t) ** 3 * q0 + 3 * (1 - t) ** 2 * t * q1 + 3 * (1 - t) * t ** 2 * q2
             + t ** 3 * q3)
    assert np.allclose(curve.point(t), np.c_[cubic.real, cubic.imag], atol=1e-12)


def test_control_points_round_trip():
    c = ph_hermite(PAPER_START, PAPER_GOAL, 250.0, 400.0)
    c2 = PHQuintic.from_control_points(c.control_points)
    assert np.allclose(c2.control_points, c.control_points, atol=1e-12)
    bad = c.control_points.copy()
    bad[3] += 5.0
    with pytest.raises(ValueError, match='not a PH quintic'):
        PHQuintic.from_control_points(bad)


@pytest.mark.parametrize('kwargs,match', [
    ({'eps_start': 0.0}, 'tangent lengths'),
    ({'eps_goal': -3.0}, 'tangent lengths'),
    ({'eps_start': float('nan')}, 'finite'),
])
def test_bad_input_is_refused_by_name(kwargs, match):
    args = {'start': PAPER_START, 'goal': PAPER_GOAL, 'eps_start': 100.0, 'eps_goal': 100.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        ph_hermite(**args)
    with pytest.raises(ValueError, match='finite'):
        ph_hermite((0, float('inf'), 0), PAPER_GOAL, 1.0, 1.0)


def test_degenerate_error_is_a_value_error():
    assert issubclass(DegenerateCurveError, ValueError)


def test_pick_interpolant_is_the_rule_and_asks_energy_only_of_ties():
    from ph_planner.quintic import TIE_TURNING, pick_interpolant
    asked = []

    def energy(i):
        asked.append(i)
        return {0: 3.0, 2: 1.0, 3: 1.0}[i]

    assert pick_interpolant([5.0, 1.0, 2.0, 9.0], energy) == 1 and asked == []
    # within TIE_TURNING of the least: the least energy decides, the first of equal ones
    turn = [1.0, 7.0, 1.0 + 0.5 * TIE_TURNING, 1.0 + TIE_TURNING]
    assert pick_interpolant(turn, energy) == 2 and sorted(asked) == [0, 2, 3]
    asked.clear()
    assert pick_interpolant([1.0, 7.0, 1.0 + 2.0 * TIE_TURNING, 3.0], energy) == 0
    assert asked == []
