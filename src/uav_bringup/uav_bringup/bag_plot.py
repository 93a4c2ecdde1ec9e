"""
``uav-bag plot``: the paper's figures 3-8 from a mission bag, as six PNG files.

Decoding uses the ``rosbags`` typestore (no rclpy), so it works offline on any machine with the
Python dependencies. The topics read, by their names in :mod:`uav_common.topics`:

- ``planned_path`` (nav_msgs/Path): the first message is the planned path, the last one (when
  there are several) the replanned path;
- ``uav/odom`` (nav_msgs/Odometry): the flown path, timed by ``header.stamp``;
- ``obstacles`` (sensor_msgs/PointCloud2, decoded by
  :func:`uav_common.obstacles_ros.cloud_to_obstacles`): the obstacle tracks;
- ``interrupt_point`` (nav_msgs/Path: detection pose, via poses, Q the one with z = 1): the
  interrupt point Q; the detection point is the UAV position (odometry interpolated linearly)
  at the interrupt's ``header.stamp``;
- ``tracker/errors`` (std_msgs/Float64MultiArray of :func:`uav_common.convert_ros.record_to_msg`,
  names from ``layout.dim[0].label``): t, x_e, y_e, psi_e, omega for figures 4-7.

Times on the figures are message stamps (simulated time), not the bag's receive times.

Figures (paper section 5): fig3 planning (planned, replanned and flown paths, obstacle track,
its safety circle at the closest approach, detection and interrupt points); fig4 x_e(t);
fig5 y_e(t); fig6 heading error psi_e(t); fig7 control input omega(t); fig8 path-tracking
overlay, whole mission and zoomed on the replanning. The safety circle's radius is the
obstacle's radius plus ``safety_radius`` (the avoider's R_s; the paper gives no value, ERRATA
section 2.3).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from uav_common import topics
from uav_common.convert_ros import msg_to_record, quaternion_to_yaw
from uav_common.obstacles_ros import cloud_to_obstacles

#: Default safety radius R_s [m] added to the obstacle radius (vo_avoider's default).
DEFAULT_SAFETY_RADIUS = 5.0
#: Default half width [m] of figure 8's zoomed panel.
DEFAULT_ZOOM = 80.0
FIGURE_NAMES = ('fig3_planning', 'fig4_x_error', 'fig5_y_error', 'fig6_heading_error',
                'fig7_control_input', 'fig8_path_tracking')
ERROR_COLUMNS = ('t', 'x_e', 'y_e', 'psi_e', 'omega')


def _stamp(header):
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


@dataclass(frozen=True, eq=False)
class MissionData:
    """
    The arrays of a mission bag that the figures use.

    Attributes
    ----------
    paths : tuple of ndarray, shape (n_i, 3)
        Every ``planned_path`` message in bag order: x [m], y [m], yaw [rad] rows.
    odom : ndarray, shape (m, 4)
        t [s], x [m], y [m], yaw [rad] of each odometry message.
    obstacles : ndarray, shape (k, 5)
        t [s], id, x [m], y [m], radius [m] of every obstacle row of every cloud.
    interrupts : ndarray, shape (p, 3)
        t [s], x [m], y [m] of each interrupt point.
    errors : dict of str to ndarray
        Each named column of ``tracker/errors`` (t [s], x_e [m], y_e [m], psi_e [rad],
        s [m], omega [rad/s]).

    """

    paths: tuple
    odom: np.ndarray
    obstacles: np.ndarray
    interrupts: np.ndarray
    errors: dict


def _name(topic):
    return topic if topic.startswith('/') else '/' + topic


def load_mission(bag):
    """
    Read the mission topics of a bag with the rosbags typestore.

    Raises
    ------
    ValueError
        The bag cannot be read, or a tracker record has names that differ between messages.

    """
    from uav_bringup.bag_info import check_bag
    bag = check_bag(bag)
    store = get_typestore(Stores.ROS2_JAZZY)
    wanted = {_name(t) for t in (topics.PLANNED_PATH, topics.ODOM, topics.OBSTACLES,
                                 topics.INTERRUPT_POINT, topics.TRACKING_ERROR)}
    paths, odom, obstacles, interrupts, rows = [], [], [], [], []
    names = None
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, _, data in reader.messages(connections=conns):
            msg = store.deserialize_cdr(data, conn.msgtype)
            topic = conn.topic
            if topic == _name(topics.PLANNED_PATH):
                paths.append(np.array([[p.pose.position.x, p.pose.position.y,
                                        quaternion_to_yaw(p.pose.orientation)]
                                       for p in msg.poses]).reshape(-1, 3))
            elif topic == _name(topics.ODOM):
                p = msg.pose.pose
                odom.append((_stamp(msg.header), p.position.x, p.position.y,
                             quaternion_to_yaw(p.orientation)))
            elif topic == _name(topics.OBSTACLES):
                arr, _ = cloud_to_obstacles(msg)
                t = _stamp(msg.header)
                obstacles.extend((t, float(r['id']), r['x'], r['y'], r['radius']) for r in arr)
            elif topic == _name(topics.INTERRUPT_POINT):
                rest = msg.poses[1:]
                if rest:            # Q is the via pose marked z = 1 (else the last one)
                    marked = [p for p in rest if p.pose.position.z == 1.0]
                    q = (marked[0] if marked else rest[-1]).pose.position
                    interrupts.append((_stamp(msg.header), q.x, q.y))
                elif msg.poses:     # straight back to the goal: Q is the detection pose
                    q = msg.poses[0].pose.position
                    interrupts.append((_stamp(msg.header), q.x, q.y))
            else:
                record = msg_to_record(msg)
                if names is None:
                    names = list(record)
                elif list(record) != names:
                    raise ValueError(f'tracker/errors names changed from {names} to '
                                     f'{list(record)}')
                rows.append([record[n] for n in names])
    errors = {}
    if names is not None:
        table = np.asarray(rows, dtype=float).reshape(-1, len(names))
        errors = {n: table[:, i].copy() for i, n in enumerate(names)}
    return MissionData(tuple(paths), np.asarray(odom, dtype=float).reshape(-1, 4),
                       np.asarray(obstacles, dtype=float).reshape(-1, 5),
                       np.asarray(interrupts, dtype=float).reshape(-1, 3), errors)


def _uav_at(odom, t):
    """Return the UAV position [m] at time ``t`` [s], interpolating odometry; None if none."""
    if odom.shape[0] == 0:
        return None
    return np.array([np.interp(t, odom[:, 0], odom[:, 1]), np.interp(t, odom[:, 0], odom[:, 2])])


def figure_data(mission, safety_radius=DEFAULT_SAFETY_RADIUS, zoom=DEFAULT_ZOOM):
    """
    Return the data each figure plots, as arrays (what the tests compare with the bag).

    Returns
    -------
    dict
        ``fig3_planning``: planned, replanned, flown (n, 2) [m]; tracks {id: (k, 2)} [m];
        circles {id: (x, y, radius)} [m] at each obstacle's closest approach, with
        closest_uav {id: (x, y)}; detection and interrupt (2,) [m] or None.
        ``fig4_x_error``, ``fig5_y_error``, ``fig6_heading_error``, ``fig7_control_input``:
        t [s] and the value (x_e [m], y_e [m], psi_e [rad], omega [rad/s]).
        ``fig8_path_tracking``: planned, replanned, flown and the zoom window
        (xlim, ylim) [m].

    Raises
    ------
    ValueError
        safety_radius < 0 or zoom <= 0.

    """
    if not safety_radius >= 0.0:
        raise ValueError(f'safety_radius must be >= 0 [m], got {safety_radius}')
    if not zoom > 0.0:
        raise ValueError(f'zoom must be > 0 [m], got {zoom}')
    empty = np.empty((0, 2))
    planned = mission.paths[0][:, :2] if mission.paths else empty
    replanned = mission.paths[-1][:, :2] if len(mission.paths) > 1 else empty
    flown = mission.odom[:, 1:3]
    tracks, circles, closest = {}, {}, {}
    obs = mission.obstacles
    for oid in np.unique(obs[:, 1]) if obs.size else []:
        rows = obs[obs[:, 1] == oid]
        key = int(oid)
        tracks[key] = rows[:, 2:4].copy()
        if mission.odom.shape[0]:
            uav = np.column_stack([np.interp(rows[:, 0], mission.odom[:, 0], mission.odom[:, 1]),
                                   np.interp(rows[:, 0], mission.odom[:, 0], mission.odom[:, 2])])
            k = int(np.argmin(np.hypot(*(uav - rows[:, 2:4]).T)))
            circles[key] = (rows[k, 2], rows[k, 3], rows[k, 4] + safety_radius)
            closest[key] = (uav[k, 0], uav[k, 1])
    detection = interrupt = None
    decisions = []          # (detection point, Q) of every interrupt, in order
    for t_q, qx, qy in mission.interrupts:
        decisions.append((_uav_at(mission.odom, t_q), np.array([qx, qy])))
    if decisions:
        detection, interrupt = decisions[0]
    middle = [p[:, :2] for p in mission.paths[1:-1]]
    centre = detection if detection is not None else (
        flown[len(flown) // 2] if len(flown) else np.zeros(2))
    xlim = (centre[0] - zoom, centre[0] + zoom)
    ylim = (centre[1] - zoom, centre[1] + zoom)
    err = mission.errors
    t = err.get('t', np.empty(0))

    def col(name):
        return err.get(name, np.full(t.shape, np.nan) if name != 't' else t)

    return {
        'fig3_planning': {'planned': planned, 'replanned': replanned, 'flown': flown,
                          'tracks': tracks, 'circles': circles, 'closest_uav': closest,
                          'detection': detection, 'interrupt': interrupt,
                          'decisions': decisions, 'intermediate': middle},
        'fig4_x_error': {'t': t, 'x_e': col('x_e')},
        'fig5_y_error': {'t': t, 'y_e': col('y_e')},
        'fig6_heading_error': {'t': t, 'psi_e': col('psi_e')},
        'fig7_control_input': {'t': t, 'omega': col('omega')},
        'fig8_path_tracking': {'planned': planned, 'replanned': replanned, 'flown': flown,
                               'xlim': xlim, 'ylim': ylim},
    }


def _paths_axes(ax, d, with_markers):
    if len(d['planned']):
        ax.plot(*d['planned'].T, '-', color='tab:blue', lw=1.5, label='planned path')
    for j, p in enumerate(d.get('intermediate', [])):
        ax.plot(*p.T, '--', color='tab:gray', lw=0.8,
                label='earlier replanned paths' if j == 0 else None)
    if len(d['replanned']):
        ax.plot(*d['replanned'].T, '--', color='tab:green', lw=1.5, label='replanned path')
    if len(d['flown']):
        ax.plot(*d['flown'].T, '-', color='tab:red', lw=1.0, label='flown path (uav/odom)')
    if with_markers:
        import matplotlib.patches as mpatches
        for i, (oid, track) in enumerate(sorted(d['tracks'].items())):
            ax.plot(*track.T, ':', color='k', lw=1.0,
                    label='obstacle track' if i == 0 else None, gid=f'track{oid}')
            if oid in d['circles']:
                cx, cy, r = d['circles'][oid]
                ax.add_patch(mpatches.Circle((cx, cy), r, fill=False, color='tab:orange',
                                             lw=1.5, gid=f'circle{oid}',
                                             label='safety circle at closest approach'
                                             if i == 0 else None))
                ux, uy = d['closest_uav'][oid]
                ax.plot([ux], [uy], 'x', color='tab:orange', ms=7,
                        label='UAV at closest approach' if i == 0 else None)
        decisions = d.get('decisions') or ([(d['detection'], d['interrupt'])]
                                           if d['interrupt'] is not None else [])
        for j, (det, q) in enumerate(decisions):
            if det is not None:
                ax.plot(*np.reshape(det, (2, 1)), 'o', color='tab:purple', ms=7,
                        label='detection point' if j == 0 else None)
                if len(decisions) > 1:
                    ax.annotate(str(j + 1), np.reshape(det, 2), textcoords='offset points',
                                xytext=(5, -10), color='tab:purple', fontsize=8)
            if q is not None and (det is None or np.hypot(*(q - det)) > 1e-6):
                ax.plot(*np.reshape(q, (2, 1)), '*', color='tab:brown', ms=12,
                        label='interrupt point Q' if j == 0 else None)
                if len(decisions) > 1:
                    ax.annotate(str(j + 1), np.reshape(q, 2), textcoords='offset points',
                                xytext=(6, 4), color='tab:brown', fontsize=8)
    ax.set_xlabel('x (east) [m]')
    ax.set_ylabel('y (north) [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)


def build_figures(data):
    """
    Draw the six figures from :func:`figure_data`; return {name: matplotlib Figure}.

    Every curve carries a ``label`` (the legend text) so that tests can find it.

    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    figs = {}
    fig, ax = plt.subplots(figsize=(7.5, 7.0), constrained_layout=True)
    _paths_axes(ax, data['fig3_planning'], with_markers=True)
    ax.set_title('Fig. 3  UAV planning trajectory based on PH curves')
    ax.legend(loc='best', fontsize=8)
    figs['fig3_planning'] = fig

    series = (('fig4_x_error', 'x_e', 'along-track error $x_e$ [m]', 'Fig. 4  $x_e$ error'),
              ('fig5_y_error', 'y_e', 'cross-track error $y_e$ [m]', 'Fig. 5  $y_e$ error'),
              ('fig6_heading_error', 'psi_e', r'heading error $\psi_e$ [rad]',
               r'Fig. 6  heading (drift-angle) error $\psi_e$'),
              ('fig7_control_input', 'omega', r'yaw-rate command $\omega$ [rad/s]',
               r'Fig. 7  control input $\omega$'))
    for name, key, ylabel, title in series:
        fig, ax = plt.subplots(figsize=(7.5, 3.8), constrained_layout=True)
        d = data[name]
        ax.plot(d['t'], d[key], '-', color='tab:blue', lw=1.2, label=key)
        ax.axhline(0.0, color='k', lw=0.6)
        if key == 'omega' and len(d['t']) > 1:   # the largest command step (issue 18)
            steps = np.abs(np.diff(np.asarray(d[key], dtype=float)))
            k = int(np.nanargmax(steps))
            ax.annotate(f'largest step {steps[k]:.3f} rad/s', (d['t'][k + 1], d[key][k + 1]),
                        textcoords='offset points', xytext=(10, 10), fontsize=8,
                        arrowprops={'arrowstyle': '->', 'color': 'tab:red'})
        ax.set_xlabel('time t [s]')
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        figs[name] = fig

    d = data['fig8_path_tracking']
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11.0, 5.5), constrained_layout=True)
    _paths_axes(ax0, d, with_markers=False)
    ax0.set_title('Fig. 8  path tracking: whole mission')
    ax0.legend(loc='best', fontsize=8)
    _paths_axes(ax1, d, with_markers=False)
    ax1.set_xlim(*d['xlim'])
    ax1.set_ylim(*d['ylim'])
    ax1.set_aspect('equal', adjustable='box')
    ax1.set_title('zoom on the replanning (detection point)')
    figs['fig8_path_tracking'] = fig
    return figs


def plot_bag(bag, out_dir, safety_radius=DEFAULT_SAFETY_RADIUS, zoom=DEFAULT_ZOOM, dpi=120):
    """
    Write the six PNG files of a mission bag into ``out_dir``.

    Returns
    -------
    files : dict of str to Path
        The PNG written for each figure name.
    data : dict
        The plotted arrays (:func:`figure_data`).

    """
    import matplotlib.pyplot as plt

    data = figure_data(load_mission(bag), safety_radius, zoom)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    for name, fig in build_figures(data).items():
        files[name] = out_dir / f'{name}.png'
        fig.savefig(files[name], dpi=dpi)
        plt.close(fig)
    return files, data
