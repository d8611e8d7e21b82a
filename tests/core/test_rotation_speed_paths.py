"""The angular speed of the rotation curves (``speed(t)``, the arc-length integrand of
constant angular speed) computed in one component-major pass, without the derivative jets:
spherical Catmull-Rom (de Casteljau slerps with their derivatives), squad, and the
cumulative B-splines (C2 through the keys, approximating, rational). Checked against the
angle turned between nearby values (central differences of ``curve(t)``) and against the
jets' angular velocity, on keys that stress each branch: holds (zero turns), near-holds
(de Casteljau angles around the series threshold), half turns with antipodal signs,
uneven times, tiny turns; at joints and on every shape of t."""

from __future__ import annotations

import numpy as np
import pytest

from addon.core import quaternion as Q
from addon.core.cumulative import CumulativeNURBS, averaged_knots
from addon.core.interpolating_rotation import InterpolatingBSpline
from addon.core.rotation_curves import RotationCurve, SphericalCatmullRom, Squad


def _keys(kind: str, seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 12))
    times = np.cumsum(rng.uniform(0.2, 7.0, n))
    if kind == "chain":
        q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(n, 3)) * 0.6))
    elif kind == "holds":
        q = Q.from_rotation_vector(rng.normal(size=(n, 3)) * 0.5)
        q[1::2] = q[0::2][: q[1::2].shape[0]]
    elif kind == "near_holds":  # turns of 1e-4 .. 0.1 rad: slerp angles both sides of the series' reach
        q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-4, -1, (n, 1))))
    elif kind == "half_turns":
        axis = rng.normal(size=3)
        q = Q.from_axis_angle(axis / np.linalg.norm(axis), np.arange(n) * (np.pi - 1e-3))
        q[rng.random(n) < 0.5] *= -1.0
    elif kind == "uneven":
        times = np.cumsum(np.where(np.arange(n) % 2 == 0, 0.3, 9.0))
        q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(n, 3)) * 0.5))
    else:  # tiny turns
        q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(n, 3)) * 1e-7))
    q[rng.random(n) < 0.3] *= -1.0  # keys stored with either sign
    return times, q


def _curves(kind, seed):
    times, q = _keys(kind, seed)
    out = [SphericalCatmullRom(times, q), Squad(times, q),
           CumulativeNURBS(Q.make_continuous(q), 3, averaged_knots(times, 3)),
           CumulativeNURBS(Q.make_continuous(q), 2, averaged_knots(times, 2),
                           weights=np.random.default_rng(seed).uniform(0.5, 2.0, times.size))]
    if kind != "half_turns":  # the C2 solve is ambiguous for keys half a turn apart (it says so)
        out.append(InterpolatingBSpline(times, q))
    return out


def _finite_difference_speed(curve, t, h):
    """Angle between the values at t - h and t + h over 2 h: the angular speed to O(h^2)."""
    return Q.angle_between(curve(t - h), curve(t + h)) / (2.0 * h)


@pytest.mark.parametrize("kind", ["chain", "holds", "near_holds", "half_turns", "uneven", "tiny"])
@pytest.mark.parametrize("seed", range(4))
def test_speed_is_the_angle_turned_per_time(kind, seed):
    for curve in _curves(kind, seed):
        a, b = curve.domain
        breaks = curve.breakpoints
        t = np.linspace(a, b, 501)[1:-1]
        # central differences within one segment (the speed is smooth there)
        h = 1e-4 * np.diff(breaks).min()
        t = t[np.abs(t[:, None] - breaks[None, :]).min(axis=1) > 2 * h]
        got = curve.speed(t)
        truth = _finite_difference_speed(curve, t, h)
        scale = max(float(truth.max()), 1e-300)
        assert np.abs(got - truth).max() <= 1e-6 * scale + 1e-9 * h * scale, type(curve).__name__


@pytest.mark.parametrize("kind", ["chain", "holds", "near_holds", "half_turns", "uneven", "tiny"])
@pytest.mark.parametrize("seed", range(4))
def test_speed_equals_the_jets_angular_velocity(kind, seed):
    for curve in _curves(kind, seed):
        a, b = curve.domain
        t = np.concatenate([np.linspace(a, b, 777), curve.breakpoints])
        got = curve.speed(t)
        jets = np.linalg.norm(curve.angular_velocity(t, side="right"), axis=-1)
        assert got.shape == t.shape
        assert np.abs(got - jets).max() <= 1e-13 * max(float(jets.max()), 1e-300) + 1e-300, type(curve).__name__
        assert type(curve).speed is not RotationCurve.speed  # the one-pass path was taken


def test_speed_keeps_the_shape_of_t():
    times, q = _keys("chain", 1)
    for curve in _curves("chain", 1):
        mid = 0.5 * (times[0] + times[-1])
        assert np.shape(curve.speed(mid)) == ()
        grid = np.linspace(*curve.domain, 12).reshape(3, 4)
        np.testing.assert_array_equal(curve.speed(grid), curve.speed(grid.ravel()).reshape(3, 4))
        assert curve.speed(np.zeros(0) + mid).shape == (0,)
