"""
Curvature-bounded PH design: tangent lengths (eps_s, eps_f) with max|kappa| <= kappa_max.

The paper (end of section 2.2) says only "through adjusting eps_s, eps_f, the flyable trajectory
that satisfies the performance constraints can be given". This module completes it (ERRATA 2.2,
"Tangent lengths"): max|kappa| is U-shaped in each eps, not monotone, so a bisection is wrong. We
search the box [eps_min, eps_max]^2 in two dimensions:

1. a log-spaced grid of G x G candidates (G = 16), all constructed at once with the batch API
   and screened by |kappa| on 65 parameter samples (exact length);
2. four zoom levels of a 7 x 7 grid around the best candidate, each a third of the previous
   step;
3. the candidates that screened feasible are then checked in order of cost with the exact
   max|kappa| (polynomial roots) and the first that passes is returned.

It is a grid-and-zoom search, not a global optimizer: on the tests' poses its length is within
0.5 % of a 60 x 60 dense scan.

**Ties.** The objective can be flat: every pair of tangent lengths gives the same straight line
between two poses on their chord, and a nearly straight leg's length hardly depends on them.
The choice among such candidates was then decided by rounding (a pose moved by 1e-13 m picked
tangent lengths 63/40 m instead of 20/20 m), so two runs of one flight whose inputs differed in
the last bit flew paths a few micrometres apart (issue 11: nodes over DDS against the batch).
Every candidate's cost therefore carries a tie-break, TIE_BREAK x scale x ((ln eps_s/c)^2 +
2 (ln eps_f/c)^2), c the chord (the uniform-speed line's |r'|), scale the chord for length and
1/chord for bending energy, in :func:`design_segment` and :func:`design_segment_g2` alike: it
makes the minimizer unique and moves a returned length by at most 1.6e-7 of the chord with the
default box [0.1, 3] x chord (0.05 mm on 300 m; 6.4e-7 with a box from 0.01), far below
anything the bound or a flight resolves.

The objective among feasible candidates is the **length** by default: the shortest flyable path
is the usual planning cost (time and fuel at constant speed) and it is what Dubins-type planners
minimize; ``objective='bending_energy'`` is the alternative, which gives rounder, less
aggressive paths that keep curvature away from the bound. Every candidate that is returned has
been measured exactly, so the bound holds by construction: no returned curve breaks it.
"""

from dataclasses import dataclass
import math

import numpy as np
from scipy.optimize import brentq

from ph_planner.poly import polyval_rows
from ph_planner.quintic import DegenerateCurveError, PHQuintic
from ph_planner.quintic_batch import (
    batch_bending_energy,
    batch_curvature_polys,
    batch_max_abs_curvature,
    select_batch,
)

OBJECTIVES = ('length', 'bending_energy')
#: Default tangent-length box as multiples of the chord |p5 - p0|.
DEFAULT_EPS_RATIO = (0.1, 3.0)


class InfeasibleCurvatureError(ValueError):
    """
    No tangent lengths in the search box give max|kappa| <= kappa_max.

    Attributes
    ----------
    best_curvature : float
        Smallest max|kappa| reached [1/m].
    kappa_max : float
        The bound asked for [1/m].
    eps : tuple of float
        (eps_s, eps_f) that reached ``best_curvature`` [m].

    """

    def __init__(self, best_curvature, kappa_max, eps, reason=''):
        self.best_curvature = float(best_curvature)
        self.kappa_max = float(kappa_max)
        self.eps = tuple(float(e) for e in eps)
        radius = 1.0 / self.best_curvature if self.best_curvature > 0 else math.inf
        super().__init__(
            f'no tangent lengths reach max|kappa| <= {self.kappa_max:.6g} 1/m (turn radius '
            f'>= {1.0 / self.kappa_max:.4g} m): the best is {self.best_curvature:.6g} 1/m '
            f'(radius {radius:.4g} m) at eps=({self.eps[0]:.4g}, {self.eps[1]:.4g}) m. '
            + (reason or 'The goal is too close, or needs too sharp a turn, for this bound.'))


