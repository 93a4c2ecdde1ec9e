"""
``uav-view``: a live Foxglove bridge for the stack (Foxglove WebSocket protocol, foxglove-sdk).

- Every topic of the ROS graph, also ones that appear later, is advertised and forwarded as it
  arrives: the raw CDR bytes of an rclpy raw subscription, untouched, on a channel with
  message encoding ``cdr`` and the topic's ``ros2msg`` schema (the same text an MCAP bag
  carries), so Foxglove's own ROS panels (Plot, Raw Messages, 3D for nav_msgs/Path) decode
  them. A topic is subscribed while a client subscribes to its channel (and always the ones
  the scene is drawn from), so a fast topic nobody watches costs nothing.
- One more channel, ``/uav_view/scene`` (foxglove.SceneUpdate, frame ``map``): the planned
  path, the flown track, the UAV and each obstacle with their safety circles, the interrupt
  point Q, and the avoider's free heading bands as green sectors around the UAV.

It binds 127.0.0.1 unless ``--host`` says otherwise and prints the URL to open. ``uav-mission
--view [PORT]`` starts it beside the nodes. The layout ``config/foxglove/paper_mission.json``
shows the scene and the paper's figures 4-7 live, and opens a recorded bag too.
"""

import argparse
import math
import sys
import time

import numpy as np

#: Channel of the scene built here.
SCENE_TOPIC = '/uav_view/scene'
#: [s] between two graph discoveries and between two scene updates.
DISCOVERY_PERIOD_S = 1.0
SCENE_PERIOD_S = 0.2
#: Flown track: one point in TRACK_STRIDE odometry messages, at most TRACK_MAX points kept.
TRACK_STRIDE = 5
TRACK_MAX = 20000
#: [m] radius at which the heading band sectors are drawn around the UAV.
BAND_RADIUS_M = 60.0
#: [rad] angular step of the sector triangles.
SECTOR_STEP = math.radians(5.0)


def circle_points(x, y, r, n=48):
    """(n, 2) points of a circle of radius ``r`` about (x, y) (a closed loop without repeat)."""
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.stack([x + r * np.cos(a), y + r * np.sin(a)], axis=1)


def sector_triangles(x, y, course, sense, lo, hi, radius=BAND_RADIUS_M, step=SECTOR_STEP):
    """
    Triangles (k, 3, 2) of the sector of final courses ``course + delta`` for delta in [lo, hi].

    ``sense`` is the turn sense of the band (+1 anticlockwise): a clockwise band lists its
    course changes from 0 downwards, so the sector spans min..max either way.

    """
    a0, a1 = sorted((lo, hi))
    n = max(1, int(math.ceil((a1 - a0) / step)))
    a = course + np.linspace(a0, a1, n + 1)
    rim = np.stack([x + radius * np.cos(a), y + radius * np.sin(a)], axis=1)
    centre = np.broadcast_to([x, y], (n, 2))
    return np.stack([centre, rim[:-1], rim[1:]], axis=1)


class SceneState:
    """What the scene shows, updated from the decoded messages (pure: no ROS, no foxglove)."""

    def __init__(self, safety_radius):
        self.safety_radius = float(safety_radius)
        self.path = None              # (n, 2) planned path
        self.uav = None               # (x, y, course)
        self.track = []               # [(x, y)]
        self._odom_count = 0
        self.obstacles = np.zeros((0, 3))   # x, y, radius
        self.q = None                 # (x, y) of the last interrupt point Q
        self.bands = []               # [(sense, lo, hi)] free bands of the last decision

    def on_odom(self, x, y, course):
        if not all(math.isfinite(v) for v in (x, y, course)):
            return
        self.uav = (x, y, course)
        if self._odom_count % TRACK_STRIDE == 0:
            self.track.append((x, y))
            if len(self.track) > TRACK_MAX:
                del self.track[:len(self.track) - TRACK_MAX]
        self._odom_count += 1

    def on_path(self, xy):
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        self.path = xy[np.all(np.isfinite(xy), axis=1)]

    def on_obstacles(self, rows):
        rows = np.asarray(rows, dtype=float).reshape(-1, 3)
        self.obstacles = rows[np.all(np.isfinite(rows), axis=1)]


