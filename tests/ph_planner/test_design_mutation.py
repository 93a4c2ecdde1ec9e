"""
Curvature-bounded design: the outputs the first mutation run of design.py found unchecked.

Issue 17. Every expected value is computed here from the published control points (Bezier
derivatives, Gauss-Legendre arc length and bending energy, finite-difference curvature rates)
or from a brute-force scan of the documented search grid, not with the designer's own
formulas (its values serve only as inputs: a design's exact start curvature, a sampled rate
used as the bound). The poses start off the origin, so that a swapped or dropped coordinate
shows. Each test kills survivors of `make mutation MUTATION_MODULES=design`, listed in
docs/mutation_survivors.md.
"""

import functools
import math
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

from ph_planner import design as design_module
from ph_planner.design import (
    TRANSITION_MIN_LENGTH,
    TRANSITION_RATE_FRACTION,
    InfeasibleCurvatureError,
    _exact_best,
    _fit_g2,
    _newton_2d,
    _roots_in_brackets,
    batch_screen_curvature,
    batch_screen_curvature_rate,
    breaks_rate_bound,
    design_near_g2,
    design_segment,
    design_segment_g2,
    design_transition,
    max_abs_curvature_rate,
    start_curvature,
)
from ph_planner.quintic import ph_hermite

START = (12.0, -7.0, math.pi / 9)
GOAL = (212.0, 493.0, 17 * math.pi / 18)
CHORD = math.hypot(200.0, 500.0)
KMAX = 0.01
#: [1/m^2] 0.616 rad/s^2 at 50 m/s (config/mission_paper_roll.yaml), active on START-GOAL.
ROLL_RATE = 2.464e-4
#: Tangent lengths [m] of design_segment(START, GOAL, KMAX) (a regression input only: any
#: Hermite design near the bound serves the near-G2 tests).
EPS_DESIGN = (232.82509787245945, 652.2607603805169)
#: Relative accuracy of the dense curvature maximum (4001 samples) against the exact one.
RTOL_DENSE = 1e-6
#: Relative accuracy of the central-difference curvature rate (h = 1e-5 in t).
RTOL_FD_RATE = 1e-5
#: Relative margin over the 40 x 40 scan that a design with its zoom levels stays within.
ZOOM_GAIN = 5e-4
#: [1/m] rounding of a curvature that is zero (straight segments).
ATOL_KAPPA = 1e-12


# ---- independent geometry of a quintic Bezier curve ------------------------------------------

def _derivatives(cp, t):
    """r', r'' of the quintic Bezier curve with control points cp (6, 2) at parameters t."""
    t = np.asarray(t, dtype=float)[:, None]
    d1 = 5.0 * np.diff(cp, axis=0)
    d2 = 4.0 * np.diff(d1, axis=0)
    b4 = [math.comb(4, k) * (1 - t) ** (4 - k) * t ** k for k in range(5)]
    b3 = [math.comb(3, k) * (1 - t) ** (3 - k) * t ** k for k in range(4)]
    return (sum(b * p for b, p in zip(b4, d1, strict=True)),
            sum(b * p for b, p in zip(b3, d2, strict=True)))


def _kappa(cp, t):
    r1, r2 = _derivatives(cp, t)
    return (r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]) / np.hypot(r1[:, 0], r1[:, 1]) ** 3


def _speed(cp, t):
    r1, _ = _derivatives(cp, t)
    return np.hypot(r1[:, 0], r1[:, 1])


def _rate(cp, t, h=1e-5):
    """Return d kappa / ds at t by a central difference in t (the curve extends past 1)."""
    t = np.asarray(t, dtype=float)
    return (_kappa(cp, t + h) - _kappa(cp, t - h)) / (2.0 * h * _speed(cp, t))


def _gauss(cp, f, n=64):
    x, w = np.polynomial.legendre.leggauss(n)
    t = 0.5 * (x + 1.0)
    return float(0.5 * np.sum(w * f(t) * _speed(cp, t)))


def _length(cp):
    return _gauss(cp, lambda t: 1.0)


def _energy(cp):
    return _gauss(cp, lambda t: _kappa(cp, t) ** 2)


def _dense_max_kappa(cp):
    return float(np.max(np.abs(_kappa(cp, np.linspace(0.0, 1.0, 4001)))))


def _dense_max_rate(cp):
    return float(np.max(np.abs(_rate(cp, np.linspace(0.0, 1.0, 2001)))))


def _heading(v):
    return math.atan2(v[1], v[0])


def _angle_diff(a, b):
    return abs(math.remainder(a - b, 2.0 * math.pi))


