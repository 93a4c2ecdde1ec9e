"""Printed decision, interrupt point, verification, hysteresis and the section 5 scenario."""

import math

import numpy as np
import pytest
from vo_tolerances import ATOL_ANGLE, ATOL_POINT

from ph_planner.path import plan_path
from tests.paper_scenario import paper_scenario
from vo_avoider.config import AvoiderConfig
from vo_avoider.interrupt import ANTICLOCKWISE, CLOCKWISE, decide, velocity_side
from vo_avoider.threats import Reason, ThreatTracker, first_detection
from vo_avoider.verify import path_clearance, verify_decision

CFG = AvoiderConfig(safety_radius=0.0)


def test_no_obstacle_means_no_decision():
    d = decide((0, 0), 0.3, 50.0, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), CFG)
    assert not d.needed and d.side == 0 and math.isinf(d.guidance_time)


def test_crossing_obstacle_q_is_behind_it_at_the_guidance_time():
    pos, vel, r = np.array([[600.0, 300.0]]), np.array([[0.0, -25.0]]), np.array([30.0])
    d = decide((0, 0), 0.0, 50.0, pos, vel, r, CFG)
    assert d.needed and d.deciding == 0
    o_hat = pos[0] + vel[0] * d.guidance_time
    np.testing.assert_allclose(d.obstacle_at_t, o_hat, atol=ATOL_POINT)
    np.testing.assert_allclose(d.q, o_hat + 30.0 * np.array([0.0, 1.0]), atol=ATOL_POINT)
    # obstacle moving to -y (to the UAV's right): opposite to its velocity is anticlockwise
    assert d.side == ANTICLOCKWISE and d.alpha == d.psi
    assert d.q_heading == pytest.approx(d.psi, abs=ATOL_ANGLE)
    less = decide((0, 0), 0.0, 50.0, pos, vel, r, CFG.updated({'turn_side_rule': 'less_angle'}))
    assert less.alpha == pytest.approx(min(less.psi, less.phi), abs=0.0)


def test_mirrored_decision_mirrors_side_and_q():
    pos, vel, r = np.array([[600.0, 300.0]]), np.array([[0.0, -25.0]]), np.array([30.0])
    a = decide((0, 0), 0.2, 50.0, pos, vel, r, CFG)
    b = decide((0, 0), -0.2, 50.0, pos * [1, -1], vel * [1, -1], r, CFG)
    assert b.side == -a.side
    np.testing.assert_allclose(b.q, a.q * [1, -1], atol=ATOL_POINT)
    assert b.q_heading == pytest.approx(-a.q_heading, abs=ATOL_ANGLE)


def test_rotated_decision_rotates_q():
    pos, vel, r = np.array([[600.0, 300.0]]), np.array([[0.0, -25.0]]), np.array([30.0])
    rot = 1.1
    c, s = math.cos(rot), math.sin(rot)
    m = np.array([[c, -s], [s, c]])
    a = decide((0, 0), 0.2, 50.0, pos, vel, r, CFG)
    b = decide((0, 0), 0.2 + rot, 50.0, pos @ m.T, vel @ m.T, r, CFG)
    assert b.side == a.side and b.alpha == pytest.approx(a.alpha, abs=ATOL_ANGLE)
    np.testing.assert_allclose(b.q, m @ a.q, atol=ATOL_POINT * 1e3)


def test_several_obstacles_take_max_per_side_and_the_first_collision_decides():
    pos = np.array([[600.0, 300.0], [400.0, -20.0], [900.0, 0.0]])
    vel = np.array([[0.0, -25.0], [-10.0, 0.0], [0.0, 0.0]])
    r = np.array([30.0, 25.0, 40.0])
    d = decide((0, 0), 0.0, 50.0, pos, vel, r, CFG)
    col = d.report.colliding
    assert col.sum() >= 2
    assert d.psi == np.max(d.psi_i[col]) and d.phi == np.max(d.phi_i[col])
    assert d.guidance_time == np.min(d.report.time_to_collision[col])
    assert d.deciding == int(np.argmin(np.where(col, d.report.time_to_collision, np.inf)))


