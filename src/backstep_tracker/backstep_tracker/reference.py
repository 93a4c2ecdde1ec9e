"""
Reference paths for the path-following laws: one interface, exact or polyline.

Every path offers

- ``length`` [m], the arc length;
- ``evaluate(s)`` -> ``(x, y, heading, curvature)``, numpy arrays vectorized over the arc
  length ``s`` [m], clamped to ``[0, length]``; heading [rad] is REP-103 (from +x,
  anticlockwise), curvature [1/m] is positive for an anticlockwise turn;
- ``project(xy, s_hint=None)`` -> the arc length of the closest point of the path to ``xy``.
  With ``s_hint`` the search is local (``s_hint +- window``), so a path that passes near itself
  does not make ``s`` jump to the other branch; without it the search is global.

``ExactPath`` wraps any curve with ``length`` and ``evaluate(s)`` returning exact curvature
(``ph_planner.path.PHPath`` or an analytic test curve). ``PolylinePath`` builds the same
interface from the samples of a nav_msgs/Path of any planner and estimates the curvature.
"""

import math

import numpy as np
from scipy.integrate import cumulative_simpson
from scipy.interpolate import CubicSpline

from uav_common import pathgeom


class _PathBase:
    """Shared projection (coarse table + safeguarded Newton) for both path kinds."""

    def _build_table(self):
        self._table_s, self._table_xy = pathgeom.build_table(self.evaluate, self.length)

    @property
    def start(self):
        """Return (x, y, heading) at s = 0."""
        x, y, h, _ = self.evaluate(0.0)
        return float(x), float(y), float(h)

    @property
    def end(self):
        """Return (x, y, heading) at s = length (cached)."""
        if getattr(self, '_end', None) is None:
            x, y, h, _ = self.evaluate(self.length)
            self._end = (float(x), float(y), float(h))
        return self._end

    def evaluate_extended(self, s):
        """
        Evaluate the path, continued by straight lines beyond both ends.

        Parameters
        ----------
        s : float
            Arc length [m], any value; outside ``[0, length]`` the end tangent is extended
            (curvature 0). Used by look-ahead laws near the end of the path.

        Returns
        -------
        tuple of float
            (x, y, heading, curvature).

        """
        s = float(s)
        x, y, h, c = (float(v) for v in self.evaluate(s))
        if s > self.length:
            d = s - self.length
            return x + d * math.cos(h), y + d * math.sin(h), h, 0.0
        if s < 0.0:
            return x + s * math.cos(h), y + s * math.sin(h), h, 0.0
        return x, y, h, c

    def project(self, xy, s_hint=None, window=50.0):
        """
        Return the arc length [m] of the point of the path closest to ``xy``.

        The shared projection (:func:`uav_common.pathgeom.project`): global without
        ``s_hint``, local within ``s_hint +- window`` [m] with it.

        """
        return pathgeom.project(self._scalar, self._table_s, self._table_xy, xy, s_hint,
                                window)

    def _scalar(self, s):
        x, y, h, c = self.evaluate(s)
        return float(x), float(y), float(h), float(c)


class ExactPath(_PathBase):
    """
    A path with exact geometry: wraps any curve with ``length`` and ``evaluate(s)``.

    Parameters
    ----------
    curve : object
        Has ``length`` [m] (> 0) and ``evaluate(s)`` returning (x, y, heading, curvature)
        arrays for an array of arc lengths ``s`` in [0, length], for example
        ``ph_planner.path.PHPath``.

    Raises
    ------
    ValueError
        Missing attributes, a non-positive length or a non-finite evaluation.

    """

    def __init__(self, curve):
        if not (hasattr(curve, 'length') and callable(getattr(curve, 'evaluate', None))):
            raise ValueError(f'curve must have length and evaluate(s), got {type(curve)!r}')
        length = float(curve.length)
        if not (math.isfinite(length) and length > 0.0):
            raise ValueError(f'curve.length must be > 0 [m], got {length!r}')
        self._curve = curve
        self.length = length
        self._build_table()
        if not np.all(np.isfinite(self._table_xy)):
            raise ValueError('curve.evaluate returned non-finite points')

    def evaluate(self, s):
        """
        Return (x, y, heading, curvature) at the arc lengths ``s`` [m], clamped.

        A scalar ``s`` gives floats through the curve's own scalar evaluation (``PHPath``
        has a fast one; trackers ask one s at a time).

        """
        if np.ndim(s) == 0:
            x, y, h, c = self._curve.evaluate(min(max(float(s), 0.0), self.length))
            return float(x), float(y), float(h), float(c)
        s_arr = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        x, y, h, c = self._curve.evaluate(s_arr)
        shape = s_arr.shape
        return tuple(np.reshape(np.asarray(v, dtype=float), shape) for v in (x, y, h, c))


