"""
uav-mission end to end over DDS: the paper's mission in lockstep, four node processes.

Each run inherits the session's ROS_DOMAIN_ID (uav-mission honours the environment's), a
random one per test session (tests/conftest.py), so that a concurrent test session on the same
machine is unlikely to share its graph; the missions of one session run one after another.

One session-scoped run is shared by the outcome, replan and clearance tests; a second one, its
output cut by a closed pipe, checks determinism; one flies the paper's own decision; one has a
node SIGKILLed mid-run, one the orchestrator itself.
"""

import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import pytest

from uav_common.procs import SHM_DIR, Child, clean_orphan_shm

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
ATOL_TRAJECTORY = 1e-9      # [m, rad] two lockstep runs (issue 6)
RUN_TIMEOUT_S = 150.0       # [s] wall: generous bound for one mission run


def _run(tmp_path_factory, label, record=False, mission=()):
    run_dir = tmp_path_factory.mktemp(label)
    out = subprocess.run(
        [str(BIN / 'uav-mission'), *mission,
         *(['--record', str(run_dir / 'bag')] if record else ['--no-record']),
         '--log-dir', str(run_dir), '--no-progress', '--lockstep'],
        env=dict(os.environ), capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    path = run_dir / 'result.json'
    assert path.is_file(), out.stdout + out.stderr
    return out, json.loads(path.read_text())


@pytest.fixture(scope='session')
def paper_run(tmp_path_factory):
    """Run the paper mission once, recorded (issue 7's tests use its bag)."""
    return _run(tmp_path_factory, 'paper1', record=True)


def test_paper_mission_reaches_the_goal_without_collision(paper_run):
    out, res = paper_run
    assert res['outcome'] == 'goal_reached', out.stdout[-3000:]
    assert out.returncode == 0
    assert res['exit_code'] == 0
    assert res['lockstep']['lockstep_fallbacks'] == 0
    # uav-mission managed the four lifecycle nodes: all active for the flight, then each
    # deactivated and cleaned up on the way out
    life = res['lifecycle']
    assert life['active_at_start'] is True and len(life['managed']) == 4
    assert life['at_end'] == dict.fromkeys(life['managed'], 'unconfigured')
    # the documented result keys are there
    for key in ('interrupt_points', 'turn_angles_deg', 'paper_method', 'min_center_distance_m',
                'min_clearance_m', 'cross_track_rms_m', 'cross_track_max_m',
                'max_curvature_planned', 'max_curvature_flown', 'replan_latency_ms',
                'real_time_factor'):
        assert key in res


def test_a_replan_happened(paper_run):
    _, res = paper_run
    assert res['interrupt_points'], 'no interrupt point was issued'
    assert res['planned_paths'] >= 2 and res['path_changed']
    assert res['replan_latency_ms'] is not None and res['replan_latency_ms'] >= 0.0
    assert all(a is not None for a in res['turn_angles_deg'])


def test_flown_path_kept_clear_of_the_obstacle(paper_run):
    _, res = paper_run
    assert res['min_clearance_m'] >= 0.0
    # the sim's monitor and the orchestrator's own odometry/feed pairing agree (the sim also
    # interpolates inside a step, so it can only be lower)
    assert res['min_center_distance_m'] <= res['min_center_distance_seen_m'] + 1e-9


@pytest.fixture(scope='session')
def paper_method_run(tmp_path_factory):
    """Fly the paper mission with the paper's own decision (config/mission_paper_method)."""
    mission = Path(__file__).resolve().parents[2] / 'config' / 'mission_paper_method.yaml'
    return _run(tmp_path_factory, 'paper_method', mission=(str(mission),))


def test_paper_method_is_reported_next_to_the_paper(paper_method_run):
    out, res = paper_method_run
    assert res['outcome'] == 'goal_reached', out.stdout[-3000:]
    pm = res['paper_method']
    assert pm['needed'] and pm['side'] == 'anticlockwise'
    assert len(pm['interrupt_point']) == 2 and pm['turn_angle_deg'] > 0.0
    assert pm['paper_interrupt_point'] == [215.0, 200.0]
    # the verified paper decision issues its interrupt at that first detection
    assert res['interrupt_points'] and res['min_clearance_m'] >= 0.0


def test_bands_turns_before_the_paper_method_detects(paper_run, paper_method_run):
    _, bands = paper_run
    _, paper = paper_method_run
    # the default decision sees the conflict as soon as the obstacle is in range and turns,
    # so the printed method's collision course never comes (README, section 5 table)
    assert bands['min_clearance_m'] > paper['min_clearance_m'] > 0.0
    assert not bands['paper_method']['needed']


def _orphans():
    """Fast DDS segments whose lock no live process holds (without removing them)."""
    import fcntl
    out = set()
    for lock in SHM_DIR.glob('fastrtps_*_el'):
        try:
            with open(lock, 'rb') as fh:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                fcntl.flock(fh, fcntl.LOCK_UN)
                out.add(lock.name)
        except OSError:
            continue
    return out


def test_sigkilled_node_is_reported_and_the_rest_stopped(tmp_path):
    before = _orphans()
    run_dir = tmp_path / 'crash'
    orch = Child('uav-mission', [str(BIN / 'uav-mission'), '--no-record', '--log-dir',
                                 str(run_dir), '--no-progress', '--lockstep'],
                 env=dict(os.environ), log_path=tmp_path / 'orchestrator.log')
    try:
        line = orch.wait_for_line(lambda s: 'started backstep_tracker (pid' in s, 60.0)
        assert line, orch.output()
        pid = int(re.search(r'\(pid (\d+)\)', line).group(1))
        pids = [int(m) for m in re.findall(r'started \w+ \(pid (\d+)\)', orch.output())]
        assert orch.wait_for_line(lambda s: '[uav_sim]' in s and 'starting the clock' in s,
                                  60.0), orch.output()
        os.kill(pid, signal.SIGKILL)
        report = orch.wait_for_line(lambda s: 'node backstep_tracker died' in s, 30.0)
        assert report, orch.output()          # named (a generous deadline, not a timing)
        assert orch.proc.wait(timeout=60.0) == 4, orch.output()
    finally:
        code = orch.stop()
    assert code == 4
    res = json.loads((run_dir / 'result.json').read_text())
    assert res['outcome'] == 'node_failed'
    assert res['failed_node']['name'] == 'backstep_tracker'
    assert res['failed_node']['exit_code'] == -signal.SIGKILL
    for p in pids:   # every other node is gone
        assert not Path(f'/proc/{p}').exists() or 'zombie' in Path(
            f'/proc/{p}/status').read_text()
    assert not (_orphans() - before)



def _bag_bytes(bag):
    return sum(f.stat().st_size for f in bag.glob('*.mcap'))


def test_a_killed_recorder_fails_the_mission_and_its_bag_is_reindexed(tmp_path):
    """Issue 14: the recorder is supervised; the bag of a killed recorder still opens."""
    import numpy as np
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from uav_bringup.bag_info import summarize

    before = _orphans()
    run_dir, bag = tmp_path / 'run', tmp_path / 'bag'
    orch = Child('uav-mission', [str(BIN / 'uav-mission'), '--record', str(bag), '--log-dir',
                                 str(run_dir), '--no-progress', '--lockstep'],
                 env=dict(os.environ), log_path=tmp_path / 'orchestrator.log')
    try:
        line = orch.wait_for_line(lambda s: 'started uav_bag (pid' in s, 60.0)
        assert line, orch.output()
        pid = int(re.search(r'\(pid (\d+)\)', line).group(1))
        assert orch.wait_for_line(lambda s: 'starting the clock' in s, 60.0), orch.output()
        # kill it mid-flight: the flight is ~1.3 MB of bag, the start-up ~50 kB (flushed each 1 s)
        deadline = time.monotonic() + 60.0
        while _bag_bytes(bag) < 200_000 and time.monotonic() < deadline \
                and orch.poll() is None:
            time.sleep(0.05)
        assert _bag_bytes(bag) >= 200_000, orch.output()
        os.kill(pid, signal.SIGKILL)
        assert orch.proc.wait(timeout=60.0) == 4, orch.output()
    finally:
        code = orch.stop()
    assert code == 4
    res = json.loads((run_dir / 'result.json').read_text())
    assert res['outcome'] == 'node_failed', res['reason']
    assert res['failed_node']['name'] == 'uav_bag'
    assert res['failed_node']['exit_code'] == -signal.SIGKILL
    assert 'node uav_bag died' in orch.output()
    assert res['bag'] == str(bag)
    repair = res['bag_repair']
    assert repair['reindexed'] is True and repair['messages'] > 0, repair
    # the bag opens without any help, and holds what the repair says
    assert (bag / 'metadata.yaml').is_file()
    assert summarize(bag).message_count == repair['messages']
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == '/uav/odom']
        stamps = [(m.header.stamp.sec, m.header.stamp.nanosec)
                  for m in (store.deserialize_cdr(raw, c.msgtype)
                            for c, _, raw in reader.messages(connections=conns))]
    # the flight up to the last flush before the kill: steps 0, 1, ... n-1, none missing
    assert len(stamps) > 10, len(stamps)
    t = np.array([sec + 1e-9 * nsec for sec, nsec in stamps])
    assert t[0] == 0.0 and np.max(np.abs(np.diff(t) - 0.02)) < 1e-6, t[:5]
    assert not (_orphans() - before)



