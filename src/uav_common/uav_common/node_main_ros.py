"""
The one ``main()`` every node of the stack uses: robust SIGINT/SIGTERM handling on Jazzy.

Pattern measured in ../shared/TOOLCHAIN.md: rclpy handles SIGINT only, SIGTERM is routed to
``signal.default_int_handler`` (so both raise ``KeyboardInterrupt`` in ``spin``), and the node
is destroyed and the context shut down in ``finally``. A node that cannot start (bad
parameters) logs the reason and exits with status 2.
"""

import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions


class NodeStartError(Exception):
    """A node cannot start; the message says why (for example a bad parameter)."""


def run_node(factory, args=None):
    """
    Create the node with ``factory()`` and spin it until SIGINT or SIGTERM.

    Returns the process exit status: 0 on a clean stop, 2 when the node refused to start.

    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.SIGINT)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    node = None
    try:
        node = factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (NodeStartError, ValueError, TypeError) as err:
        # rclpy raises these for parameters out of range or of the wrong type.
        name = getattr(node, 'get_name', lambda: 'node')()
        print(f'[{name}] cannot start: {err}', file=sys.stderr, flush=True)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