def _check_design(r, start, goal, kmax):
    """Check the reported numbers of a DesignResult against its own control points."""
    cp = r.curve.control_points
    assert np.allclose(cp[0], start[:2], rtol=0, atol=1e-9)
    assert np.allclose(cp[5], goal[:2], rtol=0, atol=1e-9)
    assert _angle_diff(_heading(cp[1] - cp[0]), start[2]) < 1e-9
    assert _angle_diff(_heading(cp[5] - cp[4]), goal[2]) < 1e-9
    # P1 = P0 + eps_s u0 / 5 and P5 = P4 + eps_f u1 / 5 (Hermite data of the quintic)
    assert r.eps_start == pytest.approx(5.0 * math.hypot(*(cp[1] - cp[0])), rel=1e-9)
    assert r.eps_goal == pytest.approx(5.0 * math.hypot(*(cp[5] - cp[4])), rel=1e-9)
    dense = _dense_max_kappa(cp)
    assert dense <= r.max_curvature * (1 + 1e-9) + ATOL_KAPPA
    assert r.max_curvature == pytest.approx(dense, rel=RTOL_DENSE, abs=ATOL_KAPPA)
    assert r.max_curvature <= kmax * (1 + 1e-12)
    assert r.length == pytest.approx(_length(cp), rel=1e-10)


def _k0_of(es, ef, start=START, goal=GOAL):
    return float(_kappa(ph_hermite(start, goal, es, ef).control_points, [0.0])[0])


# ---- design_segment ------------------------------------------------------------------------

def test_a_design_off_the_origin_reports_its_own_numbers():
    r = design_segment(START, GOAL, KMAX)
    _check_design(r, START, GOAL, KMAX)
    assert r.max_curvature > 0.99 * KMAX            # the bound is active on these poses


def test_evaluations_count_the_documented_grid_and_zoom_levels():
    # module docstring: a G x G coarse grid (G = 16), then four zoom levels of 7 x 7
    assert design_segment(START, GOAL, KMAX).evaluations == 16 * 16 + 4 * 7 * 7
    assert design_segment(START, GOAL, KMAX, grid=5, zoom_levels=2).evaluations == 25 + 2 * 49
    small = design_segment(START, GOAL, KMAX, grid=4, zoom_levels=1)   # the smallest grid
    assert small.evaluations == 16 + 49
    _check_design(small, START, GOAL, KMAX)
    with pytest.raises(ValueError, match=r'grid=3 must be >= 4'):
        design_segment(START, GOAL, KMAX, grid=3)


@pytest.mark.parametrize('start, goal, kmax, box', [
    (START, GOAL, 1.0, None),                                  # both eps at the lower end
    ((12.0, -7.0, 0.0), (412.0, -7.0, 0.5), 0.05, None),       # eps_s at the upper end
    ((12.0, -7.0, -0.5), (412.0, -7.0, 0.0), 0.05, None),      # eps_f at the upper end
    (START, GOAL, KMAX, (100.0, 900.0)),
    (START, GOAL, KMAX, 'ratio'),
])
def test_the_tangent_lengths_stay_in_the_search_box(start, goal, kmax, box):
    chord = math.hypot(goal[0] - start[0], goal[1] - start[1])
    if box is None:
        r = design_segment(start, goal, kmax)
        lo, hi = 0.1 * chord, 3.0 * chord
    elif box == 'ratio':
        r = design_segment(start, goal, kmax, eps_ratio=(0.5, 2.0))
        lo, hi = 0.5 * chord, 2.0 * chord
    else:
        r = design_segment(start, goal, kmax, eps_bounds=box)
        lo, hi = box
    _check_design(r, start, goal, kmax)
    for e in (r.eps_start, r.eps_goal):
        assert lo * (1 - 1e-12) <= e <= hi * (1 + 1e-12)


def test_a_straight_segment_is_the_chord():
    heading = 0.3
    goal = (12.0 + 100.0 * math.cos(heading), -7.0 + 100.0 * math.sin(heading), heading)
    r = design_segment((12.0, -7.0, heading), goal, KMAX)
    _check_design(r, (12.0, -7.0, heading), goal, KMAX)
    assert r.length == pytest.approx(100.0, rel=1e-9)
    assert r.max_curvature <= 1e-9


def _bernstein(n, t):
    return np.stack([math.comb(n, k) * (1 - t) ** (n - k) * t ** k for k in range(n + 1)], -1)