@dataclass(frozen=True)
class DesignResult:
    """
    A curvature-bounded segment and how it was found.

    Attributes
    ----------
    curve : PHQuintic
        The segment; ``curve.max_abs_curvature()[0] <= kappa_max``.
    eps_start, eps_goal : float
        Tangent lengths chosen [m].
    max_curvature : float
        Exact max|kappa| of ``curve`` [1/m].
    length : float
        Exact length [m].
    evaluations : int
        Candidates measured by the search.

    """

    curve: PHQuintic
    eps_start: float
    eps_goal: float
    max_curvature: float
    length: float
    evaluations: int


def _validate(start, goal, kappa_max, eps_bounds, eps_ratio=DEFAULT_EPS_RATIO):
    start = np.asarray(start, dtype=float).ravel()
    goal = np.asarray(goal, dtype=float).ravel()
    if start.shape != (3,) or goal.shape != (3,):
        raise ValueError(f'start and goal must be (x, y, heading), got {start.shape}, '
                         f'{goal.shape}')
    if not (np.all(np.isfinite(start)) and np.all(np.isfinite(goal))):
        raise ValueError(f'start={start.tolist()} and goal={goal.tolist()} must be finite')
    if not (math.isfinite(kappa_max) and kappa_max > 0):
        raise ValueError(f'kappa_max={kappa_max!r} must be a finite value > 0 [1/m]')
    chord = math.hypot(goal[0] - start[0], goal[1] - start[1])
    if chord <= 0.0:
        raise DegenerateCurveError(f'the end points of the segment coincide at ({start[0]}, '
                                   f'{start[1]}); a PH segment needs distinct end points')
    lo, hi = eps_bounds if eps_bounds is not None else (eps_ratio[0] * chord,
                                                        eps_ratio[1] * chord)
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f'eps_bounds=({lo}, {hi}) must satisfy 0 < eps_min < eps_max [m]')
    return start, goal, lo, hi


