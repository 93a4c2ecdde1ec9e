"""Constraint (2) in the simulated world: the separation monitor against dense sampling."""

import math

import numpy as np
import pytest

from uav_sim.config import SimConfig
from uav_sim.fleet import SeparationMonitor

DENSE = 2000            # samples per step of the independent check
R_S = 5.0


def _dense_min(a0, a1, b0, b1):
    """Minimum centre distance over one step, by dense sampling (independent of the monitor)."""
    s = np.linspace(0.0, 1.0, DENSE + 1)[:, None]
    d = (a0 + s * (a1 - a0)) - (b0 + s * (b1 - b0))
    return float(np.min(np.hypot(d[:, 0], d[:, 1])))


def test_min_separation_and_first_loss_match_dense_sampling():
    rng = np.random.default_rng(7)
    for _ in range(30):
        n = int(rng.integers(2, 5))
        xy = rng.uniform(-100, 100, (n, 2))
        vel = rng.uniform(-40, 40, (n, 2))
        mon = SeparationMonitor([f'v{i}' for i in range(n)], R_S, 0.0, xy)
        best, loss_t = math.inf, None
        for i in range(n):
            for j in range(i + 1, n):
                d0 = float(np.hypot(*(xy[i] - xy[j])))
                best = min(best, d0 - 2 * R_S)
                if d0 < 2 * R_S and loss_t is None:
                    loss_t = 0.0
        dt = 0.1
        for k in range(60):
            nxt = xy + vel * dt
            mon.update((k + 1) * dt, nxt, np.ones(n, dtype=bool))
            for i in range(n):
                for j in range(i + 1, n):
                    d = _dense_min(xy[i], nxt[i], xy[j], nxt[j])
                    best = min(best, d - 2 * R_S)
                    if d < 2 * R_S and loss_t is None:
                        s = np.linspace(0.0, 1.0, DENSE + 1)
                        rel = (xy[i] - xy[j])[None] + s[:, None] * ((nxt[i] - nxt[j])
                                                                    - (xy[i] - xy[j]))[None]
                        first = s[np.argmax(np.hypot(rel[:, 0], rel[:, 1]) < 2 * R_S)]
                        loss_t = (k + first) * dt
            xy = nxt
        # dense sampling over-estimates a minimum by at most |dv| dt / DENSE (< 0.01 m here)
        assert mon.min_separation <= best + 1e-12
        assert mon.min_separation >= best - 80 * dt / DENSE
        if loss_t is None:
            assert mon.loss is None
        else:
            assert mon.loss is not None and abs(mon.loss.t - loss_t) <= dt / DENSE + 1e-12


def test_a_landed_vehicle_leaves_the_world():
    mon = SeparationMonitor(['a', 'b'], R_S, 0.0, [[0.0, 0.0], [100.0, 0.0]])
    # b has landed: a flies through b's last position and no loss is reported
    assert mon.update(1.0, [[200.0, 0.0], [100.0, 0.0]], [True, False]) is None
    assert mon.min_separation == pytest.approx(100.0 - 2 * R_S)


def test_head_on_pair_loses_separation_at_the_exact_time():
    # 2 x 40 m/s closing from 100 m apart: the circles meet when 10 m apart, at t = 90/80 s
    mon = SeparationMonitor(['a', 'b'], R_S, 0.0, [[0.0, 0.0], [100.0, 0.0]])
    t = 0.0
    while mon.loss is None:
        t += 0.02
        mon.update(t, [[40 * t, 0.0], [100 - 40 * t, 0.0]], [True, True])
    assert mon.loss.t == pytest.approx(90.0 / 80.0, abs=1e-9)
    assert mon.loss.pair == ('a', 'b')


@pytest.mark.parametrize('change, needle', [
    ({'fleet.names': ['a', 'b'], 'fleet.x0': [0.0]}, 'fleet.x0 has 1 values'),
    ({'fleet.names': ['a', 'a']}, 'must be unique'),
    ({'fleet.names': ['1a']}, 'namespace'),
])
def test_bad_fleet_parameters_are_named(change, needle):
    full = {'fleet.x0': [0.0] * len(change['fleet.names']), 'fleet.y0': [0.0] * 2,
            'fleet.yaw0': [0.0] * 2, 'fleet.speed': [40.0] * 2, 'fleet.goal_x': [1.0] * 2,
            'fleet.goal_y': [1.0] * 2}
    full = {k: v[:len(change['fleet.names'])] for k, v in full.items()}
    with pytest.raises(ValueError, match=needle):
        SimConfig().updated({**full, **change})


