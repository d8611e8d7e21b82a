"""Arc length of pinched cubics: near-cusps (the speed nearly zero) at a segment's end and
inside it, next to a stop (coincident control points), against an independent graded
quadrature written here (not the table's code).

Before: the exact polynomial path measured the cubic (0,1,0), (0,1,0), (0,0,0),
(0,0,1e-5) (a stop at u = 0, a near-cusp at u = 1) as 1.0000000003221652 on two panels,
5.5e-10 relative off the truth 1.0000000008674423, while its error estimate said 5.2e-11
(under the 1e-10 tolerance): Gauss nodes see nothing within a panel's outer 2 %, where the
speed's pinch sqrt(4 (1 - u)^2 + 1e-10) lies, and the deep-dip search skipped minima at
the ends.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

from addon.core import Bezier
from addon.core.arclength import ArcLengthTable, _BezierKernel

TOL = 1e-10
ISSUE = [[0, 1, 0], [0, 1, 0], [0, 0, 0], [0, 0, 1e-5]]
ISSUE_TRUTH = 1.0000000008674423

_X, _W = np.polynomial.legendre.leggauss(48)
_X, _W = 0.5 * (_X + 1.0), 0.5 * _W


class SpeedOnly:
    """The bare speed protocol (how rotation curves plug in)."""

    def __init__(self, curve):
        self.domain, self.breakpoints, self.cyclic = curve.domain, curve.breakpoints, curve.cyclic
        self.speed = curve.speed


def cubic_velocity(ctrl, u):
    """C'(u) (len(u), d) of a cubic Bezier from its control points, in Bernstein form."""
    p = np.asarray(ctrl, float)
    u = np.asarray(u, float)[:, None]
    return 3 * ((1 - u) ** 2 * (p[1] - p[0]) + 2 * u * (1 - u) * (p[2] - p[1]) + u * u * (p[3] - p[2]))


def reference_length(ctrl, focus=()) -> float:
    """48-point Gauss-Legendre on panels graded geometrically (down to 2^-60) towards both
    ends, the given parameters and the speed's local minima (found on a grid of 20,000
    steps, refined by scipy's bounded minimizer of |C'|^2): every pinch is then
    at least a panel's width from the panels' nodes, where the rule converges."""
    speed = lambda u: np.linalg.norm(cubic_velocity(ctrl, u), axis=1)  # noqa: E731
    grid = np.linspace(0, 1, 20001)
    sampled = speed(grid)
    inner = np.flatnonzero((sampled[1:-1] < sampled[:-2]) & (sampled[1:-1] <= sampled[2:])) + 1  # at most 2
    minima = [minimize_scalar(lambda u: float(speed([u])[0] ** 2), bounds=(grid[i - 1], grid[i + 1]),
                              method="bounded", options={"xatol": 1e-14}).x for i in inner]
    centres = np.unique(np.clip([0.0, 1.0, *minima, *focus], 0.0, 1.0))
    frac = 0.5 ** np.arange(1, 61)
    edges = [np.linspace(0, 1, 65)]
    for c in centres:
        edges += [c - c * frac, c + (1 - c) * frac]
    edges = np.unique(np.clip(np.concatenate([*edges, centres]), 0.0, 1.0))
    lo, w = edges[:-1], np.diff(edges)
    nodes = lo[:, None] + w[:, None] * _X
    return float((speed(nodes.ravel()).reshape(nodes.shape) @ _W) @ w)


def scipy_length(ctrl, focus=()) -> float:
    """scipy quad over 500 pieces plus pieces graded towards ``focus`` (a second truth)."""
    f = lambda u: float(np.linalg.norm(cubic_velocity(ctrl, [u])[0]))  # noqa: E731
    frac = 0.5 ** np.arange(1, 45)
    edges = [np.linspace(0, 1, 501)] + [np.clip([c - c * frac, c + (1 - c) * frac], 0, 1).ravel() for c in focus]
    edges = np.unique(np.concatenate(edges))
    return sum(quad(f, a, b, epsabs=0, epsrel=2e-14, limit=200)[0] for a, b in zip(edges[:-1], edges[1:]))


def check(ctrl, truth, tol=TOL):
    """Both paths (exact polynomial, speed only) meet tol, and say no less error than they make."""
    curve = Bezier.from_control_points(np.asarray(ctrl, float))
    for table in (curve.arclength(tol), ArcLengthTable(SpeedOnly(curve), tol)):
        err = abs(table.length - truth)
        assert err <= tol * truth, (table, err / truth)
        assert err <= max(table.error_estimate, tol * truth) + 4e-16 * truth
    return curve.arclength(tol)


def test_the_issue_curve_truth_from_two_references():
    assert reference_length(ISSUE) == pytest.approx(ISSUE_TRUTH, rel=2e-16)
    assert scipy_length(ISSUE, focus=(1.0,)) == pytest.approx(ISSUE_TRUTH, rel=1e-15)


def test_the_issue_curve():
    # before: 1.0000000003221652 (5.5e-10 off) on 2 panels, error_estimate 5.2e-11
    table = check(ISSUE, ISSUE_TRUTH)
    assert table.converged
    assert abs(table.length - ISSUE_TRUTH) <= 1e-14


