"""Mission files of uav-mission: the paper's loads; every kind of mistake is named before start."""

import math
import os
from pathlib import Path

import pytest

from uav_bringup import mission_cli
from uav_bringup.mission import (
    MissionError,
    load_mission,
    node_overrides,
    node_parameters,
    overrides_yaml,
    read_params_file,
)

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / 'config' / 'mission_paper.yaml'
KNOWN = {'uav_sim': {'uav_sim_node'}, 'backstep_tracker': {'backstep_tracker_node'}}


def _mission(tmp_path, text, params=None):
    for name, body in (params or {}).items():
        (tmp_path / name).write_text(body)
    path = tmp_path / 'mission.yaml'
    path.write_text(text)
    return path


SIM_PARAMS = '/**:\n  ros__parameters:\n    cruise_speed: 50.0\n'
GOOD = """
nodes:
  uav_sim:
    package: uav_sim
    executable: uav_sim_node
    params: [sim.yaml]
scenario: {mode: lockstep, timeout: 30.0, seed: 4, obstacles: {x: [1.0], y: [2.0],
           vx: [0.0], vy: [0.0], radius: [5.0]}}
"""


def _error(tmp_path, text, params=None):
    path = _mission(tmp_path, text, {'sim.yaml': SIM_PARAMS, **(params or {})})
    with pytest.raises(MissionError) as info:
        load_mission(path, known=KNOWN)
    return str(info.value), path


def test_paper_mission_loads_with_the_installed_executables():
    m = load_mission(PAPER)
    assert {n.name for n in m.nodes} == {'uav_sim', 'ph_planner', 'vo_avoider',
                                         'backstep_tracker'}
    assert m.scenario.mode == 'lockstep'
    sim = m.node('uav_sim')
    args = sim.ros_arguments()
    assert args[:3] == ['--ros-args', '-r', '__node:=uav_sim']
    assert '--params-file' in args
    # one R_s for the whole stack, and the paper's obstacle reaches the simulator
    radii = {node_parameters(m, n).get('safety_radius') for n in m.nodes
             if n.package in ('uav_sim', 'ph_planner', 'vo_avoider')}
    assert len(radii) == 1
    # the paper's printed numbers, as the mission file writes them: an obstacle of 20 m at
    # 40 m/s and 6.6 deg, a detection range of 100 m; R_s = 5 m and kappa_max 0.01 1/m are
    # our completion (ERRATA 2.3), one value in every node that has them
    sim_values = node_parameters(m, sim)
    vx, vy = sim_values['obstacles.vx'][0], sim_values['obstacles.vy'][0]
    assert math.hypot(vx, vy) == pytest.approx(40.0, rel=1e-15)
    assert math.degrees(math.atan2(vy, vx)) == pytest.approx(6.6, rel=1e-14)
    assert sim_values['obstacles.radius'] == [20.0]
    assert radii == {5.0}
    avoider = node_parameters(m, m.node('vo_avoider'))
    assert avoider['detection_range'] == 100.0
    assert {node_parameters(m, m.node(n))['kappa_max'] for n in ('ph_planner', 'vo_avoider')} \
        == {0.01}


def test_the_removed_paper_scenario_key_says_where_its_numbers_went(tmp_path):
    msg, path = _error(tmp_path, GOOD.replace('seed: 4,', 'seed: 4, paper_scenario: true,'))
    for word in ('scenario.paper_scenario', 'was removed', 'config/mission_paper.yaml',
                 str(path)):
        assert word in msg, (word, msg)


