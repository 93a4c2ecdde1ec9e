"""
Write a batch's results: results.json (the interface), results.md, encounters.jsonl, PNG plots.

matplotlib is imported only inside :func:`write_plots` (Agg backend), so the rest of the
package stays numpy + stdlib.
"""

import json
import math
from pathlib import Path

from uav_eval.encounters import generate
from uav_eval.lockstep import BOUND, CONFIGURATIONS, TIMING_FIELDS, run_encounter
from uav_eval.stats import QUANTILES, summarize, summarize_bound

INTERFACE_VERSION = 1
#: Configuration whose worst encounters are drawn (the first of these that was run).
WORST_OF = ('bands', 'paper_verified', 'paper_printed', 'direct_vo', 'no_avoidance')


def group(records):
    """Return {configuration: [records]} in first-seen order."""
    out = {}
    for r in records:
        out.setdefault(r['config'], []).append(r)
    return out


def worst(records, config, k=5):
    """Return the k records of ``config`` with the smallest min clearance (ties by index)."""
    rows = [r for r in records if r['config'] == config]
    return sorted(rows, key=lambda r: (r['min_clearance_m'], r['index']))[:k]


def build_results(records, meta):
    """
    Return the results.json object.

    Parameters
    ----------
    records : list of dict
        Per-encounter records of every configuration.
    meta : dict
        Run description (seed, n, workers, scheduler, wall_time_s, command, ...).

    """
    groups = group(records)
    avoidable = None
    if BOUND in groups:
        avoidable = {r['id'] for r in groups[BOUND] if r['avoidable']}
    cfgs = {name: summarize_bound(rows) if name == BOUND else summarize(rows, avoidable)
            for name, rows in groups.items()}
    runs = [c for c in groups if c != BOUND] or list(groups)
    worst_cfg = next((c for c in WORST_OF if c in groups), runs[0])
    return {
        'interface_version': INTERFACE_VERSION,
        **meta,
        'quantile_levels': [f'p{q}' for q in QUANTILES],
        'configurations': cfgs,
        'worst_encounters': {'configuration': worst_cfg,
                             'ids': [r['id'] for r in worst(records, worst_cfg)]},
    }


def _fmt(x, digits=2):
    if x is None:
        return '–'
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f'{x:.{digits}f}'