def _paper_mission_with(tmp_path, **node_keys):
    """Write the paper mission file with extra keys per node (params files absolute)."""
    import yaml

    root = Path(__file__).resolve().parents[2] / 'config'
    doc = yaml.safe_load((root / 'mission_paper.yaml').read_text())
    doc['facts'] = str(root / doc['facts'])
    for name, node in doc['nodes'].items():
        node['params'] = [str(root / f) for f in node.get('params', [])]
        node.update(node_keys.get(name, {}))
    path = tmp_path / 'mission.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def test_a_refused_configure_ends_the_mission_with_the_nodes_reason(tmp_path):
    """Issue 14: uav-mission is the lifecycle manager; a refused transition is reported."""
    mission = _paper_mission_with(
        tmp_path, ph_planner={'args': ['--ros-args', '-p', 'kapa_max:=0.01']})
    run_dir = tmp_path / 'run'
    out = subprocess.run([str(BIN / 'uav-mission'), str(mission), '--no-record',
                          '--log-dir', str(run_dir), '--no-progress', '--lockstep'],
                         env=dict(os.environ), capture_output=True, text=True,
                         timeout=RUN_TIMEOUT_S)
    res = json.loads((run_dir / 'result.json').read_text())
    assert out.returncode == 4 and res['outcome'] == 'node_failed', out.stdout[-3000:]
    fail = res['failed_node']
    assert fail['node'] == '/ph_planner' and fail['transition'] == 'configure'
    assert 'unknown parameter(s) kapa_max' in fail['reason']
    assert 'refused the lifecycle transition configure: unknown parameter(s) kapa_max' \
        in out.stdout
    # the others were configured and are cleaned up on the way out; nothing was activated
    assert res['lifecycle']['active_at_start'] is False
    assert set(res['lifecycle']['at_end'].values()) == {'unconfigured'}


