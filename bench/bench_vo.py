"""
Decision cost of the VO avoider core: the bands decision beside the paper's, same scenes.

Run by hand (not a test): ``.venv/bin/python bench/bench_vo.py [--repeat 30] [--seed 0]``.
Prints Markdown tables for docs/BENCHMARKS.md, median (and max) wall time over random scenes
with n obstacles in range (one on a collision course, the others random within 300 m):

- bands: the heading bands alone (:func:`vo_avoider.bands.heading_bands`, 1 deg, both senses),
  also with the ramped turn entry of a roll-limited vehicle (RAMP_ACCEL, turning at -0.3 rad/s);
  the per-step re-check of the flown path (an ``Avoider.step`` that finds it clear); the full
  decision (``Avoider.step`` on an alerting step: bands, screening, PH realization through the
  planner's replan function, verification);
- paper: the printed decision (cones, turn angles, Q) and the decision with its space-time
  verification ladder.
"""

import argparse
import math
import statistics
import sys
import time

import numpy as np

from ph_planner.path import plan_path
from ph_planner.replan import clear_plan_cache
from vo_avoider.avoider import Avoider, ObstacleSet, UavState
from vo_avoider.bands import heading_bands
from vo_avoider.config import AvoiderConfig
from vo_avoider.interrupt import decide
from vo_avoider.verify import verify_decision

SPEED = 40.0
GOAL = (0.0, 1200.0, math.pi / 2)


#: [rad/s^2] yaw-acceleration limit of the ramped (roll-limited) entry timed beside.
RAMP_ACCEL = 0.616

def _scene(rng, n):
    """UAV at the origin heading +y; one obstacle on a collision course, n - 1 others."""
    heading = math.pi / 2
    v_u = SPEED * np.array([math.cos(heading), math.sin(heading)])
    pos = np.empty((n, 2))
    vel = np.empty((n, 2))
    # the threat: crossing from the left, meeting the UAV after 6 s (240 m ahead)
    vel[0] = 30.0 * np.array([1.0, 0.1])
    pos[0] = v_u * 6.0 - vel[0] * 6.0
    r = rng.uniform(120.0, 300.0, n - 1)
    a = rng.uniform(-math.pi, math.pi, n - 1)
    pos[1:] = np.c_[r * np.cos(a), r * np.sin(a)]
    b = rng.uniform(-math.pi, math.pi, n - 1)
    vel[1:] = rng.uniform(5.0, 40.0, (n - 1, 1)) * np.c_[np.cos(b), np.sin(b)]
    radii = np.full(n, 20.0)
    return (0.0, 0.0, heading), pos, vel, radii


def _ms(values):
    return statistics.median(values) * 1e3, max(values) * 1e3


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--repeat', type=int, default=30, help='scenes per obstacle count')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--counts', type=int, nargs='+', default=[1, 5, 10, 100])
    ap.add_argument('--capped', type=int, default=0, metavar='N',
                    help='instead: fly 2 s (100 steps) among N obstacles in range with the '
                         "node's default cap (max_obstacles 20 nearest) and time every step "
                         '(issue 14: 200 in range at <= 20 ms per step)')
    ap.add_argument('--straight', action='store_true',
                    help='with --capped: the UAV flies straight ahead whatever path it was given '
                         '(the earlier form of this benchmark) instead of along it')
    ap.add_argument('--no-report', action='store_true',
                    help="with --capped: report_printed false (no printed decision for the "
                         "result's paper_method; the node's default is true)")
    args = ap.parse_args()
    if args.capped:
        return _capped(args)
    cfg = AvoiderConfig(detection_range=400.0, max_obstacles=200)
    paper = AvoiderConfig(detection_range=400.0, decision='paper')
    nominal = plan_path([(0.0, 0.0, math.pi / 2), GOAL], cfg.kappa_max).path
    rng = np.random.default_rng(args.seed)
    rows = []
    for n in args.counts:
        t_band, t_check, t_dec, t_pp, t_pv, t_ramp = [], [], [], [], [], []
        issued = 0
        for k in range(args.repeat):
            print(f'\r{n} obstacles: scene {k + 1}/{args.repeat}', end='', file=sys.stderr)
            pose, pos, vel, radii = _scene(rng, n)
            rad = radii + cfg.safety_radius
            clear_plan_cache()      # every decision plans afresh (no memo across scenes)
            t0 = time.perf_counter()
            heading_bands(pose[:2], pose[2], SPEED, pos, vel, rad, cfg.flyable_rate(SPEED),
                          cfg.clearance_margin, cfg.band_lookahead)
            t_band.append(time.perf_counter() - t0)
            t0 = time.perf_counter()        # the roll-limited entry (issue 18), turning now
            heading_bands(pose[:2], pose[2], SPEED, pos, vel, rad, cfg.flyable_rate(SPEED),
                          cfg.clearance_margin, cfg.band_lookahead, accel=RAMP_ACCEL,
                          rate0=-0.3)
            t_ramp.append(time.perf_counter() - t0)
            # the full decision: two alerting steps, the second decides
            av = Avoider(cfg)
            obs = ObstacleSet(np.arange(n), pos, vel, radii)
            av.step(UavState(0.0, 0.0, 0.0, pose[2], SPEED), obs, nominal)
            t0 = time.perf_counter()
            step = av.step(UavState(0.02, 0.0, 0.8, pose[2], SPEED), obs.at(0.02), nominal)
            t_dec.append(time.perf_counter() - t0)
            issued += step.interrupt is not None
            # the per-step re-check of the verified path, on the steps that follow
            if step.interrupt is not None:
                for j in range(2, 6):
                    t = 0.02 * j
                    t0 = time.perf_counter()
                    after = av.step(UavState(t, 0.0, SPEED * t, pose[2], SPEED), obs.at(t),
                                    nominal, False)
                    if after.interrupt is None and after.bands is None:
                        t_check.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            d = decide(pose[:2], pose[2], SPEED, pos, vel, rad, paper)
            t_pp.append(time.perf_counter() - t0)
            if d.needed:
                verify_decision(d, pose, SPEED, 0.0, GOAL, pos, vel, rad, paper,
                                kappa_start=0.0)
            t_pv.append(time.perf_counter() - t0)
        print('', file=sys.stderr)
        rows.append((n, _ms(t_band), _ms(t_check) if t_check else (math.nan, math.nan),
                     _ms(t_dec), issued, _ms(t_pp), _ms(t_pv), _ms(t_ramp)))
    print('| obstacles in range | bands: heading bands | bands, ramped entry | '
          'bands: per-step re-check | bands: full decision | paper: printed decision | '
          'paper: with verification |')
    print('|---|---|---|---|---|---|---|')
    for n, b, c, d, ok, pp, pv, r in rows:
        print(f'| {n} | {b[0]:.2f} / {b[1]:.2f} ms | {r[0]:.2f} / {r[1]:.2f} ms | '
              f'{c[0]:.2f} / {c[1]:.2f} ms | '
              f'{d[0]:.1f} / {d[1]:.1f} ms ({ok}/{args.repeat} issued) | '
              f'{pp[0]:.2f} / {pp[1]:.2f} ms | {pv[0]:.1f} / {pv[1]:.1f} ms |')
    print('\nEach cell: median / max wall time over the scenes.')


