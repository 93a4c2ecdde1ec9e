"""
The polynomial layer of the PH curves: Bernstein to monomial, Horner, real roots in [0, 1].

Pure (numpy, math). What :mod:`ph_planner.quintic` (one curve, plain ``complex`` arithmetic)
and :mod:`ph_planner.quintic_batch` (numpy arrays over many segments) share: the change of
basis of a Bernstein polynomial, row-wise Horner evaluation, the real roots in (0, 1) of a
polynomial (one, or a batch through companion matrices), the same for quadratics in closed
form, and the Gauss-Legendre rule of the bending energy.
"""

import math

import numpy as np

# Gauss-Legendre rule for the bending energy (the integrand is a smooth rational function on
# [0, 1] for a curve without cusps; 48 nodes converge to ~1e-13 relative on the tests' curves).
GL_X, GL_W = np.polynomial.legendre.leggauss(48)
GL_T = 0.5 * (GL_X + 1.0)
GL_W = 0.5 * GL_W

# Bernstein-to-monomial matrices: row k of the power coefficients from Bernstein coefficients.
B2M_2 = np.array([[1.0, 0.0, 0.0], [-2.0, 2.0, 0.0], [1.0, -2.0, 1.0]])


def bernstein_to_monomial(n):
    """Return M with power coefficients a = M @ b for Bernstein coefficients b of degree n."""
    m = np.zeros((n + 1, n + 1))
    for k in range(n + 1):          # power t^k
        for j in range(k + 1):      # from b_j
            m[k, j] = math.comb(n, k) * math.comb(k, j) * (-1) ** (k - j)
    return m


B2M_4 = bernstein_to_monomial(4)
B2M_5 = bernstein_to_monomial(5)


#: Leading coefficients at most this fraction of a polynomial's largest one are dropped before
#: its roots are taken: a negligible but nonzero leading coefficient (1e-30 next to O(1) ones)
#: makes numpy's companion matrix useless and lost the real critical point of max|kappa|
#: (found by the mutation work of issue 17: 10.4 instead of 11.64 for w1 = 1 + 1e-30 i, and 4.0
#: for a subnormal part); the roots it drops are beyond 1e12 in magnitude, none in (0, 1).
ROOT_TRIM = 1e-12


def real_roots_01(coeffs_high_first):
    """Return the real roots in (0, 1) of a real polynomial (numpy order, highest first)."""
    c = np.asarray(coeffs_high_first, dtype=float)
    scale = float(np.max(np.abs(c))) if c.size else 0.0
    if not scale > 0.0:
        return np.empty(0)
    c = c[int(np.argmax(np.abs(c) > ROOT_TRIM * scale)):]
    if c.size < 2:
        return np.empty(0)
    r = np.roots(c)
    r = r[np.abs(r.imag) <= 1e-9 * (1.0 + np.abs(r.real))].real
    return np.sort(r[(r > 0.0) & (r < 1.0)])


def quadratic_roots_01(a, b, c, out=None):
    """
    Real roots in (0, 1) of a t^2 + b t + c (plain floats; a or b may vanish).

    Appended to ``out`` when given (unsorted), else returned sorted. Roots within 1e-12 of an
    end are dropped: the ends are always sampled.

    """
    if out is None:
        out = []
        quadratic_roots_01(a, b, c, out)
        out.sort()
        return out
    scale = max(abs(a), abs(b), abs(c))
    if scale == 0.0:
        return out
    a, b, c = a / scale, b / scale, c / scale
    if -1e-14 <= a <= 1e-14:
        if not -1e-14 <= b <= 1e-14:
            t = -c / b
            if 1e-12 < t < 1.0 - 1e-12:
                out.append(t)
        return out
    disc = b * b - 4.0 * a * c
    if disc >= 0.0:
        q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
        t = q / a
        if 1e-12 < t < 1.0 - 1e-12:
            out.append(t)
        if q != 0.0:
            t = c / q
            if 1e-12 < t < 1.0 - 1e-12:
                out.append(t)
    return out


def batch_roots_01(power):
    """Real roots in (0, 1) of row-wise power polynomials (m, n+1); NaN where absent (m, n)."""
    m, n1 = power.shape
    n = n1 - 1
    lead = power[:, -1]
    scale = np.max(np.abs(power), axis=1)
    ok = np.abs(lead) > ROOT_TRIM * np.where(scale > 0, scale, 1.0)
    out = np.full((m, n), np.nan)
    if np.any(ok):
        p = power[ok]
        comp = np.zeros((p.shape[0], n, n))
        comp[:, 1:, :-1] = np.eye(n - 1)
        comp[:, :, -1] = -p[:, :-1] / p[:, -1:]
        r = np.linalg.eigvals(comp)
        real = np.abs(r.imag) <= 1e-9 * (1.0 + np.abs(r.real))
        rr = np.where(real & (r.real > 0) & (r.real < 1), r.real, np.nan)
        out[ok] = rr
    for i in np.flatnonzero(~ok):   # leading coefficient vanished: lower degree, rare
        roots = real_roots_01(power[i, ::-1])
        out[i, :roots.size] = roots
    return out


def batch_quadratic_roots_01(a, b, c):
    """Return the two real roots in (0, 1) of row-wise quadratics, NaN where absent."""
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), np.abs(c))
    scale = np.where(scale > 0, scale, 1.0)
    a, b, c = a / scale, b / scale, c / scale
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        disc = b * b - 4.0 * a * c
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        q = -0.5 * (b + np.copysign(sq, b))
        quad = np.abs(a) > 1e-14
        r1 = np.where(quad, q / a, np.where(np.abs(b) > 1e-14, -c / b, np.nan))
        r2 = np.where(quad, c / q, np.nan)
    out = []
    for r in (r1, r2):
        out.append(np.where((r > 1e-12) & (r < 1.0 - 1e-12), r, np.nan))
    return out


def polyval_rows(power, t):
    """Evaluate row-wise power polynomials (m, n) at t (m, k) by Horner."""
    out = np.zeros_like(t) + power[:, -1:]
    for j in range(power.shape[1] - 2, -1, -1):
        out = out * t + power[:, j:j + 1]
    return out
