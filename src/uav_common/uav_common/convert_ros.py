"""
Message <-> numpy converters shared by every node (the only place these layouts are coded).

Layouts
-------
- Pose yaw: a planar pose's heading ψ [rad] (REP-103: from +x, anticlockwise) is the
  quaternion (0, 0, sin ψ/2, cos ψ/2).
- ``planned_path/ph`` (std_msgs/Float64MultiArray): the exact PH quintic segments as Bézier
  control points, shape (n_segments, 6, 2), row-major; ``layout.dim`` labels are
  ``segments``, ``control_points``, ``xy``.
- ``interrupt_point`` (nav_msgs/Path): a replan request. ``header.stamp`` is the odometry
  stamp it was decided on; ``poses[0]`` is the detection pose (x, y, course as yaw) and its
  ``position.z`` the curvature flown there [1/m] (this is a planar stack: z is otherwise
  unused); ``poses[1:]`` are the via poses (none: straight to the goal), among them the
  interrupt point Q, whose ``position.z`` is 1 (0 for the other via poses; Dubins via poses
  may follow Q on its way back to the goal). The planner rebuilds exactly the path the
  avoider verified from it.
- ``tracker/errors`` and other flat records (std_msgs/Float64MultiArray): one row of named
  values; ``layout.dim[0].label`` holds the comma-separated names.
"""

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Quaternion
from nav_msgs.msg import Path
import numpy as np
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

#: ``position.z`` of the via pose that is the interrupt point Q in an ``interrupt_point``.
Q_MARK = 1.0


def yaw_to_quaternion(yaw):
    q = Quaternion()
    q.z = math.sin(0.5 * yaw)
    q.w = math.cos(0.5 * yaw)
    return q


def quaternion_to_yaw(q):
    """
    Return the yaw [rad] of a quaternion (any roll/pitch is ignored).

    NaN when a component is not finite (z = inf is not a yaw of 135 deg): every caller then
    refuses the message as non-finite.

    """
    if not math.isfinite(q.x + q.y + q.z + q.w):
        return math.nan
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def stamp_to_seconds(stamp):
    return stamp.sec + 1e-9 * stamp.nanosec


def seconds_to_stamp(seconds):
    t = Time()
    ns = int(round(seconds * 1e9))
    t.sec, t.nanosec = divmod(ns, 1_000_000_000)
    return t


def pose_stamped(x, y, yaw, stamp, frame_id='map'):
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.pose.position.x = float(x)
    msg.pose.position.y = float(y)
    msg.pose.orientation = yaw_to_quaternion(float(yaw))
    return msg


def pose_stamped_to_array(msg):
    """Return (x, y, yaw) of a PoseStamped as a float array."""
    p = msg.pose.position
    return np.array([p.x, p.y, quaternion_to_yaw(msg.pose.orientation)])


def odometry_to_state(msg):
    """
    Return (t, x, y, yaw, speed, yaw_rate) of a nav_msgs/Odometry.

    The speed is the norm of the body-frame linear twist; t is the header stamp [s].

    """
    p = msg.pose.pose.position
    v = msg.twist.twist.linear
    return np.array([stamp_to_seconds(msg.header.stamp), p.x, p.y,
                     quaternion_to_yaw(msg.pose.pose.orientation), math.hypot(v.x, v.y),
                     msg.twist.twist.angular.z])


def odometry_course(msg):
    """
    Return (t, x, y, course, ground_speed, yaw_rate) of a nav_msgs/Odometry.

    The course is the direction of the ground velocity: yaw + atan2(v_y, v_x) of the twist in
    the child frame (it differs from the body yaw by the crab angle under wind or sideslip).

    """
    p = msg.pose.pose.position
    v = msg.twist.twist.linear
    yaw = quaternion_to_yaw(msg.pose.pose.orientation)
    course = yaw + math.atan2(v.y, v.x) if (v.x or v.y) else yaw
    return (stamp_to_seconds(msg.header.stamp), p.x, p.y,
            math.atan2(math.sin(course), math.cos(course)), math.hypot(v.x, v.y),
            msg.twist.twist.angular.z)


def interrupt_message(stamp, start, curvature, via, frame_id='map', q_index=-1):
    """Build the ``interrupt_point`` nav_msgs/Path (layout in the module docstring)."""
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    first = pose_stamped(start[0], start[1], start[2], stamp, frame_id)
    first.pose.position.z = float(curvature)
    rest = [pose_stamped(x, y, h, stamp, frame_id)
            for x, y, h in np.asarray(via, dtype=float).reshape(-1, 3)]
    if rest:
        rest[q_index].pose.position.z = Q_MARK
    msg.poses = [first] + rest
    return msg


def interrupt_q(msg):
    """Return (x, y, heading) of an ``interrupt_point``'s Q (the detection pose when none)."""
    if not msg.poses:
        return None
    rest = msg.poses[1:]
    marked = [p for p in rest if p.pose.position.z == Q_MARK]
    pose = marked[0] if marked else (rest[-1] if rest else msg.poses[0])
    return pose_stamped_to_array(pose)


def interrupt_from_message(msg):
    """
    Return (stamp [s], start (3,), curvature [1/m], via (m, 3)) of an ``interrupt_point``.

    Raises
    ------
    ValueError
        No pose, or a non-finite value (named).

    """
    if not msg.poses:
        raise ValueError('interrupt_point has no pose; expected the detection pose first')
    poses = path_to_array(msg)
    curvature = float(msg.poses[0].pose.position.z)
    if not (np.all(np.isfinite(poses)) and math.isfinite(curvature)):
        raise ValueError(f'interrupt_point holds non-finite values: poses '
                         f'{poses.round(3).tolist()}, curvature {curvature!r}')
    return stamp_to_seconds(msg.header.stamp), poses[0], curvature, poses[1:]


