"""Tracking the paper's PH path (section 5 poses), exact and as a polyline."""

import math

import numpy as np
import pytest
from tracker_tolerances import POLYLINE_VS_EXACT

from backstep_tracker.closed_loop import cross_track_stats, fly
from backstep_tracker.config import TrackerConfig
from backstep_tracker.laws import Tracker
from backstep_tracker.reference import ExactPath, PolylinePath
from ph_planner.path import PHPath, plan_path

V, OMEGA_MAX, DT = 50.0, 0.5, 0.02
KAPPA_MAX = 1.0 / 150.0  # [1/m] turn radius 150 m, above V / OMEGA_MAX = 100 m
START, GOAL = (0.0, 0.0, math.pi / 9.0), (200.0, 500.0, 17.0 * math.pi / 18.0)


@pytest.fixture(scope='module')
def paper_path():
    return plan_path([START, GOAL], KAPPA_MAX).path


def _config(law):
    return TrackerConfig(law=law, cruise_speed=V, yaw_rate_limit=OMEGA_MAX)


@pytest.mark.parametrize('law', ['backstepping_tuned', 'lsp'])
def test_zero_initial_error_tracks_the_ph_path_to_centimetres(paper_path, law):
    result = fly(Tracker(_config(law), ExactPath(paper_path)), START, 30.0, dt=DT,
                      stop_at_goal=True)
    rms, worst = cross_track_stats(result)
    assert result.goal_reached[-1]
    assert worst < 0.05
    assert rms < 0.02


@pytest.mark.parametrize('law', ['backstepping_tuned', 'lsp', 'l1', 'pure_pursuit'])
@pytest.mark.parametrize('offset', [(0.0, -50.0, 0.0), (-30.0, 40.0, 0.5 * math.pi)])
def test_convergence_on_the_ph_path_from_50_m_or_90_deg(paper_path, law, offset):
    """
    Converge on the 724 m direct paper path (14.5 s at 50 m/s).

    "Converged" means here: the error at the end of the path is below a fifth of the initial
    one and the heading error is below 0.2 rad.

    """
    start = (START[0] + offset[0], START[1] + offset[1], START[2] + offset[2])
    result = fly(Tracker(_config(law), ExactPath(paper_path)), start, 30.0, dt=DT,
                      stop_at_goal=True)
    assert result.goal_reached[-1]
    m = ~result.goal_reached
    d = np.hypot(result.x_e[m], result.y_e[m]) if law in ('backstepping_tuned', 'lsp') \
        else np.abs(result.y_e[m])
    d0 = math.hypot(offset[0], offset[1])
    assert d[-1] < 0.2 * d0
    assert np.abs(result.psi_e[m][-1]) < 0.2


def test_exact_path_from_control_points_and_polyline_agree(paper_path):
    exact = ExactPath(PHPath.from_control_points(paper_path.control_points))
    s = np.linspace(0.0, paper_path.length, 800)
    x, y, h, _ = paper_path.evaluate(s)
    poly = PolylinePath(np.column_stack([x, y, h]))
    start = (START[0], START[1] - 20.0, START[2])
    r_exact = fly(Tracker(_config('backstepping_tuned'), exact), start, 20.0, dt=DT)
    r_poly = fly(Tracker(_config('backstepping_tuned'), poly), start, 20.0, dt=DT)
    n = min(len(r_exact.t), len(r_poly.t))
    assert np.max(np.abs(r_exact.y_e[:n] - r_poly.y_e[:n])) < 10.0 * POLYLINE_VS_EXACT