@functools.lru_cache(maxsize=None)
def _scan(start, goal, kmax, n=40):
    """Feasible (length, energy) of Hermite designs on an n x n log grid of the default box."""
    chord = math.hypot(goal[0] - start[0], goal[1] - start[1])
    axis = np.geomspace(0.1 * chord, 3.0 * chord, n)
    cps = np.array([ph_hermite(start, goal, a, b).control_points for a in axis for b in axis])
    d1 = 5.0 * np.diff(cps, axis=1)
    d2 = 4.0 * np.diff(d1, axis=1)
    t = np.linspace(0.0, 1.0, 2001)
    r1 = np.einsum('tk,nkd->ntd', _bernstein(4, t), d1)
    r2 = np.einsum('tk,nkd->ntd', _bernstein(3, t), d2)
    speed = np.hypot(r1[..., 0], r1[..., 1])
    kappa = (r1[..., 0] * r2[..., 1] - r1[..., 1] * r2[..., 0]) / speed ** 3
    feasible = np.max(np.abs(kappa), axis=1) <= kmax
    x, w = np.polynomial.legendre.leggauss(64)
    tg = 0.5 * (x + 1.0)
    g1 = np.einsum('tk,nkd->ntd', _bernstein(4, tg), d1)
    g2 = np.einsum('tk,nkd->ntd', _bernstein(3, tg), d2)
    sg = np.hypot(g1[..., 0], g1[..., 1])
    kg = (g1[..., 0] * g2[..., 1] - g1[..., 1] * g2[..., 0]) / sg ** 3
    length = 0.5 * (sg @ w)
    energy = 0.5 * ((kg ** 2 * sg) @ w)
    return list(zip(length[feasible], energy[feasible], strict=True))


@pytest.mark.parametrize('start, goal, kmax', [
    (START, GOAL, KMAX),
    ((-300.0, 50.0, -2.0), (-100.0, -250.0, 0.5), 0.015),
    # two of 25 random poses, where a wrong cost or zoom step cost 0.4 % to 8 % of length
    ((-65.7, 178.8, -0.8), (128.0, 67.5, 2.8), 0.0496),
    ((139.6, -149.3, -1.9), (-105.7, -244.3, 2.7), 0.0214),
])
def test_both_objectives_are_near_the_best_of_a_dense_scan(start, goal, kmax):
    scan = _scan(start, goal, kmax)
    r = design_segment(start, goal, kmax)
    assert r.length <= min(s[0] for s in scan) * 1.005       # documented: within 0.5 %
    # and the zoom levels matter: on the first two poses measured 0.016 % and 0.54 % shorter
    # than this 40 x 40 scan with them, 0.33 % and 0.43 % longer with zoom_levels=0
    assert r.length <= min(s[0] for s in scan) * (1 + ZOOM_GAIN)
    e = design_segment(start, goal, kmax, objective='bending_energy')
    _check_design(e, start, goal, kmax)
    assert _energy(e.curve.control_points) <= min(s[1] for s in scan) * 1.01


def test_a_rate_bound_is_met_when_a_candidate_meets_it_and_ignored_when_none_does():
    free = design_segment(START, GOAL, KMAX)
    assert _dense_max_rate(free.curve.control_points) > 1.2 * ROLL_RATE   # the bound is active
    r = design_segment(START, GOAL, KMAX, rate_bound=ROLL_RATE)
    _check_design(r, START, GOAL, KMAX)
    assert _dense_max_rate(r.curve.control_points) <= ROLL_RATE * (1 + 1e-3)
    assert r.length > free.length
    # an unreachable rate: the shortest within the curvature bound, as without the rate
    none = design_segment(START, GOAL, KMAX, rate_bound=1e-6)
    _check_design(none, START, GOAL, KMAX)
    assert none.length <= min(s[0] for s in _scan(START, GOAL, KMAX)) * 1.005


# ---- the screens -----------------------------------------------------------------------------

def _hodograph_kappa(w0, w1, w2, t):
    """Return kappa, d kappa / ds of w(t) = w0 (1-t)^2 + 2 w1 (1-t) t + w2 t^2, r' = w^2."""
    def kappa(tt):
        w = w0 * (1 - tt) ** 2 + 2 * w1 * (1 - tt) * tt + w2 * tt ** 2
        dw = 2.0 * ((w1 - w0) * (1 - tt) + (w2 - w1) * tt)
        r1, r2 = w * w, 2.0 * w * dw
        return (np.conj(r1) * r2).imag / np.abs(r1) ** 3, np.abs(r1)

    k, speed = kappa(t)
    h = 1e-5
    rate = (kappa(t + h)[0] - kappa(t - h)[0]) / (2.0 * h * speed)
    return k, rate


def test_the_screens_are_the_sampled_maxima_of_kappa_and_its_rate():
    rng = np.random.default_rng(17)
    n = 12
    w0, w1, w2 = (rng.normal(size=n) + 1j * rng.normal(size=n) + 2.0 for _ in range(3))
    t = np.linspace(0.0, 1.0, 9)
    k = batch_screen_curvature(w0, w1, w2, t)
    rate = batch_screen_curvature_rate(w0, w1, w2, t)
    for i in range(n):
        kk, rr = _hodograph_kappa(w0[i], w1[i], w2[i], t)
        assert k[i] == pytest.approx(np.max(np.abs(kk)), rel=1e-9)
        assert rate[i] == pytest.approx(np.max(np.abs(rr)), rel=RTOL_FD_RATE)
    # a row whose speed vanishes at a sample is inf; a slow straight row (|w| < 1) is 0
    a0, a1, a2 = (np.array([0j, 0.5 + 0j]), np.array([1 + 1j, 0.5 + 0j]),
                  np.array([2 + 0j, 0.5 + 0j]))
    for screen in (batch_screen_curvature, batch_screen_curvature_rate):
        got = screen(a0, a1, a2, t)
        assert got.dtype == np.float64
        assert got[0] == math.inf and got[1] == 0.0


