"""The evaluation paths (issue 15): one Python number, sorted parameters, parameters in
any order, few or many (in blocks) all give the same bits; the segment lookup equals
``searchsorted`` exactly; non-finite and out-of-domain parameters behave as the array
path does in every extrapolate mode; scipy's PPoly is the oracle for the values."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import PPoly

from addon.core import NURBS, Bezier, BSpline, CatmullRom, PiecewiseBezier, Polyline
from addon.core.bernstein import bernstein_basis, bernstein_to_monomial, monomial_coefficients

RNG = np.random.default_rng(20261218)
MODES = ("raise", "clamp", "extend")


def _clustered_nurbs():
    """Knots bunched in a tiny interval: the bucket table gives up, bisection serves."""
    inner = np.concatenate([0.5 + 1e-9 * np.arange(1, 9), RNG.uniform(0, 1, 4)])
    knots = np.concatenate([np.zeros(4), np.sort(inner), np.ones(4)])
    return NURBS(RNG.normal(size=(16, 3)), 3, knots, RNG.uniform(0.5, 2.0, 16))


def _curves():
    pts = RNG.normal(size=(30, 3))
    knots = np.concatenate([np.zeros(4), np.sort(RNG.uniform(0, 1, 26)), np.ones(4)])
    return {
        "polyline": Polyline(pts),
        "polyline_cyclic": Polyline(pts[:7], cyclic=True),
        "catmull_rom_times": CatmullRom(pts, times=np.cumsum(RNG.uniform(0.1, 5.0, 30))),
        "catmull_rom_far": CatmullRom(pts, times=1e6 + np.cumsum(RNG.uniform(0.5, 2.0, 30))),
        "catmull_rom_cyclic": CatmullRom(pts[:9], cyclic=True),
        "bezier_deg5": Bezier.from_control_points(pts[:6]),
        "bspline_deg4_cyclic": BSpline(pts[:12], 4, cyclic=True),
        "nurbs": NURBS(pts, 3, knots, RNG.uniform(0.3, 3.0, 30)),
        "nurbs_clustered": _clustered_nurbs(),
        "scalar": CatmullRom(pts[:, 0], times=np.cumsum(RNG.uniform(0.5, 3.0, 30))),
        "many_segments": CatmullRom(np.cumsum(RNG.normal(size=(2001, 2)), axis=0), alpha=0.0),
    }


CURVES = _curves()


def _params(curve, n=20_000):
    """Random t in the domain plus every breakpoint and its floating-point neighbours."""
    a, b = curve.domain
    br = curve.breakpoints
    near = np.concatenate([br, np.nextafter(br, -np.inf), np.nextafter(br, np.inf)])
    return np.concatenate([RNG.uniform(a, b, n), np.clip(near, a, b), np.repeat(br[1:-1], 3)])


def _searchsorted_segments(curve, t):
    """The oracle of the lookup: the last breakpoint <= t (the end belongs to the last
    segment); a cyclic curve first wraps t modulo its domain."""
    a, b = curve.domain
    if curve.cyclic:
        t = a + np.mod(t - a, b - a)
    return np.clip(np.searchsorted(curve.breakpoints, t, side="right") - 1, 0, curve.n_segments - 1)


@pytest.mark.parametrize("name", sorted(CURVES))
def test_lookup_equals_searchsorted_in_any_order(name):
    curve = CURVES[name]
    t = _params(curve)
    order = np.argsort(t, kind="stable")
    expected = _searchsorted_segments(curve, t)
    got, _ = curve.segment_index(t)
    got_sorted, _ = curve.segment_index(t[order])
    assert np.array_equal(got, expected)
    assert np.array_equal(got_sorted, expected[order])
    few = t[:10]
    assert np.array_equal(curve.segment_index(few)[0], expected[:10])  # few t: bisection, no table


def test_clustered_knots_fall_back_to_bisection_and_uniform_ones_use_the_table():
    assert CURVES["nurbs_clustered"]._segment_finder() is None
    assert CURVES["many_segments"]._segment_finder() is not None
    assert CURVES["nurbs"]._segment_finder() is not None


@pytest.mark.parametrize("name", sorted(CURVES))
def test_sorted_random_blocks_and_single_points_give_the_same_bits(name):
    curve = CURVES[name]
    t = _params(curve)  # > one block of 8192
    order = np.argsort(t, kind="stable")
    values = curve(t)
    assert np.array_equal(curve(t[order]), values[order])  # the sorted lookup
    assert np.array_equal(curve(t[::-1]), values[::-1])  # decreasing: the table lookup
    k = t.size // 4 * 4
    assert np.array_equal(curve(t[:k].reshape(4, -1)), values[:k].reshape((4, -1) + values.shape[1:]))
    pick = RNG.choice(t.size, 200, replace=False)
    for i in pick[:100]:
        one = curve(float(t[i]))
        assert isinstance(one, np.ndarray) and one.shape == values.shape[1:]
        assert np.array_equal(one, values[i])  # Python float: the scalar path
        assert np.array_equal(curve(t[i]), values[i])  # numpy float64
        assert np.array_equal(curve(t[i : i + 1])[0], values[i])  # one-element array
        assert np.array_equal(curve(np.array(t[i])), values[i])  # 0-d array
    for order_ in (1, 2):
        d = curve.derivative(t, order_)
        assert np.array_equal(curve.derivative(t[order]), curve.derivative(t)[order])
        assert np.array_equal(curve.derivative(t[pick], order_), d[pick])


@pytest.mark.parametrize("name", ["polyline", "catmull_rom_times", "bezier_deg5", "many_segments", "scalar"])
def test_point_and_derivative_agree_with_the_separate_calls(name):
    curve = CURVES[name]
    t = _params(curve)
    p, d = curve.point_and_derivative(t)
    assert np.array_equal(p, curve.evaluate(t))
    ref = curve.evaluate_derivative(t)
    assert np.abs(d - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())


def _ppoly(curve):
    """scipy's PPoly of a polynomial curve, from its public control points."""
    ctrl = curve.control_points  # (m, p+1, d)
    mono = np.einsum("ki,mid->kmd", bernstein_to_monomial(curve.degree), ctrl)[::-1]  # highest power first
    h = np.diff(curve.breakpoints)
    powers = np.arange(curve.degree, -1, -1)[:, None, None]
    return PPoly(mono / h[None, :, None] ** powers, curve.breakpoints, extrapolate=True)


