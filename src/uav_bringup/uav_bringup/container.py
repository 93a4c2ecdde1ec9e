"""
``uav-container``: several nodes of the stack in one process, on one executor.

The rclpy counterpart of a ROS 2 component container. ``uav-mission`` writes the spec file when
a mission runs with ``process: single`` or ``per_vehicle`` (or ``--compose``); it can be run by
hand too::

    uav-container SPEC.json

SPEC is a JSON object ``{"name": "...", "nodes": [{"label": ..., "package": ...,
"executable": ..., "args": [...]}, ...]}``: ``executable`` is the node's console script (its
module's ``NODE_CLASS`` is created), ``args`` the argument list that process would get
(``--ros-args -r __node:=... -r __ns:=... --params-file ...``). Exit status 0 on a clean stop
(SIGINT or SIGTERM), 2 when the spec is wrong or a node refused to start. With the environment
variable ``UAV_PROFILE_DIR`` set, the process writes its cProfile to ``<dir>/<name>.prof``.
"""

import argparse
import importlib
import importlib.metadata
import json
import os
from pathlib import Path
import sys

SPEC_KEYS = {'label', 'package', 'executable', 'args'}
#: Set to a folder to write a cProfile of the whole process there (<name>.prof, pstats).
PROFILE_ENV = 'UAV_PROFILE_DIR'


class ContainerError(ValueError):
    """The spec file is wrong; the message names the entry and why."""


def node_class(package, executable):
    """
    Return the node class behind a node's console script (its module's ``NODE_CLASS``).

    Raises
    ------
    ContainerError
        The package is not installed, has no such console script, or the script's module has
        no ``NODE_CLASS``.

    """
    try:
        eps = importlib.metadata.distribution(package).entry_points
    except importlib.metadata.PackageNotFoundError:
        raise ContainerError(f'package {package!r} is not installed') from None
    ep = next((e for e in eps if e.group == 'console_scripts' and e.name == executable), None)
    if ep is None:
        raise ContainerError(f'{package} has no console script {executable!r} (known: '
                             f'{sorted(e.name for e in eps if e.group == "console_scripts")})')
    module = importlib.import_module(ep.module)
    cls = getattr(module, 'NODE_CLASS', None)
    if cls is None:
        raise ContainerError(f'{ep.module} ({package}/{executable}) has no NODE_CLASS: it '
                             'cannot be composed')
    return cls


def read_spec(path):
    """Return (name, [(label, factory, args)]) of a spec file; ContainerError when wrong."""
    try:
        data = json.loads(Path(path).read_text(encoding='utf-8'))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ContainerError(f'{path}: cannot read the spec: {err}') from None
    if not isinstance(data, dict) or not isinstance(data.get('nodes'), list) or \
            not data['nodes']:
        raise ContainerError(f'{path}: expected {{"name": ..., "nodes": [{{"label", '
                             '"package", "executable", "args"}, ...]}')
    out = []
    for i, entry in enumerate(data['nodes']):
        if not isinstance(entry, dict) or set(entry) - SPEC_KEYS or \
                not all(isinstance(entry.get(k), str) and entry[k]
                        for k in ('label', 'package', 'executable')) or \
                not isinstance(entry.get('args', []), list) or \
                not all(isinstance(a, str) for a in entry.get('args', [])):
            raise ContainerError(f'{path}: nodes[{i}] = {entry!r}: expected label, package, '
                                 'executable (strings) and args (a list of strings)')
        out.append((entry['label'], node_class(entry['package'], entry['executable']),
                    list(entry.get('args', []))))
    return str(data.get('name') or 'uav_container'), out


def build_parser():
    p = argparse.ArgumentParser(
        prog='uav-container',
        description='Run several nodes of the stack in one process on one executor (a '
                    'component container for rclpy). uav-mission writes SPEC for process: '
                    'single | per_vehicle; exit 0 on SIGINT/SIGTERM, 2 when SPEC is wrong or a '
                    'node refuses to start.')
    p.add_argument('spec', help='JSON: {"name": ..., "nodes": [{"label", "package", '
                                '"executable", "args": [--ros-args ...]}, ...]}')
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        name, specs = read_spec(args.spec)
    except ContainerError as err:
        print(f'uav-container: error: {err}', file=sys.stderr)
        return 2
    from uav_common.node_main_ros import run_nodes
    folder = os.environ.get(PROFILE_ENV)
    if not folder:
        return run_nodes(specs, name=name)
    import cProfile
    profiler = cProfile.Profile()
    try:
        return profiler.runcall(run_nodes, specs, name=name)
    finally:
        Path(folder).mkdir(parents=True, exist_ok=True)
        profiler.dump_stats(str(Path(folder) / f'{name}.prof'))


if __name__ == '__main__':
    raise SystemExit(main())
