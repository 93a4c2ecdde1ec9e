"""
PH quintics in batches: the formulas of :mod:`ph_planner.quintic` over numpy arrays.

Many segments (or many candidate designs) at once: lengths, control points, the exact
max |kappa| (a batch of companion-matrix eigenvalue problems), the exact turning, the bending
energy, and the construction and selection of the Hermite interpolants with the rule of
:func:`ph_planner.quintic.select_interpolant`. The tests check that every batch result equals
the scalar one.
"""

from dataclasses import dataclass

import numpy as np

from ph_planner.poly import (
    GL_T,
    GL_W,
    batch_quadratic_roots_01,
    batch_roots_01,
    polyval_rows,
)
from ph_planner.quintic import CUSP_RTOL, TIE_TURNING, PHQuintic


@dataclass(frozen=True, eq=False)
class PHBatch:
    """
    Many PH quintics at once: arrays p0, w0, w1, w2 of shape (m,), complex.

    Attributes
    ----------
    p0, w0, w1, w2 : ndarray, shape (m,), complex
        As in :class:`PHQuintic`.

    """

    p0: np.ndarray
    w0: np.ndarray
    w1: np.ndarray
    w2: np.ndarray

    def __post_init__(self):
        for name in ('p0', 'w0', 'w1', 'w2'):
            arr = np.array(getattr(self, name), dtype=complex).reshape(-1)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __len__(self):
        return self.w0.size

    def __getitem__(self, i):
        return PHQuintic(complex(self.p0[i]), complex(self.w0[i]), complex(self.w1[i]),
                         complex(self.w2[i]))

    @property
    def sigma_coefficients(self):
        w0, w1, w2 = self.w0, self.w1, self.w2
        return np.stack([np.abs(w0) ** 2, (w0 * np.conj(w1)).real,
                         (2.0 * np.abs(w1) ** 2 + (w0 * np.conj(w2)).real) / 3.0,
                         (w1 * np.conj(w2)).real, np.abs(w2) ** 2], axis=-1)

    @property
    def lengths(self):
        """Total arc lengths [m], shape (m,)."""
        return np.sum(self.sigma_coefficients, axis=-1) / 5.0

    @property
    def control_points(self):
        """Control points, shape (m, 6, 2) [m]."""
        w0, w1, w2 = self.w0, self.w1, self.w2
        steps = np.stack([np.zeros_like(w0), w0 * w0 / 5.0, w0 * w1 / 5.0,
                          (2.0 * w1 * w1 + w0 * w2) / 15.0, w1 * w2 / 5.0, w2 * w2 / 5.0],
                         axis=-1)
        z = self.p0[:, None] + np.cumsum(steps, axis=-1)
        return np.stack([z.real, z.imag], axis=-1)

    def max_abs_curvature(self):
        """
        Return the exact max |kappa| [1/m] of every segment, shape (m,).

        The critical-point quintics of all segments are solved together as a batch of 5x5
        companion-matrix eigenvalue problems (see :meth:`PHQuintic.max_abs_curvature`).

        """
        return batch_max_abs_curvature(self.w0, self.w1, self.w2)

    @property
    def total_turning(self):
        """Total tangent turning [rad] of every segment, shape (m,), exact (see scalar form)."""
        return batch_total_turning(self.w0, self.w1, self.w2)

    @property
    def rotation_indices(self):
        """Absolute rotation index of every segment, shape (m,)."""
        return batch_turning(self.w0, self.w1, self.w2)[1] / (2.0 * np.pi)


