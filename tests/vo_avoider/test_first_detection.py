"""The printed decision at the first detection (the result's paper_method), and its status text."""

import math

import numpy as np
import pytest

from ph_planner.path import plan_path
from tests.paper_scenario import paper_scenario
from uav_common.avoider_status import from_status_values, status_values
from vo_avoider.avoider import Avoider, ObstacleSet, UavState
from vo_avoider.interrupt import decide
from vo_avoider.report import FirstDetection

DT = 0.02


def _fly_nominal(sc, steps):
    """Yield the nominal path flown exactly (no avoidance) and the obstacle, step by step."""
    path = plan_path([sc.start, sc.goal], sc.config.kappa_max).path
    for k in range(steps):
        t = k * DT
        x, y, h, kappa = (float(v) for v in path.evaluate(min(sc.speed * t, path.length)))
        o = np.array(sc.obstacle_start) + np.array(sc.obstacle_velocity) * t
        yield t, (x, y, h), kappa, o, path


def test_the_report_is_the_printed_decision_at_the_first_step_that_needs_one():
    sc = paper_scenario()
    cfg = sc.config
    vo = np.array(sc.obstacle_velocity)
    radius = sc.obstacle_radius + cfg.safety_radius
    fd = FirstDetection()
    first_in_range = first_needed = None
    changes = []
    for t, pose, kappa, o, path in _fly_nominal(sc, 400):
        if math.dist(pose[:2], o) > cfg.detection_range:
            continue
        if first_in_range is None:
            first_in_range = t
        # independently: the printed decision itself, step by step
        needed = decide(pose[:2], pose[2], sc.speed, [o], [vo], [radius], cfg).needed
        if needed and first_needed is None:
            first_needed = (t, pose)
        changes.append(fd.update(t, pose, sc.speed, [o], [vo], [radius], cfg,
                                 goal=path.end_pose(), kappa_start=kappa))
    assert first_needed is not None and first_in_range < first_needed[0]
    r = fd.report
    assert r['needed'] and r['side'] == 'anticlockwise'
    assert r['detection_time_s'] == first_needed[0]
    assert r['detection_point'] == [first_needed[1][0], first_needed[1][1]]
    assert r['first_in_range_time_s'] == first_in_range
    t, pose = first_needed
    o = np.array(sc.obstacle_start) + vo * t
    d = decide(pose[:2], pose[2], sc.speed, [o], [vo], [radius], cfg)
    assert r['interrupt_point'] == [float(d.q[0]), float(d.q[1])]
    assert r['turn_angle_deg'] == pytest.approx(math.degrees(d.alpha), abs=1e-12)
    assert r['predicted_clearance_m'] is not None
    # heard of: the first report and the needed one; not the steps between nor after
    k = int(round((first_needed[0] - first_in_range) / DT))
    assert changes[0] and changes[k] and not any(changes[1:k]) and not any(changes[k + 1:])


def test_the_avoider_keeps_the_report_in_every_decision_mode_unless_told_not_to():
    sc = paper_scenario()
    runs = {}
    for decision, report in (('bands', True), ('paper', True), ('bands', False)):
        cfg = sc.config.updated({'decision': decision, 'report_printed': report})
        av = Avoider(cfg)
        decisions = []
        for t, pose, kappa, o, path in _fly_nominal(sc, 300):
            obs = ObstacleSet.trusted(np.array([1]), o[None, :],
                                      np.array([sc.obstacle_velocity]),
                                      np.array([sc.obstacle_radius]))
            step = av.step(UavState(t, pose[0], pose[1], pose[2], sc.speed, kappa), obs, path)
            av.take_report()
            decisions.append(step.interrupt is not None)
        assert (av.first_detection.report is not None) == report, decision
        runs.setdefault(decision, []).append(decisions)
    # the report never changes a decision: the same interrupts with it and without it
    assert runs['bands'][0] == runs['bands'][1]


def test_status_text_round_trip_is_exact():
    report = {'needed': True, 'interrupt_point': [215.00000000000003, -0.1],
              'turn_angle_deg': 76.4, 'side': 'anticlockwise',
              'predicted_clearance_m': None, 'detection_time_s': 3.1400000000000001,
              'detection_point': [1e-300, 123.456], 'first_in_range_time_s': 2.0}
    values = status_values(report)
    assert all(isinstance(v, str) for v in values.values())
    assert from_status_values(values) == report
    errors = {'error': 'speed=0 must be > 0'}
    assert from_status_values(status_values(errors)) == errors


def test_status_without_a_report_or_with_bad_numbers():
    assert from_status_values({'status': 'idle'}) is None
    got = from_status_values({'paper_needed': 'false', 'paper_q_x': 'nan', 'paper_q_y': '1',
                              'paper_alpha_deg': 'bad'})
    assert got == {'needed': False, 'turn_angle_deg': None}
