"""
Kinematic model: what the first mutation run of ``dynamics.py`` found unchecked (issue 17).

Every broadcast form of a step (many UAVs with one command, one UAV with many commands, speeds
or winds) against an RK4 step of the documented equations written out here for one UAV (and
that step against scipy's adaptive integration of the same equations); integer inputs; the
lag's step bound at equality against RK4's closed-form amplification factor; a feedback
command that reads the state, and the gusts of ``simulate`` (per UAV, added to the wind)
against recursions written here; defaults, read-only results and the named validation errors.
"""

import math

import numpy as np
import pytest

from uav_sim.dynamics import (
    Trajectory,
    VehicleModel,
    derivatives,
    initial_state,
    rk4_step,
    simulate,
)

#: [m, rad, rad/s] the module's step against the step written here: the same method in another
#: order of operations, so they agree to rounding (measured below 1e-12 on |x| <= 500 m).
ATOL_REFERENCE = 1e-9
#: [m, rad] RK4's local error over one step of 0.02 s against an adaptive solution (the
#: bound of the existing batch test, tests/uav_sim/test_dynamics.py).
ATOL_RK4_LOCAL = 1e-7
#: closed-form identities (tests/tolerances.py RTOL_ALGEBRA); atol scaled to O(1) values
ATOL_ALGEBRA = 1e-12

MODELS = {
    'ideal': VehicleModel(),
    'lag': VehicleModel(yaw_rate_tau=0.3, speed_error=0.07, sideslip_amplitude=0.1,
                        sideslip_frequency=0.3, sideslip_phase=0.5, speed_min=20.0,
                        speed_max=70.0),
    'roll-in': VehicleModel(yaw_accel_limit=0.8, speed_error=-0.05),
    'lag and roll-in': VehicleModel(yaw_rate_tau=0.2, yaw_accel_limit=2.0,
                                    sideslip_amplitude=0.05, sideslip_frequency=0.7),
}


def _rhs(t, z, wc, v, wind, slew, model):
    """Return (x', y', psi', omega') of the documented model for one UAV, in plain floats."""
    _, _, psi, omega = z
    w_beta = 2.0 * math.pi * model.sideslip_frequency
    beta_dot = w_beta * model.sideslip_amplitude * math.cos(w_beta * t + model.sideslip_phase)
    if model.yaw_rate_tau > 0.0:
        d_omega = (wc - omega) / model.yaw_rate_tau
        if model.yaw_accel_limit > 0.0:
            d_omega = max(-model.yaw_accel_limit, min(model.yaw_accel_limit, d_omega))
    else:
        d_omega = slew
    return np.array([v * math.cos(psi) + wind[0], v * math.sin(psi) + wind[1],
                     omega + beta_dot, d_omega])


def _held(z, dt, cmd, speed, model):
    """Return the clipped command, the flown speed, the state at the step start and the slew."""
    lim = model.yaw_rate_limit
    wc = max(-lim, min(lim, float(cmd)))
    v = (1.0 + model.speed_error) * max(model.speed_min, min(model.speed_max, float(speed)))
    z = np.array(z, dtype=float)
    slew = 0.0
    if model.yaw_rate_tau == 0.0 and model.yaw_accel_limit == 0.0:
        z[3] = wc                                   # the ideal vehicle: omega jumps
    elif model.yaw_rate_tau == 0.0:
        step = model.yaw_accel_limit * dt            # roll-in: a constant slew over the step
        slew = max(-step, min(step, wc - z[3])) / dt
    return wc, v, z, slew


def _reference_step(t, z, dt, cmd, speed, wind, model):
    """Take one classical RK4 step of the documented model for one UAV (module docstring)."""
    wc, v, z, slew = _held(z, dt, cmd, speed, model)
    wind = [float(wind[0]), float(wind[1])]
    k1 = _rhs(t, z, wc, v, wind, slew, model)
    k2 = _rhs(t + dt / 2, z + dt / 2 * k1, wc, v, wind, slew, model)
    k3 = _rhs(t + dt / 2, z + dt / 2 * k2, wc, v, wind, slew, model)
    k4 = _rhs(t + dt, z + dt * k3, wc, v, wind, slew, model)
    out = z + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    out[3] = max(-model.yaw_rate_limit, min(model.yaw_rate_limit, out[3]))
    return out


def _scene(n, seed):
    rng = np.random.default_rng(seed)
    states = np.column_stack([rng.uniform(-500, 500, (n, 2)), rng.uniform(-math.pi, math.pi, n),
                              rng.uniform(-0.5, 0.5, n)])
    cmds = rng.uniform(-1.2, 1.2, n)             # some beyond the 0.5 rad/s limit
    speeds = rng.uniform(5.0, 120.0, n)          # some outside the speed limits
    winds = rng.uniform(-6.0, 6.0, (n, 2))
    return states, cmds, speeds, winds