def test_a_respawned_simulator_resumes_the_clock_and_the_mission_reaches_the_goal(
        tmp_path, probe):
    """Issue 14: a simulator killed mid-flight comes back where it was; the clock goes on."""
    from nav_msgs.msg import Odometry
    import numpy as np

    from uav_common import topics
    from uav_common.qos_ros import STATE_QOS

    mission = _paper_mission_with(tmp_path, uav_sim={'respawn': True, 'respawn_max': 1})
    heard = []
    probe.node.create_subscription(
        Odometry, topics.ODOM,
        lambda m: heard.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), STATE_QOS)
    run_dir = tmp_path / 'run'
    orch = Child('uav-mission', [str(BIN / 'uav-mission'), str(mission), '--no-record',
                                 '--log-dir', str(run_dir), '--no-progress', '--lockstep'],
                 env=dict(os.environ), log_path=tmp_path / 'orchestrator.log')
    try:
        line = orch.wait_for_line(lambda s: 'started uav_sim (pid' in s, 60.0)
        assert line, orch.output()
        pid = int(re.search(r'\(pid (\d+)\)', line).group(1))
        # mid-flight, before the obstacle is detected (about t = 5 s)
        assert probe.spin_until(lambda: len(heard) >= 100, 90.0), orch.output()
        os.kill(pid, signal.SIGKILL)
        assert orch.wait_for_line(lambda s: 'uav_sim resumes at step' in s, 30.0), \
            orch.output()
        assert probe.spin_until(lambda: orch.poll() is not None, RUN_TIMEOUT_S), orch.output()
    finally:
        code = orch.stop()
    res = json.loads((run_dir / 'result.json').read_text())
    assert code == 0 and res['outcome'] == 'goal_reached', (res['reason'], orch.output())
    assert res['respawns'] == {'uav_sim': 1}
    step = int(re.search(r'uav_sim resumes at step (\d+)', orch.output()).group(1))
    # mid-flight: after the last step the orchestrator heard, which can be a step or two
    # before the last the probe heard (a dead writer's last samples may not reach it)
    assert step >= 50, step
    # the clock went on: every stamp after the respawn is later than every one before it
    times = [row[0] for row in res['trajectory']]
    assert np.all(np.diff(times) > 0), 'the clock went back'
    assert any(abs(t - 0.02 * step) < 1e-9 for t in times)       # it resumed there


