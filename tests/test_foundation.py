"""The package set installs, lints and builds like a ROS 2 workspace (issue 2)."""

import configparser
import os
from pathlib import Path
import runpy
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from uav_common.ros_env import ros_environment

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ['uav_common', 'ph_planner', 'vo_avoider', 'backstep_tracker', 'uav_sim',
            'uav_bringup', 'uav_eval']
BIN = Path(sys.executable).parent


def _console_scripts(pkg):
    """Return the console-script names a package's setup.py registers."""
    text = (ROOT / 'src' / pkg / 'setup.py').read_text()
    start = text.index("'console_scripts'")
    block = text[start:text.index(']', start)]
    return [line.split('=')[0].strip().strip("'") for line in block.splitlines()[1:]
            if '=' in line]


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_is_ament_python(pkg):
    root = ROOT / 'src' / pkg
    xml = ET.parse(root / 'package.xml').getroot()
    assert xml.get('format') == '3'
    assert xml.findtext('name') == pkg
    assert xml.find('export/build_type').text == 'ament_python'
    depends = {e.text for e in xml.findall('exec_depend')}
    assert 'python3-numpy' in depends
    if pkg != 'uav_common':
        assert 'rclpy' in depends and 'uav_common' in depends
    cfg = configparser.ConfigParser()
    cfg.read(root / 'setup.cfg')
    assert cfg['install']['install_scripts'] == f'$base/lib/{pkg}'
    assert (root / 'resource' / pkg).is_file()
    assert (root / pkg / '__init__.py').is_file()


@pytest.mark.parametrize('pkg', [p for p in PACKAGES
                                 if p not in ('uav_common', 'uav_bringup', 'uav_eval')])
def test_each_node_has_a_console_script_in_the_venv(pkg):
    scripts = _console_scripts(pkg)
    assert f'{pkg}_node' in scripts
    for name in scripts:
        assert (BIN / name).is_file(), f'{name} is not in {BIN}'


def test_environment_defaults_to_loopback_whatever_the_shell_says():
    env = ros_environment({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET',
                           'ROS_STATIC_PEERS': '192.0.2.1'}, domain_id=7)
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 'ROS_STATIC_PEERS' not in env
    assert env['ROS_DOMAIN_ID'] == '7'
    assert ros_environment({}, discovery_range='subnet')['ROS_AUTOMATIC_DISCOVERY_RANGE'] == \
        'SUBNET'
    with pytest.raises(ValueError, match='discovery_range'):
        ros_environment({}, discovery_range='everywhere')
    with pytest.raises(ValueError, match='domain_id'):
        ros_environment({}, domain_id=232)


def test_the_test_session_itself_runs_on_loopback_in_a_private_domain():
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 1 <= int(os.environ['ROS_DOMAIN_ID']) <= 100
    assert Path(os.environ['ROS_LOG_DIR']).is_dir()
    child = subprocess.run(
        [sys.executable, '-c', 'import os; print(os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"], '
         'os.environ["ROS_DOMAIN_ID"])'], capture_output=True, text=True, check=True)
    assert child.stdout.split() == ['LOCALHOST', os.environ['ROS_DOMAIN_ID']]


def test_old_python_is_refused_with_a_clear_message(monkeypatch):
    monkeypatch.setattr(sys, 'version_info', (3, 10, 12))
    with pytest.raises(SystemExit) as exc:
        runpy.run_path(str(ROOT / 'scripts' / 'check_python.py'))
    assert '3.11 or newer is required' in str(exc.value)


def test_lock_file_pins_every_requirement_exactly():
    lines = [ln.strip() for ln in (ROOT / 'requirements.lock').read_text().splitlines()
             if ln.strip() and not ln.startswith('#')]
    names = {ln.split('==')[0].split('[')[0].lower() for ln in lines}
    assert all('==' in ln for ln in lines), lines
    for needed in ('ros-jazzy-rclpy', 'ros-jazzy-common-interfaces', 'numpy', 'scipy', 'rosbags',
                   'mcap', 'mcap-ros2-support', 'matplotlib', 'pyclothoids', 'pytest',
                   'hypothesis', 'ruff', 'colcon-common-extensions'):
        assert needed in names