def _capped(args):
    """
    Per-step cost of the default avoider (cap 20) among ``args.capped`` obstacles in range.

    The UAV flies the path it was given at SPEED, exactly (position, course and curvature
    from the path, as a perfect tracker would): after an interrupt the verified path is the
    path of the next steps (as the planner publishes it), flown from the UAV's place on it,
    so the steps that follow re-check it. With ``--straight`` the UAV moves straight ahead
    whatever the path (the first form of this benchmark: its offset from a new path grows,
    and it re-decides more often than a vehicle that follows the path).
    """
    cfg = AvoiderConfig(detection_range=400.0, report_printed=not args.no_report)
    nominal = plan_path([(0.0, 0.0, math.pi / 2), GOAL], cfg.kappa_max).path
    rng = np.random.default_rng(args.seed)
    n = args.capped
    steps, decisions, per_scene, reports = [], [], [], []
    for k in range(args.repeat):
        print(f'\r{n} obstacles, cap {cfg.max_obstacles}: flight {k + 1}/{args.repeat}',
              end='', file=sys.stderr)
        pose, pos, vel, radii = _scene(rng, n)
        clear_plan_cache()
        av = Avoider(cfg)
        obs = ObstacleSet(np.arange(n), pos, vel, radii)
        path, fresh, total, s = nominal, True, 0.0, 0.0
        state = UavState(0.0, 0.0, 0.0, pose[2], SPEED)
        for j in range(100):
            t = 0.02 * j
            t0 = time.perf_counter()
            step = av.step(state, obs.at(t), path, fresh)
            dt = time.perf_counter() - t0
            t1 = time.perf_counter()
            av.take_report()          # the node's report, after the interrupt is out
            reports.append(time.perf_counter() - t1)
            total += dt + reports[-1]
            (decisions if step.interrupt is not None else steps).append(dt)
            if step.interrupt is not None:      # the planner's path (the verified one) next
                path = step.interrupt.path
                s = path.project((state.x, state.y))
            t_next = 0.02 * (j + 1)
            if args.straight:
                state = UavState(t_next, 0.0, SPEED * t_next, pose[2], SPEED)
            else:
                s = min(s + SPEED * 0.02, path.length)
                x, y, h, k = path.evaluate(s)
                state = UavState(t_next, x, y, h, SPEED, k)
        per_scene.append(total / 100)
    print('', file=sys.stderr)
    print('| obstacles in range (cap) | step without a decision | step with a decision | '
          'mean per step over a 2 s flight |')
    print('|---|---|---|---|')
    flown = 'straight ahead' if args.straight else 'along its path'
    print(f'| {n} ({cfg.max_obstacles}), {flown} | {_ms(steps)[0]:.2f} / {_ms(steps)[1]:.2f} ms '
          f'({len(steps)}) | '
          + (f'{_ms(decisions)[0]:.1f} / {_ms(decisions)[1]:.1f} ms ({len(decisions)})'
             if decisions else '-')
          + f' | {_ms(per_scene)[0]:.2f} / {_ms(per_scene)[1]:.2f} ms |')
    print(f'\nEach cell: median / max wall time (count of steps), the decision alone (the '
          f'interrupt is out then); the mean per step adds the printed report '
          f'(report_printed), median / max {_ms(reports)[0]:.3f} / {_ms(reports)[1]:.1f} ms.')


if __name__ == '__main__':
    main()
