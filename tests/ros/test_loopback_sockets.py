"""
Loopback for real (issue 14): a node's DDS sockets that can receive are bound to 127.0.0.1.

A real node (the planner) is started with the suite's environment (loopback discovery and the
stack's Fast DDS profile, uav_common/fastdds_profiles.xml) and talks to a probe. Its UDP
sockets are then read from /proc (no ``ss`` needed): every socket on a fixed port (discovery and
user traffic, the ports a remote host could address) must be bound to 127.0.0.1. What the
profile cannot remove are the send sockets of the UDPv4 transport rmw_fastrtps adds itself for
LOCALHOST (one on 0.0.0.0 and one per other interface, on ephemeral ports); they are allowed,
counted, and nothing else. Without the profile the discovery ports are bound to 0.0.0.0 and
this test fails.
"""

import os
from pathlib import Path
import socket
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from uav_common import topics
from uav_common.procs import process_sockets

pytestmark = pytest.mark.ros


def _udp_sockets(pid):
    """(address, port) of every UDP socket (IPv4 and IPv6) process ``pid`` holds."""
    return [(a, p) for proto, a, p, _ in process_sockets(pid) if proto == 'udp']


def _ephemeral_range():
    lo, hi = Path('/proc/sys/net/ipv4/ip_local_port_range').read_text().split()
    return int(lo), int(hi)


def test_a_node_listens_on_loopback_only(start_node, probe):
    node = start_node('ph_planner_node')
    got = []
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    from nav_msgs.msg import Path as PathMsg
    probe.node.create_subscription(PathMsg, topics.PLANNED_PATH, got.append, qos)
    # it talks over this set-up: its latched first plan reaches the probe
    assert probe.spin_until(lambda: got, 60.0), node.output()
    deadline = time.monotonic() + 10.0
    sockets = _udp_sockets(node.pid)
    while not sockets and time.monotonic() < deadline:
        time.sleep(0.1)
        sockets = _udp_sockets(node.pid)
    assert sockets, 'no UDP socket found for the node'
    loopback = {'127.0.0.1', '::1'}
    lo, hi = _ephemeral_range()
    outside = [(a, p) for a, p in sockets if a not in loopback]
    fixed = [(a, p) for a, p in outside if not lo <= p <= hi]
    assert not fixed, f'sockets on fixed ports bound beyond loopback: {fixed} (all: {sockets})'
    # the discovery unicast port of this domain (RTPS 9.6.1.1: 7400 + 250 d + 10 + 2 i) is there
    domain = int(os.environ['ROS_DOMAIN_ID'])
    base = 7400 + 250 * domain + 10
    assert any(a == '127.0.0.1' and base <= p < base + 2 * 120 and (p - base) % 2 == 0
               for a, p in sockets), sockets
    # what is left beyond loopback: rmw_fastrtps's own send sockets, one on 0.0.0.0 and at most
    # one per other interface
    others = [name for _, name in socket.if_nameindex() if name != 'lo']
    assert len(outside) <= 1 + len(others), (outside, others)
