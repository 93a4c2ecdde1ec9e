"""
Benchmark of the path-following laws of backstep_tracker, all laws on the same paths in one run.

Run by hand (not a test):
``.venv/bin/python bench/bench_tracker.py [--quick] [--out docs/figures]``.
Prints Markdown tables for docs/BENCHMARKS.md (issue 5, section "Benchmark") and writes the
plots ``tracker_*.png`` into ``--out``. Progress goes to stderr.

Setup (every law with the default ``TrackerConfig``, only ``law`` changes):

- paths: the paper's avoidance path (0, 0, pi/9) -> Q -> (200, 500, 17 pi/18) planned by
  ``ph_planner.path.plan_path`` with kappa_max = 0.01 1/m, Q = (215, 200) with heading
  pi/9 + 76.4 deg (section 5) or, when that is infeasible, the largest feasible turn angle
  (searched to 0.1 deg); a circle of radius 300 m (1.25 turns, anticlockwise); a lemniscate of
  Bernoulli of half-width a = 400 m (max curvature 3/a = 0.0075 1/m < omega_max / v = 0.01).
- conditions: none; sideslip beta(t) = 0.1 sin(2 pi 0.1 t) rad (its rate enters psi');
  constant wind (0, +5) m/s (blowing towards +y, i.e. from the south); speed error +-10 %.
- starts: on the path (its start pose), and 20 m to the left of it with the course turned
  30 deg further left (away from the path).
- 50 m/s, omega_max 0.5 rad/s (tracker and vehicle), dt 0.02 s, RK4
  (``backstep_tracker.closed_loop.fly``); each run ends when the tracker reports the goal.

Measures, all from the flown trajectory, the same for every law (not from each law's own
virtual target):

- e: signed distance to the closest point of the path (local projection around the tracker's
  s, refined by Newton), > 0 left of the path; psi_err = path heading there - ground course;
- transient: a run is "in" from the first time |e| <= 2 m (t_in; t = 0 for the on-path starts);
  RMS and max |e| and RMS psi_err are taken from t_in to the goal. "n.c." = never within 2 m;
- effort: integral of omega^2 dt over the whole run [rad^2/s]; sat: fraction of the run with the
  law's output beyond omega_max.
"""

import argparse
import math
import os
from pathlib import Path
import sys
import time

import numpy as np
from scipy.integrate import cumulative_simpson
from scipy.interpolate import CubicSpline

from backstep_tracker.closed_loop import fly
from backstep_tracker.config import LAWS, TrackerConfig
from backstep_tracker.frenet import wrap_angle
from backstep_tracker.laws import Tracker
from backstep_tracker.reference import CircleCurve, ExactPath
from ph_planner.design import InfeasibleCurvatureError
from ph_planner.path import plan_path


