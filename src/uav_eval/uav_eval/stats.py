"""
Statistics of a batch: Wilson score intervals, quantiles, per-configuration summaries.

The summary of one configuration is the ``configurations[name]`` object of results.json
(docs/evaluation.md documents every key).
"""

import math

import numpy as np

#: Quantile levels of min_clearance_m and the other distributions, as keys p0 ... p100.
QUANTILES = (0, 5, 25, 50, 75, 95, 100)
#: z of the two-sided 95 % normal interval.
Z95 = 1.959963984540054


def wilson_interval(successes, n, z=Z95):
    """
    Return the Wilson score interval [low, high] of a binomial proportion.

    Parameters
    ----------
    successes : int
        Number of successes, 0 <= successes <= n.
    n : int
        Number of trials, >= 0.
    z : float
        Normal quantile (1.96 for 95 %).

    Returns
    -------
    list of float
        [low, high]; [0.0, 1.0] when n = 0 (nothing is known).

    Notes
    -----
    Wilson (1927): centre (p + z^2 / 2n) / (1 + z^2 / n), half-width
    z sqrt(p (1 - p) / n + z^2 / 4n^2) / (1 + z^2 / n), p = successes / n.

    """
    if int(n) != n or n < 0:
        raise ValueError(f'n must be an integer >= 0, got {n!r}')
    if int(successes) != successes or not 0 <= successes <= n:
        raise ValueError(f'successes must be an integer in [0, n={n}], got {successes!r}')
    if n == 0:
        return [0.0, 1.0]
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2.0 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom
    return [max(0.0, centre - half), min(1.0, centre + half)]


def quantiles(values, levels=QUANTILES):
    """
    Return {'p<level>': value} of ``values`` (numpy's default linear interpolation).

    An empty input gives None for every level.

    """
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {f'p{q}': None for q in levels}
    return {f'p{q}': float(np.percentile(v, q)) for q in levels}


def _rate(rows, key):
    n = len(rows)
    k = sum(1 for r in rows if r[key])
    return k, n


def _free_rates(rows, avoidable):
    """Collision-free rate and Wilson interval of ``rows``, overall and over the avoidable."""
    n = len(rows)
    k = sum(1 for r in rows if not r['collision'])
    out = {'n': n, 'collision_free_rate': k / n if n else None,
           'collision_free_ci95': wilson_interval(k, n)}
    if avoidable is not None:
        sub = [r for r in rows if r['id'] in avoidable]
        ka = sum(1 for r in sub if not r['collision'])
        out.update({'n_avoidable': len(sub),
                    'collision_free_rate_avoidable': ka / len(sub) if sub else None,
                    'collision_free_ci95_avoidable': wilson_interval(ka, len(sub))})
    return out


def _breakdown(rows, avoidable):
    by_kind = {kind: _free_rates([r for r in rows if r['kind'] == kind], avoidable)
               for kind in sorted({r['kind'] for r in rows})}
    by_count = {str(m): _free_rates([r for r in rows if r['n_obstacles'] == m], avoidable)
                for m in sorted({r['n_obstacles'] for r in rows})}
    return by_kind, by_count


def summarize_bound(rows):
    """Summarize configuration ``bound`` (records of :func:`uav_eval.bound.bound_record`)."""
    by_kind, by_count = _breakdown(rows, None)
    free = _free_rates(rows, None)
    families = {}
    for r in rows:
        families[r['bound_family'] or 'none'] = families.get(r['bound_family'] or 'none', 0) + 1
    return {**free, 'collisions': sum(1 for r in rows if r['collision']),
            'avoidable': sum(1 for r in rows if r['avoidable']),
            'witness_families': families,
            'witness_clearance_m': quantiles([r['bound_clearance_m'] for r in rows
                                              if r['avoidable'] and r['bound_clearance_m'] < 1e8]),
            'run_time_s': float(sum(r.get('run_time_s', 0.0) for r in rows)),
            'by_kind': by_kind, 'by_obstacle_count': by_count}