def test_ci_runs_exactly_the_readme_test_command():
    ci = [ln for ln in (ROOT / '.ci' / 'run').read_text().splitlines()
          if ln.strip() and not ln.startswith('#') and not ln.startswith('set ')
          and not ln.startswith('cd ')]
    assert ci == ['make test']
    assert '```\nmake test\n```' in (ROOT / 'README.md').read_text()


def test_colcon_builds_every_package_into_an_install_space(tmp_path):
    colcon = BIN / 'colcon'
    ws = tmp_path / 'ws'
    (ws / 'src').mkdir(parents=True)
    for pkg in PACKAGES:
        shutil.copytree(ROOT / 'src' / pkg, ws / 'src' / pkg,
                        ignore=shutil.ignore_patterns('*.egg-info', '__pycache__'))
    env = dict(os.environ, COLCON_HOME=str(tmp_path / 'colcon_home'))
    run = subprocess.run([str(colcon), 'build', '--event-handlers', 'console_cohesion-'],
                         cwd=ws, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    for pkg in PACKAGES:
        assert (ws / 'install' / pkg / 'share' / pkg / 'package.xml').is_file()
        for script in _console_scripts(pkg):
            exe = ws / 'install' / pkg / 'lib' / pkg / script
            assert exe.is_file(), f'{exe} missing'
    # the Fast DDS profiles file is installed beside uav_common's modules
    for name in ('fastdds_profiles.xml', 'fastdds_profiles_any.xml'):
        assert list((ws / 'install' / 'uav_common').rglob(f'uav_common/{name}')), name


def test_a_process_started_by_hand_defaults_to_loopback():
    from uav_common.ros_env import FASTDDS_PROFILES, default_to_loopback

    env = {}
    assert default_to_loopback(env) == 'LOCALHOST' and env == {
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'FASTRTPS_DEFAULT_PROFILES_FILE': str(FASTDDS_PROFILES)}
    env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'FASTRTPS_DEFAULT_PROFILES_FILE': 'mine'}
    assert default_to_loopback(env) == 'SUBNET'   # an explicit choice is respected
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == 'mine'


