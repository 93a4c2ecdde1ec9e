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
import functools
import math

import numpy as np

from ph_planner.design import DEFAULT_EPS_RATIO, design_segment, design_segment_g2, start_curvature
from ph_planner.quintic import T_STEP_TOL, DegenerateCurveError, PHQuintic, parameter_at
from uav_common import pathgeom
from uav_common.angles import wrap_angle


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
        from ph_planner.poly import B2M_5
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

    def project(self, xy, s_hint=None, window=50.0, start=None):
        """
        Return the arc length [m] of the point of the path nearest to ``xy``.

        The one projection of the stack (:func:`uav_common.pathgeom.project`): a 1 m table,
        then Newton; local within ``s_hint +- window`` [m] when ``s_hint`` is given; Newton
        from ``start`` first when a close guess is known.

        """
        table = self.__dict__.get('_table')
        if table is None:
            table = self._table = pathgeom.build_table(self.evaluate, self.length)
        return pathgeom.project(self._evaluate_scalar, table[0], table[1], xy, s_hint, window,
                                start)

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
            out.append(wrap_angle(d))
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
    eps : ndarray, shape (m, 2)
        (eps_s, eps_f) of each segment [m].
    max_curvature : ndarray, shape (m,)
        Exact max|kappa| of each segment [1/m].
    curvature_jumps : ndarray, shape (m - 1,)
        Curvature jump at each join [1/m].
    g2_start : bool
        True when the first segment matches ``kappa_start`` (G2 at the start).
    start_curvature_jump : float or None
        kappa(0) of the path minus ``kappa_start`` [1/m]; None when no start curvature was
        given.
    legs : ndarray of int, shape (m,)
        For each segment, the leg (pose k -> pose k + 1) it belongs to; a leg is one segment,
        or a curvature-transition segment and its main segment (G2 replans).
    transition : ndarray of bool, shape (m,)
        True for a curvature-transition segment (:func:`ph_planner.design.design_transition`).

    """

    path: PHPath
    eps: np.ndarray
    max_curvature: np.ndarray
    curvature_jumps: np.ndarray
    g2_start: bool
    start_curvature_jump: float | None
    legs: np.ndarray = None
    transition: np.ndarray = None

    def __post_init__(self):
        m = len(self.path.segments)
        if self.legs is None:
            object.__setattr__(self, 'legs', np.arange(m))
        if self.transition is None:
            object.__setattr__(self, 'transition', np.zeros(m, dtype=bool))

    @property
    def g2_joins(self):
        """True when every join of the path is curvature continuous (|jump| <= 1e-9 1/m)."""
        return bool(np.all(np.abs(self.curvature_jumps) <= G2_TOL))

    @functools.cached_property
    def max_curvature_rate(self):
        """Sampled max |d kappa / ds| over the segments [1/m^2] (design.max_abs_curvature_rate)."""
        from ph_planner.design import max_abs_curvature_rate

        return max(max_abs_curvature_rate(c) for c in self.path.segments)


#: [1/m] a curvature jump at most this large counts as none (G2).
G2_TOL = 1e-9
#: Start curvatures tried for the main segment after a transition, as fractions of the start
#: curvature the unconstrained (G1) design of the leg chose: its own first, then gentler ones.
TRANSITION_TARGETS = (1.0, 0.9, 0.7, 0.5, 0.25, 0.0)
#: ... then start curvatures against the incoming one, as fractions of it: a leg that is a
#: straight line (a rejoin) entered turning must first curve back towards it.
COUNTER_TARGETS = (0.1, 0.3, 0.6)


def _free_design(a, b, kappa_max, eps_bounds, objective, grid, eps_ratio, rate_bound=0.0):
    """Return the leg's unconstrained (G1) design, or None when none is within the bound."""
    from ph_planner.design import InfeasibleCurvatureError

    try:
        return design_segment(a, b, kappa_max, eps_bounds, objective, grid, eps_ratio=eps_ratio,
                              rate_bound=rate_bound)
    except (InfeasibleCurvatureError, DegenerateCurveError):
        return None


