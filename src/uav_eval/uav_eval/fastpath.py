"""
A PHPath whose scalar evaluation runs in plain floats: same numbers, about 20x faster.

The tracker evaluates its path a few times per step at one arc length each
(``ExactPath.evaluate`` -> ``PHPath.evaluate``). ``PHPath.evaluate`` is vectorized, so a
single scalar costs ~0.3 ms, mostly numpy call overhead in the safeguarded Newton of
``ph_planner.quintic._parameter_at``. :class:`FastPHPath` repeats exactly that algorithm (same
start, same bracket, same tolerance 4e-16 * length, same Horner order) in Python floats for a
scalar ``s`` and hands arrays to ``PHPath.evaluate``. The results agree with ``PHPath`` to
rounding (tests/uav_eval/test_eval_sim.py checks 1e-9 m and 1e-9 rad / 1e-12 1/m). Nothing
about the geometry changes: it is the planner's own path (a subclass, so the safety checks
and the avoider's ``path_clearance`` take it as they take a ``PHPath``).
"""

import math

import numpy as np

from ph_planner.path import PHPath
from ph_planner.quintic import _B2M_5

_BINOM5 = (1.0, 5.0, 10.0, 10.0, 5.0, 1.0)


class FastPHPath(PHPath):
    """
    A :class:`ph_planner.path.PHPath` with a scalar fast path in ``evaluate``.

    Parameters
    ----------
    path : PHPath
        The planned path; its segments are shared, not copied.

    """

    def __init__(self, path):
        super().__init__(path.segments)
        power = self._s_coeffs @ _B2M_5.T
        self._power = [tuple(float(c) for c in row) for row in power]
        self._dpower = [tuple(float(c) * j for j, c in enumerate(row) if j > 0)
                        for row in power]
        self._total = [float(row[-1]) for row in self._s_coeffs]
        self._wl = [tuple(complex(w) for w in row) for row in self._w]
        self._cpl = [tuple(complex(p[0], p[1]) for p in cp) for cp in self._cp]
        self._breaks_l = [float(b) for b in self.breaks]
        self._samples = {}

    def evaluate(self, s):
        """Return (x, y, heading, curvature) at arc length(s) s [m]; see PHPath.evaluate."""
        if np.ndim(s) != 0:
            return super().evaluate(s)
        s = min(max(float(s), 0.0), self.length)
        b = self._breaks_l
        n = len(self.segments)
        # searchsorted(breaks, s, 'right') - 1, clipped to [0, n - 1]
        k = n - 1
        for j in range(1, n + 1):
            if s < b[j]:
                k = j - 1
                break
        t = self._parameter(k, s - b[k])
        w0, w1, w2 = self._wl[k]
        u = 1.0 - t
        wt = w0 * u * u + 2.0 * w1 * u * t + w2 * t * t
        dwt = 2.0 * (w1 - w0) * u + 2.0 * (w2 - w1) * t
        cp = self._cpl[k]
        z = 0j
        for j in range(6):
            z += _BINOM5[j] * u ** (5 - j) * t ** j * cp[j]
        h2 = wt * wt
        heading = math.atan2(h2.imag, h2.real)
        aw = abs(wt)
        kappa = 2.0 * (wt.conjugate() * dwt).imag / aw ** 4
        return z.real, z.imag, heading, kappa

    def _parameter(self, k, target):
        """Safeguarded Newton for t(s) on segment k, as ph_planner.quintic._parameter_at."""
        power, dpower, total = self._power[k], self._dpower[k], self._total[k]
        target = min(max(target, 0.0), total)
        lo, hi = 0.0, 1.0
        t = target / total if total > 0 else 0.0
        tol = 4e-16 * max(total, 1e-300)
        for _ in range(60):
            f = power[5]
            for j in range(4, -1, -1):
                f = f * t + power[j]
            f -= target
            if f < 0:
                lo = t
            else:
                hi = t
            df = dpower[4]
            for j in range(3, -1, -1):
                df = df * t + dpower[j]
            step = f / df if df > 0 else 0.0
            t_new = t - step
            if not (lo < t_new < hi):
                t_new = 0.5 * (lo + hi)
            if abs(f) <= tol:
                break
            t = t_new
        return t

    def sample(self, spacing):
        """Return PHPath.sample(spacing), cached per spacing (read-only array)."""
        key = float(spacing)
        out = self._samples.get(key)
        if out is None:
            out = super().sample(spacing)
            out.setflags(write=False)
            self._samples[key] = out
        return out
