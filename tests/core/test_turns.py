"""core.turns: whole extra turns on top of a rotation curve through keys. Oracles:
coaxial keys, where every method is the scalar interpolation of the keyed angles
(scipy's CubicSpline for the natural C2 spline), and slerp by hand."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from addon.core.rotation_methods import rotation_curve
from addon.core.turns import WithTurns, extra_turns


def z_keys(deg):
    a = np.radians(np.asarray(deg, dtype=float))
    q = np.zeros((a.size, 4))
    q[:, 0], q[:, 3] = np.cos(a / 2), np.sin(a / 2)
    return q


def z_angle_continuous(q):
    a = 2 * np.arctan2(q[:, 3], q[:, 0])
    return np.unwrap(a)


def with_turns(method, times, deg):
    q = z_keys(deg)
    base = rotation_curve(method, times, q)
    t = np.linspace(0, 1, 65)
    samples = times[:-1, None] + t * np.diff(times)[:, None]
    # the played-back segment: the keyed angles linearly in between
    play = z_keys(np.interp(samples.ravel(), times, deg)).reshape(samples.shape + (4,))
    k, axes = extra_turns(base(samples.ravel()).reshape(samples.shape + (4,)), play)
    return WithTurns(base, times, k, axes, lambda tt, qq: rotation_curve(method, tt, qq)), k


def test_extra_turns_count_the_keyed_spins():
    times = np.array([0.0, 10, 20, 30])
    _, k = with_turns("slerp", times, [0, 190, 380, 570])
    assert list(k) == [1, 1, 1]
    _, k = with_turns("slerp", np.array([0.0, 40]), [0, 720])
    assert list(k) == [2]
    _, k = with_turns("slerp", np.array([0.0, 40]), [0, -270])
    assert list(k) == [1]  # 90 the short way, one whole turn back the other way


def test_slerp_with_turns_is_linear_in_the_keyed_angle():
    times = np.array([0.0, 10, 20, 30])
    deg = [0, 190, 380, 570]
    curve, _ = with_turns("slerp", times, deg)
    t = np.linspace(0, 30, 301)
    np.testing.assert_allclose(np.degrees(z_angle_continuous(curve(t))), np.interp(t, times, deg), atol=1e-9)


def test_c2_with_turns_is_the_natural_cubic_spline_of_the_angles():
    times = np.array([0.0, 7, 20, 26, 40])
    deg = np.array([0, 300, 700, 720, 1500])
    curve, _ = with_turns("c2", times, deg)
    t = np.linspace(0, 40, 401)
    want = CubicSpline(times, deg, bc_type="natural")(t)
    np.testing.assert_allclose(np.degrees(z_angle_continuous(curve(t))), want, atol=1e-6)
    # angular velocity is exact (jets): against the spline's derivative
    w = curve.angular_velocity(t)
    np.testing.assert_allclose(np.degrees(w[:, 2]), CubicSpline(times, deg, bc_type="natural")(t, 1), atol=1e-5)
    assert abs(np.degrees(curve.total_angle()) - np.abs(np.diff(CubicSpline(times, deg, bc_type="natural")(
        np.linspace(0, 40, 40001)))).sum()) < 1e-3


@pytest.mark.parametrize("method", ["catmull_rom", "squad", "c2", "slerp"])
def test_keys_are_kept_and_quaternions_stay_continuous(method):
    times = np.array([0.0, 10, 20, 30])
    curve, _ = with_turns(method, times, [0, 190, 380, 570])
    q = curve(times)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", q, z_keys([0, 190, 380, 570]))), 1.0, atol=1e-12)
    dense = curve(np.linspace(0, 30, 3001))
    assert np.einsum("ij,ij->i", dense[:-1], dense[1:]).min() > 0.99  # no sign flips between samples
