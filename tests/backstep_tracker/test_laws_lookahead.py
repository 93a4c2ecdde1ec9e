"""
L1 guidance and pure pursuit, one evaluation at a time, against geometry solved here (issue 17).

The reference point of L1 (the first point ahead at the distance L1 from the UAV) and the
look-ahead point of pure pursuit are found in this file from the path's geometry in closed
form (a line, or the straight continuation of a circular arc beyond its end), never from the
laws' helpers; the yaw rates follow from the published formulas, omega = 2 v sin(eta) / L1
(Park, Deyst and How 2004) and omega = 2 v sin(alpha) / l (Coulter 1992).
"""

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st
import pytest

from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import L1Guidance, PurePursuit, VehicleState
from backstep_tracker.reference import CircleCurve, ExactPath, LineCurve

#: [m] the L1 law interpolates its reference on a grid of about 1 m: accuracy of s_ref
ATOL_L1_REFERENCE = 0.01


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _clamp90(a):
    return max(-0.5 * math.pi, min(0.5 * math.pi, a))


def _aim(x, y, psi, px, py):
    """Angle from the course to the line of sight of (px, py), clamped to +-90 deg."""
    return _clamp90(_wrap(math.atan2(py - y, px - x) - psi))


# --- L1 on a straight line -----------------------------------------------------------------

@settings(max_examples=60)
@given(st.floats(-math.pi, math.pi), st.floats(0.0, 1500.0), st.floats(-0.8, 0.8),
       st.floats(-7.0, 7.0), st.floats(20.0, 300.0), st.floats(5.0, 60.0))
def test_l1_aims_at_the_point_at_distance_l1_ahead_on_a_line(theta, s0, frac, psi, l1, v):
    path = ExactPath(LineCurve((10.0, -20.0), theta, 2500.0))
    tx, ty = math.cos(theta), math.sin(theta)
    y0 = frac * l1                                   # left of the line for y0 > 0
    x = 10.0 + s0 * tx - y0 * ty
    y = -20.0 + s0 * ty + y0 * tx
    cfg = TrackerConfig(law='l1', l1_distance=l1)
    out = L1Guidance().command(VehicleState(x, y, psi, v), path, s0, cfg)
    ahead = math.sqrt(l1 * l1 - y0 * y0)             # |(ahead, -y0)| = L1
    s_ref = s0 + ahead
    assert abs(out.diagnostics['s_ref'] - s_ref) <= ATOL_L1_REFERENCE
    px, py = 10.0 + s_ref * tx, -20.0 + s_ref * ty
    # (a line of sight straight behind is where the clamped angle changes sign)
    assume(abs(abs(_wrap(math.atan2(py - y, px - x) - psi)) - math.pi) > 1e-3)
    eta = _aim(x, y, psi, px, py)
    tol = ATOL_L1_REFERENCE / (l1 * math.sqrt(1.0 - frac * frac))   # [rad] from s_ref's
    assert out.diagnostics['eta'] == pytest.approx(eta, abs=tol)
    assert out.omega == pytest.approx(2.0 * v * math.sin(eta) / l1, abs=2.0 * v * tol / l1)
    assert out.s_dot == pytest.approx(v * math.cos(_wrap(theta - psi)), abs=1e-9)


@settings(max_examples=40)
@given(st.floats(-math.pi, math.pi), st.floats(0.0, 1500.0), st.floats(1.05, 3.0),
       st.sampled_from([-1.0, 1.0]), st.floats(-7.0, 7.0), st.floats(20.0, 300.0))
def test_l1_farther_than_l1_aims_at_the_closest_point(theta, s0, ratio, side, psi, l1):
    path = ExactPath(LineCurve((0.0, 0.0), theta, 2500.0))
    y0 = side * ratio * l1
    x, y = s0 * math.cos(theta) - y0 * math.sin(theta), s0 * math.sin(theta) + y0 * math.cos(
        theta)
    cfg = TrackerConfig(law='l1', l1_distance=l1)
    out = L1Guidance().command(VehicleState(x, y, psi, 30.0), path, s0, cfg)
    assert out.diagnostics['s_ref'] == s0
    eta = _aim(x, y, psi, s0 * math.cos(theta), s0 * math.sin(theta))
    assert out.diagnostics['eta'] == pytest.approx(eta, abs=1e-9)
    assert out.omega == pytest.approx(60.0 * math.sin(eta) / l1, abs=1e-9)


def test_l1_at_exactly_l1_from_the_path_aims_at_the_closest_point():
    path = ExactPath(LineCurve((0.0, 0.0), 0.0, 1000.0))
    cfg = TrackerConfig(law='l1', l1_distance=100.0)
    out = L1Guidance().command(VehicleState(300.0, -100.0, 0.0, 40.0), path, 300.0, cfg)
    assert out.diagnostics['s_ref'] == 300.0
    assert out.diagnostics['eta'] == pytest.approx(0.5 * math.pi, abs=1e-12)
    assert out.omega == pytest.approx(0.8, abs=1e-12)


