"""
A fleet over DDS: two UAVs whose straight paths cross, in lockstep (uav-mission).

Each UAV has its planner, avoider and tracker under its own namespace; one simulator for both.

The fleet plan separates them (constraint 2); the test checks that each vehicle flew its own
path to its own goal and that the separation the simulator reports is the one an independent
computation finds in the recorded trajectories.
"""

import json
import math
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[2]
RUN_TIMEOUT_S = 200.0       # [s] wall: generous bound for one run of seven processes
GOAL_TOLERANCE = 10.0       # [m] uav_sim goal_tolerance of config/paper/uav_sim.yaml
R_S = 5.0
VEHICLES = {'uav1': ((250.0, 0.0, math.pi), (-250.0, 0.0, math.pi)),
            'uav2': ((0.0, 250.0, -math.pi / 2), (0.0, -250.0, -math.pi / 2))}


def _write_mission(d, vehicles, scenario=''):
    paper = ROOT / 'config' / 'paper'
    rows = '\n'.join(f'  - {{name: {n}, start: {list(s)}, goal: {list(g)}, speed: 40.0}}'
                     for n, (s, g) in vehicles.items())
    (d / 'fleet2.yaml').write_text(f"""
name: fleet2_cross
facts: {paper}/facts.yaml
nodes:
  uav_sim: {{package: uav_sim, executable: uav_sim_node, params: [{paper}/uav_sim.yaml]}}
  ph_planner: {{package: ph_planner, executable: ph_planner_node,
               params: [{paper}/ph_planner.yaml]}}
  vo_avoider: {{package: vo_avoider, executable: vo_avoider_node,
               params: [{paper}/vo_avoider.yaml], parameters: {{detection_range: 400.0}}}}
  backstep_tracker: {{package: backstep_tracker, executable: backstep_tracker_node,
                     params: [{paper}/backstep_tracker.yaml]}}
vehicles:
{rows}
scenario: {{mode: lockstep, timeout: 30.0, startup_timeout: 120.0, seed: 0,
           obstacles: {{x: [], y: [], vx: [], vy: [], radius: []}}{scenario}}}
""")


#: [s] wall time the recorded run's recorder is stopped (SIGSTOP) once the clock starts: the
#: flight goes on in lockstep without it, and the bag must still hold every step (the writers'
#: history, topics.WRITER_DEPTH, and uav-mission's wait for the recorder's counts before it
#: stops the nodes; with a history of 200 a 1.5 s stop lost 244 odometry messages per vehicle)
RECORDER_STALL_S = 1.5


@pytest.fixture(scope='session')
def fleet_run(tmp_path_factory):
    d = tmp_path_factory.mktemp('fleet2')
    _write_mission(d, VEHICLES)
    return _run(d, 'per_node', record=True, stall_recorder=RECORDER_STALL_S)


