"""The batch simulator: path geometry, direct VO, collision course, determinism, bands."""

import math

from eval_tolerances import (
    ATOL_FASTPATH_ANGLE,
    ATOL_FASTPATH_KAPPA,
    ATOL_FASTPATH_XY,
    ATOL_LOCATE,
)
import numpy as np
import pytest
from uav_eval.encounters import generate
from uav_eval.lockstep import direct_vo_heading, run_encounter
from uav_eval.report import strip_timing

from ph_planner.path import plan_path
from vo_avoider.cones import ConeStatus, collision_cones, heading_velocity


@pytest.fixture(scope='module')
def three_segment_path():
    poses = [(0.0, 0.0, math.pi / 9), (250.0, 200.0, 1.0), (200.0, 500.0, 17 * math.pi / 18)]
    return plan_path(poses, 0.01).path


def test_scalar_evaluation_equals_the_vectorized_one(three_segment_path):
    path = three_segment_path
    s = np.concatenate([np.linspace(0.0, path.length, 777), path.breaks, [-5.0, 1e6]])
    x, y, h, k = path.evaluate(s)
    got = np.array([path.evaluate(float(v)) for v in s])
    assert np.max(np.abs(got[:, 0] - x)) <= ATOL_FASTPATH_XY
    assert np.max(np.abs(got[:, 1] - y)) <= ATOL_FASTPATH_XY
    dh = np.angle(np.exp(1j * (got[:, 2] - h)))
    assert np.max(np.abs(dh)) <= ATOL_FASTPATH_ANGLE
    assert np.max(np.abs(got[:, 3] - k)) <= ATOL_FASTPATH_KAPPA


def test_project_finds_the_nearest_point_of_a_dense_scan(three_segment_path):
    path = three_segment_path
    dense = np.linspace(0.0, path.length, 200001)         # 1e-2 m apart
    xs, ys, _, _ = path.evaluate(dense)
    rng = np.random.default_rng(5)
    for _ in range(40):
        s = rng.uniform(0.0, path.length)
        x, y, h, _ = path.evaluate(s)
        off = rng.uniform(-30.0, 30.0)
        p = (x - off * math.sin(h), y + off * math.cos(h))
        got = path.project(p)
        gx, gy, _, _ = path.evaluate(got)
        best = float(np.min(np.hypot(xs - p[0], ys - p[1])))
        # as close as the dense scan's best point (whose spacing bounds its own error)
        assert math.hypot(gx - p[0], gy - p[1]) <= best + ATOL_LOCATE
        local = path.project(p, s_hint=got, window=20.0)
        assert local == pytest.approx(got, abs=ATOL_LOCATE)


def test_direct_vo_keeps_a_free_preferred_heading():
    h, free, pref_free = direct_vo_heading((0.0, 0.0), 50.0, 0.0, 0.3, np.zeros((0, 2)),
                                           np.zeros((0, 2)), np.zeros(0))
    assert (h, free, pref_free) == (0.3, True, True)


def test_direct_vo_leaves_every_cone():
    rng = np.random.default_rng(3)
    for _ in range(30):
        pos = rng.uniform(-300.0, 300.0, (3, 2)) + np.array([400.0, 0.0])
        vel = rng.uniform(-30.0, 30.0, (3, 2))
        rad = rng.uniform(15.0, 40.0, 3)
        h, free, _ = direct_vo_heading((0.0, 0.0), 50.0, 0.0, 0.0, pos, vel, rad)
        if not free:
            continue
        # independent check with the avoider's cone test (untruncated, so only obstacles
        # whose closest approach is within the 20 s horizon can object)
        rep = collision_cones(np.zeros(2), heading_velocity(50.0, h), pos, vel, rad)
        colliding = rep.status == ConeStatus.COLLIDING
        assert not np.any(colliding & (rep.time_to_collision <= 20.0))


def test_no_avoidance_mostly_collides_and_is_deterministic():
    records = [run_encounter(generate(0, i), 'no_avoidance') for i in range(6)]
    assert sum(r['collision'] for r in records) >= 5
    for r in records:
        assert r['max_curvature_ratio'] <= 1.0 + 1e-9
        if r['collision']:
            assert r['min_clearance_m'] < 0.0 and r['collision_time_s'] > 0.0
    again = run_encounter(generate(0, 2), 'no_avoidance')
    assert strip_timing([again]) == strip_timing([records[2]])


def test_paper_verified_is_deterministic_and_plans_within_kappa_max():
    enc = generate(0, 0)
    a = run_encounter(enc, 'paper_verified')
    b = run_encounter(enc, 'paper_verified')
    assert strip_timing([a]) == strip_timing([b])
    assert a['interrupts'] >= 1 and a['plans'] >= 2
    assert a['max_curvature_ratio'] <= 1.0 + 1e-9


def test_bad_configuration_name():
    with pytest.raises(ValueError, match='config_name'):
        run_encounter(generate(0, 0), 'no_such_config')


def test_bands_avoids_encounters_the_paper_method_does_not():
    ids = (3, 5)                     # paper_verified collides in both (docs/evaluation.md)
    for i in ids:
        enc = generate(0, i)
        bands = run_encounter(enc, 'bands')
        assert not bands['collision'] and bands['goal_reached'], enc.id
        assert bands['min_clearance_m'] > 0.0
        assert bands['max_curvature_ratio'] <= 1.0 + 1e-9