def batch_curvature_polys(w0, w1, w2):
    a0, a1, a2 = w0, 2.0 * (w1 - w0), w0 - 2.0 * w1 + w2
    # N(t) = 2 Im(conj(a0 + a1 t + a2 t^2) (a1 + 2 a2 t)); its t^3 term vanishes.
    n0 = 2.0 * (np.conj(a0) * a1).imag
    n1 = 2.0 * (2.0 * np.conj(a0) * a2 + np.conj(a1) * a1).imag
    n2 = 2.0 * (2.0 * np.conj(a1) * a2 + np.conj(a2) * a1).imag
    num = np.stack([n0, n1, n2], axis=-1)
    s0 = np.abs(a0) ** 2
    s1 = 2.0 * (np.conj(a0) * a1).real
    s2 = np.abs(a1) ** 2 + 2.0 * (np.conj(a0) * a2).real
    s3 = 2.0 * (np.conj(a1) * a2).real
    s4 = np.abs(a2) ** 2
    sig = np.stack([s0, s1, s2, s3, s4], axis=-1)
    return num, sig


def batch_max_abs_curvature(w0, w1, w2):
    """Exact max |kappa| [1/m] for arrays of (w0, w1, w2); inf where the curve has a cusp."""
    num, sig = batch_curvature_polys(np.asarray(w0), np.asarray(w1), np.asarray(w2))
    m = num.shape[0]
    dnum = np.stack([num[:, 1], 2.0 * num[:, 2]], axis=-1)
    dsig = sig[:, 1:] * np.arange(1, 5)
    # crit = N' sigma - 2 N sigma', degree 5 (low first), via explicit convolution.
    crit = np.zeros((m, 6))
    for i in range(2):
        crit[:, i:i + 5] += dnum[:, i:i + 1] * sig
    for i in range(3):
        crit[:, i:i + 4] -= 2.0 * num[:, i:i + 1] * dsig
    ts = np.concatenate([np.zeros((m, 1)), np.ones((m, 1)), batch_roots_01(crit)], axis=1)
    s = polyval_rows(sig, np.where(np.isnan(ts), 0.0, ts))
    k = np.abs(polyval_rows(num, np.where(np.isnan(ts), 0.0, ts))) / np.where(s > 0, s, 1.0) ** 2
    k = np.where(np.isnan(ts), 0.0, k)
    lengths = np.sum(sig * (1.0 / np.arange(1, 6)), axis=-1)
    cusp = np.min(np.where(np.isnan(ts), np.inf, s), axis=1) <= CUSP_RTOL * np.maximum(
        lengths, 1e-300)
    out = np.max(k, axis=1)
    return np.where(cusp, np.inf, out)


def batch_turning(w0, w1, w2):
    """(signed, absolute) total turning [rad] for arrays of (w0, w1, w2); see :func:`_turning`."""
    w0, w1, w2 = (np.asarray(w, dtype=complex) for w in (w0, w1, w2))
    a0, a1, a2 = w0, 2.0 * (w1 - w0), w0 - 2.0 * w1 + w2
    n0 = 2.0 * (np.conj(a0) * a1).imag
    n1 = 4.0 * (np.conj(a0) * a2).imag
    n2 = 2.0 * (np.conj(a1) * a2).imag
    roots = [*batch_quadratic_roots_01(a2.imag, a1.imag, a0.imag),
             *batch_quadratic_roots_01(n2, n1, n0)]
    inner = np.sort(np.stack(roots, axis=1), axis=1)        # NaNs sort last
    ones = np.ones_like(w0.real)
    ts = np.concatenate([np.zeros_like(ones)[:, None], np.where(np.isnan(inner), 1.0, inner),
                         ones[:, None]], axis=1)             # (m, 6), non-decreasing
    tm = 0.5 * (ts[:, :-1] + ts[:, 1:])

    def w(t):
        return a0[:, None] + a1[:, None] * t + a2[:, None] * t * t

    d = np.sign(w(tm).imag) * np.diff(np.abs(np.angle(w(ts))), axis=1)
    return 2.0 * np.sum(d, axis=1), 2.0 * np.sum(np.abs(d), axis=1)


def batch_total_turning(w0, w1, w2):
    """Signed total turning [rad] (the integral of kappa ds) for arrays of (w0, w1, w2)."""
    return batch_turning(w0, w1, w2)[0]


