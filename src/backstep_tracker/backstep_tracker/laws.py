"""
Path-following laws behind one interface, and the stateful ``Tracker`` that runs one of them.

Every law has ``command(state, path, s, config, dt) -> LawOutput(omega, s_dot, diagnostics)``:
``state`` the UAV (REP-103 position, course, speed, sideslip rate), ``s`` the arc length of the
virtual target (integrated from ``s_dot`` by the tracker) or, for the look-ahead laws
(``uses_projection``), of the closest point. ``omega`` is the unsaturated yaw rate [rad/s];
the :class:`Tracker` saturates it, handles joining a new path and the end of the path.

Laws (names in :data:`backstep_tracker.config.LAWS`):

- ``backstepping``: the paper's law (20), completed per ERRATA (see :class:`PaperBackstepping`);
- ``backstepping_tuned``: our documented improvement: the paper's design steps (8), (16), (20)
  with a bounded virtual control psi_d(y_e) and a quadratic V1 (see :class:`TunedBackstepping`);
- ``lsp``: Lapierre, Soetanto and Pascoal (2003);
- ``l1``: Park, Deyst and How (2004);
- ``pure_pursuit``: Coulter (1992), look-ahead in arc length.

Sign conventions are those of :mod:`backstep_tracker.frenet`: y_e > 0 left of the path,
psi_e = psi_path - psi, omega > 0 anticlockwise, psi_e' = c s' - omega - beta' (11).
"""

from dataclasses import dataclass, field
import math

import numpy as np

from backstep_tracker.config import LAWS, TrackerConfig
from backstep_tracker.frenet import error_rates, frenet_errors, wrap_angle


@dataclass(frozen=True)
class VehicleState:
    """
    UAV state seen by the laws.

    Attributes
    ----------
    x, y : float
        Position [m], REP-103 world frame.
    psi : float
        Course [rad] (direction of the velocity, from +x anticlockwise).
    v : float
        Speed [m/s].
    beta_dot : float
        Sideslip rate estimate [rad/s] (used only when ``config.use_beta_dot``).

    """

    x: float
    y: float
    psi: float
    v: float
    beta_dot: float = 0.0

    def __post_init__(self):
        for name in ('x', 'y', 'psi', 'v', 'beta_dot'):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f'state.{name} must be finite, got {value!r}')
        if self.v < 0.0:
            raise ValueError(f'state.v must be >= 0 [m/s], got {self.v!r}')


def odometry_state(t, x, y, yaw, course, ground_speed, previous=None):
    """
    Return (VehicleState, beta): what the tracker takes from one odometry sample.

    The course and the speed are the direction and norm of the ground velocity (the odometry
    twist), not the body yaw: with wind or sideslip they differ by beta = course - yaw, whose
    difference quotient against ``previous`` = (t, beta) of the sample before is the sideslip
    rate estimate (0 without one; used only with ``use_beta_dot``). The tracker node, the
    evaluation and :func:`backstep_tracker.closed_loop.fly` all build the tracker's state here.
    """
    beta = float(wrap_angle(course - yaw))
    beta_dot = 0.0
    if previous is not None and t > previous[0]:
        beta_dot = float(wrap_angle(beta - previous[1])) / (t - previous[0])
    return VehicleState(float(x), float(y), float(course), float(ground_speed), beta_dot), beta


@dataclass(frozen=True)
class LawOutput:
    """
    Result of one law evaluation.

    Attributes
    ----------
    omega : float
        Yaw-rate command before saturation [rad/s].
    s_dot : float
        Virtual-target speed [m/s] (ignored by the tracker for projection laws).
    diagnostics : dict
        Law-specific internals (z1, z2, psi_d, V2, ...), all finite floats.

    """

    omega: float
    s_dot: float
    diagnostics: dict = field(default_factory=dict)


def _errors(state, path, s, known=None):
    """Serret-Frenet errors of ``state`` at ``s``, or ``known`` (the tracker's, of this step)."""
    if known is not None:
        return known
    x_e, y_e, psi_e, c = frenet_errors((state.x, state.y), float(state.psi), path, s)
    return float(x_e), float(y_e), float(psi_e), float(c)


def _speed(state, config):
    """Speed used by the laws: the measured one, or the cruise speed below 1 m/s (start-up)."""
    return state.v if state.v > 1.0 else config.cruise_speed


