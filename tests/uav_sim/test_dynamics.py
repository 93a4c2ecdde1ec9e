"""Kinematic model (6) with RK4, limits, lag and disturbances (pure, no ROS)."""

import math

import numpy as np
import pytest
from sim_tolerances import (
    ATOL_CIRCLE,
    ATOL_LAG,
    ATOL_STRAIGHT,
    RK4_RATIO_MAX,
    RK4_RATIO_MIN,
    RTOL_STATISTICS,
)

from uav_sim.disturbances import gust_initial, gust_step, sideslip
from uav_sim.dynamics import VehicleModel, body_heading, initial_state, rk4_step, simulate

PAPER_START = initial_state(0.0, 0.0, math.pi / 9.0)


def test_zero_yaw_rate_flies_a_straight_line_at_speed_v():
    v, dt, n = 50.0, 0.02, 1000
    traj = simulate(PAPER_START, dt, n, VehicleModel(), omega_cmd=0.0, speed=v)
    t = traj.t
    expect = np.stack([v * t * math.cos(math.pi / 9), v * t * math.sin(math.pi / 9)], axis=-1)
    assert np.max(np.abs(traj.states[:, :2] - expect)) < ATOL_STRAIGHT * n
    assert np.all(traj.states[:, 2] == math.pi / 9)
    step = np.hypot(*np.diff(traj.states[:, :2], axis=0).T)
    assert np.allclose(step, v * dt, rtol=1e-12, atol=0.0)


def test_constant_yaw_rate_flies_a_circle_of_radius_v_over_omega():
    # 200 random turns flown at once (the model is vectorized), 60 s each, both directions.
    rng = np.random.default_rng(2024)
    n = 200
    w = rng.uniform(0.05, 0.5, n) * rng.choice([-1.0, 1.0], n)
    psi0 = rng.uniform(-math.pi, math.pi, n)
    v = rng.uniform(10.0, 100.0, n)
    p0 = rng.uniform(-100.0, 100.0, (n, 2))
    traj = simulate(initial_state(p0[:, 0], p0[:, 1], psi0), 0.02, 3000, VehicleModel(),
                    omega_cmd=w, speed=v)
    # Centre of the turn: left of the velocity for w > 0 (anticlockwise), right for w < 0.
    centre = p0 + (v / w)[:, None] * np.stack([-np.sin(psi0), np.cos(psi0)], axis=-1)
    dist = np.linalg.norm(traj.states[..., :2] - centre, axis=-1)
    assert np.max(np.abs(dist - v / np.abs(w))) < ATOL_CIRCLE
    # Heading grows linearly and each point is where the closed form puts it.
    ang = psi0 + w * traj.t[:, None]
    assert np.max(np.abs(traj.states[..., 2] - ang)) < 1e-9
    exact = centre + (v / w)[:, None] * np.stack([np.sin(ang), -np.cos(ang)], axis=-1)
    assert np.max(np.abs(traj.states[..., :2] - exact)) < ATOL_CIRCLE


def _rich_model():
    return VehicleModel(yaw_rate_tau=0.5, sideslip_amplitude=0.1, sideslip_frequency=0.5,
                        sideslip_phase=0.3, speed_error=0.05)