def test_the_sampled_curvature_rate_and_the_rate_bound_test():
    c = ph_hermite(START, GOAL, 300.0, 400.0)
    cp = c.control_points
    # samples=3: t = 0, 0.5, 1; on a curve whose largest rate is inside (t = 0.8), samples=2
    want = float(np.max(np.abs(_rate(cp, [0.0, 0.5, 1.0]))))
    assert max_abs_curvature_rate(c, samples=3) == pytest.approx(want, rel=RTOL_FD_RATE)
    inner = ph_hermite(START, GOAL, 600.0, 600.0)
    want = float(np.max(np.abs(_rate(inner.control_points, [0.0, 1.0]))))
    assert max_abs_curvature_rate(inner, samples=2) == pytest.approx(want, rel=RTOL_FD_RATE)
    dense = max_abs_curvature_rate(c)
    assert dense == pytest.approx(_dense_max_rate(cp), rel=1e-3)
    assert not breaks_rate_bound(c, 0.0)             # 0: no rate condition
    assert not breaks_rate_bound(c, dense)           # equal is within the bound
    assert breaks_rate_bound(c, dense * (1 - 1e-9))


def test_the_infeasible_error_message_names_radii_eps_and_reason():
    err = InfeasibleCurvatureError(0.5, 0.2, (3.0, 4.0))
    assert str(err) == (
        'no tangent lengths reach max|kappa| <= 0.2 1/m (turn radius >= 5 m): the best is '
        '0.5 1/m (radius 2 m) at eps=(3, 4) m. The goal is too close, or needs too sharp a '
        'turn, for this bound.')
    assert (err.best_curvature, err.kappa_max, err.eps) == (0.5, 0.2, (3.0, 4.0))
    flat = InfeasibleCurvatureError(0.0, 0.01, (1.5, 2.5), reason='Why.')
    assert str(flat).endswith('(radius inf m) at eps=(1.5, 2.5) m. Why.')
    assert 'turn radius >= 100 m' in str(flat)


# ---- design_segment_g2 -------------------------------------------------------------------------

def _g2_scan(start, goal, kmax, k_start, grid=24):
    """G2 designs of the documented grid: for each eps_s, every root of kappa(0) in eps_f."""
    chord = math.hypot(goal[0] - start[0], goal[1] - start[1])
    axis = np.geomspace(0.1 * chord, 3.0 * chord, grid)
    found = []
    for es in axis:
        g = [_k0_of(es, ef, start, goal) - k_start for ef in axis]
        for j in range(grid - 1):
            if g[j] == 0.0 or g[j] * g[j + 1] < 0.0:
                ef = brentq(lambda e, es=es: _k0_of(es, e, start, goal) - k_start,
                            axis[j], axis[j + 1], xtol=1e-12, rtol=1e-14)
                if abs(_k0_of(es, ef, start, goal) - k_start) > 1e-9 * max(1.0, abs(k_start)):
                    continue                            # a jump of the interpolant, no root
                cp = ph_hermite(start, goal, es, ef).control_points
                if _dense_max_kappa(cp) <= kmax * (1 + 1e-9):
                    found.append((_length(cp), _energy(cp), _dense_max_rate(cp)))
    return found


@pytest.mark.parametrize('k_start', [0.004, -0.003, 0.0])
def test_g2_is_the_shortest_root_of_its_grid(k_start):
    r = design_segment_g2(START, GOAL, KMAX, k_start)
    _check_design(r, START, GOAL, KMAX)
    assert float(_kappa(r.curve.control_points, [0.0])[0]) == pytest.approx(k_start, abs=1e-12)
    scan = _g2_scan(START, GOAL, KMAX, k_start)
    assert r.length == pytest.approx(min(s[0] for s in scan), rel=1e-6)


def test_g2_bending_energy_and_rate_bound():
    scan = _g2_scan(START, GOAL, KMAX, 0.004)
    e = design_segment_g2(START, GOAL, KMAX, 0.004, objective='bending_energy')
    _check_design(e, START, GOAL, KMAX)
    assert _energy(e.curve.control_points) == pytest.approx(min(s[1] for s in scan), rel=1e-6)
    assert any(s[2] <= ROLL_RATE for s in scan)          # a candidate meets the rate
    r = design_segment_g2(START, GOAL, KMAX, 0.004, rate_bound=ROLL_RATE)
    _check_design(r, START, GOAL, KMAX)
    assert _dense_max_rate(r.curve.control_points) <= ROLL_RATE * (1 + 1e-3)
    # a rate no candidate meets: the shortest G2 design, as without a rate bound
    none = design_segment_g2(START, GOAL, KMAX, 0.004, rate_bound=1e-9)
    assert none.length == pytest.approx(min(s[0] for s in scan), rel=1e-6)