def test_velocity_side_rule():
    assert velocity_side(0.0, (0.0, -1.0)) == ANTICLOCKWISE
    assert velocity_side(0.0, (0.0, 1.0)) == CLOCKWISE
    assert velocity_side(0.0, (-5.0, 0.0)) == 0 and velocity_side(0.0, (0.0, 0.0)) == 0


def _crossing_scene():
    start = np.array([0.0, 0.0, 0.0])
    goal = np.array([1500.0, 0.0, 0.0])
    pos, vel, r = np.array([[700.0, 350.0]]), np.array([[0.0, -25.0]]), np.array([30.0])
    return start, goal, pos, vel, r


def test_verification_reports_exact_clearance_of_the_chosen_path():
    start, goal, pos, vel, r = _crossing_scene()
    cfg = AvoiderConfig(safety_radius=0.0, kappa_max=0.01)
    d = decide(start[:2], start[2], 50.0, pos, vel, r, cfg)
    v = verify_decision(d, start, 50.0, 0.0, goal, pos, vel, r, cfg)
    assert v.cleared and v.best.clears and v.best.path is not None
    # cross-check the exact clearance against dense sampling of the flight
    samples = v.best.path.sample(0.5)
    t = samples[:, 0] / 50.0
    obs = pos[0] + vel[0] * t[:, None]
    sampled = np.min(np.hypot(samples[:, 1] - obs[:, 0], samples[:, 2] - obs[:, 1])) - r[0]
    assert v.best.clearance <= sampled + 1e-9
    assert v.best.clearance >= sampled - 0.5 * (50.0 + 25.0) / 50.0 - 1e-9
    assert v.best.path.max_abs_curvature() <= cfg.kappa_max * (1 + 1e-9)


def test_hysteresis_issues_once_and_reissues_on_a_maneuver_only():
    start, goal, pos, vel, r = _crossing_scene()
    tracker = ThreatTracker(AvoiderConfig(safety_radius=0.0, detection_range=2000.0))
    s1 = tracker.step(0.0, start, 50.0, [7], pos, vel, r, goal=goal)
    assert s1.issued is not None and s1.reason is Reason.NEW_THREAT
    side = s1.issued.side
    for k in range(1, 4):   # same threat, obstacle where it was predicted: no repeat
        t = 0.1 * k
        uav = start + [50.0 * t, 0.0, 0.0]
        s = tracker.step(t, uav, 50.0, [7], pos + vel * t, vel, r, goal=goal)
        assert s.issued is None and s.reason is Reason.ACTIVE
    t = 0.5
    turned = vel + [-3.0, 0.0]       # 3 m/s > maneuver_speed = 2 m/s
    s = tracker.step(t, start + [25.0, 0, 0], 50.0, [7], pos + vel * t, turned, r, goal=goal)
    assert Reason.MANEUVER in (s.reason, s.trigger)
    if s.issued is not None:          # no flip-flop unless the kept side cannot clear
        assert s.issued.side == side or not s.verification.candidates[1].clears
    t = 0.6
    s = tracker.step(t, start + [30.0, 0, 0], 50.0, [7], pos + vel * 0.5 + turned * 0.1,
                     turned, r, goal=goal)
    assert s.issued is None and s.reason is Reason.ACTIVE


def test_hysteresis_ends_when_the_threat_recedes():
    start, goal, pos, vel, r = _crossing_scene()
    tracker = ThreatTracker(AvoiderConfig(safety_radius=0.0, detection_range=2000.0,
                                          verify=False))
    assert tracker.step(0.0, start, 50.0, [1], pos, vel, r).issued is not None
    behind = np.array([[-300.0, -500.0]])
    s = tracker.step(1.0, start, 50.0, [1], behind, vel, r)
    assert s.reason is Reason.ENDED and tracker.active is None


def test_bad_config_is_rejected_with_the_name():
    with pytest.raises(ValueError, match='kappa_max'):
        AvoiderConfig(kappa_max=-1.0)
    with pytest.raises(ValueError, match='turn_side_rule'):
        AvoiderConfig(turn_side_rule='left')
    with pytest.raises(ValueError, match="frame_id=''"):
        AvoiderConfig(frame_id='')


# ---- section 5 ------------------------------------------------------------------------------