# --- beyond the end of the path: the straight continuation ---------------------------------

QUARTER = CircleCurve(center=(0.0, 0.0), radius=300.0, phase=0.0, turns=0.25)
# ends at (0, 300) heading west (pi); beyond it the path goes on along -x


def _on_extension(e):
    """Point e >= 0 [m] beyond the end of QUARTER, on its end tangent."""
    return -e, 300.0


@pytest.mark.parametrize('back, y0', [(0.0, 0.0), (30.0, 0.0), (20.0, 15.0), (45.0, -30.0)])
def test_l1_reference_beyond_the_end_lies_on_the_end_tangent(back, y0):
    """UAV `back` m before the end (on the arc, y0 = 0) or beyond it: solve |P(e) - U| = L1."""
    path = ExactPath(QUARTER)
    l1 = 120.0
    if y0 == 0.0:
        a = 0.5 * math.pi - back / 300.0
        x, y, s = 300.0 * math.cos(a), 300.0 * math.sin(a), path.length - back
    else:
        x, y, s = -back, 300.0 + y0, path.length
    # |(-e - x, 300 - y)| = l1, the larger root e
    b = x
    cc = x * x + (300.0 - y) ** 2 - l1 * l1
    e = -b + math.sqrt(b * b - cc)
    assert e > 0.0
    out = L1Guidance().command(VehicleState(x, y, 0.3, 50.0), path, s,
                               TrackerConfig(law='l1', l1_distance=l1))
    assert abs(out.diagnostics['s_ref'] - (path.length + e)) <= ATOL_L1_REFERENCE
    eta = _aim(x, y, 0.3, *_on_extension(e))
    assert out.diagnostics['eta'] == pytest.approx(eta, abs=1e-4)
    assert out.omega == pytest.approx(2.0 * 50.0 * math.sin(eta) / l1, abs=1e-4)


@pytest.mark.parametrize('extra', [0.0, 30.0, 150.0])
def test_pure_pursuit_beyond_the_end_follows_the_end_tangent(extra):
    path = ExactPath(QUARTER)
    ld = 120.0
    s = path.length - ld + extra          # look-ahead point `extra` m beyond the end
    cfg = TrackerConfig(law='pure_pursuit', pp_lookahead=ld)
    x, y, psi, v = 40.0, 250.0, 2.0, 35.0
    out = PurePursuit().command(VehicleState(x, y, psi, v), path, s, cfg)
    px, py = _on_extension(extra)
    alpha = _aim(x, y, psi, px, py)
    assert out.diagnostics['alpha'] == pytest.approx(alpha, abs=1e-9)
    assert out.omega == pytest.approx(2.0 * v * math.sin(alpha) / math.hypot(px - x, py - y),
                                      abs=1e-9)


@pytest.mark.parametrize('before', [10.0, 200.0, 0.0])
def test_pure_pursuit_before_the_start_follows_the_start_tangent(before):
    """A look-ahead point at s < 0 lies on the start tangent, behind the start."""
    path = ExactPath(QUARTER)             # starts at (300, 0) heading north (+y)
    ld = 100.0
    s = -before - ld
    cfg = TrackerConfig(law='pure_pursuit', pp_lookahead=ld)
    x, y, psi, v = 250.0, 40.0, -1.0, 35.0
    out = PurePursuit().command(VehicleState(x, y, psi, v), path, s, cfg)
    px, py = 300.0, -before
    alpha = _aim(x, y, psi, px, py)
    assert out.diagnostics['alpha'] == pytest.approx(alpha, abs=1e-9)
    assert out.omega == pytest.approx(2.0 * v * math.sin(alpha) / math.hypot(px - x, py - y),
                                      abs=1e-9)


@pytest.mark.parametrize('s_point', [0.0, 0.4, 0.9, 1.5])
def test_pure_pursuit_just_after_the_start_stays_on_the_arc(s_point):
    """Only s < 0 is continued by the tangent: 0 <= s < 1 m is still on the arc itself."""
    path = ExactPath(QUARTER)
    ld = 100.0
    cfg = TrackerConfig(law='pure_pursuit', pp_lookahead=ld)
    x, y, psi, v = 296.0, -3.0, 1.2, 35.0
    out = PurePursuit().command(VehicleState(x, y, psi, v), path, s_point - ld, cfg)
    a = s_point / 300.0
    px, py = 300.0 * math.cos(a), 300.0 * math.sin(a)
    alpha = _aim(x, y, psi, px, py)
    assert out.diagnostics['alpha'] == pytest.approx(alpha, abs=1e-12)
    assert out.omega == pytest.approx(2.0 * v * math.sin(alpha) / math.hypot(px - x, py - y),
                                      rel=1e-12)