def design_segment(start, goal, kappa_max, eps_bounds=None, objective='length', grid=16,
                   zoom_levels=4, eps_ratio=DEFAULT_EPS_RATIO, rate_bound=0.0):
    """
    Return the best PH quintic from ``start`` to ``goal`` with max|kappa| <= ``kappa_max``.

    Parameters
    ----------
    start, goal : array_like, shape (3,)
        Poses (x [m], y [m], heading [rad]).
    kappa_max : float
        Curvature bound [1/m], > 0 (v^2 / (g tan(bank_max)) is the turn radius it inverts).
    eps_bounds : (float, float), optional
        Search box for both tangent lengths [m]; default ``eps_ratio`` x the chord length.
    objective : {'length', 'bending_energy'}
        What to minimize among feasible candidates.
    grid : int
        Coarse grid size per axis (>= 4).
    zoom_levels : int
        Refinement levels around the best coarse candidate.
    eps_ratio : (float, float)
        Search box relative to the chord, used when ``eps_bounds`` is None.
    rate_bound : float
        With a value > 0, candidates whose max |d kappa / ds| (screened on the search's
        samples, then checked on RATE_SAMPLES) exceeds it [1/m^2] are taken only when no
        candidate within the curvature bound meets it (issue 18: what a roll-limited vehicle
        can fly); the result's rate is then over the bound (:func:`max_abs_curvature_rate`
        tells). 0: no rate condition.

    Returns
    -------
    DesignResult

    Raises
    ------
    InfeasibleCurvatureError
        No candidate meets the bound; carries the best max|kappa| reached.
    ValueError
        Bad input (named in the message).

    """
    if objective not in OBJECTIVES:
        raise ValueError(f'objective={objective!r} is not one of {OBJECTIVES}')
    if int(grid) < 4:
        raise ValueError(f'grid={grid} must be >= 4')
    start, goal, lo, hi = _validate(start, goal, float(kappa_max), eps_bounds, eps_ratio)
    llo, lhi = math.log(lo), math.log(hi)

    bound = float(kappa_max)
    # Screening uses |kappa| on a fixed grid of the parameter (cheap, vectorized); it can only
    # under-estimate the maximum, so every candidate that is finally returned is checked with
    # the exact root-based maximum first (see `_exact_best`).
    screen_t = np.linspace(0.0, 1.0, SCREEN_POINTS)
    pool = {'w': [], 'p0': None, 'le': [], 'k': [], 'c': [], 'rate_bound': float(rate_bound)}
    penalty = RATE_PENALTY * (1.0 + math.hypot(goal[0] - start[0], goal[1] - start[1]))

    p0 = complex(start[0], start[1])
    p5 = complex(goal[0], goal[1])
    u0 = complex(math.cos(start[2]), math.sin(start[2]))
    u1 = complex(math.cos(goal[2]), math.sin(goal[2]))
    pool['p0'] = p0

    def measure(le_s, le_f):
        n = le_s.size
        # the inputs were validated once above: go straight to construction and selection
        w0, w1, w2 = select_batch(np.full(n, p0), np.exp(le_s) * u0, np.full(n, p5),
                                   np.exp(le_f) * u1)
        kmax = batch_screen_curvature(w0, w1, w2, screen_t)
        if objective == 'length':
            a0, a1, a2 = np.abs(w0) ** 2, np.abs(w1) ** 2, np.abs(w2) ** 2
            cost = (a0 + (w0 * np.conj(w1)).real + (2.0 * a1 + (w0 * np.conj(w2)).real) / 3.0
                    + (w1 * np.conj(w2)).real + a2) / 5.0
        else:
            cost = batch_bending_energy(w0, w1, w2)
        cost = cost + _tie_break(le_s, le_f, start, goal, objective)
        if rate_bound > 0.0:    # rate-feasible candidates first: a large cost for the others
            cost = cost + penalty * (batch_screen_curvature_rate(w0, w1, w2, screen_t)
                                     > rate_bound)
        pool['w'].append(np.stack([w0, w1, w2], axis=1))
        pool['le'].append(np.stack([le_s, le_f], axis=1))
        pool['k'].append(kmax)
        pool['c'].append(cost)
        return kmax, cost

    def pick(le_s, le_f, kmax, cost):
        feas = kmax <= bound
        if np.any(feas):
            i = int(np.argmin(np.where(feas, cost, np.inf)))
            return (float(le_s[i]), float(le_f[i]), float(kmax[i]), float(cost[i]), True)
        i = int(np.argmin(kmax))
        return (float(le_s[i]), float(le_f[i]), float(kmax[i]), float(cost[i]), False)

    axis = np.linspace(llo, lhi, int(grid))
    gs, gf = np.meshgrid(axis, axis, indexing='ij')
    le_s, le_f = gs.ravel(), gf.ravel()
    best = pick(le_s, le_f, *measure(le_s, le_f))
    step = (lhi - llo) / (int(grid) - 1)
    offsets = np.linspace(-1.0, 1.0, 7)
    for _ in range(int(zoom_levels)):
        cs = np.clip(best[0] + step * offsets, llo, lhi)
        cf = np.clip(best[1] + step * offsets, llo, lhi)
        zs, zf = np.meshgrid(cs, cf, indexing='ij')
        zs, zf = zs.ravel(), zf.ravel()
        cand = pick(zs, zf, *measure(zs, zf))
        if (cand[4] and (not best[4] or cand[3] < best[3])) or \
                (not cand[4] and not best[4] and cand[2] < best[2]):
            best = cand
        step *= ZOOM_SHRINK
    return _exact_best(pool, bound)


#: Each zoom level's grid step relative to the previous level's.
ZOOM_SHRINK = 1.0 / 3.0
#: Weight of the tie-break on the tangent lengths (module docstring, Ties) [-].
TIE_BREAK = 1e-8


def _tie_break(log_eps_s, log_eps_f, start, goal, objective):
    """
    Return the tie-break added to the cost of candidates (module docstring, Ties).

    TIE_BREAK x scale x ((ln eps_s/c)^2 + 2 (ln eps_f/c)^2) for arrays of ln eps, c the chord,
    scale c [m] for the length and 1/c [1/m] for the bending energy (the objective's unit).
    The weight 2 on the goal side makes the term asymmetric, so that (a, b) and (b, a) never
    tie.
    """
    log_c = math.log(math.hypot(goal[0] - start[0], goal[1] - start[1]))
    scale = math.exp(log_c) if objective == 'length' else math.exp(-log_c)
    return TIE_BREAK * scale * ((log_eps_s - log_c) ** 2 + 2.0 * (log_eps_f - log_c) ** 2)


