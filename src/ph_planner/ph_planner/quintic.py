"""
Planar Pythagorean-Hodograph (PH) quintics in complex form, one at a time or in batches.

Symbols follow the paper (section 2.2) and ERRATA.md: points are complex numbers z = x + iy, the
hodograph is r'(t) = w(t)^2 with w(t) = w0 (1-t)^2 + 2 w1 (1-t) t + w2 t^2, the parametric speed
is sigma(t) = |w(t)|^2, and the curve is the Bézier quintic (2) with control points P0..P5.

Every quantity here is closed form: length and arc length are polynomials, curvature is a ratio
of polynomials, and its extrema are the real roots of a quintic. The only iterative step is the
inverse arc-length map t(s), which is a safeguarded Newton solve of the monotone quintic s(t).

Two implementations share one set of formulas: :class:`PHQuintic` here (scalar, plain
``complex`` arithmetic, for single calls where numpy's per-call overhead would dominate) and
:class:`ph_planner.quintic_batch.PHBatch` (numpy arrays over many segments); both stand on
the polynomial layer :mod:`ph_planner.poly`. The tests check that they agree.

References
----------
R. T. Farouki and C. A. Neff, "Hermite interpolation by Pythagorean hodograph quintics",
Math. Comp. 64 (1995) 1589-1609.
R. T. Farouki, *Pythagorean-Hodograph Curves: Algebra and Geometry Inseparable*, Springer 2008,
chapters 17 and 25.

"""

import cmath
from dataclasses import dataclass
import math

import numpy as np

from ph_planner.poly import (
    B2M_5,
    GL_T,
    GL_W,
    polyval_rows,
    quadratic_roots_01,
    real_roots_01,
)

#: A parametric speed below this fraction of the mean speed counts as a cusp (w(t) = 0).
CUSP_RTOL = 1e-9
#: A Newton step of t(s) shorter than this ends the solve: 4 ulps of t in [0.5, 1] (a 1e-16
#: test could never pass where rounding makes t alternate between two neighbours).
T_STEP_TOL = 4.5e-16

class DegenerateCurveError(ValueError):
    """The Hermite data have no regular PH interpolant (zero tangent length or coincident ends)."""


# --------------------------------------------------------------------------------------------
# Scalar formulas
# --------------------------------------------------------------------------------------------

def _sqrt_branch(d):
    """
    Principal complex square root in the ERRATA's real form.

    u = sqrt((|d| + dx)/2), v = sign(dy) sqrt((|d| - dx)/2). This is the corrected (3)/(4):
    the paper prints dx^2 + dy^2 without its square root and a stray factor 5 (ERRATA 2.2).

    """
    return cmath.sqrt(d)


def hermite_coefficients(p0, d0, p5, d1):
    """
    Return the four (w0, w1, w2) triples that interpolate the first-order Hermite data.

    Parameters
    ----------
    p0, p5 : complex
        End points [m].
    d0, d1 : complex
        End derivatives r'(0), r'(1) [m]: unit tangent times tangent length (eps).

    Returns
    -------
    list of tuple of complex
        Four (w0, w1, w2), one per choice of the two signs.

    Notes
    -----
    Corrected (3)-(5) of the paper (ERRATA 2.2): w0 = sqrt(d0), w2 = +-sqrt(d1) and
    w1 = -3/4 (w0 + w2) +- 1/4 sqrt(120 (p5 - p0) - 15 (d0 + d1) + 10 w0 w2).
    Flipping the sign of all of w0, w1, w2 gives the same curve, so w0 keeps one sign.

    """
    w0 = _sqrt_branch(d0)
    out = []
    for s2 in (1.0, -1.0):
        w2 = s2 * _sqrt_branch(d1)
        root = cmath.sqrt(120.0 * (p5 - p0) - 15.0 * (d0 + d1) + 10.0 * w0 * w2)
        for s1 in (1.0, -1.0):
            w1 = -0.75 * (w0 + w2) + 0.25 * s1 * root
            out.append((w0, w1, w2))
    return out


