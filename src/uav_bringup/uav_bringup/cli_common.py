"""
Process plumbing shared by ``uav-bag`` and ``uav-topic``: signals, spin loop, clear errors.

The signal pattern follows :mod:`uav_common.node_main_ros` (../shared/TOOLCHAIN.md): SIGINT and
SIGTERM both raise ``KeyboardInterrupt`` in the loop (spun with a timeout so that the handler
runs), and the context is shut down in ``finally``. Here rclpy installs no handler of its own
(``SignalHandlerOptions.NO``): Python's handlers are enough with a timed spin, and the recorder
replaces them with :func:`stop_on_signals`, which only sets a flag, so that a signal never lands
in the middle of a bag write. The tools cannot use ``run_node`` itself because they stop on
their own (end of a bag, ``--duration``, ``--once``), so :func:`spin_until` adds a stop
condition.
"""

import signal
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from uav_common.ros_env import default_to_loopback

#: [s] longest the executor waits before Python gets a chance to run a signal handler
SIGNAL_POLL_S = 0.1


class ToolError(Exception):
    """A user error (unknown topic, bad type, bad bag): printed as one line, exit status 1."""


def init_ros(args=None):
    """Initialize rclpy without its signal handler; SIGINT and SIGTERM raise KeyboardInterrupt."""
    default_to_loopback()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)


def stop_on_signals(stop):
    """
    Make SIGINT and SIGTERM call ``stop()`` instead of raising; a second signal raises.

    Used where an exception in the middle of the work would corrupt it (the recorder).

    """
    def _handler(signum, frame):
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.default_int_handler)
        stop()

    signal.signal(signal.SIGINT, _handler)
    signal.signal(signal.SIGTERM, _handler)


def make_executor(node):
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    return executor


def spin_until(executor, done, timeout=None, poll=SIGNAL_POLL_S):
    """
    Spin ``executor`` until ``done()`` is true or ``timeout`` [s] of wall time has passed.

    Returns ``done()`` at the end. ``KeyboardInterrupt`` (SIGINT, SIGTERM) propagates.

    """
    deadline = None if timeout is None else time.monotonic() + timeout
    while rclpy.ok() and not done():
        wait = poll if deadline is None else min(poll, max(0.0, deadline - time.monotonic()))
        executor.spin_once(timeout_sec=wait)
        if deadline is not None and time.monotonic() >= deadline:
            break
    return bool(done())


def run_tool(prog, body, ros=True):
    """
    Run ``body()`` as a command-line tool; return the process exit status.

    0 when ``body`` returns (or returns None) or on SIGINT/SIGTERM, 1 on :class:`ToolError`
    or ``ValueError`` (the message is printed on stderr, no traceback). With ``ros`` the rclpy
    context is initialized before and shut down after.

    """
    try:
        if ros:
            init_ros()
        status = body()
        return 0 if status is None else int(status)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except (ToolError, ValueError) as err:
        print(f'{prog}: error: {err}', file=sys.stderr, flush=True)
        return 1
    finally:
        if ros:
            rclpy.try_shutdown()


def absolute_topic(name):
    """Return a topic name resolved in the root namespace (``uav/odom`` -> ``/uav/odom``)."""
    name = str(name).strip()
    if not name:
        raise ToolError('empty topic name')
    return name if name.startswith('/') else '/' + name


def is_hidden(name):
    """Return True when a component of the topic name starts with ``_`` (hidden topic)."""
    return any(part.startswith('_') for part in name.split('/') if part)


#: Node name of ``uav-bag record`` (the orchestrator waits for its subscriptions).
RECORDER_NODE = 'uav_bag_recorder'
#: What ``uav-bag record`` has written: std_msgs/String, JSON ``{"total": n, "topics": {topic:
#: n}}``, reliable, transient local, depth 1, at most every COUNTS_PERIOD_S while it grows (the
#: orchestrator waits on it for the bag to hold every step before it stops the nodes). Not
#: recorded itself.
COUNTS_TOPIC = f'/{RECORDER_NODE}/counts'
#: [s] period of the recorder's counts (published only when they changed).
COUNTS_PERIOD_S = 0.1


def records_topic(topic, topics=(), all_topics=False, exclude=None, include_hidden=False):
    """
    Return True when ``uav-bag record`` records ``topic`` (absolute name).

    ``topics`` absolute names, ``exclude`` a compiled regular expression (``re.search``) or
    None; the one rule of the recorder and of the orchestrator's wait for it. The recorder's
    own COUNTS_TOPIC is never recorded.
    """
    if topic == COUNTS_TOPIC or exclude is not None and exclude.search(topic):
        return False
    if topics and topic in topics:
        return True
    return bool(all_topics) and (include_hidden or not is_hidden(topic))