def test_good_mission_builds_ros_arguments_and_overrides(tmp_path):
    text = GOOD.replace('params: [sim.yaml]', 'params: [sim.yaml]\n    remaps: {uav/odom: odom}'
                        '\n    namespace: /uav1\n    args: [--flag]')
    path = _mission(tmp_path, text, {'sim.yaml': SIM_PARAMS})
    m = load_mission(path, known=KNOWN)
    sim = m.node('uav_sim')
    assert sim.fqn == '/uav1/uav_sim'
    assert sim.ros_arguments(['x.yaml']) == [
        '--flag', '--ros-args', '-r', '__node:=uav_sim', '-r', '__ns:=/uav1', '--params-file',
        str((tmp_path / 'sim.yaml').resolve()), '--params-file', 'x.yaml', '-r',
        'uav/odom:=odom']
    over = node_overrides(m, sim)
    assert over['mode'] == 'lockstep' and over['seed'] == 4 and over['timeout'] == 30.0
    f = tmp_path / 'over.yaml'
    f.write_text(overrides_yaml(over))
    back = read_params_file(f, sim.fqn)
    assert back == {k: (list(v) if isinstance(v, tuple) else v) for k, v in over.items()}


@pytest.mark.parametrize('old, new, key, value', [
    ('executable: uav_sim_node', 'executable: uav_sim_nod', 'nodes.uav_sim.executable',
     'uav_sim_nod'),
    ('package: uav_sim', 'package: uav_simm', 'nodes.uav_sim.package', 'uav_simm'),
    ('params: [sim.yaml]', 'params: [nope.yaml]', 'nodes.uav_sim.params[0]', 'nope.yaml'),
    ('mode: lockstep', 'mode: fast', 'scenario.mode', 'fast'),
    ('timeout: 30.0', 'timeout: -1.0', 'scenario.timeout', '-1.0'),
    ('seed: 4', 'seed: 4.5', 'scenario.seed', '4.5'),
    ('radius: [5.0]', 'radius: [five]', 'scenario.obstacles.radius', 'five'),
    ('params: [sim.yaml]', 'params: [sim.yaml]\n    respawn: maybe', 'nodes.uav_sim.respawn',
     'maybe'),
    ('params: [sim.yaml]', 'params: [sim.yaml]\n    colour: red', 'nodes.uav_sim.colour',
     'red'),
    ('params: [sim.yaml]', 'params: [sim.yaml]\n    namespace: uav1',
     'nodes.uav_sim.namespace', 'uav1'),
])
def test_bad_mission_file_names_file_key_and_value(tmp_path, old, new, key, value):
    assert old in GOOD
    msg, path = _error(tmp_path, GOOD.replace(old, new))
    assert str(path) in msg and key in msg and value in msg


def test_unknown_node_executable_lists_the_known_ones(tmp_path):
    msg, _ = _error(tmp_path, GOOD.replace('executable: uav_sim_node', 'executable: simulator'))
    assert 'unknown executable' in msg and 'uav_sim_node' in msg


@pytest.mark.parametrize('body, words', [
    ('/**:\n  ros__parameters:\n    cruise_speed: -3.0\n', ('sim.yaml', 'cruise_speed', '-3.0')),
    ('/**:\n  ros__parameters:\n    sped: 50.0\n', ('sim.yaml', 'sped', 'not a parameter')),
    ('/**:\n  ros__parameters:\n    mode: fast\n', ('sim.yaml', 'mode', 'fast')),
    ('other_node:\n  ros__parameters:\n    cruise_speed: 50.0\n', ('sim.yaml', 'no section')),
    ('/**:\n  cruise_speed: 50.0\n', ('sim.yaml', 'ros__parameters')),
    ('/**: [1, 2\n', ('sim.yaml', 'YAML')),
])
def test_bad_params_file_is_named_with_the_key_and_value(tmp_path, body, words):
    msg, _ = _error(tmp_path, GOOD, {'sim.yaml': body})
    for w in words:
        assert w in msg, (w, msg)