def _forms(states, cmds, speeds, winds):
    """Yield (label, state, omega_cmd, speed, wind): every broadcast form rk4_step documents."""
    s0, c0, v0, w0 = states[0], float(cmds[0]), float(speeds[0]), winds[0]
    yield 'many UAVs', states, cmds, speeds, winds
    yield 'many UAVs, one command', states, c0, speeds, winds
    yield 'many UAVs, one command, speed and wind', states, c0, v0, w0
    yield 'many UAVs, one speed', states, cmds, v0, winds
    yield 'one UAV, many commands', s0, cmds, v0, w0
    yield 'one UAV, many speeds', s0, c0, speeds, w0
    yield 'one UAV', s0, c0, v0, w0
    yield 'one UAV, as tuples', tuple(s0), c0, v0, tuple(w0)


def _elements(state, cmd, speed, wind):
    """Split broadcast inputs into one (state, cmd, speed, wind) per UAV, in C order."""
    state, wind = np.asarray(state, dtype=float), np.asarray(wind, dtype=float)
    lead = np.broadcast_shapes(state.shape[:-1], np.shape(cmd), np.shape(speed),
                               wind.shape[:-1])
    s = np.broadcast_to(state, lead + (4,)).reshape(-1, 4)
    c = np.broadcast_to(cmd, lead).reshape(-1)
    v = np.broadcast_to(speed, lead).reshape(-1)
    w = np.broadcast_to(wind, lead + (2,)).reshape(-1, 2)
    return lead, list(zip(s, c, v, w, strict=True))


@pytest.mark.parametrize('name', list(MODELS))
def test_every_broadcast_form_of_a_step_equals_the_step_of_each_uav(name):
    model = MODELS[name]
    t, dt = 3.1, 0.02
    for label, state, cmd, speed, wind in _forms(*_scene(6, 29)):
        lead, parts = _elements(state, cmd, speed, wind)
        got = rk4_step(t, state, dt, cmd, speed, wind, model)
        assert got.shape == lead + (4,), label
        for row, (s, c, v, w) in zip(got.reshape(-1, 4), parts, strict=True):
            np.testing.assert_allclose(row, _reference_step(t, s, dt, c, v, w, model),
                                       rtol=0, atol=ATOL_REFERENCE, err_msg=label)


@pytest.mark.parametrize('name', list(MODELS))
def test_one_uav_under_many_winds_equals_the_step_under_each(name):
    # documented (wind: shape (..., 2); every function broadcasts over leading axes); before
    # the fix (found by mutation testing) a ValueError 'could not broadcast'
    model = MODELS[name]
    states, cmds, speeds, winds = _scene(6, 29)
    got = rk4_step(3.1, states[0], 0.02, float(cmds[0]), float(speeds[0]), winds, model)
    for row, w in zip(got, winds, strict=True):
        np.testing.assert_allclose(row, _reference_step(3.1, states[0], 0.02, cmds[0],
                                                        speeds[0], w, model),
                                   rtol=0, atol=ATOL_REFERENCE)


@pytest.mark.parametrize('name', ['ideal', 'lag'])
def test_the_reference_step_is_the_ode_over_the_step(name):
    # the step written here against scipy's adaptive RK45 of its own right-hand side: it is
    # RK4 of the documented equations (smooth models; the clipped lag has a kink)
    from scipy.integrate import solve_ivp

    model = MODELS[name]
    t, dt = 3.1, 0.02
    for s, c, v, w in zip(*_scene(6, 31), strict=True):
        wc, v_flown, z0, slew = _held(s, dt, c, v, model)
        ref = solve_ivp(lambda tt, z, wc=wc, v=v_flown, w=w, slew=slew:
                        _rhs(tt, z, wc, v, w, slew, model),
                        (t, t + dt), z0, rtol=1e-12, atol=1e-12).y[:, -1]
        np.testing.assert_allclose(_reference_step(t, s, dt, c, v, w, model), ref, rtol=0,
                                   atol=ATOL_RK4_LOCAL)


@pytest.mark.parametrize('name', ['lag', 'lag and roll-in'])
def test_derivatives_broadcast_one_state_over_many_commands_and_speeds(name):
    model = MODELS[name]
    states, cmds, speeds, winds = _scene(5, 37)
    for state, cmd, speed in ((states, cmds, speeds), (states, 0.1, 30.0),
                              (states[0], cmds, 30.0), (states[0], 0.1, speeds)):
        lead, parts = _elements(state, cmd, speed, winds[0])
        got = derivatives(1.7, state, cmd, speed, winds[0], model)
        assert got.shape == lead + (4,)
        for row, (s, c, v, w) in zip(got.reshape(-1, 4), parts, strict=True):
            # derivatives takes the command and the speed as already limited
            want = _rhs(1.7, s, c, (1.0 + model.speed_error) * v, w, 0.0, model)
            np.testing.assert_allclose(row, want, rtol=0, atol=ATOL_ALGEBRA * 100)