def _variants():
    base = np.array(ISSUE, float)
    rng = np.random.default_rng(31)
    rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    yield "issue", base
    yield "scaled 1e3", base * 1e3
    yield "scaled 1e-3", base * 1e-3
    yield "mirrored", base * [1, -1, 1]
    yield "reversed (near-cusp at the start)", base[::-1]
    yield "rotated and moved", base @ rot.T + [1e3, -2e2, 5.0]
    yield "float32 control points", (base @ rot.T + [3.0, 1.0, -2.0]).astype(np.float32).astype(float)
    for e in (1e-3, 1e-4, 1e-6, 1e-7):
        yield f"near-cusp offset {e:g}", np.array([[0, 1, 0], [0, 1, 0], [0, 0, 0], [0, 0, e]])
    # the pinch just beyond / before the end: the speed's minimum lies outside the segment
    for shift in (1e-3, -1e-3, 1e-6, -1e-6):
        d = lambda u, s=shift: np.stack([np.zeros_like(u), -2 * (u + s) * (1 - u - s), 1e-5 * (u + s) ** 2], 1)  # noqa: E731
        yield f"pinch outside by {shift:g}", _from_velocity(d)
    # a near-cusp in the middle, next to coincident control points at both ends' sides
    for t0 in (0.5, 0.3, 1e-3, 1 - 1e-3):
        d = lambda u, t0=t0: np.stack([1e-5 * np.ones_like(u), (u - t0) * 2.0, (u - t0) ** 2 * 3.0], 1)  # noqa: E731
        yield f"near-cusp at {t0:g}", _from_velocity(d)


def _from_velocity(d, p0=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Control points of the cubic whose velocity is the quadratic d(u) (its values at 0, 1/2, 1)."""
    a, m, c = (d(np.array([u]))[0] for u in (0.0, 0.5, 1.0))
    a, c = a / 3, c / 3
    b = (4 * m / 3 - a - c) / 2
    p = np.asarray(p0, float)
    return np.array([p, p + a, p + a + b, p + a + b + c])


VARIANTS = dict(_variants())


@pytest.mark.parametrize("name", list(VARIANTS))
def test_pinched_variants(name):
    ctrl = VARIANTS[name]
    truth = reference_length(ctrl)
    if name in ("issue", "mirrored", "float32 control points"):  # the graded reference against scipy
        assert scipy_length(ctrl, focus=(0.0, 1.0)) == pytest.approx(truth, rel=1e-14)
    check(ctrl, truth)
    check(ctrl, truth, tol=1e-12)


def test_ordinary_cubics_get_no_extra_panels():
    # the pinch search adds panel edges only at pinches: none on random cubics, nor at a stop
    # (coincident control points: the speed's zero is smooth there), nor on the straight line
    rng = np.random.default_rng(5)
    for k in range(100):
        ctrl = rng.normal(size=(4, 3))
        if k % 2:
            ctrl[1], ctrl[2] = ctrl[0], ctrl[3]
        assert _BezierKernel(Bezier.from_control_points(ctrl)).dips()[0].size == 0
    seg, t = _BezierKernel(Bezier.from_control_points(np.array(ISSUE, float))).dips()
    assert seg.tolist() == [0] and t.tolist() == [1.0]  # the issue's pinch, at its end


# ----------------------------------------------------------------- randomized search
@st.composite
def pinched_cubics(draw):
    """A cubic whose speed nearly vanishes at u0 (anywhere, the ends often, or just
    outside): velocity d(u) = e w + (u - u0) a + (u - u0)^2 b, |w| = 1, e from 1e-12 to 1e-2
    (or 0, an exact cusp), sometimes with coincident control points at an end, scaled,
    moved, maybe rounded to float32."""
    unit = st.floats(-1, 1, allow_nan=False)
    u0 = draw(st.one_of(st.sampled_from([0.0, 1.0, 1e-6, 1 - 1e-6, -1e-4, 1 + 1e-4]), st.floats(0, 1)))
    e = draw(st.one_of(st.just(0.0), st.floats(-12, -2).map(lambda x: 10.0**x)))
    w = np.array([draw(unit) for _ in range(3)]) + [1e-3, 0, 0]
    a = np.array([draw(unit) for _ in range(3)])
    b = np.array([draw(unit) for _ in range(3)])
    w = w / np.linalg.norm(w)

    def d(u):
        return e * w + (u - u0)[:, None] * a + ((u - u0) ** 2)[:, None] * b

    ctrl = _from_velocity(d, [draw(st.floats(-100, 100)) for _ in range(3)])
    ctrl = ctrl * 10.0 ** draw(st.floats(-3, 3))
    pinch = draw(st.sampled_from(["none", "start", "end"]))
    if pinch == "start":
        ctrl[1] = ctrl[0]
    elif pinch == "end":
        ctrl[2] = ctrl[3]
    if draw(st.booleans()):
        ctrl = ctrl.astype(np.float32).astype(float)
    return ctrl, float(np.clip(u0, 0, 1))


# found by the search (on bpy 4.2's venv): a stop at u = 0 whose |C'| / u is pinched there in
# turn (1.9e-10 off on 2 panels before)
STOP_PINCH = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 9.83874215e-05], [0, 3.33333333e-01, 2.95162264e-04]])


@settings(max_examples=150, deadline=None)
@given(pinched_cubics())
@example((STOP_PINCH, 0.0))
def test_pinched_cubics_randomized(case):
    ctrl, u0 = case
    truth = reference_length(ctrl, focus=(u0,))
    if truth < 1e-12 * np.abs(ctrl).max():
        return  # no motion to measure (rounding only)
    check(ctrl, truth)
