"""
The avoider status' text vocabulary: what ``vo_avoider`` writes and its readers parse (pure).

``vo_avoider/status`` (diagnostic_msgs/DiagnosticArray) carries its values as text. The two
structured ones are written and read here, so that a reader (``uav-mission``'s watcher,
``uav-view``) needs no avoider code: ``free_bands`` (the conflict-free heading bands) and the
``paper_*`` values (the printed decision at the first detection,
:class:`vo_avoider.report.FirstDetection`).
"""

import math


def format_free_bands(intervals):
    """
    Text of the free heading bands for the avoider's status (``free_bands`` value).

    ``intervals`` is :meth:`vo_avoider.bands.Bands.conflict_intervals`: (sense, delta_lo,
    delta_hi) with sense +1 anticlockwise (L) or -1 clockwise (R) and the course changes [rad].
    Written as ``L+0..+120;R-5..-90`` (degrees); :func:`parse_free_bands` reads it back.

    """
    return ';'.join(f'{"L" if s > 0 else "R"}{math.degrees(a):+.0f}..{math.degrees(b):+.0f}'
                    for s, a, b in intervals)


def parse_free_bands(text):
    """Inverse of :func:`format_free_bands`: list of (sense, delta_lo, delta_hi) [rad]."""
    out = []
    for item in (text or '').split(';'):
        item = item.strip()
        if len(item) < 2 or item[0] not in 'LR' or '..' not in item:
            continue
        lo, _, hi = item[1:].partition('..')
        try:
            a, b = math.radians(float(lo)), math.radians(float(hi))
        except ValueError:
            continue
        if math.isfinite(a) and math.isfinite(b):
            out.append((1 if item[0] == 'L' else -1, a, b))
    return out


#: The FirstDetection report in the avoider's status: status key -> report key.
STATUS_KEYS = {'paper_needed': 'needed', 'paper_q_x': None, 'paper_q_y': None,
               'paper_alpha_deg': 'turn_angle_deg', 'paper_side': 'side',
               'paper_clearance': 'predicted_clearance_m',
               'paper_detection_time': 'detection_time_s', 'paper_detection_x': None,
               'paper_detection_y': None, 'paper_first_in_range': 'first_in_range_time_s',
               'paper_error': 'error', 'paper_verify_error': 'verify_error'}


def status_values(report):
    """
    Return a :class:`FirstDetection` report as the avoider status' text values.

    Floats as ``repr`` (exact), None as ''; :func:`from_status_values` reads them back.
    """
    def text(v):
        if v is None:
            return ''
        if isinstance(v, bool):
            return str(v).lower()
        return repr(float(v)) if isinstance(v, float) else str(v)

    q = report.get('interrupt_point') or [None, None]
    d = report.get('detection_point') or [None, None]
    pairs = {'paper_q_x': q[0], 'paper_q_y': q[1], 'paper_detection_x': d[0],
             'paper_detection_y': d[1]}
    for key, name in STATUS_KEYS.items():
        if name is not None and name in report:
            pairs[key] = report[name]
    return {k: text(v) for k, v in pairs.items()}


def from_status_values(values):
    """
    Return the report of :func:`status_values`' text ``values`` (None without one).

    Unreadable numbers read as None (a stranger's status must not end a report).
    """
    if 'paper_needed' not in values and 'paper_error' not in values:
        return None

    def num(key):
        try:
            v = float(values[key])
        except (KeyError, ValueError):
            return None
        return v if math.isfinite(v) else None

    out = {}
    for key, name in STATUS_KEYS.items():
        if name is None or key not in values:
            continue
        if key == 'paper_needed':
            out[name] = values[key] == 'true'
        elif key in ('paper_side', 'paper_error', 'paper_verify_error'):
            out[name] = values[key]
        else:
            out[name] = num(key)
    if num('paper_q_x') is not None and num('paper_q_y') is not None:
        out['interrupt_point'] = [num('paper_q_x'), num('paper_q_y')]
    if num('paper_detection_x') is not None and num('paper_detection_y') is not None:
        out['detection_point'] = [num('paper_detection_x'), num('paper_detection_y')]
    return out
