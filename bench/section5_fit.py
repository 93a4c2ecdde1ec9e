"""
Fit the paper's section 5 result with R_s and the tangent lengths free (by hand, not a test).

    .venv/bin/python bench/section5_fit.py [--starts 3] [--pool 30] [--seed 0] [--quick]

Section 5 prints the result of the printed avoidance method (section 2.3): interrupt point
Q = (215, 200) m and turn angle alpha = 76.4 deg anticlockwise, for a UAV flying the nominal
PH path (0, 0, pi/9) -> (200, 500, 17 pi/18) at 50 m/s, kappa_max = 0.01 1/m, an obstacle of
radius 20 m at 40 m/s, sensor range r = 100 m. The paper leaves out the obstacle start, the
UAV's safety radius R_s and the nominal path's tangent lengths (ERRATA "Section 2.3").
``tests/vo_avoider/paper_fit.py`` fits only the obstacle start (R_s = 5 m, planner's tangent
lengths, theta_o = 6.6 deg). This script widens the fit.

Model (the project's own functions, as in ``paper_fit.printed_decision``):

- nominal path: ``plan_path`` (planner's tangent lengths) or, when the tangent lengths are
  free, ``PHPath([ph_hermite(start, goal, eps_s, eps_g)])``; max|kappa| <= 0.01 1/m is a
  penalty residual 1e4 * max(0, kappa / kappa_max - 1) (0.01 % excess ~ 1 m);
- R_i = R_obstacle + R_s is the cone radius and the R of Q (q_margin = 0, as paper_scenario);
- detection time t_d = ``threats.first_detection`` (first instant the obstacle is within r
  AND on a collision course); the decision is ``interrupt.decide`` at the UAV pose on the
  nominal path at t_d, turn side rule 'opposite_obstacle_velocity';
- reading (a): Q as ``decide`` computes it, guidance time t = t_c (first contact with R_i);
- reading (b): the guidance time is the time of closest approach instead: same detection,
  same side and alpha, Q = ``interrupt.interrupt_point``(O + v_o t_cpa, ...) with t_cpa the
  cone report's ``time_closest`` of the deciding obstacle. (Evaluating the decision at the
  UAV's closest approach on the nominal path instead cannot be expressed: there p.w = 0, so
  ``collision_cones`` reports the obstacle as not approaching (or INSIDE) and ``decide``
  issues no decision. The script checks this for the fitted scenario and prints it.)

Residual (weights 1 m ~ 1 deg): (Q_x - 215, Q_y - 200, side * alpha - 76.4 deg [, kappa
penalty]); the best residual is its Euclidean norm. Free-parameter combinations: obstacle only
(x0, y0, heading theta_o; speed 40 m/s), + R_s (bounded to [0, 20] m), + tangent lengths
(eps_s, eps_g in [5, 5 x chord] m), all. Each combination is also fitted with theta_o held at
the paper's printed 6.6 deg. Fit per combination: a random pool of starts (obstacles placed on
a collision course with the nominal path), warm starts from the nested combinations' optima
and from the same combination of the other reading, scipy ``least_squares`` (trf, bounds) from
the best few, then a Nelder-Mead polish of the best. One process, no multiprocessing.
"""

import argparse
import dataclasses
import math
from pathlib import Path
import sys
import time

import numpy as np
from scipy.optimize import least_squares, minimize

from ph_planner.path import PHPath, plan_path
from ph_planner.quintic import ph_hermite
from vo_avoider.cones import ConeStatus
from vo_avoider.interrupt import decide, interrupt_point
from vo_avoider.threats import first_detection


