"""
``ph-plan``: plan a curvature-bounded PH path between poses, without ROS.

With no arguments it plans the paper's section 5 poses, (0, 0, pi/9) -> (200, 500, 17 pi/18).
Exit status: 0 planned, 2 no tangent lengths meet --kmax (or bad input), 1 unexpected error.
"""

import argparse
import json
import math
from pathlib import Path
import sys

import numpy as np

from ph_planner.config import PlannerConfig
from ph_planner.design import InfeasibleCurvatureError
from ph_planner.path import PHPath, plan_path
from ph_planner.quintic import ph_hermite

PAPER_START = (0.0, 0.0, math.pi / 9)
PAPER_GOAL = (200.0, 500.0, 17 * math.pi / 18)

EXIT_INFEASIBLE = 2


def _parser():
    defaults = PlannerConfig()
    p = argparse.ArgumentParser(
        prog='ph-plan',
        description='Plan a curvature-bounded Pythagorean-Hodograph (PH) quintic path between '
                    'poses and print its exact length, max curvature, tangent lengths and '
                    'control points. Headings are in radians, REP-103 (from +x, '
                    "anticlockwise). With no pose arguments it plans the paper's section 5 "
                    'poses (0, 0, pi/9) -> (200, 500, 17pi/18).',
        epilog='Exit status: 0 planned; 2 infeasible for --kmax or bad input.')
    p.add_argument('file', nargs='?', type=Path,
                   help='YAML file with keys start, goal: [x, y, theta], optional via: '
                        '[[x, y, theta], ...], kmax, eps_start, eps_goal, objective')
    p.add_argument('--start', nargs=3, type=float, metavar=('X', 'Y', 'THETA'))
    p.add_argument('--goal', nargs=3, type=float, metavar=('X', 'Y', 'THETA'))
    p.add_argument('--via', nargs=3, type=float, action='append', metavar=('X', 'Y', 'THETA'),
                   help='intermediate pose (repeatable): the path passes through it with '
                        'that heading')
    p.add_argument('--kmax', type=float, default=None,
                   help=f'curvature bound [1/m] (default {defaults.kappa_max})')
    p.add_argument('--eps-start', type=float, default=None,
                   help='start tangent length [m]; with --eps-goal, skips the search')
    p.add_argument('--eps-goal', type=float, default=None, help='goal tangent length [m]')
    p.add_argument('--objective', choices=('length', 'bending_energy'), default=None,
                   help='what the tangent-length search minimizes (default length)')
    p.add_argument('--fleet', type=Path, metavar='FILE',
                   help='plan a fleet instead: FILE is a YAML with kmax [1/m], safety_radius '
                        '[m], optional margin [m] (default 1) and vehicles: a list of {name, '
                        'start: [x, y, yaw], goal: [x, y, yaw], speed}; every vehicle starts at '
                        't = 0 and flies its path at its speed (holding its goal after '
                        'arrival). Plans every path and separates the safety circles '
                        '(ph_planner.fleet); exit 2 naming the pair that cannot be separated')
    p.add_argument('--json', action='store_true', help='print the result as JSON')
    p.add_argument('--json-out', type=Path, help='also write the JSON result to this file')
    p.add_argument('--plot', type=Path, metavar='FILE.png',
                   help='draw the path, its control polygons and kappa(s)')
    return p


def _load_yaml(path):
    from uav_common.yamlsafe import YamlFileError, load_file

    try:
        data = load_file(path, 'plan file') or {}
    except YamlFileError as err:
        raise ValueError(str(err)) from None
    if not isinstance(data, dict):
        raise ValueError(f'{path}: expected a mapping with start and goal, got {type(data)}')
    unknown = set(data) - {'start', 'goal', 'via', 'kmax', 'eps_start', 'eps_goal',
                           'objective'}
    if unknown:
        raise ValueError(f'{path}: unknown keys {sorted(unknown)}')
    return data


def _number(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f'{name} must be a number, got {value!r}')
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None


