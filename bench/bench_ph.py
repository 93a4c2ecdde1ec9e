"""
Benchmark of the PH planner core against pyclothoids' G1 Hermite fit, on the same pose pairs.

Run by hand (not a test): ``.venv/bin/python bench/bench_ph.py [--n 10000] [--seed 0]``.
Prints a Markdown table for docs/BENCHMARKS.md. Times are the median of repeated runs
(`time.perf_counter`), on whatever else the machine is doing: compare within one run.
"""

import argparse
import math
import platform
import statistics
import time

import numpy as np
from pyclothoids import Clothoid

from ph_planner.design import InfeasibleCurvatureError, design_segment
from ph_planner.path import PHPath
from ph_planner.quintic import ph_hermite
from ph_planner.quintic_batch import ph_hermite_batch


def _poses(rng, n):
    start = np.c_[rng.uniform(-200, 200, (n, 2)), rng.uniform(-math.pi, math.pi, n)]
    ang = rng.uniform(-math.pi, math.pi, n)
    dist = rng.uniform(300, 900, n)
    goal = np.c_[start[:, 0] + dist * np.cos(ang), start[:, 1] + dist * np.sin(ang),
                 rng.uniform(-math.pi, math.pi, n)]
    return start, goal, dist


def _median_time(fn, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--n', type=int, default=10_000, help='pose pairs in a batch')
    ap.add_argument('--single', type=int, default=2000, help='pose pairs timed one by one')
    ap.add_argument('--designs', type=int, default=200, help='curvature-bounded designs timed')
    ap.add_argument('--seed', type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    start, goal, dist = _poses(rng, args.n)
    eps = dist   # tangent length = chord, the usual choice
    rows = []

    m = args.single
    t_ph = _median_time(lambda: [ph_hermite(start[i], goal[i], eps[i], eps[i])
                                 for i in range(m)], 5) / m
    sg = [tuple(map(float, s)) for s in start[:m]]
    gg = [tuple(map(float, g)) for g in goal[:m]]
    t_ph_t = _median_time(lambda: [ph_hermite(sg[i], gg[i], float(eps[i]), float(eps[i]))
                                   for i in range(m)], 5) / m
    t_cl = _median_time(lambda: [Clothoid.G1Hermite(*start[i], *goal[i]) for i in range(m)],
                        5) / m
    rows.append(('one segment, single call (4 interpolants + selection)',
                 f'{t_ph * 1e6:.1f} µs (numpy rows) / {t_ph_t * 1e6:.1f} µs (tuples)',
                 f'{t_cl * 1e6:.1f} µs'))

    t_b = _median_time(lambda: ph_hermite_batch(start, goal, eps, eps), 5) / args.n
    t_cl_b = _median_time(lambda: [Clothoid.G1Hermite(*start[i], *goal[i])
                                   for i in range(args.n)], 3) / args.n
    batch = ph_hermite_batch(start, goal, eps, eps)
    t_k = _median_time(lambda: batch.max_abs_curvature(), 5) / args.n
    rows.append((f'batch of {args.n}: construct + select, per segment', f'{t_b * 1e6:.2f} µs',
                 f'{t_cl_b * 1e6:.2f} µs (loop of single fits)'))
    rows.append((f'batch of {args.n}: exact max|kappa| (quintic roots), per segment',
                 f'{t_k * 1e6:.2f} µs', 'n/a'))

    times, infeasible = [], 0
    for i in range(args.designs):
        t0 = time.perf_counter()
        try:
            design_segment(start[i], goal[i], 0.01)
        except InfeasibleCurvatureError:
            infeasible += 1
        times.append(time.perf_counter() - t0)
    paper = _median_time(lambda: design_segment((0, 0, math.pi / 9),
                                                (200, 500, 17 * math.pi / 18), 0.01), 30)
    rows.append((f'curvature-bounded design, kappa_max 0.01 1/m, median of {args.designs} '
                 f'({infeasible} infeasible)', f'{statistics.median(times) * 1e3:.2f} ms '
                 f'(p90 {np.percentile(times, 90) * 1e3:.2f} ms)', 'n/a'))
    rows.append(('curvature-bounded design, paper poses', f'{paper * 1e3:.2f} ms', 'n/a'))

    r = design_segment((0, 0, math.pi / 9), (200, 500, 17 * math.pi / 18), 0.01)
    path = PHPath([r.curve])
    spacing = path.length / 499
    t_s = _median_time(lambda: path.sample(spacing), 20)
    clo = Clothoid.G1Hermite(0, 0, math.pi / 9, 200, 500, 17 * math.pi / 18)
    t_cs = _median_time(lambda: clo.SampleXY(500), 20)
    rows.append(('sample a 500-pose path at fixed arc length (x, y, heading, kappa)',
                 f'{t_s * 1e3:.3f} ms', f'{t_cs * 1e3:.3f} ms (SampleXY, x and y only)'))

    print(f'Machine: {platform.processor() or platform.machine()}, Python '
          f'{platform.python_version()}, numpy {np.__version__}; seed {args.seed}\n')
    print('| measure | ph_planner | pyclothoids |')
    print('|---|---|---|')
    for row in rows:
        print('| ' + ' | '.join(row) + ' |')


if __name__ == '__main__':
    main()