def test_a_respawned_composed_process_resumes_and_plans_anew_from_where_it_is(tmp_path, probe):
    """
    Issue 14: respawn beyond per_node: every node in one process (``single``).

    SIGKILLed mid-flight, the process comes back: the simulator at the step after the last one
    heard, the planner with a new plan from the odometry (the path died with the tracker), and
    the mission still avoids the obstacle and reaches the goal. (``per_vehicle`` respawns its
    vehicle process by the same rule; checked by hand, not here: the suite's time.)
    The probe takes part in the lockstep (one more acknowledgement topic the simulator waits
    for) and kills on step 100 before it acknowledges it, so the kill lands mid-flight however
    fast the machine runs the mission.
    """
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Header

    from uav_common import topics
    from uav_common.qos_ros import STATE_QOS

    keys = {'respawn': True, 'respawn_max': 1}
    mission = _paper_mission_with(
        tmp_path, ph_planner=keys, vo_avoider=keys, backstep_tracker=keys,
        uav_sim={**keys, 'parameters': {'lockstep_wait_topics': [
            'tracker/step', 'vo_avoider/step', 'probe/step']}})
    acks = probe.node.create_publisher(Header, 'probe/step', STATE_QOS)
    heard, victim = [], {}

    def on_odom(msg):
        heard.append(msg)
        if len(heard) == 100 and 'pid' in victim:
            os.kill(victim['pid'], signal.SIGKILL)
            victim['killed'] = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        acks.publish(Header(stamp=msg.header.stamp, frame_id=topics.STEP_FRAME))

    probe.node.create_subscription(Odometry, topics.ODOM, on_odom, STATE_QOS)
    run_dir = tmp_path / 'run'
    orch = Child('uav-mission', [str(BIN / 'uav-mission'), str(mission), '--no-record',
                                 '--log-dir', str(run_dir), '--no-progress', '--lockstep',
                                 '--process', 'single'],
                 env=dict(os.environ), log_path=tmp_path / 'orchestrator.log')
    try:
        line = orch.wait_for_line(lambda s: 'started container (' in s, 60.0)
        assert line, orch.output()
        victim['pid'] = int(re.search(r'\(pid (\d+)\)', line).group(1))
        assert probe.spin_until(lambda: 'killed' in victim or orch.poll() is not None, 120.0), \
            orch.output()
        assert 'killed' in victim, orch.output()
        assert probe.spin_until(
            lambda: 'ph_planner resumes with a new plan' in orch.output() or
            orch.poll() is not None, 60.0), orch.output()
        assert probe.spin_until(lambda: orch.poll() is not None, RUN_TIMEOUT_S), orch.output()
    finally:
        code = orch.stop()
    res = json.loads((run_dir / 'result.json').read_text())
    assert 'ph_planner resumes with a new plan' in orch.output(), orch.output()
    assert code == 0 and res['outcome'] == 'goal_reached', (res['reason'], orch.output())
    assert res['respawns'] == {'container': 1}, res['respawns']
    # at the step after the last one the orchestrator heard: 100, or a step or two earlier
    # when the dead simulator's last samples did not reach it
    step = int(re.search(r'uav_sim resumes at step (\d+)', orch.output()).group(1))
    assert 97 <= step <= 100, step
    assert res['min_clearance_m'] > 0.0
    # the first plan, the plan from where the vehicle was at the respawn, and the avoidance
    assert res['planned_paths'] >= 3, res['planned_paths']
    assert abs(victim['killed'] - 0.02 * 99) < 1e-6