def test_rk4_shows_fourth_order_convergence():
    model = _rich_model()
    x0 = initial_state(0.0, 0.0, 0.4, 0.0)
    T = 10.0

    def final(dt):
        n = int(round(T / dt))
        return simulate(x0, dt, n, model, omega_cmd=0.3, speed=50.0,
                        wind=(3.0, -2.0)).states[-1]

    ref = final(0.1 / 64)
    errors = [np.max(np.abs(final(dt) - ref)) for dt in (0.2, 0.1, 0.05)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    for r in ratios:
        assert RK4_RATIO_MIN <= r <= RK4_RATIO_MAX, (errors, ratios)


def test_yaw_rate_limit_holds_for_any_command():
    rng = np.random.default_rng(7)
    for model in (VehicleModel(yaw_rate_limit=0.3), VehicleModel(yaw_rate_limit=0.3,
                                                                 yaw_rate_tau=0.2)):
        cmds = rng.uniform(-5.0, 5.0, 500)
        traj = simulate(PAPER_START, 0.02, 500, model,
                        omega_cmd=lambda t, s, c=cmds: c[int(round(t / 0.02))])
        assert np.max(np.abs(traj.states[:, 3])) <= 0.3
        # The course never turns faster than the limit (no sideslip here).
        assert np.max(np.abs(np.diff(traj.states[:, 2]))) <= 0.3 * 0.02 * (1 + 1e-12)
    # Saturated without lag: the course turns at exactly the limit.
    traj = simulate(PAPER_START, 0.02, 100, VehicleModel(yaw_rate_limit=0.3), omega_cmd=9.0)
    assert np.allclose(traj.states[:, 2], math.pi / 9 + 0.3 * traj.t, rtol=0, atol=1e-12)


def test_lag_is_first_order():
    tau, wc = 0.8, 0.25
    model = VehicleModel(yaw_rate_tau=tau)
    traj = simulate(PAPER_START, 0.02, 400, model, omega_cmd=wc)
    t = traj.t
    assert np.max(np.abs(traj.states[:, 3] - wc * (1 - np.exp(-t / tau)))) < ATOL_LAG
    # The course integrates it: psi = psi0 + wc (t - tau (1 - exp(-t/tau))).
    psi = math.pi / 9 + wc * (t - tau * (1 - np.exp(-t / tau)))
    assert np.max(np.abs(traj.states[:, 2] - psi)) < ATOL_LAG
    # Monotone, no overshoot, 63.2 % after one time constant.
    assert np.all(np.diff(traj.states[:, 3]) > 0) and np.all(traj.states[:, 3] < wc)
    k = int(round(tau / 0.02))
    assert traj.states[k, 3] / wc == pytest.approx(1 - math.exp(-1), abs=1e-8)


def test_lag_step_must_be_resolved():
    with pytest.raises(ValueError, match='yaw_rate_tau'):
        rk4_step(0.0, PAPER_START, 0.5, 0.1, 50.0, (0.0, 0.0), VehicleModel(yaw_rate_tau=0.1))


def test_sideslip_turns_the_course_and_not_the_body():
    model = VehicleModel(sideslip_amplitude=0.2, sideslip_frequency=0.25, sideslip_phase=0.1)
    traj = simulate(PAPER_START, 0.01, 800, model, omega_cmd=0.0)
    beta, _ = sideslip(traj.t, 0.2, 0.25, 0.1)
    # psi' = omega + beta_dot, so psi - beta stays constant: the body does not yaw (omega = 0).
    assert np.allclose(traj.states[:, 2], math.pi / 9 + beta - beta[0], rtol=0, atol=1e-9)
    heading = body_heading(traj.t, traj.states, model)
    assert np.allclose(heading, heading[0], rtol=0, atol=1e-9)
    # The position moves along psi (the course), at speed v.
    vel = np.diff(traj.states[:, :2], axis=0) / 0.01
    mid = 0.5 * (traj.states[1:, 2] + traj.states[:-1, 2])
    assert np.allclose(np.arctan2(vel[:, 1], vel[:, 0]), mid, rtol=0, atol=1e-5)


def test_wind_and_speed_error_add_to_the_ground_velocity():
    model = VehicleModel(speed_error=-0.1)
    traj = simulate(initial_state(0.0, 0.0, 0.0), 0.02, 500, model, speed=50.0,
                    wind=(2.0, -3.0))
    t = traj.t[-1]
    assert np.allclose(traj.states[-1, :2], [(45.0 + 2.0) * t, -3.0 * t], rtol=1e-12)


def test_speed_limits_hold():
    model = VehicleModel(speed_min=20.0, speed_max=60.0)
    for cmd, flown in ((500.0, 60.0), (1.0, 20.0), (35.0, 35.0)):
        traj = simulate(initial_state(0.0, 0.0, 0.0), 0.1, 10, model, speed=cmd)
        assert traj.states[-1, 0] == pytest.approx(flown * 1.0, rel=1e-12)


def test_batch_equals_single_runs():
    model = _rich_model()
    x0 = initial_state([0.0, 5.0, -3.0], [0.0, 1.0, 2.0], [0.1, 1.0, -2.0])
    cmds = np.array([0.2, -0.4, 0.0])
    speeds = np.array([30.0, 50.0, 70.0])
    batch = simulate(x0, 0.02, 200, model, omega_cmd=cmds, speed=speeds)
    for i in range(3):
        one = simulate(x0[i], 0.02, 200, model, omega_cmd=cmds[i], speed=speeds[i])
        assert np.array_equal(batch.states[:, i], one.states)


def test_same_seed_gives_the_same_run_and_another_seed_another():
    model = _rich_model()

    def run(seed):
        return simulate(PAPER_START, 0.02, 300, model, omega_cmd=0.1, gust_std=2.0,
                        gust_tau=1.5, rng=np.random.default_rng(seed)).states

    assert np.array_equal(run(42), run(42))
    assert not np.allclose(run(42), run(43))


def test_gusts_need_a_generator():
    with pytest.raises(ValueError, match='rng'):
        simulate(PAPER_START, 0.02, 3, VehicleModel(), gust_std=1.0)


def test_gust_process_keeps_its_variance_and_correlation():
    rng = np.random.default_rng(1)
    sigma, tau, dt = 1.7, 2.0, 0.05
    g0 = gust_initial((200_000,), sigma, rng)
    g1 = gust_step(g0, dt, sigma, tau, rng)
    assert np.std(g0) == pytest.approx(sigma, rel=RTOL_STATISTICS)
    assert np.std(g1) == pytest.approx(sigma, rel=RTOL_STATISTICS)
    corr = np.corrcoef(g0, g1)[0, 1]
    assert corr == pytest.approx(math.exp(-dt / tau), abs=RTOL_STATISTICS)


def test_sideslip_rate_is_the_derivative():
    t = np.linspace(0.0, 5.0, 101)
    h = 1e-6
    b_plus, _ = sideslip(t + h, 0.2, 0.7, 0.4)
    b_minus, _ = sideslip(t - h, 0.2, 0.7, 0.4)
    _, rate = sideslip(t, 0.2, 0.7, 0.4)
    assert np.allclose((b_plus - b_minus) / (2 * h), rate, rtol=0, atol=1e-8)


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match='dt'):
        rk4_step(0.0, PAPER_START, 0.0, 0.1, 50.0, (0.0, 0.0), VehicleModel())
    with pytest.raises(ValueError, match='state'):
        rk4_step(0.0, np.zeros(3), 0.02, 0.1, 50.0, (0.0, 0.0), VehicleModel())
    with pytest.raises(ValueError, match='omega_cmd'):
        rk4_step(0.0, PAPER_START, 0.02, math.nan, 50.0, (0.0, 0.0), VehicleModel())
    with pytest.raises(ValueError, match='yaw_rate_limit'):
        VehicleModel(yaw_rate_limit=-1.0)


