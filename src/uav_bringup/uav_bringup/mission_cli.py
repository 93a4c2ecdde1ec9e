"""``uav-mission``'s command line: find and check the mission file, then run it (orchestrator)."""

import argparse
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys

from uav_bringup import mission as mission_mod
from uav_bringup.mission import MissionError, load_mission
from uav_bringup.orchestrator import Orchestrator, mission_domain
from uav_bringup.report import EXIT_CODES
from uav_bringup.terminal import Terminal
from uav_bringup.watcher import STOP
from uav_common.ros_env import DEFAULT_DISCOVERY_RANGE, DISCOVERY_RANGES

CONFIG_ENV = 'UAV_CONFIG_DIR'
DEFAULT_MISSION = 'mission_paper.yaml'


def config_dirs():
    """Folders searched for mission files: $UAV_CONFIG_DIR, the repository's, the share one."""
    out = []
    if os.environ.get(CONFIG_ENV):
        out.append(Path(os.environ[CONFIG_ENV]))
    out.append(Path(__file__).resolve().parents[3] / 'config')
    out.append(Path(sys.prefix) / 'share' / 'uav_bringup' / 'config')
    return out


def find_mission(name):
    """Return the mission file path: ``name`` as given, else in :func:`config_dirs`."""
    if name is not None and Path(name).is_file():
        return Path(name)
    target = name or DEFAULT_MISSION
    for d in config_dirs():
        if (d / target).is_file():
            return d / target
    raise MissionError(f'mission file {target!r} not found (looked in the current folder and '
                       f'{", ".join(str(d) for d in config_dirs())})')


def build_parser():
    p = argparse.ArgumentParser(
        prog='uav-mission',
        description='Run a mission: start each node of the mission file as its own process on '
                    'one ROS domain, wait for the graph, run the clock, supervise, and report '
                    'the result (table + JSON). Exit 0 on goal reached; 1 collision, 2 bad '
                    'command line or mission file, 3 timeout, 4 a node failed, 5 start-up '
                    'failed, 130 interrupted.')
    p.add_argument('mission', nargs='?', default=None,
                   help=f'mission YAML (default: {DEFAULT_MISSION} from config/, '
                        f'${CONFIG_ENV} or the installed share folder)')
    rec = p.add_mutually_exclusive_group()
    rec.add_argument('--record', metavar='DIR', help='record a bag into DIR (default: on, '
                                                     'into <run folder>/bag)')
    rec.add_argument('--no-record', action='store_true', help='do not record')
    p.add_argument('--result', metavar='FILE.json', help='result JSON (default: '
                                                         '<run folder>/result.json)')
    mode = p.add_mutually_exclusive_group()
    mode.add_argument('--realtime', action='store_const', const='realtime', dest='mode',
                      help='simulator on a wall timer')
    mode.add_argument('--lockstep', action='store_const', const='lockstep', dest='mode',
                      help='simulator steps when every node has acted (deterministic)')
    p.add_argument('--discovery-range', choices=sorted(DISCOVERY_RANGES),
                   default=DEFAULT_DISCOVERY_RANGE,
                   help='ROS_AUTOMATIC_DISCOVERY_RANGE of every node (default: localhost)')
    p.add_argument('--domain-id', type=int, metavar='N',
                   help="ROS_DOMAIN_ID (default: the environment's ROS_DOMAIN_ID if set, "
                        'else random in [10, 99], printed)')
    p.add_argument('--log-dir', metavar='DIR',
                   help='run folder: node logs, generated params, result, bag (default: '
                        'runs/<timestamp>)')
    p.add_argument('--view', nargs='?', type=int, const=8765, default=None, metavar='PORT',
                   help='also run the Foxglove bridge uav-view on 127.0.0.1:PORT (default '
                        '8765): open Foxglove, Open connection, Foxglove WebSocket')
    proc = p.add_mutually_exclusive_group()
    proc.add_argument('--process', choices=mission_mod.PROCESS_MODES, default=None,
                      help="nodes per process (default: the mission file's process, else "
                           'per_node): per_node, per_vehicle (the simulator alone, one '
                           'process per vehicle) or single (all in one uav-container)')
    proc.add_argument('--compose', action='store_const', const='single', dest='process',
                      help='all nodes in one process on one executor (= --process single)')
    p.add_argument('--quiet', action='store_true', help='do not echo node log lines')
    p.add_argument('--no-progress', action='store_true', help='no progress line')
    p.add_argument('--check', action='store_true',
                   help='validate the mission file and exit (0 if valid)')
    p.add_argument('--encounter', metavar='SEED:INDEX',
                   help='fly encounter INDEX of the uav-eval seed SEED on the nodes instead of '
                        'a mission file (the mission is written by `uav-eval --replay` into '
                        'the run folder)')
    p.add_argument('--encounter-config', default='bands', metavar='NAME',
                   help='uav-eval configuration of the replayed encounter (default bands; '
                        'paper_verified, paper_printed, paper_verified/<law>)')
    return p


