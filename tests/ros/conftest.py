"""
Fixtures for tests over real DDS: node processes started by PID, and a probe node in-process.

The environment (loopback discovery, private domain, temporary log folder) comes from
tests/conftest.py, which has already run.
"""

import os
from pathlib import Path
import sys
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from uav_common.procs import Child, clean_orphan_shm

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def start_node(tmp_path):
    """
    Start a console script from .venv/bin as its own process: ``start_node(script, *args)``.

    Every process started is stopped (SIGINT, then escalation) when the test ends, pass or
    fail; its output is printed on failure by pytest's captured stdout.

    """
    children = []

    def _start(script, *args, name=None):
        child = Child(name or script, [str(BIN / script), *map(str, args)],
                      env=dict(os.environ), log_path=tmp_path / f'{name or script}.log')
        children.append(child)
        return child

    try:
        yield _start
    finally:
        for child in children:
            child.stop()
            print(f'--- {child.name} (pid {child.pid}) ---\n{child.output()}')
        clean_orphan_shm()          # segments of children that had to be killed


class Probe:
    """An in-process rclpy node on a private context, with a spin-until helper."""

    def __init__(self, name):
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout=20.0):
        """Spin until ``predicate()`` is true; return False at the deadline."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return bool(predicate())

    def call(self, client, request, timeout=60.0, attempt=5.0):
        """
        Call a service and return its response, resending the request until one comes.

        ``service_is_ready`` is true once the server's request reader matched ours, but the
        server's response writer may not yet have matched our response reader; Fast DDS then
        waits 100 ms and drops the response ("failed to send response (timeout): client will
        not receive response", ros2/rmw_fastrtps#467 and #704). On a loaded 2-core machine
        discovery can take longer than that, so one unanswered request is resent after
        ``attempt`` seconds, until ``timeout``. Only idempotent requests may use this.

        """
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            future = client.call_async(request)
            if self.spin_until(future.done, min(attempt, deadline - time.monotonic())):
                return future.result()
            client.remove_pending_request(future)
        raise AssertionError(f'no response from {client.service_name} within {timeout} s')

    def spin_for(self, seconds):
        """Spin for a while (used only to let messages that should NOT come, not come)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        """Destroy the node and shut the context down (again: nothing)."""
        if self.executor is None:
            return
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.executor = None


@pytest.fixture
def probe():
    p = Probe('test_probe')
    try:
        yield p
    finally:
        p.close()