def test_g2_boxes_the_bound_itself_and_a_bad_start_curvature():
    # boxes that exclude the free G2 design (eps = 771 m, 539 m)
    for kwargs, lo, hi in [({'eps_bounds': (600.0, 1500.0)}, 600.0, 1500.0),
                           ({'eps_ratio': (1.1, 2.8)}, 1.1 * CHORD, 2.8 * CHORD)]:
        r = design_segment_g2(START, GOAL, KMAX, 0.002, **kwargs)
        _check_design(r, START, GOAL, KMAX)
        for e in (r.eps_start, r.eps_goal):
            assert lo * (1 - 1e-12) <= e <= hi * (1 + 1e-12)
    # a start on the bound itself is G2-designable (its maximum is kappa_max to rounding)
    r = design_segment_g2(START, GOAL, KMAX, KMAX)
    assert r is not None
    assert float(_kappa(r.curve.control_points, [0.0])[0]) == pytest.approx(KMAX, rel=1e-9)
    assert _dense_max_kappa(r.curve.control_points) <= KMAX * (1 + 1e-9)
    with pytest.raises(ValueError, match=r'kappa_start=nan must be finite'):
        design_segment_g2(START, GOAL, KMAX, float('nan'))


# ---- design_near_g2 -----------------------------------------------------------------------------

def test_near_g2_keeps_a_design_that_already_matches():
    k = start_curvature(ph_hermite(START, GOAL, *EPS_DESIGN))
    r = design_near_g2(START, GOAL, KMAX, k, *EPS_DESIGN)
    assert (r.eps_start, r.eps_goal) == EPS_DESIGN
    want = ph_hermite(START, GOAL, *EPS_DESIGN).control_points
    assert np.allclose(r.curve.control_points, want, rtol=0, atol=1e-9)


@pytest.mark.parametrize('dk', [-1e-3, -3e-4, -3e-5])
def test_near_g2_solves_one_tangent_length_and_keeps_the_other(dk):
    k = _k0_of(*EPS_DESIGN) + dk
    r = design_near_g2(START, GOAL, KMAX, k, *EPS_DESIGN)
    _check_design(r, START, GOAL, KMAX)
    assert float(_kappa(r.curve.control_points, [0.0])[0]) == pytest.approx(k, abs=1e-12)
    assert r.eps_start == EPS_DESIGN[0] or r.eps_goal == EPS_DESIGN[1]
    assert r.evaluations == 0
    # the shorter of the two one-parameter solutions (keep eps_s, keep eps_f), each the root
    # nearest the design on its branch, found here by a plain scan of +-80 %
    nearest = []
    for keep in (0, 1):
        def gap(e, keep=keep):
            es, ef = (EPS_DESIGN[0], e) if keep == 0 else (e, EPS_DESIGN[1])
            return _k0_of(es, ef) - k
        e0 = EPS_DESIGN[1 - keep]
        es_ = np.geomspace(e0 / 1.8, e0 * 1.8, 721)
        g = np.array([gap(e) for e in es_])
        roots = [brentq(gap, es_[j], es_[j + 1], xtol=1e-12)
                 for j in np.flatnonzero(g[:-1] * g[1:] < 0.0)]
        if not roots:
            continue
        e = min(roots, key=lambda x: abs(math.log(x / e0)))
        pair = (EPS_DESIGN[0], e) if keep == 0 else (e, EPS_DESIGN[1])
        cp = ph_hermite(START, GOAL, *pair).control_points
        if _dense_max_kappa(cp) <= KMAX * (1 + 1e-9):
            nearest.append(_length(cp))
    assert r.length == pytest.approx(min(nearest), rel=1e-9)


# ---- design_transition --------------------------------------------------------------------------

@pytest.mark.parametrize('k0, k1', [(0.0, 0.009), (-0.008, 0.004), (0.0095, -0.0095),
                                    (0.0, KMAX), (0.0099, 0.0099), (0.0099, KMAX)])
def test_a_transition_reports_its_own_numbers_and_never_passes_the_bound(k0, k1):
    start = (3.0, -4.0, 0.7)
    tr = design_transition(start, k0, k1, KMAX, 1e-3)
    if (k0, k1) == (0.0, KMAX):
        assert tr is not None                            # an end on the bound is allowed
    if tr is None:
        return
    cp = tr.curve.control_points
    assert np.allclose(cp[0], start[:2], rtol=0, atol=1e-12)
    assert np.allclose(cp[5], tr.end[:2], rtol=0, atol=1e-9)
    assert _angle_diff(_heading(cp[5] - cp[4]), tr.end[2]) < 1e-9
    assert tr.end.dtype == np.float64
    assert tr.max_curvature == pytest.approx(_dense_max_kappa(cp), rel=RTOL_DENSE)
    assert _dense_max_kappa(cp) <= KMAX * (1 + 1e-9)
    assert tr.max_curvature_rate == pytest.approx(_dense_max_rate(cp), rel=1e-3)
    assert tr.max_curvature_rate <= 1e-3