def test_different_safety_radii_are_refused(tmp_path):
    # two simulators are not a real mission; the point is one R_s per mission
    text = GOOD.replace('scenario:', """  other:
    package: uav_sim
    executable: uav_sim_node
    params: [sim2.yaml]
scenario:""")
    msg, _ = _error(tmp_path, text.replace('params: [sim.yaml]', 'params: [sim1.yaml]'),
                    {'sim1.yaml': '/**:\n  ros__parameters:\n    safety_radius: 5.0\n',
                     'sim2.yaml': '/**:\n  ros__parameters:\n    safety_radius: 7.0\n'})
    assert 'safety_radius' in msg and '5.0' in msg and '7.0' in msg
    # a node left at its schema default counts too (the default R_s is 5.0 everywhere)
    msg, _ = _error(tmp_path, text.replace('params: [sim.yaml]', 'params: [sim1.yaml]'),
                    {'sim1.yaml': '/**:\n  ros__parameters:\n    dt: 0.02\n',
                     'sim2.yaml': '/**:\n  ros__parameters:\n    safety_radius: 7.0\n'})
    assert 'safety_radius' in msg and '7.0' in msg


def test_a_planner_turning_faster_than_the_vehicle_can_is_refused(tmp_path):
    # kappa_max v <= omega_max, checked where R_s is: 0.012 1/m at 50 m/s is 0.6 rad/s
    text = GOOD.replace('scenario:', """  ph_planner:
    package: ph_planner
    executable: ph_planner_node
    params: [planner.yaml]
scenario:""")
    known = {**KNOWN, 'ph_planner': {'ph_planner_node'}}

    def load(kappa, limit):
        path = _mission(tmp_path, text, {
            'sim.yaml': f'/**:\n  ros__parameters:\n    yaw_rate_limit: {limit}\n',
            'planner.yaml': f'/**:\n  ros__parameters:\n    kappa_max: {kappa}\n'
                            '    cruise_speed: 50.0\n    yaw_rate_limit: 1.0\n'})
        return load_mission(path, known=known)

    load(0.012, 0.6)                      # at the limit: taken
    with pytest.raises(MissionError) as info:
        load(0.0121, 0.6)
    msg = str(info.value)
    for word in ('kappa_max 0.0121', 'cruise_speed 50', '0.605 rad/s', 'yaw_rate_limit 0.6',
                 '<= 0.012'):
        assert word in msg, (word, msg)


def test_uav_mission_refuses_a_bad_file_before_starting_anything(tmp_path, capsys):
    path = _mission(tmp_path, GOOD.replace('mode: lockstep', 'mode: fast'),
                    {'sim.yaml': SIM_PARAMS})
    run_dir = tmp_path / 'run'
    code = mission_cli.main([str(path), '--log-dir', str(run_dir), '--no-record'])
    err = capsys.readouterr().err
    assert code == mission_cli.EXIT_CODES['usage']
    assert 'scenario.mode' in err and 'fast' in err and str(path) in err
    assert not run_dir.exists()   # nothing was started: no run folder, no logs


def test_missing_mission_file_is_a_clear_error(tmp_path, capsys):
    code = mission_cli.main([str(tmp_path / 'nope.yaml'), '--no-record'])
    assert code == mission_cli.EXIT_CODES['usage']
    assert 'nope.yaml' in capsys.readouterr().err


def test_check_validates_the_default_mission(capsys):
    assert mission_cli.main(['--check']) == 0
    assert 'mission_paper.yaml' in capsys.readouterr().out


def test_orchestrator_hands_loopback_discovery_to_its_children(tmp_path, monkeypatch):
    """The default reaches every child whatever the caller's shell says (issue 2, item 5)."""
    orch_mod = mission_cli      # the command line and what it imports

    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')
    monkeypatch.setenv('ROS_STATIC_PEERS', '192.0.2.7')
    mission = orch_mod.load_mission(orch_mod.find_mission(None))
    args = orch_mod.build_parser().parse_args(['--log-dir', str(tmp_path), '--no-record'])
    orch = orch_mod.Orchestrator(args, mission, orch_mod.Terminal(quiet=True, progress=False))
    assert orch.env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 'ROS_STATIC_PEERS' not in orch.env
    assert orch.env['ROS_DOMAIN_ID'] == str(orch.domain_id)
    # and only an explicit option opens it up
    args = orch_mod.build_parser().parse_args(['--log-dir', str(tmp_path), '--no-record',
                                               '--discovery-range', 'subnet'])
    orch = orch_mod.Orchestrator(args, mission, orch_mod.Terminal(quiet=True, progress=False))
    assert orch.env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'


