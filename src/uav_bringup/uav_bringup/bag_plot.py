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

``metrics.json`` beside the figures holds the flight figures (cross-track RMS and max, largest
command step, flown length, path overhead) computed from the bag by
:mod:`uav_common.flight_metrics`, the definition ``uav-mission``'s result and ``uav-eval`` use;
also read: ``uav_sim/mission_status`` (outcome, end event, goal distance) and
``ph_planner/status`` (the first plan's length).

Times on the figures are message stamps (simulated time), not the bag's receive times.

Figures (paper section 5): fig3 planning (planned, replanned and flown paths, obstacle track,
its safety circle at the closest approach, detection and interrupt points); fig4 x_e(t);
fig5 y_e(t); fig6 heading error psi_e(t); fig7 control input omega(t); fig8 path-tracking
overlay, whole mission and zoomed on the replanning. The safety circle's radius is the
obstacle's radius plus ``safety_radius`` (the avoider's R_s; the paper gives no value, ERRATA
section 2.3).

A fleet bag (topics ``/<vehicle>/uav/odom``, docs/uav_bringup.md, fleet missions) gets the six
figures per vehicle in ``<out>/<vehicle>/`` and two fleet figures: ``fleet_tracks`` (every
vehicle's planned path and track, and every safety circle at the closest pair approach) and
``fleet_separation`` (centre distance - 2 R_s of every pair over time; below 0 two circles
met).
"""

from dataclasses import dataclass
import json
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from uav_common import topics
from uav_common.convert_ros import msg_to_record, msg_to_segments, quaternion_to_yaw
from uav_common.obstacles_ros import cloud_to_obstacles

#: Default safety radius R_s [m] added to the obstacle radius (vo_avoider's default).
DEFAULT_SAFETY_RADIUS = 5.0
#: Default half width [m] of figure 8's zoomed panel.
DEFAULT_ZOOM = 80.0
FLEET_FIGURES = ('fleet_tracks', 'fleet_separation')
#: The flight figures file written beside the PNGs (:func:`mission_metrics`).
METRICS_FILE = 'metrics.json'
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
    ph_paths : tuple of ndarray, shape (m_i, 6, 2)
        The control points of every ``planned_path/ph`` message in bag order.
    status : dict of str to str
        The values of the last mission status (``uav_sim/mission_status``), {} without one.
    nominal_length : float or None
        ``length`` of the first planner status that has one: the first plan's length [m].

    """

    paths: tuple
    odom: np.ndarray
    obstacles: np.ndarray
    interrupts: np.ndarray
    errors: dict
    ph_paths: tuple = ()
    status: dict = None
    nominal_length: float = None


def mission_metrics(mission, vehicle=''):
    """
    Return the flight figures of a bag's mission, as ``uav-mission``'s result gives them.

    The same :class:`uav_common.flight_metrics.FlightMetrics` the result and the evaluation
    use, fed from the bag: every ``tracker/errors`` row (time order) and every odometry
    position; the end event, goal distance and outcome from the last mission status
    (``<vehicle>.`` keys for a fleet's vehicle).

    Returns
    -------
    dict
        ``outcome`` and the keys of :meth:`FlightMetrics.figures`.

    """
    from uav_common.flight_metrics import FlightMetrics, flight_end

    outcome, end, goal_distance = flight_end(mission.status or {}, vehicle)
    metrics = FlightMetrics(end)
    err = mission.errors
    if 'y_e' in err:
        at_goal = err.get('goal_reached', np.zeros(len(err['t'])))
        omega = err.get('omega', np.full(len(err['t']), np.nan))
        for i in np.argsort(err['t'], kind='stable'):
            metrics.command(float(err['t'][i]), float(err['y_e'][i]), float(omega[i]),
                            bool(at_goal[i]))
    for row in mission.odom[np.argsort(mission.odom[:, 0], kind='stable')]:
        metrics.position(float(row[1]), float(row[2]))
    return {'outcome': outcome or 'unknown',
            **metrics.figures(mission.nominal_length, goal_distance,
                              outcome == 'goal_reached')}


def join_curvature_jumps(control_points):
    """
    Curvature jumps [1/m] at the joins of a chain of quintic Bezier segments, shape (m - 1,).

    From the control points alone (kappa at the ends of a degree-5 Bezier curve:
    kappa(0) = (4/5) (P1 - P0) x (P2 - P1) / |P1 - P0|^3 and
    kappa(1) = (4/5) (P4 - P3) x (P5 - P4) / |P5 - P4|^3), so a reader of the bag needs no PH
    code: kappa(0) of each segment minus kappa(1) of the one before.
    """
    cp = np.asarray(control_points, dtype=float).reshape(-1, 6, 2)

    def kappa(a, b, tangent):
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        return 0.8 * cross / np.hypot(tangent[:, 0], tangent[:, 1]) ** 3

    first, last = cp[:, 1] - cp[:, 0], cp[:, 5] - cp[:, 4]
    k_start = kappa(first, cp[:, 2] - cp[:, 1], first)
    k_end = kappa(cp[:, 4] - cp[:, 3], last, last)
    return k_start[1:] - k_end[:-1]


def _name(topic):
    return topic if topic.startswith('/') else '/' + topic


def fleet_namespaces(bag):
    """Return the vehicle namespaces of a fleet bag ('/uav1', ...), sorted; [] for one UAV."""
    from uav_bringup.bag_info import check_bag
    tail = _name(topics.ODOM)
    with Reader(check_bag(bag)) as reader:
        found = {c.topic[:-len(tail)] for c in reader.connections
                 if c.topic.endswith(tail) and c.topic != tail}
    return sorted(ns for ns in found if ns.count('/') == 1)


def load_mission(bag, namespace=''):
    """
    Read the mission topics of a bag (of one vehicle's ``namespace``) with rosbags.

    The obstacle feed is the global ``/obstacles`` either way.

    Raises
    ------
    ValueError
        The bag cannot be read, or a tracker record has names that differ between messages.

    """
    from uav_bringup.bag_info import check_bag
    bag = check_bag(bag)
    store = get_typestore(Stores.ROS2_JAZZY)
    mine = {t: namespace + _name(t) for t in (topics.PLANNED_PATH, topics.ODOM,
                                              topics.INTERRUPT_POINT, topics.TRACKING_ERROR,
                                              topics.PLANNED_PATH_PH)}
    mine[topics.OBSTACLES] = _name(topics.OBSTACLES)
    mine[topics.MISSION_STATUS] = _name(topics.MISSION_STATUS)
    mine[topics.PLANNER_STATUS] = namespace + _name(topics.PLANNER_STATUS)
    wanted = set(mine.values())
    paths, odom, obstacles, interrupts, rows, ph = [], [], [], [], [], []
    status, nominal = {}, None
    names = None
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, _, data in reader.messages(connections=conns):
            msg = store.deserialize_cdr(data, conn.msgtype)
            topic = conn.topic
            if topic == mine[topics.PLANNED_PATH]:
                paths.append(np.array([[p.pose.position.x, p.pose.position.y,
                                        quaternion_to_yaw(p.pose.orientation)]
                                       for p in msg.poses]).reshape(-1, 3))
            elif topic == mine[topics.PLANNED_PATH_PH]:
                ph.append(msg_to_segments(msg))
            elif topic == mine[topics.MISSION_STATUS]:
                status = _status_values(msg)
            elif topic == mine[topics.PLANNER_STATUS]:
                if nominal is None and 'length' in (v := _status_values(msg)):
                    try:
                        nominal = float(v['length'])
                    except ValueError:
                        pass
            elif topic == mine[topics.ODOM]:
                p = msg.pose.pose
                odom.append((_stamp(msg.header), p.position.x, p.position.y,
                             quaternion_to_yaw(p.orientation)))
            elif topic == mine[topics.OBSTACLES]:
                arr, _ = cloud_to_obstacles(msg)
                t = _stamp(msg.header)
                obstacles.extend((t, float(r['id']), r['x'], r['y'], r['radius']) for r in arr)
            elif topic == mine[topics.INTERRUPT_POINT]:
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
                       np.asarray(interrupts, dtype=float).reshape(-1, 3), errors, tuple(ph),
                       status, nominal)