def paper_scenario(*args, **kwargs):
    """Return tests/paper_scenario.py's scenario (config/mission_paper.yaml's numbers)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))   # the repository root
    from tests.paper_scenario import paper_scenario as read
    return read(*args, **kwargs)


SC = paper_scenario()
PAPER_Q = np.array(SC.paper_q, dtype=float)
PAPER_ALPHA_DEG = math.degrees(SC.paper_alpha)
OBS_SPEED = float(np.hypot(*SC.obstacle_velocity))
PAPER_THETA_DEG = math.degrees(math.atan2(SC.obstacle_velocity[1], SC.obstacle_velocity[0]))
KAPPA_MAX = SC.config.kappa_max
CHORD = math.hypot(SC.goal[0] - SC.start[0], SC.goal[1] - SC.start[1])
PLAN = plan_path([SC.start, SC.goal], KAPPA_MAX)
PLANNER_EPS = tuple(float(e) for e in PLAN.eps[0])
PLANNER_BOX = (0.1 * CHORD, 3.0 * CHORD)   # ph_planner's default tangent-length box

#: full parameter vector: x0 [m], y0 [m], theta_o [deg], R_s [m], eps_s [m], eps_g [m]
NAMES = ('x0', 'y0', 'theta_o', 'R_s', 'eps_s', 'eps_g')
DEFAULT = np.array([SC.obstacle_start[0], SC.obstacle_start[1], PAPER_THETA_DEG,
                    SC.config.safety_radius, PLANNER_EPS[0], PLANNER_EPS[1]])
LOWER = np.array([-2000.0, -2000.0, -1e4, 0.0, 5.0, 5.0])
UPPER = np.array([2000.0, 2000.0, 1e4, 20.0, 5.0 * CHORD, 5.0 * CHORD])
SCALE = np.array([10.0, 10.0, 1.0, 1.0, 50.0, 50.0])

COMBOS = {                       # label -> indices of the free parameters (theta_o free)
    'obstacle': (0, 1, 2),
    'obstacle + R_s': (0, 1, 2, 3),
    'obstacle + eps': (0, 1, 2, 4, 5),
    'all': (0, 1, 2, 3, 4, 5),
}
NESTED = {'obstacle': (), 'obstacle + R_s': ('obstacle',), 'obstacle + eps': ('obstacle',),
          'all': ('obstacle + R_s', 'obstacle + eps')}
BAD = 1e3        # residual components when no decision is issued
KAPPA_PENALTY = 1e4

_path_cache = {}


class Counter:
    n = 0


def nominal_path(eps_s, eps_g):
    """Return (PHPath, max|kappa|) of the nominal path with these tangent lengths."""
    key = (eps_s, eps_g)
    if key not in _path_cache:
        if key == PLANNER_EPS:
            path, kappa = PLAN.path, float(PLAN.max_curvature[0])
        else:
            curve = ph_hermite(SC.start, SC.goal, eps_s, eps_g)
            path, kappa = PHPath([curve]), float(curve.max_abs_curvature()[0])
        if len(_path_cache) > 4096:
            _path_cache.clear()
        _path_cache[key] = (path, kappa)
    return _path_cache[key]


def evaluate(full):
    """
    Run the printed method for a full parameter vector.

    Returns a dict with the decision quantities of both readings, or None when the obstacle is
    never detected on a collision course (or no decision is issued).

    """
    Counter.n += 1
    x0, y0, theta_deg, r_s, eps_s, eps_g = (float(v) for v in full)
    path, kappa = nominal_path(eps_s, eps_g)
    th = math.radians(theta_deg)
    vo = np.array([OBS_SPEED * math.cos(th), OBS_SPEED * math.sin(th)])
    o0 = np.array([x0, y0])
    radius = SC.obstacle_radius + r_s
    cfg = dataclasses.replace(SC.config, safety_radius=r_s)
    td = first_detection(path, SC.speed, o0, vo, radius, cfg.detection_range)
    if not math.isfinite(td):
        return None
    x, y, h, _ = (float(v) for v in path.evaluate(td * SC.speed))
    o = o0 + vo * td
    d = decide((x, y), h, SC.speed, [o], [vo], [radius], cfg)
    if not d.needed or not d.escapable:
        return None
    alpha_deg = math.degrees(d.side * d.alpha)
    t_cpa = float(d.report.time_closest[d.deciding])
    o_cpa = o + vo * t_cpa
    q_b = interrupt_point(o_cpa, vo, d.radius_q, h, d.side, printed=True)
    return dict(td=td, pose=(x, y, h), o_det=o, dist_det=float(np.hypot(*(o - (x, y)))),
                kappa=kappa, radius=radius, alpha_deg=alpha_deg, side=d.side,
                t_c=d.guidance_time, t_cpa=t_cpa,
                q={'a': np.asarray(d.q, float), 'b': np.asarray(q_b, float)},
                o_hat={'a': np.asarray(d.obstacle_at_t, float), 'b': o_cpa},
                miss=float(d.report.miss_distance[0]), path=path, vo=vo, o0=o0, cfg=cfg)


def residual_vector(full, reading, with_penalty=True):
    ev = evaluate(full)
    if ev is None:
        r = np.full(3, BAD)
        kap = nominal_path(float(full[4]), float(full[5]))[1]
    else:
        q = ev['q'][reading]
        r = np.array([q[0] - PAPER_Q[0], q[1] - PAPER_Q[1], ev['alpha_deg'] - PAPER_ALPHA_DEG])
        kap = ev['kappa']
    if with_penalty:
        pen = KAPPA_PENALTY * max(0.0, kap / KAPPA_MAX - 1.0) if math.isfinite(kap) else BAD
        r = np.append(r, pen)
    return r


def random_full(rng, free, heading_free, base=DEFAULT):
    """Draw a random full vector, the obstacle on a collision course with the nominal path."""
    full = np.array(base, float)
    if heading_free:
        full[2] = PAPER_THETA_DEG + rng.uniform(-60.0, 60.0)
    if 3 in free:
        full[3] = rng.uniform(0.0, 20.0)
    if 4 in free:
        for _ in range(100):
            es, eg = rng.uniform(40.0, 1500.0), rng.uniform(150.0, 2000.0)
            if nominal_path(es, eg)[1] <= KAPPA_MAX:
                full[4], full[5] = es, eg
                break
    path = nominal_path(full[4], full[5])[0]
    tc = rng.uniform(1.0, 0.95 * path.length / SC.speed)
    x, y, _, _ = (float(v) for v in path.evaluate(tc * SC.speed))
    th = math.radians(full[2])
    vo = OBS_SPEED * np.array([math.cos(th), math.sin(th)])
    n = np.array([-math.sin(th), math.cos(th)])
    off = rng.uniform(-1.0, 1.0) * (SC.obstacle_radius + full[3])
    full[0], full[1] = np.array([x, y]) + off * n - vo * tc
    return full


def fit_one(reading, combo, heading_free, warm, rng, pool, starts, nm_iter, base=None,
            free=None):
    """
    Fit one combination; return (best full vector, residual norm, evaluations, seconds).

    ``base`` holds the fixed parameters (default DEFAULT); ``free`` overrides the combination.
    """
    if free is None:
        free = tuple(i for i in COMBOS[combo] if heading_free or i != 2)
    base = DEFAULT.copy() if base is None else np.array(base, float)
    n0, t0 = Counter.n, time.perf_counter()

    def full_of(z):
        f = base.copy()
        f[list(free)] = z
        return f

    def fun(z):
        return residual_vector(full_of(z), reading)

    cands = [np.array(w, float) for w in warm]
    cands.append(base.copy())
    cands += [random_full(rng, free, heading_free, base) for _ in range(pool)]
    scored = []
    for c in cands:
        z = np.asarray(c, float)[list(free)]   # the fixed parameters stay at base
        scored.append((float(np.linalg.norm(fun(z))), tuple(z)))
    scored.sort()
    picked, seen = [], []
    for cost, z in scored:
        if cost >= BAD:
            break
        z = np.array(z)
        if any(np.linalg.norm((z - s) / SCALE[list(free)]) < 1.0 for s in seen):
            continue
        seen.append(z)
        picked.append(z)
        if len(picked) >= starts + len(warm):
            break
    lo, hi, sc = LOWER[list(free)], UPPER[list(free)], SCALE[list(free)]
    best_z, best_cost = None, math.inf
    for z in picked:
        z = np.clip(z, lo + 1e-9, hi - 1e-9)
        try:
            res = least_squares(fun, z, bounds=(lo, hi), x_scale=sc, diff_step=1e-3,
                                method='trf', xtol=1e-12, ftol=1e-12, gtol=1e-12,
                                max_nfev=40 * len(free))
            z, cost = res.x, float(np.linalg.norm(res.fun))
        except ValueError:
            cost = float(np.linalg.norm(fun(z)))
        if cost < best_cost:
            best_z, best_cost = z.copy(), cost
    if best_z is None:
        return None, math.inf, Counter.n - n0, time.perf_counter() - t0

    def cost_nm(u):
        z = best_z + u * sc
        if np.any(z < lo) or np.any(z > hi):
            return 1e12
        r = fun(z)
        return float(r @ r)

    if nm_iter > 0 and best_cost > 1e-6:
        res = minimize(cost_nm, np.zeros(len(free)), method='Nelder-Mead',
                       options={'xatol': 1e-9, 'fatol': 1e-14, 'maxfev': nm_iter,
                                'initial_simplex': None})
        if math.sqrt(res.fun) < best_cost:
            best_z, best_cost = best_z + res.x * sc, math.sqrt(res.fun)
    return full_of(best_z), best_cost, Counter.n - n0, time.perf_counter() - t0


def describe(full, reading):
    ev = evaluate(full)
    r = residual_vector(full, reading, with_penalty=False)
    return ev, r


def closest_approach_check(full):
    """Decision at the UAV's closest approach on the nominal path (reading b'), for the text."""
    ev = evaluate(full)
    if ev is None:
        return 'no detection'
    path, vo, o0, cfg = ev['path'], ev['vo'], ev['o0'], ev['cfg']
    ts = np.linspace(0.0, path.length / SC.speed, 4001)
    x, y, h, _ = path.evaluate(ts * SC.speed)
    dist = np.hypot(o0[0] + vo[0] * ts - x, o0[1] + vo[1] * ts - y)
    k = int(np.argmin(dist))
    d = decide((float(x[k]), float(y[k])), float(h[k]), SC.speed, [o0 + vo * ts[k]], [vo],
               [ev['radius']], cfg)
    return (f't = {ts[k]:.2f} s, distance {dist[k]:.1f} m (R_i {ev["radius"]:.1f} m), status '
            f'{ConeStatus(int(d.report.status[0])).name}, decision needed: {d.needed}')


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip(),
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog='See the module docstring for the model.')
    ap.add_argument('--starts', type=int, default=3,
                    help='least-squares starts per fit from the random pool (default 3)')
    ap.add_argument('--pool', type=int, default=30,
                    help='random candidate starts scored per fit (default 30)')
    ap.add_argument('--nm-iter', type=int, default=300,
                    help='Nelder-Mead polish evaluations of the best (default 300, 0 = off)')
    ap.add_argument('--seed', type=int, default=0, help='random seed (default 0)')
    ap.add_argument('--readings', default='ab', help="readings to fit: 'a', 'b' or 'ab'")
    ap.add_argument('--heading', choices=('free', 'fixed', 'both'), default='both',
                    help='theta_o free, held at 6.6 deg, or both (default both)')
    ap.add_argument('--quick', action='store_true', help='--starts 2 --pool 15 --nm-iter 80')
    ap.add_argument('--rs-scan', default='',
                    help='comma-separated R_s values [m]: also fit (x0, y0, eps_s, eps_g) with '
                         'theta_o = 6.6 deg and R_s held at each value, reading a')
    ap.add_argument('--skip-main', action='store_true',
                    help='skip the main table (use with --rs-scan)')
    args = ap.parse_args(argv)
    if args.quick:
        args.starts, args.pool, args.nm_iter = 2, 15, 80
    rng = np.random.default_rng(args.seed)
    modes = {'free': (True,), 'fixed': (False,), 'both': (True, False)}[args.heading]
    t_all = time.perf_counter()
    results = {}
    for heading_free in (() if args.skip_main else modes):
        for reading in args.readings:
            for combo in COMBOS:
                warm = [results[(r, c, heading_free)][0] for c in NESTED[combo]
                        for r in (reading,) if (r, c, heading_free) in results]
                for r2 in 'ab':
                    if (r2, combo, heading_free) in results and r2 != reading:
                        warm.append(results[(r2, combo, heading_free)][0])
                if not heading_free and (reading, combo, True) in results:
                    w = results[(reading, combo, True)][0].copy()
                    w[2] = PAPER_THETA_DEG
                    warm.append(w)
                full, cost, nev, sec = fit_one(reading, combo, heading_free,
                                               [w for w in warm if w is not None], rng,
                                               args.pool, args.starts, args.nm_iter)
                results[(reading, combo, heading_free)] = (full, cost, nev, sec)
                sys.stderr.write(f'[{time.perf_counter() - t_all:7.1f} s] reading {reading}, '
                                 f'{combo}, theta_o {"free" if heading_free else "6.6"}: '
                                 f'residual {cost:.3f} ({nev} evaluations, {sec:.1f} s)\n')
    out = sys.stdout
    out.write('| reading | free parameters | residual | dQx, dQy [m], dalpha [deg] | '
              'x0, y0 [m] | theta_o [deg] | R_s [m] | eps_s, eps_g [m] | max kappa [1/m] | '
              'Q [m] | alpha [deg] | t_d [s] | d_det [m] | evals |\n')
    out.write('|' + '---|' * 14 + '\n')
    for (reading, combo, heading_free), (full, cost, nev, _sec) in results.items():
        label = combo.replace('obstacle', 'obstacle (x0, y0, theta_o)' if heading_free
                              else 'obstacle (x0, y0; theta_o = 6.6)')
        if full is None:
            out.write(f'| {reading} | {label} | no fit | | | | | | | | | | | {nev} |\n')
            continue
        ev, r = describe(full, reading)
        q = ev['q'][reading]
        side = 'acw' if ev['side'] > 0 else 'cw'
        out.write(f'| {reading} | {label} | {cost:.3f} | {r[0]:+.2f}, {r[1]:+.2f}, {r[2]:+.2f} | '
                  f'{full[0]:.2f}, {full[1]:.2f} | {math.remainder(full[2], 360.0):.2f} | '
                  f'{full[3]:.2f} | {full[4]:.1f}, {full[5]:.1f} | {ev["kappa"]:.6f} | '
                  f'({q[0]:.1f}, {q[1]:.1f}) | {abs(ev["alpha_deg"]):.2f} {side} | '
                  f'{ev["td"]:.2f} | {ev["dist_det"]:.1f} | {nev} |\n')
    out.write('\nPlausibility of each fit (R_i = 20 + R_s = |Q - O_hat|; planner box for eps '
              f'[{PLANNER_BOX[0]:.1f}, {PLANNER_BOX[1]:.1f}] m):\n')
    for (reading, combo, heading_free), (full, _cost, _nev, _sec) in results.items():
        if full is None:
            continue
        ev, _ = describe(full, reading)
        qo = float(np.hypot(*(ev['q'][reading] - ev['o_hat'][reading])))
        flags = []
        flags.append('R_s >= 0' if full[3] >= 0 else 'R_s < 0')
        flags.append('Q outside obstacle disc' if qo >= SC.obstacle_radius - 1e-9
                     else 'Q INSIDE obstacle disc')
        flags.append('eps > 0' if min(full[4], full[5]) > 0 else 'eps <= 0')
        flags.append('kappa ok' if ev['kappa'] <= KAPPA_MAX * (1 + 1e-6)
                     else f'kappa EXCEEDS ({ev["kappa"]:.6f})')
        flags.append('eps in planner box' if PLANNER_BOX[0] <= min(full[4], full[5])
                     and max(full[4], full[5]) <= PLANNER_BOX[1] else 'eps outside planner box')
        flags.append('t_d > 0' if ev['td'] > 0 else 't_d = 0 (colliding at start)')
        seg = ev['path'].segments[0]
        flags.append(f'path length {ev["path"].length:.1f} m (planner {PLAN.path.length:.1f}), '
                     f'rotation index {seg.rotation_index:.3f}')
        out.write(f'- {reading}, {combo}, theta_o {"free" if heading_free else "6.6"}: '
                  f'|Q - O_hat| = {qo:.2f} m, t_c = {ev["t_c"]:.2f} s, t_cpa = {ev["t_cpa"]:.2f}'
                  f' s, miss {ev["miss"]:.1f} m; ' + ', '.join(flags) + '\n')
    if args.rs_scan:
        out.write('\nR_s scan, reading a, theta_o = 6.6 deg, free x0, y0, eps_s, eps_g:\n\n'
                  '| R_s [m] | residual | x0, y0 [m] | eps_s, eps_g [m] | max kappa [1/m] | '
                  'Q [m] | alpha [deg] | d_det [m] | evals |\n|' + '---|' * 9 + '\n')
        warm = [v[0] for k, v in results.items() if k[0] == 'a' and not k[2]
                and v[0] is not None and v[1] < 0.5]
        for rs in (float(v) for v in args.rs_scan.split(',')):
            base = DEFAULT.copy()
            base[2], base[3] = PAPER_THETA_DEG, rs
            ws = []
            for w in warm:
                w = np.array(w, float)
                w[2], w[3] = PAPER_THETA_DEG, rs
                ws.append(w)
            full, cost, nev, sec = fit_one('a', 'rs-scan', False, ws, rng, args.pool,
                                           args.starts, args.nm_iter, base=base,
                                           free=(0, 1, 4, 5))
            sys.stderr.write(f'[{time.perf_counter() - t_all:7.1f} s] R_s scan {rs}: residual '
                             f'{cost:.3f} ({nev} evaluations, {sec:.1f} s)\n')
            if full is None:
                out.write(f'| {rs:g} | no fit | | | | | | | {nev} |\n')
                continue
            if cost < 0.5:
                warm = [full] + warm[:2]
            ev, _ = describe(full, 'a')
            q = ev['q']['a']
            out.write(f'| {rs:g} | {cost:.3f} | {full[0]:.2f}, {full[1]:.2f} | {full[4]:.1f}, '
                      f'{full[5]:.1f} | {ev["kappa"]:.6f} | ({q[0]:.1f}, {q[1]:.1f}) | '
                      f'{ev["alpha_deg"]:.2f} | {ev["dist_det"]:.1f} | {nev} |\n')
    key = next(iter(results), None)
    if key is not None and results[key][0] is not None:
        out.write("\nDecision at the UAV's closest approach on the nominal path (fit "
                  f'{key[0]}, {key[1]}): {closest_approach_check(results[key][0])}\n')
    out.write(f'\nTotal: {Counter.n} evaluations, {time.perf_counter() - t_all:.1f} s '
              f'(starts {args.starts}, pool {args.pool}, nm-iter {args.nm_iter}, '
              f'seed {args.seed})\n')
    return results


if __name__ == '__main__':
    main()
