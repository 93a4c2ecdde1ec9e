"""
``uav-eval``: Monte Carlo evaluation of the guidance stack (docs/evaluation.md).

Runs N seeded encounters under each configuration (local process pool, or dask.distributed
with ``--scheduler``) and writes results.json, results.md, encounters.jsonl and the PNG plots
into ``--out``. ``--replay ID`` writes the mission file of one encounter instead.
"""

import argparse
import math
import shlex
import sys
import time

from uav_eval.encounters import parse_id
from uav_eval.lockstep import CONFIGURATIONS, DEFAULT_CONFIGS, Stress, parse_configs
from uav_eval.runner import DEFAULT_CHUNK, DEFAULT_WORKERS, run_batch


class ProgressBar:
    """A one-line progress bar on a stream (rewritten in place on a TTY)."""

    def __init__(self, stream=sys.stderr, width=30):
        self.stream = stream
        self.width = width
        self.t0 = time.monotonic()
        self.tty = hasattr(stream, 'isatty') and stream.isatty()
        self._last = -1.0

    def __call__(self, done, total):
        now = time.monotonic()
        if not self.tty and done < total and now - self._last < 5.0:
            return
        self._last = now
        frac = done / total if total else 1.0
        filled = int(round(self.width * frac))
        elapsed = now - self.t0
        eta = elapsed / frac - elapsed if frac > 0 else 0.0
        line = (f'[{"#" * filled}{"." * (self.width - filled)}] {done}/{total} encounters '
                f'{elapsed:6.1f} s elapsed, ~{eta:5.0f} s left')
        end = '\r' if self.tty and done < total else '\n'
        self.stream.write(line + end)
        self.stream.flush()