@pytest.mark.parametrize('k0, k1, rate', [(0.0, 0.0101, 1e-3), (0.0101, 0.0, 1e-3),
                                          (float('nan'), 0.0, 1e-3), (0.0, float('nan'), 1e-3),
                                          (0.0, 0.005, 0.0), (0.0, 0.005, -1e-3)])
def test_a_transition_beyond_the_bounds_is_none(k0, k1, rate):
    assert design_transition((3.0, -4.0, 0.7), k0, k1, KMAX, rate) is None


# ---- the solvers --------------------------------------------------------------------------------

def _counted(f):
    calls = []

    def g(*args):
        calls.append(1)
        return f(*args)

    return g, calls


@pytest.mark.parametrize('f, a, b, root', [
    (lambda x: np.exp(x) - 2.0, 0.0, 3.0, math.log(2.0)),
    (lambda x: np.cos(x) - x, 0.0, 1.0, 0.7390851332151607),      # the Dottie number
    (lambda x: x ** 3 - x - 2.0, 1.0, 2.0, 1.5213797068045676),   # its real root (Cardano)
    (lambda x: x - 0.5, 0.0, 1.0, 0.5),                            # exact at the first step
    (lambda x: (x - 0.1) * (1.0 + x * x), 0.1, 2.0, 0.1),          # a root at a bracket end
    (lambda x: (x - 2.0) * (1.0 + x * x), 0.1, 2.0, 2.0),
])
def test_roots_in_brackets_are_accurate_and_fast(f, a, b, root):
    g, calls = _counted(lambda k, x: f(x))
    got = _roots_in_brackets(g, [a], [b], [f(a)], [f(b)])
    assert got[0] == pytest.approx(root, abs=1e-11)
    assert len(calls) <= 20                 # Illinois: about ten steps, bisection needs 40


def test_roots_in_brackets_vectorized_with_integer_brackets_and_no_convergence():
    # a jump across zero: converges to the jump (halving steps: more calls, still accurate)
    jump = _roots_in_brackets(lambda k, x: np.where(x < 0.4, -1.0, 1.0), [0.0], [1.0], [-1.0],
                              [1.0])
    assert jump[0] == pytest.approx(0.4, abs=1e-11)
    got = _roots_in_brackets(lambda k, x: x * x - np.array([2.0, 3.0])[k], [1, 1], [2, 2],
                             [-1, -2], [2, 1])
    assert got.dtype == np.float64
    assert np.allclose(got, [math.sqrt(2.0), math.sqrt(3.0)], rtol=0, atol=1e-12)
    # a flat ninth-order root is not reached in ROOT_ITERATIONS: still a point of the bracket
    flat = _roots_in_brackets(lambda k, x: (x - 0.2) ** 9, [0.0], [1.0], [-0.2 ** 9],
                              [0.8 ** 9])
    assert 0.0 <= flat[0] <= 1.0


def test_newton_converges_quadratically_and_scales_its_difference_step():
    r, calls = _counted(lambda x: [x[0] ** 2 + x[1] - 3.0, x[0] - x[1] + 1.0])
    root = _newton_2d(r, 1.5, 1.0)
    assert np.allclose(root, [1.0, 2.0], rtol=0, atol=1e-12)
    assert len(calls) <= 1 + 6 * 3          # quadratic: at most six steps of three calls
    # a root near 1e4: the difference step must scale with |x| (1e-7 |x|)
    far = _newton_2d(lambda x: [1e3 * (x[0] - 1e4), x[1] - 2e4], 1.5e4, 1e4)
    assert far is not None and np.allclose(far, [1e4, 2e4], rtol=1e-12)


def test_newton_gives_up_without_a_root_inside_its_box():
    # (x0 - 1)^2 + 1e-6 has no real root: Newton wanders inside the large box, never converges
    assert _newton_2d(lambda x: [(x[0] - 1.0) ** 2 + 1e-6, x[1] - 1.0], 1.3, 1e9) is None


# ---- input validation ------------------------------------------------------------------------

def test_poses_of_any_shape_with_three_entries_are_accepted():
    column = np.array(START).reshape(3, 1)
    r = design_segment(column, [[v] for v in GOAL], KMAX)
    _check_design(r, START, GOAL, KMAX)
    # a short chord (0.5 m) is not degenerate
    short = design_segment((1.0, 2.0, 0.0), (1.5, 2.0, 0.0), 10.0)
    assert short.length == pytest.approx(0.5, rel=1e-9)


