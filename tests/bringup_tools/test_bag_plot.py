"""uav-bag plot: the figures' data equal the bag's, cross-checked against the written truth."""

import json
import math

import matplotlib.patches as mpatches
from mission_bag import T_INTERRUPT, write_mission_bag
import numpy as np
import pytest

from uav_bringup import bag
from uav_bringup.bag_plot import (
    DEFAULT_SAFETY_RADIUS,
    FIGURE_NAMES,
    build_figures,
    figure_data,
    load_mission,
    plot_bag,
)

ATOL_YAW = 1e-12   # [rad] yaw -> quaternion -> yaw round trip
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


@pytest.fixture(scope='module')
def mission(tmp_path_factory):
    path = tmp_path_factory.mktemp('plot') / 'mission'
    return path, write_mission_bag(path)


def test_load_mission_returns_the_bag_content(mission):
    path, truth = mission
    m = load_mission(path)
    assert len(m.paths) == 2
    for got, want in zip(m.paths, (truth.planned, truth.replanned), strict=True):
        np.testing.assert_array_equal(got[:, :2], want[:, :2])
        np.testing.assert_allclose(got[:, 2], want[:, 2], rtol=0, atol=ATOL_YAW)
    np.testing.assert_array_equal(m.odom[:, :3], truth.odom[:, :3])
    np.testing.assert_allclose(m.odom[:, 3], truth.odom[:, 3], rtol=0, atol=ATOL_YAW)
    np.testing.assert_array_equal(m.obstacles, truth.obstacles)
    np.testing.assert_array_equal(m.interrupts, truth.interrupt[None, :])
    assert list(m.errors) == ['t', 'x_e', 'y_e', 'psi_e', 's', 'omega']
    for i, name in enumerate(m.errors):
        np.testing.assert_array_equal(m.errors[name], truth.errors[:, i])


def test_figure_data_against_an_independent_computation(mission):
    path, truth = mission
    d = figure_data(load_mission(path), safety_radius=5.0)
    f3 = d['fig3_planning']
    np.testing.assert_array_equal(f3['planned'], truth.planned[:, :2])
    np.testing.assert_array_equal(f3['replanned'], truth.replanned[:, :2])
    np.testing.assert_array_equal(f3['flown'], truth.odom[:, 1:3])
    np.testing.assert_array_equal(f3['interrupt'], [215.0, 200.0])
    # the interrupt stamp is an odometry sample: the detection point is that sample exactly
    k = int(np.flatnonzero(np.isclose(truth.odom[:, 0], T_INTERRUPT, rtol=0, atol=1e-9))[0])
    np.testing.assert_array_equal(f3['detection'], truth.odom[k, 1:3])
    # closest approach by brute force over the obstacle samples (all at odometry times)
    best = min(((math.dist(truth.odom[int(round(t / 0.1)), 1:3], (x, y)), x, y, r)
                for t, _, x, y, r in truth.obstacles))
    assert f3['circles'] == {3: (best[1], best[2], best[3] + 5.0)}
    np.testing.assert_array_equal(f3['tracks'][3], truth.obstacles[:, 2:4])
    for name, col in (('fig4_x_error', 1), ('fig5_y_error', 2), ('fig6_heading_error', 3),
                      ('fig7_control_input', 5)):
        key = [k for k in d[name] if k != 't'][0]
        np.testing.assert_array_equal(d[name]['t'], truth.errors[:, 0])
        np.testing.assert_array_equal(d[name][key], truth.errors[:, col])
    f8 = d['fig8_path_tracking']
    assert f8['xlim'][0] < f3['detection'][0] < f8['xlim'][1]
    assert f8['ylim'][0] < f3['detection'][1] < f8['ylim'][1]


def _line(ax, label):
    lines = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(lines) == 1, f'no single line {label!r} in {[ln.get_label() for ln in lines]}'
    return lines[0].get_xydata()


