"""
uav-view over real DDS, read by a client written from Foxglove's protocol specification.

The client follows github.com/foxglove/ws-protocol docs/spec.md, not the bridge's code.
"""

import asyncio
import json
from pathlib import Path
import socket
import struct

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from uav_common import topics
from uav_common.procs import TCP_LISTEN, process_sockets

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / 'config' / 'foxglove' / 'paper_mission.json'
#: protobuf bytes of SceneEntity.id = 'uav' (field 3, length-delimited, 3 bytes)
UAV_ENTITY = b'\x1a\x03uav'
#: ... and SceneEntity.id = 'uav9/uav', a fleet vehicle's (its namespace in the id)
FLEET_ENTITY = b'\x1a\x08uav9/uav'


def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


async def _session(port, subprotocol, want, seconds=25.0):
    """Connect, subscribe to every channel, collect binary MESSAGE_DATA payloads per topic."""
    import websockets

    channels, got = {}, {}
    # close_timeout: the bridge's server (the Foxglove SDK's) does not always answer the close
    # frame, and websockets then waits its default 10 s per session before dropping the socket
    async with websockets.connect(f'ws://127.0.0.1:{port}', subprotocols=[subprotocol],
                                  max_size=None, close_timeout=1.0) as ws:
        assert ws.subprotocol == subprotocol
        loop = asyncio.get_running_loop()
        end = loop.time() + seconds
        while loop.time() < end and not want(channels, got):
            try:
                raw = await asyncio.wait_for(ws.recv(), 0.5)
            except asyncio.TimeoutError:
                continue
            if isinstance(raw, str):
                msg = json.loads(raw)
                if msg['op'] == 'advertise':
                    new = [c for c in msg['channels'] if c['id'] not in channels]
                    channels.update({c['id']: c for c in new})
                    await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                        {'id': c['id'], 'channelId': c['id']} for c in new]}))
            elif raw[0] == 0x01:                  # MESSAGE_DATA: op, sub id, log time, data
                sub, _log_time = struct.unpack_from('<IQ', raw, 1)
                topic = channels[sub]['topic']
                got.setdefault(topic, []).append(bytes(raw[13:]))
    return channels, got


def test_bridge_forwards_raw_cdr_with_ros2msg_schemas_and_a_scene(start_node, probe):
    port = _free_port()
    view = start_node('uav-view', '--port', port)
    assert view.wait_for_line(lambda line: f'ws://127.0.0.1:{port}' in line, 30.0), \
        view.output()
    # it binds loopback unless --host says otherwise (issue 15): every listening TCP socket of
    # the bridge (the public port and the SDK's own server behind it) is on 127.0.0.1
    listening = [(a, p) for proto, a, p, state in process_sockets(view.pid)
                 if proto == 'tcp' and state == TCP_LISTEN]
    assert (('127.0.0.1', int(port)) in listening and
            all(a == '127.0.0.1' for a, _ in listening)), listening
    node = probe.node
    odom_pub = node.create_publisher(Odometry, topics.ODOM, 10)
    path_pub = node.create_publisher(PathMsg, topics.PLANNED_PATH, 10)
    fleet_pub = node.create_publisher(Odometry, '/uav9/' + topics.ODOM, 10)   # a fleet vehicle

    def odom(k):
        m = Odometry()
        m.header.frame_id = 'map'
        m.header.stamp.sec = 100 + k
        m.pose.pose.position.x, m.pose.pose.position.y = 3.0 + k, -4.5
        m.pose.pose.orientation.w = 1.0
        m.twist.twist.linear.x = 40.0
        return m

    path = PathMsg()
    path.header.frame_id = 'map'
    for i in range(5):
        ps = PoseStamped()
        ps.pose.position.x, ps.pose.position.y = 10.0 * i, 2.0 * i
        ps.pose.orientation.w = 1.0
        path.poses.append(ps)

    ts = get_typestore(Stores.ROS2_JAZZY)
    results = {}
    for subprotocol in ('foxglove.sdk.v1', 'foxglove.websocket.v1'):
        k = 0

        def want(channels, got):
            nonlocal k
            odom_pub.publish(odom(k % 50))
            fleet_pub.publish(odom(k % 50))
            path_pub.publish(path)
            k += 1
            probe.spin_for(0.02)
            return all(len(got.get(t, [])) >= 3 for t in
                       ('/uav/odom', '/planned_path', '/uav_view/scene')) and \
                any(UAV_ENTITY in m and FLEET_ENTITY in m for m in got['/uav_view/scene'])

        results[subprotocol] = asyncio.run(_session(port, subprotocol, want))
    for subprotocol, (channels, got) in results.items():
        by_topic = {c['topic']: c for c in channels.values()}
        assert {'/uav/odom', '/planned_path', '/uav_view/scene'} <= set(got), \
            (subprotocol, sorted(got))
        odom_ch = by_topic['/uav/odom']
        assert (odom_ch['encoding'], odom_ch['schemaName'], odom_ch['schemaEncoding']) == \
            ('cdr', 'nav_msgs/msg/Odometry', 'ros2msg')
        # the schema is a complete ros2msg definition: a fresh typestore can build the type
        fresh = get_typestore(Stores.EMPTY)
        text = odom_ch['schema']
        first, *rest = text.split('=' * 80 + '\n')
        types = get_types_from_msg(first, 'nav_msgs/msg/Odometry')
        for section in rest:
            head, _, body = section.partition('\n')
            types.update(get_types_from_msg(body, head.removeprefix('MSG: ').strip()))
        fresh.register(types)
        for data in got['/uav/odom']:
            m = fresh.deserialize_cdr(data, 'nav_msgs/msg/Odometry')
            k = m.header.stamp.sec - 100
            assert (m.pose.pose.position.x, m.pose.pose.position.y) == (3.0 + k, -4.5)
            assert m.header.frame_id == 'map' and m.twist.twist.linear.x == 40.0
        p = ts.deserialize_cdr(got['/planned_path'][-1], 'nav_msgs/msg/Path')
        assert [(q.pose.position.x, q.pose.position.y) for q in p.poses] == \
            [(10.0 * i, 2.0 * i) for i in range(5)]
        scene = by_topic['/uav_view/scene']
        assert (scene['encoding'], scene['schemaName']) == ('protobuf', 'foxglove.SceneUpdate')
    # the scene drew the UAV once the bridge had decoded its odometry (the entity is there only
    # then), and the planned path entity carries a line (SceneEntity.lines is field 11: tag 'Z')
    for _, got in results.values():
        drawn = [m for m in got['/uav_view/scene'] if UAV_ENTITY in m]
        assert drawn and b'\x1a\x0cplanned_pathZ' in drawn[-1] and b'\x12\x03map' in drawn[-1]