def _pose(value, name):
    try:
        arr = [float(v) for v in value]
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be [x, y, theta], got {value!r}') from None
    if len(arr) != 3 or not all(math.isfinite(v) for v in arr):
        raise ValueError(f'{name} must be three finite numbers [x, y, theta], got {value!r}')
    return tuple(arr)


def plan_from_args(args):
    """Return (path, report dict) for parsed arguments; raises ValueError on bad input."""
    spec = _load_yaml(args.file) if args.file else {}
    start = _pose(args.start or spec.get('start', PAPER_START), 'start')
    goal = _pose(args.goal or spec.get('goal', PAPER_GOAL), 'goal')
    vias = args.via or spec.get('via', []) or []
    if not isinstance(vias, (list, tuple)):
        raise ValueError(f'via must be a list of [x, y, theta] poses, got {vias!r}')
    if vias and not isinstance(vias[0], (list, tuple)) and len(vias) == 3:
        vias = [vias]                  # one pose given without the outer list
    via = [_pose(v, f'via[{i}]') for i, v in enumerate(vias)]
    kmax = args.kmax if args.kmax is not None else spec.get('kmax', PlannerConfig().kappa_max)
    kmax = _number(kmax, 'kmax')
    if not (math.isfinite(kmax) and kmax > 0):
        raise ValueError(f'--kmax={kmax} must be a finite value > 0 [1/m]')
    objective = args.objective or spec.get('objective', 'length')
    eps_s = args.eps_start if args.eps_start is not None else spec.get('eps_start')
    eps_g = args.eps_goal if args.eps_goal is not None else spec.get('eps_goal')
    poses = [start, *via, goal]
    if (eps_s is None) != (eps_g is None):
        raise ValueError('give both --eps-start and --eps-goal (fixed tangent lengths), or '
                         'neither (the search chooses them)')
    if eps_s is not None:
        if via:
            raise ValueError('fixed --eps-start/--eps-goal apply to one segment; drop --via')
        curve = ph_hermite(start, goal, _number(eps_s, 'eps_start'), _number(eps_g, 'eps_goal'))
        km = curve.max_abs_curvature()[0]
        if km > kmax:
            raise InfeasibleCurvatureError(km, kmax, (eps_s, eps_g),
                                           'These are the fixed tangent lengths given; '
                                           'drop --eps-start/--eps-goal to search.')
        path, eps = PHPath([curve]), np.array([[float(eps_s), float(eps_g)]])
    else:
        plan = plan_path(poses, kmax, objective=objective)
        path, eps = plan.path, plan.eps
    report = {
        'start': list(start), 'goal': list(goal), 'via': [list(v) for v in via],
        'kmax': kmax,
        'length': path.length,
        'max_curvature': path.max_abs_curvature(),
        'eps_start': float(eps[0, 0]),
        'eps_goal': float(eps[-1, 1]),
        'rotation_index': sum(c.rotation_index for c in path.segments),
        'eps': eps.tolist(),
        'segment_lengths': path.segment_lengths.tolist(),
        'curvature_jumps': path.curvature_jumps().tolist(),
        'control_points': path.control_points.tolist(),
    }
    return path, report


def _print_report(r, out):
    out.write(f"PH path {tuple(round(v, 4) for v in r['start'])} -> "
              f"{tuple(round(v, 4) for v in r['goal'])}"
              + (f" via {len(r['via'])} pose(s)" if r['via'] else '') + '\n')
    out.write(f"  length          {r['length']:.6f} m (exact)\n")
    out.write(f"  max |curvature| {r['max_curvature']:.6g} 1/m (bound {r['kmax']:.6g} 1/m, "
              f"min turn radius {1 / r['max_curvature'] if r['max_curvature'] else math.inf:.2f}"
              f" m)\n")
    out.write(f"  rotation index  {r['rotation_index']:.6f}\n")
    for k, (es, eg) in enumerate(r['eps']):
        out.write(f"  segment {k}: eps_start {es:.4f} m, eps_goal {eg:.4f} m, length "
                  f"{r['segment_lengths'][k]:.4f} m\n")
        for j, (x, y) in enumerate(r['control_points'][k]):
            out.write(f'    P{j} = ({x:12.6f}, {y:12.6f})\n')
    for k, jump in enumerate(r['curvature_jumps']):
        out.write(f'  curvature jump at join {k + 1}: {jump:.6g} 1/m\n')