@pytest.mark.parametrize('l1, frac', [(1.0, 0.5), (1.0, 0.3), (2.0, 0.6), (3.5, -0.5)])
def test_l1_with_a_short_l1_still_finds_the_point_at_distance_l1(l1, frac):
    """L1 of a few metres (the schema allows 1 m): the search grid is then a few points."""
    path = ExactPath(LineCurve((0.0, 0.0), 0.0, 500.0))
    y0 = frac * l1
    out = L1Guidance().command(VehicleState(100.0, y0, 0.0, 20.0), path, 100.0,
                               TrackerConfig(law='l1', l1_distance=l1))
    ahead = math.sqrt(l1 * l1 - y0 * y0)
    # the grid (spacing <= 1 m) interpolates the distance linearly: within 1 % of L1 here
    assert abs(out.diagnostics['s_ref'] - (100.0 + ahead)) <= 0.01 * l1
    eta = math.atan2(-y0, ahead)
    assert out.omega == pytest.approx(40.0 * math.sin(eta) / l1, rel=0.01)


# --- pure pursuit on a circle ------------------------------------------------------------------

@settings(max_examples=60)
@given(st.floats(-500.0, 500.0), st.floats(-500.0, 500.0), st.floats(-7.0, 7.0),
       st.floats(5.0, 60.0), st.floats(0.0, 1000.0), st.floats(1.0, 400.0))
def test_pure_pursuit_aims_at_the_point_ld_ahead(x, y, psi, v, s, ld):
    radius = 250.0
    path = ExactPath(CircleCurve(radius=radius, turns=1.0))
    cfg = TrackerConfig(law='pure_pursuit', pp_lookahead=ld)
    out = PurePursuit().command(VehicleState(x, y, psi, v), path, s, cfg)
    a = (s + ld) / radius
    px, py = radius * math.cos(a), radius * math.sin(a)
    dist = math.hypot(px - x, py - y)
    alpha = _aim(x, y, psi, px, py) if dist > 1e-6 else 0.0
    assert out.diagnostics['alpha'] == pytest.approx(alpha, abs=1e-9)
    assert out.omega == pytest.approx(2.0 * v * math.sin(alpha) / dist,
                                      rel=1e-9, abs=1e-9)
    # virtual-target speed: v cos psi_e at s (projection laws report it, the tracker ignores it)
    psi_e = _wrap(s / radius + 0.5 * math.pi - psi)
    assert out.s_dot == pytest.approx(v * math.cos(psi_e), abs=1e-9)


@pytest.mark.parametrize('psi, side', [(math.pi, -1.0), (-2.5, 1.0), (2.0, -1.0), (9.0, -1.0)])
def test_pure_pursuit_flying_away_turns_at_the_clamped_angle(psi, side):
    """A look-ahead point behind the UAV: alpha is clamped to +-90 deg, on the shorter side."""
    path = ExactPath(LineCurve((0.0, 0.0), 0.0, 1000.0))
    cfg = TrackerConfig(law='pure_pursuit', pp_lookahead=100.0)
    out = PurePursuit().command(VehicleState(300.0, 0.0, psi, 40.0), path, 300.0, cfg)
    # the point (400, 0) is along +x; the course points away from it by more than 90 deg
    assert _wrap(0.0 - psi) * side > 0.5 * math.pi
    assert out.diagnostics['alpha'] == side * 0.5 * math.pi
    assert out.omega == pytest.approx(side * 2.0 * 40.0 / 100.0, rel=1e-12)


@pytest.mark.parametrize('psi', [0.0, 0.3, -2.0])
def test_pure_pursuit_at_the_look_ahead_point_commands_nothing(psi):
    """UAV exactly on the look-ahead point: no line of sight, alpha = 0, no division by 0."""
    path = ExactPath(LineCurve((0.0, 0.0), 0.0, 1000.0))
    cfg = TrackerConfig(law='pure_pursuit', pp_lookahead=100.0)
    out = PurePursuit().command(VehicleState(400.0, 0.0, psi, 40.0), path, 300.0, cfg)
    assert out.diagnostics['alpha'] == 0.0
    assert out.omega == 0.0


def test_pure_pursuit_very_close_to_the_look_ahead_point_divides_by_the_distance():
    path = ExactPath(LineCurve((0.0, 0.0), 0.0, 1000.0))
    cfg = TrackerConfig(law='pure_pursuit', pp_lookahead=100.0)
    out = PurePursuit().command(VehicleState(400.0, -1e-5, 0.0, 40.0), path, 300.0, cfg)
    alpha = math.atan2(1e-5, 0.0)
    assert out.diagnostics['alpha'] == pytest.approx(alpha, rel=1e-12)
    assert out.omega == pytest.approx(80.0 / 1e-5, rel=1e-9)
    # below 1e-6 m the distance is floored at 1e-6 m
    out = PurePursuit().command(VehicleState(400.0, -5e-7, 0.0, 40.0), path, 300.0, cfg)
    assert out.omega == pytest.approx(80.0 / 1e-6, rel=1e-9)
    # closer than 1e-9 m counts as on the point
    out = PurePursuit().command(VehicleState(400.0, -5e-10, 0.0, 40.0), path, 300.0, cfg)
    assert out.omega == 0.0