def markdown_table(results):
    """Return the Markdown summary (one row per configuration, then per-kind rates)."""
    cfgs = results['configurations']
    lines = [
        f"N = {results['n']} encounters, seed {results['seed']}; clearance = min centre "
        'distance - (R_obstacle + R_s) over the whole flight [m]; overhead = flown / nominal '
        '- 1 over goal-reached runs; cross-track over all steps before the goal.', '',
        '| configuration | collision-free | 95 % CI (Wilson) | clearance p5 / p50 [m] | '
        'max κ/κ_max | refused plans | overhead median / p95 [%] | cross-track RMS / max [m] '
        '| decision median / max [ms] | replan median / max [ms] |',
        '|---|---|---|---|---|---|---|---|---|---|']
    for name, c in cfgs.items():
        if name == BOUND:
            continue
        lo, hi = c['collision_free_ci95']
        oh = c['path_overhead']
        lines.append(
            f"| {name} | {100 * c['collision_free_rate']:.1f} % ({c['n'] - c['collisions']}"
            f"/{c['n']}) | [{100 * lo:.1f}, {100 * hi:.1f}] % | "
            f"{_fmt(c['min_clearance_m']['p5'], 1)} / {_fmt(c['min_clearance_m']['p50'], 1)} | "
            f"{_fmt(c['max_curvature_ratio'], 3)} | {c['plans_refused']} | "
            f"{_fmt(None if oh['p50'] is None else 100 * oh['p50'], 1)} / "
            f"{_fmt(None if oh['p95'] is None else 100 * oh['p95'], 1)} | "
            f"{_fmt(c['cross_track_rms_m'])} / {_fmt(c['cross_track_max_m'], 1)} | "
            f"{_fmt(c['decision_time_ms']['p50'], 1)} / {_fmt(c['decision_time_max_ms'], 0)} | "
            f"{_fmt(c['replan_time_ms']['p50'], 1)} / {_fmt(c['replan_time_max_ms'], 0)} |")
    smooth = [(n, c) for n, c in cfgs.items() if n != BOUND]
    if smooth:
        lines += ['', 'Curvature continuity (issue 18): replans that did not start with the '
                  'curvature flown (G1), the largest curvature jump at a join of a planned '
                  'path, the largest yaw-rate command step and the largest commanded yaw '
                  'acceleration (that step / dt), the largest curvature rate of a planned path:',
                  '', '| configuration | G1 replans (beyond κ_max) | largest join jump [1/m] | '
                  'command step median / max [rad/s] | largest yaw acceleration [rad/s²] | '
                  'largest dκ/ds [1/m²] |', '|---|---|---|---|---|---|']
        for name, c in smooth:
            med = (c.get('max_command_step_per_encounter') or {}).get('p50')
            lines.append(f"| {name} | {c.get('g1_replans', 0)} of {c['paths_planned']} "
                         f"({c.get('g1_replans_beyond_kappa_max', 0)}) | "
                         f"{c.get('max_join_curvature_jump', 0.0):.2g} | {_fmt(med, 3)} / "
                         f"{_fmt(c['max_command_step'], 3)} | "
                         f"{_fmt(c.get('max_yaw_accel_commanded'), 1)} | "
                         f"{c.get('max_curvature_rate', 0.0):.3g} |")
    if BOUND in cfgs:
        b = cfgs[BOUND]
        lo, hi = b['collision_free_ci95']
        lines += ['', f"**Bound** (an independent avoidability search, uav_eval.bound): "
                  f"{b['avoidable']} of {b['n']} encounters are avoidable "
                  f"({100 * b['collision_free_rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]); "
                  'a lower bound on what any method can reach. Collision-free rate over the '
                  'avoidable encounters:', '',
                  '| configuration | collision-free (avoidable) | 95 % CI |', '|---|---|---|']
        for name, c in cfgs.items():
            if name == BOUND or c.get('collision_free_rate_avoidable') is None:
                continue
            lo, hi = c['collision_free_ci95_avoidable']
            lines.append(f"| {name} | {100 * c['collision_free_rate_avoidable']:.2f} % "
                         f"(of {c['n_avoidable']}) | [{100 * lo:.1f}, {100 * hi:.1f}] % |")
    kinds = sorted({k for c in cfgs.values() for k in c['by_kind']})
    lines += ['', 'Collision-free rate by encounter kind (kind of the first obstacle):', '',
              '| configuration | ' + ' | '.join(kinds) + ' |',
              '|---|' + '---|' * len(kinds)]
    for name, c in cfgs.items():
        cells = []
        for k in kinds:
            b = c['by_kind'].get(k)
            cells.append('–' if b is None else
                         f"{100 * b['collision_free_rate']:.1f} % (n={b['n']})")
        lines.append(f'| {name} | ' + ' | '.join(cells) + ' |')
    counts = sorted({k for c in cfgs.values() for k in c['by_obstacle_count']}, key=int)
    lines += ['', 'Collision-free rate by number of obstacles:', '',
              '| configuration | ' + ' | '.join(counts) + ' |',
              '|---|' + '---|' * len(counts)]
    for name, c in cfgs.items():
        cells = [f"{100 * c['by_obstacle_count'][k]['collision_free_rate']:.1f} %"
                 if k in c['by_obstacle_count'] else '–' for k in counts]
        lines.append(f'| {name} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'


def write_all(out_dir, records, meta, plots=True):
    """Write results.json, results.md, encounters.jsonl and (optionally) the plots."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = build_results(records, meta)
    (out / 'results.json').write_text(json.dumps(results, indent=2) + '\n')
    (out / 'results.md').write_text(markdown_table(results))
    with open(out / 'encounters.jsonl', 'w') as fh:
        for r in records:
            fh.write(json.dumps(r) + '\n')
    if plots:
        write_plots(out, records, results)
    return results


def strip_timing(records):
    """Return copies of the records without the wall-time fields (for comparisons)."""
    return [{k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in records]


def write_plots(out, records, results):
    """Write clearance.png, success_by_kind.png, cross_track_by_law.png, worst_encounters.png."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    groups = group(records)
    out = Path(out)
    # clearance histogram
    fig, ax = plt.subplots(figsize=(8, 4.5))
    bins = np.linspace(-40.0, 120.0, 81)
    for name, rows in groups.items():
        if name.startswith('paper_verified/') or name == BOUND:
            continue
        v = np.clip([r['min_clearance_m'] for r in rows], bins[0], bins[-1])
        ax.hist(v, bins=bins, histtype='step', lw=1.5, label=name)
    ax.axvline(0.0, color='k', lw=0.8)
    ax.set_xlabel('min clearance over the flight [m] (< 0: collision; clipped to [-40, 120])')
    ax.set_ylabel('encounters')
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / 'clearance.png', dpi=110)
    plt.close(fig)
    # success by kind
    cfgs = results['configurations']
    kinds = sorted({k for c in cfgs.values() for k in c['by_kind']})
    names = [n for n in cfgs if not n.startswith('paper_verified/')]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    width = 0.8 / max(1, len(names))
    for j, name in enumerate(names):
        rates = [100 * cfgs[name]['by_kind'].get(k, {}).get('collision_free_rate', 0.0)
                 for k in kinds]
        style = {'color': 'none', 'edgecolor': 'k', 'hatch': '//'} if name == BOUND else {}
        ax.bar(np.arange(len(kinds)) + j * width, rates, width,
               label='bound (avoidable)' if name == BOUND else name, **style)
    ax.set_xticks(np.arange(len(kinds)) + 0.4 - width / 2)
    ax.set_xticklabels(kinds)
    ax.set_ylabel('collision-free [%]')
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8, loc='upper center', bbox_to_anchor=(0.5, -0.08), ncol=3)
    fig.tight_layout()
    fig.savefig(out / 'success_by_kind.png', dpi=110)
    plt.close(fig)
    # cross-track by law
    laws = {}
    for name, rows in groups.items():
        if name == 'paper_verified':
            laws[f'{CONFIGURATIONS[name][1]} (paper_verified)'] = rows
        elif name.startswith('paper_verified/'):
            laws[CONFIGURATIONS[name][1]] = rows
    fig, ax = plt.subplots(figsize=(8, 4.5))
    if laws:
        data = [[r['cross_track_rms_m'] for r in rows] for rows in laws.values()]
        ax.boxplot(data, whis=(5, 95), showfliers=False)
        ax.set_xticks(range(1, len(laws) + 1))
        ax.set_xticklabels(list(laws), rotation=15, fontsize=8)
    ax.set_ylabel('per-encounter RMS cross-track [m] (box 25-75 %, whiskers 5-95 %)')
    ax.set_title('tracking laws, paper_verified avoidance')
    fig.tight_layout()
    fig.savefig(out / 'cross_track_by_law.png', dpi=110)
    plt.close(fig)
    # worst five
    cfg = results['worst_encounters']['configuration']
    ids = results['worst_encounters']['ids']
    fig, axes = plt.subplots(1, max(1, len(ids)), figsize=(4 * max(1, len(ids)), 4.4))
    axes = np.atleast_1d(axes)
    for ax, eid in zip(axes, ids, strict=False):
        seed, index = (int(p) for p in eid.split(':'))
        draw_encounter(ax, generate(seed, index), cfg)
    fig.tight_layout()
    fig.savefig(out / 'worst_encounters.png', dpi=100)
    plt.close(fig)


