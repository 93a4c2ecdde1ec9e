"""
Nearest point of a path: the one projection every package uses (pure: numpy only).

A path is anything with ``length`` [m] and a scalar ``evaluate(s)`` returning (x, y, heading,
curvature); the caller keeps a table of its points every ``TABLE_STEP`` metres
(:func:`build_table`). The planner's ``PHPath``, the tracker's ``ExactPath`` and
``PolylinePath``, the avoider and the evaluation all locate the UAV with :func:`project`.
"""

import math

import numpy as np

#: [m] spacing of the coarse table.
TABLE_STEP = 1.0
#: Newton steps of the refinement (quadratic convergence: 1e-9 m long before).
NEWTON_ITERATIONS = 8
#: [m] a Newton step shorter than this ends the refinement (the next one would be ~1e-18 m).
NEWTON_TOL = 1e-9


def build_table(evaluate, length, step=TABLE_STEP):
    """Return (s, xy) of the coarse table: arc lengths (m,) and points (m, 2) [m]."""
    n = max(2, int(math.ceil(length / step)) + 1)
    s = np.linspace(0.0, float(length), n)
    x, y, _, _ = evaluate(s)
    return s, np.column_stack([x, y])


def check_xy(xy):
    """Return ``xy`` as a finite float array of shape (2,), or raise ValueError naming it."""
    q = np.asarray(xy, dtype=float).reshape(-1)
    if q.shape != (2,) or not np.all(np.isfinite(q)):
        raise ValueError(f'xy must be a finite (x, y) pair [m], got {np.asarray(xy)!r}')
    return q


def project(evaluate, table_s, table_xy, xy, s_hint=None, window=50.0, start=None):
    """
    Return the arc length [m] of the point of a path closest to ``xy``.

    Parameters
    ----------
    evaluate : callable
        Scalar ``evaluate(s) -> (x, y, heading, curvature)`` of the path.
    table_s, table_xy : ndarray, shapes (m,), (m, 2)
        The coarse table of :func:`build_table`.
    xy : array_like, shape (2,)
        Query point [m].
    s_hint : float, optional
        Previous arc length [m]; the search is then restricted to
        ``[s_hint - window, s_hint + window]``. Global search when None.
    window : float
        Half width [m] of the local search, > 0.
    start : float, optional
        A close guess of the answer [m] (the previous answer moved on by the distance flown):
        Newton starts there, inside one table cell on either side, and the table search runs
        only when it does not converge there. The answer is the same within NEWTON_TOL.

    Returns
    -------
    float
        s in [0, length].

    Raises
    ------
    ValueError
        Non-finite ``xy``, ``s_hint`` or non-positive ``window``.

    Notes
    -----
    Coarse search over the table, then Newton on f(s) = (p(s) - q) . t(s) = 0,
    f'(s) = 1 + c(s) (p(s) - q) . n(s), kept inside the table cell on either side of the
    coarse minimum (a point near a centre of curvature keeps the coarse answer). On a closed
    path traversed more than once the earliest near-minimal table point wins.

    """
    if type(xy) is tuple and len(xy) == 2 and math.isfinite(xy[0] + xy[1]):
        q = xy                               # the hot path: a tuple of two finite floats
    else:
        q = check_xy(xy)
    if not (math.isfinite(window) and window > 0.0):
        raise ValueError(f'window must be > 0 [m], got {window!r}')
    ts, txy = table_s, table_xy
    qx, qy = float(q[0]), float(q[1])
    if start is not None and math.isfinite(start):
        s0 = min(max(float(start), float(ts[0])), float(ts[-1]))
        s = _newton(evaluate, qx, qy, s0, max(s0 - TABLE_STEP, float(ts[0])),
                    min(s0 + TABLE_STEP, float(ts[-1])))
        if s is not None:
            return s
    if s_hint is None:
        lo, hi = 0, len(ts)
    else:
        if not math.isfinite(s_hint):
            raise ValueError(f's_hint must be finite [m], got {s_hint!r}')
        lo = int(np.searchsorted(ts, s_hint - window, side='left'))
        hi = int(np.searchsorted(ts, s_hint + window, side='right'))
        lo, hi = max(0, min(lo, len(ts) - 1)), max(lo + 1, min(hi, len(ts)))
    seg = txy[lo:hi]
    d2 = (seg[:, 0] - q[0]) ** 2 + (seg[:, 1] - q[1]) ** 2
    d2min = d2.min()
    k = lo + int(np.argmax(d2 <= d2min + 1e-6 * (1.0 + d2min)))
    a = float(ts[max(k - 1, 0)])
    b = float(ts[min(k + 1, len(ts) - 1)])
    s = float(ts[k])
    out = _newton(evaluate, qx, qy, s, a, b, strict=False)
    return s if out is None else out


def _newton(evaluate, qx, qy, s, a, b, strict=True):
    """
    Newton on f(s) = (p(s) - q) . t(s) from ``s``, kept in [a, b] (:func:`project`, notes).

    Returns the arc length once a step is shorter than NEWTON_TOL; otherwise (no convergence
    within NEWTON_ITERATIONS, f' < 0.1 near a centre of curvature, or, ``strict``, stuck at
    an end of the bracket that is not an end of the path) None with ``strict``, else the last
    iterate.
    """
    for _ in range(NEWTON_ITERATIONS):
        x, y, h, c = evaluate(s)
        dx, dy = float(x) - qx, float(y) - qy
        ch, sh = math.cos(h), math.sin(h)
        f = dx * ch + dy * sh
        fp = 1.0 + float(c) * (-dx * sh + dy * ch)
        if fp < 0.1:
            return None if strict else s
        s_new = min(max(s - f / fp, a), b)
        if abs(s_new - s) < NEWTON_TOL:
            if strict and s_new in (a, b) and abs(f) > NEWTON_TOL:
                return None          # the minimum lies beyond the bracket
            return s_new
        s = s_new
    return None if strict else s
