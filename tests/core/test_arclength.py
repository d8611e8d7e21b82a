"""Arc length: lengths against closed forms and scipy quad, the inverse, sampling, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import splines
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.interpolate import BSpline as ScipyBSpline

from addon.core import NURBS, Bezier, CatmullRom, PiecewiseBezier, Polyline
from addon.core.arclength import ArcLengthCurve, ArcLengthTable, equal_arc_parameters, points_at_distances
from addon.core.bernstein import bernstein_to_monomial

RNG = np.random.default_rng(20261215)
SQ = np.sqrt(0.5)


def circle(cyclic: bool = False) -> NURBS:
    """Unit circle: 9 points, degree 2, knots [0,0,0,1,1,2,2,3,3,4,4,4]/4, weights 1, sqrt(1/2)."""
    pts = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    knots = np.array([0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]) / 4
    return NURBS(pts, 2, knots, [1, SQ, 1, SQ, 1, SQ, 1, SQ, 1], cyclic=cyclic)


class SpeedOnly:
    """The bare speed protocol (no control points): how rotation curves plug in."""

    def __init__(self, curve):
        self._c = curve
        self.domain = curve.domain
        self.breakpoints = curve.breakpoints
        self.cyclic = curve.cyclic

    def speed(self, t):
        return self._c.speed(t)

    def __call__(self, t):
        return self._c(t)

    def derivative(self, t, order=1):
        return self._c.derivative(t, order)


class Helix:
    """(r cos th, r sin th, c th) with th(t) = t + 0.4 sin t: a non-uniform speed, exact length."""

    def __init__(self, r=2.0, c=0.5, turns=3.0):
        self.r, self.c = r, c
        self.domain = (0.0, 2 * np.pi * turns)
        self.breakpoints = np.array(self.domain)
        self.cyclic = False

    def theta(self, t):
        return t + 0.4 * np.sin(t)

    def __call__(self, t):
        th = self.theta(np.asarray(t, float))
        return np.stack([self.r * np.cos(th), self.r * np.sin(th), self.c * th], axis=-1)

    def derivative(self, t, order=1):
        t = np.asarray(t, float)
        th, dth, d2th = self.theta(t), 1 + 0.4 * np.cos(t), -0.4 * np.sin(t)
        d1 = np.stack([-self.r * np.sin(th), self.r * np.cos(th), self.c + 0 * th], axis=-1)
        if order == 1:
            return d1 * dth[..., None]
        d2 = np.stack([-self.r * np.cos(th), -self.r * np.sin(th), 0 * th], axis=-1)
        return d2 * (dth**2)[..., None] + d1 * d2th[..., None]

    def speed(self, t):
        return np.linalg.norm(self.derivative(t), axis=-1)

    def length_to(self, t):
        return np.hypot(self.r, self.c) * self.theta(t)


def quad_length(speed, breaks, epsrel=1e-13) -> float:
    """Independent reference: scipy quad of a speed function over each span."""
    return sum(quad(speed, a, b, epsabs=0, epsrel=epsrel, limit=200)[0] for a, b in zip(breaks[:-1], breaks[1:]))


def fine_increments(curve, t: np.ndarray, nodes: int = 24) -> np.ndarray:
    """Arc length between consecutive parameters by Gauss-Legendre on each piece between
    the parameters and the curve's breakpoints (an independent, vectorized reference)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    x, w = 0.5 * (x + 1), 0.5 * w
    cuts = np.unique(np.concatenate([t, curve.breakpoints[(curve.breakpoints > t[0]) & (curve.breakpoints < t[-1])]]))
    pieces = np.diff(cuts)
    lengths = (curve.speed(cuts[:-1, None] + pieces[:, None] * x) @ w) * pieces
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    return np.diff(cum[np.searchsorted(cuts, t)])


def random_catmull_rom(n=12, dim=3, alpha=0.5, cyclic=False):
    return CatmullRom(RNG.normal(size=(n, dim)), alpha=alpha, cyclic=cyclic)


