"""The fast construction and evaluation paths (issue 15) give what the definitions give:
Bezier control points from points and handles as Blender lays them out, every input
checked once (also the handles outside the curve), coefficients made on first use, the
sorted-input path of point_and_derivative, the row-layout RMF scan, and the zero-roll
orientation, each bit for bit against the reference composition."""

from __future__ import annotations

import numpy as np
import pytest

from addon.core import Bezier, PiecewiseBezier
from addon.core import frames as core_frames
from addon.core.quaternion import cumulative_product, make_continuous
from addon.core.validation import check_finite

RNG = np.random.default_rng(15)


def _data(n: int, d: int = 3):
    pts = RNG.normal(size=(n, d)).cumsum(axis=0)
    return pts, pts + RNG.normal(size=(n, d)) * 0.3, pts + RNG.normal(size=(n, d)) * 0.3


def _by_definition(pts, left, right, cyclic):
    """Segment i: points[i], handles_right[i], handles_left[i+1], points[i+1] (cyclic:
    the closing segment n-1 -> 0), one segment at a time."""
    n = len(pts)
    segs = [[pts[i], right[i], left[(i + 1) % n], pts[(i + 1) % n]] for i in range(n if cyclic else n - 1)]
    return np.array(segs, dtype=float)


@pytest.mark.parametrize("n, d, cyclic", [(2, 3, False), (7, 3, False), (7, 3, True), (1, 2, True), (50, 2, True),
                                          (9, 1, False)])
def test_bezier_control_points_are_blenders_layout(n, d, cyclic):
    pts, left, right = _data(n, d)
    curve = Bezier(pts, left, right, cyclic=cyclic)
    assert np.array_equal(curve.control_points, _by_definition(pts, left, right, cyclic))
    assert np.array_equal(curve.breakpoints, np.arange(curve.n_segments + 1, dtype=float))
    assert curve.domain == (0.0, float(n if cyclic else n - 1))


def test_scalar_bezier_from_1d_input():
    v = np.array([0.0, 2.0, -1.0, 4.0])
    curve = Bezier(v, v - 0.5, v + 0.5)
    assert curve.scalar and curve.dim == 1
    assert np.array_equal(curve.control_points[..., 0], _by_definition(v, v - 0.5, v + 0.5, False))
    assert curve(1.0) == 2.0 and curve(np.array([0.0, 3.0])).tolist() == [0.0, 4.0]


def test_bezier_keeps_no_reference_to_its_inputs():
    pts, left, right = _data(6)
    curve = Bezier(pts, left, right)
    before = curve(np.linspace(0, 5, 11))
    pts += 100.0
    left[:] = 0.0
    right *= -1.0
    assert np.array_equal(curve(np.linspace(0, 5, 11)), before)


def test_values_match_the_generic_constructor_bit_for_bit():
    pts, left, right = _data(40)
    curve = Bezier(pts, left, right, cyclic=True)
    generic = PiecewiseBezier(np.arange(41.0), _by_definition(pts, left, right, True), cyclic=True)
    t = np.sort(RNG.uniform(0, 40, 5000))
    assert np.array_equal(curve(t), generic(t))
    assert np.array_equal(curve.derivative(t, 2), generic.derivative(t, 2))
    assert curve == generic
    assert curve.length() == pytest.approx(generic.length(), rel=1e-12)


@pytest.mark.parametrize("which, index", [("points", 3), ("handles_left", 0), ("handles_right", 5),
                                          ("handles_right", 2)])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_input_anywhere_is_refused(which, index, bad):
    """Also handles_left[0] and handles_right[-1] of an open spline, which no segment uses."""
    arrays = dict(zip(("points", "handles_left", "handles_right"), _data(6)))
    arrays[which][index, 1] = bad
    with pytest.raises(ValueError, match=f"{which}: non-finite value .* at index \\({index}, 1\\)"):
        Bezier(arrays["points"], arrays["handles_left"], arrays["handles_right"])


def test_huge_finite_values_are_not_mistaken_for_infinity():
    """Their sum overflows to infinity; every value is still finite."""
    big = np.full((4, 3), 1e308)
    check_finite(big, "big")  # no error
    curve = Bezier(big, big, big)
    assert np.isfinite(curve.control_points).all()
    with pytest.raises(ValueError, match=r"big: non-finite value nan at index \(2, 0\)"):
        arr = big.copy()
        arr[2, 0] = np.nan
        check_finite(arr, "big")
    check_finite(np.arange(5), "ints")  # integer arrays take the exact check


def test_point_and_derivative_sorted_and_shuffled_give_the_same_bits():
    pts, left, right = _data(300)
    curve = Bezier(pts, left, right)
    t = np.sort(RNG.uniform(0, 299, 20_000))
    t[:50] = 0.0  # runs of one segment, the ends
    t[-50:] = 299.0
    order = RNG.permutation(t.size)
    p_sorted, d_sorted = curve.point_and_derivative(t)
    p_shuf, d_shuf = curve.point_and_derivative(t[order])
    assert np.array_equal(p_sorted[order], p_shuf)
    assert np.array_equal(d_sorted[order], d_shuf)
    assert np.array_equal(p_sorted, curve(t))
    assert np.abs(d_sorted - curve.derivative(t)).max() <= 1e-12 * np.abs(d_sorted).max()


def test_rmf_row_scan_is_the_quaternion_module_composition():
    """rotation_minimizing_frames = make_continuous(cumulative_product([f0, steps])), bit for bit."""
    curve = Bezier(*_data(12))
    t = np.linspace(*curve.domain, 2001)
    x, raw = curve(t), curve.derivative(t)
    got = core_frames.rotation_minimizing_frames(x, raw)
    tan = core_frames._unit(raw)[0]  # the tangents as rotation_minimizing_frames normalizes them
    f0 = core_frames._frame_quaternion(tan[0], core_frames._initial_normal(tan[0], (0.0, 0.0, 1.0)))
    xr, tr = np.ascontiguousarray(x.T), np.ascontiguousarray(tan.T)
    tiny2 = (1e-13 * float(np.sqrt(np.einsum("ij,ij->i", x, x)).max())) ** 2
    steps = core_frames._reflection_rows(xr[:, :-1], tr[:, :-1], xr[:, 1:], tr[:, 1:], tiny2)[0].T
    want = make_continuous(cumulative_product(np.concatenate([f0[None], steps])))
    assert np.array_equal(got, want)
    assert np.allclose(np.linalg.norm(got, axis=1), 1.0, atol=1e-14)


@pytest.mark.parametrize("forward, up", [("Y", "Z"), ("-X", "Z"), ("Z", "-Y")])
def test_no_tilt_is_the_zero_roll_bit_for_bit(forward, up):
    curve = Bezier(*_data(8))
    t = np.linspace(*curve.domain, 3001)
    plain = core_frames.path_orientation(curve, forward=forward, up=up).quaternions(t)
    zero = core_frames.path_orientation(curve, forward=forward, up=up, tilt=0.0).quaternions(t)
    assert np.array_equal(plain, zero)
    # the object's forward axis lies along the tangent
    tan = curve.derivative(t)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    m = core_frames.path_orientation(curve, forward=forward, up=up)(t)
    assert np.abs(m @ core_frames.axis_vector(forward) - tan).max() < 1e-9