def test_the_domain_is_the_option_then_the_environment_then_random(tmp_path, capsys):
    """Issue 14: uav-mission honours ROS_DOMAIN_ID when it is set."""
    pick = mission_cli.mission_domain
    assert pick(7, {'ROS_DOMAIN_ID': '42'}) == 7
    assert pick(None, {'ROS_DOMAIN_ID': ' 42 '}) == 42
    assert pick(None, {'ROS_DOMAIN_ID': '0'}) == 0
    for env in ({}, {'ROS_DOMAIN_ID': ''}):
        assert 10 <= pick(None, env) <= 99
    for bad in ('abc', '102', '-1', '1.5'):
        with pytest.raises(ValueError, match=f"ROS_DOMAIN_ID='{bad}'"):
            pick(None, {'ROS_DOMAIN_ID': bad})
    with pytest.raises(ValueError, match='--domain-id 300'):
        pick(300, {})
    mission = mission_cli.load_mission(mission_cli.find_mission(None))
    args = mission_cli.build_parser().parse_args(['--log-dir', str(tmp_path), '--no-record'])
    orch = mission_cli.Orchestrator(args, mission,
                                     mission_cli.Terminal(quiet=True, progress=False))
    assert orch.domain_id == int(os.environ['ROS_DOMAIN_ID'])   # the suite's own domain
    assert orch.env['ROS_DOMAIN_ID'] == os.environ['ROS_DOMAIN_ID']


def test_a_bad_domain_in_the_environment_is_a_usage_error(monkeypatch, capsys):
    monkeypatch.setenv('ROS_DOMAIN_ID', 'twelve')
    assert mission_cli.main(['--no-record', '--no-progress']) == 2
    err = capsys.readouterr().err
    assert "ROS_DOMAIN_ID='twelve'" in err and 'Traceback' not in err


@pytest.mark.parametrize('text, match', [
    (b'a: &a [1, 2]\nb: [*a, *a]\n', 'aliases'),
    (b'name: caf\xe9\n', 'not UTF-8'),
    (b'a: ' + b'[' * 200 + b']' * 200 + b'\n', 'nested deeper'),
    (b'seed: ' + b'9' * 400 + b'\n', 'out of range'),
    (b'a: [1, 2\n', 'not valid YAML'),
])
def test_hostile_files_are_one_message_each(tmp_path, text, match):
    from uav_bringup.mission import MissionError, load_yaml
    f = tmp_path / 'm.yaml'
    f.write_bytes(text)
    with pytest.raises(MissionError, match=match):
        load_yaml(f)


def test_a_large_file_is_refused_before_it_is_read(tmp_path):
    from uav_bringup.mission import MissionError, load_yaml
    from uav_common.yamlsafe import MAX_BYTES
    f = tmp_path / 'm.yaml'
    f.write_bytes(b'# ' + b'x' * MAX_BYTES + b'\n')
    with pytest.raises(MissionError, match='more than'):
        load_yaml(f)


def test_the_roll_limited_mission_checks_and_an_unflyable_plan_is_refused(tmp_path):
    roll = ROOT / 'config' / 'mission_paper_roll.yaml'
    assert mission_cli.main([str(roll), '--check']) == 0
    text = roll.read_text().replace('params: [paper/', f'params: [{ROOT}/config/paper/').replace(
        'facts: paper/', f'facts: {ROOT}/config/paper/')
    bad = tmp_path / 'bad.yaml'
    # transitions faster than the vehicle can roll: refused before start, naming both values
    bad.write_text(text.replace('kappa_rate_max: 0.0002464', 'kappa_rate_max: 0.001'))
    with pytest.raises(MissionError, match=r'kappa_rate_max 0.001 .*yaw_accel_limit 0.616'):
        _validate(bad)
    # a tracker slewing faster than the vehicle can follow
    tracker = text.rindex('parameters: {yaw_accel_limit: 0.616}')
    bad.write_text(text[:tracker] + 'parameters: {yaw_accel_limit: 2.0}'
                   + text[tracker + len('parameters: {yaw_accel_limit: 0.616}'):])
    with pytest.raises(MissionError, match='tracker would command yaw-rate steps'):
        _validate(bad)