@pytest.fixture(scope="module")
def path200():
    return CatmullRom(np.random.default_rng(7).random((200, 3)), alpha=0.5)


# ------------------------------------------------------------------ exact lengths
def test_line_lengths_exact():
    a, b = np.array([0.3, -1.0, 2.0]), np.array([4.0, 1.5, -0.5])
    assert Polyline([a, b]).length() == pytest.approx(np.linalg.norm(b - a), rel=1e-14)
    # a cubic running along the line with very uneven speed (handles bunched at one end)
    ctrl = np.array([a, a + 0.01 * (b - a), a + 0.02 * (b - a), b])
    assert Bezier.from_control_points(ctrl).length() == pytest.approx(np.linalg.norm(b - a), rel=1e-13)


def test_nurbs_circle_and_quarter_circle():
    c = circle()
    table = c.arclength()
    assert abs(table.length / (2 * np.pi) - 1) <= 1e-12
    assert abs(table.s(0.25) / (np.pi / 2) - 1) <= 1e-12  # the first segment is a quarter circle
    quarter = NURBS([[1, 0], [1, 1], [0, 1]], 2, [0, 0, 0, 1, 1, 1], [1, SQ, 1])
    assert abs(quarter.length() / (np.pi / 2) - 1) <= 1e-12
    # 1e-12 is reachable as a tolerance, and the protocol path agrees
    assert abs(ArcLengthTable(c, tol=1e-12).length / (2 * np.pi) - 1) <= 1e-13
    assert abs(ArcLengthTable(SpeedOnly(c)).length / (2 * np.pi) - 1) <= 1e-12
    # the arc length of the circle is the angle: s(t) against atan2 of the points
    t = np.linspace(0, 1, 1001)[:-1]
    ang = np.mod(np.arctan2(c(t)[:, 1], c(t)[:, 0]), 2 * np.pi)
    assert np.abs(table.s(t) - ang).max() <= 1e-12


def test_helix_closed_form():
    h = Helix()
    table = ArcLengthTable(h)
    assert table.length == pytest.approx(h.length_to(h.domain[1]), rel=1e-12)
    t = np.linspace(*h.domain, 777)
    assert np.abs(table.s(t) - h.length_to(t)).max() <= 1e-11 * table.length
    s = RNG.uniform(0, table.length, 3000)
    t_s = table.t(s)
    assert np.abs(h.length_to(t_s) - s).max() <= 1e-10 * table.length  # against the closed form


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("dim", [2, 3])
def test_catmull_rom_length_against_splines_and_quad(alpha, dim):
    pts = RNG.normal(size=(9, dim))
    curve = CatmullRom(pts, alpha=alpha)
    ref = splines.CatmullRom(pts, alpha=alpha if alpha else None, endconditions="natural")

    def speed(t):  # the peer's own derivative, integrated by scipy
        return float(np.linalg.norm(ref.evaluate(t, 1)))

    expected = quad_length(speed, np.asarray(ref.grid))
    assert abs(curve.length() / expected - 1) <= 1e-11
    assert abs(curve.arclength(1e-12).length / expected - 1) <= 1e-12


@pytest.mark.parametrize("degree", [2, 3, 5])
@pytest.mark.parametrize("rational", [False, True])
def test_random_nurbs_length_against_scipy_quad(degree, rational):
    n = 8
    pts = RNG.normal(size=(n, 3))
    w = RNG.uniform(0.3, 3.0, n) if rational else np.ones(n)
    inner = np.sort(RNG.uniform(0, 1, n - degree - 1))
    knots = np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])
    curve = NURBS(pts, degree, knots, w if rational else None)
    num = ScipyBSpline(knots, pts * w[:, None], degree)
    den = ScipyBSpline(knots, w, degree)
    dnum, dden = num.derivative(), den.derivative()

    def speed(t):  # quotient rule on scipy's B-splines: independent of our Bezier form
        wt = den(t)
        return float(np.linalg.norm((dnum(t) * wt - num(t) * dden(t)) / wt**2))

    expected = quad_length(speed, np.unique(knots))
    assert abs(curve.length() / expected - 1) <= 1e-11
    assert abs(curve.arclength(1e-12).length / expected - 1) <= 3e-13