def summarize(rows, avoidable=None):
    """
    Summarize the per-encounter records of one configuration (results.json schema).

    Parameters
    ----------
    rows : list of dict
        Records of :func:`uav_eval.lockstep.run_encounter`, one configuration.
    avoidable : set of str, optional
        Ids of the encounters the bound avoids; adds the ``*_avoidable`` rates.

    Returns
    -------
    dict

    """
    n = len(rows)
    free = sum(1 for r in rows if not r['collision'])
    by_kind, by_count = _breakdown(rows, avoidable)
    rates = _free_rates(rows, avoidable)
    sum_sq = sum(r['cross_track_sum_sq'] for r in rows)
    steps = sum(r['cross_track_steps'] for r in rows)
    ratio = [r['max_curvature_ratio'] for r in rows]
    overhead = [r['overhead'] for r in rows if r['overhead'] is not None]
    decision = [r['decision_time_ms'] for r in rows if r['decision_time_ms'] > 0.0]
    dec_max = [r['decision_time_max_ms'] for r in rows if r['decision_time_max_ms'] > 0.0]
    replan = [r['replan_time_ms'] for r in rows if r['replan_time_ms'] > 0.0]
    replan_max = [r['replan_time_max_ms'] for r in rows if r['replan_time_max_ms'] > 0.0]
    goal, _ = _rate(rows, 'goal_reached')
    timeouts, _ = _rate(rows, 'timeout')
    return {
        'n': n,
        'collisions': n - free,
        'collision_free_rate': free / n if n else None,
        'collision_free_ci95': wilson_interval(free, n),
        **{k: v for k, v in rates.items() if k.endswith('avoidable')},
        'goal_reached_rate': goal / n if n else None,
        'timeout_rate': timeouts / n if n else None,
        'min_clearance_m': quantiles([r['min_clearance_m'] for r in rows]),
        'min_clearance_mean_m': float(np.mean([r['min_clearance_m'] for r in rows]))
        if n else None,
        'max_curvature_ratio': max(ratio) if ratio else None,
        'kappa_max_respected': all(x <= 1.0 + 1e-9 for x in ratio),
        'paths_planned': sum(r['plans'] for r in rows),
        'plans_refused': sum(r['refused_plans'] for r in rows),
        'refused_curvature_ratio_max': max((r['refused_curvature_ratio'] for r in rows),
                                           default=0.0),
        'interrupts': sum(r['interrupts'] for r in rows),
        'unverified_interrupts': sum(r['unverified_interrupts'] for r in rows),
        'recoveries': sum(r.get('recoveries', 0) for r in rows),
        'max_start_curvature_jump': max((r.get('max_start_curvature_jump', 0.0) for r in rows),
                                        default=0.0),
        'g1_replans': sum(r.get('g1_replans', 0) for r in rows),
        'encounters_with_g1_replan': sum(1 for r in rows if r.get('g1_replans', 0)),
        'g1_replans_beyond_kappa_max': sum(r.get('g1_replans_beyond_kappa_max', 0)
                                           for r in rows),
        'max_join_curvature_jump': max((r.get('max_join_curvature_jump') or 0.0 for r in rows),
                                       default=0.0),
        'max_command_step': max((r.get('max_command_step') or 0.0 for r in rows), default=0.0),
        'max_command_step_per_encounter': quantiles([r.get('max_command_step') or 0.0
                                                     for r in rows]),
        'max_yaw_accel_commanded': max((r.get('max_yaw_accel_commanded') or 0.0 for r in rows),
                                       default=0.0),
        'max_curvature_rate': max((r.get('max_curvature_rate') or 0.0 for r in rows),
                                  default=0.0),
        'max_curvature_rate_per_encounter': quantiles([r.get('max_curvature_rate') or 0.0
                                                       for r in rows]),
        'run_time_s': float(sum(r.get('run_time_s', 0.0) for r in rows)),
        'cross_track_rms_m': math.sqrt(sum_sq / steps) if steps else 0.0,
        'cross_track_rms_per_encounter_m': quantiles([r['cross_track_rms_m'] for r in rows]),
        'cross_track_max_m': max((r['cross_track_max_m'] for r in rows), default=0.0),
        'cross_track_max_per_encounter_m': quantiles([r['cross_track_max_m'] for r in rows]),
        'path_overhead': quantiles(overhead),
        'path_overhead_mean': float(np.mean(overhead)) if overhead else None,
        'decision_time_ms': quantiles(decision),
        'decision_time_max_ms': max(dec_max, default=0.0),
        'replan_time_ms': quantiles(replan),
        'replan_time_max_ms': max(replan_max, default=0.0),
        'by_kind': by_kind,
        'by_obstacle_count': by_count,
    }