# ---- the mission's bag (issue 7) ------------------------------------------------------------

def _bag(paper_run):
    _, res = paper_run
    bag = Path(res['run_dir']) / 'bag'
    assert (bag / 'metadata.yaml').is_file(), f'no finalized bag in {bag}'
    return bag


def test_mission_bag_opens_in_rosbags_and_mcap_and_every_message_decodes(paper_run):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    bag = _bag(paper_run)
    store = get_typestore(Stores.ROS2_JAZZY)
    counts = {}
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            store.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    for topic in ('/uav/odom', '/obstacles', '/planned_path', '/planned_path/ph',
                  '/interrupt_point', '/tracker/errors', '/uav/cmd'):
        assert counts.get(topic, 0) > 0, (topic, counts)
    assert counts['/planned_path'] >= 2      # the latched first plan and the replan
    decoded = 0
    with open(next(bag.glob('*.mcap')), 'rb') as fh:
        for _, _, _, msg in make_reader(fh, decoder_factories=[DecoderFactory()]) \
                .iter_decoded_messages():
            decoded += 1
            assert msg is not None
    assert decoded == sum(counts.values())
    # every odometry message the simulator stepped is in the bag (reliable, loopback)
    _, res = paper_run
    assert counts['/uav/odom'] == res['steps']
    assert res['bag_repair'] is None         # the recorder finished its bag itself
    assert res['bag_lost'] == {}             # and the mission's own count agrees