def test_cyclic_catmull_rom_length():
    curve = random_catmull_rom(8, 2, cyclic=True)
    expected = quad_length(curve.speed, curve.breakpoints)
    assert abs(curve.length() / expected - 1) <= 1e-11


# ------------------------------------------------------------------ the inverse
def test_inverse_round_trip_10000_targets(path200):
    table = path200.arclength()
    L = table.length
    s = RNG.uniform(0, L, 10_000)
    t = table.t(s)
    assert np.abs(table.s(t) - s).max() <= 1e-10 * L
    # s(t) itself against scipy quad at a few of them (from the segment start)
    breaks = path200.breakpoints
    for ti in t[:25]:
        k = np.searchsorted(breaks, ti, side="right") - 1
        ref = table.s(breaks[k]) + quad(path200.speed, breaks[k], ti, epsabs=0, epsrel=1e-13)[0]
        assert abs(table.s(ti) - ref) <= 1e-11 * L


def test_equal_arc_spacing_against_fine_reference(path200):
    n = 10_000
    t = equal_arc_parameters(path200, n)
    assert t[0] == path200.domain[0] and t[-1] == path200.domain[1]
    assert (np.diff(t) > 0).all()
    steps = fine_increments(path200, t)
    ref_step = steps.sum() / (n - 1)
    assert np.abs(steps / ref_step - 1).max() <= 1e-9
    assert abs(steps.sum() / path200.length() - 1) <= 1e-12
    # the fine reference itself against scipy quad on some intervals
    for i in RNG.choice(n - 1, 20, replace=False):
        assert quad(path200.speed, t[i], t[i + 1], epsabs=0, epsrel=1e-13)[0] == pytest.approx(steps[i], rel=1e-12)


def test_exact_ends_where_splines_raises():
    pts = RNG.normal(size=(6, 3))
    curve = CatmullRom(pts, alpha=0.5)
    table = curve.arclength()
    a, b = curve.domain
    assert table.t(0.0) == a and table.t(table.length) == b
    assert table.t(table.length * (1 + 1e-13)) == b  # rounding-level excess is clamped
    ref = splines.UnitSpeedAdapter(splines.CatmullRom(pts, alpha=0.5, endconditions="natural"))
    with pytest.raises(ValueError, match="too big"):
        ref.evaluate(ref.grid[-1] * (1 + 1e-15))  # the peer rejects a rounding-level excess at s = L
    assert np.allclose(points_at_distances(curve, [0.0, table.length]), curve([a, b]), atol=1e-14)


def test_cyclic_wrap():
    curve = random_catmull_rom(7, 3, cyclic=True)
    table = curve.arclength()
    L, (a, b) = table.length, curve.domain
    s = RNG.uniform(0, L, 500)
    assert np.allclose(table.t(s + L, wrap=True), table.t(s), atol=1e-12 * (b - a))
    assert np.allclose(table.t(s - 3 * L, wrap=True), table.t(s), atol=1e-11 * (b - a))
    assert table.t(L, wrap=True) == a  # one full turn is the start again
    t = table.t(s)
    assert np.allclose(table.s(t + (b - a)), table.s(t) + L, rtol=0, atol=1e-12 * L)  # whole turns count
    with pytest.raises(ValueError, match="wrap=True"):
        table.t(1.5 * L)
    # equal spacing round the closed curve without repeating the start
    tt = equal_arc_parameters(curve, 50, endpoint=False)
    assert np.allclose(np.diff(table.s(np.append(tt, b))), L / 50, rtol=1e-10)


def test_shapes_and_scalars(path200):
    table = path200.arclength()
    s = RNG.uniform(0, table.length, (4, 5))
    assert table.t(s).shape == (4, 5) and table.s(table.t(s)).shape == (4, 5)
    assert np.ndim(table.t(1.0)) == 0 and np.ndim(table.s(1.0)) == 0
    assert table.t(np.zeros(0)).shape == (0,)
    assert points_at_distances(path200, s).shape == (4, 5, 3)