def _turning(w0, w1, w2):
    """
    Return (signed total turning, absolute turning) of the tangent [rad], exactly.

    The tangent angle is 2 arg w(t) and the curvature has the sign of
    N(t) = 2 Im(conj(w) w'), a quadratic. Split [0, 1] at the real roots of Im w(t) and of
    N(t): on each piece w(t) stays in one closed half-plane, where arg is single-valued ([0, pi]
    above the real axis, [-pi, 0] below), and the tangent turns one way only. The turning of a
    piece is then twice its end-to-end arg difference in that branch; the signed total is the
    sum over pieces (the integral of kappa ds) and the absolute one the sum of magnitudes (the
    integral of |kappa| ds).

    """
    a0, a1, a2 = w0, 2.0 * (w1 - w0), w0 - 2.0 * w1 + w2   # w(t) = a0 + a1 t + a2 t^2
    # N(t) = n0 + n1 t + n2 t^2 (its cubic term vanishes)
    n0 = 2.0 * (a0.conjugate() * a1).imag
    n1 = 4.0 * (a0.conjugate() * a2).imag
    n2 = 2.0 * (a1.conjugate() * a2).imag
    ts = quadratic_roots_01(a2.imag, a1.imag, a0.imag, [0.0, 1.0])
    quadratic_roots_01(n2, n1, n0, ts)
    ts.sort()
    atan2 = math.atan2    # not cmath.phase: it raises OverflowError on subnormal parts
    total = absolute = 0.0
    pa = abs(atan2(a0.imag, a0.real))
    ta = 0.0
    for tb in ts[1:]:
        tm = 0.5 * (ta + tb)
        side = a0.imag + (a1.imag + a2.imag * tm) * tm
        zb = a0 + (a1 + a2 * tb) * tb
        pb = abs(atan2(zb.imag, zb.real))
        if side != 0.0:
            d = (pb - pa) if side > 0.0 else (pa - pb)
            total += d
            absolute += d if d >= 0.0 else -d
        pa, ta = pb, tb
    return 2.0 * total, 2.0 * absolute