def test_integer_inputs_give_float_states():
    state = initial_state(1, 2, 0, 0)
    assert state.dtype == np.float64
    state[2] += 0.25                                 # an integer array would truncate this
    assert state[2] == 0.25
    # a batch of integer states under the ideal vehicle: omega takes the (float) command
    ints = np.array([[1, 2, 0, 0], [3, 4, 1, 0]])
    cmds = np.array([0.3, -0.2])
    got = rk4_step(1.0, ints, 0.02, cmds, 40.0, (1, 2), VehicleModel())
    for row, s, c in zip(got, ints, cmds, strict=True):
        np.testing.assert_allclose(row, _reference_step(1.0, s, 0.02, c, 40.0, (1, 2),
                                                        VehicleModel()),
                                   rtol=0, atol=ATOL_REFERENCE)
    traj = Trajectory([0, 1], [[0, 0, 0, 0], [1, 0, 0, 0]], [[0, 0], [0, 0]])
    assert traj.t.dtype == traj.states.dtype == traj.gusts.dtype == np.float64


def test_the_initial_yaw_rate_defaults_to_zero_and_non_finite_values_are_named():
    assert initial_state(1.0, 2.0, 0.5).tolist() == [1.0, 2.0, 0.5, 0.0]
    with pytest.raises(ValueError, match=r'^initial state must be finite, got \[1\.0, nan'):
        initial_state(1.0, math.nan, 0.5)


def test_the_arrays_of_a_trajectory_are_read_only():
    traj = simulate(initial_state(0.0, 0.0, 0.0), 0.1, 3, VehicleModel())
    for arr in (traj.t, traj.states, traj.gusts):
        with pytest.raises(ValueError, match='read-only'):
            arr[0, ...] = 1.0


def test_equal_speed_limits_make_a_fixed_speed_vehicle():
    model = VehicleModel(speed_min=50.0, speed_max=50.0)
    for cmd in (10.0, 50.0, 400.0):
        traj = simulate(initial_state(0.0, 0.0, 0.0), 0.125, 8, model, speed=cmd)
        assert traj.states[-1, 0] == pytest.approx(50.0, rel=ATOL_ALGEBRA)   # 50 m/s for 1 s
    with pytest.raises(ValueError, match=r'^speed_min=60\.0 must be <= speed_max=50\.0$'):
        VehicleModel(speed_min=60.0, speed_max=50.0)


@pytest.mark.parametrize('batch', [False, True])
def test_the_lag_step_bound_is_inclusive_and_rk4_damps_there(batch):
    # dt = 2.5 tau exactly (dyadic): allowed. On the linear lag, RK4 multiplies the error by
    # R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 at z = -dt/tau = -2.5, which lies in (0, 1).
    tau, dt, wc = 0.25, 0.625, 0.4
    model = VehicleModel(yaw_rate_tau=tau)
    z = -dt / tau
    r = 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24
    assert 0.0 < r < 1.0
    state = initial_state(0.0, 0.0, 0.0, 0.0)
    cmd = wc
    if batch:
        state, cmd = np.stack([state, state]), np.array([wc, wc])
    got = rk4_step(0.0, state, dt, cmd, 50.0, np.zeros(2), model)
    np.testing.assert_allclose(got[..., 3], wc * (1.0 - r), rtol=0, atol=ATOL_ALGEBRA)
    with pytest.raises(ValueError,
                       match=r'^dt=0\.62500\d* must be <= 2\.5 \* yaw_rate_tau=0\.625 for'):
        rk4_step(0.0, state, math.nextafter(dt, 1.0), cmd, 50.0, np.zeros(2), model)


@pytest.mark.parametrize('batch', [False, True])
@pytest.mark.parametrize('name', ['state', 'omega_cmd', 'speed', 'wind'])
def test_a_non_finite_input_is_named_on_both_paths(name, batch):
    args = {'state': initial_state(1.0, 2.0, 0.3), 'omega_cmd': 0.1, 'speed': 40.0,
            'wind': np.array([1.0, -2.0])}
    if batch:
        args = {'state': np.stack([args['state']] * 3), 'omega_cmd': np.full(3, 0.1),
                'speed': np.full(3, 40.0), 'wind': np.tile(args['wind'], (3, 1))}
    bad = np.array(args[name], dtype=float)
    bad.flat[min(1, bad.size - 1)] = math.inf if name == 'wind' else math.nan
    args[name] = bad if bad.ndim else float(bad)
    # the batch path lists the offending array; the one-UAV path gives only the name
    match = rf'^{name} must be finite, got ' + (r'\[' if batch else '')
    with pytest.raises(ValueError, match=match):
        rk4_step(0.0, args['state'], 0.02, args['omega_cmd'], args['speed'], args['wind'],
                 VehicleModel())