@pytest.mark.parametrize('start, goal, eps_bounds, match', [
    ((0.0, 0.0), GOAL, None, r'start and goal must be \(x, y, heading\), got \(2,\), \(3,\)'),
    (START, (1.0, 2.0, 3.0, 4.0), None, r'got \(3,\), \(4,\)'),
    (START, GOAL, (0.0, 5.0), r'eps_bounds=\(0.0, 5.0\) must satisfy 0 < eps_min < eps_max'),
    (START, GOAL, (5.0, 5.0), r'eps_bounds=\(5.0, 5.0\)'),
    ((12.5, -7.25, 0.0), (12.5, -7.25, 1.0), None,
     r'the end points of the segment coincide at \(12.5, -7.25\)'),
])
def test_bad_poses_and_boxes_are_named(start, goal, eps_bounds, match):
    with pytest.raises(ValueError, match=match):
        design_segment(start, goal, KMAX, eps_bounds=eps_bounds)


# ---- the exact pick of a search pool: cost order, chunks and the rate checks -----------------
#
# design_segment's pool, built here from Hermite designs of START-GOAL whose order is set by
# hand-made costs, so that the documented rule of _exact_best (in cost order; with a rate
# bound, the first within it of the first RATE_CHECKS = 32 within the curvature bound, else
# the first) picks a known candidate. Rates come from the independent finite differences.

#: Tangent lengths of the pool's candidates [m]: a 7 x 7 grid around the chord.
POOL_EPS = [(float(a), float(b)) for a in np.geomspace(0.3, 2.5, 7) * CHORD
            for b in np.geomspace(0.3, 2.5, 7) * CHORD]


@functools.lru_cache(maxsize=None)
def _pool_rates():
    return np.array([_dense_max_rate(ph_hermite(START, GOAL, *e).control_points)
                     for e in POOL_EPS])


def _rate_split():
    """Return (bound, over, under): a rate bound and the candidates over and under it."""
    rates = _pool_rates()
    order = np.argsort(-rates)
    # the widest relative gap that leaves at least 34 candidates over the bound and 2 under
    gaps = [(rates[order[i]] / rates[order[i + 1]], i) for i in range(33, len(order) - 2)]
    ratio, i = max(gaps)
    assert ratio > 1.02                    # far from both neighbours: no sampling question
    bound = math.sqrt(rates[order[i]] * rates[order[i + 1]])
    return bound, [int(j) for j in order[:i + 1]], [int(j) for j in order[i + 1:]]


def _pool(ranked, rate_bound):
    """Return a pool of the candidates ``ranked`` (indices into POOL_EPS), cheapest first."""
    stored = ranked[::-1]            # stored most expensive first: the cost sort must reorder
    curves = [ph_hermite(START, GOAL, *POOL_EPS[j]) for j in stored]
    return {'w': [np.array([[c.w0, c.w1, c.w2] for c in curves])],
            'p0': complex(START[0], START[1]),
            'le': [np.log(np.array([POOL_EPS[j] for j in stored]))],
            'k': [np.zeros(len(stored))],
            'c': [np.arange(len(stored), 0, -1, dtype=float)],
            'rate_bound': float(rate_bound)}


def _picked(pool, bound=1.0):
    r = _exact_best(pool, bound)
    return POOL_EPS.index(min(POOL_EPS, key=lambda e: abs(e[0] - r.eps_start)
                              + abs(e[1] - r.eps_goal)))


@pytest.mark.parametrize('checked', [32, 33])
def test_the_rate_checks_stop_after_their_documented_count(checked):
    # the first candidate within the rate bound is the `checked`-th one within the curvature
    # bound: the 32nd is still checked and taken, the 33rd is not (then the cheapest)
    bound, over, under = _rate_split()
    ranked = over[:checked - 1] + [under[0]] + over[checked - 1:] + under[1:]
    got = _picked(_pool(ranked, bound))
    assert got == (under[0] if checked == 32 else ranked[0])


def test_the_cheapest_within_the_bounds_is_taken_first():
    bound, over, under = _rate_split()
    ranked = under[:1] + over[:5] + under[1:]
    assert _picked(_pool(ranked, bound)) == under[0]
    assert _picked(_pool(ranked, 0.0)) == under[0]            # no rate bound: the cheapest
    assert _picked(_pool(over[:5] + under[:1], 0.0)) == over[0]
    assert _picked(_pool(over[:5] + under[:1], bound)) == under[0]


def test_candidates_over_the_exact_curvature_bound_are_passed_over_chunk_by_chunk():
    # screened k = 0 for every candidate, but only the 17th and later meet the exact bound:
    # the second chunk of 16 is reached and its first candidate taken
    exact = np.array([_dense_max_kappa(ph_hermite(START, GOAL, *e).control_points)
                      for e in POOL_EPS])
    order = np.argsort(-exact)
    bound = math.sqrt(exact[order[15]] * exact[order[16]])
    assert exact[order[15]] / exact[order[16]] > 1.001
    ranked = [int(j) for j in order]
    assert _picked(_pool(ranked, 0.0), bound) == ranked[16]
    with pytest.raises(InfeasibleCurvatureError):
        _exact_best(_pool(ranked[:16], 0.0), bound)


