"""Fleet encounters of uav-eval: reproducible, the loop's figures, the summary's counting."""

import math

import pytest
from uav_eval.fleet import (
    KINDS,
    FleetEncounter,
    generate_fleet,
    run_fleet_encounter,
    summarize_fleet,
)

from ph_planner.fleet import Vehicle


def test_a_fleet_encounter_is_reproducible_alone_and_well_formed():
    for i in range(30):
        a, b = generate_fleet(5, i), generate_fleet(5, i)
        assert a == b
        assert a.kind in KINDS and 2 <= len(a.vehicles) <= 8 and len(a.intruders) <= 3
        assert len({v.name for v in a.vehicles}) == len(a.vehicles)
    assert generate_fleet(5, 0) != generate_fleet(6, 0)


def _head_on(intruders=()):
    return FleetEncounter(0, 0, 'circle_swap', (
        Vehicle('a', (-300.0, 0.0, 0.0), (300.0, 0.0, 0.0), 40.0),
        Vehicle('b', (300.0, 0.0, math.pi), (-300.0, 0.0, math.pi), 40.0)),
        tuple(intruders), timeout=60.0)


def test_a_head_on_pair_is_separated_and_both_land():
    r = run_fleet_encounter(_head_on())
    assert r['plan_separated'] and r['plan_min_separation_m'] >= 0.0
    assert not r['loss_of_separation'] and r['min_pair_separation_m'] >= 0.0
    assert r['all_goals_reached'] and r['max_curvature_ratio'] <= 1.0 + 1e-9
    assert r['min_intruder_clearance_m'] is None and not r['intruder_collision']


def test_an_intruder_is_avoided_and_counted_apart():
    # an intruder on vehicle a's route, head-on, met at t = 5 s without avoidance
    r = run_fleet_encounter(_head_on([(-300.0 + 40.0 * 5 + 30.0 * 5, 0.0, -30.0, 0.0, 15.0)]))
    assert r['n_intruders'] == 1 and r['interrupts'] >= 1
    assert not r['intruder_collision'] and r['min_intruder_clearance_m'] >= 0.0
    assert not r['loss_of_separation']


def test_the_summary_counts_losses_and_intruder_collisions_apart():
    base = {'kind': 'merging', 'n_vehicles': 3, 'n_intruders': 0, 'loss_of_separation': False,
            'intruder_collision': False, 'all_goals_reached': True, 'plan_separated': True,
            'max_curvature_ratio': 0.9, 'min_pair_separation_m': 10.0, 'loss_pair': [],
            'loss_time_s': -1.0}
    rows = [dict(base, id='0:0'), dict(base, id='0:1', loss_of_separation=True,
                                       loss_pair=['uav1', 'uav2'], min_pair_separation_m=-2.0),
            dict(base, id='0:2', n_intruders=2, intruder_collision=True),
            dict(base, id='0:3', n_intruders=1, kind='crossing', n_vehicles=5)]
    s = summarize_fleet(rows)
    assert (s['n'], s['separation_free'], s['with_intruders'], s['intruder_free']) == \
        (4, 3, 2, 1)
    assert s['separation_free_rate'] == pytest.approx(0.75)
    assert s['by_kind']['crossing']['n'] == 1 and s['by_vehicles']['5']['n'] == 1
    assert [x['id'] for x in s['losses']] == ['0:1']


def test_without_traffic_the_avoiders_do_not_see_each_other():
    # no intruder and a separated plan: nobody needs to turn, traffic or not
    for traffic in (True, False):
        r = run_fleet_encounter(_head_on(), traffic=traffic)
        assert r['traffic'] is traffic and not r['loss_of_separation']
    # an intruder between them: without traffic each avoids it alone
    assert run_fleet_encounter(_head_on([(0.0, -200.0, 0.0, 25.0, 15.0)]),
                               traffic=False)['interrupts'] >= 1