def draw_encounter(ax, encounter, config):
    """Re-fly one encounter with its trajectory recorded and draw it on ``ax``."""
    import matplotlib.pyplot as plt
    import numpy as np

    r = run_encounter(encounter, config, record_trajectory=True)
    traj = np.asarray(r['trajectory'])
    for j, p in enumerate(r['paths']):
        p = np.asarray(p)
        ax.plot(p[:, 0], p[:, 1], '--', lw=0.8, color='grey' if j == 0 else 'tab:blue')
    ax.plot(traj[:, 1], traj[:, 2], color='tab:red', lw=1.4)
    # obstacles at the UAV's closest approach to each
    for o in encounter.obstacles:
        ox = o.position[0] + o.velocity[0] * traj[:, 0]
        oy = o.position[1] + o.velocity[1] * traj[:, 0]
        d = np.hypot(ox - traj[:, 1], oy - traj[:, 2])
        k = int(np.argmin(d))
        ax.plot(ox, oy, ':', lw=0.6, color='k')
        ax.add_patch(plt.Circle((ox[k], oy[k]), o.radius, color='k', alpha=0.3))
        ax.add_patch(plt.Circle((ox[k], oy[k]), o.radius + encounter.safety_radius,
                                fill=False, color='k', lw=0.6))
        ax.plot(traj[k, 1], traj[k, 2], 'o', ms=3, color='tab:red')
    for d in r.get('decisions', [])[:1]:          # the first decision's heading bands
        from matplotlib.patches import Wedge
        radius = 60.0           # [m] the sectors are drawn this size around the decision point
        ax.add_patch(Wedge((d['x'], d['y']), radius, 0.0, 360.0, color='tab:red', alpha=0.15,
                           lw=0))
        for sense, lo, hi in d['free']:   # free final headings; clockwise runs reversed
            a, b = (lo, hi) if sense > 0 else (hi, lo)
            a, b = d['course'] + a, d['course'] + b
            ax.add_patch(Wedge((d['x'], d['y']), radius, np.degrees(a), np.degrees(b),
                               color='tab:green', alpha=0.35, lw=0))
    ax.set_aspect('equal')
    ax.set_title(f"{encounter.id} {encounter.kind} n={len(encounter.obstacles)}\n"
                 f"{config}: clearance {r['min_clearance_m']:.1f} m", fontsize=8)
    ax.tick_params(labelsize=6)