#: Fixed-point steps of :func:`_near_free_leg` on the transition's target curvature.
NEAR_FREE_STEPS = 2


def _near_free_leg(a, b, kappa_max, kappa_in, free, eps_bounds, objective, grid, eps_ratio,
                   kappa_rate_max, rate_bound=0.0):
    """
    Return a G2 leg next to the leg's unconstrained design ``free``, or None (issue 18).

    The cheapest G2 start is the free design itself with its first few metres replaced by a
    curvature ramp: a transition from ``kappa_in`` to the curvature k the free design from
    the transition's end starts with (a fixed point on k, NEAR_FREE_STEPS steps), then the G2
    quintic nearest that free design (:func:`ph_planner.design.design_near_g2`). The quintic
    nearest ``free`` itself with kappa(0) = ``kappa_in`` (no transition) is a candidate too;
    the shortest candidate is returned. Measured on 288 legs of the evaluation (seed 0,
    encounters 0-39): the leg is 0.03 % longer than ``free`` at the median, 0.7 % at most,
    where the grid designs below cost 0.09 % and 3 %.
    """
    from ph_planner.design import design_near_g2, design_transition

    chord = math.hypot(b[0] - a[0], b[1] - a[1])
    found = []
    direct = design_near_g2(a, b, kappa_max, kappa_in, free.eps_start, free.eps_goal,
                            rate_bound)
    if direct is not None:
        found.append([(direct.curve, direct.eps_start, direct.eps_goal, direct.max_curvature,
                       False)])
    k_t = start_curvature(free.curve)
    for _ in range(NEAR_FREE_STEPS):
        tr = design_transition(a, kappa_in, k_t, kappa_max, kappa_rate_max)
        if tr is None or tr.curve.length > 0.5 * chord:
            break
        after = _free_design(tr.end, b, kappa_max, eps_bounds, objective, grid, eps_ratio,
                             rate_bound)
        if after is None:
            break
        main = design_near_g2(tr.end, b, kappa_max, k_t, after.eps_start, after.eps_goal,
                              rate_bound)
        if main is not None:
            found.append([_transition_piece(tr), (main.curve, main.eps_start, main.eps_goal,
                                                  main.max_curvature, False)])
        k_next = start_curvature(after.curve)
        if abs(k_next - k_t) <= G2_TOL:
            break
        k_t = k_next
    if not found:
        return None
    return min(found, key=lambda pieces: (_pieces_over_rate(pieces, rate_bound),
                                          sum(p[0].length for p in pieces)))


def _pieces_over_rate(pieces, rate_bound):
    from ph_planner.design import breaks_rate_bound

    return any(breaks_rate_bound(p[0], rate_bound) for p in pieces)