# ------------------------------------------------------------------ zero speed
def _monomial_cubic(coef: np.ndarray) -> PiecewiseBezier:
    """A single cubic segment from monomial coefficients (4, d), ascending."""
    return PiecewiseBezier([0.0, 1.0], np.linalg.solve(bernstein_to_monomial(3), coef)[None])


@pytest.mark.parametrize("c0", [0.5, 0.3, 0.713])
def test_cusp(c0):
    # x = (u - c0)^2, y = (u - c0)^3: a semicubical cusp at u = c0, speed |tau| sqrt(4 + 9 tau^2)
    coef = np.stack([[c0**2, -2 * c0, 1, 0], [-(c0**3), 3 * c0**2, -3 * c0, 1]], axis=1)
    curve = _monomial_cubic(coef)

    def f(tau):
        return ((4 + 9 * tau * tau) ** 1.5 - 8) / 27

    exact = f(c0) + f(1 - c0)
    for c in (curve, SpeedOnly(curve)):
        table = ArcLengthTable(c)
        assert abs(table.length / exact - 1) <= 1e-11
        s = RNG.uniform(0, exact, 2000)
        assert np.abs(table.s(table.t(s)) - s).max() <= 1e-10 * exact
        u = table.t(f(c0))  # the distance of the cusp gives the cusp
        assert abs(f(abs(u - c0)) - 0) <= 1e-10 * exact


def test_flat_dips_and_near_cusps():
    """Speed zeros of higher order and near-cusps inside a segment, where |C'|^2 in powers
    of u is rounding noise (found by the property test below)."""
    p = np.array([0.7405005097389221, 1.0, 0.0])
    flat = Bezier.from_control_points(np.stack([p, 0 * p, p, 0 * p]))  # speed 3 |p| (1 - 2u)^2
    for c in (flat, SpeedOnly(flat)):
        assert ArcLengthTable(c).length == pytest.approx(np.linalg.norm(p), rel=1e-13)
    near = Bezier.from_control_points(np.array([[2.0, 0, 0], [0, 0, 0], [2, 0, 0], [0, 0, 1e-5]]))
    expected = quad(near.speed, 0, 1, epsabs=1e-15, epsrel=1e-13, limit=500)[0]
    for c in (near, SpeedOnly(near)):
        table = ArcLengthTable(c)
        assert table.length == pytest.approx(expected, rel=1e-12)
        s = np.linspace(0, table.length, 513)
        assert np.abs(table.s(table.t(s)) - s).max() <= 1e-10 * table.length


def test_coincident_control_points_and_zero_length_segments():
    # handles on their points: speed 0 at every key
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 2, 0], [1, 2, 3]], float)
    curve = Bezier(pts, pts, pts)
    table = curve.arclength()
    assert table.length == pytest.approx(6.0, rel=1e-13)
    s = np.linspace(0, 6, 1201)
    assert np.abs(table.s(table.t(s)) - s).max() <= 1e-12 * 6
    assert np.allclose(points_at_distances(curve, [1.0, 3.0]), [[1, 0, 0], [1, 2, 0]], atol=1e-12)
    # repeated points: zero-length segments inside a polyline
    poly = Polyline([[0, 0], [1, 0], [1, 0], [1, 0], [3, 0]])
    ptab = poly.arclength()
    assert ptab.length == pytest.approx(3.0, rel=1e-14)
    s = np.linspace(0, 3, 301)
    pts_s = points_at_distances(poly, s)
    assert np.allclose(pts_s[:, 0], s, atol=1e-12) and np.abs(pts_s[:, 1]).max() == 0
    # a rational segment with a zero-length run is no trouble either
    assert ArcLengthTable(SpeedOnly(poly)).length == pytest.approx(3.0, rel=1e-14)


