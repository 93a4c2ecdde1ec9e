"""
Fleet planning benchmark: circle swaps of 2, 4 and 8 vehicles through ``ph_planner.fleet``.

Run by hand (not a test): ``.venv/bin/python bench/bench_fleet.py [--repeats 5]``. Every vehicle
starts on a circle and flies to the antipodal point at the same speed, so the direct paths all
meet at the centre at the same time (the hardest symmetric case). Each repeat plans from scratch
(the plan memo is cleared). Prints a Markdown table: wall time (median, min, max), minimum pair
separation (distance - 2 R_s) and via poses added.
"""

import argparse
import statistics
import time

from ph_planner.fleet import circle_swap, plan_fleet
from ph_planner.replan import clear_plan_cache


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--repeats', type=int, default=5, help='plans per fleet size (default 5)')
    p.add_argument('--radius', type=float, default=500.0, help='circle radius [m] (500)')
    p.add_argument('--speed', type=float, default=40.0, help='speed [m/s] (40)')
    args = p.parse_args(argv)
    print(f'circle swap, radius {args.radius:g} m, {args.speed:g} m/s, kappa_max 0.01 1/m, '
          f'R_s 5 m, margin 1 m, {args.repeats} repeats\n')
    print('| vehicles | wall median [ms] | min | max | min pair separation [m] | via poses |')
    print('|---|---|---|---|---|---|')
    for n in (2, 4, 8):
        times, plan = [], None
        for _ in range(args.repeats):
            clear_plan_cache()
            t0 = time.perf_counter()
            plan = plan_fleet(circle_swap(n, args.radius, args.speed), 0.01, 5.0)
            times.append(1e3 * (time.perf_counter() - t0))
        print(f'| {n} | {statistics.median(times):.0f} | {min(times):.0f} | {max(times):.0f} | '
              f'{plan.min_pair_separation:+.2f} | {plan.rounds} |')


if __name__ == '__main__':
    main()