@dataclass(frozen=True)
class PHQuintic:
    """
    One PH quintic segment, r(t) for t in [0, 1].

    Attributes
    ----------
    p0 : complex
        Start point [m].
    w0, w1, w2 : complex
        Bernstein coefficients of the preimage w(t) [sqrt(m)].

    """

    p0: complex
    w0: complex
    w1: complex
    w2: complex

    # ---- construction ---------------------------------------------------------------------

    @classmethod
    def from_control_points(cls, control_points):
        """
        Recover the PH form from six Bézier control points, shape (6, 2).

        Raises
        ------
        ValueError
            The points are not the control polygon of a PH quintic (to 1e-9 relative).

        Notes
        -----
        From the recurrences of section 2.2: w0^2 = 5 (P1 - P0), w0 w1 = 5 (P2 - P1),
        2 w1^2 + w0 w2 = 15 (P3 - P2); P4 and P5 are then checked.

        """
        cp = np.asarray(control_points, dtype=float)
        if cp.shape != (6, 2) or not np.all(np.isfinite(cp)):
            raise ValueError(f'control_points must be a finite (6, 2) array, got shape '
                             f'{cp.shape}' + ('' if cp.shape != (6, 2) else ' with non-finite '
                                              'entries'))
        z = [complex(x, y) for x, y in cp]
        w0 = cmath.sqrt(5.0 * (z[1] - z[0]))
        if w0 == 0:
            raise ValueError('control_points: P1 == P0, the start tangent is zero')
        w1 = 5.0 * (z[2] - z[1]) / w0
        w2 = (15.0 * (z[3] - z[2]) - 2.0 * w1 * w1) / w0
        curve = cls(z[0], w0, w1, w2)
        scale = max(abs(z[5] - z[0]), abs(z[1] - z[0]), 1e-300)
        err = float(np.max(np.abs(curve.control_points - cp)))
        if err > 1e-9 * scale:
            raise ValueError(f'control_points are not a PH quintic (mismatch {err:.3g} m)')
        return curve

    # ---- geometry ---------------------------------------------------------------------------

    @property
    def control_points(self):
        """Bézier control points P0..P5 of (2), shape (6, 2) [m] (corrected P3, ERRATA)."""
        w0, w1, w2 = self.w0, self.w1, self.w2
        p = [self.p0]
        p.append(p[-1] + w0 * w0 / 5.0)
        p.append(p[-1] + w0 * w1 / 5.0)
        p.append(p[-1] + (2.0 * w1 * w1 + w0 * w2) / 15.0)
        p.append(p[-1] + w1 * w2 / 5.0)
        p.append(p[-1] + w2 * w2 / 5.0)
        return np.array([[q.real, q.imag] for q in p])

    @property
    def end_point(self):
        cp = self.control_points[5]
        return complex(cp[0], cp[1])

    def _w(self, t):
        t = np.asarray(t, dtype=float)
        s = 1.0 - t
        return self.w0 * s * s + 2.0 * self.w1 * s * t + self.w2 * t * t

    def _dw(self, t):
        t = np.asarray(t, dtype=float)
        return 2.0 * (self.w1 - self.w0) * (1.0 - t) + 2.0 * (self.w2 - self.w1) * t

    def point(self, t):
        """Return r(t) as an array [..., 2] [m] (de Casteljau-free Bernstein evaluation)."""
        t = np.asarray(t, dtype=float)
        cp = self.control_points
        s = 1.0 - t
        basis = np.stack([math.comb(5, k) * s ** (5 - k) * t ** k for k in range(6)], axis=-1)
        return basis @ cp

    def hodograph(self, t):
        """Return r'(t) = w(t)^2 as an array [..., 2] [m]."""
        h = self._w(t) ** 2
        return np.stack([h.real, h.imag], axis=-1)

    def unit_tangent(self, t):
        h = self._w(t) ** 2
        h = h / np.abs(h)
        return np.stack([h.real, h.imag], axis=-1)

    def heading(self, t):
        """Return the tangent angle [rad] in (-pi, pi], REP-103 (from +x, anticlockwise)."""
        return np.angle(self._w(t) ** 2)

    @property
    def sigma_coefficients(self):
        """Bernstein coefficients of sigma(t) = |w(t)|^2, degree 4 [m] (ERRATA closed forms)."""
        w0, w1, w2 = self.w0, self.w1, self.w2
        return np.array([abs(w0) ** 2, (w0 * w1.conjugate()).real,
                         (2.0 * abs(w1) ** 2 + (w0 * w2.conjugate()).real) / 3.0,
                         (w1 * w2.conjugate()).real, abs(w2) ** 2])

    def sigma(self, t):
        """Return the parametric speed, |r'(t)| = |w(t)|^2 [m]."""
        return np.abs(self._w(t)) ** 2

    @property
    def arc_length_coefficients(self):
        """Bernstein coefficients of s(t), degree 5: s_k = (1/5) sum_{j<k} sigma_j [m]."""
        return np.concatenate([[0.0], np.cumsum(self.sigma_coefficients) / 5.0])

    @property
    def length(self):
        """Total arc length [m]: the sum of the sigma coefficients over 5."""
        return float(np.sum(self.sigma_coefficients) / 5.0)

    def arc_length(self, t):
        """Return s(t) = integral of sigma from 0 to t [m], a quintic in t."""
        t = np.asarray(t, dtype=float)
        coeffs = B2M_5 @ self.arc_length_coefficients
        return np.polynomial.polynomial.polyval(t, coeffs)

    def curvature(self, t):
        """
        Return the signed curvature kappa(t) [1/m], positive when turning anticlockwise.

        Notes
        -----
        kappa = 2 Im(conj(w) w') / |w|^4 (ERRATA 2.2, closed forms).

        """
        w = self._w(t)
        return 2.0 * (np.conj(w) * self._dw(t)).imag / np.abs(w) ** 4

    def _curvature_polys(self):
        """Power coefficients (low first) of N(t) = 2 Im(conj(w) w') and sigma(t)."""
        a = np.array([self.w0, 2.0 * (self.w1 - self.w0), self.w0 - 2.0 * self.w1 + self.w2])
        da = np.array([a[1], 2.0 * a[2]])
        num = 2.0 * np.polynomial.polynomial.polymul(np.conj(a), da).imag[:3]
        sig = np.polynomial.polynomial.polymul(np.conj(a), a).real
        return num, sig

    def max_abs_curvature(self):
        """
        Return (max |kappa| [1/m], t at which it occurs), exactly.

        Notes
        -----
        kappa = N / sigma^2 with N quadratic and sigma quartic, so d kappa / dt = 0 where
        N' sigma - 2 N sigma' = 0, a quintic; its real roots in (0, 1) and the two ends are the
        only candidates. A cusp (sigma = 0 somewhere) gives an infinite maximum.

        """
        num, sig = self._curvature_polys()
        P = np.polynomial.polynomial
        crit = P.polysub(P.polymul(P.polyder(num), sig), 2.0 * P.polymul(num, P.polyder(sig)))
        ts = np.concatenate([[0.0, 1.0], real_roots_01(crit[::-1])])
        s = P.polyval(ts, sig)
        if np.min(s) <= CUSP_RTOL * max(self.length, 1e-300):
            return math.inf, float(ts[np.argmin(s)])
        k = np.abs(P.polyval(ts, num) / s ** 2)
        i = int(np.argmax(k))
        return float(k[i]), float(ts[i])

    @property
    def total_turning(self):
        """Total signed turning of the tangent [rad]: the integral of kappa ds."""
        return _turning(self.w0, self.w1, self.w2)[0]

    @property
    def absolute_turning(self):
        """Total absolute turning of the tangent [rad]: the integral of |kappa| ds."""
        return _turning(self.w0, self.w1, self.w2)[1]

    @property
    def rotation_index(self):
        """
        Absolute rotation index: the integral of |kappa| ds over 2 pi.

        This is the "absolute rotation number" by which Farouki & Neff (1995) identify the
        good interpolant: it counts every loop and every inflection, so the four interpolants
        rarely tie (ties go to the least bending energy).

        """
        return _turning(self.w0, self.w1, self.w2)[1] / (2.0 * math.pi)

    @property
    def bending_energy(self):
        """
        Elastic bending energy, the integral of kappa^2 ds [1/m].

        Notes
        -----
        = integral of N(t)^2 / sigma(t)^3 dt over [0, 1]; evaluated with a 48-point
        Gauss-Legendre rule (a closed form exists through the roots of sigma, but the
        quadrature is exact to ~1e-13 for regular curves and far simpler).

        """
        num, sig = self._curvature_polys()
        P = np.polynomial.polynomial
        s = P.polyval(GL_T, sig)
        if np.min(s) <= 0.0:
            return math.inf
        return float(np.sum(GL_W * P.polyval(GL_T, num) ** 2 / s ** 3))

    def parameter_at(self, s):
        """
        Return t(s), the inverse of the arc-length map, for s in [0, length] [m].

        Safeguarded Newton on the monotone quintic s(t) - s* (derivative sigma(t) > 0), kept
        inside a shrinking bracket, to |s(t) - s*| <= 1e-13 x the length.

        """
        return parameter_at(self.arc_length_coefficients[None, :],
                             np.atleast_1d(np.asarray(s, dtype=float))[None, :],
                             (self.w0, self.w1, self.w2)).reshape(np.shape(s))

    def evaluate(self, s):
        """Return (x, y, heading, curvature) at arc lengths s [m] of this segment."""
        t = self.parameter_at(np.clip(s, 0.0, self.length))
        xy = self.point(t)
        return xy[..., 0], xy[..., 1], self.heading(t), self.curvature(t)