def test_the_fast_dds_profiles_restrict_udp_to_loopback_and_let_service_replies_wait():
    import xml.etree.ElementTree as ET

    from uav_common.ros_env import FASTDDS_PROFILES, FASTDDS_PROFILES_ANY, profiles_file

    ns = {'d': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    for path in (FASTDDS_PROFILES, FASTDDS_PROFILES_ANY):
        root = ET.parse(path).getroot()
        [pub] = root.findall('d:profiles/d:publisher', ns)
        assert pub.get('profile_name') == 'service'        # the name rmw_fastrtps looks up
        assert pub.find('d:qos/d:reliability/d:max_blocking_time/d:sec', ns).text == '1'
    # the loopback file: one UDPv4 transport on 127.0.0.1, in the default participant profile
    root = ET.parse(FASTDDS_PROFILES).getroot()
    [desc] = root.findall('d:profiles/d:transport_descriptors/d:transport_descriptor', ns)
    assert desc.find('d:type', ns).text == 'UDPv4'
    assert [a.text for a in desc.findall('d:interfaceWhiteList/d:address', ns)] == ['127.0.0.1']
    [part] = root.findall('d:profiles/d:participant', ns)
    assert part.get('is_default_profile') == 'true'
    assert [t.text for t in part.findall('d:rtps/d:userTransports/d:transport_id', ns)] == \
        [desc.find('d:transport_id', ns).text]
    assert part.find('d:rtps/d:useBuiltinTransports', ns).text == 'false'
    # the other file changes no transport or participant (a subnet must stay reachable)
    root = ET.parse(FASTDDS_PROFILES_ANY).getroot()
    assert [child.tag.split('}')[1] for child in root.find('d:profiles', ns)] == ['publisher']
    assert ros_environment({})['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(FASTDDS_PROFILES)
    assert profiles_file('LOCALHOST') == FASTDDS_PROFILES
    for other in ('SUBNET', 'OFF', 'SYSTEM_DEFAULT', None):
        assert profiles_file(other) == FASTDDS_PROFILES_ANY
    # a child asked for a subnet gets the other file, even from a loopback parent's environment
    env = ros_environment({}, discovery_range='subnet')
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(FASTDDS_PROFILES_ANY)
    env = ros_environment(ros_environment({}), discovery_range='subnet')
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(FASTDDS_PROFILES_ANY)
    mine = {'FASTRTPS_DEFAULT_PROFILES_FILE': '/etc/mine.xml'}   # the caller's own file stays
    assert ros_environment(mine)['FASTRTPS_DEFAULT_PROFILES_FILE'] == '/etc/mine.xml'


ALL_SCRIPTS = [s for pkg in PACKAGES if (ROOT / 'src' / pkg / 'setup.py').exists() and
               "'console_scripts'" in (ROOT / 'src' / pkg / 'setup.py').read_text()
               for s in _console_scripts(pkg)]


def test_the_command_list_is_complete():
    assert {'ph_planner_node', 'vo_avoider_node', 'backstep_tracker_node', 'uav_sim_node',
            'ph-plan', 'uav-mission', 'uav-bag', 'uav-topic', 'uav-eval', 'uav-param',
            'uav-node', 'uav-view'} <= set(ALL_SCRIPTS)


@pytest.fixture(scope='module')
def help_runs():
    """``--help`` of every command, run four at a time (each is mostly import time)."""
    from concurrent.futures import ThreadPoolExecutor

    def run(script):
        return subprocess.run([str(BIN / script), '--help'], capture_output=True, text=True,
                              timeout=120)

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(zip(ALL_SCRIPTS, pool.map(run, ALL_SCRIPTS), strict=True))


@pytest.mark.parametrize('script', ALL_SCRIPTS)
def test_every_command_has_help(script, help_runs):
    run = help_runs[script]
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith('usage:'), run.stdout[:200]
    if script.endswith('_node'):
        assert 'ROS parameters' in run.stdout


def test_the_session_environment_keeps_the_callers_and_the_ci_profile_loads():
    import hypothesis

    from tests import conftest
    # the caller's environment survives the loopback set-up (PATH reaches every child)
    assert os.environ.get('PATH') and os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    want = os.environ.get('HYPOTHESIS_PROFILE', 'ci' if os.environ.get('CI') else 'dev')
    assert conftest.PROFILE == want
    active = hypothesis.settings.default
    expected = hypothesis.settings.get_profile(want)
    assert active.max_examples == expected.max_examples
    assert active.derandomize == expected.derandomize
    if want == 'ci':
        assert active.max_examples == 300 and active.derandomize


def test_orphan_shared_memory_is_removed_and_held_segments_stay(tmp_path):
    import fcntl
    import os
    import time

    from uav_common.procs import clean_orphan_shm

    old = time.time() - 60.0
    for name in ('fastrtps_port7000', 'fastrtps_port7000_el', 'sem.fastrtps_port7000_mutex',
                 'fastrtps_abc', 'fastrtps_abc_el', 'fastrtps_port7001', 'fastrtps_port7001_el',
                 'sem.fastrtps_port7001_mutex',
                 'fastrtps_port7009', 'sem.fastrtps_port7009_mutex'):     # lock file gone too
        (tmp_path / name).write_bytes(b'x')
        os.utime(tmp_path / name, (old, old))
    (tmp_path / 'fastrtps_port7010').write_bytes(b'x')      # just created: may be starting
    with open(tmp_path / 'fastrtps_port7001_el', 'rb') as held:      # a live owner's lock
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert clean_orphan_shm(tmp_path) == 7
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        'fastrtps_port7001', 'fastrtps_port7001_el', 'fastrtps_port7010',
        'sem.fastrtps_port7001_mutex']


def test_settling_waits_for_a_young_orphan_and_removes_it(tmp_path):
    import os
    import time

    from uav_common.procs import clean_orphan_shm, settle_orphan_shm

    (tmp_path / 'fastrtps_port7020').write_bytes(b'x')      # unowned, 0.6 s young
    young = time.time() - 0.4
    os.utime(tmp_path / 'fastrtps_port7020', (young, young))
    (tmp_path / 'fastrtps_port7021').write_bytes(b'x')      # owned: its lock file is there
    (tmp_path / 'fastrtps_port7021_el').write_bytes(b'x')
    # removed only after waiting for its age: a single clean spares it
    assert clean_orphan_shm(tmp_path, min_age=1.0) == 0
    assert settle_orphan_shm(tmp_path, min_age=1.0, wait=5.0) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ['fastrtps_port7021',
                                                          'fastrtps_port7021_el']