def path_message(samples, stamp, frame_id='map'):
    """Build a nav_msgs/Path from an (N, >=3) array of x, y, heading rows."""
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    poses = []
    for x, y, yaw in np.asarray(samples, dtype=float)[:, :3]:
        poses.append(pose_stamped(x, y, yaw, stamp, frame_id))
    msg.poses = poses
    return msg


def refusal(msg, last_ns=None, min_poses=None, frame=None):
    """
    Return why a stamped message is not taken as the next one of its stream, or ''.

    A lockstep stream comes from one publisher; a stranger's message, such as
    ``uav-topic pub planned_path nav_msgs/msg/Path '{}'``, breaks the pairing of the streams
    (the tracker pairs each planned_path with its exact segments) unless it is refused.
    Refused: no frame_id, a frame other than ``frame`` (None: any), a stamp older than
    ``last_ns`` (ns; None: no stamp rule), fewer than ``min_poses`` poses (a path).
    """
    stamp = msg.header.stamp
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    if last_ns is not None and ns < last_ns:
        return f'stamp {ns * 1e-9:.3f} s is older than the last one taken ({last_ns * 1e-9:.3f} s)'
    if min_poses is not None and len(msg.poses) < min_poses:
        return f'{len(msg.poses)} poses (at least {min_poses} expected)'
    have = msg.header.frame_id
    if not have:
        return 'no frame_id'
    if frame is not None and have != frame:
        return f'frame {have!r} is not {frame!r}'
    return ''


def path_to_array(msg):
    """Return the (N, 3) array of x, y, yaw of a nav_msgs/Path."""
    out = np.empty((len(msg.poses), 3))
    for i, ps in enumerate(msg.poses):
        out[i] = pose_stamped_to_array(ps)
    return out


def array_to_multiarray(array, labels):
    """Pack an n-d float array into Float64MultiArray with one label per dimension."""
    array = np.ascontiguousarray(array, dtype=float)
    if array.ndim != len(labels):
        raise ValueError(f'labels={labels!r} does not match an array of shape {array.shape}')
    msg = Float64MultiArray()
    stride = array.size
    dims = []
    for label, size in zip(labels, array.shape, strict=True):
        dims.append(MultiArrayDimension(label=label, size=int(size), stride=int(stride)))
        stride = stride // size if size else 0
    msg.layout.dim = dims
    msg.data = array.ravel().tolist()
    return msg


def multiarray_to_array(msg, labels=None):
    """
    Unpack a Float64MultiArray to an n-d array; check the labels when given.

    Raises
    ------
    ValueError
        The labels or the sizes do not match the data.

    """
    shape = tuple(d.size for d in msg.layout.dim)
    got = [d.label for d in msg.layout.dim]
    if labels is not None and got != list(labels):
        raise ValueError(f'layout labels {got} are not the expected {list(labels)}')
    data = np.asarray(msg.data, dtype=float)
    if int(np.prod(shape)) != data.size:
        raise ValueError(f'layout {shape} does not hold {data.size} values')
    return data.reshape(shape)


PH_SEGMENT_LABELS = ('segments', 'control_points', 'xy')


def segments_to_msg(control_points, stamp=None, frame_id='map'):
    """
    Pack PH control points, shape (n, 6, 2), as ``planned_path/ph``: a stamped nav_msgs/Path.

    Pose 6 k + j is the control point P_j of segment k (position x, y; z 0, identity
    orientation); the header is the plan's (the stamp and frame of its ``planned_path``), so a
    reader pairs nothing by counting.
    """
    cp = np.asarray(control_points, dtype=float)
    if cp.ndim != 3 or cp.shape[1:] != (6, 2):
        raise ValueError(f'control_points must have shape (n, 6, 2), got {cp.shape}')
    msg = Path()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    poses = []
    for x, y in cp.reshape(-1, 2):
        ps = PoseStamped()
        ps.header = msg.header
        ps.pose.position.x, ps.pose.position.y = float(x), float(y)
        ps.pose.orientation.w = 1.0
        poses.append(ps)
    msg.poses = poses
    return msg


def msg_to_segments(msg):
    """
    Unpack ``planned_path/ph`` into control points, shape (n, 6, 2).

    Takes the stamped nav_msgs/Path of :func:`segments_to_msg`, and the Float64MultiArray
    (labels ``segments, control_points, xy``) of bags written before the segments had a
    header.

    Raises
    ------
    ValueError
        Not 6 n poses (n >= 1), or non-finite coordinates.

    """
    if not hasattr(msg, 'poses'):
        cp = multiarray_to_array(msg, PH_SEGMENT_LABELS)
        if cp.shape[1:] != (6, 2):
            raise ValueError(f'PH segments must have shape (n, 6, 2), got {cp.shape}')
        return cp
    n = len(msg.poses)
    if n == 0 or n % 6:
        raise ValueError(f'PH segments need 6 control points each: {n} poses')
    cp = np.array([(p.pose.position.x, p.pose.position.y) for p in msg.poses],
                  dtype=float).reshape(-1, 6, 2)
    if not np.all(np.isfinite(cp)):
        raise ValueError('PH control points must be finite')
    return cp


def record_to_msg(names, values):
    """Pack one row of named values (e.g. tracking errors) into a Float64MultiArray."""
    msg = array_to_multiarray(np.asarray([values], dtype=float)[0], [','.join(names)])
    return msg


def msg_to_record(msg):
    """Return a dict of the named values packed by :func:`record_to_msg`."""
    names = msg.layout.dim[0].label.split(',')
    return dict(zip(names, msg.data, strict=True))