#: Parameter samples per segment for the screening of max|kappa| in the search.
SCREEN_POINTS = 65


def batch_screen_curvature(w0, w1, w2, t):
    """Max over the samples t of |kappa| [1/m] for many segments (a lower bound of the max)."""
    num, sig = batch_curvature_polys(w0, w1, w2)
    tt = np.broadcast_to(t, (num.shape[0], t.size))
    s = polyval_rows(sig, tt)
    with np.errstate(divide='ignore', invalid='ignore'):
        k = np.abs(polyval_rows(num, tt)) / s ** 2
    return np.where(np.min(s, axis=1) > 0, np.max(k, axis=1), np.inf)


def batch_screen_curvature_rate(w0, w1, w2, t):
    """Max over the samples t of |d kappa / ds| [1/m^2] for many segments (a lower bound)."""
    num, sig = batch_curvature_polys(w0, w1, w2)
    dnum = np.stack([num[:, 1], 2.0 * num[:, 2]], axis=-1)
    dsig = sig[:, 1:] * np.arange(1, 5)
    tt = np.broadcast_to(t, (num.shape[0], t.size))
    s = polyval_rows(sig, tt)
    with np.errstate(divide='ignore', invalid='ignore'):
        r = np.abs(polyval_rows(dnum, tt) * s - 2.0 * polyval_rows(num, tt)
                   * polyval_rows(dsig, tt)) / s ** 4
    return np.where(np.min(s, axis=1) > 0, np.max(r, axis=1), np.inf)


#: Cost added (per metre of chord, plus one) to a candidate screened over the rate bound: it
#: sorts after every candidate within it.
RATE_PENALTY = 1e6
#: Candidates within both bounds on the screen whose rate is checked densely before the best
#: one within the curvature bound alone is taken.
RATE_CHECKS = 32


def _exact_best(pool, bound):
    """
    Return the DesignResult of the best candidate whose EXACT max|kappa| meets the bound.

    Candidates screened feasible are checked in order of cost, 16 at a time, with the exact
    root-based maximum; when none passes, InfeasibleCurvatureError reports the exact maximum of
    the least-curved candidate. With a rate bound in the pool, the first of them whose dense
    max |d kappa / ds| meets it is returned (RATE_CHECKS tried), else the first one.

    """
    w = np.concatenate(pool['w'])
    le = np.concatenate(pool['le'])
    k = np.concatenate(pool['k'])
    c = np.concatenate(pool['c'])
    evaluations = k.size
    order = np.flatnonzero(k <= bound)
    order = order[np.argsort(c[order], kind='stable')]
    rate_bound = pool['rate_bound']
    first, checks = None, 0

    def result(i, km):
        curve = PHQuintic(complex(pool['p0']), *(complex(v) for v in w[i]))
        es, ef = np.exp(le[i])
        return DesignResult(curve, float(es), float(ef), float(km), curve.length, evaluations)

    for chunk in range(0, order.size, 16):
        idx = order[chunk:chunk + 16]
        exact = batch_max_abs_curvature(w[idx, 0], w[idx, 1], w[idx, 2])
        for j in np.flatnonzero(exact <= bound):
            found = result(idx[j], exact[j])
            if not rate_bound > 0.0:
                return found
            first = first or found
            if checks >= RATE_CHECKS:
                return first
            checks += 1
            if max_abs_curvature_rate(found.curve) <= rate_bound:
                return found
    if first is not None:
        return first
    i = int(np.argmin(k))
    exact = float(batch_max_abs_curvature(w[i:i + 1, 0], w[i:i + 1, 1], w[i:i + 1, 2])[0])
    raise InfeasibleCurvatureError(exact, bound, tuple(np.exp(le[i])))


def start_curvature(curve):
    """Return kappa(0) = 4 Im(conj(w0) w1) / |w0|^4 [1/m] (from kappa = 2 Im(conj(w) w')/|w|^4)."""
    return 4.0 * (curve.w0.conjugate() * curve.w1).imag / abs(curve.w0) ** 4


def end_curvature(curve):
    """Return kappa(1) = 4 Im(conj(w1) w2) / |w2|^4 [1/m] (w(1) = w2, w'(1) = 2 (w2 - w1))."""
    return 4.0 * (curve.w1.conjugate() * curve.w2).imag / abs(curve.w2) ** 4


