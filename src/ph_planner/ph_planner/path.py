"""
Multi-segment PH paths: a chain of PH quintics with a global arc length.

A path through poses q0 -> q1 -> ... -> qn is n segments, each a curvature-bounded PH quintic
(:mod:`ph_planner.design`) between consecutive poses. The tangent direction is continuous at
every join because both segments take the pose's heading there (the paper's rule for the
detection point and the interrupt point Q, section 2.3); the curvature generally jumps, and
each jump is reported. With ``start_curvature`` the first segment also matches the curvature
the UAV is flying when it replans (G2 at the start).
"""

import bisect
from dataclasses import dataclass
import math

import numpy as np

from ph_planner.design import DEFAULT_EPS_RATIO, design_segment, design_segment_g2, start_curvature
from ph_planner.quintic import T_STEP_TOL, DegenerateCurveError, PHQuintic, parameter_at
from uav_common import pathgeom


class PHPath:
    """
    A chain of PH quintic segments, evaluated by global arc length s in [0, length].

    Parameters
    ----------
    segments : sequence of PHQuintic
        Consecutive segments; each one must start where the previous one ends (1e-9 relative).

    """

    def __init__(self, segments):
        segments = list(segments)
        if not segments:
            raise ValueError('a PHPath needs at least one segment, got none')
        for k in range(1, len(segments)):
            gap = abs(segments[k].p0 - segments[k - 1].end_point)
            if gap > 1e-9 * max(1.0, segments[k - 1].length):
                raise ValueError(f'segment {k} starts {gap:.3g} m away from the end of '
                                 f'segment {k - 1}')
        self.segments = tuple(segments)
        self.segment_lengths = np.array([c.length for c in segments])
        self.breaks = np.concatenate([[0.0], np.cumsum(self.segment_lengths)])
        self.length = float(self.breaks[-1])
        self._s_coeffs = np.stack([c.arc_length_coefficients for c in segments])
        self._cp = np.stack([c.control_points for c in segments])
        self._w = np.array([[c.w0, c.w1, c.w2] for c in segments])
        # Scalar fast path (one s at a time, as a tracker asks 50 times a second): per segment,
        # plain-float power coefficients of s(t), sigma(t) = s'(t), r(t) and w(t).
        from ph_planner.quintic import B2M_5
        self._scalar = []
        for c, cp in zip(segments, self._cp, strict=True):
            sp = [float(v) for v in B2M_5 @ c.arc_length_coefficients]
            rp = [complex(v) for v in B2M_5 @ (cp[:, 0] + 1j * cp[:, 1])]
            self._scalar.append((sp, [k * sp[k] for k in range(1, 6)], rp,
                                 (c.w0, 2.0 * (c.w1 - c.w0), c.w0 - 2.0 * c.w1 + c.w2)))

    @classmethod
    def from_control_points(cls, control_points):
        """Rebuild a path from control points of shape (n, 6, 2) (the planned_path/ph layout)."""
        cp = np.asarray(control_points, dtype=float)
        if cp.ndim != 3 or cp.shape[1:] != (6, 2):
            raise ValueError(f'control_points must have shape (n, 6, 2), got {cp.shape}')
        return cls(PHQuintic.from_control_points(c) for c in cp)

    @property
    def control_points(self):
        """Control points of every segment, shape (n, 6, 2) [m]."""
        return self._cp.copy()

    def locate(self, s):
        """Return (segment index, local parameter t) for global arc lengths s [m]."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        k = np.clip(np.searchsorted(self.breaks, s, side='right') - 1, 0, len(self.segments) - 1)
        local = s - self.breaks[k]
        flat_k, flat_local = k.reshape(-1), local.reshape(-1)
        t = np.empty_like(flat_local)
        for seg in np.unique(flat_k):
            m = flat_k == seg
            t[m] = parameter_at(self._s_coeffs[seg:seg + 1], flat_local[m][None, :])[0]
        return k, t.reshape(np.shape(s))

    def evaluate(self, s):
        """
        Return (x, y, heading, curvature) at global arc lengths s [m], each shaped like s.

        s is clamped to [0, length]. Heading [rad] is REP-103; curvature [1/m] is exact (signed,
        positive anticlockwise). A plain float s takes a scalar path (same formulas, ~10 x
        faster than numpy on one value) and returns floats.

        """
        if isinstance(s, (float, int)) and not isinstance(s, bool):
            if not math.isfinite(s):
                raise ValueError(f's={s!r} must be a finite arc length [m]')
            return self._evaluate_scalar(float(s))
        if not np.all(np.isfinite(s)):
            raise ValueError('s must be finite arc lengths [m]; got non-finite entries')
        k, t = self.locate(s)
        w = self._w[k]
        tt = t
        u = 1.0 - tt
        wt = w[..., 0] * u * u + 2.0 * w[..., 1] * u * tt + w[..., 2] * tt * tt
        dwt = 2.0 * (w[..., 1] - w[..., 0]) * u + 2.0 * (w[..., 2] - w[..., 1]) * tt
        cp = self._cp[k]                                           # (..., 6, 2)
        basis = np.stack([math.comb(5, j) * u ** (5 - j) * tt ** j for j in range(6)], axis=-1)
        xy = np.einsum('...j,...jd->...d', basis, cp)
        heading = np.angle(wt * wt)
        kappa = 2.0 * (np.conj(wt) * dwt).imag / np.abs(wt) ** 4
        return xy[..., 0], xy[..., 1], heading, kappa

    def _evaluate_scalar(self, s):
        s = min(max(s, 0.0), self.length)
        k = bisect.bisect_right(self.breaks, s) - 1
        k = min(max(k, 0), len(self.segments) - 1)
        sp, dsp, rp, (a0, a1, a2) = self._scalar[k]
        target = s - float(self.breaks[k])
        total = float(self.segment_lengths[k])
        t, lo, hi = (target / total if total > 0 else 0.0), 0.0, 1.0
        tol = 1e-13 * max(total, 1e-300)
        for _ in range(60):   # safeguarded Newton on the monotone quintic, as parameter_at
            f = ((((sp[5] * t + sp[4]) * t + sp[3]) * t + sp[2]) * t + sp[1]) * t + sp[0] - target
            if abs(f) <= tol:
                break
            if f < 0:
                lo = t
            else:
                hi = t
            df = (((dsp[4] * t + dsp[3]) * t + dsp[2]) * t + dsp[1]) * t + dsp[0]
            t_new = t - f / df if df > 0 else 0.5 * (lo + hi)
            if not lo < t_new < hi:
                t_new = 0.5 * (lo + hi)
            if abs(t_new - t) <= T_STEP_TOL:
                t = t_new
                break
            t = t_new
        z = ((((rp[5] * t + rp[4]) * t + rp[3]) * t + rp[2]) * t + rp[1]) * t + rp[0]
        w = a0 + (a1 + a2 * t) * t
        dw = a1 + 2.0 * a2 * t
        h = w * w
        kappa = 2.0 * (w.conjugate() * dw).imag / abs(w) ** 4
        return z.real, z.imag, math.atan2(h.imag, h.real), kappa

    def sample(self, spacing):
        """
        Return poses at a fixed arc-length spacing, shape (N, 5): s, x, y, heading, curvature.

        The last sample is the end of the path (its spacing to the previous one may be
        shorter).

        """
        spacing = float(spacing)
        if not (math.isfinite(spacing) and spacing > 0):
            raise ValueError(f'spacing={spacing!r} must be a finite value > 0 [m]')
        s = np.arange(0.0, self.length, spacing)
        if s.size == 0 or self.length - s[-1] > 1e-9 * max(self.length, 1.0):
            s = np.append(s, self.length)
        x, y, h, k = self.evaluate(s)
        return np.stack([s, x, y, h, k], axis=1)

    def samples(self, spacing):
        """Return :meth:`sample` (``spacing``) computed once per spacing (read-only array)."""
        key = float(spacing)
        cache = self.__dict__.setdefault('_sample_cache', {})
        out = cache.get(key)
        if out is None:
            out = self.sample(key)
            out.setflags(write=False)
            cache[key] = out
        return out

    def project(self, xy, s_hint=None, window=50.0):
        """
        Return the arc length [m] of the point of the path nearest to ``xy``.

        The one projection of the stack (:func:`uav_common.pathgeom.project`): a 1 m table,
        then Newton; local within ``s_hint +- window`` [m] when ``s_hint`` is given.

        """
        table = self.__dict__.get('_table')
        if table is None:
            table = self._table = pathgeom.build_table(self.evaluate, self.length)
        return pathgeom.project(self._evaluate_scalar, table[0], table[1], xy, s_hint, window)

    def max_abs_curvature(self):
        """Exact max|kappa| over the whole path [1/m] (computed once)."""
        value = self.__dict__.get('_max_kappa')
        if value is None:
            value = self._max_kappa = max(c.max_abs_curvature()[0] for c in self.segments)
        return value

    def curvature_jumps(self):
        """kappa(start of k+1) - kappa(end of k) at each join [1/m], shape (n - 1,)."""
        return np.array([float(self.segments[k + 1].curvature(0.0)
                               - self.segments[k].curvature(1.0))
                         for k in range(len(self.segments) - 1)])

    def heading_jumps(self):
        """Tangent-direction change at each join [rad] (zero to rounding for planned paths)."""
        out = []
        for k in range(len(self.segments) - 1):
            d = float(self.segments[k + 1].heading(0.0) - self.segments[k].heading(1.0))
            out.append((d + math.pi) % (2.0 * math.pi) - math.pi)
        return np.array(out)

    def start_pose(self):
        x, y, h, _ = self.evaluate(0.0)
        return np.array([float(x), float(y), float(h)])

    def end_pose(self):
        x, y, h, _ = self.evaluate(self.length)
        return np.array([float(x), float(y), float(h)])


@dataclass(frozen=True, eq=False)
class PathPlan:
    """
    A planned multi-segment path and its design report.

    Attributes
    ----------
    path : PHPath
    eps : ndarray, shape (n, 2)
        (eps_s, eps_f) of each segment [m].
    max_curvature : ndarray, shape (n,)
        Exact max|kappa| of each segment [1/m].
    curvature_jumps : ndarray, shape (n - 1,)
        Curvature jump at each join [1/m].
    g2_start : bool
        True when the first segment matches ``kappa_start`` (G2 at the start).
    start_curvature_jump : float or None
        kappa(0) of the path minus ``kappa_start`` [1/m]; None when no start curvature was
        given.

    """

    path: PHPath
    eps: np.ndarray
    max_curvature: np.ndarray
    curvature_jumps: np.ndarray
    g2_start: bool
    start_curvature_jump: float | None


def plan_path(poses, kappa_max, eps_bounds=None, objective='length', kappa_start=None,
              grid=16, eps_ratio=DEFAULT_EPS_RATIO):
    """
    Plan a curvature-bounded PH path through ``poses``, shape (n + 1, 3).

    Parameters
    ----------
    poses : array_like, shape (n + 1, 3)
        (x [m], y [m], heading [rad]) of the start, any intermediate poses, and the goal.
    kappa_max : float
        Curvature bound [1/m].
    eps_bounds : (float, float), optional
        Tangent-length box per segment [m]; default relative to each chord (0.1x to 3x).
    objective : {'length', 'bending_energy'}
        What each segment's design minimizes (see :mod:`ph_planner.design`).
    kappa_start : float, optional
        Curvature the UAV flies at the start [1/m]. When given, the first segment is designed
        G2 (kappa(0) equal to it) if the bound allows, else G1 with the jump reported.
    grid : int
        Coarse grid per axis of each segment's search.
    eps_ratio : (float, float)
        Tangent-length box relative to each chord, used when ``eps_bounds`` is None.

    Raises
    ------
    InfeasibleCurvatureError
        A segment cannot meet the bound; the message names the segment.

    """
    from ph_planner.design import InfeasibleCurvatureError

    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3 or poses.shape[0] < 2:
        raise ValueError(f'poses must have shape (n + 1, 3) with n >= 1, got {poses.shape}')
    if not np.all(np.isfinite(poses)):
        raise ValueError(f'poses must be finite, got {poses.tolist()}')
    segments, eps, kmax = [], [], []
    g2 = False
    for k in range(poses.shape[0] - 1):
        result = None
        if k == 0 and kappa_start is not None:
            result = design_segment_g2(poses[0], poses[1], kappa_max, float(kappa_start),
                                       eps_bounds, objective, grid, eps_ratio)
            g2 = result is not None
        if result is None:
            try:
                result = design_segment(poses[k], poses[k + 1], kappa_max, eps_bounds,
                                        objective, grid, eps_ratio=eps_ratio)
            except InfeasibleCurvatureError as err:
                raise InfeasibleCurvatureError(
                    err.best_curvature, err.kappa_max, err.eps,
                    f'Segment {k} of {poses.shape[0] - 1}, from {poses[k].round(3).tolist()} '
                    f'to {poses[k + 1].round(3).tolist()}.') from None
            except DegenerateCurveError as err:
                raise DegenerateCurveError(
                    f'segment {k} of {poses.shape[0] - 1}: {err} (poses '
                    f'{poses[k].round(3).tolist()} and {poses[k + 1].round(3).tolist()})'
                ) from None
        segments.append(result.curve)
        eps.append((result.eps_start, result.eps_goal))
        kmax.append(result.max_curvature)
    path = PHPath(segments)
    start_jump = None
    if kappa_start is not None:
        start_jump = start_curvature(segments[0]) - float(kappa_start)
    return PathPlan(path, np.array(eps), np.array(kmax), path.curvature_jumps(), g2, start_jump)
