"""
The one ``main()`` every node of the stack uses: robust SIGINT/SIGTERM handling on Jazzy.

Pattern measured in ../shared/TOOLCHAIN.md: rclpy handles SIGINT only, SIGTERM is routed to
``signal.default_int_handler`` (so both raise ``KeyboardInterrupt`` in the spin loop), and the
node is destroyed and the context shut down in ``finally``. The loop spins with a timeout so
that a node without timers still wakes up to run the signal handler. A node that cannot start (bad
parameters) logs the reason and exits with status 2.
"""

import os
import signal
import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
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


def run_node(factory, args=None, name='node'):
    """
    Create the node with ``factory()`` and spin it until SIGINT or SIGTERM.

    Returns the process exit status: 0 on a clean stop, 2 when the node refused to start.

    """
    default_to_loopback()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.SIGINT)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    node = None
    try:
        node = factory()
        executor = _make_executor()
        executor.add_node(node)
        # spin_once with a timeout, not spin(): a node with no timer would otherwise block in
        # the middleware wait forever and never see the SIGTERM -> KeyboardInterrupt.
        while rclpy.ok():
            executor.spin_once(timeout_sec=SIGNAL_POLL_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (NodeStartError, ParameterException, ValueError, TypeError) as err:
        # rclpy raises these for parameters out of range or of the wrong type.
        name = node.get_name() if node is not None else name
        print(f'[{name}] cannot start: {err}', file=sys.stderr, flush=True)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