def _beta_dot(state, config):
    return state.beta_dot if config.use_beta_dot else 0.0


def _sin_ratio(a, b):
    """
    Return lambda = (sin a - sin b) / (a - b) = int_0^1 cos(b + tau (a - b)) dtau, (8).

    Notes
    -----
    Computed as cos((a + b)/2) sinc((a - b)/2), exact and finite for a = b.

    """
    h = 0.5 * (a - b)
    sinc = 1.0 - h * h / 6.0 if abs(h) < 1e-6 else math.sin(h) / h
    return math.cos(0.5 * (a + b)) * sinc


class Law:
    """Base class: stateless laws ignore ``dt``; ``rebase`` is called after a path switch."""

    name = ''
    uses_projection = False

    def reset(self):
        """Forget any internal memory."""

    def rebase(self):
        """Keep rate estimates but forget the previous sample (new path, same flight)."""

    def command(self, state, path, s, config, dt=0.0, errors=None):
        """
        Return the law's LawOutput for ``state`` about the target at ``s``.

        ``errors`` is (x_e, y_e, psi_e, c) at ``s`` when the caller (the Tracker) has them
        already; a law computes them itself when it is None.

        """
        raise NotImplementedError


class PaperBackstepping(Law):
    """
    The paper's backstepping law (20), completed where the paper is silent (ERRATA 3-4).

    Notes
    -----
    With x1 = x_e, x2 = y_e, x3 = psi_e, z1 = x1^2 + x2^2 (12) and V1 = z1^2/4:

    - s_dot = v cos x3 - k x1: the virtual-target speed the paper leaves free (ERRATA;
      Lapierre et al. 2003, whose along-track error is -x_e here, hence the minus).
    - psi_d explicit (ERRATA on (14)): identity (8) turns (14) into
      z2 = x1 s_dot - v x1 cos x3 - v x2 sin x3 + lambda1 z1,  psi_d = x3 - z2,
      which needs no division by y_e (tests check it against the implicit (14)).
      With this s_dot, z2 = (lambda1 - k) x1^2 + lambda1 x2^2 - v x2 sin x3.
    - (20) u = c s_dot - beta_dot - psi_d_dot + z1 + lambda2 z2 is an algebraic loop, since
      psi_d_dot = x3_dot - z2_dot contains u through (11). Two ways, ``psi_d_dot_method``:

      * ``solve``: (20) is equivalent to z2_dot = -z1 - lambda2 z2 (which gives (21)).
        z2_dot = A + B (u - c s_dot + beta_dot) with A = dz2/dx1 x1_dot + dz2/dx2 x2_dot and
        B = -dz2/dx3 = v x2 cos x3, so u = c s_dot - beta_dot - (A + z1 + lambda2 z2)/B,
        regularized as u = c s_dot - beta_dot - (A + z1 + lambda2 z2) B / (B^2 + eps^2)
        where B vanishes (on the path and at psi_e = +-90 deg). Only the correction to the
        curvature feed-forward is regularized, so zero error gives exactly u = c s_dot;
      * ``filter``: psi_d_dot from a first-order filtered finite difference of psi_d
        (time constant ``filter_tau``), using the previous sample, then (20) explicitly.

    - beta_dot: the measured estimate when ``use_beta_dot``, else 0.
    - Saturation is applied by the tracker; (21) holds only while |u| <= omega_max.

    Note that z1 [m^2] and z2 (which mixes rad, m^2/s and lambda1 m^4) are not
    dimensionally consistent; V2 (16) = z1^2/4 + z2^2/2 is still a valid Lyapunov function
    of the (z1, z2) system z1' = 2 (z2 - lambda1 z1), z2' = -z1 - lambda2 z2, whose slow
    eigenvalue is about -(2 lambda1 lambda2 + 2)/(lambda2 + 2 lambda1) = -0.137 1/s for the
    paper's gains: the distance |e| = sqrt(z1) decays with a time constant of about 15 s.

    """

    name = 'backstepping'

    def __init__(self):
        self.reset()

    def reset(self):
        self._prev = None      # (x3, z2) of the previous call (filter method)
        self._rate = 0.0       # filtered psi_d_dot [rad/s]

    def rebase(self):
        self._prev = None

    @staticmethod
    def terms(x1, x2, x3, c, v, config):
        """Return a dict of s_dot, z1, z2, psi_d, A, B, V2 of the completed law (Notes)."""
        k, lam1 = config.k_s, config.lambda1
        s_dot = v * math.cos(x3) - k * x1
        z1 = x1 * x1 + x2 * x2
        z2 = x1 * s_dot - v * x1 * math.cos(x3) - v * x2 * math.sin(x3) + lam1 * z1
        psi_d = x3 - z2
        # z2 = (lam1 - k) x1^2 + lam1 x2^2 - v x2 sin x3 and its partial derivatives:
        d1 = 2.0 * (lam1 - k) * x1
        d2 = 2.0 * lam1 * x2 - v * math.sin(x3)
        d3 = -v * x2 * math.cos(x3)
        x1_dot, x2_dot, _ = error_rates(x1, x2, x3, c, s_dot, v, 0.0)   # (9), (10)
        a = d1 * x1_dot + d2 * x2_dot
        return {'s_dot': s_dot, 'z1': z1, 'z2': z2, 'psi_d': psi_d, 'A': a, 'B': -d3,
                'V2': 0.25 * z1 * z1 + 0.5 * z2 * z2}

    def command(self, state, path, s, config, dt=0.0, errors=None):
        x1, x2, x3, c = _errors(state, path, s, errors)
        v = _speed(state, config)
        beta_dot = _beta_dot(state, config)
        t = self.terms(x1, x2, x3, c, v, config)
        z1, z2 = t['z1'], t['z2']
        if config.psi_d_dot_method == 'solve':
            b = t['B']
            residual = t['A'] + z1 + config.lambda2 * z2
            u = c * t['s_dot'] - beta_dot - residual * b / (b * b + config.solve_epsilon ** 2)
            psi_d_dot = c * t['s_dot'] - beta_dot - u + z1 + config.lambda2 * z2
        else:
            if self._prev is not None and dt > 0.0:
                raw = (float(wrap_angle(x3 - self._prev[0])) - (z2 - self._prev[1])) / dt
                self._rate += dt / (config.filter_tau + dt) * (raw - self._rate)
            self._prev = (x3, z2)
            psi_d_dot = self._rate
            u = c * t['s_dot'] - beta_dot - psi_d_dot + z1 + config.lambda2 * z2
        diag = {k: t[k] for k in ('z1', 'z2', 'psi_d', 'B', 'V2')}
        diag['psi_d_dot'] = psi_d_dot
        return LawOutput(u, t['s_dot'], diag)