#: Colours (r, g, b) of the vehicles of a fleet, in namespace order (the first is the single
#: vehicle's red).
VEHICLE_COLOURS = ((0.84, 0.15, 0.16), (0.58, 0.40, 0.74), (0.55, 0.34, 0.29),
                   (0.89, 0.47, 0.76), (0.50, 0.50, 0.50), (0.74, 0.74, 0.13),
                   (0.09, 0.75, 0.81), (0.12, 0.47, 0.71))


def build_scene(state, stamp_ns):
    """
    Return the foxglove SceneUpdate of ``state`` (entities with fixed ids, replaced).

    ``state`` is one :class:`SceneState` or, for a fleet, {namespace: SceneState}: each
    vehicle's entities then carry its namespace (``uav1/uav``, ``uav1/planned_path``, ...; the
    root namespace '' keeps the plain ids) and its own colour; the obstacles and Q are drawn
    from the root state (the world's feed).
    """
    states = state if isinstance(state, dict) else {'': state}
    from foxglove.messages import (
        Color,
        LinePrimitive,
        LinePrimitiveLineType,
        Point3,
        Pose,
        Quaternion,
        SceneEntity,
        SceneUpdate,
        SpherePrimitive,
        Timestamp,
        TriangleListPrimitive,
        Vector3,
    )

    ts = Timestamp(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)
    ident = Pose(position=Vector3(x=0.0, y=0.0, z=0.0),
                 orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))

    def line(xy, color, kind=LinePrimitiveLineType.LineStrip, thickness=2.0):
        return LinePrimitive(type=kind, pose=ident, thickness=thickness, scale_invariant=True,
                             points=[Point3(x=float(p[0]), y=float(p[1]), z=0.0) for p in xy],
                             color=color)

    def sphere(x, y, d, color):
        return SpherePrimitive(pose=Pose(position=Vector3(x=float(x), y=float(y), z=0.0),
                                         orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
                               size=Vector3(x=d, y=d, z=d), color=color)

    blue = Color(r=0.12, g=0.47, b=0.71, a=1.0)
    green = Color(r=0.17, g=0.63, b=0.17, a=1.0)
    orange = Color(r=1.0, g=0.5, b=0.05, a=1.0)
    entities = []

    def entity(ident_, **kw):
        entities.append(SceneEntity(timestamp=ts, frame_id='map', id=ident_, **kw))

    for k, ns in enumerate(sorted(states)):
        v = states[ns]
        prefix = f'{ns.strip("/")}/' if ns.strip('/') else ''
        r, g, b = VEHICLE_COLOURS[k % len(VEHICLE_COLOURS)]
        red = Color(r=r, g=g, b=b, a=1.0)
        entity(prefix + 'planned_path', lines=[line(v.path, blue)]
               if v.path is not None and len(v.path) > 1 else [])
        entity(prefix + 'flown_track', lines=[line(v.track, red, thickness=1.5)]
               if len(v.track) > 1 else [])
        if v.uav is None:
            continue
        x, y, course = v.uav
        nose = (x + 3 * v.safety_radius * math.cos(course),
                y + 3 * v.safety_radius * math.sin(course))
        entity(prefix + 'uav', spheres=[sphere(x, y, 2.0, red)],
               lines=[line(circle_points(x, y, v.safety_radius), red,
                           LinePrimitiveLineType.LineLoop),
                      line([(x, y), nose], red)])
        tris = [t for s, lo, hi in v.bands
                for t in sector_triangles(x, y, course, s, lo, hi)]
        entity(prefix + 'free_bands', triangles=[TriangleListPrimitive(
            pose=ident, color=Color(r=0.17, g=0.63, b=0.17, a=0.25),
            points=[Point3(x=float(p[0]), y=float(p[1]), z=-0.1)
                    for tri in tris for p in tri])] if tris else [])
        if prefix and v.q is not None:
            entity(prefix + 'interrupt_point', spheres=[sphere(v.q[0], v.q[1], 6.0, green)])
    state = states.get('', SceneState(next(iter(states.values())).safety_radius)
                       if states else SceneState(0.0))
    obstacle_lines, obstacle_spheres = [], []
    for ox, oy, r in state.obstacles:
        obstacle_spheres.append(sphere(ox, oy, 2.0 * r, Color(r=1.0, g=0.5, b=0.05, a=0.35)))
        obstacle_lines.append(line(circle_points(ox, oy, r + state.safety_radius), orange,
                                   LinePrimitiveLineType.LineLoop))
    entity('obstacles', spheres=obstacle_spheres, lines=obstacle_lines)
    entity('interrupt_point', spheres=[sphere(state.q[0], state.q[1], 6.0, green)]
           if state.q is not None else [])
    return SceneUpdate(entities=entities)


#: The Foxglove SDK's subprotocol, and the original name of the same protocol, which clients
#: written against the ws-protocol specification still ask for (identical messages).
SDK_SUBPROTOCOL = 'foxglove.sdk.v1'
LEGACY_SUBPROTOCOL = 'foxglove.websocket.v1'


def _read_headers(sock, limit=65536):
    """Read an HTTP header block (up to the blank line); return (head, rest) or None."""
    data = b''
    while b'\r\n\r\n' not in data:
        chunk = sock.recv(4096)
        if not chunk or len(data) > limit:
            return None
        data += chunk
    head, _, rest = data.partition(b'\r\n\r\n')
    return head + b'\r\n\r\n', rest


def rename_subprotocol(head, old, new):
    """Replace subprotocol ``old`` by ``new`` in the Sec-WebSocket-Protocol header of ``head``."""
    lines = head.split(b'\r\n')
    for i, line in enumerate(lines):
        name, sep, value = line.partition(b':')
        if sep and name.strip().lower() == b'sec-websocket-protocol':
            items = [v.strip() for v in value.split(b',')]
            if old.encode() in items and new.encode() not in items:
                items = [new.encode() if v == old.encode() else v for v in items]
                lines[i] = name + b': ' + b', '.join(items)
                return b'\r\n'.join(lines), True
    return head, False


class SubprotocolProxy:
    """
    Accept both names of the Foxglove WebSocket protocol on one port.

    foxglove-sdk (like foxglove_bridge 3 on Jazzy) answers only ``foxglove.sdk.v1``, the new
    name of ``foxglove.websocket.v1``, whose messages are the same. This TCP proxy listens on
    the public address, renames a legacy request to the SDK's name for the SDK server on a
    loopback port, renames the answer back, then copies bytes both ways untouched.
    """

    def __init__(self, host, port, target_port):
        import socket
        import threading

        self._socket = socket
        self._threading = threading
        self.server = socket.create_server((host, port), reuse_port=False)
        self.port = self.server.getsockname()[1]
        self.target = ('127.0.0.1', target_port)
        self._stop = False
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while not self._stop:
            try:
                client, _ = self.server.accept()
            except OSError:
                return
            self._threading.Thread(target=self._serve, args=(client,), daemon=True).start()

    def _serve(self, client):
        upstream = None
        try:
            got = _read_headers(client)
            if got is None:
                return
            head, rest = got
            head, legacy = rename_subprotocol(head, LEGACY_SUBPROTOCOL, SDK_SUBPROTOCOL)
            upstream = self._socket.create_connection(self.target)
            upstream.sendall(head + rest)
            got = _read_headers(upstream)
            if got is None:
                return
            head, rest = got
            if legacy:
                head, _ = rename_subprotocol(head, SDK_SUBPROTOCOL, LEGACY_SUBPROTOCOL)
            client.sendall(head + rest)
            pump = self._threading.Thread(target=self._copy, args=(upstream, client),
                                          daemon=True)
            pump.start()
            self._copy(client, upstream)
            pump.join(timeout=5.0)
        except OSError:
            pass
        finally:
            for sock in (client, upstream):
                if sock is not None:
                    sock.close()

    def _copy(self, src, dst):
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                dst.sendall(data)
        except OSError:
            pass
        finally:
            for sock in (src, dst):
                try:
                    sock.shutdown(self._socket.SHUT_RDWR)
                except OSError:
                    pass

    def close(self):
        self._stop = True
        self.server.close()


def _parser():
    p = argparse.ArgumentParser(
        prog='uav-view',
        description='Live Foxglove bridge: forwards every ROS topic (raw CDR, ros2msg schema) '
                    'to the Foxglove WebSocket protocol and publishes a scene '
                    f'({SCENE_TOPIC}: paths, track, UAV and obstacles with their safety '
                    'circles, interrupt point, free heading bands). Open Foxglove, "Open '
                    'connection", Foxglove WebSocket, the URL it prints; load the layout '
                    'config/foxglove/paper_mission.json.',
        epilog='Runs until SIGINT/SIGTERM. DDS stays on loopback unless '
               'ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise.')
    p.add_argument('--host', default='127.0.0.1',
                   help='address to bind the WebSocket server (default 127.0.0.1, loopback)')
    p.add_argument('--port', type=int, default=8765, help='TCP port (default 8765; 0: any)')
    p.add_argument('--safety-radius', type=float, default=5.0,
                   help='R_s drawn around the UAV and added to each obstacle radius [m] '
                        '(default 5)')
    p.add_argument('--duration', type=float, default=None,
                   help='stop after this many seconds (default: run until a signal)')
    return p


def main(argv=None):
    args, ros_args = _parser().parse_known_args(argv)
    if not (0 <= args.port <= 65535):
        print(f'uav-view: error: --port {args.port} must be in [0, 65535]', file=sys.stderr)
        return 2
    if not (math.isfinite(args.safety_radius) and args.safety_radius >= 0):
        print(f'uav-view: error: --safety-radius {args.safety_radius} must be >= 0 [m]',
              file=sys.stderr)
        return 2
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        print(f'uav-view: error: --duration {args.duration} must be > 0 [s]', file=sys.stderr)
        return 2
    if ros_args and '--ros-args' not in ros_args:
        print(f'uav-view: error: unrecognized arguments: {" ".join(ros_args)}', file=sys.stderr)
        return 2
    import foxglove

    from uav_bringup.cli_common import init_ros, make_executor, spin_until
    from uav_bringup.view_ros import Demand, ViewNode

    try:       # the SDK on a private loopback port, both protocol names on the public one
        demand = Demand()
        server = foxglove.start_server(name='uav-view', host='127.0.0.1', port=0,
                                       server_listener=demand)
    except Exception as err:  # noqa: BLE001 - the SDK raises its own error types
        print(f'uav-view: error: cannot start the Foxglove server: {err}', file=sys.stderr)
        return 2
    try:
        proxy = SubprotocolProxy(args.host, args.port, server.port)
    except OSError as err:
        server.stop()
        print(f'uav-view: error: cannot listen on {args.host}:{args.port}: {err}',
              file=sys.stderr)
        return 2
    init_ros(ros_args or None)
    node = ViewNode(args.safety_radius, demand)
    executor = make_executor(node)
    print(f'uav-view: Foxglove WebSocket at ws://{args.host}:{proxy.port} '
          f'(Foxglove: Open connection > Foxglove WebSocket; layout '
          f'config/foxglove/paper_mission.json)', flush=True)
    end = None if args.duration is None else time.monotonic() + args.duration
    try:
        spin_until(executor, lambda: end is not None and time.monotonic() >= end)
    except KeyboardInterrupt:
        pass
    finally:
        print(f'uav-view: forwarded {node.forwarded} messages on {len(node.channels)} '
              'topics', flush=True)
        executor.shutdown()
        node.destroy_node()
        proxy.close()
        server.stop()
        import rclpy

        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