def batch_candidates(p0, d0, p5, d1):
    """Return the four interpolants of each Hermite problem as 4 arrays of (w0, w1, w2)."""
    w0 = np.sqrt(np.asarray(d0, dtype=complex))
    out = []
    for s2 in (1.0, -1.0):
        w2 = s2 * np.sqrt(np.asarray(d1, dtype=complex))
        root = np.sqrt(120.0 * (p5 - p0) - 15.0 * (d0 + d1) + 10.0 * w0 * w2)
        for s1 in (1.0, -1.0):
            out.append((w0, -0.75 * (w0 + w2) + 0.25 * s1 * root, w2))
    return out


def ph_hermite_batch(start, goal, eps_start, eps_goal):
    """
    Construct and select PH quintics for many pose pairs at once.

    Parameters
    ----------
    start, goal : array_like, shape (m, 3)
        Poses (x [m], y [m], heading [rad]).
    eps_start, eps_goal : array_like, shape (m,) or scalar
        Tangent lengths [m], > 0.

    Returns
    -------
    PHBatch
        The interpolant of smallest absolute rotation index for each pair, ties broken by
        the least bending energy (the same rule as :func:`ph_hermite`).

    """
    start = np.asarray(start, dtype=float).reshape(-1, 3)
    goal = np.asarray(goal, dtype=float).reshape(-1, 3)
    es = np.broadcast_to(np.asarray(eps_start, dtype=float), start.shape[:1])
    eg = np.broadcast_to(np.asarray(eps_goal, dtype=float), start.shape[:1])
    if start.shape != goal.shape:
        raise ValueError(f'start {start.shape} and goal {goal.shape} must have one shape')
    for name, arr in (('start', start), ('goal', goal), ('eps_start', es), ('eps_goal', eg)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f'{name} has non-finite entries')
    if np.any(es <= 0) or np.any(eg <= 0):
        raise ValueError('tangent lengths eps_start, eps_goal must be > 0')
    p0 = start[:, 0] + 1j * start[:, 1]
    p5 = goal[:, 0] + 1j * goal[:, 1]
    d0 = es * np.exp(1j * start[:, 2])
    d1 = eg * np.exp(1j * goal[:, 2])
    return PHBatch(p0, *select_batch(p0, d0, p5, d1))


def select_batch(p0, d0, p5, d1):
    """Return (w0, w1, w2) of the selected interpolant for each complex Hermite problem."""
    m = p0.size
    cands = batch_candidates(p0, d0, p5, d1)
    # the four candidates of every problem in one (4 m,) array, so each step is one call
    w_all = [np.concatenate([c[k] for c in cands]) for k in range(3)]
    ri = batch_turning(*w_all)[1].reshape(4, m)
    # smallest rotation index; among ties (same turning), the least bending energy, which is
    # evaluated only for the problems that have a tie
    tied = ri <= np.min(ri, axis=0) + TIE_TURNING        # quintic.pick_interpolant's rule
    pick = np.argmax(tied, axis=0)
    ties = np.flatnonzero(np.sum(tied, axis=0) > 1)
    if ties.size:
        idx = (np.arange(4)[:, None] * m + ties[None, :]).ravel()
        energy = batch_bending_energy(*(w[idx] for w in w_all)).reshape(4, ties.size)
        pick[ties] = np.argmin(np.where(tied[:, ties], energy, np.inf), axis=0)
    flat = pick * m + np.arange(m)
    return tuple(w[flat] for w in w_all)


def batch_bending_energy(w0, w1, w2):
    """Bending energy [1/m] of many segments (48-point Gauss-Legendre; inf at a cusp)."""
    num, sig = batch_curvature_polys(np.asarray(w0), np.asarray(w1), np.asarray(w2))
    t = np.broadcast_to(GL_T, (num.shape[0], GL_T.size))
    s = polyval_rows(sig, t)
    n = polyval_rows(num, t)
    with np.errstate(divide='ignore', invalid='ignore'):
        e = np.sum(GL_W * n ** 2 / s ** 3, axis=1)
    return np.where(np.min(s, axis=1) > 0, e, np.inf)
