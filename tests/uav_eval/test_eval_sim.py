"""The batch simulator: exact-path shortcut, direct VO, collision course, determinism."""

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
from uav_eval.fastpath import FastPHPath
from uav_eval.report import strip_timing
from uav_eval.simulate import direct_vo_heading, locate, run_encounter

from ph_planner.path import plan_path
from vo_avoider.cones import ConeStatus, collision_cones, heading_velocity
from vo_avoider.threats import locate_on_path


@pytest.fixture(scope='module')
def three_segment_path():
    poses = [(0.0, 0.0, math.pi / 9), (250.0, 200.0, 1.0), (200.0, 500.0, 17 * math.pi / 18)]
    return plan_path(poses, 0.01).path


def test_fast_path_equals_ph_path(three_segment_path):
    path = three_segment_path
    fast = FastPHPath(path)
    s = np.concatenate([np.linspace(0.0, path.length, 777), path.breaks, [-5.0, 1e6]])
    x, y, h, k = path.evaluate(s)
    got = np.array([fast.evaluate(float(v)) for v in s])
    assert np.max(np.abs(got[:, 0] - x)) <= ATOL_FASTPATH_XY
    assert np.max(np.abs(got[:, 1] - y)) <= ATOL_FASTPATH_XY
    dh = np.angle(np.exp(1j * (got[:, 2] - h)))
    assert np.max(np.abs(dh)) <= ATOL_FASTPATH_ANGLE
    assert np.max(np.abs(got[:, 3] - k)) <= ATOL_FASTPATH_KAPPA
    # arrays go to PHPath itself
    assert np.array_equal(fast.evaluate(s)[0], x)


def test_locate_agrees_with_locate_on_path(three_segment_path):
    fast = FastPHPath(three_segment_path)
    rng = np.random.default_rng(5)
    for _ in range(40):
        s = rng.uniform(0.0, fast.length)
        x, y, h, _ = fast.evaluate(s)
        off = rng.uniform(-30.0, 30.0)
        p = (x - off * math.sin(h), y + off * math.cos(h))
        assert locate(fast, p) == pytest.approx(locate_on_path(three_segment_path, p),
                                                abs=ATOL_LOCATE)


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