def _bounded_backstepping(x1, x2, x3, c, v, beta_dot, k, psi_d, dpsi_d_dy, gamma, gain):
    """
    Backstepping with a virtual control psi_d(y_e) and V2 = (x1^2 + x2^2)/2 + z2^2/(2 gamma).

    Returns (omega, s_dot, diagnostics). Shared by the tuned law and LSP, which differ only in
    the shape of psi_d.

    """
    s_dot = v * math.cos(x3) - k * x1
    _, x2_dot, _ = error_rates(x1, x2, x3, c, s_dot, v, 0.0)            # (10) corrected
    psi_d_dot = dpsi_d_dy * x2_dot
    z2 = float(wrap_angle(x3 - psi_d))
    lam = _sin_ratio(psi_d + z2, psi_d)
    omega = c * s_dot - beta_dot - psi_d_dot - gamma * v * lam * x2 + gain * z2
    v2 = 0.5 * (x1 * x1 + x2 * x2) + (0.5 * z2 * z2 / gamma if gamma > 0.0 else 0.0)
    return omega, s_dot, {'z2': z2, 'psi_d': psi_d, 'psi_d_dot': psi_d_dot, 'lambda': lam,
                          'V2': v2}


class TunedBackstepping(Law):
    """
    Our improvement of the paper's law: same design steps, well-posed virtual control.

    Notes
    -----
    Departures from the paper, each because the printed design cannot meet the targets:

    - V1 = (x1^2 + x2^2)/2 instead of z1^2/4 (12): the quartic V1 makes the convergence
      rate vanish near the path (the slow mode of lambda1, see :class:`PaperBackstepping`);
    - virtual control psi_d = atan(x2 / Delta), a function of the position error only,
      bounded by 90 deg (the paper's psi_d = x3 - z2 depends on x3 itself, which creates the
      algebraic loop of (20) and its singularity on the path);
    - with s_dot = v cos x3 - k x1: V1' = -k x1^2 - v x2 sin x3, and by (8)
      sin x3 = sin psi_d + lambda z2 with z2 = x3 - psi_d;
    - V2 = V1 + z2^2 / (2 gamma) (16 with a weight that makes the units consistent) and the
      law in the form of (20), with the cross term the derivative really produces in the
      place of z1:
      omega = c s_dot - beta_dot - psi_d_dot - gamma v lambda x2 + lambda2 z2,
      psi_d_dot = Delta x2_dot / (Delta^2 + x2^2) with x2_dot from (10): explicit, no loop.
      Then V2' = -k x1^2 - v x2 sin(psi_d) - (lambda2/gamma) z2^2 <= 0.

    This is structurally the law of Lapierre et al. (2003) with an arctangent approach angle.

    """

    name = 'backstepping_tuned'

    def command(self, state, path, s, config, dt=0.0, errors=None):
        x1, x2, x3, c = _errors(state, path, s, errors)
        v = _speed(state, config)
        delta = config.tuned_lookahead
        psi_d = math.atan(x2 / delta)
        slope = delta / (delta * delta + x2 * x2)
        omega, s_dot, diag = _bounded_backstepping(
            x1, x2, x3, c, v, _beta_dot(state, config), config.k_s, psi_d, slope,
            config.tuned_gamma, config.tuned_lambda2)
        return LawOutput(omega, s_dot, diag)