def test_protocol_path_matches_fast_path(path200):
    fast = path200.arclength()
    slow = ArcLengthTable(SpeedOnly(path200))
    assert abs(slow.length / fast.length - 1) <= 1e-13
    s = RNG.uniform(0, fast.length, 2000)
    t = slow.t(s)
    assert np.abs(fast.s(t) - s).max() <= 1e-10 * fast.length
    assert np.abs(t - fast.t(s)).max() <= 1e-9 * (path200.domain[1] - path200.domain[0])


def test_pure_speed_protocol_angular():
    """A bare speed function (as a rotation curve gives its angular speed): |cos t| + 0.5."""

    class Angular:
        domain = (0.0, 10.0)
        breakpoints = np.pi * (np.arange(4) + 0.5)  # where |cos| has its kinks

        @staticmethod
        def speed(t):
            return np.abs(np.cos(t)) + 0.5

    table = ArcLengthTable(Angular())
    t = np.linspace(0, 10, 101)
    k = np.floor(t / np.pi + 0.5)
    ref = 0.5 * t + 2 * k + (-1) ** k * np.sin(t)  # the integral in closed form
    assert np.abs(table.s(t) - ref).max() <= 1e-10 * table.length
    s = RNG.uniform(0, table.length, 1000)
    assert np.abs(table.s(table.t(s)) - s).max() <= 1e-10 * table.length


class Float32Speed(SpeedOnly):
    """A speed rounded to float32 (as one computed through F-curves): relative noise ~6e-8.
    Counts the speed evaluations (the work of a table build)."""

    def __init__(self, curve, noise=None):
        super().__init__(curve)
        self.evaluations = 0
        self.noise = noise

    def speed(self, t):
        t = np.asarray(t, dtype=float)
        self.evaluations += t.size
        v = self._c.speed(t)
        if self.noise is not None:  # a rougher speed: uniform relative noise of this size
            return v * (1 + self.noise * np.random.default_rng(t.size).uniform(-1, 1, t.shape))
        return np.float32(v).astype(float)


def test_noisy_speed_stops_at_its_noise_floor():
    helix = Helix()
    exact = helix.length_to(helix.domain[1])
    noisy = Float32Speed(helix)
    table = ArcLengthTable(noisy, tol=1e-10)  # a tolerance far below the speed's noise
    assert abs(table.length / exact - 1) < 1e-7
    assert not table.converged and table.noise_limited
    assert 0 < table.error_estimate / table.length < 1e-6  # the floor reached, as reported
    assert table.n_panels < 2000 and noisy.evaluations < 50_000  # (unbounded before: 500k panels)
    s = np.linspace(0, table.length, 1001)
    t = table.t(s)  # the inverse is as good as the noise allows
    assert np.abs(helix.length_to(t) - s).max() <= 1e-7 * table.length
    assert np.abs(table.s(t) - s).max() <= 1e-7 * table.length
    # a clean speed still meets a tight tolerance, and says so
    clean = ArcLengthTable(SpeedOnly(helix), tol=1e-12)
    assert abs(clean.length / exact - 1) < 1e-12
    assert clean.converged and not clean.noise_limited
    assert clean.error_estimate / clean.length < 1e-11
    fast = CatmullRom(np.random.default_rng(3).normal(size=(9, 3))).arclength(1e-12)
    assert fast.converged and not fast.noise_limited
    ref = quad_length(fast.curve.speed, fast.curve.breakpoints)
    assert abs(fast.length / ref - 1) < 1e-12


def test_noisy_speed_still_refines_a_kink():
    """A kink away from the breakpoints stalls one side of a panel only: refined to tol."""

    class Kinked:
        domain = (0.0, 1.0)
        breakpoints = np.array([0.0, 1.0])

        @staticmethod
        def speed(t):
            return 1.0 + np.abs(np.asarray(t) - 0.3137)

    table = ArcLengthTable(Kinked(), tol=1e-12)
    assert table.converged and not table.noise_limited
    assert table.length == pytest.approx(1 + (0.3137**2 + 0.6863**2) / 2, rel=1e-13)


