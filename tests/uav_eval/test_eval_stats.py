"""Statistics on toy cases whose answer is known: Wilson intervals, quantiles, summaries."""

import math

from eval_tolerances import RTOL_WILSON
import pytest
from scipy.stats import binomtest
from uav_eval.stats import Z95, quantiles, summarize, wilson_interval


@pytest.mark.parametrize(('k', 'n'), [(0, 10), (10, 10), (5, 10), (995, 1000), (1, 3)])
def test_wilson_matches_scipy(k, n):
    lo, hi = wilson_interval(k, n)
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method='wilson')
    assert lo == pytest.approx(float(ci.low), rel=RTOL_WILSON, abs=1e-15)
    assert hi == pytest.approx(float(ci.high), rel=RTOL_WILSON, abs=1e-15)


def test_wilson_closed_form_at_zero_and_symmetry():
    # 0 successes: the upper bound is z^2 / (n + z^2) exactly
    n = 40
    assert wilson_interval(0, n)[1] == pytest.approx(Z95 ** 2 / (n + Z95 ** 2), rel=1e-12)
    for k in range(n + 1):
        lo, hi = wilson_interval(k, n)
        mlo, mhi = wilson_interval(n - k, n)
        assert lo == pytest.approx(1.0 - mhi, abs=1e-12)
        assert lo <= k / n <= hi


def test_wilson_bad_input_and_empty():
    assert wilson_interval(0, 0) == [0.0, 1.0]
    with pytest.raises(ValueError, match='successes'):
        wilson_interval(5, 4)
    with pytest.raises(ValueError, match='n must be'):
        wilson_interval(0, -1)


def test_quantiles_on_a_ramp():
    q = quantiles(range(101))
    assert q == {'p0': 0.0, 'p5': 5.0, 'p25': 25.0, 'p50': 50.0, 'p75': 75.0, 'p95': 95.0,
                 'p100': 100.0}
    assert quantiles([None, None])['p50'] is None


def _row(kind, collision, clearance, ye2, steps, overhead, ratio, n_obstacles=1):
    return {'kind': kind, 'collision': collision, 'min_clearance_m': clearance,
            'n_obstacles': n_obstacles, 'cross_track_sum_sq': ye2, 'cross_track_steps': steps,
            'cross_track_rms_m': math.sqrt(ye2 / steps), 'cross_track_max_m': 3.0,
            'max_curvature_ratio': ratio, 'overhead': overhead, 'goal_reached': True,
            'timeout': False, 'plans': 2, 'refused_plans': 0, 'refused_curvature_ratio': 0.0,
            'interrupts': 1, 'unverified_interrupts': 0, 'decision_time_ms': 10.0,
            'decision_time_max_ms': 12.0, 'replan_time_ms': 4.0, 'replan_time_max_ms': 5.0}


def test_summary_of_a_toy_batch():
    rows = [_row('head_on', False, 10.0, 4.0, 4, 0.02, 0.9),
            _row('head_on', True, -5.0, 0.0, 1, None, 1.0, 2),
            _row('crossing', False, 20.0, 12.0, 3, 0.04, 0.5)]
    s = summarize(rows)
    assert s['n'] == 3 and s['collisions'] == 1
    assert s['collision_free_rate'] == pytest.approx(2 / 3)
    assert s['collision_free_ci95'] == wilson_interval(2, 3)
    assert s['by_kind']['head_on']['collision_free_rate'] == 0.5
    assert s['by_kind']['crossing']['n'] == 1
    assert s['by_obstacle_count']['2']['collision_free_rate'] == 0.0
    # pooled RMS over all steps: sqrt((4 + 0 + 12) / 8)
    assert s['cross_track_rms_m'] == pytest.approx(math.sqrt(16.0 / 8.0), rel=1e-12)
    assert s['min_clearance_m']['p0'] == -5.0 and s['min_clearance_m']['p50'] == 10.0
    assert s['max_curvature_ratio'] == 1.0 and s['kappa_max_respected']
    assert s['path_overhead_mean'] == pytest.approx(0.03)