def build_parser():
    p = argparse.ArgumentParser(
        prog='uav-eval',
        description='Monte Carlo evaluation: N seeded encounters (moving obstacles on a '
                    'collision course) flown by the planner, avoider and tracker cores, '
                    'configurations side by side. Writes results.json, results.md, '
                    'encounters.jsonl and PNG plots into --out.')
    p.add_argument('--n', type=int, default=1000, help='number of encounters (default 1000)')
    p.add_argument('--seed', type=int, default=0, help='root seed (default 0)')
    p.add_argument('--out', default='eval_out', help='output folder (default eval_out)')
    p.add_argument('--workers', type=int, default=DEFAULT_WORKERS,
                   help=f'local worker processes (default {DEFAULT_WORKERS}; 1 = in-process)')
    p.add_argument('--configs', default=None,
                   help='comma-separated configurations, or "all" (default: '
                        f'{",".join(DEFAULT_CONFIGS)}); known: {", ".join(CONFIGURATIONS)}, bound')
    p.add_argument('--scheduler', default=None, metavar='ADDRESS',
                   help='dask.distributed scheduler address (e.g. tcp://127.0.0.1:8786); '
                        'the chunks run there instead of the local pool')
    p.add_argument('--chunk', type=int, default=DEFAULT_CHUNK,
                   help=f'encounters per task (default {DEFAULT_CHUNK})')
    p.add_argument('--no-plots', action='store_true', help='skip the PNG plots')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    p.add_argument('--replay', metavar='ID', default=None,
                   help="write the uav-mission file of encounter 'seed:index' into --out "
                        'and exit (configuration: the first of --configs, default '
                        'bands)')
    p.add_argument('--replay-gusts', action='store_true',
                   help='keep the gusts in the replay mission (their stream differs)')
    p.add_argument('--replay-config-dir', default=None, metavar='DIR',
                   help='folder holding paper/*.yaml for the replay mission (default: the '
                        "repository's config/)")
    p.add_argument('--fleet', action='store_true',
                   help='fly fleet encounters instead (2-8 cooperative UAVs on crossing routes, '
                        '0-3 intruders; uav_eval.fleet): writes fleet_results.json, '
                        'fleet_results.md and fleet_encounters.jsonl into --out')
    p.add_argument('--no-traffic', action='store_true',
                   help='with --fleet: the avoiders do not see the other vehicles (only the '
                        'fleet plan separates them)')
    p.add_argument('--no-intent', action='store_true',
                   help='with --fleet: the avoiders predict the other vehicles in a straight '
                        'line only, not along their current paths (vo_avoider '
                        'traffic_intent false)')
    g = p.add_argument_group('stresses (none by default: the documented encounter set)')
    g.add_argument('--detection-range', type=float, default=None, metavar='R',
                   help="override every encounter's sensor range [m] (the paper's is 100)")
    g.add_argument('--feed-noise', type=float, nargs=2, default=(0.0, 0.0),
                   metavar=('POS_STD', 'VEL_STD'),
                   help='Gaussian noise of the obstacle feed the avoider sees [m] [m/s]')
    g.add_argument('--dropout', type=float, default=0.0, metavar='P',
                   help='probability that an obstacle is missing from a feed message')
    g.add_argument('--turning-obstacles', type=float, default=0.0, metavar='DEG_S',
                   help='every obstacle turns at this rate [deg/s], sense drawn per obstacle')
    g.add_argument('--yaw-accel-limit', type=float, default=0.0, metavar='RAD_S2',
                   help='a roll-limited vehicle: its yaw acceleration limit [rad/s^2] (the '
                        "simulator's roll-in, the tracker's command slew and the planner's "
                        'transition rate A / v^2); 0 = the ideal vehicle')
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        configs = parse_configs(args.configs) if args.configs else DEFAULT_CONFIGS
        if args.replay is not None:
            from pathlib import Path

            from uav_eval.replay import write_mission
            seed, index = parse_id(args.replay)
            config = configs[0] if args.configs else 'bands'
            path = write_mission(Path(args.out) / f'mission_{seed}_{index}.yaml',
                                 (seed, index), config, gusts=args.replay_gusts,
                                 config_dir=args.replay_config_dir)
            print(path)
            return 0
        if args.n < 1:
            raise ValueError(f'--n must be >= 1, got {args.n}')
        if args.workers < 1:
            raise ValueError(f'--workers must be >= 1, got {args.workers}')
        if args.scheduler is not None and not args.scheduler.strip():
            raise ValueError("--scheduler '' is empty; give an address like "
                             'tcp://127.0.0.1:8786 or leave the option out')
        stress = Stress(detection_range=args.detection_range,
                        position_std=args.feed_noise[0], velocity_std=args.feed_noise[1],
                        dropout=args.dropout,
                        turn_rate=math.radians(args.turning_obstacles),
                        yaw_accel_limit=args.yaw_accel_limit)
    except ValueError as err:
        print(f'uav-eval: error: {err}', file=sys.stderr)
        return 2
    progress = None if args.no_progress else ProgressBar()
    if args.fleet:
        return _fleet(args, argv, progress)
    from uav_eval.report import write_all

    t0 = time.perf_counter()
    records = run_batch(args.n, args.seed, configs, workers=args.workers,
                        scheduler=args.scheduler, chunk=args.chunk, progress=progress,
                        stress=stress)
    wall = time.perf_counter() - t0
    meta = {'seed': args.seed, 'n': args.n, 'configs': list(configs),
            'workers': None if args.scheduler else args.workers,
            'scheduler': args.scheduler, 'chunk': args.chunk, 'wall_time_s': wall,
            'stress': stress.describe(),
            'command': 'uav-eval ' + ' '.join(shlex.quote(a) for a in (
                argv if argv is not None else sys.argv[1:]))}
    write_all(args.out, records, meta, plots=not args.no_plots)
    print(f'{args.n} encounters x {len(configs)} configurations in {wall:.1f} s; results in '
          f'{args.out}/results.json, results.md', file=sys.stderr)
    return 0


def _fleet(args, argv, progress):
    import json
    from pathlib import Path

    from uav_eval.fleet import fleet_markdown, run_fleet_batch, summarize_fleet

    t0 = time.perf_counter()
    records = run_fleet_batch(args.n, args.seed, workers=args.workers, progress=progress,
                              traffic=not args.no_traffic, intent=not args.no_intent)
    meta = {'seed': args.seed, 'n': args.n, 'workers': args.workers,
            'traffic': not args.no_traffic, 'intent': not args.no_intent,
            'wall_time_s': time.perf_counter() - t0,
            'command': 'uav-eval ' + ' '.join(shlex.quote(a) for a in (
                argv if argv is not None else sys.argv[1:]))}
    summary = summarize_fleet(records)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'fleet_results.json').write_text(json.dumps({'meta': meta, 'summary': summary},
                                                       indent=1, allow_nan=False))
    (out / 'fleet_results.md').write_text(fleet_markdown(summary, meta))
    with open(out / 'fleet_encounters.jsonl', 'w', encoding='utf-8') as f:
        for r in records:
            f.write(json.dumps(r, allow_nan=False) + '\n')
    print(f'{args.n} fleet encounters in {meta["wall_time_s"]:.1f} s: '
          f'{summary["separation_free"]}/{summary["n"]} free of loss of separation; results '
          f'in {out}/fleet_results.json, fleet_results.md', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