def test_without_a_fleet_the_one_vehicle_is_the_configured_one():
    c = SimConfig(x0=1.0, y0=2.0, yaw0=0.5, cruise_speed=30.0, goal_x=9.0, goal_y=8.0)
    [(name, pose, speed, spec)] = c.vehicles()
    assert (name, pose, speed, spec.goal) == ('', (1.0, 2.0, 0.5), 30.0, (9.0, 8.0))


# ---- the world's step (uav_sim.fleet.World), shared by the node and the fleet evaluation ----

def _world(fly_through=False, obstacle=None, goals=(400.0, 200.0), dt=0.02):
    from uav_sim.dynamics import VehicleModel
    from uav_sim.fleet import World
    from uav_sim.scenario import MissionSpec, constant_velocity
    from uav_sim.stepper import Vehicle

    model = VehicleModel(yaw_rate_limit=0.5)
    # a flies east along y = 0, b along y = 100, both at 40 m/s, straight (no command)
    vehicles = [Vehicle(model, (0.0, 0.0, 0.0), 40.0, dt),
                Vehicle(model, (0.0, 100.0, 0.0), 40.0, dt)]
    specs = [MissionSpec((goals[0], 0.0), 10.0, R_S, 60.0),
             MissionSpec((goals[1], 100.0), 10.0, R_S, 60.0)]
    tracks = [] if obstacle is None else [constant_velocity(7, obstacle, (0.0, 0.0), 20.0)]
    return World(['a', 'b'], vehicles, specs, tracks, R_S, dt, fleet=True,
                 fly_through=fly_through)


def _fly(world, steps=100000):
    for _ in range(steps):
        if not any(world.flying()) or (world.flights is None and world.status.finished):
            break
        world.advance()
    return world


def test_the_world_lands_each_vehicle_at_its_goal_and_ends_at_the_last_landing():
    world = _fly(_world())
    st = world.status
    assert st.outcome == 'goal_reached'
    # straight at 40 m/s: b is within 10 m of (200, 100) after 190 m, a of (400, 0) after 390 m;
    # the first sample within the tolerance is the first step at or after that distance
    first_b, first_a = math.ceil(190.0 / 40.0 / 0.02 - 1e-9), math.ceil(390.0 / 40.0 / 0.02 - 1e-9)
    assert world.monitors[1].status.outcome == 'goal_reached'
    assert world.vehicles[1].k == first_b          # b left the world when it landed
    assert world.k == world.vehicles[0].k == first_a
    assert st.t == pytest.approx(world.monitors[0].status.t)
    assert world.separation.min_separation == pytest.approx(100.0 - 2 * R_S, abs=1e-9)


def test_an_obstacle_hit_ends_the_node_world_but_the_evaluation_flies_on():
    # a 20 m obstacle at rest at (200, 0): a's safety circle meets it at x = 200 - 25 = 175 m
    node = _fly(_world(obstacle=(200.0, 0.0)))
    assert node.status.outcome == 'collision'
    assert node.status.collision_t == pytest.approx(175.0 / 40.0, abs=1e-6)
    assert node.status.collision_obstacle_id == 7
    through = _fly(_world(fly_through=True, obstacle=(200.0, 0.0)))
    assert through.monitors[0].status.outcome == 'collision'
    assert [f.status.outcome for f in through.flights] == ['goal_reached', 'goal_reached']
    assert through.k > node.k


def test_a_separation_loss_is_the_world_outcome_at_its_time():
    from uav_sim.dynamics import VehicleModel
    from uav_sim.fleet import World
    from uav_sim.scenario import MissionSpec
    from uav_sim.stepper import Vehicle

    model = VehicleModel(yaw_rate_limit=0.5)
    vehicles = [Vehicle(model, (0.0, 0.0, 0.0), 40.0, 0.02),
                Vehicle(model, (100.0, 0.0, math.pi), 40.0, 0.02)]
    specs = [MissionSpec((1000.0, 0.0), 10.0, R_S, 60.0),
             MissionSpec((-1000.0, 0.0), 10.0, R_S, 60.0)]
    world = _fly(World(['a', 'b'], vehicles, specs, [], R_S, 0.02, fleet=True))
    assert world.status.outcome == 'collision'
    # head-on at 80 m/s closing: the circles meet 10 m apart, at t = 90 / 80 s
    assert world.status.collision_t == pytest.approx(90.0 / 80.0, abs=1e-9)
    assert world.separation.loss.pair == ('a', 'b')