def _run(d, process, record=False, stall_recorder=0.0):
    argv = [str(BIN / 'uav-mission'), str(d / 'fleet2.yaml'),
            *(['--record', str(d / 'bag')] if record else ['--no-record']),
            '--log-dir', str(d / process), '--no-progress', '--process', process]
    proc = subprocess.Popen(argv, env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    lines, recorder, stalled = [], None, False
    timer = threading.Timer(RUN_TIMEOUT_S, proc.kill)
    timer.start()
    try:
        for line in proc.stdout:
            lines.append(line)
            found = re.search(r'started uav_bag \(pid (\d+)\)', line)
            if found:
                recorder = int(found[1])
            if stall_recorder and recorder and not stalled and 'starting the clock' in line:
                stalled = True
                os.kill(recorder, signal.SIGSTOP)
                try:
                    time.sleep(stall_recorder)
                finally:
                    os.kill(recorder, signal.SIGCONT)
        proc.wait()
    finally:
        timer.cancel()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    out = subprocess.CompletedProcess(argv, proc.returncode, ''.join(lines), '')
    path = d / process / 'result.json'
    assert path.is_file(), out.stdout[-6000:]
    assert not stall_recorder or stalled, 'the recorder was never stopped: ' + out.stdout[-3000:]
    return out, json.loads(path.read_text())


def test_every_vehicle_reaches_its_own_goal(fleet_run):
    out, res = fleet_run
    assert res['outcome'] == 'goal_reached' and out.returncode == 0, out.stdout[-3000:]
    assert set(res['vehicles']) == set(VEHICLES)
    for name, (_start, goal) in VEHICLES.items():
        v = res['vehicles'][name]
        assert v['outcome'] == 'goal_reached'
        x, y = v['trajectory'][-1][1:3]
        # 40 m/s x 0.02 s past the tolerance circle at most
        assert math.hypot(x - goal[0], y - goal[1]) <= GOAL_TOLERANCE + 0.8 + 1e-6
        # each tracker followed its own planner's path (the other's is > 100 m away)
        assert v['cross_track_rms_m'] is not None and v['cross_track_rms_m'] < 0.5


def test_the_reported_separation_is_the_one_the_trajectories_show(fleet_run):
    _out, res = fleet_run
    tracks = {n: {round(r[0] * 1e3): r[1:3] for r in v['trajectory']}
              for n, v in res['vehicles'].items()}
    common = sorted(set(tracks['uav1']) & set(tracks['uav2']))
    assert len(common) > 100
    a = np.array([tracks['uav1'][k] for k in common])
    b = np.array([tracks['uav2'][k] for k in common])
    sampled = float(np.min(np.hypot(*(a - b).T))) - 2 * R_S
    assert res['min_pair_separation_m'] >= 0.0
    # the monitor's minimum is over the linear interpolation between samples: never above the
    # sampled one, and below it by at most what 20 ms of closing at <= 80 m/s can hide
    assert res['min_pair_separation_m'] <= sampled + 1e-9
    assert res['min_pair_separation_m'] >= sampled - 0.1
    assert res['closest_pair'] == ['uav1', 'uav2']


def test_one_process_per_vehicle_flies_the_same_odometry(fleet_run, tmp_path):
    """The simulator alone and each vehicle's three nodes in one process: identical odometry."""
    _out, first = fleet_run
    (tmp_path / 'fleet2.yaml').write_text(Path(first['mission']).read_text())
    out, res = _run(tmp_path, 'per_vehicle')
    assert res['outcome'] == 'goal_reached', out.stdout[-3000:]
    assert set(res['processes']) == {'uav_sim', 'uav1', 'uav2'}
    assert res['processes']['uav1'] == ['uav1.ph_planner', 'uav1.vo_avoider',
                                        'uav1.backstep_tracker']
    for name in VEHICLES:
        a = np.array(first['vehicles'][name]['trajectory'])
        b = np.array(res['vehicles'][name]['trajectory'])
        assert a.shape == b.shape and len(a) > 100
        apart = np.flatnonzero(np.max(np.abs(a - b), axis=1) > 1e-9)
        assert apart.size == 0, (f'{name} parts at t = {a[apart[0], 0]:.2f} s; lockstep '
                                 f"{first['lockstep']} vs {res['lockstep']}")
    assert res['min_pair_separation_m'] == first['min_pair_separation_m']


def test_the_fleet_bag_plots_every_vehicle_and_the_separation(fleet_run, tmp_path):
    from uav_bringup.bag_plot import (
        FIGURE_NAMES,
        FLEET_FIGURES,
        fleet_namespaces,
        load_mission,
        plot_bag,
    )

    _out, res = fleet_run
    bag = res['bag']
    assert fleet_namespaces(bag) == ['/uav1', '/uav2']
    files, data = plot_bag(bag, tmp_path / 'fig', safety_radius=R_S)
    for name in FLEET_FIGURES:
        assert files[name].stat().st_size > 10_000
    for v in VEHICLES:
        for name in FIGURE_NAMES:
            assert files[f'{v}/{name}'].is_file()
        # each vehicle's figures show its own track: the bag's odometry is the result's
        flown = data[v]['fig3_planning']['flown']
        want = np.array(res['vehicles'][v]['trajectory'])[:, 1:3]
        stamps = load_mission(bag, f'/{v}').odom[:, 0]
        missing = sorted(set(np.round(np.array(res['vehicles'][v]['trajectory'])[:, 0], 3))
                         - set(np.round(stamps, 3)))
        assert flown.shape == want.shape and np.allclose(flown, want, atol=1e-9), (
            f'{v}: the bag has {len(flown)} of {len(want)} odometry steps; missing stamps '
            f'{missing[:5]} ... {missing[-5:]} ({len(missing)}); bag_lost {res["bag_lost"]}')
    assert res['bag_lost'] == {}, res['bag_lost']
    # each vehicle's flight figures from the bag alone equal the result's (one FlightMetrics)
    for v in VEHICLES:
        for key in ('cross_track_rms_m', 'max_command_step', 'flown_length_m', 'overhead'):
            assert data['metrics'][v][key] == res['vehicles'][v][key], (v, key)
    fleet = data['fleet']['fleet_tracks']
    assert fleet['closest_pair'] == ('uav1', 'uav2')
    # sampled at the steps: at or above the monitor's interpolated minimum, within 0.1 m
    assert res['min_pair_separation_m'] - 1e-9 <= fleet['min_separation']
    assert fleet['min_separation'] <= res['min_pair_separation_m'] + 0.1
    assert set(fleet['circles']) == set(VEHICLES)


def test_a_crossing_pair_without_a_fleet_plan_gives_way_to_the_right(tmp_path):
    """
    The mirror-symmetric crossing: each avoider sees the other vehicle as traffic.

    Without a convention both turn towards the other's tail and collide (measured before the
    traffic rule); with ``traffic_rule: right`` (the default) both turn right and the circles
    stay apart.
    """
    crossing = {'uav1': ((-300.0, 0.0, 0.0), (300.0, 0.0, 0.0)),
                'uav2': ((0.0, -300.0, math.pi / 2), (0.0, 300.0, math.pi / 2))}
    _write_mission(tmp_path, crossing, ', fleet_plan: false, traffic: true')
    out, res = _run(tmp_path, 'single')
    assert res['outcome'] == 'goal_reached', out.stdout[-3000:]
    assert res['min_pair_separation_m'] >= 0.0
    first = {}
    for name, angle in zip(res['interrupt_vehicles'], res['turn_angles_deg'], strict=True):
        first.setdefault(name, angle)
    assert set(first) == set(crossing)                # both avoided, ...
    assert all(a is not None and a < 0.0 for a in first.values()), first   # ... to the right
    # intent over DDS: each avoider held the other's replans, and the simulator waited for
    # that before the step after each interrupt (one ack per interrupt of the other vehicle)
    lock = res['lockstep']
    assert lock['interrupt_steps'] >= 2
    assert lock['intent_acks'] + lock['lockstep_fallbacks'] >= lock['interrupt_steps'] > 0
    assert lock['intent_acks'] >= 1, lock
    # ... and predicted the other vehicle along that path on some of its steps
    last = res['avoider_status_last']
    assert int(last['intent_steps']) > 0, last
