"""Parameter schema of uav_sim (pure)."""

import math

import pytest

from uav_sim.config import SimConfig, ros_name


def test_defaults_are_the_paper_start_and_goal():
    c = SimConfig()
    assert (c.x0, c.y0, c.yaw0) == (0.0, 0.0, math.pi / 9)
    assert (c.goal_x, c.goal_y, c.cruise_speed, c.dt) == (200.0, 500.0, 50.0, 0.02)
    assert c.mission_spec().goal == (200.0, 500.0)


def test_obstacle_encoding_builds_constant_and_scripted_tracks():
    c = SimConfig().updated({'obstacles.x': [0.0, 100.0], 'obstacles.y': [0.0, 0.0],
                             'obstacles.vx': [3.0, 0.0], 'obstacles.vy': [4.0, 10.0],
                             'obstacles.radius': [20.0, 5.0],
                             'obstacles.waypoints': [1.0, 100.0, 50.0, 1.0, 150.0, 50.0]})
    cv, sc = c.obstacle_tracks()
    p, v = cv.state(2.0)
    assert p.tolist() == [6.0, 8.0] and v.tolist() == [3.0, 4.0]
    p, v = sc.state(5.0 + 2.5)   # 50 m north at 10 m/s, then 25 m east
    assert p.tolist() == pytest.approx([125.0, 50.0]) and v.tolist() == pytest.approx([10, 0])
    assert sc.obstacle_id == 1 and sc.radius == 5.0


@pytest.mark.parametrize('changes, match', [
    ({'cruise_speed': -1.0}, 'cruise_speed'),
    ({'mode': 'fast'}, 'mode'),
    ({'obstacles.x': [1.0]}, 'obstacles.y'),
    ({'obstacles.x': [1.0], 'obstacles.y': [1.0], 'obstacles.vx': [1.0],
      'obstacles.vy': [1.0], 'obstacles.radius': [0.0]}, 'obstacles.radius'),
    ({'obstacles.waypoints': [0.0, 1.0]}, 'multiple of 3'),
    ({'obstacles.waypoints': [2.0, 1.0, 1.0]}, 'index'),
    ({'yaw_rate_tau': 0.001}, 'stable lag'),
    ({'speed_min': 60.0}, 'speed'),
])
def test_bad_values_are_refused_with_the_name(changes, match):
    with pytest.raises(ValueError, match=match):
        SimConfig().updated(changes)


def test_unknown_names_are_ignored_and_ros_names_are_dotted():
    assert SimConfig().updated({'use_sim_time': True}) == SimConfig()
    assert ros_name('obstacles_radius') == 'obstacles.radius' and ros_name('dt') == 'dt'


def test_params_file_names_only_schema_parameters_and_loads():
    from dataclasses import fields
    from pathlib import Path

    import yaml

    path = Path(__file__).resolve().parents[2] / 'config' / 'uav_sim.yaml'
    params = yaml.safe_load(path.read_text())['uav_sim']['ros__parameters']
    flat = {}
    for key, value in params.items():
        if isinstance(value, dict):
            flat.update({f'{key}.{k}': v for k, v in value.items()})
        else:
            flat[key] = value
    known = {ros_name(f.name) for f in fields(SimConfig)}
    assert set(flat) <= known, set(flat) - known
    c = SimConfig().updated(flat)
    assert c.mission_spec().goal == (200.0, 500.0)
    (track,) = c.obstacle_tracks()
    _, v = track.state(0.0)
    assert math.hypot(*v) == pytest.approx(40.0, rel=1e-12)
    assert math.degrees(math.atan2(v[1], v[0])) == pytest.approx(6.6, abs=1e-9)
    assert c.yaw0 == math.pi / 9