def _validate(path):
    from uav_bringup.mission import check_mission_parameters
    check_mission_parameters(load_mission(path, known=None))


def test_a_respawned_avoider_resumes_the_turn_sense_of_its_last_status(tmp_path):
    """Issue 14 (respawn that resumes): the last turn_sense heard becomes resume_sense."""
    mission = mission_cli.load_mission(mission_cli.find_mission(None))
    args = mission_cli.build_parser().parse_args(['--log-dir', str(tmp_path), '--no-record'])
    orch = mission_cli.Orchestrator(args, mission,
                                     mission_cli.Terminal(quiet=True, progress=False))
    avoider = next(s for s in mission.nodes if s.package == 'vo_avoider')

    class Heard:            # what the watcher holds once the flight has started
        fleet = {ns: {'odom': [(1.0, 0.0, 0.0, 0.0, 40.0, 0.0)]} for ns in mission.namespaces}
        avoider_last = {}

    orch.watcher = Heard()
    assert orch._resume_parameters(avoider) == ({}, '')          # nothing heard: a new start
    Heard.avoider_last = {avoider.namespace: {'turn_sense': '-1'}}
    values, note = orch._resume_parameters(avoider)
    assert values == {'resume_sense': -1} and 'clockwise' in note
    Heard.avoider_last = {avoider.namespace: {'turn_sense': '0'}}
    assert orch._resume_parameters(avoider) == ({}, '')
    # the node takes it: a parameter of its schema, in range
    from vo_avoider.config import AvoiderConfig
    assert AvoiderConfig(resume_sense=-1).resume_sense == -1


def test_a_resumed_route_keeps_only_the_via_poses_ahead_of_the_vehicle():
    from uav_bringup.orchestrator import vias_ahead

    route = [(100.0, 0.0, 0.0), (200.0, 50.0, 0.5), (300.0, 0.0, 0.0)]
    assert vias_ahead(route, (0.0, 0.0, 0.0)) == route
    assert vias_ahead(route, (150.0, 0.0, 0.0)) == route[1:]
    assert vias_ahead(route, (250.0, 10.0, 0.0)) == route[2:]
    assert vias_ahead(route, (310.0, 0.0, 0.0)) == []
    # heading back: the first via in front and every one after it in the route's order
    assert vias_ahead(route, (150.0, 0.0, math.pi)) == route
    assert vias_ahead(route, (350.0, 0.0, math.pi)) == route
    assert vias_ahead([], (0.0, 0.0, 0.0)) == []


FACTS = ('/**:\n  ros__parameters:\n    safety_radius: 4.0\n    kappa_max: 0.008\n'
         '    cruise_speed: 45.0\n    yaw_rate_limit: 0.55\n')
WITH_TRACKER = GOOD.replace('scenario:', """  backstep_tracker:
    package: backstep_tracker
    executable: backstep_tracker_node
    params: [tracker.yaml]
scenario:""")
TRACKER_PARAMS = '/**:\n  ros__parameters:\n    law: backstepping\n'


def test_the_facts_file_is_read_first_by_every_node(tmp_path):
    path = _mission(tmp_path, 'facts: facts.yaml\n' + WITH_TRACKER,
                    {'facts.yaml': FACTS, 'sim.yaml': '/**:\n  ros__parameters:\n    dt: 0.02\n',
                     'tracker.yaml': TRACKER_PARAMS})
    m = load_mission(path, known=KNOWN)
    assert m.facts == (tmp_path / 'facts.yaml').resolve()
    sim, tracker = m.node('uav_sim'), m.node('backstep_tracker')
    for spec in (sim, tracker):
        args = spec.ros_arguments()
        assert args[args.index('--params-file') + 1] == str(m.facts)    # first, before its own
    s, t = node_parameters(m, sim), node_parameters(m, tracker)
    assert (s['safety_radius'], s['cruise_speed'], s['yaw_rate_limit']) == (4.0, 45.0, 0.55)
    assert (t['cruise_speed'], t['yaw_rate_limit'], t['law']) == (45.0, 0.55, 'backstepping')