async def _on_demand(port, probe, fast, publish, seconds=40.0):
    """Subscribe to ``fast``'s channel, then unsubscribe; return what was seen at each stage."""
    import websockets

    seen = {'advertised': False, 'taken_before': None, 'taken': False, 'data': 0,
            'released': False}
    channels = {}
    async with websockets.connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1'],
                                  max_size=None) as ws:
        loop = asyncio.get_running_loop()
        end = loop.time() + seconds
        stage = 'advertise'
        while loop.time() < end and stage != 'done':
            publish()
            try:
                raw = await asyncio.wait_for(ws.recv(), 0.05)
            except asyncio.TimeoutError:
                raw = None
            if isinstance(raw, str):
                msg = json.loads(raw)
                if msg['op'] == 'advertise':
                    channels.update({c['topic']: c['id'] for c in msg['channels']})
            elif raw is not None and raw[0] == 0x01:
                seen['data'] += 1
            if stage == 'advertise' and fast in channels and '/uav/odom' in channels and \
                    probe.node.count_subscribers('/uav/odom') >= 1:
                # the scene's topics are taken at once; a topic nobody watches is not
                seen['advertised'] = True
                seen['taken_before'] = probe.node.count_subscribers(fast)
                await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                    {'id': 7, 'channelId': channels[fast]}]}))
                stage = 'subscribed'
            elif stage == 'subscribed' and probe.node.count_subscribers(fast) >= 1 and \
                    seen['data'] >= 3:
                seen['taken'] = True
                await ws.send(json.dumps({'op': 'unsubscribe', 'subscriptionIds': [7]}))
                stage = 'unsubscribed'
            elif stage == 'unsubscribed' and probe.node.count_subscribers(fast) == 0:
                seen['released'] = True
                stage = 'done'
    return seen


def test_a_topic_is_taken_only_while_a_client_subscribes_to_it(start_node, probe):
    """Issue 15: a fast topic nobody watches must cost the bridge nothing (on demand)."""
    from std_msgs.msg import Header

    fast = '/view_test/fast'
    fast_pub = probe.node.create_publisher(Header, fast, 10)
    odom_pub = probe.node.create_publisher(Odometry, topics.ODOM, 10)
    port = _free_port()
    view = start_node('uav-view', '--port', port)
    assert view.wait_for_line(lambda line: f'ws://127.0.0.1:{port}' in line, 30.0), \
        view.output()

    def publish():
        fast_pub.publish(Header(frame_id='x'))
        odom_pub.publish(Odometry())
        probe.spin_for(0.005)

    seen = asyncio.run(_on_demand(port, probe, fast, publish))
    assert seen['advertised'] and seen['taken_before'] == 0, seen
    assert seen['taken'] and seen['data'] >= 3, seen
    assert seen['released'], seen


def test_layout_names_only_topics_the_stack_publishes():
    layout = json.loads(LAYOUT.read_text())
    known = {'/' + getattr(topics, n).lstrip('/') for n in dir(topics) if n.isupper()
             and isinstance(getattr(topics, n), str)} | {'/uav_view/scene'}
    named = set()
    for panel in layout['configById'].values():
        named |= set(panel.get('topics', {}))
        if 'topicPath' in panel:
            named.add(panel['topicPath'])
        named |= {p['value'].split('.')[0] for p in panel.get('paths', [])}
    assert named and named <= known, named - known
    panels = set()

    def walk(node):
        if isinstance(node, str):
            panels.add(node)
        else:
            walk(node['first'])
            walk(node['second'])

    walk(layout['layout'])
    assert panels == set(layout['configById'])


def test_bad_arguments_are_one_line(start_node, tmp_path):
    import subprocess
    import sys

    exe = Path(sys.executable).parent / 'uav-view'
    for args, what in ((['--port', '70000'], 'port'), (['--safety-radius', '-1'], 'safety'),
                       (['--bogus'], 'unrecognized')):
        out = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and what in out.stderr and 'Traceback' not in out.stderr
