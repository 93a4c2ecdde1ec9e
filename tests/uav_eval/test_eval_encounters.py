"""The encounter generator: reproducible per ID, documented ranges, on a collision course."""

import math

import numpy as np
import pytest
from uav_eval.encounters import KINDS, generate, nominal_plan, parse_id


def test_same_id_same_encounter_in_any_order():
    a = generate(7, 3)
    _ = [generate(7, i) for i in range(6)]       # others drawn in between change nothing
    assert generate(7, 3) == a
    assert generate(7, 4) != a and generate(8, 3) != a
    assert a.id == '7:3' and parse_id(a.id) == (7, 3)


@pytest.mark.parametrize('bad', ['7', 'a:b', '1:2:3', '-1:2'])
def test_parse_id_rejects(bad):
    with pytest.raises(ValueError, match='encounter ID'):
        parse_id(bad)


def test_ranges_and_labels():
    for i in range(30):
        e = generate(1, i)
        assert e.kind in KINDS and e.obstacles[0].kind == e.kind
        assert 1 <= len(e.obstacles) <= 5
        assert 35.0 <= e.speed <= 50.0 and 200.0 <= e.detection_range <= 400.0
        assert 600.0 <= math.hypot(e.goal[0] - e.start[0], e.goal[1] - e.start[1]) <= 1000.0
        for o in e.obstacles:
            assert 10.0 <= o.radius <= 25.0
            speed = math.hypot(*o.velocity)
            lo, hi = {'head_on': (0.4, 1.0), 'crossing': (0.3, 1.0), 'overtaking': (0.2, 0.5),
                      'faster': (1.3, 1.8)}[o.kind]
            assert lo * e.speed - 1e-9 <= speed <= hi * e.speed + 1e-9


def test_obstacles_sit_on_the_nominal_path_at_their_collision_time():
    for i in range(10):
        e = generate(2, i)
        path = nominal_plan(e.start, e.goal, e.kappa_max).path
        assert path.length == pytest.approx(e.nominal_length, rel=1e-12)
        for o in e.obstacles:
            x, y, _, _ = path.evaluate(min(o.collision_time * e.speed, path.length))
            c = np.array(o.position) + np.array(o.velocity) * o.collision_time
            miss = math.hypot(c[0] - float(x), c[1] - float(y))
            assert miss <= 0.5 * (o.radius + e.safety_radius) + 1e-9