class LapierreSoetantoPascoal(Law):
    """
    Path following of Lapierre, Soetanto and Pascoal (2003), in this package's signs.

    Notes
    -----
    Approach angle delta = -theta_a tanh(k_delta y1) with their psi_e = psi - psi_path and
    y1 = y_e; here psi_e has the opposite sign, so psi_d = +theta_a tanh(k_delta y_e).
    s_dot = v cos psi_e + k s1 with their s1 = -x_e. Heading law with curvature feed-forward:
    omega = c s_dot - beta_dot - psi_d_dot - gamma v y_e (sin psi_e - sin psi_d)/(psi_e - psi_d)
    + k2 (psi_e - psi_d).

    References
    ----------
    L. Lapierre, D. Soetanto, A. Pascoal, "Nonlinear path following with applications to the
    control of autonomous underwater vehicles", 42nd IEEE CDC, 2003.

    """

    name = 'lsp'

    def command(self, state, path, s, config, dt=0.0, errors=None):
        x1, x2, x3, c = _errors(state, path, s, errors)
        v = _speed(state, config)
        th = math.tanh(config.lsp_k_delta * x2)
        psi_d = config.lsp_theta_a * th
        slope = config.lsp_theta_a * config.lsp_k_delta * (1.0 - th * th)
        omega, s_dot, diag = _bounded_backstepping(
            x1, x2, x3, c, v, _beta_dot(state, config), config.k_s, psi_d, slope,
            config.lsp_gamma, config.lsp_k2)
        return LawOutput(omega, s_dot, diag)


def _aim(state, px, py):
    """Return (eta, distance): angle from the course to the line of sight, clamped to 90 deg."""
    dx, dy = px - state.x, py - state.y
    dist = math.hypot(dx, dy)
    eta = float(wrap_angle(math.atan2(dy, dx) - state.psi)) if dist > 1e-9 else 0.0
    return max(-0.5 * math.pi, min(0.5 * math.pi, eta)), dist


class L1Guidance(Law):
    """
    L1 guidance of Park, Deyst and How (2004).

    Notes
    -----
    The reference point is the first point of the path ahead of the closest point at the
    distance L1 from the UAV (the path is continued by its end tangent); if the UAV is farther
    than L1 from the path, the closest point is used. a_cmd = 2 v^2 / L1 sin(eta), with eta the
    angle from the velocity to the line of sight, and omega = a_cmd / v. eta is clamped to
    +-90 deg (the usual practice, so that a UAV flying away turns at full rate). On a circle
    the law is exact: sin(eta) = L1 / (2R) gives omega = v / R.

    References
    ----------
    S. Park, J. Deyst, J. How, "A new nonlinear guidance logic for trajectory tracking",
    AIAA GNC Conference, 2004.

    """

    name = 'l1'
    uses_projection = True

    def command(self, state, path, s, config, dt=0.0, errors=None):
        x1, x2, x3, c = _errors(state, path, s, errors)
        v = _speed(state, config)
        l1 = config.l1_distance
        d0 = math.hypot(x1, x2)
        s_ref = s
        if d0 < l1:
            n = int(math.ceil((l1 + d0) / 1.0)) + 2
            grid = s + np.linspace(0.0, l1 + d0 + 1.0, n)
            px, py = _extended_xy(path, grid)
            dist = np.hypot(px - state.x, py - state.y)
            idx = int(np.argmax(dist >= l1)) if np.any(dist >= l1) else n - 1
            if idx > 0:
                f0, f1 = dist[idx - 1] - l1, dist[idx] - l1
                w = f0 / (f0 - f1) if f1 != f0 else 1.0
                s_ref = float(grid[idx - 1] + w * (grid[idx] - grid[idx - 1]))
            else:
                s_ref = float(grid[0])
        px, py = _extended_xy(path, np.array([s_ref]))
        eta, _ = _aim(state, float(px[0]), float(py[0]))
        omega = 2.0 * v * math.sin(eta) / l1
        return LawOutput(omega, v * math.cos(x3), {'eta': eta, 's_ref': s_ref})