#: Relative rounding allowed on the bound by the G2 designs: a segment that must start (or
#: end) at kappa = kappa_max exactly evaluates its maximum there as kappa_max (1 + 2e-16).
G2_ROUNDING = 1e-12

#: Parameter samples of the curvature-rate check of a transition segment.
RATE_SAMPLES = 1025


def max_abs_curvature_rate(curve, samples=RATE_SAMPLES):
    """
    Return max |d kappa / ds| [1/m^2] of a segment, on ``samples`` parameter values.

    With kappa = N / sigma^2 (N = 2 Im(conj(w) w'), sigma = |w|^2 = ds/dt):
    d kappa / ds = (N' sigma - 2 N sigma') / sigma^4. A sampled maximum (a lower bound of the
    true one); :func:`design_transition` keeps a margin below the bound for that reason.
    """
    num, sig = curve._curvature_polys()
    poly = np.polynomial.polynomial
    t = np.linspace(0.0, 1.0, int(samples))
    n, dn = poly.polyval(t, num), poly.polyval(t, poly.polyder(num))
    s, ds = poly.polyval(t, sig), poly.polyval(t, poly.polyder(sig))
    return float(np.max(np.abs((dn * s - 2.0 * n * ds) / s ** 4)))


_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


def ramp_end(start, kappa_start, kappa_end, length):
    """
    Return the pose (x, y, heading) at the end of a linear curvature ramp (a clothoid arc).

    kappa(s) = kappa_start + (kappa_end - kappa_start) s / L, so the heading is
    theta(s) = theta0 + kappa_start s + (kappa_end - kappa_start) s^2 / (2 L) and the position
    the integral of (cos theta, sin theta), here by 24-point Gauss-Legendre (exact to
    rounding for the short ramps of a transition: theta changes by < 0.3 rad).
    """
    x0, y0, th0 = (float(v) for v in start)
    s = 0.5 * length * (_GL_X + 1.0)
    w = 0.5 * length * _GL_W
    th = th0 + kappa_start * s + (kappa_end - kappa_start) * s * s / (2.0 * length)
    return np.array([x0 + float(w @ np.cos(th)), y0 + float(w @ np.sin(th)),
                     th0 + 0.5 * (kappa_start + kappa_end) * length])


#: A transition is designed for this fraction of kappa_rate_max: the PH quintic fitted to a
#: linear ramp peaks about 0.1 % above the ramp's rate (seen on 25 replans of the evaluation),
#: and the sampled check must stay below the bound.
TRANSITION_RATE_FRACTION = 0.9
#: [m] shortest transition segment.
TRANSITION_MIN_LENGTH = 1.0


@dataclass(frozen=True)
class Transition:
    """
    A curvature-transition segment: kappa(0) = kappa_start, kappa(1) = kappa_end exactly.

    Attributes
    ----------
    curve : PHQuintic
    end : ndarray, shape (3,)
        Its end pose (x, y, heading) [m, m, rad].
    max_curvature : float
        Exact max|kappa| [1/m].
    max_curvature_rate : float
        Sampled max |d kappa / ds| [1/m^2] (:func:`max_abs_curvature_rate`).

    """

    curve: PHQuintic
    end: np.ndarray
    max_curvature: float
    max_curvature_rate: float


def design_transition(start, kappa_start, kappa_end, kappa_max, kappa_rate_max):
    """
    Return a short PH quintic that takes the curvature from ``kappa_start`` to ``kappa_end``.

    Ours (the paper's joins are G1, ERRATA 2.3): a replan that must start with the curvature
    the UAV flies, where one PH quintic to the next pose cannot (:func:`design_segment_g2`
    finds nothing within kappa_max), starts with this segment instead. Its end pose is the end
    of a linear curvature ramp of length L = |kappa_end - kappa_start| /
    (TRANSITION_RATE_FRACTION kappa_rate_max) (:func:`ramp_end`), and its two tangent lengths
    are solved (2-D least squares, from eps = L) so that kappa(0) and kappa(1) match exactly
    (G2 at both ends: the next segment is designed G2 with kappa_end).

    Returns
    -------
    Transition or None
        None when the end curvatures cannot be matched to 1e-9 1/m relative, or the segment
        breaks max|kappa| <= kappa_max or max |d kappa / ds| <= kappa_rate_max.

    """
    k0, k1 = float(kappa_start), float(kappa_end)
    if not (math.isfinite(k0) and math.isfinite(k1) and abs(k0) <= kappa_max
            and abs(k1) <= kappa_max and kappa_rate_max > 0):
        return None
    length = max(abs(k1 - k0) / (TRANSITION_RATE_FRACTION * kappa_rate_max),
                 TRANSITION_MIN_LENGTH)
    return _fit_g2(start, ramp_end(start, k0, k1, length), k0, k1, length, kappa_max,
                   kappa_rate_max)


