"""Properties every curve must have: interpolation, continuity, partition of unity,
convex hull, affine invariance, derivatives against finite differences, and the
operations on the canonical form (split, reverse, elevate, handles, concatenate)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay

from addon.core import NURBS, Bezier, BSpline, CatmullRom, Hermite, KochanekBartels, PiecewiseBezier, Polyline
from addon.core.bspline_basis import basis_functions, find_span

RNG = np.random.default_rng(7)


def _joint_jump(curve: PiecewiseBezier, order: int) -> float:
    """Largest jump of the order-th derivative across interior breakpoints, relative."""
    if curve.n_segments == 1:
        return 0.0
    b = curve.breakpoints[1:-1]
    ctrl, w = curve.control_points, curve.weights
    # each side on its own segments exactly: u = 1 of the left one, u = 0 of the right one
    left = PiecewiseBezier(curve.breakpoints[:-1], ctrl[:-1], None if w is None else w[:-1])
    right = PiecewiseBezier(curve.breakpoints[1:], ctrl[1:], None if w is None else w[1:])
    dl = left.derivative(b, order)
    dr = right.derivative(b, order)
    scale = max(1.0, float(np.abs(curve.derivative(curve.breakpoints, order)).max()))
    return float(np.abs(dl - dr).max() / scale)


points_strategy = st.integers(min_value=4, max_value=12).flatmap(
    lambda n: st.lists(
        st.lists(st.floats(-10, 10, allow_nan=False), min_size=3, max_size=3), min_size=n, max_size=n
    )
)


def _spread(pts) -> np.ndarray:
    """Points with consecutive ones at least 1e-3 apart (alpha > 0 needs distinct keys)."""
    p = np.array(pts, float)
    p += np.arange(len(p))[:, None] * np.array([1e-2, 0, 0])
    return p


@settings(max_examples=60, deadline=None)
@given(points_strategy, st.sampled_from([0.0, 0.5, 1.0]))
def test_catmull_rom_interpolates_and_is_c1(pts, alpha):
    pts = _spread(pts)
    curve = CatmullRom(pts, alpha=alpha)
    size = max(1.0, float(np.ptp(pts, axis=0).max()))
    assert np.abs(curve(curve.breakpoints) - pts).max() <= 1e-12 * size
    assert _joint_jump(curve, 0) <= 1e-12
    assert _joint_jump(curve, 1) <= 1e-9


@settings(max_examples=60, deadline=None)
@given(points_strategy, st.integers(1, 5))
def test_bspline_continuity_and_convex_hull(pts, degree):
    pts = np.array(pts, float)
    if len(pts) < degree + 1:
        return
    curve = BSpline(pts, degree)
    for k in range(degree):  # C^(degree-1) at every joint
        assert _joint_jump(curve, k) <= 1e-9
    # convex hull: each point is a convex combination of the degree+1 points of its span
    knots = curve.knots
    t = np.linspace(*curve.domain, 200)
    span = find_span(knots, degree, len(pts), t)
    n = basis_functions(knots, degree, t, span)
    assert (n >= -1e-15).all()
    assert np.abs(n.sum(axis=1) - 1).max() <= 1e-13  # partition of unity
    idx = span[:, None] - degree + np.arange(degree + 1)
    assert np.abs(np.einsum("tk,tkd->td", n, pts[idx]) - curve(t)).max() <= 1e-11 * max(1.0, np.abs(pts).max())


def test_bezier_segments_stay_in_their_control_hull():
    ctrl = RNG.normal(size=(6, 3))
    seg = Bezier.from_control_points(ctrl)
    hull = Delaunay(ctrl)
    pts = seg(np.linspace(0, 1, 500))
    assert (hull.find_simplex(pts, tol=1e-12) >= 0).all()


def test_nurbs_partition_of_unity_with_weights():
    knots = np.array([0, 0, 0, 0, 0.2, 0.5, 0.5, 0.7, 1, 1, 1, 1])
    t = np.linspace(0, 1, 1001)
    span = find_span(knots, 3, 8, t)
    n = basis_functions(knots, 3, t, span)
    w = RNG.uniform(0.3, 3, 8)
    idx = span[:, None] - 3 + np.arange(4)
    r = n * w[idx]
    r /= r.sum(axis=1, keepdims=True)
    assert np.abs(r.sum(axis=1) - 1).max() <= 1e-14
    assert (r >= 0).all()


@pytest.mark.parametrize(
    "make",
    [
        lambda p: Bezier(p, 1.3 * p - 0.3 * np.roll(p, 1, 0), 1.4 * p - 0.4 * np.roll(p, -1, 0)),
        lambda p: BSpline(p, 3),
        lambda p: CatmullRom(p, 0.0),  # uniform: affine invariant (centripetal is not: see below)
        lambda p: NURBS(p, 3, [0, 0, 0, 0, 0.3, 0.4, 0.8, 1, 1, 1, 1], np.linspace(0.5, 2, 7)),
        lambda p: KochanekBartels(p, 0.2, 0.1, -0.3),
        lambda p: Polyline(p),
    ],
)
def test_affine_invariance_and_finite_differences(make):
    pts = RNG.normal(size=(7, 3))
    a = RNG.normal(size=(3, 3)) + 3 * np.eye(3)
    b = RNG.normal(size=3)
    curve = make(pts)
    moved = make(pts @ a.T + b)
    t = np.linspace(*curve.domain, 301)
    assert np.abs(moved(t) - (curve(t) @ a.T + b)).max() <= 1e-12 * np.abs(moved(t)).max()
    assert np.abs(curve.transformed(a, b)(t) - moved(t)).max() <= 1e-12 * np.abs(moved(t)).max()
    hom = np.eye(4)
    hom[:3, :3], hom[:3, 3] = a, b
    assert np.abs(curve.transformed(hom)(t) - moved(t)).max() <= 1e-12 * np.abs(moved(t)).max()
    # derivatives against central differences, away from the joints
    h = 1e-5
    ti = t[(t > curve.domain[0] + 2 * h) & (t < curve.domain[1] - 2 * h)]
    ti = ti[np.min(np.abs(ti[:, None] - curve.breakpoints[None]), axis=1) > 2 * h]
    fd1 = (curve(ti + h) - curve(ti - h)) / (2 * h)
    fd2 = (curve(ti + h) - 2 * curve(ti) + curve(ti - h)) / h**2
    assert np.abs(curve.derivative(ti, 1) - fd1).max() <= 1e-6 * max(1.0, np.abs(fd1).max())
    assert np.abs(curve.derivative(ti, 2) - fd2).max() <= 1e-3 * max(1.0, np.abs(fd2).max())


@pytest.mark.parametrize("alpha", [0.5, 1.0])
def test_non_uniform_catmull_rom_is_similarity_invariant(alpha):
    pts = RNG.normal(size=(7, 3))
    q, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    scale, offset = 2.5, RNG.normal(size=3)
    curve = CatmullRom(pts, alpha)
    moved = CatmullRom(scale * pts @ q.T + offset, alpha)
    t = np.linspace(*curve.domain, 301)
    # the knot spacing scales by scale**alpha; the shape follows the similarity exactly
    expected = scale * curve(t) @ q.T + offset
    assert np.abs(moved(t * scale**alpha) - expected).max() <= 1e-12 * np.abs(expected).max()


def test_hermite_interpolates_values_and_tangents():
    times = np.array([0.0, 0.5, 2.0, 2.25, 4.0])
    pts = RNG.normal(size=(5, 2))
    tan = RNG.normal(size=(5, 2))
    curve = Hermite(pts, tan, times)
    assert np.abs(curve(times) - pts).max() <= 1e-14
    for i, t in enumerate(times):
        seg = min(i, 3)
        one = PiecewiseBezier(times[seg : seg + 2], curve.control_points[seg : seg + 1])
        assert np.abs(one.derivative(t) - tan[i]).max() <= 1e-12


def test_scalar_channel_shape():
    curve = CatmullRom([0.0, 1.0, 3.0, 2.0], alpha=0.0)
    assert curve.dim == 1 and curve.scalar
    # the shape rule: t.shape + (d,), with (d,) dropped for a scalar channel from 1-D input
    assert curve(1.0).shape == ()
    assert curve(np.zeros((4, 5))).shape == (4, 5)
    assert curve(2.0) == pytest.approx(3.0, abs=1e-15)
    assert curve.evaluate(np.zeros((4, 5))).shape == (4, 5, 1)  # rows kept on request


def test_split_reverse_elevate_concatenate():
    pts = RNG.normal(size=(6, 3))
    curve = NURBS(pts, 3, [0, 0, 0, 0, 0.25, 0.6, 1, 1, 1, 1], RNG.uniform(0.5, 2, 6))
    left, right = curve.split(0.4)
    assert left.domain == (0.0, 0.4) and right.domain == (0.4, 1.0)
    t = np.linspace(0, 1, 501)
    joined = PiecewiseBezier.concatenate([left, right])
    assert np.abs(joined(t) - curve(t)).max() <= 1e-13
    assert np.abs(curve.reversed()(1 - t) - curve(t)).max() <= 1e-13
    up = curve.elevated(5)
    assert up.degree == 5 and np.abs(up(t) - curve(t)).max() <= 1e-13
    split_at_break = curve.split(0.25)
    assert split_at_break[0].n_segments == 1 and split_at_break[1].n_segments == 2
    with pytest.raises(ValueError, match="starts"):
        PiecewiseBezier.concatenate([right, left])


@pytest.mark.parametrize("cyclic", [False, True])
def test_blender_handles_round_trip(cyclic):
    pts = RNG.normal(size=(6, 3))
    src = CatmullRom(pts, alpha=0.0, cyclic=cyclic)
    p, hl, hr = src.to_blender_handles()
    back = Bezier(p, hl, hr, cyclic=cyclic)
    t = np.linspace(*src.domain, 400)
    assert np.abs(back(t) - src(t)).max() <= 1e-13  # uniform Catmull-Rom has unit segments, as Blender


def test_cyclic_parameters_wrap_and_open_ones_are_checked():
    closed = Polyline([[0, 0], [1, 0], [1, 1]], cyclic=True)
    assert np.allclose(closed(3.5), closed(0.5))
    assert np.allclose(closed(-0.5), closed(2.5))
    open_ = Polyline([[0, 0], [1, 0], [1, 1]])
    assert np.allclose(open_(2.0), [1, 1])
    with pytest.raises(ValueError, match="domain"):
        open_(2.1)
    with pytest.raises(ValueError, match="finite"):
        open_(np.nan)


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: BSpline([[0, 0], [1, 1]], degree=3), "at least 4"),
        (lambda: Bezier([[0, np.nan, 0], [1, 1, 1]], [[0, 0, 0]] * 2, [[0, 0, 0]] * 2), "non-finite"),
        (lambda: Bezier([[0, 0, 0], [1, 1, 1]], [[0, 0, 0]], [[0, 0, 0]] * 2), "same shape"),
        (lambda: Polyline(np.zeros((2, 2, 2))), "shape"),
        (lambda: NURBS(np.eye(4), 2, [0, 0, 0, 1, 0.5, 1, 1]), "non-decreasing"),
        (lambda: NURBS(np.eye(4), 2, [0, 0, 0, 1, 1, 1]), "expected 7"),
        (lambda: NURBS(np.eye(4), 1, [0, 0, 0, 0.5, 1, 1]), "repeats 3 times"),
        (lambda: NURBS(np.eye(4), 2, [0, 0, 0, 0.5, 1, 1, 1], [1, 2, 0, 1]), "positive"),
        (lambda: NURBS(np.eye(4), 2, [0, 0, 0, 0.5, 1, 1, 1], [1, 2, np.inf, 1]), "non-finite"),
        (lambda: CatmullRom(np.eye(3), alpha=1.5), r"\[0, 1\]"),
        (lambda: CatmullRom([[0, 0], [0, 0], [1, 1]], alpha=0.5), "coincide"),
        (lambda: Hermite(np.eye(3), np.eye(3), [0, 1, 1]), "strictly increasing"),
        (lambda: KochanekBartels(np.eye(4), tension=[0.1, 0.2, 0.3]), "one per key"),
        (lambda: PiecewiseBezier([0, 1, 1], np.zeros((2, 4, 3))), "strictly increasing"),
    ],
)
def test_bad_input_raises_clear_value_error(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_core_never_imports_blender():
    code = "import sys, addon.core; sys.exit(int(any(m in sys.modules for m in ('bpy', 'mathutils'))))"
    assert subprocess.run([sys.executable, "-c", code], cwd=".", check=False).returncode == 0