def _save_figure(fig, filename):
    """Write ``fig`` to ``filename`` (laid out, at 110 dpi, its folder made) and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    Path(filename).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(filename, dpi=110)
    plt.close(fig)


def plot_path(path, report, filename):
    """Draw the path with its control polygons (left) and kappa(s) with the bound (right)."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    samples = path.sample(max(path.length / 800.0, 1e-3))
    fig, (ax, axk) = plt.subplots(1, 2, figsize=(12, 5.5), gridspec_kw={'width_ratios': [1, 1.2]})
    ax.plot(samples[:, 1], samples[:, 2], color='C0', lw=2, label='PH path')
    for k, cp in enumerate(path.control_points):
        ax.plot(cp[:, 0], cp[:, 1], 'o--', color='0.55', ms=4, lw=0.8,
                label='control polygon' if k == 0 else None)
    for pose, name in ((report['start'], 'start'), (report['goal'], 'goal')):
        ax.annotate('', xy=(pose[0] + 40 * math.cos(pose[2]), pose[1] + 40 * math.sin(pose[2])),
                    xytext=(pose[0], pose[1]), arrowprops={'arrowstyle': '->', 'color': 'C3'})
        ax.plot(pose[0], pose[1], 's', color='C3')
        ax.annotate(name, (pose[0], pose[1]), textcoords='offset points', xytext=(6, -12))
    for v in report['via']:
        ax.plot(v[0], v[1], 'D', color='C2')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x east [m]')
    ax.set_ylabel('y north [m]')
    ax.set_title(f"PH path: length {report['length']:.1f} m")
    ax.grid(alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    axk.plot(samples[:, 0], samples[:, 4], color='C0', label=r'$\kappa(s)$')
    km = report['kmax']
    axk.axhline(km, color='C3', ls='--', lw=1, label=rf'$\pm\kappa_{{max}}$ = {km:g} 1/m')
    axk.axhline(-km, color='C3', ls='--', lw=1)
    for b in path.breaks[1:-1]:
        axk.axvline(b, color='0.6', lw=0.8, ls=':')
    axk.set_xlabel('arc length s [m]')
    axk.set_ylabel(r'curvature $\kappa$ [1/m]')
    axk.set_title(f"max |kappa| = {report['max_curvature']:.5f} 1/m")
    axk.grid(alpha=0.3)
    axk.legend(loc='best', fontsize=8)
    _save_figure(fig, filename)


def load_fleet(path):
    """Read a ``--fleet`` file: (vehicles, kmax, safety_radius, margin); ValueError if bad."""
    from ph_planner.fleet import Vehicle
    from uav_common.yamlsafe import YamlFileError, load_file

    try:
        data = load_file(path, 'fleet file')
    except YamlFileError as err:
        raise ValueError(str(err)) from None
    if not isinstance(data, dict):
        raise ValueError(f'{path}: expected a mapping with kmax, safety_radius and vehicles, '
                         f'got {type(data).__name__}')
    unknown = set(data) - {'kmax', 'safety_radius', 'margin', 'vehicles'}
    if unknown:
        raise ValueError(f'{path}: unknown keys {sorted(unknown)} (expected kmax, '
                         'safety_radius, margin, vehicles)')
    for key in ('kmax', 'safety_radius', 'vehicles'):
        if key not in data:
            raise ValueError(f'{path}: missing key {key!r}')
    kmax = _number(data['kmax'], 'kmax')
    if not (math.isfinite(kmax) and 1e-5 <= kmax <= 10.0):
        raise ValueError(f'kmax={kmax} must be in [1e-5, 10] [1/m]')
    radius = _number(data['safety_radius'], 'safety_radius')
    if not (math.isfinite(radius) and 0.0 <= radius <= 1e4):
        raise ValueError(f'safety_radius={radius} must be in [0, 1e4] [m]')
    margin = _number(data.get('margin', 1.0), 'margin')
    if not (math.isfinite(margin) and 0.0 <= margin <= 1e4):
        raise ValueError(f'margin={margin} must be in [0, 1e4] [m]')
    items = data['vehicles']
    if not isinstance(items, list) or not items:
        raise ValueError(f'vehicles must be a non-empty list, got {items!r}'[:300])
    if len(items) > 64:
        raise ValueError(f'{len(items)} vehicles: at most 64 are planned at once')
    vehicles = []
    for k, item in enumerate(items):
        if not isinstance(item, dict):
            raise ValueError(f'vehicles[{k}] must be a mapping {{name, start, goal, speed}}, '
                             f'got {item!r}'[:300])
        extra = set(item) - {'name', 'start', 'goal', 'speed'}
        missing = {'name', 'start', 'goal', 'speed'} - set(item)
        if extra or missing:
            raise ValueError(f'vehicles[{k}]: ' + '; '.join(
                ([f'unknown keys {sorted(extra)}'] if extra else [])
                + ([f'missing keys {sorted(missing)}'] if missing else [])))
        vehicles.append(Vehicle(str(item['name']), _pose(item['start'], f'vehicles[{k}].start'),
                                _pose(item['goal'], f'vehicles[{k}].goal'),
                                _number(item['speed'], f'vehicles[{k}].speed')))
    return vehicles, kmax, radius, margin


def plot_fleet(plan, report, filename):
    """Draw every vehicle's path, its via poses and the closest pair (left); separation(t)."""
    import matplotlib

    matplotlib.use('Agg')
    from matplotlib.patches import Circle
    import matplotlib.pyplot as plt

    radius = report['safety_radius']
    fig, (ax, axs) = plt.subplots(1, 2, figsize=(13, 6), gridspec_kw={'width_ratios': [1, 1.1]})
    t_end = max(p.length / v.speed for p, v in zip(plan.paths, plan.vehicles, strict=True))
    t = np.linspace(0.0, t_end, 1500)
    for k, (p, v) in enumerate(zip(plan.paths, plan.vehicles, strict=True)):
        smp = p.samples(max(p.length / 600.0, 0.5))
        ax.plot(smp[:, 1], smp[:, 2], color=f'C{k % 10}', lw=1.6, label=v.name)
        ax.plot(*v.start[:2], 's', color=f'C{k % 10}')
        ax.plot(*v.goal[:2], '*', color=f'C{k % 10}', ms=9)
        for pose in plan.via[k]:
            ax.plot(pose[0], pose[1], 'D', color=f'C{k % 10}', ms=4)
    worst = plan.worst
    if worst is not None:
        i, j, c = worst
        for xy in (c.point, c.other):
            ax.add_patch(Circle(xy, radius, fill=False, color='k', lw=1.2))
        ax.annotate(f'closest: {plan.vehicles[i].name}-{plan.vehicles[j].name}, '
                    f'{c.margin:+.2f} m at t = {c.time:.1f} s', c.point,
                    textcoords='offset points', xytext=(8, 8), fontsize=8)

        def xy(k):
            x, y, _, _ = plan.paths[k].evaluate(np.clip(t * plan.vehicles[k].speed, 0,
                                                        plan.paths[k].length))
            return np.asarray(x), np.asarray(y)

        pos = [xy(k) for k in range(len(plan.vehicles))]
        n = len(pos)
        d = np.full_like(t, np.inf)
        for a in range(n):
            for b in range(a + 1, n):
                d = np.minimum(d, np.hypot(pos[a][0] - pos[b][0], pos[a][1] - pos[b][1]))
        axs.plot(t, d - 2 * radius, color='C0', label='min over pairs of distance - 2 R_s')
        axs.axhline(0.0, color='C3', ls='--', lw=1, label='safety circles touch')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x east [m]')
    ax.set_ylabel('y north [m]')
    ax.set_title(f"fleet of {len(plan.vehicles)}: min pair separation "
                 f"{report['min_pair_separation_m']:+.2f} m")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc='best')
    axs.set_xlabel('time [s]')
    axs.set_ylabel('separation [m]')
    axs.set_title('separation over time (every vehicle from t = 0 at its speed)')
    axs.grid(alpha=0.3)
    axs.legend(fontsize=8)
    _save_figure(fig, filename)