def design_segment_g2(start, goal, kappa_max, kappa_start, eps_bounds=None,
                      objective='length', grid=24, eps_ratio=DEFAULT_EPS_RATIO, rate_bound=0.0):
    """
    Like :func:`design_segment`, with the extra condition kappa(0) = ``kappa_start``.

    This makes the join with a path the UAV is already turning on curvature continuous (G2),
    which the paper's G1 joins are not. Of the two tangent lengths, eps_f is solved for each
    eps_s on a grid so that kappa(0) matches (sign changes along eps_f, then a Brent root), and
    the feasible solution of least cost is kept (with ``rate_bound`` > 0, of those within
    max |d kappa / ds| <= rate_bound when there are any, as in :func:`design_segment`).

    Returns
    -------
    DesignResult or None
        None when no tangent lengths in the box give G2 within the bound; the caller then
        falls back to G1 and reports the curvature jump.

    """
    if not math.isfinite(kappa_start):
        raise ValueError(f'kappa_start={kappa_start!r} must be finite [1/m]')
    start, goal, lo, hi = _validate(start, goal, float(kappa_max), eps_bounds, eps_ratio)
    if abs(kappa_start) > kappa_max:
        return None
    p0 = complex(start[0], start[1])
    p5 = complex(goal[0], goal[1])
    d0u = complex(math.cos(start[2]), math.sin(start[2]))
    d1u = complex(math.cos(goal[2]), math.sin(goal[2]))
    axis = np.exp(np.linspace(math.log(lo), math.log(hi), int(grid)))
    gs, gf = np.meshgrid(axis, axis, indexing='ij')
    n = gs.size

    def gap(es, ef):
        """kappa(0) - kappa_start of the selected interpolant, for arrays of (eps_s, eps_f)."""
        m = es.size
        w0, w1, _ = select_batch(np.full(m, p0), es * d0u, np.full(m, p5), ef * d1u)
        return 4.0 * (np.conj(w0) * w1).imag / np.abs(w0) ** 4 - kappa_start

    g = gap(gs.ravel(), gf.ravel()).reshape(gs.shape)
    # every sign change of the gap along eps_f, row by row; one root in each (Illinois)
    i, j = np.nonzero((g[:, :-1] == 0.0) | (g[:, :-1] * g[:, 1:] < 0))
    if i.size == 0:
        return None
    es = axis[i]
    ef = _roots_in_brackets(lambda k, e: gap(es[k], e), axis[j], axis[j + 1], g[i, j],
                            g[i, j + 1])
    m = es.size
    w0, w1, w2 = select_batch(np.full(m, p0), es * d0u, np.full(m, p5), ef * d1u)
    k0 = 4.0 * (np.conj(w0) * w1).imag / np.abs(w0) ** 4
    # a bracket across a switch of the selected interpolant holds no root: its end is refused
    ok = np.isfinite(ef) & (np.abs(k0 - kappa_start) <= 1e-9 * max(1.0, abs(kappa_start)))
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return None
    km = batch_max_abs_curvature(w0[idx], w1[idx], w2[idx])
    feas = km <= kappa_max * (1.0 + G2_ROUNDING)
    idx, km = idx[feas], km[feas]
    if idx.size == 0:
        return None
    a0, a1, a2 = w0[idx], w1[idx], w2[idx]
    if objective == 'length':
        cost = (np.abs(a0) ** 2 + (a0 * np.conj(a1)).real
                + (2.0 * np.abs(a1) ** 2 + (a0 * np.conj(a2)).real) / 3.0
                + (a1 * np.conj(a2)).real + np.abs(a2) ** 2) / 5.0
    else:
        cost = batch_bending_energy(a0, a1, a2)
    cost = cost + _tie_break(np.log(es[idx]), np.log(ef[idx]), start, goal, objective)
    order = np.argsort(cost, kind='stable')

    def result(k):
        c = PHQuintic(p0, complex(w0[idx[k]]), complex(w1[idx[k]]), complex(w2[idx[k]]))
        return DesignResult(c, float(es[idx[k]]), float(ef[idx[k]]), float(km[k]), c.length,
                            n + 60 * idx.size)

    # the cheapest within the rate bound when there is one, else the cheapest
    for k in order:
        r = result(k)
        if not breaks_rate_bound(r.curve, rate_bound):
            return r
    return result(order[0])