def _status_values(msg):
    """Return the key/value pairs of a DiagnosticArray's statuses as one dict."""
    return {kv.key: kv.value for st in msg.status for kv in st.values}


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
        t [s] and the value (x_e [m], y_e [m], psi_e [rad], omega [rad/s]); fig7 also
        ``join_jump``, the largest |curvature jump| at a join of any published PH path
        [1/m] (None without ``planned_path/ph``; :func:`join_curvature_jumps`).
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
    jumps = [np.abs(join_curvature_jumps(cp)) for cp in mission.ph_paths]
    join_jump = max((float(j.max(initial=0.0)) for j in jumps), default=None)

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
        'fig7_control_input': {'t': t, 'omega': col('omega'), 'join_jump': join_jump},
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
        if key == 'omega' and d.get('join_jump') is not None:
            ax.text(0.01, 0.02, f'largest curvature jump at a join of a planned path: '
                    f'{d["join_jump"]:.2g} 1/m', transform=ax.transAxes, fontsize=8,
                    color='tab:red')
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


def fleet_figure_data(vehicles, safety_radius=DEFAULT_SAFETY_RADIUS):
    """
    Return what the fleet figures plot, from each vehicle's :class:`MissionData`.

    Parameters
    ----------
    vehicles : dict of str to MissionData
        Per vehicle name.
    safety_radius : float
        R_s of every vehicle [m].

    Returns
    -------
    dict
        ``fleet_tracks``: per vehicle ``planned`` (n, 2) and ``flown`` (m, 2) [m]; ``circles``
        {name: (x, y, R_s)} at the time of the closest pair approach ``t_closest`` [s],
        ``closest_pair`` (a, b) and ``min_separation`` [m] (centre distance - 2 R_s, sampled at
        the odometry stamps both vehicles share). ``fleet_separation``: {(a, b): (t [s],
        distance - 2 R_s [m])} for every pair.

    """
    names = sorted(vehicles)
    tracks = {n: vehicles[n].odom for n in names}
    pairs, best = {}, (np.inf, None, None)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            ta, tb = tracks[a], tracks[b]
            common, ia, ib = np.intersect1d(np.round(ta[:, 0], 6), np.round(tb[:, 0], 6),
                                            return_indices=True)
            sep = np.hypot(*(ta[ia, 1:3] - tb[ib, 1:3]).T) - 2.0 * safety_radius
            pairs[(a, b)] = (common, sep)
            if sep.size and float(sep.min()) < best[0]:
                k = int(np.argmin(sep))
                best = (float(sep[k]), (a, b), float(common[k]))
    circles = {}
    if best[2] is not None:
        for n in names:
            xy = _uav_at(tracks[n], best[2]) if tracks[n].shape[0] and \
                tracks[n][0, 0] <= best[2] <= tracks[n][-1, 0] + 1e-9 else None
            if xy is not None:
                circles[n] = (float(xy[0]), float(xy[1]), float(safety_radius))
    return {'fleet_tracks': {'planned': {n: (vehicles[n].paths[0][:, :2] if vehicles[n].paths
                                             else np.empty((0, 2))) for n in names},
                             'flown': {n: tracks[n][:, 1:3] for n in names},
                             'circles': circles, 'closest_pair': best[1],
                             't_closest': best[2], 'min_separation': best[0]},
            'fleet_separation': pairs}