def test_work_is_capped_on_a_speed_rough_beyond_any_floor():
    curve = CatmullRom(np.random.default_rng(4).normal(size=(12, 3)))
    rough = Float32Speed(curve, noise=1e-4)  # far above the 1e-6 floor: refined to the cap
    table = ArcLengthTable(rough, tol=1e-10)
    assert not table.converged
    assert table.n_panels <= (1 << 16) + 16 * 11 and rough.evaluations < 2_500_000
    assert abs(table.length / curve.length() - 1) < 1e-5


# ------------------------------------------------------------------ sampling helpers
def test_arc_length_curve():
    path = random_catmull_rom(12, 3)
    arc = ArcLengthCurve(path)
    L = arc.length
    assert arc.domain == (0.0, L)
    s = RNG.uniform(0, L, 400)
    assert np.allclose(arc(s), path(path.arclength().t(s)), atol=0)
    tangent = arc.derivative(s, 1)
    assert np.allclose(np.linalg.norm(tangent, axis=-1), 1.0, atol=1e-12)
    # unit speed: the table of the re-parameterized curve has the same length, s(s) = s
    again = ArcLengthTable(arc)
    assert abs(again.length / L - 1) <= 1e-12
    # tangent against a central difference of the points
    h = 1e-6 * L
    s_in = np.clip(s, 2 * h, L - 2 * h)
    fd = (arc(s_in + h) - arc(s_in - h)) / (2 * h)
    assert np.abs(fd - arc.derivative(s_in)).max() <= 1e-6
    # the curvature vector against a central second difference
    fd2 = (arc(s_in + 10 * h) - 2 * arc(s_in) + arc(s_in - 10 * h)) / (10 * h) ** 2
    k = arc.derivative(s_in, 2)
    assert np.abs(fd2 - k).max() <= 1e-3 * np.abs(k).max()
    assert np.abs(np.sum(k * arc.derivative(s_in), axis=-1)).max() <= 1e-9 * np.abs(k).max()  # normal to the tangent


def test_arc_length_curve_circle_curvature():
    arc = ArcLengthCurve(circle(cyclic=True))
    s = np.linspace(0, 2 * np.pi, 200)
    assert np.allclose(arc(s), np.stack([np.cos(s), np.sin(s)], axis=1), atol=1e-12)
    assert np.allclose(arc.derivative(s, 2), -arc(s), atol=1e-9)  # unit circle: d2C/ds2 = -C
    assert np.allclose(arc.derivative(2 * np.pi + 0.5), arc.derivative(0.5))  # cyclic: wraps


def test_arc_length_curve_at_cusp_has_a_tangent():
    pts = np.array([[0, 0], [1, 0], [1, 1]], float)
    arc = ArcLengthCurve(Bezier(pts, pts, pts))
    tan = arc.derivative([0.0, 1.0, 2.0])
    assert np.isfinite(tan).all()
    assert np.allclose(tan, [[1, 0], [0, 1], [0, 1]], atol=1e-6)


def test_equal_arc_parameters_counts():
    curve = random_catmull_rom(5, 2)
    assert equal_arc_parameters(curve, 1).tolist() == [curve.domain[0]]
    t = equal_arc_parameters(curve.arclength(), 11)  # a table works too
    assert np.allclose(np.diff(curve.arclength().s(t)), curve.length() / 10, rtol=1e-10)
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="positive integer"):
            equal_arc_parameters(curve, bad)


def test_table_is_cached_per_tolerance():
    curve = random_catmull_rom(5, 3)
    assert curve.arclength() is curve.arclength(1e-10)
    assert curve.arclength(1e-6) is not curve.arclength()
    assert curve.length(1e-6) == pytest.approx(curve.length(), rel=1e-6)


# ------------------------------------------------------------------ bad input
def test_bad_distances():
    curve = random_catmull_rom(5, 3)
    table = curve.arclength()
    L = table.length
    with pytest.raises(ValueError, match="negative"):
        table.t(-0.1)
    with pytest.raises(ValueError, match="beyond the end"):
        table.t(L * 1.01)
    with pytest.raises(ValueError, match="finite"):
        table.t([0.5, np.nan])
    with pytest.raises(ValueError, match="finite"):
        table.t(np.inf)
    with pytest.raises(ValueError, match="cyclic"):
        table.t(0.5, wrap=True)
    with pytest.raises(ValueError, match="domain"):
        table.s(curve.domain[1] + 1.0)
    with pytest.raises(ValueError):
        table.s(np.nan)


