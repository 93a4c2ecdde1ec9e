"""Fleet planning (constraint 2 at planning time) and ``ph-plan --fleet``."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad

from ph_planner import fleet
from ph_planner.fleet import FleetPlanningError, Vehicle, fleet_report, plan_fleet

KMAX, RS = 0.01, 5.0


def circle_swap(n):
    return fleet.circle_swap(n, radius=400.0)


def bezier(cp, t):
    """Quintic Bezier point and derivative from six control points (independent of the code)."""
    cp = np.asarray(cp, dtype=float)
    b = [math.comb(5, k) * t ** k * (1 - t) ** (5 - k) for k in range(6)]
    db = [5 * (math.comb(4, k - 1) * t ** (k - 1) * (1 - t) ** (5 - k) if k > 0 else 0)
          - 5 * (math.comb(4, k) * t ** k * (1 - t) ** (4 - k) if k < 5 else 0)
          for k in range(6)]
    return np.dot(b, cp), np.dot(db, cp)


def dense_min_separation(report, dt=0.01):
    """Min over pairs and time of distance - 2 R_s by dense sampling of the control points."""
    tracks = []
    for v in report['vehicles']:
        segs = v['control_points']
        lengths = [quad(lambda t, cp=cp: float(np.hypot(*bezier(cp, t)[1])), 0, 1,
                        epsabs=1e-10)[0] for cp in segs]
        # arc length -> (segment, t) by a fine table of each segment
        ts = np.linspace(0.0, 1.0, 4001)
        table_s, table_xy = [], []
        offset = 0.0
        for cp, length in zip(segs, lengths, strict=True):
            pts = np.array([bezier(cp, t)[0] for t in ts])
            seg_s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
            seg_s *= length / seg_s[-1]
            table_s.append(seg_s + offset)
            table_xy.append(pts)
            offset += length
        tracks.append((np.concatenate(table_s), np.concatenate(table_xy), v['speed'], offset))
    t_end = max(total / speed for _, _, speed, total in tracks)
    t = np.arange(0.0, t_end + dt, dt)
    pos = []
    for s_tab, xy, speed, total in tracks:
        s = np.clip(t * speed, 0.0, total)
        pos.append(np.stack([np.interp(s, s_tab, xy[:, 0]), np.interp(s, s_tab, xy[:, 1])], 1))
    best = math.inf
    for a in range(len(pos)):
        for b in range(a + 1, len(pos)):
            best = min(best, float(np.min(np.hypot(*(pos[a] - pos[b]).T))))
    return best - 2 * report['safety_radius'], sum(lengths), lengths


@pytest.mark.parametrize('n', [2, 4, 8])
def test_circle_swap_is_separated_and_checked_by_dense_sampling(n):
    fleet = circle_swap(n)
    plan = plan_fleet(fleet, KMAX, RS)
    report = fleet_report(plan, KMAX, RS)
    assert plan.separated and report['min_pair_separation_m'] >= 0.0
    assert plan.rounds >= n - 1              # the straight paths all meet at the centre
    for v in report['vehicles']:
        assert v['max_curvature'] <= KMAX * (1 + 1e-9)
        assert len(v['control_points'][0]) == 6
        np.testing.assert_allclose(v['control_points'][0][0], v['start'][:2], atol=1e-9)
        np.testing.assert_allclose(v['control_points'][-1][-1], v['goal'][:2], atol=1e-9)
    dense, _, _ = dense_min_separation(report)
    # the dense minimum can only be above the exact one, by less than a step of closing speed
    assert dense >= report['min_pair_separation_m'] - 0.02
    assert dense <= report['min_pair_separation_m'] + 80.0 * 0.01 + 0.02


def test_the_margin_bound_is_below_the_exact_margin_and_close_to_it():
    """The grid-only bound never exceeds the exact margin nor a dense sampling of the flights."""
    from ph_planner.path import plan_path
    from ph_planner.safety import min_separation, separation_margin_bound

    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(12):
        poses = []
        for _ in range(2):
            a = rng.uniform(-math.pi, math.pi)
            x0, y0 = 300 * math.cos(a), 300 * math.sin(a)
            x1, y1 = -x0 + rng.normal(0, 60), -y0 + rng.normal(0, 60)
            course = math.atan2(y1 - y0, x1 - x0)
            poses.append(((x0, y0, course + rng.normal(0, 0.3)),
                          (x1, y1, course + rng.normal(0, 0.3))))
        pa, pb = (plan_path([s, g], KMAX).path for s, g in poses)
        va, vb = rng.uniform(20.0, 50.0, 2)
        t0 = float(rng.uniform(0.0, 3.0))
        bound = separation_margin_bound(pa, va, pb, vb, RS, RS, t_start_b=t0)
        exact = min_separation(pa, va, pb, vb, RS, RS, t_start_b=t0).margin
        t = np.arange(0.0, max(pa.length / va, t0 + pb.length / vb), 1e-3)
        xa, ya, _, _ = pa.evaluate(np.clip(t * va, 0.0, pa.length))
        xb, yb, _, _ = pb.evaluate(np.clip((t - t0) * vb, 0.0, pb.length))
        dense = float(np.min(np.hypot(xa - xb, ya - yb))) - 2 * RS
        assert bound <= exact + 1e-9 and bound <= dense + 1e-9
        h = min(1.0, RS / (va + vb)) / 4.0
        chord = (pa.max_abs_curvature() + pb.max_abs_curvature()) / 8.0
        assert bound >= exact - (va + vb) * h - 3.0 * chord - 1e-9
        checked += exact < 50.0
    assert checked >= 3          # some pairs come close, where the bound matters


def test_the_plan_is_the_same_as_with_exact_margins_everywhere(monkeypatch):
    """The bound only skips refinements whose result cannot change the plan."""
    def plans():
        from ph_planner.replan import clear_plan_cache

        clear_plan_cache()
        plan = plan_fleet(circle_swap(4), KMAX, RS)
        return [[seg.control_points.tolist() for seg in p.segments] for p in plan.paths], \
            plan.rounds, {k: c.distance for k, c in plan.pairs.items()}

    fast = plans()
    monkeypatch.setattr(fleet, 'separation_margin_bound', lambda *a, **k: -math.inf)
    assert plans() == fast


def test_lengths_are_the_exact_arc_lengths():
    report = fleet_report(plan_fleet(circle_swap(3), KMAX, RS), KMAX, RS)
    for v in report['vehicles']:
        total = sum(quad(lambda t, cp=cp: float(np.hypot(*bezier(cp, t)[1])), 0, 1,
                         epsabs=1e-10)[0] for cp in v['control_points'])
        assert total == pytest.approx(v['length'], rel=1e-9)


def test_a_shared_goal_cannot_be_separated_and_the_pair_is_named():
    a = Vehicle('alpha', (0.0, 0.0, 0.0), (800.0, 0.0, 0.0), 40.0)
    b = Vehicle('bravo', (0.0, 300.0, 0.0), (800.0, 0.0, 0.0), 40.0)
    plan = plan_fleet([a, b], KMAX, RS)
    assert not plan.separated
    i, j, c = plan.worst
    assert {plan.vehicles[i].name, plan.vehicles[j].name} == {'alpha', 'bravo'}
    assert c.margin == pytest.approx(-2 * RS, abs=1e-6)      # both hold the same goal


def test_bad_fleets_are_refused_with_the_reason():
    with pytest.raises(ValueError, match='unique'):
        plan_fleet([Vehicle('a', (0, 0, 0), (500, 0, 0), 40.0)] * 2, KMAX, RS)
    with pytest.raises(ValueError, match='speed'):
        Vehicle('a', (0, 0, 0), (500, 0, 0), -3.0)
    with pytest.raises(ValueError, match='start'):
        Vehicle('a', (0, math.nan, 0), (500, 0, 0), 40.0)
    with pytest.raises(FleetPlanningError, match='vehicle a'):
        plan_fleet([Vehicle('a', (0, 0, 0), (5, 0, math.pi), 40.0)], KMAX, RS)


def _cli(*args):
    return subprocess.run([sys.executable, '-m', 'ph_planner.cli', *args], capture_output=True,
                          text=True, timeout=300)


def test_cli_json_and_exit_codes(tmp_path):
    good = tmp_path / 'fleet.yaml'
    good.write_text('kmax: 0.01\nsafety_radius: 5.0\nvehicles:\n'
                    '  - {name: uav1, start: [400, 0, 3.14159265], goal: [-400, 0, 3.14159265], '
                    'speed: 40}\n'
                    '  - {name: uav2, start: [-400, 0, 0], goal: [400, 0, 0], speed: 40}\n')
    proc = _cli('--fleet', str(good), '--json')
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert [v['name'] for v in out['vehicles']] == ['uav1', 'uav2']
    assert out['min_pair_separation_m'] >= 0.0
    for v in out['vehicles']:
        assert {'name', 'control_points', 'length', 'max_curvature'} <= set(v)
        assert all(len(seg) == 6 and all(len(p) == 2 for p in seg)
                   for seg in v['control_points'])
    dense, _, _ = dense_min_separation(out)
    assert dense >= out['min_pair_separation_m'] - 0.02
    bad = tmp_path / 'same_goal.yaml'
    bad.write_text('kmax: 0.01\nsafety_radius: 5.0\nvehicles:\n'
                   '  - {name: alpha, start: [0, 0, 0], goal: [800, 0, 0], speed: 40}\n'
                   '  - {name: bravo, start: [0, 300, 0], goal: [800, 0, 0], speed: 40}\n')
    proc = _cli('--fleet', str(bad))
    assert proc.returncode == 2
    assert 'alpha' in proc.stderr and 'bravo' in proc.stderr and 'overlap by 10.000 m' \
        in proc.stderr
    for text, what in (('kmax: 0.01\nvehicles: []\n', 'safety_radius'),
                       ('kmax: 0.01\nsafety_radius: 5\nvehicles: [{name: a}]\n', 'missing'),
                       ('kmax: [1]\nsafety_radius: 5\nvehicles: []\n', 'kmax'),
                       ('- 1\n', 'mapping')):
        f = tmp_path / 'bad.yaml'
        f.write_text(text)
        proc = _cli('--fleet', str(f))
        assert proc.returncode == 2 and what in proc.stderr, (text, proc.stderr)
        assert 'Traceback' not in proc.stderr
