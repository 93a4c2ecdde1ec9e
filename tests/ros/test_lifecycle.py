"""
The four nodes are lifecycle nodes (issue 14): topics live in activate, parameters in configure.

The standard lifecycle services drive them from another process.

The in-process tests look at the node's own publishers and subscriptions after each
transition; the process test drives a planner process through its ``~/change_state`` service
(uav_bringup.lifecycle, the manager uav-mission uses) and checks each state with a plain
``~/get_state`` client and with what reaches a subscriber over DDS.
"""

from pathlib import Path

import pytest
from rclpy.lifecycle import TransitionCallbackReturn

from backstep_tracker.tracker_node import TrackerNode
from ph_planner.planner_node import PlannerNode
from uav_common import topics
from uav_common.node_main_ros import NodeStartError
from uav_sim.sim_node import SimNode
from vo_avoider.avoider_node import AvoiderNode

pytestmark = pytest.mark.ros

SUCCESS = TransitionCallbackReturn.SUCCESS


def _abs(topic):
    return topic if topic.startswith('/') else '/' + topic


#: class, a topic it publishes, a topic it subscribes
NODES = [(PlannerNode, topics.PLANNED_PATH, topics.ODOM),
         (AvoiderNode, topics.INTERRUPT_POINT, topics.ODOM),
         (TrackerNode, topics.CMD, topics.PLANNED_PATH),
         (SimNode, topics.ODOM, topics.CMD)]


def _topics(node):
    return ({p.topic_name for p in node.publishers},
            {s.topic_name for s in node.subscriptions})


@pytest.mark.parametrize('cls, out, inp', NODES, ids=[c[0].__name__ for c in NODES])
def test_topics_live_only_while_active(probe, cls, out, inp):
    node = cls(autostart=False, context=probe.context)
    try:
        assert node.lifecycle_state == 'unconfigured'
        pubs, subs = _topics(node)
        assert _abs(out) not in pubs and _abs(inp) not in subs
        assert node.trigger_configure() == SUCCESS and node.lifecycle_state == 'inactive'
        pubs, subs = _topics(node)
        assert _abs(out) in pubs and _abs(inp) not in subs       # publishers, not enabled
        assert node.trigger_activate() == SUCCESS and node.lifecycle_state == 'active'
        pubs, subs = _topics(node)
        assert _abs(out) in pubs and _abs(inp) in subs
        assert node.trigger_deactivate() == SUCCESS and node.lifecycle_state == 'inactive'
        pubs, subs = _topics(node)
        assert _abs(out) in pubs and _abs(inp) not in subs and not node._lc_live
        assert node.trigger_cleanup() == SUCCESS and node.lifecycle_state == 'unconfigured'
        pubs, subs = _topics(node)
        assert _abs(out) not in pubs and _abs(inp) not in subs
        # configured again: the parameters are read again (declared once), the topics back
        assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
        pubs, subs = _topics(node)
        assert _abs(out) in pubs and _abs(inp) in subs
    finally:
        node.destroy_node()


def test_a_parameter_out_of_range_fails_configure_with_its_reason(probe):
    node = PlannerNode(autostart=False, context=probe.context,
                       cli_args=['--ros-args', '-p', 'kappa_max:=-1.0'])
    try:
        assert node.trigger_configure() == TransitionCallbackReturn.FAILURE
        assert node.lifecycle_state == 'unconfigured'
        assert 'kappa_max' in node.failure and '-1.0' in node.failure
        assert not _topics(node)[0] & {_abs(topics.PLANNED_PATH)}
    finally:
        node.destroy_node()
    # started on its own (autostart), the refusal is the constructor's error: exit status 2
    with pytest.raises(NodeStartError, match='kappa_max'):
        PlannerNode(context=probe.context, cli_args=['--ros-args', '-p', 'kappa_max:=-1.0'])