def encounter_mission(args):
    """
    Write the replay mission of ``--encounter SEED:INDEX`` with ``uav-eval --replay``.

    The evaluation is another package's command (``uav_bringup`` imports none of it): it
    writes ``mission_<seed>_<index>.yaml`` into the run folder, whose path is returned.

    """
    m = re.fullmatch(r'\s*(\d+):(\d+)\s*', str(args.encounter))
    if m is None:
        raise MissionError(f"--encounter {args.encounter!r}: expected 'seed:index' (two "
                           'integers >= 0)')
    seed, index = int(m.group(1)), int(m.group(2))
    folder = Path(args.log_dir) if args.log_dir else Path('runs') / f'encounter_{seed}_{index}'
    folder.mkdir(parents=True, exist_ok=True)
    if args.log_dir is None:
        args.log_dir = str(folder)
    here = Path(sys.executable).parent / 'uav-eval'
    exe = str(here) if here.exists() else shutil.which('uav-eval')
    if exe is None:
        raise MissionError('--encounter needs the uav-eval command (package uav_eval)')
    cmd = [exe, '--replay', f'{seed}:{index}', '--configs', args.encounter_config,
           '--out', str(folder)]
    base = next((d for d in config_dirs() if (d / 'paper').is_dir()), None)
    if base is not None:
        cmd += ['--replay-config-dir', str(base)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if run.returncode != 0:
        raise MissionError(f'--encounter {args.encounter!r}: uav-eval --replay failed: '
                           f'{run.stderr.strip()[-500:]}')
    return Path(run.stdout.strip().splitlines()[-1])


def main(argv=None):
    args = build_parser().parse_args(argv)
    term = Terminal(quiet=args.quiet, progress=not args.no_progress)
    try:
        if args.encounter is not None:
            if args.mission is not None:
                raise MissionError('give a mission file or --encounter, not both')
            path = encounter_mission(args)
        else:
            path = find_mission(args.mission)
        mission = load_mission(path)
        if args.mode:
            mission_mod.check_mission_parameters(mission, args.mode)
    except MissionError as err:
        print(f'uav-mission: error: {err}', file=sys.stderr)
        return EXIT_CODES['usage']
    try:
        mission_domain(args.domain_id, os.environ)
    except ValueError as err:
        print(f'uav-mission: error: {err}', file=sys.stderr)
        return EXIT_CODES['usage']
    if args.check:
        print(f'{path}: valid mission {mission.name!r}, nodes: '
              f'{", ".join(n.label for n in mission.nodes)}')
        return 0
    # SIGINT and SIGTERM only set a flag; the main loop stops at its next poll (a signal raised
    # inside rclpy's C++ code, taking a large message, ended the run with a RuntimeError and
    # no result JSON). Then a clean stop, and the result.
    signal.signal(signal.SIGTERM, STOP.set_from_signal)
    signal.signal(signal.SIGINT, STOP.set_from_signal)
    orch = Orchestrator(args, mission, term)
    return orch.run()


if __name__ == '__main__':
    raise SystemExit(main())
