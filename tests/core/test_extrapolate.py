"""extrapolate="raise" | "clamp" | "extend" outside the domain (issue 16, item 6), every
curve type, against scipy's extrapolating PPoly/BSpline."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BSpline as ScipyBSpline
from scipy.interpolate import CubicHermiteSpline

from addon.core import NURBS, Bezier, BSpline, CatmullRom, Hermite, KochanekBartels, PiecewiseBezier, Polyline

RNG = np.random.default_rng(20261219)


def _curves():
    pts = RNG.normal(size=(6, 3))
    knots = np.concatenate([np.zeros(3), np.sort(RNG.uniform(0, 1, 3)), np.ones(3)])
    return {
        "polyline": Polyline(pts),
        "catmull_rom_times": CatmullRom(pts, times=np.cumsum(RNG.uniform(0.5, 3, 6))),
        "kochanek_bartels": KochanekBartels(pts, tension=0.3, bias=-0.2),
        "bezier": Bezier.from_control_points(pts[:4]),
        "bspline": BSpline(pts, 3),
        "nurbs": NURBS(pts, 2, knots, RNG.uniform(0.4, 2.5, 6)),
        "scalar": CatmullRom(pts[:, 0], times=[0, 2, 3, 7, 8, 12]),
    }


CURVES = _curves()


def _outside(curve):
    a, b = curve.domain
    span = b - a
    return np.array([a - 0.7 * span, a - 1e-3 * span, b + 1e-3 * span, b + 0.4 * span])


@pytest.mark.parametrize("name", sorted(CURVES))
def test_raise_is_the_default(name):
    curve = CURVES[name]
    assert curve.extrapolate == "raise"
    with pytest.raises(ValueError, match="domain"):
        curve(_outside(curve)[:1])
    with pytest.raises(ValueError, match="domain"):
        curve.derivative(_outside(curve)[-1:])


@pytest.mark.parametrize("name", sorted(CURVES))
def test_clamp_gives_the_end_points_and_zero_derivatives(name):
    curve = CURVES[name]
    a, b = curve.domain
    t = _outside(curve)
    ends = curve(np.array([a, a, b, b]))
    got = curve(t, extrapolate="clamp")
    assert got.shape == ends.shape
    assert np.array_equal(got, ends)
    for order in (1, 2):
        d = curve.derivative(t, order, extrapolate="clamp")
        assert d.shape == ends.shape
        assert np.array_equal(d, np.zeros_like(d))
    # inside the domain nothing changes, derivatives included
    inside = np.linspace(a, b, 50)
    assert np.array_equal(curve(inside, extrapolate="clamp"), curve(inside))
    assert np.array_equal(curve.derivative(inside, 1, extrapolate="clamp"), curve.derivative(inside, 1))


@pytest.mark.parametrize("name", sorted(CURVES))
def test_extend_is_continuous_at_the_ends_and_keeps_the_shape_rule(name):
    curve = CURVES[name]
    a, b = curve.domain
    eps = 1e-7 * (b - a)
    for end, step in ((a, -eps), (b, eps)):
        for order in (0, 1):
            out = curve.derivative(end + step, order, extrapolate="extend")
            at = curve.derivative(end, order)
            scale = max(1.0, float(np.abs(at).max()))
            assert np.abs(out - at).max() < 1e-5 * scale
    grid = np.zeros((2, 3)) + _outside(curve)[0]
    assert curve(grid, extrapolate="extend").shape == np.shape(curve(np.zeros((2, 3)) + a))


def test_extend_matches_scipy_ppoly_extrapolate_for_a_cubic():
    times = np.cumsum(RNG.uniform(0.5, 3.0, 7))
    pts = RNG.normal(size=(7, 2))
    tangents = RNG.normal(size=(7, 2))
    curve = Hermite(pts, tangents, times)
    curve.extrapolate = "extend"
    ref = CubicHermiteSpline(times, pts, tangents, extrapolate=True)  # a PPoly
    t = np.concatenate([np.linspace(times[0] - 4, times[0], 40), np.linspace(times[-1], times[-1] + 5, 40)])
    for order in range(4):
        got = curve.derivative(t, order)
        want = ref.derivative(order)(t) if order else ref(t)
        assert np.abs(got - want).max() <= 1e-12 * max(1.0, np.abs(want).max())


@pytest.mark.parametrize("weighted", [False, True])
def test_extend_matches_scipy_bspline_extrapolate_nurbs(weighted):
    n, p = 7, 3
    pts = RNG.normal(size=(n, 3))
    w = RNG.uniform(0.5, 2.0, n) if weighted else np.ones(n)
    knots = np.concatenate([np.zeros(p + 1), np.sort(RNG.uniform(0.1, 0.9, n - p - 1)), np.ones(p + 1)])
    curve = NURBS(pts, p, knots, w if weighted else None)
    assert curve.is_rational is weighted
    t = np.concatenate([np.linspace(-0.3, 0.0, 30), np.linspace(1.0, 1.25, 30)])
    num = ScipyBSpline(knots, pts * w[:, None], p, extrapolate=True)
    den = ScipyBSpline(knots, w, p, extrapolate=True)
    n0, w0 = num(t), den(t)[:, None]
    n1, w1 = num.derivative(1)(t), den.derivative(1)(t)[:, None]
    want = n0 / w0
    want_d = (n1 - want * w1) / w0
    got = curve(t, extrapolate="extend")
    got_d = curve.derivative(t, 1, extrapolate="extend")
    assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()
    assert np.abs(got_d - want_d).max() <= 1e-11 * np.abs(want_d).max()


def test_the_attribute_sets_the_default_and_the_call_overrides_it():
    curve = Polyline([[0.0, 0.0], [1.0, 1.0], [3.0, 1.0]])
    curve.extrapolate = "clamp"
    assert curve(5.0).tolist() == [3.0, 1.0]
    assert curve(5.0, extrapolate="extend").tolist() == [9.0, 1.0]  # slope 2 on [1, 2]
    with pytest.raises(ValueError, match="domain"):
        curve(5.0, extrapolate="raise")
    p, d = curve.point_and_derivative(np.array([-1.0, 0.5]))
    assert p.tolist() == [[0.0, 0.0], [0.5, 0.5]]
    assert d.tolist() == [[0.0, 0.0], [1.0, 1.0]]
    # operations keep the mode
    assert curve.reversed().extrapolate == "clamp"
    assert curve.transformed(np.eye(2)).extrapolate == "clamp"
    built = PiecewiseBezier([0.0, 1.0], [[[0.0], [2.0]]], extrapolate="extend", scalar=True)
    assert built(1.5) == 3.0


def test_cyclic_curves_wrap_whatever_the_mode():
    curve = CatmullRom(RNG.normal(size=(5, 3)), cyclic=True)
    a, b = curve.domain
    for mode in ("raise", "clamp", "extend"):
        assert np.abs(curve(b + 0.3, extrapolate=mode) - curve(a + 0.3)).max() < 1e-12


@pytest.mark.parametrize("bad", ["wrap", "", None])
def test_unknown_modes_are_refused(bad):
    curve = Polyline([[0.0], [1.0]])
    with pytest.raises(ValueError, match="extrapolate must be one of"):
        curve.extrapolate = bad
    if bad is not None:
        with pytest.raises(ValueError, match="extrapolate must be one of"):
            curve(0.5, extrapolate=bad)
