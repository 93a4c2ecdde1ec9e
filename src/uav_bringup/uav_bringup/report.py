"""``uav-mission``'s result: exit codes, the printed table and the JSON writing (pure)."""

import json
import math

#: Exit status of ``uav-mission`` per outcome (docs/uav_bringup.md).
EXIT_CODES = {'goal_reached': 0, 'collision': 1, 'usage': 2, 'timeout': 3, 'node_failed': 4,
              'startup_failed': 5, 'interrupted': 130}


def _fmt(v, unit='', digits=3):
    if v is None:
        return '-'
    if isinstance(v, float):
        return f'{v:.{digits}f}{unit}'
    return f'{v}{unit}'


def result_table(res):
    """Return the result as an aligned text table (the JSON has everything)."""
    pm = res.get('paper_method') or {}
    q_ref, alpha_ref = pm.get('paper_interrupt_point'), pm.get('paper_turn_angle_deg')
    rows = [
        ('outcome', res['outcome']),
        ('interrupt points', ', '.join(f'({x:.1f}, {y:.1f})' for x, y in
                                       res['interrupt_points']) or 'none'),
        ('turn angles', ', '.join(_fmt(a, ' deg', 1) for a in res['turn_angles_deg']) or '-'),
        ('paper method: Q', (f'({pm["interrupt_point"][0]:.1f}, {pm["interrupt_point"][1]:.1f})'
                             if pm.get('interrupt_point') else '-')
         + (f'  (paper ({q_ref[0]:g}, {q_ref[1]:g}))' if q_ref else '')),
        ('paper method: alpha', f'{_fmt(pm.get("turn_angle_deg"), " deg", 1)} '
                                f'{pm.get("side", "")}'
                                + (f'  (paper {alpha_ref:g} deg)' if alpha_ref is not None
                                   else '')),
        ('paper method: predicted clearance', _fmt(pm.get('predicted_clearance_m'), ' m', 2)),
        ('min centre distance', _fmt(res['min_center_distance_m'], ' m', 2)),
        ('min clearance (- R_obstacle - R_s)', _fmt(res['min_clearance_m'], ' m', 2)),
        ('cross-track RMS / max', f'{_fmt(res["cross_track_rms_m"], " m")} / '
                                  f'{_fmt(res["cross_track_max_m"], " m")}'),
        ('max curvature planned / flown', f'{_fmt(res["max_curvature_planned"], " 1/m", 5)} / '
                                          f'{_fmt(res["max_curvature_flown"], " 1/m", 5)}'),
        ('replan latency', _fmt(res['replan_latency_ms'], ' ms', 2)),
        ('real-time factor', _fmt(res['real_time_factor'], 'x', 1)),
        ('sim time / steps', f'{_fmt(res["sim_time_s"], " s", 2)} / {res["steps"]}'),
        ('lockstep', ', '.join(f'{k} {v}' for k, v in res['lockstep'].items()) or '-'),
    ]
    if res.get('vehicles'):
        rows.insert(1, ('vehicles', ', '.join(f'{k} {v["outcome"]}'
                                              for k, v in res['vehicles'].items())))
        rows.insert(2, ('min pair separation (- 2 R_s)',
                        f'{_fmt(res.get("min_pair_separation_m"), " m", 2)} '
                        f'({" / ".join(res.get("closest_pair") or [])})'))
    if res.get('failed_node'):
        fn = res['failed_node']
        rows.insert(1, ('failed node', f'{fn["name"]} (refused {fn["transition"]}: '
                        f'{fn["reason"]})' if fn.get('transition') else
                        f'{fn["name"]} (exit {fn["exit_code"]})'))
    width = max(len(k) for k, _ in rows)
    return '\n'.join(f'  {k:<{width}}  {v}' for k, v in rows)


def json_default(obj):
    raise TypeError(f'not JSON serializable: {obj!r}')


def sanitize(obj):
    """Replace non-finite floats by None (JSON has no inf/NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: sanitize(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [sanitize(v) for v in obj]
    return obj


def write_result(path, res):
    """Write the result JSON (non-finite numbers as null)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(sanitize(res), indent=1, allow_nan=False, default=json_default))