def test_plot_of_the_mission_bag_draws_what_the_bag_holds(paper_run, tmp_path):
    import numpy as np
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from uav_bringup.bag_plot import FIGURE_NAMES, figure_data, load_mission

    bag = _bag(paper_run)
    run = subprocess.run([str(BIN / 'uav-bag'), 'plot', str(bag), '-o', str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    for name in FIGURE_NAMES:
        png = tmp_path / f'{name}.png'
        assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 10_000
    # the flown path of figure 3 is the bag's odometry, decoded independently here
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == '/uav/odom']
        xy = [(m.pose.pose.position.x, m.pose.pose.position.y)
              for m in (store.deserialize_cdr(raw, c.msgtype)
                        for c, _, raw in reader.messages(connections=conns))]
    data = figure_data(load_mission(bag))
    np.testing.assert_array_equal(data['fig3_planning']['flown'], np.array(xy))
    _, res = paper_run
    np.testing.assert_allclose(data['fig3_planning']['interrupt'], res['interrupt_points'][0],
                               rtol=0, atol=1e-9)
    # metrics.json: the result's flight figures again, from the bag alone (the same
    # FlightMetrics fed the same samples: equal to the last bit when the bag misses nothing)
    import json
    metrics = json.loads((tmp_path / 'metrics.json').read_text())
    assert metrics['outcome'] == res['outcome'] == 'goal_reached'
    for key in ('cross_track_rms_m', 'cross_track_max_m', 'max_command_step', 'flown_length_m',
                'nominal_length_m', 'overhead'):
        assert metrics[key] == res[key], key
    assert 0.0 < res['overhead'] < 0.5


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:                                # a zombie is dead too
        return Path(f'/proc/{pid}/stat').read_text().split()[2] != 'Z'
    except OSError:
        return False


def _wait_for(predicate, timeout):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _wait_gone(pids, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not any(_alive(p) for p in pids):
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize('how', ['SIGKILL', 'SIGSTOP'])
def test_no_node_outlives_a_killed_or_frozen_orchestrator(tmp_path, how):
    """
    SIGKILL: the kernel signals every node (parent-death signal), all gone whatever the load.

    SIGSTOP (issue 14's bond): a stopped orchestrator is alive, so no parent-death signal
    comes; its nodes stop hearing its heartbeat and end themselves after
    ``heartbeat_timeout`` (2 s here), each saying why in its own rcl log file (the frozen
    orchestrator reads no pipe).
    """
    import yaml

    before = _orphans()
    mission = _paper_mission_with(tmp_path)
    doc = yaml.safe_load(mission.read_text())
    doc['scenario']['heartbeat_timeout'] = 2.0 if how == 'SIGSTOP' else 0.0
    mission.write_text(yaml.safe_dump(doc))
    # real time: the flight lasts its 14 s, so the signal lands while the nodes fly
    orch = Child('uav-mission', [str(BIN / 'uav-mission'), str(mission), '--no-record',
                                 '--log-dir', str(tmp_path / 'run'), '--no-progress',
                                 '--realtime'],
                 env=dict(os.environ), log_path=tmp_path / 'orchestrator.log')
    pids = []
    try:
        assert orch.wait_for_line(lambda s: 'starting the clock' in s, 60.0), orch.output()
        pids = [int(m) for m in re.findall(r'started \w+ \(pid (\d+)\)', orch.output())]
        assert len(pids) == 4 and all(_alive(p) for p in pids)
        if how == 'SIGSTOP':    # every node is bonded (its first heartbeat can come late)
            assert _wait_for(lambda: orch.output().count('bond: first heartbeat') >= 4, 60.0), \
                orch.output()
        os.kill(orch.pid, getattr(signal, how))
        assert _wait_gone(pids, 40.0), [p for p in pids if _alive(p)]
    finally:
        for p in pids:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
        os.kill(orch.pid, signal.SIGKILL)
        orch.stop()
        clean_orphan_shm()
    if how == 'SIGSTOP':
        logs = ''.join(f.read_text() for f in (tmp_path / 'run' / 'ros_log').glob('*.log'))
        assert logs.count('no heartbeat of the lifecycle manager') == 4, logs[-3000:]
    assert _orphans() <= before


def test_a_closed_output_pipe_is_no_error_and_lockstep_repeats_composed(paper_run, tmp_path):
    """
    A second run of the paper mission, composed in one process, its output cut by ``head -1``.

    It flies the same trajectory as the run with one process per node: lockstep makes the
    result independent of the process layout (and of a closed terminal).
    """
    before = _orphans()
    cmd = (f'set -o pipefail; "{BIN / "uav-mission"}" --no-record --log-dir "{tmp_path}/run" '
           f'--no-progress --lockstep --compose | head -1')
    run = subprocess.run(['bash', '-c', cmd], env=dict(os.environ), capture_output=True,
                         text=True, timeout=RUN_TIMEOUT_S)
    res = json.loads((tmp_path / 'run' / 'result.json').read_text())
    assert run.returncode == 0 and res['outcome'] == 'goal_reached', run.stderr[-2000:]
    assert 'Traceback' not in run.stderr and 'BrokenPipe' not in run.stderr
    assert res['process'] == 'single'
    assert res['processes'] == {'container': ['uav_sim', 'ph_planner', 'vo_avoider',
                                              'backstep_tracker']}
    pids = list(res['pids'].values())
    assert len(pids) == 1 and _wait_gone(pids, 30.0), [p for p in pids if _alive(p)]
    clean_orphan_shm()
    assert _orphans() <= before
    # two lockstep runs of one mission fly the same trajectory (determinism)
    _, first = paper_run
    a, b = first['trajectory'], res['trajectory']
    assert len(a) == len(b) == first['steps'] and len(a) > 100
    worst = max(abs(u - v) for ra, rb in zip(a, b, strict=True) for u, v in zip(ra, rb,
                                                                                strict=True))
    assert worst <= ATOL_TRAJECTORY, worst
    assert first['outcome'] == res['outcome']


#: A stranger's message on every lockstep topic (issue 14): topic, type, YAML fields.
STRAYS = (('planned_path', 'nav_msgs/msg/Path', '{}', 'transient_local'),
          ('uav/odom', 'nav_msgs/msg/Odometry', '{}', None),
          ('uav/cmd', 'geometry_msgs/msg/TwistStamped', '{}', None),
          ('tracker/step', 'std_msgs/msg/Header', '{}', 'transient_local'),
          ('vo_avoider/step', 'std_msgs/msg/Header', '{}', None))


def test_strangers_on_every_lockstep_topic_change_nothing(paper_run, tmp_path,
                                                        tmp_path_factory):
    """
    The paper mission with a stray publisher on each lockstep topic flies the same trajectory.

    The strays publish empty messages at 10 Hz for the whole run (the issue's reproduction:
    ``uav-topic pub planned_path nav_msgs/msg/Path '{}' --qos-durability transient_local``
    used to cost a lockstep fallback at each interrupt). They are refused (no frame, no
    poses, no matching stamp) and counted; no fallback, the same odometry as ``paper_run``.
    """
    strays = []
    try:
        for topic, kind, fields, durability in STRAYS:
            argv = [str(BIN / 'uav-topic'), 'pub', topic, kind, fields, '-r', '10']
            if durability:
                argv += ['--qos-durability', durability]
            strays.append(Child(f'stray {topic}', argv, env=dict(os.environ),
                                log_path=tmp_path / f'stray_{topic.replace("/", "_")}.log'))
        for child in strays:
            assert child.wait_for_line(lambda s: 'publishing #2' in s, 60.0), child.output()
        out, res = _run(tmp_path_factory, 'strays')
    finally:
        for child in strays:
            child.stop()
    assert res['outcome'] == 'goal_reached', out.stdout[-2000:]
    assert res['lockstep']['lockstep_fallbacks'] == 0, res['lockstep']
    assert res['ignored_planned_paths'] > 0 and res['ignored_odometry'] > 0
    _, first = paper_run
    a, b = first['trajectory'], res['trajectory']
    assert len(a) == len(b) == first['steps']
    worst = max(abs(u - v) for ra, rb in zip(a, b, strict=True) for u, v in zip(ra, rb,
                                                                                strict=True))
    assert worst <= ATOL_TRAJECTORY, worst
    logs = Path(res['run_dir']) / 'logs'
    assert 'planned_path ignored' in (logs / 'backstep_tracker.log').read_text()
    assert 'odometry ignored' in (logs / 'vo_avoider.log').read_text()


def test_sigterm_while_a_large_message_is_taken_gives_a_clean_result(tmp_path, probe):
    """
    Issue 14: SIGTERM at any moment, here while the orchestrator takes a 100k-pose path.

    The signal used to raise inside rclpy's conversion of the message ("Unable to convert call
    argument", exit 1, no result JSON; reproduced with 300k-pose paths); it now only sets a
    flag that the main loop reads between callbacks. The signal goes right after the first
    path is published, so it lands while the readers (the orchestrator, the tracker) convert
    it, and two more follow during the shutdown.
    """
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg

    from uav_common import topics
    from uav_common.qos_ros import LATCHED_QOS

    big = PathMsg()
    big.header.frame_id = 'map'
    pose = PoseStamped()
    pose.header.frame_id = 'map'
    big.poses = [pose] * 100_000
    pub = probe.node.create_publisher(PathMsg, topics.PLANNED_PATH, LATCHED_QOS)
    run_dir = tmp_path / 'run'
    # real time (14 s of flight): the signal comes mid-flight, whatever the machine's speed
    orch = Child('uav-mission', [str(BIN / 'uav-mission'), '--no-record', '--log-dir',
                                 str(run_dir), '--no-progress', '--realtime'],
                 env=dict(os.environ), log_path=tmp_path / 'orchestrator.log')
    pids = []
    try:
        assert orch.wait_for_line(lambda s: 'starting the clock' in s, 90.0), orch.output()
        pids = [int(p) for p in re.findall(r'started \w+ \(pid (\d+)\)', orch.output())]
        pub.publish(big)                    # a large message on its way to the watcher
        assert orch.poll() is None, 'the mission ended before the signal'
        orch.proc.send_signal(signal.SIGTERM)
        for _ in range(2):                  # and more while the mission stops
            pub.publish(big)
        assert probe.spin_until(lambda: orch.poll() is not None, 120.0), orch.output()
    finally:
        code = orch.stop()
    out = orch.output()
    assert code == 130, out[-3000:]
    assert 'Traceback' not in out and 'RuntimeError' not in out, out[-3000:]
    res = json.loads((run_dir / 'result.json').read_text())
    assert res['outcome'] == 'interrupted' and res['reason'] == 'SIGTERM', res['reason']
    assert _wait_gone(pids, 30.0), [p for p in pids if _alive(p)]