def test_the_paper_missions_set_each_fact_once(tmp_path):
    for path in sorted((ROOT / 'config').glob('mission_*.yaml')):
        m = load_mission(path)
        assert m.facts == (ROOT / 'config' / 'paper' / 'facts.yaml').resolve(), path
        for spec in m.nodes:
            values = node_parameters(m, spec)
            assert values['yaw_rate_limit'] == 0.6 and values['safety_radius'] == 5.0, spec
            if not spec.vehicle:
                assert values['cruise_speed'] == 50.0 and values['kappa_max'] == 0.01, spec
            elif spec.package != 'uav_sim':
                assert values['cruise_speed'] == 40.0, spec      # the vehicle's own speed


@pytest.mark.parametrize('where, body, named', [
    ('sim.yaml', '/**:\n  ros__parameters:\n    safety_radius: 4.0\n',
     ['sim.yaml', 'sets safety_radius for node uav_sim', 'is a mission fact', 'facts.yaml']),
    ('facts.yaml', FACTS + '    goal_x: 3.0\n',
     ['facts.yaml', 'goal_x', 'not a mission fact']),
    ('facts.yaml', FACTS.replace('cruise_speed', 'speed'),
     ['facts.yaml', 'speed', 'not a mission fact (renamed cruise_speed)']),
    ('facts.yaml', 'uav_sim:\n  ros__parameters:\n    safety_radius: 4.0\n',
     ['facts.yaml', '/**: ros__parameters']),
])
def test_a_fact_set_twice_or_a_bad_facts_file_is_refused(tmp_path, where, body, named):
    files = {'facts.yaml': FACTS, 'sim.yaml': '/**:\n  ros__parameters:\n    dt: 0.02\n',
             where: body}
    msg, _ = _error(tmp_path, 'facts: facts.yaml\n' + GOOD, files)
    for word in named:
        assert word in msg, (word, msg)


def test_inline_parameters_may_not_set_a_fact_and_an_old_name_is_hinted(tmp_path):
    inline = 'params: [sim.yaml]\n    parameters: {kappa_max: 0.01}'
    text = 'facts: facts.yaml\n' + GOOD.replace('params: [sim.yaml]', inline)
    msg, _ = _error(tmp_path, text, {'facts.yaml': FACTS,
                                     'sim.yaml': '/**:\n  ros__parameters:\n    dt: 0.02\n'})
    assert 'nodes.uav_sim.parameters sets kappa_max for node uav_sim' in msg
    msg, _ = _error(tmp_path, GOOD, {'sim.yaml': '/**:\n  ros__parameters:\n    speed: 50.0\n'})
    assert 'parameter speed = 50.0' in msg and '(renamed cruise_speed)' in msg
    # without facts, a fact a node does not read is ignored, as the node ignores it
    path = _mission(tmp_path, WITH_TRACKER, {'sim.yaml': SIM_PARAMS,
                                             'tracker.yaml': FACTS})
    m = load_mission(path, known=KNOWN)
    assert node_parameters(m, m.node('backstep_tracker'))['yaw_rate_limit'] == 0.55


