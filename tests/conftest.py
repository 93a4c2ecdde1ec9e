"""
Test-session set-up: loopback DDS, a private ROS domain and log folder, hypothesis profiles.

This runs before any test module imports rclpy, so every ROS process of the suite (in-process
nodes and the child processes the tests start) inherits the environment set here and never the
caller's shell.
"""

import os
import random
import tempfile

from hypothesis import settings

from uav_common.ros_env import MAX_DOMAIN_ID, ros_environment

# Domain ids 1..MAX_DOMAIN_ID-1; a per-session random pick keeps two runs from hearing each
# other. Set UAV_TEST_DOMAIN_ID to force one.
_DOMAIN = int(os.environ.get('UAV_TEST_DOMAIN_ID', random.SystemRandom().randint(
    1, MAX_DOMAIN_ID - 1)))
_LOG_DIR = tempfile.mkdtemp(prefix='uav-test-roslog-')
#: The profile is chosen from the caller's environment, before it is replaced below.
PROFILE = os.environ.get('HYPOTHESIS_PROFILE', 'ci' if os.environ.get('CI') else 'dev')
# Built from the caller's environment (PATH, HOME, ... survive), then put in place, so that
# this process and every child see the loopback set-up and nothing of the shell's DDS setting.
_ENV = ros_environment(dict(os.environ), domain_id=_DOMAIN, discovery_range='localhost',
                       log_dir=_LOG_DIR)
os.environ.clear()
os.environ.update(_ENV)

settings.register_profile('ci', max_examples=300, deadline=None, derandomize=True)
settings.register_profile('dev', max_examples=50, deadline=None)
settings.load_profile(PROFILE)


def pytest_addoption(parser):
    """Add ``--run-slow``: the long sets marked ``slow`` (minutes; run by hand, not in CI)."""
    parser.addoption('--run-slow', action='store_true',
                     help='also run the tests marked slow (for example the 20 seeded '
                          'encounters flown over DDS and in the batch)')


def pytest_collection_modifyitems(config, items):
    """Skip the ``slow`` tests unless ``--run-slow`` is given."""
    if config.getoption('--run-slow'):
        return
    import pytest

    skip = pytest.mark.skip(reason='slow: run with --run-slow')
    for item in items:
        if item.get_closest_marker('slow') is not None:
            item.add_marker(skip)