def _g2_leg(a, b, kappa_max, kappa_in, eps_bounds, objective, grid, eps_ratio,
            kappa_rate_max, free=None, rate_bound=0.0):
    """
    Design the leg a -> b starting with curvature ``kappa_in``, or return None.

    The leg is a list of (curve, eps_s, eps_f, max|kappa|, is_transition); None when neither
    one G2 segment nor a transition and a G2 segment meet the bounds. With ``kappa_rate_max``
    > 0 and the leg's unconstrained design ``free`` given, that design is kept when it
    already starts with ``kappa_in``, and else the G2 leg next to it
    (:func:`_near_free_leg`) when there is one. Then tried in this order, the first that
    works is kept: one G2 segment (the search box of the other segments); with
    ``kappa_rate_max`` > 0, the leg's unconstrained (G1) design when it already starts with
    ``kappa_in``; a transition to each target curvature (TRANSITION_TARGETS, then
    COUNTER_TARGETS) followed by a G2 segment (and, when that fails, a transition to the
    curvature the unconstrained design from the first transition's end starts with: one
    fixed-point step); then the G2 segment and the targets again in a search box reaching
    eps_min / G2_WIDEN with twice the grid (a G2 start often needs a short first tangent).
    """
    from ph_planner.design import InfeasibleCurvatureError, design_transition

    if kappa_rate_max > 0 and free is not None and abs(kappa_in) <= kappa_max:
        if abs(start_curvature(free.curve) - kappa_in) <= G2_TOL:
            return [(free.curve, free.eps_start, free.eps_goal, free.max_curvature, False)]
        near = _near_free_leg(a, b, kappa_max, kappa_in, free, eps_bounds, objective, grid,
                              eps_ratio, kappa_rate_max, rate_bound)
        if near is not None:
            return near
    passes = [(eps_ratio, grid)]
    if kappa_rate_max > 0 and eps_bounds is None:
        passes.append(((eps_ratio[0] / G2_WIDEN, eps_ratio[1]), 2 * grid))
    k_g1 = None
    chord = math.hypot(b[0] - a[0], b[1] - a[1])
    for ratio, g in passes:
        result = design_segment_g2(a, b, kappa_max, kappa_in, eps_bounds, objective, g, ratio,
                                   rate_bound)
        if result is not None:
            return [(result.curve, result.eps_start, result.eps_goal, result.max_curvature,
                     False)]
        if not kappa_rate_max > 0 or abs(kappa_in) > kappa_max:
            return None
        if k_g1 is None:
            g1 = free if free is not None else _free_design(a, b, kappa_max, eps_bounds,
                                                            objective, grid, eps_ratio)
            if g1 is None:
                return None
            k_g1 = start_curvature(g1.curve)
            if abs(k_g1 - kappa_in) <= G2_TOL:     # e.g. a straight leg flown straight
                return [(g1.curve, g1.eps_start, g1.eps_goal, g1.max_curvature, False)]
        targets = [f * k_g1 for f in TRANSITION_TARGETS] + \
            [-f * kappa_in for f in COUNTER_TARGETS]
        for k_t in targets:
            tr = design_transition(a, kappa_in, k_t, kappa_max, kappa_rate_max)
            if tr is None or tr.curve.length > 0.5 * chord:
                continue
            main = design_segment_g2(tr.end, b, kappa_max, k_t, eps_bounds, objective, g,
                                     ratio, rate_bound)
            if main is None:        # one fixed-point step on the target curvature
                try:
                    k_t = start_curvature(design_segment(tr.end, b, kappa_max, eps_bounds,
                                                         objective, grid,
                                                         eps_ratio=eps_ratio).curve)
                except (InfeasibleCurvatureError, DegenerateCurveError):
                    continue
                tr = design_transition(a, kappa_in, k_t, kappa_max, kappa_rate_max)
                if tr is None or tr.curve.length > 0.5 * chord:
                    continue
                main = design_segment_g2(tr.end, b, kappa_max, k_t, eps_bounds, objective,
                                         g, ratio, rate_bound)
            if main is None and abs(k_t) <= G2_TOL:
                try:        # a straight start: the unconstrained design may already be one
                    main = design_segment(tr.end, b, kappa_max, eps_bounds, objective, grid,
                                          eps_ratio=eps_ratio, rate_bound=rate_bound)
                except (InfeasibleCurvatureError, DegenerateCurveError):
                    continue
                if abs(start_curvature(main.curve) - k_t) > G2_TOL:
                    continue
            if main is None:
                continue
            return [_transition_piece(tr),
                    (main.curve, main.eps_start, main.eps_goal, main.max_curvature, False)]
    return None


def _transition_piece(tr):
    return (tr.curve, abs(tr.curve.w0) ** 2, abs(tr.curve.w2) ** 2, tr.max_curvature, True)


#: The second pass of a G2 leg widens the search box's lower end by this factor.
G2_WIDEN = 5.0


