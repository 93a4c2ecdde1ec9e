"""Fleet missions: vehicles: expands to namespaced nodes flying the fleet plan's paths."""

from pathlib import Path

import numpy as np
import pytest

from ph_planner.config import PlannerConfig
from ph_planner.fleet import Vehicle, plan_fleet
from ph_planner.replan import Planner
from uav_bringup.mission import FLEET_PLAN_MARGIN, MissionError, load_mission, node_parameters

ROOT = Path(__file__).resolve().parents[2]
FLEET4 = ROOT / 'config' / 'mission_fleet4.yaml'
R_S = 5.0


@pytest.fixture(scope='module')
def fleet4():
    return load_mission(FLEET4)


def test_every_vehicle_gets_its_namespaced_planner_avoider_and_tracker(fleet4):
    labels = [n.label for n in fleet4.nodes]
    assert labels[0] == 'uav_sim' and len(labels) == 13
    for v in ('uav1', 'uav2', 'uav3', 'uav4'):
        for node in ('ph_planner', 'vo_avoider', 'backstep_tracker'):
            spec = fleet4.node(f'{v}.{node}')
            assert spec.fqn == f'/{v}/{node}'
            # with traffic each vehicle reads its own feed /<v>/obstacles (not remapped)
            assert ('obstacles', '/obstacles') not in spec.remaps
    assert fleet4.namespaces == ('/uav1', '/uav2', '/uav3', '/uav4')
    sim = node_parameters(fleet4, fleet4.node('uav_sim'))
    assert sim['fleet.names'] == ['uav1', 'uav2', 'uav3', 'uav4']
    assert sim['fleet.x0'] == [500.0, 0.0, -500.0, 0.0]
    assert sim['fleet_traffic'] is True
    # intent over DDS: each avoider follows the others' paths, the simulator waits for it
    assert sim['lockstep_intent_topic'] == 'vo_avoider/intent'
    assert node_parameters(fleet4, fleet4.node('uav3.vo_avoider'))['traffic_vehicles'] == \
        ['uav1', 'uav2', '', 'uav4']
    p3 = node_parameters(fleet4, fleet4.node('uav3.ph_planner'))
    assert (p3['start_x'], p3['goal_x'], p3['cruise_speed']) == (-500.0, 500.0, 40.0)
    assert node_parameters(fleet4, fleet4.node('uav3.backstep_tracker'))['cruise_speed'] == 40.0


def _dense_separation(paths, speeds, n=20001):
    """Return min over pairs of distance - 2 R_s, sampling time densely (independent)."""
    t_end = max(p.length / v for p, v in zip(paths, speeds, strict=True))
    t = np.linspace(0.0, t_end, n)
    xy = []
    for p, v in zip(paths, speeds, strict=True):
        s = np.minimum(t * v, p.length)           # a vehicle that arrived holds its goal
        e = p.evaluate(s)
        xy.append(np.stack([e[0], e[1]], axis=1))
    return min(float(np.min(np.hypot(*(xy[i] - xy[j]).T))) - 2 * R_S
               for i in range(len(xy)) for j in range(i + 1, len(xy)))


@pytest.mark.parametrize('name', ['mission_fleet4.yaml', 'mission_fleet8.yaml'])
def test_each_planner_builds_the_fleet_plans_path_and_the_circles_stay_disjoint(name):
    # with traffic the plan aims at 1 m + the avoiders' clearance margin (5 m)
    fleet4 = load_mission(ROOT / 'config' / name)
    assert len(fleet4.nodes) == 1 + 3 * len(fleet4.vehicles)
    vehicles = [Vehicle(v.name, v.start, v.goal, v.speed) for v in fleet4.vehicles]
    plan = plan_fleet(vehicles, 0.01, R_S, margin=FLEET_PLAN_MARGIN + 5.0)
    assert fleet4.fleet.via == plan.via
    assert plan.min_pair_separation >= FLEET_PLAN_MARGIN + 5.0
    paths = []
    for v, want in zip(fleet4.vehicles, plan.paths, strict=True):
        values = node_parameters(fleet4, fleet4.node(f'{v.name}.ph_planner'))
        cfg = PlannerConfig().updated({k: val for k, val in values.items()
                                       if k != 'use_sim_time'})
        result = Planner(cfg.planning(), cfg.goal, nominal_via=cfg.via).plan(cfg.start,
                                                                             cfg.goal)
        assert result.ok, result
        assert result.path.length == pytest.approx(want.length, abs=1e-9)
        s = np.linspace(0.0, want.length, 200)
        assert np.allclose(result.path.evaluate(s)[:2], want.evaluate(s)[:2], atol=1e-9)
        paths.append(result.path)
    assert sum(1 for v in plan.via if v) >= 1                 # the swap needs via poses
    dense = _dense_separation(paths, [v.speed for v in fleet4.vehicles])
    assert dense >= 0.0
    assert dense == pytest.approx(plan.min_pair_separation, abs=0.05)