def fleet_main(args):
    """``ph-plan --fleet FILE``: exit 0 separated, 2 not separable or bad input."""
    from ph_planner.fleet import FleetPlanningError, fleet_report, plan_fleet

    try:
        vehicles, kmax, radius, margin = load_fleet(args.fleet)
        plan = plan_fleet(vehicles, kmax, radius, margin=margin)
    except (FleetPlanningError, ValueError) as err:
        print(f'ph-plan: error: {err}', file=sys.stderr)
        if args.json:
            print(json.dumps({'error': 'bad_input', 'message': str(err)}))
        return EXIT_INFEASIBLE
    report = fleet_report(plan, kmax, radius)
    if args.json:
        print(json.dumps(report))
    else:
        print(f'fleet of {len(vehicles)} (kmax {kmax:g} 1/m, R_s {radius:g} m): '
              f'min pair separation {report["min_pair_separation_m"]:+.3f} m, '
              f'{plan.rounds} via pose(s) added')
        for v in report['vehicles']:
            print(f"  {v['name']:<12} length {v['length']:9.2f} m  max|kappa| "
                  f"{v['max_curvature']:.5f} 1/m  via {len(v['via'])}")
    if args.json_out:
        args.json_out.parent.mkdir(parents=True, exist_ok=True)
        args.json_out.write_text(json.dumps(report, indent=1))
    if args.plot:
        plot_fleet(plan, report, args.plot)
    for out in (args.json_out, args.plot):
        if out and not args.json:
            print(f'  wrote {out}')
    if not plan.separated:
        i, j, c = plan.worst
        print(f'ph-plan: cannot separate {vehicles[i].name} and {vehicles[j].name}: their '
              f'safety circles overlap by {-c.margin:.3f} m at t = {c.time:.2f} s '
              f'(at {tuple(round(v, 1) for v in c.point)} and '
              f'{tuple(round(v, 1) for v in c.other)})', file=sys.stderr)
        return EXIT_INFEASIBLE
    return 0


