"""
The one ``main()`` every node of the stack uses: robust SIGINT/SIGTERM handling on Jazzy.

Pattern measured in ../shared/TOOLCHAIN.md: rclpy handles SIGINT only, SIGTERM is routed to
a flag that the spin loop checks, and the node is destroyed and the context shut down in
``finally``. The loop spins with a timeout so that a node without timers still wakes up to see
the signal. A node that cannot start (bad
parameters) logs the reason and exits with status 2.
"""

import os
import signal
import sys

import rclpy
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.signals import SignalHandlerOptions

from uav_common.ros_env import default_to_loopback

#: [s] longest the executor waits before Python gets a chance to run a signal handler
SIGNAL_POLL_S = 0.1


class NodeStartError(Exception):
    """A node cannot start; the message says why (for example a bad parameter)."""


#: Executor of every node: ``events`` (rclpy.experimental.EventsExecutor, the default: about 3x
#: less overhead per message, TOOLCHAIN.md) or ``single`` (the standard SingleThreadedExecutor),
#: chosen by the environment variable UAV_EXECUTOR.
EXECUTORS = ('events', 'single')


def _make_executor():
    kind = os.environ.get('UAV_EXECUTOR', 'events')
    if kind not in EXECUTORS:
        raise NodeStartError(f'UAV_EXECUTOR={kind!r} is not one of {EXECUTORS}')
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def node_help(name, description, schema=None):
    """Return the ``--help`` text of a node: usage, description and parameters of its schema."""
    lines = [f'usage: {name}_node [-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE] '
             f'[-r FROM:=TO ...]]', '', (description or '').strip(), '']
    if schema is not None:
        from dataclasses import MISSING, fields
        lines.append('ROS parameters (name, default: description):')
        for f in fields(schema):
            default = f.default if f.default is not MISSING else None
            extra = f.metadata.get('range') or f.metadata.get('choices')
            lines.append(f'  {f.name} = {default!r}: {f.metadata.get("doc", "")}'
                         + (f' {list(extra)}' if extra and None not in extra else ''))
        lines.append('  autostart = True: configure and activate at start; false: stay '
                     'unconfigured for a lifecycle manager (uav-mission), lifecycle services '
                     '~/change_state, ~/get_state')
        lines.append('  heartbeat_timeout = 0.0: [s] end the process (exit status 3) when the '
                     "manager's heartbeat on /uav_mission/heartbeat stops this long; 0: off")
        lines.append('')
    lines.append('Stop with SIGINT (Ctrl-C) or SIGTERM. Exit status 2 when a parameter is '
                 'refused at start (out of range, or not a parameter of this node), 3 when the '
                 "lifecycle manager's heartbeat stopped.")
    return '\n'.join(lines)


def _wants_help(argv):
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    return '-h' in argv or '--help' in argv


RCLError = rclpy_implementation.RCLError


def _check_params_files(argv):
    """Return why a ``--params-file`` of ``argv`` cannot be used ('' when all can)."""
    from uav_common.yamlsafe import YamlFileError, load_file

    argv = list(argv)
    for i, arg in enumerate(argv):
        if arg == '--params-file':
            if i + 1 >= len(argv):
                return '--params-file needs a file name'
            try:
                data = load_file(argv[i + 1], 'parameters file')
            except YamlFileError as err:
                return str(err)
            if not isinstance(data, dict):
                return (f'{argv[i + 1]}: expected "<node or /**>: ros__parameters: ...", got '
                        f'{type(data).__name__}')
    return ''


def run_node(factory, args=None, name='node', description='', schema=None):
    """
    Create the node with ``factory()`` and spin it until SIGINT or SIGTERM.

    ``-h``/``--help`` (before any ``--ros-args``) prints the node's description and its
    parameters from ``schema`` (a config dataclass) instead. Returns the process exit status:
    0 on a clean stop, 2 when the node refused to start.

    """
    if _wants_help(args):
        print(node_help(name, description, schema))
        return 0
    problem = _check_params_files(sys.argv[1:] if args is None else args)
    if problem:
        print(f'[{name}] cannot start: {problem}', file=sys.stderr, flush=True)
        return 2
    return _spin(lambda: [factory()], args, name)


