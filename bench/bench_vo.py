"""
Decision time of the VO avoider core for 1, 10, 100 and 1000 obstacles in range.

Run by hand (not a test): ``.venv/bin/python bench/bench_vo.py [--repeat 30] [--seed 0]``.
Prints a Markdown table for docs/BENCHMARKS.md: the printed method (cones, turn angles, Q) and
the full decision with the space-time verification (PH replans checked against every
obstacle's predicted motion), median wall time over random scenes.
"""

import argparse
import math
import statistics
import sys
import time

import numpy as np

from vo_avoider.config import AvoiderConfig
from vo_avoider.interrupt import decide
from vo_avoider.verify import verify_decision

SPEED = 50.0
GOAL = (200.0, 600.0, math.pi / 2)


def _scene(rng, n):
    """UAV at the origin heading +y; one obstacle on a collision course, n - 1 others in range."""
    heading = math.pi / 2
    v_u = SPEED * np.array([math.cos(heading), math.sin(heading)])
    pos = np.empty((n, 2))
    vel = np.empty((n, 2))
    # the threat: crossing from the left, meeting the UAV after 3 s (150 m ahead)
    vel[0] = 40.0 * np.array([1.0, 0.1])
    pos[0] = v_u * 3.0 - vel[0] * 3.0
    r = rng.uniform(30.0, 100.0, n - 1)
    a = rng.uniform(-math.pi, math.pi, n - 1)
    pos[1:] = np.c_[r * np.cos(a), r * np.sin(a)]
    b = rng.uniform(-math.pi, math.pi, n - 1)
    vel[1:] = rng.uniform(5.0, 40.0, (n - 1, 1)) * np.c_[np.cos(b), np.sin(b)]
    radii = np.full(n, 25.0)
    return (0.0, 0.0, heading), pos, vel, radii


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--repeat', type=int, default=30, help='scenes per obstacle count')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--counts', type=int, nargs='+', default=[1, 10, 100, 1000])
    args = ap.parse_args()
    cfg = AvoiderConfig()
    rng = np.random.default_rng(args.seed)
    rows = []
    for n in args.counts:
        t_dec, t_ver, cleared = [], [], 0
        for k in range(args.repeat):
            print(f'\r{n} obstacles: scene {k + 1}/{args.repeat}', end='', file=sys.stderr)
            pose, pos, vel, radii = _scene(rng, n)
            t0 = time.perf_counter()
            d = decide(pose[:2], pose[2], SPEED, pos, vel, radii, cfg)
            t1 = time.perf_counter()
            if d.needed:
                v = verify_decision(d, pose, SPEED, 0.0, GOAL, pos, vel, radii, cfg,
                                    kappa_start=0.0)
                cleared += int(v.cleared)
            t2 = time.perf_counter()
            t_dec.append(t1 - t0)
            t_ver.append(t2 - t0)
        print('', file=sys.stderr)
        rows.append((n, statistics.median(t_dec) * 1e3, statistics.median(t_ver) * 1e3,
                     float(np.percentile(t_ver, 90)) * 1e3, cleared, args.repeat))
    print('| obstacles in range | printed decision, median | with verification, median | '
          'with verification, p90 | verified clear |')
    print('|---|---|---|---|---|')
    for n, a, b, c, ok, m in rows:
        print(f'| {n} | {a:.3f} ms | {b:.1f} ms | {c:.1f} ms | {ok}/{m} |')


if __name__ == '__main__':
    main()