@pytest.mark.parametrize("name", ["polyline", "catmull_rom_times", "bezier_deg5", "many_segments"])
def test_every_path_matches_scipy_ppoly(name):
    curve = CURVES[name]
    ref = _ppoly(curve)
    t = _params(curve)
    scale = max(1.0, np.abs(curve.control_points).max())
    assert np.abs(curve(t) - ref(t)).max() <= 1e-12 * scale
    assert np.abs(curve(np.sort(t)) - ref(np.sort(t))).max() <= 1e-12 * scale
    for x in t[:50]:
        assert np.abs(curve(float(x)) - ref(float(x))).max() <= 1e-12 * scale


def test_a_scalar_channel_at_one_number_is_a_0d_array_as_before():
    curve = CURVES["scalar"]
    a, _ = curve.domain
    got = curve(a + 1.0)
    assert isinstance(got, np.ndarray) and got.shape == ()
    assert got == curve(np.array([a + 1.0]))[0]
    assert curve(int(a) + 1 if int(a) + 1 <= curve.domain[1] else a).shape == ()


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), np.float64("nan")])
@pytest.mark.parametrize("name", ["polyline", "catmull_rom_cyclic", "nurbs"])
def test_non_finite_parameters_are_refused_on_every_path(name, bad):
    curve = CURVES[name]
    a, b = curve.domain
    for t in (bad, np.array([bad]), np.concatenate([np.linspace(a, b, 9000), [bad]])):
        for mode in MODES:
            with pytest.raises(ValueError, match="finite"):
                curve(t, extrapolate=mode)


@pytest.mark.parametrize("name", sorted(CURVES))
def test_out_of_domain_numbers_behave_as_arrays_in_every_mode(name):
    curve = CURVES[name]
    a, b = curve.domain
    span = b - a
    inside_slack = [a - 1e-14 * span, b + 1e-14 * span]
    beyond = [a - 0.7 * span, a - 1e-6 * span, b + 1e-6 * span, b + 2.3 * span]
    for t in inside_slack + beyond + [a, b]:
        for mode in MODES:
            if mode == "raise" and t in beyond and not curve.cyclic:
                with pytest.raises(ValueError, match="domain"):
                    curve(t, extrapolate=mode)
                with pytest.raises(ValueError, match="domain"):
                    curve(np.array([t]), extrapolate=mode)
                continue
            assert np.array_equal(curve(t, extrapolate=mode), curve(np.array([t]), extrapolate=mode)[0])
    t = np.concatenate([RNG.uniform(a - span, b + span, 9000), beyond])
    for mode in ("clamp", "extend"):
        order = np.argsort(t)
        values = curve(t, extrapolate=mode)
        assert np.array_equal(curve(t[order], extrapolate=mode), values[order])
    if not curve.cyclic:
        clamped = curve(t, extrapolate="clamp")
        assert np.array_equal(clamped, curve(np.clip(t, a, b)))


def test_the_attribute_mode_applies_to_the_scalar_path():
    curve = PiecewiseBezier([0.0, 1.0], [[[0.0, 0.0], [1.0, 2.0]]])
    with pytest.raises(ValueError, match="domain"):
        curve(2.0)
    curve.extrapolate = "extend"
    assert curve(2.0).tolist() == [2.0, 4.0]
    curve.extrapolate = "clamp"
    assert curve(-3).tolist() == [0.0, 0.0]
    with pytest.raises(ValueError, match="extrapolate must be one of"):
        curve(0.5, extrapolate="wrap")


def test_cyclic_numbers_wrap_as_arrays_do():
    curve = CURVES["catmull_rom_cyclic"]
    a, b = curve.domain
    t = np.concatenate([RNG.uniform(a - 5 * (b - a), b + 5 * (b - a), 300), [a - (b - a), b, b + (b - a)]])
    values = curve(t)
    for i, x in enumerate(t):
        assert np.array_equal(curve(float(x)), values[i])


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_monomial_coefficients_are_the_matrix_product_bit_for_bit(degree):
    """The power-basis conversion gives the same bits as the matrix product it replaced
    (einsum over the Bernstein-to-monomial matrix), and the curve it builds matches the
    Bernstein form evaluated directly to 1e-13."""
    rng = np.random.default_rng(degree)
    ctrl = rng.normal(size=(257, degree + 1, 4)) * 10.0 ** rng.integers(-3, 4, size=(257, 1, 1))
    ref = np.einsum("ki,mid->kmd", bernstein_to_monomial(degree), ctrl)
    got = monomial_coefficients(ctrl)
    assert len(got) == degree + 1
    assert all(np.array_equal(g, r) for g, r in zip(got, ref))
    u = np.linspace(0.0, 1.0, 7)
    power = sum(c[:, None, :] * u[None, :, None] ** k for k, c in enumerate(got))
    direct = np.einsum("uk,mkd->mud", bernstein_basis(degree, u), ctrl)
    assert np.abs(power - direct).max() <= 1e-13 * np.abs(ctrl).max()