def test_zero_length_curve():
    still = Polyline([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    table = still.arclength()  # building is fine: the length is 0
    assert table.length == 0.0 and still.length() == 0.0
    assert np.all(table.s([0.0, 0.5, 1.0]) == 0.0)
    with pytest.raises(ValueError, match="zero length"):
        table.t(0.0)
    with pytest.raises(ValueError, match="zero length"):
        equal_arc_parameters(still, 10)
    with pytest.raises(ValueError, match="zero length"):
        ArcLengthCurve(still)


def test_bad_tables():
    curve = random_catmull_rom(4, 2)
    for tol in (0, -1e-3, 1.0, "x", None):
        with pytest.raises(ValueError, match="tol"):
            ArcLengthTable(curve, tol=tol)
    with pytest.raises(ValueError, match="speed"):
        ArcLengthTable(object())

    class NaNSpeed:
        domain = (0.0, 1.0)
        breakpoints = np.array([0.0, 1.0])

        @staticmethod
        def speed(t):
            return np.where(t > 0.5, np.nan, 1.0)

    with pytest.raises(ValueError, match="NaN"):
        ArcLengthTable(NaNSpeed())

    class Backwards(NaNSpeed):
        domain = (1.0, 0.0)

    with pytest.raises(ValueError, match="domain"):
        ArcLengthTable(Backwards())

    class SpeedOnlyNoPoints(NaNSpeed):
        @staticmethod
        def speed(t):
            return np.ones_like(t)

    assert ArcLengthTable(SpeedOnlyNoPoints()).length == pytest.approx(1.0, rel=1e-14)
    with pytest.raises(ValueError, match="point curve"):
        ArcLengthCurve(SpeedOnlyNoPoints())


# ------------------------------------------------------------------ properties
coords = st.floats(-3, 3, allow_nan=False, width=32)


NEAR_CUSP = [(0, 0, 0), (0, 0, 0), (0, float(np.float32(1e-6)), 1.744140625), (0, 0, 1)]  # issue 16
CUSP = [(0, 0, 0), (0, 0, 0), (0, 0, 1.744140625), (0, 0, 1)]  # straight out and back


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(coords, coords, coords), min_size=4, max_size=4), st.booleans(), st.booleans())
@example(NEAR_CUSP, False, False)
@example(CUSP, False, False)
@example([(0.4609375, -2.0, -1.0625), (-2.890625, -0.421875, 0.0), (-2.890625, -0.4375, -0.125),
          (-0.53125, 0.328125, 0.34375)], False, False)
def test_any_cubic_segment(points, pinch_start, pinch_end):
    """Any cubic (coincident handles, straight, looped, cusped): fast and protocol paths
    agree with scipy quad, and the inverse round-trips."""
    ctrl = np.array(points, float)
    if pinch_start:
        ctrl[1] = ctrl[0]
    if pinch_end:
        ctrl[2] = ctrl[3]
    curve = Bezier.from_control_points(ctrl)
    table = curve.arclength()
    expected = quad(curve.speed, 0, 1, epsabs=1e-14, epsrel=1e-12, limit=500)[0]
    assert table.length == pytest.approx(expected, rel=1e-9, abs=1e-13)
    # both paths meet the default tol (1e-10 relative, as documented); they need not agree
    # closer than that (this cubic: fast path 1.3e-11 off, protocol path exact to 1e-16)
    assert ArcLengthTable(SpeedOnly(curve)).length == pytest.approx(table.length, rel=1e-10, abs=1e-14)
    if table.length < 1e-9:
        return
    s = np.linspace(0, table.length, 257)
    t = table.t(s)
    assert (np.diff(t) >= 0).all()
    assert np.abs(table.s(t) - s).max() <= 1e-10 * table.length