def main(argv=None):
    try:
        return _main(argv)
    except BrokenPipeError:            # `ph-plan ... | head`: the reader left, not an error
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def _main(argv=None):
    args = _parser().parse_args(argv)
    if args.fleet is not None:
        if args.file or args.start or args.goal or args.via or args.eps_start is not None:
            print('ph-plan: error: --fleet takes its poses from FILE; drop the single-path '
                  'arguments', file=sys.stderr)
            return EXIT_INFEASIBLE
        return fleet_main(args)
    try:
        path, report = plan_from_args(args)
    except InfeasibleCurvatureError as err:
        print(f'ph-plan: infeasible: {err}', file=sys.stderr)
        if args.json:
            print(json.dumps({'error': 'infeasible', 'message': str(err),
                              'best_max_curvature': err.best_curvature, 'kmax': err.kappa_max,
                              'eps': list(err.eps)}))
        return EXIT_INFEASIBLE
    except ValueError as err:
        print(f'ph-plan: error: {err}', file=sys.stderr)
        return EXIT_INFEASIBLE
    if args.json:
        print(json.dumps(report))
    else:
        _print_report(report, sys.stdout)
    if args.json_out:
        args.json_out.parent.mkdir(parents=True, exist_ok=True)
        args.json_out.write_text(json.dumps(report, indent=1))
        if not args.json:
            print(f'  wrote {args.json_out}')
    if args.plot:
        plot_path(path, report, args.plot)
        if not args.json:
            print(f'  wrote {args.plot}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