#: Iterations of :func:`_roots_in_brackets` at most (Illinois converges in about ten).
ROOT_ITERATIONS = 100


def _roots_in_brackets(f, a, b, fa, fb, xtol=1e-12, rtol=1e-14):
    """
    Return one root of ``f`` in each bracket [a_k, b_k] with f(a_k) f(b_k) <= 0, vectorized.

    ``f(k, x)`` evaluates the functions of brackets ``k`` (an index array) at ``x``. The
    Illinois variant of regula falsi, to |b - a| <= xtol + rtol |x| (brentq's tolerances);
    a root at a bracket end is that end. A function that jumps across zero instead of
    crossing it converges to the jump; the caller checks the value there.
    """
    a, b, fa, fb = (np.array(v, dtype=float) for v in (a, b, fa, fb))
    root = np.where(fa == 0.0, a, np.where(fb == 0.0, b, np.nan))
    active = np.flatnonzero(np.isnan(root))
    for _ in range(ROOT_ITERATIONS):
        if active.size == 0:
            break
        A, B, FA, FB = a[active], b[active], fa[active], fb[active]
        c = B - FB * (B - A) / (FB - FA)
        lo, hi = np.minimum(A, B), np.maximum(A, B)
        c = np.where((c > lo) & (c < hi), c, 0.5 * (A + B))
        fc = f(active, c)
        flip = fc * FB < 0.0             # the root is between b and c: a takes b's place
        a[active] = np.where(flip, B, A)
        fa[active] = np.where(flip, FB, 0.5 * FA)
        b[active], fb[active] = c, fc
        done = (fc == 0.0) | (np.abs(c - a[active]) <= xtol + rtol * np.abs(c)) | \
            ~np.isfinite(fc)
        root[active[done]] = c[done]
        active = active[~done]
    root[active] = b[active]
    return root


def breaks_rate_bound(curve, rate_bound):
    """Return whether a segment breaks a curvature-rate bound (never when it is 0)."""
    return rate_bound > 0.0 and max_abs_curvature_rate(curve) > rate_bound


#: Bracket growth factors tried around a tangent length by :func:`design_near_g2`.
NEAR_G2_BRACKETS = (1.02, 1.05, 1.1, 1.2, 1.4, 1.8)