def test_the_paper_decision_compared_with_is_the_mission_files_reference(tmp_path):
    from uav_bringup.report import result_table

    m = load_mission(PAPER)
    assert m.reference == {'source': 'paper, section 5', 'interrupt_point': [215.0, 200.0],
                           'turn_angle_deg': 76.4}
    assert load_mission(ROOT / 'config' / 'mission_fleet4.yaml').reference == {}
    for ref, named in (('{interrupt_point: [1.0]}', 'reference.interrupt_point'),
                       ('{turn_angle_deg: ten}', 'reference.turn_angle_deg'),
                       ('{alpha: 3}', 'reference.alpha')):
        msg, _ = _error(tmp_path, f'reference: {ref}\n' + GOOD)
        assert named in msg, msg
    res = {'outcome': 'goal_reached', 'interrupt_points': [], 'turn_angles_deg': [],
           'min_center_distance_m': 1.0, 'min_clearance_m': 1.0, 'cross_track_rms_m': 0.1,
           'cross_track_max_m': 0.2, 'max_curvature_planned': 0.01,
           'max_curvature_flown': 0.01, 'replan_latency_ms': None, 'real_time_factor': 5.0,
           'sim_time_s': 1.0, 'steps': 50, 'lockstep': {},
           'paper_method': {'interrupt_point': [214.0, 199.0], 'turn_angle_deg': 75.0,
                            'side': 'left', 'paper_interrupt_point': [215.0, 200.0],
                            'paper_turn_angle_deg': 76.4}}
    table = result_table(res)
    assert '(214.0, 199.0)  (paper (215, 200))' in table and '(paper 76.4 deg)' in table
    res['paper_method'].update(paper_interrupt_point=None, paper_turn_angle_deg=None)
    assert '(paper' not in result_table(res)


def test_facts_leave_the_rules_between_parameters_to_the_merged_values(tmp_path):
    # a review's cases: each was refused although the mission is flyable
    facts = ROOT / 'config' / 'paper' / 'facts.yaml'
    paper = ROOT / 'config' / 'paper'

    def fleet(speed, extra_files=None, planner_params=None, facts_file=facts):
        planner = planner_params or f'{paper}/ph_planner.yaml'
        text = f"""
facts: {facts_file}
nodes:
  uav_sim: {{package: uav_sim, executable: uav_sim_node, params: [{paper}/uav_sim.yaml]}}
  ph_planner: {{package: ph_planner, executable: ph_planner_node, params: [{planner}]}}
vehicles:
  - {{name: uav1, start: [0, 0, 0], goal: [600, 0, 0], speed: {speed}}}
  - {{name: uav2, start: [0, 300, 0], goal: [600, 300, 0], speed: {speed}}}
scenario: {{mode: lockstep, timeout: 30.0, fleet_plan: false}}
"""
        for name, body in (extra_files or {}).items():
            (tmp_path / name).write_text(body)
        path = tmp_path / 'fleet.yaml'
        path.write_text(text)
        return load_mission(path, known=None)

    # a vehicle faster than cruise_speed but within the facts' yaw_rate_limit (0.55 <= 0.6)
    m = fleet(55.0)
    assert node_parameters(m, m.node('uav1.ph_planner'))['cruise_speed'] == 55.0
    with pytest.raises(MissionError, match='more than the yaw_rate_limit 0.6'):
        fleet(61.0)                                   # 0.61 rad/s: refused, with its limit
    # facts whose cruise_speed no vehicle flies: the vehicles' 40 m/s is what counts
    slow = tmp_path / 'slow_facts.yaml'
    slow.write_text(facts.read_text().replace('yaw_rate_limit: 0.6', 'yaw_rate_limit: 0.45'))
    fleet(40.0, facts_file=slow)
    # a template params file with a namespaced section per vehicle
    both = '\n'.join(f'/{v}/ph_planner:\n  ros__parameters:\n    g2_replan: true'
                     for v in ('uav1', 'uav2'))
    fleet(40.0, {'ns.yaml': both + '\n'}, planner_params=tmp_path / 'ns.yaml')


def test_a_fact_written_for_a_node_that_does_not_read_it_is_refused(tmp_path):
    text = WITH_TRACKER.replace('params: [tracker.yaml]',
                                'params: [tracker.yaml]\n    parameters: {kappa_max: 0.008}')
    msg, _ = _error(tmp_path, text, {'tracker.yaml': TRACKER_PARAMS})
    assert 'parameter kappa_max = 0.008: not a parameter of backstep_tracker' in msg
