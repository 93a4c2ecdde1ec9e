"""
Chaos suite (issue 14): kill one process of a running lockstep mission at a seeded step.

Each seeded run flies the paper mission, recorded, and SIGKILLs one of its processes (the four
nodes in turn, and the recorder) once a probe has heard a seeded number of odometry messages.
With ``respawn`` (even seeds; never for the recorder, which is not respawned) the mission must
reach the goal as it does untouched; without, it must end with exit 4 naming the process.
After every run: no process of the run alive, no new /dev/shm entry that no live process uses
(the issue's "no new /dev/shm entry"; the test's own probe holds its segments), no Fast DDS
segment left in /dev/shm whose owner is dead, and the bag opens.

``UAV_CHAOS_RUNS=N`` runs seeds 0 .. N-1; ``UAV_CHAOS_RUNS=20 .venv/bin/python -m pytest
tests/chaos`` runs the issue's twenty. The default suite, close to its 10-minute budget, runs
seeds 1 and 2 (about 28 s): the tracker killed without respawn (a named failure) and the
avoider respawned; the simulator's respawn (seed 0) has its own test in
tests/ros/test_mission_e2e.py.
"""

import json
import os
from pathlib import Path
import random
import re
import signal
import sys
import time

import pytest
import yaml

from uav_common.procs import Child, clean_orphan_shm

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
CONFIG = Path(__file__).resolve().parents[2] / 'config'
SEEDS = range(int(os.environ['UAV_CHAOS_RUNS'])) if os.environ.get('UAV_CHAOS_RUNS') \
    else (1, 2)
VICTIMS = ('uav_sim', 'backstep_tracker', 'vo_avoider', 'ph_planner', 'uav_bag')
STEPS = 703                  # steps of the paper mission untouched (its result JSON)
RUN_TIMEOUT_S = 240.0        # [s] wall: generous bound for one run with a respawn


def _plan(seed):
    """(victim, kill after this many odometry messages, respawn) of one seeded run."""
    rng = random.Random(seed)
    victim = VICTIMS[seed % len(VICTIMS)]
    respawn = seed % 2 == 0 and victim != 'uav_bag'
    return victim, rng.randint(20, STEPS - 150), respawn


def _mission(tmp_path, victim, respawn):
    doc = yaml.safe_load((CONFIG / 'mission_paper.yaml').read_text())
    doc['facts'] = str(CONFIG / doc['facts'])
    for name, node in doc['nodes'].items():
        node['params'] = [str(CONFIG / f) for f in node.get('params', [])]
        if name == victim and respawn:
            node.update(respawn=True, respawn_max=1)
    path = tmp_path / 'mission.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:                                # a zombie is dead too
        return Path(f'/proc/{pid}/stat').read_text().split()[2] != 'Z'
    except OSError:
        return False


def _held(lock):
    """Whether a live process holds the Fast DDS lock file ``lock`` (its segment is in use)."""
    import fcntl
    try:
        with open(lock, 'rb') as fh:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            fcntl.flock(fh, fcntl.LOCK_UN)
            return False
    except OSError:
        return True


def _new_entries(before):
    """
    Entries of /dev/shm that are new since ``before`` and that no live process uses.

    A Fast DDS entry is in use when a live process holds its segment's lock file (``X_el`` for
    ``X``; a port's semaphore ``sem.X_mutex`` belongs to ``X``) or maps it (a sender keeps a
    port segment of a reader that is gone until it closes); the test's own probe does both.
    """
    from uav_common.procs import _mapped_shm_files

    mapped = _mapped_shm_files()
    out = []
    for name in sorted(set(os.listdir('/dev/shm')) - before):
        base = name[4:-6] if name.startswith('sem.') and name.endswith('_mutex') else \
            name[:-3] if name.endswith('_el') else name
        lock = Path('/dev/shm') / f'{base}_el'
        if name not in mapped and not (lock.exists() and _held(lock)):
            out.append(name)
    return out


def _dead_owner_segments():
    """Fast DDS segments in /dev/shm whose lock no live process holds (not removed here)."""
    return {lock.name for lock in Path('/dev/shm').glob('fastrtps_*_el') if not _held(lock)}


@pytest.mark.parametrize('seed', SEEDS)
def test_a_killed_process_is_resumed_or_named(seed, tmp_path, probe):
    from nav_msgs.msg import Odometry

    from uav_bringup.bag_info import summarize
    from uav_common import topics
    from uav_common.qos_ros import STATE_QOS

    victim, after, respawn = _plan(seed)
    clean_orphan_shm()                  # what earlier tests left is not this run's
    before = _dead_owner_segments()
    entries = set(os.listdir('/dev/shm'))
    heard = []
    probe.node.create_subscription(Odometry, topics.ODOM, heard.append, STATE_QOS)
    run_dir, bag = tmp_path / 'run', tmp_path / 'bag'
    orch = Child('uav-mission', [str(BIN / 'uav-mission'), str(_mission(tmp_path, victim,
                                                                       respawn)),
                                 '--record', str(bag), '--log-dir', str(run_dir),
                                 '--no-progress', '--lockstep'],
                 env=dict(os.environ), log_path=tmp_path / 'orchestrator.log')
    pids = []
    try:
        assert orch.wait_for_line(lambda s: 'starting the clock' in s, 90.0), orch.output()
        pids = [int(p) for p in re.findall(r'started \w+ \(pid (\d+)\)', orch.output())]
        pid = int(re.search(rf'started {victim} \(pid (\d+)\)', orch.output()).group(1))
        assert probe.spin_until(lambda: len(heard) >= after or orch.poll() is not None,
                                RUN_TIMEOUT_S), orch.output()
        assert orch.poll() is None, f'the mission ended before step {after}'
        os.kill(pid, signal.SIGKILL)
        # the probe goes now: a participant of this process that outlived the mission would
        # keep the segments of the mission's ports mapped (the orchestrator cannot remove
        # those), and they would be this test's leftovers, not the mission's
        probe.close()
        deadline = time.monotonic() + RUN_TIMEOUT_S
        while orch.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert orch.poll() is not None, orch.output()
    finally:
        code = orch.stop()
        pids += [int(p) for p in re.findall(r'started \w+ \(pid (\d+)\)', orch.output())]
    res = json.loads((run_dir / 'result.json').read_text())
    what = f'seed {seed}: {victim} killed after {after} steps, respawn {respawn}'
    if respawn:
        assert code == 0 and res['outcome'] == 'goal_reached', (what, res['reason'],
                                                                 orch.output()[-3000:])
        assert res['respawns'] == {victim: 1}, what
    else:
        assert code == 4 and res['outcome'] == 'node_failed', (what, res['reason'])
        assert res['failed_node']['name'] == victim, what
        assert f'node {victim} died' in orch.output(), what
    # nothing of the run is left: processes, shared memory; and its bag opens
    deadline = time.monotonic() + 10.0
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in pids if _alive(p)], what
    assert not (_dead_owner_segments() - before), what
    assert not _new_entries(entries), (what, _new_entries(entries))
    assert summarize(bag).message_count > 0, what
