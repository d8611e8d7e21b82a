"""Arc length where it is easy to be wrong: the table's ends hit the domain ends exactly,
and near-cusps are measured to the tolerance claimed, through the exact polynomial path
and through ``speed(t)`` alone (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from addon.core import Bezier, CatmullRom, Polyline
from addon.core.arclength import ArcLengthTable

RNG = np.random.default_rng(160)


class SpeedOnly:
    """The bare speed protocol: how rotation curves plug in."""

    def __init__(self, curve):
        self.domain, self.breakpoints, self.cyclic = curve.domain, curve.breakpoints, curve.cyclic
        self.speed = curve.speed


# ----------------------------------------------------------------- exact ends
@pytest.mark.parametrize("cyclic", [False, True])
def test_t_of_zero_and_length_are_the_domain_ends_exactly(cyclic):
    for _ in range(150):
        n = int(RNG.integers(3, 9))
        pts = RNG.normal(size=(n, 3)) * RNG.uniform(0.01, 100)
        curve = CatmullRom(pts, alpha=float(RNG.choice([0.0, 0.5, 1.0])), cyclic=cyclic)
        a, b = curve.domain
        table = curve.arclength()
        assert table.t(0.0) == a and table.t(table.length) == b
        ends = table.t(np.array([0.0, table.length, 0.0]))
        assert ends[0] == a and ends[1] == b and ends[2] == a


@pytest.mark.parametrize("kind", ["polyline", "bezier"])
def test_a_zero_length_tail_segment_ends_at_the_domain_end(kind):
    # the last segment has zero length: t(L) must still be the domain end (2.0), not 1.0
    p = np.array([[0.0, 0, 0], [1, 0, 0], [1, 0, 0]])
    curve = Polyline(p) if kind == "polyline" else Bezier(p, p, p)
    table = curve.arclength()
    assert table.length == pytest.approx(1.0, rel=1e-12)
    assert table.t(table.length) == 2.0 and table.t(0.0) == 0.0
    assert table.t(np.array([table.length])) [0] == 2.0
    head = Polyline(p[::-1])  # and a zero-length first segment starts at the domain start
    assert head.arclength().t(0.0) == 0.0 and head.arclength().t(1.0) == 2.0


# ----------------------------------------------------------------- near-cusps
def _cubic_speed(ctrl):
    """|C'(u)| of a cubic Bezier from its control points, written out (not our code)."""
    p = np.asarray(ctrl, float)

    def speed(u):
        d = 3 * ((1 - u) ** 2 * (p[1] - p[0]) + 2 * u * (1 - u) * (p[2] - p[1]) + u * u * (p[3] - p[2]))
        return float(np.sqrt(d @ d))

    return speed


def _reference(ctrl) -> float:
    """scipy quad over 4,000 pieces (issue 16's reference)."""
    f = _cubic_speed(ctrl)
    edges = np.linspace(0, 1, 4001)
    return sum(quad(f, lo, hi, epsabs=0, epsrel=1e-13)[0] for lo, hi in zip(edges[:-1], edges[1:]))


NEAR_CUSP = [[0, 0, 0], [0, 0, 0], [0, np.float32(1e-6), 1.744140625], [0, 0, 1]]
CUSP = [[0, 0, 0], [0, 0, 0], [0, 0, 1.744140625], [0, 0, 1]]


@pytest.mark.parametrize("ctrl", [NEAR_CUSP, CUSP], ids=["near_cusp", "cusp"])
@pytest.mark.parametrize("path", ["polynomial", "speed_only"])
def test_issue_cusp_examples(ctrl, path):
    # before: 1.36949925940369 (near-cusp, polynomial path) and 1.1e-8 off (cusp, speed only),
    # both reported as converged at tol 1e-12
    curve = Bezier.from_control_points(np.array(ctrl, float))
    table = curve.arclength(1e-12) if path == "polynomial" else ArcLengthTable(SpeedOnly(curve), 1e-12)
    ref = _reference(ctrl)
    assert ref == pytest.approx(1.36949927439, abs=1e-10)
    assert table.converged
    assert abs(table.length - ref) <= 1e-12 * ref


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")  # the reference's own rounding
@pytest.mark.parametrize("path", ["polynomial", "speed_only"])
def test_error_estimate_is_never_below_the_error(path):
    # cubics folding back on themselves along z, the turn anywhere in the segment, a sideways
    # offset from 0 (a cusp) to large: a table that says converged is within tol (or within
    # its own error estimate)
    worst = 0.0
    for k in range(40):
        h, e = 1.0 + 2.0 * RNG.uniform(), RNG.uniform(0.2, 1.0)
        y = [0.0, 1e-9, 1e-6, 1e-3][k % 4] * float(RNG.uniform(0.5, 2))
        ctrl = np.array([[0, 0, 0], [0, 0, 0], [0, y, h], [0, 0, e]])
        curve = Bezier.from_control_points(ctrl)
        u0 = 6 * h / (9 * h - 3 * e)  # z'(u) = u (6h - (9h - 3e) u): where z turns back
        if y == 0:  # out and back along z: the length is 2 z(u0) - z(1)
            ref = 2 * (3 * u0 * u0 * (1 - u0) * h + u0**3 * e) - e
        else:
            f = _cubic_speed(ctrl)
            edges = np.unique(np.concatenate([np.linspace(0, 1, 401), [u0]]))
            ref = sum(quad(f, lo, hi, epsabs=0, epsrel=1e-13, limit=200)[0] for lo, hi in zip(edges[:-1], edges[1:]))
        for tol in (1e-12, 1e-10):
            table = curve.arclength(tol) if path == "polynomial" else ArcLengthTable(SpeedOnly(curve), tol)
            err = abs(table.length - ref)
            assert err <= max(tol * ref, table.error_estimate) + 1e-14 * ref, (k, tol, err, table.error_estimate)
            worst = max(worst, err / ref)
    assert worst < 1e-10
