"""Fixtures of the chaos suite: the probe node of the DDS tests (tests/ros/conftest.py)."""

import pytest

from tests.ros.conftest import Probe


@pytest.fixture
def probe():
    p = Probe('chaos_probe')
    try:
        yield p
    finally:
        p.close()