class PurePursuit(Law):
    """
    Pure pursuit (Coulter 1992) of the point at arc length s + L_d, L_d = ``pp_lookahead``.

    Notes
    -----
    omega = 2 v sin(alpha) / l, alpha the angle from the velocity to the look-ahead point and
    l its distance (the curvature of the arc through the UAV tangent to its velocity).

    References
    ----------
    R. C. Coulter, "Implementation of the pure pursuit path tracking algorithm",
    CMU-RI-TR-92-01, 1992.

    """

    name = 'pure_pursuit'
    uses_projection = True

    def command(self, state, path, s, config, dt=0.0, errors=None):
        x1, x2, x3, c = _errors(state, path, s, errors)
        v = _speed(state, config)
        px, py = _extended_xy(path, np.array([s + config.pp_lookahead]))
        alpha, dist = _aim(state, float(px[0]), float(py[0]))
        omega = 2.0 * v * math.sin(alpha) / max(dist, 1e-6)
        return LawOutput(omega, v * math.cos(x3), {'alpha': alpha})


def _extended_xy(path, s):
    """Positions at arc lengths ``s`` [m], the path continued by its end tangents."""
    x, y, _, _ = path.evaluate(s)
    x, y = np.array(x, dtype=float), np.array(y, dtype=float)
    for side, s_end in ((s > path.length, path.length), (s < 0.0, 0.0)):
        if np.any(side):
            ex, ey, eh, _ = (float(v) for v in path.evaluate(s_end))
            d = s[side] - s_end
            x[side] = ex + d * math.cos(eh)
            y[side] = ey + d * math.sin(eh)
    return x, y


_LAW_CLASSES = {cls.name: cls for cls in (PaperBackstepping, TunedBackstepping,
                                          LapierreSoetantoPascoal, L1Guidance, PurePursuit)}
assert set(_LAW_CLASSES) == set(LAWS)


def make_law(name):
    """
    Return a new law object by name.

    Raises
    ------
    ValueError
        ``name`` is not one of :data:`backstep_tracker.config.LAWS`.

    """
    if name not in _LAW_CLASSES:
        raise ValueError(f'law must be one of {LAWS}, got {name!r}')
    return _LAW_CLASSES[name]()


@dataclass(frozen=True)
class TrackerCommand:
    """
    One output of the tracker.

    Attributes
    ----------
    omega : float
        Saturated yaw-rate command [rad/s], |omega| <= omega_max (and <= curvature_limit v
        with a curvature limit), finite.
    speed : float
        Speed command [m/s] (the cruise speed).
    s : float
        Arc length of the virtual target or closest point [m].
    x_e, y_e, psi_e : float
        Serret-Frenet errors [m], [m], [rad] at s.
    curvature : float
        c(s) [1/m].
    omega_raw : float
        Law output before saturation [rad/s] (0 when it was not finite).
    saturated : bool
        The limit (omega_max, or curvature_limit v) was active.
    goal_reached : bool
        The UAV passed the end of the path; the heading is then held.
    law : str
        Name of the law.
    rate_limited : bool
        ``yaw_accel_limit`` held the command back from the saturated law output.
    warnings : tuple of str
        Anything unusual in this step.
    diagnostics : dict
        Law internals.

    """

    omega: float
    speed: float
    s: float
    x_e: float
    y_e: float
    psi_e: float
    curvature: float
    omega_raw: float
    saturated: bool
    goal_reached: bool
    law: str
    rate_limited: bool = False
    warnings: tuple = ()
    diagnostics: dict = field(default_factory=dict)