class PolylinePath(_PathBase):
    """
    A path through sampled points (a nav_msgs/Path), with an estimated curvature.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        x, y [m] (a third column, the heading, is ignored: it is re-estimated from the
        geometry). Consecutive duplicates are dropped; at least 2 distinct points.
    chord : float
        Chord spacing h [m] of the tangent and curvature estimate, > 0.

    Raises
    ------
    ValueError
        Wrong shape, non-finite values, fewer than 2 distinct points or a bad ``chord``.

    Notes
    -----
    The polyline is resampled uniformly in arc length (step <= 0.5 m). Position is the
    polyline itself (piecewise linear). At each sample s the tangent is the direction of the
    chord p(s + h) - p(s - h) (h shrunk to fit at the ends) and the curvature is the
    derivative of that heading (central differences on the 0.5 m grid). The chord through
    p(s - h) and p(s + h) is exactly tangent on a circle or a line (points exactly on them
    give the exact heading and curvature), and at a corner the heading change is spread over
    2h with the curvature integrating to it, so the curvature feed-forward of the laws stays
    bounded (|c| <= turn / 2h) for any planner's waypoints. Heading
    (unwrapped) and curvature are interpolated linearly between samples.

    """

    def __init__(self, points, chord=5.0):
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] not in (2, 3) or pts.shape[0] < 2:
            raise ValueError(f'points must have shape (N, 2) or (N, 3), N >= 2, got {pts.shape}')
        if not np.all(np.isfinite(pts)):
            raise ValueError('points must be finite')
        if not (math.isfinite(chord) and chord > 0.0):
            raise ValueError(f'chord must be > 0 [m], got {chord!r}')
        xy = pts[:, :2]
        seg = np.hypot(*np.diff(xy, axis=0).T)
        keep = np.concatenate([[True], seg > 1e-9])
        xy = xy[keep]
        if len(xy) < 2:
            raise ValueError('points must hold at least 2 distinct points')
        seg = np.hypot(*np.diff(xy, axis=0).T)
        knots = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(knots[-1])
        self.chord = float(chord)
        n = max(2, int(math.ceil(self.length / 0.5)) + 1)
        grid = np.linspace(0.0, self.length, n)
        h = min(chord, 0.5 * self.length)
        sa = np.clip(grid - h, 0.0, self.length)
        sb = np.clip(grid + h, 0.0, self.length)
        ax, ay = np.interp(sa, knots, xy[:, 0]), np.interp(sa, knots, xy[:, 1])
        bx, by = np.interp(sb, knots, xy[:, 0]), np.interp(sb, knots, xy[:, 1])
        heading = np.unwrap(np.arctan2(by - ay, bx - ax))
        curvature = np.gradient(heading, grid)
        self._knots, self._xy = knots, xy
        self._grid, self._heading, self._curvature = grid, heading, curvature
        self._build_table()

    def evaluate(self, s):
        """Return (x, y, heading, curvature) at the arc lengths ``s`` [m], clamped."""
        s_arr = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        x = np.interp(s_arr, self._knots, self._xy[:, 0])
        y = np.interp(s_arr, self._knots, self._xy[:, 1])
        h = np.interp(s_arr, self._grid, self._heading)
        c = np.interp(s_arr, self._grid, self._curvature)
        return x, y, h, c


# ---------------------------------------------------------------------------------------------
# Analytic curves (exact curvature), for tests, benchmarks and as examples of the curve protocol.


class LineCurve:
    """Straight segment from ``start`` along ``heading`` [rad], of ``length`` [m]."""

    def __init__(self, start=(0.0, 0.0), heading=0.0, length=2000.0):
        self.x0, self.y0 = (float(v) for v in start)
        self.heading = float(heading)
        self.length = float(length)

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        return (self.x0 + s * math.cos(self.heading), self.y0 + s * math.sin(self.heading),
                np.full_like(s, self.heading), np.zeros_like(s))


class CircleCurve:
    """
    Circle of ``radius`` [m] about ``center``, from angle ``phase`` [rad], ``turns`` turns.

    Anticlockwise for ``direction`` = +1, clockwise for -1.

    """

    def __init__(self, center=(0.0, 0.0), radius=300.0, phase=0.0, turns=1.0, direction=1):
        self.cx, self.cy = (float(v) for v in center)
        self.radius = float(radius)
        self.phase = float(phase)
        self.direction = 1.0 if direction > 0 else -1.0
        self.length = 2.0 * math.pi * self.radius * float(turns)

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        a = self.phase + self.direction * s / self.radius
        x = self.cx + self.radius * np.cos(a)
        y = self.cy + self.radius * np.sin(a)
        h = a + self.direction * 0.5 * math.pi
        return x, y, h, np.full_like(s, self.direction / self.radius)


class LemniscateCurve:
    """
    Lemniscate of Gerono x = a sin t, y = a sin t cos t, arc-length parameterized numerically.

    t(s) is a cubic spline of the Simpson-integrated arc length, so |dp/ds| = 1 to ~1e-9.

    The figure of eight crosses itself at the origin, which exercises the local projection.

    """

    def __init__(self, a=600.0, samples=20001):
        self.a = float(a)
        t = np.linspace(0.0, 2.0 * math.pi, samples)
        dx = self.a * np.cos(t)
        dy = self.a * np.cos(2.0 * t)
        speed = np.hypot(dx, dy)
        s = cumulative_simpson(speed, x=t, initial=0.0)
        self._t_of_s = CubicSpline(s, t)
        self.length = float(s[-1])

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        t = self._t_of_s(s)
        a = self.a
        x, y = a * np.sin(t), a * np.sin(t) * np.cos(t)
        dx, dy = a * np.cos(t), a * np.cos(2.0 * t)
        ddx, ddy = -a * np.sin(t), -2.0 * a * np.sin(2.0 * t)
        h = np.arctan2(dy, dx)
        c = (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3
        return x, y, h, c
