"""uav-param and uav-node against real node processes over DDS (the four nodes, once)."""

import os
from pathlib import Path
import subprocess
import sys

import pytest
import yaml

from uav_common.procs import Child

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
#: (executable, node, a parameter, a good value, a value the node refuses)
NODES = [
    ('ph_planner_node', 'ph_planner', 'sample_spacing', '3.0', '-1'),
    ('vo_avoider_node', 'vo_avoider', 'clearance_margin', '7.5', 'x'),
    ('backstep_tracker_node', 'backstep_tracker', 'k_s', '2.0', '99'),
    ('uav_sim_node', 'uav_sim', 'gust_std', '0.5', '-2'),
]
#: Topics each node's page documents (docs/*.md), as uav-node info must list them.
TOPICS = {
    'vo_avoider': {'sub': {'/uav/odom', '/obstacles', '/planned_path/ph'},
                   'pub': {'/interrupt_point', '/vo_avoider/status', '/vo_avoider/step'}},
    'ph_planner': {'sub': {'/uav/odom', '/goal_pose', '/interrupt_point'},
                   'pub': {'/planned_path', '/planned_path/ph', '/ph_planner/status'}},
}


def _tool(*args, timeout=60):
    # a fresh process discovers the nodes in a second or two, on a loaded machine in more:
    # every call waits up to 30 s for its node unless the test sets its own --spin-time
    rest = list(args[1:])
    if args[0] in ('uav-param', 'uav-node') and '--spin-time' not in rest:
        rest = ['--spin-time', '30', *rest]
    return subprocess.run([str(BIN / args[0]), *rest], env=dict(os.environ),
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope='module')
def nodes(tmp_path_factory):
    log = tmp_path_factory.mktemp('node_tools')
    children = [Child(name, [str(BIN / exe)], env=dict(os.environ),
                      log_path=log / f'{name}.log') for exe, name, *_ in NODES]
    try:
        yield children
    finally:
        for child in children:
            child.stop()


@pytest.mark.parametrize('exe, name, param, good, bad', NODES, ids=[n[1] for n in NODES])
def test_param_set_refusal_and_dump(nodes, tmp_path, exe, name, param, good, bad):
    out = _tool('uav-param', '--spin-time', '30', 'set', name, param, good)
    assert out.returncode == 0, out.stderr
    refused = _tool('uav-param', 'set', name, param, bad)
    assert refused.returncode == 1 and param in refused.stderr      # the node's own reason
    assert 'Traceback' not in refused.stderr
    dump = tmp_path / 'dump.yaml'
    assert _tool('uav-param', 'dump', name, '-o', str(dump)).returncode == 0
    values = yaml.safe_load(dump.read_text())[name]['ros__parameters']
    assert values[param] == float(good)                              # the refusal kept it


def test_a_dump_is_a_params_file_the_node_accepts(nodes, tmp_path):
    dump = tmp_path / 'dump.yaml'
    assert _tool('uav-param', '--spin-time', '30', 'dump', 'vo_avoider', '-o',
                 str(dump)).returncode == 0
    data = yaml.safe_load(dump.read_text())
    data['vo_avoider_copy'] = data.pop('vo_avoider')
    dump.write_text(yaml.safe_dump(data))
    copy = Child('copy', [str(BIN / 'vo_avoider_node'), '--ros-args', '-r',
                          '__node:=vo_avoider_copy', '--params-file', str(dump)],
                 env=dict(os.environ))
    try:
        again = tmp_path / 'again.yaml'
        out = _tool('uav-param', '--spin-time', '30', 'dump', 'vo_avoider_copy', '-o',
                    str(again))
        assert out.returncode == 0, out.stderr + copy.output()
        a = data['vo_avoider_copy']['ros__parameters']
        b = yaml.safe_load(again.read_text())['vo_avoider_copy']['ros__parameters']
        assert a == b
    finally:
        copy.stop()


@pytest.mark.parametrize('name', sorted(TOPICS))
def test_node_info_lists_the_documented_topics(nodes, name):
    out = _tool('uav-node', '--spin-time', '30', 'info', name)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    subs = text.split('Subscribers:')[1].split('Publishers:')[0]
    pubs = text.split('Publishers:')[1].split('Service Servers:')[0]
    for topic in TOPICS[name]['sub']:
        assert f'{topic}:' in subs, text
    for topic in TOPICS[name]['pub']:
        assert f'{topic}:' in pubs, text
    assert '/set_parameters' in text


def test_unknown_node_is_one_line_and_exit_1():
    out = _tool('uav-param', '--spin-time', '1', 'list', 'no_such_node')
    assert out.returncode == 1 and 'not found' in out.stderr and 'Traceback' not in out.stderr


def test_node_lifecycle_reads_and_drives_a_node(nodes):
    def run(*args):
        return _tool('uav-node', '--spin-time', '30', 'lifecycle', 'backstep_tracker', *args)

    out = run()
    assert out.returncode == 0 and out.stdout.strip() == 'active', out.stderr
    out = run('deactivate')
    assert out.returncode == 0 and 'deactivate: active -> inactive' in out.stdout, out.stderr
    refused = run('deactivate')           # not a transition of the inactive state
    assert refused.returncode == 1 and 'refused in state inactive' in refused.stderr
    assert 'Traceback' not in refused.stderr
    out = run('activate')
    assert out.returncode == 0 and 'activate: inactive -> active' in out.stdout, out.stderr
    assert run().stdout.strip() == 'active'