@pytest.mark.parametrize('model', [
    VehicleModel(),
    VehicleModel(yaw_rate_tau=0.3, speed_error=0.05, sideslip_amplitude=0.04,
                 sideslip_frequency=0.2, sideslip_phase=0.7),
    VehicleModel(yaw_accel_limit=0.616, speed_min=30.0, speed_max=60.0),
])
def test_a_batch_step_equals_each_uav_stepped_alone_and_an_independent_integration(model):
    # many UAVs in one call (the evaluation's and the bound's path) against one call per UAV
    # (the simulator node's fast path), and both against scipy's adaptive RK45 of the same
    # right-hand side over the step
    from scipy.integrate import solve_ivp

    from uav_sim.dynamics import derivatives, ground_velocity, limit_speed, limit_yaw_rate
    rng = np.random.default_rng(17)
    n, dt, t = 12, 0.02, 3.1
    state = np.column_stack([rng.uniform(-500, 500, (n, 2)), rng.uniform(-math.pi, math.pi, n),
                             rng.uniform(-0.4, 0.4, n)])
    omega = rng.uniform(-1.0, 1.0, n)          # some beyond the 0.5 rad/s limit
    speed = rng.uniform(20.0, 80.0, n)          # some outside the speed limits
    wind = rng.uniform(-5.0, 5.0, (n, 2))
    batch = rk4_step(t, state, dt, omega, speed, wind, model)
    assert batch.shape == (n, 4)
    for i in range(n):
        one = rk4_step(t, state[i], dt, float(omega[i]), float(speed[i]), wind[i], model)
        np.testing.assert_allclose(batch[i], one, rtol=0, atol=1e-12)
        if model.yaw_accel_limit == 0.0:
            w_cmd = float(limit_yaw_rate(omega[i], model))
            v = float(limit_speed(speed[i], model))
            s0 = state[i].copy()
            if model.yaw_rate_tau == 0.0:
                s0[3] = w_cmd
            ref = solve_ivp(lambda tt, z, w=w_cmd, v=v, i=i: derivatives(tt, z, w, v, wind[i],
                                                                         model),
                            (t, t + dt), s0, rtol=1e-12, atol=1e-12).y[:, -1]
            np.testing.assert_allclose(batch[i], ref, rtol=0, atol=1e-7)   # RK4 local error
        assert abs(batch[i, 3]) <= model.yaw_rate_limit + 1e-12
    # the ground velocity: the air velocity (1 + e) v (cos psi, sin psi) plus the wind
    g = ground_velocity(state, speed, wind, model)
    v_air = (1.0 + model.speed_error) * np.clip(speed, model.speed_min, model.speed_max)
    np.testing.assert_allclose(g[:, 0], v_air * np.cos(state[:, 2]) + wind[:, 0], atol=1e-12)
    np.testing.assert_allclose(g[:, 1], v_air * np.sin(state[:, 2]) + wind[:, 1], atol=1e-12)
    np.testing.assert_allclose(ground_velocity(state[0], speed[0], wind[0], model), g[0],
                               atol=1e-12)