def test_the_drawn_curves_are_the_bag_data(mission):
    path, truth = mission
    d = figure_data(load_mission(path))
    figs = build_figures(d)
    assert tuple(figs) == FIGURE_NAMES
    ax = figs['fig3_planning'].axes[0]
    np.testing.assert_array_equal(_line(ax, 'planned path'), truth.planned[:, :2])
    np.testing.assert_array_equal(_line(ax, 'replanned path'), truth.replanned[:, :2])
    np.testing.assert_array_equal(_line(ax, 'flown path (uav/odom)'), truth.odom[:, 1:3])
    np.testing.assert_array_equal(_line(ax, 'obstacle track'), truth.obstacles[:, 2:4])
    np.testing.assert_array_equal(_line(ax, 'interrupt point Q'), [[215.0, 200.0]])
    circle = [p for p in ax.patches if isinstance(p, mpatches.Circle)][0]
    cx, cy, r = d['fig3_planning']['circles'][3]
    assert circle.center == (cx, cy) and circle.radius == r == 20.0 + DEFAULT_SAFETY_RADIUS
    for name, col in (('fig4_x_error', 1), ('fig5_y_error', 2), ('fig6_heading_error', 3),
                      ('fig7_control_input', 5)):
        ax = figs[name].axes[0]
        line = [ln for ln in ax.get_lines() if ln.get_label() != '_child1'][0]
        np.testing.assert_array_equal(line.get_xydata(), truth.errors[:, [0, col]])
        assert '[' in ax.get_xlabel() and '[' in ax.get_ylabel()   # units on both axes
    overview, zoom = figs['fig8_path_tracking'].axes
    np.testing.assert_array_equal(_line(zoom, 'flown path (uav/odom)'), truth.odom[:, 1:3])
    assert zoom.get_xlim() == pytest.approx(d['fig8_path_tracking']['xlim'])


def test_plot_writes_six_pngs(mission, tmp_path):
    path, _ = mission
    files, _ = plot_bag(path, tmp_path / 'out', dpi=40)
    assert set(files) == set(FIGURE_NAMES) | {'metrics'}
    for name in FIGURE_NAMES:
        assert files[name].read_bytes()[:8] == PNG_MAGIC
    assert json.loads(files['metrics'].read_text())['flown_length_m'] > 0.0
    assert bag.main(['plot', str(path), '-o', str(tmp_path / 'cli'), '--dpi', '40']) == 0
    assert sorted(p.stem for p in (tmp_path / 'cli').glob('*.png')) == sorted(FIGURE_NAMES)


def test_bad_options_are_value_errors(mission):
    path, _ = mission
    m = load_mission(path)
    with pytest.raises(ValueError, match='safety_radius'):
        figure_data(m, safety_radius=-1.0)
    with pytest.raises(ValueError, match='zoom'):
        figure_data(m, zoom=0.0)


def test_join_curvature_jumps_from_control_points_equal_the_planners():
    # a reader of planned_path/ph needs no PH code: the Bezier end-curvature formula agrees
    # with the planner's own jumps, G1 joins (jumps of several 1e-3 1/m) and G2 ones alike
    from ph_planner.path import plan_path
    from uav_bringup.bag_plot import join_curvature_jumps
    poses = [(0.0, 0.0, 0.0), (300.0, 120.0, 0.8), (500.0, 500.0, 2.0), (200.0, 700.0, 3.0)]
    for rate in (0.0, 1e-3):
        plan = plan_path(poses, 0.01, kappa_start=0.0, kappa_rate_max=rate, g2_joins=True)
        got = join_curvature_jumps(plan.path.control_points)
        np.testing.assert_allclose(got, plan.curvature_jumps, rtol=0, atol=1e-10)
        if rate == 0.0:
            assert np.max(np.abs(got)) > 1e-3
        else:
            assert np.max(np.abs(got)) < 1e-9


def test_mission_metrics_from_the_bag_against_numpy(mission):
    # the synthetic bag has no mission status and no goal_reached column: every tracker
    # record counts, the outcome is unknown and there is no overhead
    from uav_bringup.bag_plot import mission_metrics
    path, truth = mission
    m = mission_metrics(load_mission(path))
    y_e, omega = truth.errors[:, 2], truth.errors[:, 5]
    assert m['outcome'] == 'unknown' and m['overhead'] is None
    assert m['cross_track_steps'] == len(y_e)
    assert m['cross_track_rms_m'] == pytest.approx(math.sqrt(np.mean(y_e ** 2)), rel=1e-12)
    assert m['cross_track_max_m'] == np.max(np.abs(y_e))
    assert m['max_command_step'] == pytest.approx(np.max(np.abs(np.diff(omega))), rel=1e-12)
    flown = np.sum(np.hypot(*np.diff(truth.odom[:, 1:3], axis=0).T))
    assert m['flown_length_m'] == pytest.approx(flown, rel=1e-12)