def _fleet_mission(tmp_path, vehicles, extra=''):
    text = f"""
facts: {ROOT}/config/paper/facts.yaml
nodes:
  uav_sim: {{package: uav_sim, executable: uav_sim_node,
            params: [{ROOT}/config/paper/uav_sim.yaml]}}
  ph_planner: {{package: ph_planner, executable: ph_planner_node,
               params: [{ROOT}/config/paper/ph_planner.yaml]}}
vehicles:
{vehicles}
scenario: {{mode: lockstep, timeout: 30.0{extra}}}
"""
    path = tmp_path / 'fleet.yaml'
    path.write_text(text)
    return path


@pytest.mark.parametrize('vehicles, needle', [
    ('  - {name: a, start: [0, 0], goal: [100, 0, 0], speed: 40}', r'vehicles\[0\]\.start'),
    ('  - {name: a, start: [0, 0, 0], goal: [100, 0, 0], speed: 40}\n'
     '  - {name: a, start: [0, 50, 0], goal: [100, 50, 0], speed: 40}', 'share one name'),
    ('  - {name: a, start: [0, 0, 0], goal: [100, 0, 0], speed: 40, colour: red}',
     'unknown key'),
    ('  - {name: a, start: [0, 0, 0], goal: [100, 0, 0], speed: 40,\n'
     '     parameters: {tracker: {speed: 3}}}', r'vehicles\[0\]\.parameters\.tracker'),
    ('  - {name: a, start: [0, 0, 0], goal: [100, 0, 0], speed: -1}', r'vehicles\[0\]\.speed'),
])
def test_a_bad_vehicle_entry_is_named(tmp_path, vehicles, needle):
    with pytest.raises(MissionError, match=needle):
        load_mission(_fleet_mission(tmp_path, vehicles), known=None)


def test_a_fleet_that_cannot_be_separated_is_refused_naming_the_pair(tmp_path):
    # both start inside each other's safety circle: no path separates them at t = 0
    vehicles = ('  - {name: a, start: [0, 0, 0], goal: [300, 0, 0], speed: 40}\n'
                '  - {name: b, start: [0, 4, 0], goal: [300, 100, 0], speed: 40}')
    with pytest.raises(MissionError, match=r'cannot separate a and b'):
        load_mission(_fleet_mission(tmp_path, vehicles), known=None)


def test_per_vehicle_parameters_win_and_are_checked(tmp_path):
    vehicles = ('  - {name: a, start: [0, 0, 0], goal: [300, 0, 0], speed: 40,\n'
                '     parameters: {ph_planner: {sample_spacing: 4.0}}}\n'
                '  - {name: b, start: [0, 200, 0], goal: [300, 200, 0], speed: 40}')
    m = load_mission(_fleet_mission(tmp_path, vehicles), known=None)
    assert node_parameters(m, m.node('a.ph_planner'))['sample_spacing'] == 4.0
    assert node_parameters(m, m.node('b.ph_planner')).get('sample_spacing') != 4.0
    bad = vehicles.replace('4.0', '-4.0')
    with pytest.raises(MissionError, match='sample_spacing'):
        load_mission(_fleet_mission(tmp_path, bad), known=None)


def test_without_traffic_the_vehicles_read_the_global_feed(tmp_path):
    vehicles = ('  - {name: a, start: [0, 0, 0], goal: [300, 0, 0], speed: 40}\n'
                '  - {name: b, start: [0, 200, 0], goal: [300, 200, 0], speed: 40}')
    m = load_mission(_fleet_mission(tmp_path, vehicles), known=None)
    assert ('obstacles', '/obstacles') in m.node('a.ph_planner').remaps
    assert node_parameters(m, m.node('uav_sim'))['fleet_traffic'] is False
    assert 'lockstep_intent_topic' not in node_parameters(m, m.node('uav_sim'))


def test_one_avoider_without_intent_turns_the_intent_wait_off(tmp_path):
    vehicles = ('  - {name: a, start: [0, 0, 0], goal: [300, 0, 0], speed: 40,\n'
                '     parameters: {vo_avoider: {traffic_intent: false}}}\n'
                '  - {name: b, start: [0, 200, 0], goal: [300, 200, 0], speed: 40}')
    path = _fleet_mission(tmp_path, vehicles, ', traffic: true, fleet_plan: false')
    text = path.read_text().replace('vehicles:', f"""  vo_avoider: {{package: vo_avoider,
    executable: vo_avoider_node, params: [{ROOT}/config/paper/vo_avoider.yaml]}}
vehicles:""")
    path.write_text(text)
    m = load_mission(path, known=None)
    assert node_parameters(m, m.node('b.vo_avoider'))['traffic_vehicles'] == ['a', '']
    assert 'lockstep_intent_topic' not in node_parameters(m, m.node('uav_sim'))
    path.write_text(text.replace('traffic_intent: false', 'traffic_intent: true'))
    m = load_mission(path, known=None)
    assert node_parameters(m, m.node('uav_sim'))['lockstep_intent_topic'] == 'vo_avoider/intent'