def parameter_at(s_coeffs, s_target, w=None, iterations=60):
    """
    Vectorized t(s) for segments with arc-length Bernstein coefficients ``s_coeffs`` (m, 6).

    ``s_target`` has shape (m, k). Returns t with shape (m, k).

    """
    m5 = B2M_5
    power = s_coeffs @ m5.T                     # (m, 6) power coefficients, low first
    dpower = power[:, 1:] * np.arange(1, 6)     # derivative, low first (m, 5)
    total = s_coeffs[:, -1:]                    # (m, 1)
    target = np.clip(s_target, 0.0, total)
    lo = np.zeros_like(target)
    hi = np.ones_like(target)
    t = np.where(total > 0, target / np.where(total > 0, total, 1.0), 0.0)
    # |s(t) - s*| <= 1e-13 s_total is far inside the 1e-9 relative target; Newton from the
    # chord-proportional start gets there in a handful of steps (quadratic convergence).
    tol = 1e-13 * np.maximum(total, 1e-300)
    for _ in range(iterations):
        f = polyval_rows(power, t) - target
        if np.all(np.abs(f) <= tol):
            break
        lo = np.where(f < 0, t, lo)
        hi = np.where(f >= 0, t, hi)
        df = polyval_rows(dpower, t)
        step = np.where(df > 0, f / np.where(df > 0, df, 1.0), 0.0)
        t_new = t - step
        # converged entries keep their t: a bisection there (f = 0 puts t on the bracket's
        # end) would throw them back across the bracket
        conv = np.abs(f) <= tol
        bad = ~conv & ~((t_new > lo) & (t_new < hi))
        t_new = np.where(conv, t, np.where(bad, 0.5 * (lo + hi), t_new))
        done = np.all(np.abs(t_new - t) <= T_STEP_TOL)
        t = t_new
        if done:
            break
    return t