#: [s] time step of the preview samples of :func:`reachable_envelope` (the command's step).
PREVIEW_DT = 0.02


def reachable_envelope(path, s, v, limit, accel, horizon, dt=PREVIEW_DT):
    """
    Return (lo, hi): the yaw rates now from which every coming path curvature stays reachable.

    The feed-forward of a yaw-acceleration-limited vehicle (issue 18: the tracker's command
    respects the limit with the path's dkappa/ds fed forward). Along the path ahead, at the
    times t_k = k dt (k = 1 .. horizon / dt, the UAV at speed ``v`` reaching s + v t_k), the
    yaw rate the path asks is omega_k = clip(kappa(s + v t_k) v, -limit, limit); a command
    omega now can reach it by then iff |omega - omega_k| <= accel t_k, so

        lo = max_k (omega_k - accel t_k),   hi = min_k (omega_k + accel t_k).

    A command kept in [lo, hi] starts each ramp early enough to meet the coming curvature,
    centring the error of a turn entry on it instead of letting it build up after (the plain
    slew only reacts). lo > hi means no command reaches every coming rate in time (a path
    beyond the vehicle's rate bound); the caller then takes the middle. The path's end:
    curvature 0 beyond it (the tracker holds the final heading there).
    """
    n = max(1, int(math.ceil(horizon / dt)))
    t = dt * np.arange(1, n + 1)
    ahead = s + v * t
    inside = ahead <= path.length
    if not np.any(inside):
        return -limit, limit
    _, _, _, kappa = path.evaluate(ahead[inside])
    want = np.clip(np.asarray(kappa, dtype=float) * v, -limit, limit)
    reach = accel * t[inside]
    return float(np.max(want - reach)), float(np.min(want + reach))