def test_n_steps_zero_gives_the_initial_state_and_bad_counts_are_named():
    s0 = initial_state(3.0, 4.0, 0.5)
    traj = simulate(s0, 0.1, 0, VehicleModel(), t0=2.0)
    assert traj.t.tolist() == [2.0]
    assert traj.states.tolist() == [s0.tolist()]
    assert len(simulate(s0, 0.1, 3.0, VehicleModel()).t) == 4      # an integral float is fine
    for n in (-1, 2.5):
        with pytest.raises(ValueError, match=rf'^n_steps must be an integer >= 0, got {n}$'):
            simulate(s0, 0.1, n, VehicleModel())


def test_simulate_flies_50_m_s_by_default():
    traj = simulate(initial_state(0.0, 0.0, 0.0), 0.125, 8, VehicleModel())
    assert traj.states[-1, 0] == pytest.approx(50.0, rel=ATOL_ALGEBRA)
    assert traj.states[-1, 1] == 0.0


def _gauss_markov(rng, shape, n, dt, sigma, tau):
    """Return n + 1 gusts of the documented process: N(0, sigma^2), then the exact transition."""
    a = math.exp(-dt / tau)
    g = [sigma * rng.standard_normal(shape)]
    for _ in range(n):
        g.append(a * g[-1] + sigma * math.sqrt(1.0 - a * a) * rng.standard_normal(shape))
    return np.stack(g)


def test_the_default_gust_correlation_time_is_one_second():
    dt, n, sigma = 0.05, 40, 1.5
    traj = simulate(initial_state(0.0, 0.0, 0.0), dt, n, VehicleModel(), gust_std=sigma,
                    rng=np.random.default_rng(11))
    want = _gauss_markov(np.random.default_rng(11), (2,), n, dt, sigma, 1.0)
    np.testing.assert_allclose(traj.gusts, want, rtol=0, atol=ATOL_ALGEBRA)


def test_each_uav_has_its_own_gust_and_the_gust_adds_to_the_wind():
    # straight flight of the ideal vehicle: each step moves by dt (v cos psi + w + g_k), the
    # gust g_k held over step k
    dt, n, sigma, tau, v = 0.05, 60, 2.0, 1.5, 40.0
    wind = np.array([2.0, -1.0])
    s0 = initial_state([0.0, 100.0, -50.0], [0.0, 20.0, 30.0], [0.3, -1.0, 2.5])
    traj = simulate(s0, dt, n, VehicleModel(), speed=v, wind=wind, gust_std=sigma,
                    gust_tau=tau, rng=np.random.default_rng(5))
    want = _gauss_markov(np.random.default_rng(5), (3, 2), n, dt, sigma, tau)
    assert traj.gusts.shape == (n + 1, 3, 2)
    np.testing.assert_allclose(traj.gusts, want, rtol=0, atol=ATOL_ALGEBRA)
    assert np.min(np.abs(np.diff(traj.gusts, axis=1))) > 0.0    # independent draws per UAV
    air = v * np.stack([np.cos(s0[:, 2]), np.sin(s0[:, 2])], axis=-1)
    steps = dt * (air + wind + want[:-1])
    pos = s0[:, :2] + np.concatenate([np.zeros((1, 3, 2)), np.cumsum(steps, axis=0)])
    np.testing.assert_allclose(traj.states[..., :2], pos, rtol=0, atol=ATOL_REFERENCE)
    # and without gusts: zeros of the same per-UAV shape
    calm = simulate(s0, dt, 2, VehicleModel())
    assert calm.gusts.shape == (3, 3, 2) and not np.any(calm.gusts)


def test_a_feedback_command_reads_the_state_at_the_start_of_each_step():
    # omega_cmd(t, state) = -k psi + c t, clipped to 0.5 rad/s; the ideal vehicle holds it over
    # the step, so psi_{k+1} = psi_k + dt sat(-k psi_k + c t_k) exactly (to rounding)
    k, c, dt, n, t0 = 0.8, 0.05, 0.05, 100, 1.5
    s0 = initial_state([0.0, 10.0, 20.0], 0.0, [2.0, -0.3, -2.5])
    traj = simulate(s0, dt, n, VehicleModel(), omega_cmd=lambda t, s: -k * s[..., 2] + c * t,
                    t0=t0)
    psi = [s0[:, 2]]
    for i in range(n):
        psi.append(psi[-1] + dt * np.clip(-k * psi[-1] + c * (t0 + i * dt), -0.5, 0.5))
    np.testing.assert_allclose(traj.states[..., 2], np.stack(psi), rtol=0, atol=ATOL_ALGEBRA)