def plan_path(poses, kappa_max, eps_bounds=None, objective='length', kappa_start=None,
              grid=16, eps_ratio=DEFAULT_EPS_RATIO, kappa_rate_max=0.0, g2_joins=False,
              g2_join_cost=math.inf, bound_segment_rates=False):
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
    kappa_rate_max : float
        Curvature-rate bound [1/m^2] of transition segments. With a value > 0 and
        ``kappa_start`` or ``g2_joins``, the path is G2 (a replan, issue 18): every leg
        starts with the curvature the previous one ends with (the first with
        ``kappa_start`` when given), and where one PH quintic cannot do that within kappa_max
        the leg starts with a curvature-transition segment
        (:func:`ph_planner.design.design_transition`); a leg where neither works falls back
        to G1 and its jump is in ``curvature_jumps``. 0 (default): only the first segment is
        tried G2, without transitions (the behaviour before transitions).
    g2_joins : bool
        Make the joins G2 (with ``kappa_rate_max`` > 0) also without ``kappa_start`` (a
        replan whose flown curvature is beyond kappa_max starts G1, its joins need not).
    g2_join_cost : float
        A join after the first leg is made G2 only when that makes its leg at most this
        fraction longer than the leg's unconstrained design (inf: always); otherwise the join
        stays G1 and its jump is reported. The start of a replan (the join with the flight)
        is always G2 when it can be.
    bound_segment_rates : bool
        Every segment, not only the transitions, is designed within max |d kappa / ds| <=
        ``kappa_rate_max`` where the search finds one (a roll-limited vehicle, issue 18);
        where it does not, the segment within kappa_max alone is kept and its rate is in
        :attr:`PathPlan.max_curvature_rate`.

    Raises
    ------
    InfeasibleCurvatureError
        A segment cannot meet the bound; the message names the segment.

    """
    from ph_planner.design import InfeasibleCurvatureError, end_curvature

    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3 or poses.shape[0] < 2:
        raise ValueError(f'poses must have shape (n + 1, 3) with n >= 1, got {poses.shape}')
    if not np.all(np.isfinite(poses)):
        raise ValueError(f'poses must be finite, got {poses.tolist()}')
    rate = float(kappa_rate_max)
    if not (math.isfinite(rate) and rate >= 0.0):
        raise ValueError(f'kappa_rate_max={kappa_rate_max!r} must be a finite value >= 0 '
                         '[1/m^2]')
    chain = rate > 0.0 and (kappa_start is not None or bool(g2_joins))
    seg_rate = rate if bound_segment_rates else 0.0
    segments, eps, kmax, legs, trans = [], [], [], [], []
    g2 = False
    kappa_in = None if kappa_start is None else float(kappa_start)
    for k in range(poses.shape[0] - 1):
        pieces, result = None, None
        if kappa_in is not None and (k == 0 or chain):
            if chain:       # the leg's free design: the G2 leg starts next to it
                result = _free_design(poses[k], poses[k + 1], kappa_max, eps_bounds,
                                      objective, grid, eps_ratio, seg_rate)
            pieces = _g2_leg(poses[k], poses[k + 1], kappa_max, kappa_in, eps_bounds,
                             objective, grid, eps_ratio, rate if chain else 0.0, result,
                             seg_rate)
            if k == 0:
                g2 = pieces is not None
            elif pieces is not None and math.isfinite(g2_join_cost) and result is not None \
                    and sum(p[0].length for p in pieces) > (1.0 + g2_join_cost) * result.length:
                pieces = None       # the G2 join's price in length, against the free leg
        if pieces is None and result is not None:
            pieces = [(result.curve, result.eps_start, result.eps_goal, result.max_curvature,
                       False)]
        if pieces is None:
            try:
                result = design_segment(poses[k], poses[k + 1], kappa_max, eps_bounds,
                                        objective, grid, eps_ratio=eps_ratio,
                                        rate_bound=seg_rate)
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
            pieces = [(result.curve, result.eps_start, result.eps_goal, result.max_curvature,
                       False)]
        for curve, es, ef, km, is_tr in pieces:
            segments.append(curve)
            eps.append((es, ef))
            kmax.append(km)
            legs.append(k)
            trans.append(is_tr)
        kappa_in = end_curvature(segments[-1]) if chain else None
    path = PHPath(segments)
    start_jump = None
    if kappa_start is not None:
        start_jump = start_curvature(segments[0]) - float(kappa_start)
    return PathPlan(path, np.array(eps), np.array(kmax), path.curvature_jumps(), g2, start_jump,
                    np.array(legs), np.array(trans, dtype=bool))