def build_fleet_figures(data):
    """Draw the two fleet figures of :func:`fleet_figure_data`; {name: Figure}."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.patches as mpatches
    import matplotlib.pyplot as plt

    d = data['fleet_tracks']
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    fig, ax = plt.subplots(figsize=(7.5, 7.0), constrained_layout=True)
    for i, name in enumerate(sorted(d['flown'])):
        c = colours[i % len(colours)]
        if len(d['planned'][name]):
            ax.plot(*d['planned'][name].T, '--', color=c, lw=0.8)
        if len(d['flown'][name]):
            ax.plot(*d['flown'][name].T, '-', color=c, lw=1.5, label=f'{name} flown')
            ax.plot(*d['flown'][name][0], 'o', color=c, ms=5)
        if name in d['circles']:
            x, y, r = d['circles'][name]
            ax.add_patch(mpatches.Circle((x, y), r, fill=False, color=c, lw=1.5,
                                         gid=f'circle_{name}'))
    if d['closest_pair']:
        ax.set_title(f'Fleet: tracks (planned dashed) and safety circles at the closest pair '
                     f'approach\n{d["closest_pair"][0]} / {d["closest_pair"][1]} at t = '
                     f'{d["t_closest"]:.2f} s: distance - 2 R_s = {d["min_separation"]:.2f} m',
                     fontsize=9)
    ax.set_xlabel('x (east) [m]')
    ax.set_ylabel('y (north) [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    figs = {'fleet_tracks': fig}
    fig, ax = plt.subplots(figsize=(7.5, 3.8), constrained_layout=True)
    for (a, b), (t, sep) in sorted(data['fleet_separation'].items()):
        ax.plot(t, sep, '-', lw=1.0, label=f'{a} / {b}')
    ax.axhline(0.0, color='tab:red', lw=1.0, label='safety circles touch')
    ax.set_xlabel('time t [s]')
    ax.set_ylabel('centre distance - 2 R_s [m]')
    ax.set_yscale('symlog', linthresh=10.0)
    ax.set_title('Fleet: separation of every pair (constraint 2 of the paper)')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    figs['fleet_separation'] = fig
    return figs


def plot_bag(bag, out_dir, safety_radius=DEFAULT_SAFETY_RADIUS, zoom=DEFAULT_ZOOM, dpi=120):
    """
    Write the six PNG files of a mission bag into ``out_dir`` (a fleet's: see the module).

    Also writes ``metrics.json``: the flight figures of :func:`mission_metrics` (a fleet's: per
    vehicle name), the same numbers ``uav-mission``'s result gives for the same flight.

    Returns
    -------
    files : dict of str to Path
        The PNG written for each figure name (``<vehicle>/<figure>`` for a fleet's), and
        ``metrics``, the JSON file.
    data : dict
        The plotted arrays (:func:`figure_data`; a fleet's: ``fleet`` from
        :func:`fleet_figure_data` and per vehicle name its figure data), and ``metrics``.

    """
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {}

    def save(figs, folder, prefix=''):
        folder.mkdir(parents=True, exist_ok=True)
        for name, fig in figs.items():
            files[prefix + name] = folder / f'{name}.png'
            fig.savefig(files[prefix + name], dpi=dpi)
            plt.close(fig)

    def save_metrics(metrics):
        files['metrics'] = out_dir / METRICS_FILE
        files['metrics'].write_text(json.dumps(metrics, indent=1) + '\n')
        data['metrics'] = metrics

    namespaces = fleet_namespaces(bag)
    if not namespaces:
        mission = load_mission(bag)
        data = figure_data(mission, safety_radius, zoom)
        save(build_figures(data), out_dir)
        save_metrics(mission_metrics(mission))
        return files, data
    missions = {ns.strip('/'): load_mission(bag, ns) for ns in namespaces}
    data = {'fleet': fleet_figure_data(missions, safety_radius)}
    save(build_fleet_figures(data['fleet']), out_dir)
    for name, mission in missions.items():
        data[name] = figure_data(mission, safety_radius, zoom)
        save(build_figures(data[name]), out_dir / name, prefix=f'{name}/')
    save_metrics({name: mission_metrics(mission, name) for name, mission in missions.items()})
    return files, data