def _paper():
    """Return tests/paper_scenario.py's scenario (config/mission_paper.yaml's numbers)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # the repository root
    from tests.paper_scenario import paper_scenario

    return paper_scenario()


#: Paper section 5 scenario, from its mission file (start, the printed Q and alpha, goal).
_SC = _paper()
PAPER_START = tuple(_SC.start)
PAPER_Q = tuple(_SC.paper_q)
PAPER_TURN_DEG = math.degrees(_SC.paper_alpha)
PAPER_GOAL = tuple(_SC.goal)
KAPPA_MAX = _SC.config.kappa_max
#: Simulation.
DT = 0.02
WIND = (0.0, 5.0)
BETA_AMPLITUDE, BETA_FREQUENCY = 0.1, 0.1
OFFSET_M, OFFSET_DEG = 20.0, 30.0
#: Transient: a run counts from the first time |e| <= IN_BAND [m].
IN_BAND = 2.0
#: Half window [m] of the local projection used for the measures.
PROJECTION_WINDOW = 60.0

CONDITIONS = {
    'none': {},
    'sideslip': {'sideslip': (BETA_AMPLITUDE, BETA_FREQUENCY, 0.0)},
    'wind': {'wind': WIND},
    'speed +10%': {'speed_error': 0.1},
    'speed -10%': {'speed_error': -0.1},
}
STARTS = ('on path', f'{OFFSET_M:g} m / {OFFSET_DEG:g} deg off')


class FastPH:
    """
    The same PH segments as a ``PHPath``, with a cached inversion of the arc length.

    Parameters
    ----------
    ph : ph_planner.path.PHPath
        The planned path.

    Notes
    -----
    ``PHPath.evaluate`` inverts s(t) from scratch (up to 60 safeguarded Newton steps) at every
    call, which made L1 (a look-ahead search per step) cost ~5 ms a step. Here t(s) starts from
    a table (0.25 m spacing, linear in the continuous index k + t) and takes 3 Newton steps on
    the exact quintic s(t), ds/dt = |w(t)|^2; the geometry is the PH closed form (ERRATA 2.2).
    :meth:`max_deviation` checks it against ``PHPath.evaluate``.

    """

    def __init__(self, ph):
        self.ph = ph
        self.length = float(ph.length)
        self.breaks = np.asarray(ph.breaks, dtype=float)
        segs = ph.segments
        self._w = np.array([[c.w0, c.w1, c.w2] for c in segs], dtype=complex)
        self._cp = np.array([c.control_points for c in segs], dtype=float)
        self._sc = np.array([c.arc_length_coefficients for c in segs], dtype=float)
        grid = np.linspace(0.0, self.length, int(math.ceil(self.length / 0.25)) + 1)
        k, t = ph.locate(grid)
        self._grid, self._index = grid, k + t

    def _segment(self, s):
        k = np.clip(np.searchsorted(self.breaks, s, side='right') - 1, 0, len(self._w) - 1)
        return k, s - self.breaks[k]

    def evaluate(self, s):
        """Return (x, y, heading, curvature) at arc lengths ``s`` [m] (clamped)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        k, local = self._segment(s)
        t = np.clip(np.interp(s, self._grid, self._index) - k, 0.0, 1.0)
        w0, w1, w2 = (self._w[k, j] for j in range(3))
        sc = self._sc[k]
        for _ in range(3):
            u = 1.0 - t
            basis = np.stack([math.comb(5, j) * u ** (5 - j) * t ** j for j in range(6)], -1)
            f = np.sum(basis * sc, axis=-1) - local
            wt = w0 * u * u + 2.0 * w1 * u * t + w2 * t * t
            t = np.clip(t - f / np.maximum(np.abs(wt) ** 2, 1e-12), 0.0, 1.0)
        u = 1.0 - t
        wt = w0 * u * u + 2.0 * w1 * u * t + w2 * t * t
        dwt = 2.0 * (w1 - w0) * u + 2.0 * (w2 - w1) * t
        basis = np.stack([math.comb(5, j) * u ** (5 - j) * t ** j for j in range(6)], -1)
        xy = np.einsum('...j,...jd->...d', basis, self._cp[k])
        heading = np.angle(wt * wt)
        kappa = 2.0 * (np.conj(wt) * dwt).imag / np.abs(wt) ** 4
        return xy[..., 0], xy[..., 1], heading, kappa

    def max_deviation(self, n=4001):
        """Return the max |difference| of (x, y), heading, curvature to ``PHPath.evaluate``."""
        s = np.linspace(0.0, self.length, n)
        a, b = self.evaluate(s), self.ph.evaluate(s)
        pos = float(np.max(np.hypot(a[0] - b[0], a[1] - b[1])))
        head = float(np.max(np.abs(wrap_angle(a[2] - b[2]))))
        return pos, head, float(np.max(np.abs(a[3] - b[3])))