def ph_hermite(start, goal, eps_start, eps_goal, select='rotation_index'):
    """
    Return the selected PH quintic from pose ``start`` to pose ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (3,)
        Poses (x [m], y [m], heading [rad]); heading REP-103, from +x anticlockwise.
    eps_start, eps_goal : float
        Tangent lengths |r'(0)|, |r'(1)| [m], > 0.
    select : {'rotation_index', 'bending_energy'}
        Selection among the four interpolants: smallest absolute rotation index (Farouki &
        Neff 1995) with the bending energy as the tie-break, or the smallest bending energy.

    Returns
    -------
    PHQuintic

    Raises
    ------
    ValueError
        Non-finite input, non-positive tangent length or unknown ``select``.
    DegenerateCurveError
        Coincident end points with no regular interpolant.

    """
    p0, d0, p5, d1 = _hermite_data(start, goal, eps_start, eps_goal)
    if select == 'rotation_index':
        # the rule of select_interpolant, without building the losing curves
        ws = hermite_coefficients(p0, d0, p5, d1)
        k = pick_interpolant([_turning(*w)[1] for w in ws],
                             lambda i: PHQuintic(p0, *ws[i]).bending_energy)
        return PHQuintic(p0, *ws[k])
    return select_interpolant(candidates(p0, d0, p5, d1), select)


def _hermite_data(start, goal, eps_start, eps_goal):
    if isinstance(start, np.ndarray):
        start = start.tolist()
    if isinstance(goal, np.ndarray):
        goal = goal.tolist()
    try:
        vals = [float(v) for v in (*start, *goal, eps_start, eps_goal)]
    except TypeError:   # numpy arrays of another shape, scalars...
        vals = [float(v) for v in (*np.ravel(start), *np.ravel(goal), eps_start, eps_goal)]
    if len(vals) != 8:
        raise ValueError('start and goal must be (x, y, heading) triples, got '
                         f'{np.shape(start)} and {np.shape(goal)}')
    if not all(math.isfinite(v) for v in vals):
        raise ValueError(f'start={tuple(vals[:3])}, goal={tuple(vals[3:6])}, '
                         f'eps=({vals[6]}, {vals[7]}) must all be finite')
    xs, ys, ts, xg, yg, tg, es, eg = vals
    if es <= 0.0 or eg <= 0.0:
        raise ValueError(f'tangent lengths must be > 0, got eps_start={es}, eps_goal={eg}')
    return (complex(xs, ys), es * cmath.exp(1j * ts), complex(xg, yg), eg * cmath.exp(1j * tg))


def candidates(p0, d0, p5, d1):
    """Return the four PH quintics interpolating complex Hermite data."""
    return [PHQuintic(p0, *w) for w in hermite_coefficients(p0, d0, p5, d1)]


SELECTIONS = ('rotation_index', 'bending_energy')
#: [rad] absolute turnings within this of the least one tie for the rotation-index rule (the
#: bending energy then decides): 1e-9 of a full turn.
TIE_TURNING = 1e-9 * 2.0 * math.pi


def pick_interpolant(turnings, energy):
    """
    Return the index the rotation-index rule picks among candidate interpolants.

    The least absolute turning (the absolute rotation index of Farouki & Neff 1995, times
    2 pi); among the candidates within :data:`TIE_TURNING` of it, the least ``energy(i)``
    (the bending energy, evaluated only for the tied ones and only when there are several;
    the first of equal ones). The one statement of the rule: :func:`ph_hermite`,
    :func:`select_interpolant` and, vectorized with the same tolerance,
    :func:`ph_planner.quintic_batch.select_batch` apply it.
    """
    best = min(turnings)
    tied = [i for i, r in enumerate(turnings) if r <= best + TIE_TURNING]
    if len(tied) == 1:
        return tied[0]
    return min(tied, key=energy)


def select_interpolant(curves, select='rotation_index'):
    """Pick the interpolant by rotation index (energy tie-break) or by bending energy."""
    if select not in SELECTIONS:
        raise ValueError(f'select={select!r} is not one of {SELECTIONS}')
    if select == 'bending_energy':
        return min(curves, key=lambda c: c.bending_energy)
    k = pick_interpolant([_turning(c.w0, c.w1, c.w2)[1] for c in curves],
                         lambda i: curves[i].bending_energy)
    return curves[k]