def design_near_g2(start, goal, kappa_max, kappa_start, eps_start, eps_goal, rate_bound=0.0):
    """
    Return the G2 quintic nearest a given design: kappa(0) = ``kappa_start``, or None.

    Ours (issue 18): the unconstrained design of a segment (:func:`design_segment`) is the
    shortest within the bound; when its start curvature is already close to the one asked
    for, the G2 segment of least cost lies next to it on the one-parameter family
    kappa(0) = kappa_start. Keeping one tangent length of the design and solving the other
    (a Brent root in a bracket grown around it) finds that neighbour without the grid of
    :func:`design_segment_g2`, whose coarse sampling of the family costs up to a few per cent
    of length. Both choices (keep eps_s, keep eps_f) are tried; the shorter one within
    max|kappa| <= kappa_max (exact) is returned (with ``rate_bound`` > 0, one within
    max |d kappa / ds| <= rate_bound first).

    """
    from ph_planner.quintic import ph_hermite

    k = float(kappa_start)
    if not math.isfinite(k) or abs(k) > kappa_max:
        return None
    found = []
    for keep_start in (True, False):
        def curve_for(e, keep_start=keep_start):
            return ph_hermite(start, goal, eps_start, e) if keep_start else \
                ph_hermite(start, goal, e, eps_goal)

        def gap(e, curve_for=curve_for):
            return start_curvature(curve_for(e)) - k

        e0 = eps_goal if keep_start else eps_start
        try:
            g0 = gap(e0)
            root = e0 if g0 == 0.0 else None
            for end in (e for f in NEAR_G2_BRACKETS for e in (e0 / f, e0 * f)):
                if root is None and gap(end) * g0 < 0.0:
                    root = brentq(gap, min(e0, end), max(e0, end), xtol=1e-12, rtol=1e-14)
            if root is None:
                continue
            c = curve_for(root)
        except (ValueError, ArithmeticError):
            continue
        if abs(start_curvature(c) - k) > 1e-9 * max(1.0, abs(k)):
            continue
        km = float(c.max_abs_curvature()[0])
        if km <= kappa_max * (1.0 + G2_ROUNDING):
            es, ef = (eps_start, root) if keep_start else (root, eps_goal)
            found.append(DesignResult(c, es, ef, km, c.length, 0))
    return min(found, key=lambda r: (breaks_rate_bound(r.curve, rate_bound), r.length)) \
        if found else None


#: Newton steps of :func:`_newton_2d` at most, and its residual tolerance (the residuals are
#: curvature errors times the segment's length, dimensionless).
NEWTON_STEPS = 30
NEWTON_TOL = 1e-13


def _newton_2d(residual, centre, half_width):
    """
    Return a root (x0, x1) of the 2-vector ``residual`` in the box centre +- half_width, or None.

    Newton's method from (centre, centre) with a forward-difference Jacobian; None when a step
    leaves the box, the Jacobian is singular, or NEWTON_STEPS pass without the residual
    falling under NEWTON_TOL (the caller then solves the bounded least squares).
    """
    x = np.full(2, float(centre))
    r = np.asarray(residual(x))
    for _ in range(NEWTON_STEPS):
        if np.max(np.abs(r)) <= NEWTON_TOL:
            return x
        h = 1e-7 * np.maximum(1.0, np.abs(x))
        jac = np.empty((2, 2))
        for i in range(2):
            xh = x.copy()
            xh[i] += h[i]
            jac[:, i] = (np.asarray(residual(xh)) - r) / h[i]
        try:
            step = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            return None
        x = x + step
        if not (np.all(np.isfinite(x)) and np.all(np.abs(x - centre) <= half_width)):
            return None
        r = np.asarray(residual(x))
    return x if np.max(np.abs(r)) <= NEWTON_TOL else None


def _fit_g2(start, end, k0, k1, length, kappa_max, kappa_rate_max):
    """Return the PH quintic start -> end with kappa(0) = k0, kappa(1) = k1, or None."""
    from scipy.optimize import least_squares

    from ph_planner.quintic import ph_hermite

    def residual(le):
        c = ph_hermite(start, end, math.exp(le[0]), math.exp(le[1]))
        return [(start_curvature(c) - k0) * length, (end_curvature(c) - k1) * length]

    guess = math.log(length)
    try:
        x = _newton_2d(residual, guess, 2.0)
        if x is None:      # Newton left the box or stalled: the bounded least squares
            x = least_squares(residual, [guess, guess], xtol=1e-15, ftol=1e-15, gtol=1e-15,
                              bounds=([guess - 2.0, guess - 2.0],
                                      [guess + 2.0, guess + 2.0])).x
        curve = ph_hermite(start, end, math.exp(x[0]), math.exp(x[1]))
    except (ValueError, ArithmeticError):
        return None
    tol = 1e-9 * max(kappa_max, 1e-12)
    if abs(start_curvature(curve) - k0) > tol or abs(end_curvature(curve) - k1) > tol:
        return None
    km = float(curve.max_abs_curvature()[0])
    if km > kappa_max * (1.0 + G2_ROUNDING):
        return None
    rate = max_abs_curvature_rate(curve)
    if rate > kappa_rate_max:
        return None
    return Transition(curve, end, km, rate)