def test_a_node_reads_the_mission_facts_it_has_and_ignores_the_others(probe):
    facts = Path(__file__).resolve().parents[2] / 'config' / 'paper' / 'facts.yaml'
    node = TrackerNode(autostart=False, context=probe.context,
                       cli_args=['--ros-args', '--params-file', str(facts)])
    try:
        assert node.trigger_configure() == SUCCESS, node.failure
        assert node.get_parameter('yaw_rate_limit').value == 0.6
        assert node.get_parameter('cruise_speed').value == 50.0
        assert not node.has_parameter('safety_radius') and not node.has_parameter('kappa_max')
    finally:
        node.destroy_node()
    # a parameter the facts replaced is refused with its new name; an unflyable curvature too
    for cls, override, named in (
            (TrackerNode, 'speed:=40.0', 'unknown parameter(s) speed (renamed cruise_speed)'),
            (PlannerNode, 'kappa_max:=0.02', 'more than the yaw_rate_limit 0.5 rad/s')):
        node = cls(autostart=False, context=probe.context, cli_args=['--ros-args', '-p', override])
        try:
            assert node.trigger_configure() == TransitionCallbackReturn.FAILURE
            assert named in node.failure, node.failure
        finally:
            node.destroy_node()


def test_a_planner_process_is_driven_through_its_lifecycle_services(probe, start_node):
    from lifecycle_msgs.srv import GetState
    from nav_msgs.msg import Path

    from uav_bringup.lifecycle import LifecycleManager
    from uav_common.qos_ros import LATCHED_QOS

    start_node('ph_planner_node', '--ros-args', '-p', 'autostart:=false')
    paths = []
    probe.node.create_subscription(Path, topics.PLANNED_PATH, paths.append, LATCHED_QOS)
    get_state = probe.node.create_client(GetState, '/ph_planner/get_state')

    def state():
        return probe.call(get_state, GetState.Request()).current_state.label

    def odometry_readers():
        return [i for i in probe.node.get_subscriptions_info_by_topic(_abs(topics.ODOM))
                if i.node_name == 'ph_planner']

    manager = LifecycleManager(probe.node, lambda t: probe.executor.spin_once(timeout_sec=t))
    assert state() == 'unconfigured'
    assert manager.change(['/ph_planner'], 'configure', 60.0) == {'/ph_planner': True}
    assert state() == 'inactive'
    # configured: the latched path publisher exists, but it published nothing (not active)
    assert probe.spin_until(lambda: probe.node.get_publishers_info_by_topic(
        _abs(topics.PLANNED_PATH)), 30.0)
    probe.spin_for(1.0)
    assert paths == [] and not odometry_readers()
    assert manager.change(['/ph_planner'], 'activate', 60.0) == {'/ph_planner': True}
    assert state() == 'active'
    assert probe.spin_until(lambda: paths, 30.0), 'no first plan after activate'
    assert len(paths[0].poses) > 10
    assert probe.spin_until(odometry_readers, 30.0)
    assert manager.bring_down(['/ph_planner'], 60.0) == {'/ph_planner': 'unconfigured'}
    assert state() == 'unconfigured'
    assert probe.spin_until(lambda: not odometry_readers(), 30.0)


def test_a_destroyed_node_leaves_the_graph(probe):
    """A destroyed lifecycle node is gone (rclpy's own kept its state machine and node)."""
    from tests.ros.conftest import Probe

    name = 'lc_gone_planner'
    node = PlannerNode(context=probe.context, cli_args=['--ros-args', '-r', f'__node:={name}'])
    node.trigger_deactivate()
    node.destroy_node()
    other = Probe('lc_observer')

    def names():
        return {n for n, _ in other.node.get_node_names_and_namespaces()}
    try:
        # the probe's node lives in the same participant: once it is seen, so would be ours
        assert other.spin_until(lambda: 'test_probe' in names(), 30.0), names()
        other.spin_for(0.5)
        assert name not in names(), names()
    finally:
        other.close()
    del node