def _paper_decision(rule):
    sc = paper_scenario(rule)
    path = plan_path([sc.start, sc.goal], sc.config.kappa_max).path
    radius = sc.combined_radius
    td = first_detection(path, sc.speed, sc.obstacle_start, sc.obstacle_velocity, radius,
                         sc.config.detection_range)
    x, y, h, k = (float(v) for v in path.evaluate(td * sc.speed))
    o = np.asarray(sc.obstacle_start) + np.asarray(sc.obstacle_velocity) * td
    d = decide((x, y), h, sc.speed, [o], [sc.obstacle_velocity], [radius], sc.config)
    return sc, path, td, np.array([x, y, h]), k, o, d


def test_paper_scenario_reproduction():
    # Regression of the fit of tests/vo_avoider/paper_fit.py (see README.md (vo_avoider)): the
    # printed method with the 'opposite_obstacle_velocity' rule reproduces Q = (215, 200) to
    # within ~9 m and alpha = 76.4 deg to within ~2 deg. The bounds are loose on purpose: the
    # nominal path comes from ph_planner's tangent-length search and moves when it changes.
    sc, path, td, pose, k, o, d = _paper_decision('opposite_obstacle_velocity')
    assert math.isfinite(td) and d.needed
    assert np.hypot(*(o - pose[:2])) <= sc.config.detection_range
    assert d.side == ANTICLOCKWISE
    assert np.hypot(*(d.q - sc.paper_q)) < 15.0
    assert abs(math.degrees(d.alpha - sc.paper_alpha)) < 3.0
    # the 'less_angle' rule turns clockwise by ~0: detection happens when the relative velocity
    # enters the cone, so one side is always ~0 at the detection point
    _, _, _, _, _, _, less = _paper_decision('less_angle')
    assert less.side == CLOCKWISE and less.alpha < 1e-6


def test_paper_scenario_printed_path_does_not_clear_but_verified_one_does():
    sc, path, td, pose, k, o, d = _paper_decision('opposite_obstacle_velocity')
    radius = sc.combined_radius
    nominal, _ = path_clearance(path, sc.speed, 0.0, [sc.obstacle_start],
                                [sc.obstacle_velocity], [radius])
    assert nominal < 0.0          # the nominal path does collide
    v = verify_decision(d, pose, sc.speed, td, sc.goal, [o], [sc.obstacle_velocity], [radius],
                        sc.config, kappa_start=k)
    assert not v.printed.flyable and v.printed.clearance < 0.0
    assert v.cleared and v.best.clearance >= 0.0


def test_the_exact_section5_fit_reproduces_the_printed_q_and_alpha():
    # The published example itself: with the nominal path's tangent lengths and the obstacle
    # start of the exact fit (bench/section5_fit.py, config/mission_paper_exact.yaml: R_s 5 m,
    # the printed obstacle heading 6.6 deg at 40 m/s), the printed method gives the paper's
    # Q = (215, 200) and alpha = 76.4 deg anticlockwise, to the fit's residual.
    import dataclasses

    from ph_planner.path import PHPath
    from ph_planner.quintic import ph_hermite

    sc = paper_scenario()
    path = PHPath([ph_hermite(sc.start, sc.goal, 320.0, 725.28069537)])
    assert path.max_abs_curvature() <= sc.config.kappa_max
    o0 = np.array([-30.59399793, 171.58380494])
    vo = np.array([39.73491062, 4.59748602])
    assert math.degrees(math.atan2(vo[1], vo[0])) == pytest.approx(6.6, abs=1e-6)
    assert np.hypot(*vo) == pytest.approx(40.0, abs=1e-6)
    cfg = dataclasses.replace(sc.config, safety_radius=5.0)
    radius = sc.obstacle_radius + 5.0
    td = first_detection(path, sc.speed, o0, vo, radius, cfg.detection_range)
    x, y, h, _ = (float(v) for v in path.evaluate(td * sc.speed))
    d = decide((x, y), h, sc.speed, [o0 + vo * td], [vo], [radius], cfg)
    assert d.needed and d.side == ANTICLOCKWISE
    assert np.allclose(d.q, (215.0, 200.0), atol=0.01)
    assert math.degrees(d.alpha) == pytest.approx(76.4, abs=0.01)