# ---- the transition fit: its least-squares fallback and its guards ---------------------------

#: (k0 [1/m], k1 [1/m], curvature-rate bound [1/m^2]) of transitions from TR_START; the last
#: one is 222 m long.
TRANSITIONS = [(0.0, 0.009, 1e-3), (-0.008, 0.004, 1e-3), (0.0, 0.002, 1e-5)]
TR_START = (3.0, -4.0, 0.7)


def _transition_length(k0, k1, rate):
    """Return the documented transition length: |k1 - k0| / (0.9 rate), at least 1 m."""
    return max(abs(k1 - k0) / (TRANSITION_RATE_FRACTION * rate), TRANSITION_MIN_LENGTH)


@pytest.mark.parametrize('k0, k1, rate', TRANSITIONS)
def test_the_least_squares_fallback_fits_the_same_transition(monkeypatch, k0, k1, rate):
    want = design_transition(TR_START, k0, k1, KMAX, rate)
    assert want is not None
    monkeypatch.setattr(design_module, '_newton_2d', lambda *args: None)   # Newton fails
    got = design_transition(TR_START, k0, k1, KMAX, rate)
    assert got is not None
    cp = got.curve.control_points
    k = _kappa(cp, [0.0, 1.0])
    assert abs(k[0] - k0) <= 1e-9 * KMAX and abs(k[1] - k1) <= 1e-9 * KMAX
    np.testing.assert_allclose(cp, want.curve.control_points, rtol=0, atol=1e-6)
    np.testing.assert_allclose(cp[5], want.end[:2], rtol=0, atol=1e-9)


@pytest.mark.parametrize('off', ['start', 'end'])
def test_a_fit_that_converges_off_the_root_is_refused(monkeypatch, off):
    # a solver that stops 1e-10 1/m from the asked curvature at one end (the other end kept
    # to ~1e-16): over the documented 1e-9 kappa_max, so the fit must say None
    k0, k1, rate = TRANSITIONS[1]
    tr = design_transition(TR_START, k0, k1, KMAX, rate)
    cp = tr.curve.control_points
    x = np.log([5.0 * math.hypot(*(cp[1] - cp[0])), 5.0 * math.hypot(*(cp[5] - cp[4]))])

    def ends(le):
        c = ph_hermite(TR_START, tr.end, math.exp(le[0]), math.exp(le[1]))
        return _kappa(c.control_points, [0.0, 1.0]) - np.array([k0, k1])

    h = 1e-6
    jac = np.column_stack([(ends(x + h * e) - ends(x - h * e)) / (2.0 * h) for e in np.eye(2)])
    moved, kept = (0, 1) if off == 'start' else (1, 0)
    d = np.array([-jac[kept, 1], jac[kept, 0]])
    d /= np.linalg.norm(d)
    x_off = x + 1e-10 / abs(jac[moved] @ d) * d
    err = ends(x_off)
    assert 5e-11 < abs(err[moved]) < 2e-10 and abs(err[kept]) < 1e-12
    monkeypatch.setattr(design_module, '_newton_2d', lambda *args: x_off)
    assert design_transition(TR_START, k0, k1, KMAX, rate) is None
    monkeypatch.setattr(design_module, '_newton_2d', lambda *args: x)    # the root: accepted
    assert design_transition(TR_START, k0, k1, KMAX, rate) is not None


def test_a_fit_above_the_curvature_bound_is_refused():
    k0, k1, rate = TRANSITIONS[0]
    tr = design_transition(TR_START, k0, k1, KMAX, rate)
    km = _dense_max_kappa(tr.curve.control_points)
    length = _transition_length(k0, k1, rate)
    assert _fit_g2(np.array(TR_START), tr.end, k0, k1, length, 1.001 * km, rate) is not None
    assert _fit_g2(np.array(TR_START), tr.end, k0, k1, length, 0.75 * km, rate) is None


def test_degenerate_candidates_screen_to_inf_without_a_warning():
    # a hodograph that vanishes at t = 0 (w0 = 0: a cusp) has no curvature there: the screens
    # say inf, silently (they run on thousands of candidates per design)
    w0 = np.array([0.0 + 0.0j, 1.0 + 0.5j])
    w1 = np.array([1.0 + 1.0j, 1.0 + 0.0j])
    w2 = np.array([2.0 - 1.0j, 1.0 - 0.5j])
    t = np.linspace(0.0, 1.0, 65)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        k = batch_screen_curvature(w0, w1, w2, t)
        r = batch_screen_curvature_rate(w0, w1, w2, t)
    assert k[0] == np.inf and r[0] == np.inf
    assert np.isfinite(k[1]) and np.isfinite(r[1])
