"""Reference paths: exact wrapper, polyline estimate, projection (local and global)."""

import math

from hypothesis import given
from hypothesis import strategies as st
import numpy as np
import pytest
from tracker_tolerances import (
    ATOL_CHORD_HEADING,
    ATOL_POSITION,
    ATOL_PROJECTION,
    RTOL_CHORD_CURVATURE,
)

from backstep_tracker.frenet import wrap_angle
from backstep_tracker.reference import (
    CircleCurve,
    ExactPath,
    LemniscateCurve,
    LineCurve,
    PolylinePath,
)

R = 300.0


def _circle_samples(step=2.0, radius=R, turns=0.75):
    curve = CircleCurve(radius=radius, turns=turns)
    s = np.linspace(0.0, curve.length, int(curve.length / step) + 1)
    x, y, h, _ = curve.evaluate(s)
    return curve, np.column_stack([x, y, h])


def test_exact_path_clamps_and_vectorizes():
    path = ExactPath(CircleCurve(radius=R, turns=0.5))
    x, y, h, c = path.evaluate(np.array([-10.0, 0.0, path.length, path.length + 5.0]))
    assert x.shape == (4,)
    assert abs(x[0] - x[1]) <= ATOL_POSITION and abs(x[2] - x[3]) <= ATOL_POSITION
    assert np.allclose(c, 1.0 / R, rtol=0.0, atol=ATOL_POSITION)


@given(st.floats(0.0, 2.0 * math.pi * R * 0.9), st.floats(-100.0, 100.0))
def test_projection_of_offset_point_returns_its_foot(s0, offset):
    path = ExactPath(CircleCurve(radius=R, turns=0.9))
    x, y, h, _ = (float(v) for v in path.evaluate(s0))
    q = (x - offset * math.sin(h), y + offset * math.cos(h))
    assert abs(path.project(q) - s0) <= ATOL_PROJECTION * 10
    assert abs(path.project(q, s_hint=s0 + 20.0) - s0) <= ATOL_PROJECTION * 10


def test_local_projection_stays_on_its_branch_at_a_self_crossing():
    path = ExactPath(LemniscateCurve(a=600.0))
    s_cross = 0.5 * path.length      # the figure of eight passes the origin twice
    q = (1.0, 0.5)
    s_global = path.project(q)
    s_local = path.project(q, s_hint=s_cross, window=50.0)
    assert abs(s_local - s_cross) < 5.0
    assert abs(s_global - s_cross) > 0.25 * path.length or abs(s_global - s_cross) < 5.0


def test_polyline_curvature_and_heading_on_a_circle():
    curve, pts = _circle_samples()
    poly = PolylinePath(pts, chord=5.0)
    assert abs(poly.length - curve.length) < 1e-3 * curve.length
    s = np.linspace(10.0, poly.length - 10.0, 200)
    _, _, h, c = poly.evaluate(s)
    _, _, he, _ = curve.evaluate(s)
    assert np.allclose(c, 1.0 / R, rtol=RTOL_CHORD_CURVATURE, atol=0.0)
    assert np.max(np.abs(wrap_angle(h - he))) < ATOL_CHORD_HEADING


def test_polyline_corner_curvature_is_bounded_and_integrates_to_the_turn():
    pts = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    poly = PolylinePath(pts, chord=5.0)
    s = np.linspace(0.0, poly.length, 20001)
    _, _, h, c = poly.evaluate(s)
    assert np.max(np.abs(c)) < 2.0 / 5.0
    assert abs(np.trapezoid(c, s) - 0.5 * math.pi) < 0.05
    assert abs(h[-1] - 0.5 * math.pi) < 1e-9


def test_polyline_drops_duplicates_and_ignores_heading_column():
    pts = np.array([[0.0, 0.0, 9.0], [0.0, 0.0, 9.0], [10.0, 0.0, 9.0]])
    poly = PolylinePath(pts)
    assert poly.length == 10.0
    assert abs(float(poly.evaluate(5.0)[2])) <= ATOL_POSITION


@pytest.mark.parametrize('points, match', [
    (np.zeros((1, 2)), 'points'), (np.zeros((3, 4)), 'points'),
    (np.array([[0.0, 0.0], [np.nan, 1.0]]), 'finite'), (np.zeros((3, 2)), 'distinct')])
def test_polyline_rejects_bad_points(points, match):
    with pytest.raises(ValueError, match=match):
        PolylinePath(points)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match='chord'):
        PolylinePath(np.array([[0.0, 0.0], [1.0, 0.0]]), chord=0.0)
    with pytest.raises(ValueError, match='length'):
        ExactPath(LineCurve(length=0.0))
    with pytest.raises(ValueError, match='evaluate'):
        ExactPath(object())
    path = ExactPath(LineCurve())
    with pytest.raises(ValueError, match='xy'):
        path.project((np.inf, 0.0))
    with pytest.raises(ValueError, match='window'):
        path.project((0.0, 0.0), s_hint=0.0, window=-1.0)