class BernoulliCurve:
    """
    Lemniscate of Bernoulli x = a cos t / (1 + sin^2 t), y = a sin t cos t / (1 + sin^2 t).

    One loop from (a, 0) heading +y, through the origin (a self-crossing at right angles).
    Arc-length parameterized like ``backstep_tracker.reference.LemniscateCurve`` (spline of t(s)
    from the Simpson-integrated speed); heading and curvature from the analytic derivatives.
    Curvature |kappa| = 3 r / a^2, at most 3 / a at the tips.

    """

    def __init__(self, a=400.0, samples=40001):
        self.a = float(a)
        t = np.linspace(0.0, 2.0 * math.pi, samples)
        dx, dy, _, _ = self._derivatives(t)
        s = cumulative_simpson(np.hypot(dx, dy), x=t, initial=0.0)
        self._t_of_s = CubicSpline(s, t)
        self.length = float(s[-1])

    def _derivatives(self, t):
        a = self.a
        d, dd, ddd = 1.0 + np.sin(t) ** 2, np.sin(2.0 * t), 2.0 * np.cos(2.0 * t)
        out = []
        for n, dn, ddn in ((a * np.cos(t), -a * np.sin(t), -a * np.cos(t)),
                           (0.5 * a * np.sin(2.0 * t), a * np.cos(2.0 * t),
                            -2.0 * a * np.sin(2.0 * t))):
            first = (dn * d - n * dd) / d ** 2
            second = (ddn * d - n * ddd) / d ** 2 - 2.0 * dd * (dn * d - n * dd) / d ** 3
            out.append((first, second))
        return out[0][0], out[1][0], out[0][1], out[1][1]

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        t = self._t_of_s(s)
        d = 1.0 + np.sin(t) ** 2
        x, y = self.a * np.cos(t) / d, 0.5 * self.a * np.sin(2.0 * t) / d
        dx, dy, ddx, ddy = self._derivatives(t)
        return x, y, np.arctan2(dy, dx), (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3


def required_yaw_rate(path, condition, v_cmd=50.0):
    """
    Return max over the path of the |omega| that exact tracking needs [rad/s].

    Notes
    -----
    With air speed Va, wind w and path heading chi (= ground course on the path), the air
    course psi obeys Va sin(psi - chi) = -w_perp, so psi' = chi' Vg / (Va cos(psi - chi)) with
    chi' = c Vg and Vg = Va cos(psi - chi) + w_par: omega = c Vg^2 / (Va cos(psi - chi)) - beta'.
    Sideslip adds max|beta'| = 2 pi f A (the laws do not feed it forward by default).

    """
    kw = CONDITIONS[condition]
    va = (1.0 + kw.get('speed_error', 0.0)) * v_cmd
    wx, wy = kw.get('wind', (0.0, 0.0))
    s = np.linspace(0.0, path.length, 4001)
    _, _, h, c = path.evaluate(s)
    w_par = wx * np.cos(h) + wy * np.sin(h)
    w_perp = -wx * np.sin(h) + wy * np.cos(h)
    va_cos = np.sqrt(va * va - w_perp ** 2)
    need = np.abs(c) * (va_cos + w_par) ** 2 / va_cos
    beta_rate = 2.0 * math.pi * BETA_FREQUENCY * BETA_AMPLITUDE if 'sideslip' in kw else 0.0
    return float(np.max(need)) + beta_rate


def paper_path(kappa_max=KAPPA_MAX):
    """
    Plan the paper's avoidance path; return (ExactPath, turn angle used [deg], PathPlan, note).

    Tries the paper's 76.4 deg; if infeasible at kappa_max, bisects (0.1 deg) for the largest
    feasible turn angle in [0, 76.4] deg (feasibility assumed monotone in the angle here; seen
    at kappa_max 0.01: 50 deg feasible, 60, 70 and 76.4 deg not).

    """
    def plan(turn_deg):
        q = (*PAPER_Q, PAPER_START[2] + math.radians(turn_deg))
        return plan_path([PAPER_START, q, PAPER_GOAL], kappa_max=kappa_max)

    try:
        result, turn, note = plan(PAPER_TURN_DEG), PAPER_TURN_DEG, 'paper turn angle'
    except InfeasibleCurvatureError as err:
        note = f'76.4 deg infeasible ({str(err).splitlines()[0][:90]}...)'
        lo, hi = 0.0, PAPER_TURN_DEG
        result = plan(lo)
        while hi - lo > 0.1:
            mid = 0.5 * (lo + hi)
            try:
                result, lo = plan(mid), mid
            except InfeasibleCurvatureError:
                hi = mid
        turn = lo
    fast = FastPH(result.path)
    return ExactPath(fast), turn, result, note, fast.max_deviation()


def make_paths(quick):
    """Return {name: (path, info)} of the benchmark paths."""
    path, turn, plan, note, dev = paper_path()
    paths = {'paper': (path, {'turn_deg': turn, 'plan': plan, 'note': note, 'dev': dev})}
    if not quick:
        paths['circle R300'] = (ExactPath(CircleCurve(radius=300.0, turns=1.25)), {})
        paths['lemniscate a400'] = (ExactPath(BernoulliCurve(a=400.0)), {})
    return paths


def start_pose(path, which):
    """Start on the path, or OFFSET_M to the left with the course OFFSET_DEG further left."""
    x, y, h = path.start
    if which == STARTS[0]:
        return (x, y, h)
    return (x - OFFSET_M * math.sin(h), y + OFFSET_M * math.cos(h), h + math.radians(OFFSET_DEG))


def geometric_errors(path, res, wind, speed_error, v_cmd):
    """
    Return (s_closest, e, psi_err) of a run, measured on the flown trajectory.

    Closest point: minimum over a 1 m grid of +-PROJECTION_WINDOW around the tracker's s, then
    3 Newton steps on (p(s) - q) . t(s) = 0 kept within the grid cell.

    """
    q = np.column_stack([res.x, res.y])
    offsets = np.arange(-PROJECTION_WINDOW, PROJECTION_WINDOW + 0.5, 1.0)
    grid = np.clip(res.s[:, None] + offsets[None, :], 0.0, path.length)
    gx, gy, _, _ = path.evaluate(grid)
    k = np.argmin((gx - q[:, :1]) ** 2 + (gy - q[:, 1:]) ** 2, axis=1)
    s0 = grid[np.arange(len(k)), k]
    s = s0.copy()
    for _ in range(3):
        x, y, h, c = path.evaluate(s)
        dx, dy = x - q[:, 0], y - q[:, 1]
        f = dx * np.cos(h) + dy * np.sin(h)
        fp = np.maximum(1.0 + c * (-dx * np.sin(h) + dy * np.cos(h)), 0.1)
        s = np.clip(np.clip(s - f / fp, s0 - 1.0, s0 + 1.0), 0.0, path.length)
    x, y, h, _ = path.evaluate(s)
    dx, dy = x - q[:, 0], y - q[:, 1]
    e = dx * np.sin(h) - dy * np.cos(h)
    v_true = (1.0 + speed_error) * v_cmd
    gvx = v_true * np.cos(res.psi) + wind[0]
    gvy = v_true * np.sin(res.psi) + wind[1]
    psi_err = wrap_angle(h - np.arctan2(gvy, gvx))
    return s, e, psi_err


def run_case(path, law, condition, start, **overrides):
    """Fly one law on one path (config ``overrides``); return (metrics dict, SimResult, e)."""
    config = TrackerConfig(law=law, **overrides)
    kwargs = CONDITIONS[condition]
    duration = 1.6 * path.length / config.cruise_speed + 20.0
    res = fly(Tracker(config, path), start_pose(path, start), duration, dt=DT,
                   stop_at_goal=True, **kwargs)
    s, e, psi_err = geometric_errors(path, res, kwargs.get('wind', (0.0, 0.0)),
                                     kwargs.get('speed_error', 0.0), config.cruise_speed)
    live = ~res.goal_reached & (s < path.length - 1e-6)
    inside = np.flatnonzero(live & (np.abs(e) <= IN_BAND))
    m = {'goal': bool(res.goal_reached[-1]), 't_end': float(res.t[-1]),
         'effort': float(np.sum(res.omega[live] ** 2) * DT),
         'sat': float(np.mean(res.saturated[live])) if np.any(live) else 0.0}
    if inside.size == 0:
        m.update(t_in=math.nan, rms=math.nan, max=math.nan, psi_rms=math.nan,
                 tail_rms=float(np.sqrt(np.mean(e[live][len(e[live]) // 2:] ** 2))))
    else:
        i0 = inside[0]
        win = live.copy()
        win[:i0] = False
        m.update(t_in=float(res.t[i0]), rms=float(np.sqrt(np.mean(e[win] ** 2))),
                 max=float(np.max(np.abs(e[win]))),
                 psi_rms=float(np.degrees(np.sqrt(np.mean(psi_err[win] ** 2)))))
    return m, res, e


def extra_runs(paper, t_start):
    """
    Sensitivity runs on the paper path, start on path; return [(label, law, condition, m)].

    - L1 distance and pure-pursuit look-ahead shorter than the default 120 m;
    - the sideslip rate fed forward (``use_beta_dot``);
    - the paper path planned with kappa_max = 0.008 1/m (20 % margin to omega_max / v).
    """
    runs = []
    for cond in ('none', 'wind'):
        for d in (40.0, 60.0, 80.0):
            runs.append((paper, f'L1 = {d:g} m', 'l1', cond, {'l1_distance': d}))
            runs.append((paper, f'look-ahead {d:g} m', 'pure_pursuit', cond,
                         {'pp_lookahead': d}))
    for law in ('backstepping', 'backstepping_tuned', 'lsp'):
        runs.append((paper, 'use_beta_dot', law, 'sideslip', {'use_beta_dot': True}))
    margin, turn, _, _, _ = paper_path(0.008)
    for cond in ('none', 'wind'):
        for law in LAWS:
            runs.append((margin, f'kappa_max 0.008 (Q heading +{turn:.1f} deg)', law, cond, {}))
    out = []
    for i, (path, label, law, cond, overrides) in enumerate(runs):
        m, _, _ = run_case(path, law, cond, STARTS[0], **overrides)
        out.append((label, law, cond, m))
        print(f'\r[extra {i + 1}/{len(runs)}] {label}, {law}, {cond}: '
              f'{time.perf_counter() - t_start:.0f} s          ', end='', file=sys.stderr,
              flush=True)
    return out


def _fmt(m, key, digits=2):
    value = m[key]
    return 'n.c.' if math.isnan(value) else f'{value:.{digits}f}'


def plots(out, paths, series):
    """Write tracker_paper_xte.png, tracker_paper_xte_offset.png and tracker_paths.png."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    os.makedirs(out, exist_ok=True)
    written = []
    for start, fname in ((STARTS[0], 'tracker_paper_xte.png'),
                         (STARTS[1], 'tracker_paper_xte_offset.png')):
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), sharey=False)
        for ax, cond in zip(axes, ('none', 'wind'), strict=True):
            for law in LAWS:
                key = ('paper', cond, start, law)
                if key in series:
                    res, e = series[key]
                    ax.plot(res.t, e, label=law, lw=1.2)
            ax.axhline(0.0, color='k', lw=0.5)
            ax.set_title(f'paper path, {cond}, start {start}')
            ax.set_xlabel('t [s]')
            ax.set_ylabel('cross-track error e [m] (> 0 left)')
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(out, fname), dpi=110)
        plt.close(fig)
        written.append(fname)
    names = list(paths)
    fig, axes = plt.subplots(2, len(names), figsize=(5.2 * len(names), 9.5), squeeze=False)
    for row, cond in enumerate(('none', 'wind')):
        for col, name in enumerate(names):
            ax = axes[row][col]
            path = paths[name][0]
            px, py, _, _ = path.evaluate(np.linspace(0.0, path.length, 2000))
            ax.plot(px, py, 'k-', lw=3, alpha=0.25, label='path')
            for law in LAWS:
                key = (name, cond, STARTS[1], law)
                if key in series:
                    res, _ = series[key]
                    ax.plot(res.x, res.y, lw=1.0, label=law)
            ax.set_aspect('equal')
            ax.set_title(f'{name}, {cond}, start {STARTS[1]}', fontsize=9)
            ax.set_xlabel('x east [m]')
            ax.set_ylabel('y north [m]')
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, 'tracker_paths.png'), dpi=100)
    plt.close(fig)
    written.append('tracker_paths.png')
    return written


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 2)[2])
    ap.add_argument('--quick', action='store_true',
                    help='paper path only, conditions none and wind (20 runs + 25 extra, ~30 s)')
    ap.add_argument('--out', default='docs/figures',
                    help='folder of the plots (default %(default)s)')
    ap.add_argument('--no-plots', action='store_true', help='skip the plots')
    args = ap.parse_args()
    t_start = time.perf_counter()
    paths = make_paths(args.quick)
    conditions = ('none', 'wind') if args.quick else tuple(CONDITIONS)
    cases = [(name, cond, start) for name in paths for cond in conditions for start in STARTS]
    total = len(cases) * len(LAWS)
    results, series = {}, {}
    done = 0
    for name, cond, start in cases:
        path = paths[name][0]
        for law in LAWS:
            m, res, e = run_case(path, law, cond, start)
            results[(name, cond, start, law)] = m
            if cond in ('none', 'wind') and (name == 'paper' or start == STARTS[1]):
                series[(name, cond, start, law)] = (res, e)
            done += 1
            print(f'\r[{done}/{total}] {name}, {cond}, {start}, {law}: '
                  f'{time.perf_counter() - t_start:.0f} s          ', end='', file=sys.stderr,
                  flush=True)
    extras = extra_runs(paths['paper'][0], t_start)
    print(file=sys.stderr)
    written = [] if args.no_plots else plots(args.out, paths, series)
    elapsed = time.perf_counter() - t_start

    info = paths['paper'][1]
    plan = info['plan']
    print(f'Command: `.venv/bin/python bench/bench_tracker.py{" --quick" if args.quick else ""}`'
          f' ({total} runs, {elapsed:.0f} s)\n')
    print(f'Paper path: Q = (215, 200) with heading pi/9 + {info["turn_deg"]:.1f} deg '
          f'({info["note"]}); length {paths["paper"][0].length:.1f} m, max|kappa| per segment '
          f'{np.array2string(plan.max_curvature, precision=5)} 1/m, curvature jump at Q '
          f'{np.array2string(plan.curvature_jumps, precision=5)} 1/m. Cached PH evaluation vs '
          f'PHPath.evaluate: max deviation {info["dev"][0]:.1e} m, {info["dev"][1]:.1e} rad, '
          f'{info["dev"][2]:.1e} 1/m.\n')
    print('Cross-track error e after the transient, RMS / max [m] (t_in = first |e| <= 2 m; '
          'n.c. = never within 2 m):\n')
    print('| path | condition | start | ' + ' | '.join(LAWS) + ' |')
    print('|---|---|---|' + '---|' * len(LAWS))
    for name, cond, start in cases:
        cells = []
        for law in LAWS:
            m = results[(name, cond, start, law)]
            cells.append('n.c.' if math.isnan(m['rms']) else f'{m["rms"]:.2f} / {m["max"]:.2f}')
        print(f'| {name} | {cond} | {start} | ' + ' | '.join(cells) + ' |')

    print('\nAll measures: t_in [s], RMS e [m], max |e| [m], RMS heading error [deg] (from '
          't_in), effort = integral omega^2 dt [rad^2/s] and saturated time [%] (whole run), '
          'goal reached:\n')
    print('| path | condition | start | law | t_in | RMS e | max e | RMS psi_err | effort | '
          'sat % | goal |')
    print('|---|---|---|---|---|---|---|---|---|---|---|')
    for (name, cond, start, law), m in results.items():
        print(f'| {name} | {cond} | {start} | {law} | {_fmt(m, "t_in", 1)} | {_fmt(m, "rms")} '
              f'| {_fmt(m, "max")} | {_fmt(m, "psi_rms")} | {m["effort"]:.3f} '
              f'| {100.0 * m["sat"]:.1f} | {"yes" if m["goal"] else "no"} |')

    print('\nTargets (issue 5):\n')
    for law in ('backstepping', 'backstepping_tuned'):
        for cond, limit in (('none', 0.5), ('wind', 1.5)):
            for start in STARTS:
                m = results[('paper', cond, start, law)]
                ok = not math.isnan(m['rms']) and m['rms'] <= limit
                print(f'- {law}, paper path, {cond}, start {start}: RMS {_fmt(m, "rms")} m '
                      f'(target <= {limit} m): {"met" if ok else "NOT met"}')
    for law in ('backstepping', 'backstepping_tuned'):
        wins, lines = 0, []
        for case in cases:
            mine = results[(*case, law)]['rms']
            other = min((results[(*case, o)]['rms'] for o in ('l1', 'pure_pursuit')),
                        key=lambda r: math.inf if math.isnan(r) else r)
            better = not math.isnan(mine) and (math.isnan(other) or mine < other)
            wins += better
            if not better:
                lines.append(', '.join(case))
        print(f'- {law} has a lower RMS e than both L1 and pure pursuit in {wins} of '
              f'{len(cases)} cases' + (f'; not in: {"; ".join(lines)}' if lines else ''))
    print('\nPeak yaw rate that exact tracking of the path needs, max over s of '
          "|c| Vg^2 / (Va cos(psi - chi)) + max|beta'| [rad/s] (omega_max = 0.5):\n")
    print('| path | ' + ' | '.join(conditions) + ' |')
    print('|---|' + '---|' * len(conditions))
    for name, (path, _) in paths.items():
        print(f'| {name} | ' + ' | '.join(f'{required_yaw_rate(path, c):.3f}'
                                          for c in conditions) + ' |')
    print('\nExtra runs (start on path; RMS / max e [m], sat %):\n')
    print('| variant | law | condition | RMS / max e | sat % |')
    print('|---|---|---|---|---|')
    for label, law, cond, m in extras:
        print(f'| {label} | {law} | {cond} | {_fmt(m, "rms")} / {_fmt(m, "max")} '
              f'| {100.0 * m["sat"]:.1f} |')
    if written:
        print(f'\nPlots in {args.out}: ' + ', '.join(written))


if __name__ == '__main__':
    main()