def run_nodes(specs, name='uav_container'):
    """
    Create several nodes in this process and spin them on one executor until SIGINT/SIGTERM.

    The composition of a ROS 2 component container, for rclpy: each node gets its own ROS
    arguments (``cli_args``: name, namespace, params files, remaps) and they share one context,
    one executor and one thread. Messages between them still go through the middleware.

    Parameters
    ----------
    specs : sequence of (label, factory, ros_args)
        ``factory(cli_args=ros_args)`` creates the node; ``ros_args`` is the argument list a
        node process would get (``--ros-args -r __node:=... --params-file ...``).
    name : str
        Label of the process in its log lines.

    Returns
    -------
    int
        0 on a clean stop, 2 when a node refused to start (its label and reason are printed).

    """
    for label, _factory, ros_args in specs:
        problem = _check_params_files(ros_args)
        if problem:
            print(f'[{name}] cannot start {label}: {problem}', file=sys.stderr, flush=True)
            return 2

    def make():
        nodes = []
        for label, factory, ros_args in specs:
            try:
                nodes.append(factory(cli_args=list(ros_args)))
            except Exception as err:
                for node in nodes:
                    node.destroy_node()
                raise NodeStartError(f'{label}: {err}') from err
        return nodes

    return _spin(make, [], name)


def _loop(executor, running):
    """
    Spin ``executor`` while ``running()``, waking at least every SIGNAL_POLL_S.

    The events executor runs every event of the period in C++ (``spin_until_future_complete``
    on a future that never completes, with the period as timeout): one Python call per period
    instead of one per callback. The standard executor takes one callback per ``spin_once``.
    """
    from rclpy.task import Future

    never = Future()
    until = getattr(executor, 'spin_until_future_complete', None)
    if until is not None and type(executor).__module__.startswith('rclpy._rclpy'):
        while running():
            until(never, timeout_sec=SIGNAL_POLL_S)
        return
    while running():
        executor.spin_once(timeout_sec=SIGNAL_POLL_S)


def _spin(make, args, name):
    """rclpy.init, ``make()`` the nodes, spin them on one executor, clean up; exit status."""
    default_to_loopback()
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as err:  # noqa: BLE001 - rcl's argument parser: one line, exit 2
        print(f'[{name}] cannot start: bad --ros-args: {err}', file=sys.stderr, flush=True)
        return 2
    stop = []
    # SIGINT and SIGTERM only set a flag that the spin loop checks (within SIGNAL_POLL_S):
    # raising from the handler would land inside whatever runs, a callback (the events
    # executor logs that as a fatal callback error) or rclpy's conversion of a large message
    # ("RuntimeError: Unable to convert call argument", exit 1; issue 14).
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    nodes = []
    try:
        nodes = make()
        executor = _make_executor()
        for node in nodes:
            executor.add_node(node)
        # spin_once with a timeout, not spin(): a node with no timer would otherwise block in
        # the middleware wait forever and never see the SIGTERM flag.
        _loop(executor, lambda: rclpy.ok() and not stop and not _orphaned(nodes))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (NodeStartError, ParameterException, ValueError, TypeError,
            NameValidationException, RCLError) as err:
        # rclpy raises these for parameters out of range or of the wrong type.
        name = nodes[0].get_name() if len(nodes) == 1 else name
        print(f'[{name}] cannot start: {err}', file=sys.stderr, flush=True)
        return 2
    finally:
        orphaned = _orphaned(nodes)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return ORPHAN_EXIT if orphaned else 0


#: Exit status of a process whose node lost its lifecycle manager's heartbeat (managed_ros).
ORPHAN_EXIT = 3


def _orphaned(nodes):
    """Return whether a node ends itself: its manager's heartbeat stopped (managed_ros)."""
    return any(getattr(node, 'orphaned', '') for node in nodes)