class Tracker:
    """
    Run one law on one path: virtual target, saturation, path switch and end of path.

    Parameters
    ----------
    config : TrackerConfig
        Gains and limits; ``config.law`` selects the law.
    path : PolylinePath or ExactPath, optional
        Initial path; see :meth:`set_path`.

    Notes
    -----
    - Virtual-target laws integrate s' = s_dot (Euler over the time between calls), s kept in
      [0, length]; the first call (and any call after a path switch) projects the UAV.
    - Look-ahead laws (L1, pure pursuit) project the UAV every call, locally around the
      previous s (so a self-approaching path does not make s jump).
    - End of path: once s = length and x_e <= 0 (the UAV is at or past the end point along
      the final tangent), ``goal_reached`` latches and omega = hold_gain * (psi_end - psi)
      holds the final heading.
    - Saturation: omega = clip(law, -omega_max, omega_max). A non-finite law output gives
      omega = 0 with a warning: NaN or inf never leaves the tracker.
    - Slew (issue 18): with ``yaw_accel_limit`` > 0 the command then moves at most
      ``yaw_accel_limit * dt`` from the previous one (dt the time between the calls), so a
      roll-limited vehicle is never asked for a yaw-rate step it cannot fly; the first
      command after construction or :meth:`reset` is not limited (there is no previous one).

    """

    def __init__(self, config=None, path=None):
        self.config = TrackerConfig() if config is None else config
        self.law = make_law(self.config.law)
        self.path = None
        self.s = 0.0
        self.goal_reached = False
        self._s_dot = 0.0
        self._t_last = None
        self._omega_last = None
        self._need_projection = True
        if path is not None:
            self.set_path(path)

    def set_config(self, config):
        """Apply a new (validated) config; a change of law starts the new law afresh."""
        if config.law != self.config.law:
            self.law = make_law(config.law)
            self._need_projection = True
        self.config = config

    def set_path(self, path, state=None):
        """
        Take over a new path, mid-flight if need be, without a jump in the command.

        Parameters
        ----------
        path : PolylinePath or ExactPath
            The new path.
        state : VehicleState, optional
            Current UAV state. When given, the virtual target is re-projected at once: the old
            target's position is projected onto the new path when it lies within 5 m of it
            (so a replanned path through the same geometry keeps x_e, y_e, psi_e and hence the
            command), otherwise the UAV's own position is projected (global search).

        """
        old_path, old_s = self.path, self.s
        self.path = path
        self.goal_reached = False
        self.law.rebase()
        self._need_projection = True
        if state is None:
            return
        s_new = path.project((state.x, state.y))
        if old_path is not None:
            ox, oy, _, _ = old_path.evaluate(old_s)
            s_t = path.project((float(ox), float(oy)))
            px, py, _, _ = path.evaluate(s_t)
            if math.hypot(float(px) - float(ox), float(py) - float(oy)) < 5.0:
                s_new = s_t
        self.s = s_new
        self._need_projection = False

    def reset(self):
        """Forget the flight (virtual target, time, law memory); keep the path."""
        self.law.reset()
        self.s, self._s_dot, self._t_last = 0.0, 0.0, None
        self._omega_last = None
        self.goal_reached = False
        self._need_projection = True

    def step(self, state, t):
        """
        Compute the command for ``state`` at time ``t`` [s].

        Parameters
        ----------
        state : VehicleState
            Current UAV state.
        t : float
            Time [s] (sim or wall); non-increasing times count as dt = 0.

        Returns
        -------
        TrackerCommand

        Raises
        ------
        ValueError
            No path has been set, or ``t`` is not finite.

        """
        if self.path is None:
            raise ValueError('no path: call set_path first')
        if not math.isfinite(t):
            raise ValueError(f't must be finite [s], got {t!r}')
        cfg, path = self.config, self.path
        dt = 0.0 if self._t_last is None else max(0.0, t - self._t_last)
        self._t_last = t
        xy = (state.x, state.y)
        if self._need_projection:
            self.s = path.project(xy)
            self._need_projection = False
        elif self.law.uses_projection:
            self.s = path.project(xy, s_hint=self.s,
                                  window=max(50.0, 3.0 * state.v * dt))
        else:
            self.s = min(max(self.s + self._s_dot * dt, 0.0), path.length)
        x_e, y_e, psi_e, c = _errors(state, path, self.s)
        warnings = []
        if not self.goal_reached and self.s >= path.length - 1e-9 and x_e <= 0.0:
            self.goal_reached = True
        if self.goal_reached:
            _, _, h_end = path.end
            raw = cfg.hold_gain * float(wrap_angle(h_end - state.psi))
            s_dot, diag = 0.0, {}
        else:
            out = self.law.command(state, path, self.s, cfg, dt, errors=(x_e, y_e, psi_e, c))
            raw, s_dot, diag = out.omega, out.s_dot, out.diagnostics
        if not math.isfinite(raw):
            warnings.append(f'{self.law.name} gave a non-finite yaw rate; commanding 0')
            raw = 0.0
        if not math.isfinite(s_dot):
            warnings.append('non-finite virtual-target speed; holding s')
            s_dot = 0.0
        self._s_dot = s_dot
        lim = cfg.yaw_rate_limit
        if cfg.curvature_limit > 0.0:       # a ground curvature the planner's paths keep
            lim = min(lim, cfg.curvature_limit * _speed(state, cfg))
        omega = min(max(raw, -lim), lim)
        if cfg.yaw_accel_limit > 0.0 and cfg.yaw_accel_preview > 0.0 and not self.goal_reached:
            # the path's own yaw rate now, moved into the envelope of the rates coming; the
            # feedback of the law stays on top of it
            v = _speed(state, cfg)
            lo, hi = reachable_envelope(path, self.s, v, lim, cfg.yaw_accel_limit,
                                        cfg.yaw_accel_preview)
            ff = min(max(c * v, -lim), lim)
            lead = (min(max(ff, lo), hi) if lo <= hi else 0.5 * (lo + hi)) - ff
            omega = min(max(omega + lead, -lim), lim)
        limited = False
        if cfg.yaw_accel_limit > 0.0 and self._omega_last is not None:
            step = cfg.yaw_accel_limit * dt
            slewed = min(max(omega, self._omega_last - step), self._omega_last + step)
            limited, omega = slewed != omega, slewed
        self._omega_last = omega
        diag = {k: float(v) for k, v in diag.items() if math.isfinite(v)}
        return TrackerCommand(omega=omega, speed=cfg.cruise_speed, s=self.s, x_e=x_e, y_e=y_e,
                              psi_e=psi_e, curvature=c, omega_raw=raw,
                              saturated=abs(raw) > lim, goal_reached=self.goal_reached,
                              law=self.law.name, rate_limited=limited,
                              warnings=tuple(warnings), diagnostics=diag)
