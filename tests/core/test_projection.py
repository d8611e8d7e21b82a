"""Nearest points on a curve against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from addon.core import NURBS, Polyline, nearest_parameters


def test_nearest_points_on_the_exact_circle_are_radial():
    s = np.sqrt(0.5)
    circle = NURBS([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], 2,
                   np.array([0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]) / 4, [1, s, 1, s, 1, s, 1, s, 1])
    rng = np.random.default_rng(5)
    ang = rng.uniform(0.05, 2 * np.pi - 0.05, 500)
    r = rng.uniform(0.3, 3.0, 500)
    pts = np.c_[r * np.cos(ang), r * np.sin(ang)]
    got = circle(nearest_parameters(circle, pts))
    assert np.abs(got - pts / r[:, None]).max() <= 1e-12


def test_nearest_points_on_a_segment_are_orthogonal_projections():
    line = Polyline([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    pts = np.array([[2.5, 3.0, -1.0], [7.0, -2.0, 4.0], [-3.0, 1.0, 0.0], [12.0, 0.0, 1.0]])
    t = nearest_parameters(line, pts)
    assert np.allclose(t, [0.25, 0.7, 0.0, 1.0], atol=1e-12)  # clamped at the ends


def test_one_point_gives_one_parameter():
    # issue 16: a point (3,) was read as three scalar points ([1.896 1.978 2.909])
    from addon.core import CatmullRom

    curve = CatmullRom(np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 1]]))
    t = nearest_parameters(curve, curve(0.3))
    assert isinstance(t, float) and abs(t - 0.3) < 1e-12
    line = Polyline([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    assert nearest_parameters(line, [2.5, 3.0, -1.0]) == pytest.approx(0.25, abs=1e-12)
    grid = nearest_parameters(line, np.array([[[1.0, 1, 1], [2.0, 0, 0]], [[5.0, 9, 9], [11.0, 0, 0]]]))
    assert grid.shape == (2, 2) and np.allclose(grid, [[0.1, 0.2], [0.5, 1.0]], atol=1e-12)


def test_a_point_of_the_wrong_dimension_is_named():
    line = Polyline([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"the curve has 3 coordinates.*got shape \(2,\)"):
        nearest_parameters(line, [1.0, 2.0])
    with pytest.raises(ValueError, match="non-finite"):
        nearest_parameters(line, [1.0, np.nan, 0.0])


def test_a_scalar_channel_takes_numbers_as_points():
    channel = Polyline([0.0, 4.0])  # a 1-D input: a scalar channel over [0, 1]
    t = nearest_parameters(channel, [1.0, 3.0, 5.0])
    assert t.shape == (3,) and np.allclose(t, [0.25, 0.75, 1.0], atol=1e-12)
    assert nearest_parameters(channel, 2.0) == pytest.approx(0.5, abs=1e-12)
