"""Speed profiles: closed forms, scipy oracles (PCHIP, its antiderivative, quad), path mapping."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, quad
from scipy.interpolate import PchipInterpolator

from addon.core import CatmullRom, PiecewiseBezier
from addon.core.speed_profiles import (
    ConstantSpeed,
    EaseInOut,
    KeyedSpeed,
    parameters_at_times,
    path_distance,
)

RNG = np.random.default_rng(20261216)


def central(f, t, h=1e-6):
    return (f(t + h) - f(t - h)) / (2 * h)


# ------------------------------------------------------------------ constant speed
def test_constant_speed_combinations():
    t = np.array([-1.0, 0.0, 0.5, 2.0, 3.0, 9.0])
    open_ended = ConstantSpeed(2.0)
    assert open_ended.duration == np.inf and open_ended.length == np.inf
    assert np.array_equal(open_ended.distance(t), [0, 0, 1, 4, 6, 18])
    by_duration = ConstantSpeed(length=6.0, duration=3.0)
    assert by_duration.speed_value == 2.0
    assert np.array_equal(by_duration.distance(t), [0, 0, 1, 4, 6, 6])  # rests at the end
    assert np.array_equal(by_duration.speed(t), [0, 2, 2, 2, 2, 0])
    assert ConstantSpeed(2.0, length=6.0).duration == 3.0
    assert ConstantSpeed(2.0, duration=3.0).length == 6.0
    assert ConstantSpeed(2.0, 3.0, 6.0).length == 6.0
    late = ConstantSpeed(length=6.0, duration=3.0, start=10.0)
    assert np.array_equal(late.distance([9.0, 11.0, 13.0, 14.0]), [0, 2, 6, 6]) and late.end == 13.0


def test_constant_speed_bad_input():
    with pytest.raises(ValueError, match="two of"):
        ConstantSpeed(duration=3.0)
    with pytest.raises(ValueError, match="two of"):
        ConstantSpeed()
    with pytest.raises(ValueError, match="is not length"):
        ConstantSpeed(2.0, 3.0, 7.0)
    for bad in (0.0, -1.0, np.nan, np.inf, "fast"):
        with pytest.raises(ValueError, match="speed"):
            ConstantSpeed(bad)
    with pytest.raises(ValueError, match="time"):
        ConstantSpeed(1.0).distance([0.0, np.nan])


# ------------------------------------------------------------------ ease in / out
@pytest.mark.parametrize("ramp", ["sine", "quintic", "linear"])
@pytest.mark.parametrize("phases", [(1.0, 2.0), (0.0, 1.5), (2.0, 0.0), (2.5, 2.5), (0.0, 0.0)])
def test_ease_in_out_motion(ramp, phases):
    L, T = 10.0, 5.0
    ti, to = phases
    prof = EaseInOut(L, T, ti, to, ramp=ramp)
    t = np.linspace(0.0, T, 5001)
    d = prof.distance(t)
    assert d[0] == 0.0 and d[-1] == pytest.approx(L, rel=1e-14)
    assert (np.diff(d) >= -1e-12).all()  # never goes back
    # speed is the derivative of distance, acceleration the derivative of speed
    inner = t[(t > 1e-3) & (t < T - 1e-3)]
    assert np.abs(central(prof.distance, inner) - prof.speed(inner)).max() <= 1e-6 * prof.cruise_speed
    if ramp != "linear":
        fd = central(prof.speed, inner)
        assert np.abs(fd - prof.acceleration(inner)).max() <= 1e-5 * prof.cruise_speed
    # speed continuous, from rest to rest (when easing), cruise as stated
    v = prof.speed(t)
    assert np.abs(np.diff(v)).max() <= 1e-2 * prof.cruise_speed
    assert v[0] == pytest.approx(0.0 if ti > 0 else prof.cruise_speed, abs=1e-12)
    assert v[-1] == pytest.approx(0.0 if to > 0 else prof.cruise_speed, abs=1e-12)
    assert prof.cruise_speed == pytest.approx(L / (T - (ti + to) / 2))
    # the distance is the integral of the speed (scipy quad, split at the phase ends)
    cuts = sorted({0.0, ti, T - to, T})
    total = sum(quad(prof.speed, a, b, epsabs=0, epsrel=1e-13)[0] for a, b in zip(cuts[:-1], cuts[1:]) if b > a)
    assert total == pytest.approx(L, rel=1e-12)


def test_ease_in_out_jerk_is_what_the_ramp_needs():
    L, T, ti = 10.0, 5.0, 1.0
    t = np.linspace(0, ti, 20001)[1:-1]
    for ramp, peak_jerk in (("sine", np.pi**2 / 2), ("quintic", 5.7735)):
        prof = EaseInOut(L, T, ti, ramp=ramp)
        v = prof.cruise_speed
        acc = prof.acceleration(t)
        assert abs(prof.acceleration(0.0)) <= 1e-12 and abs(prof.acceleration(ti)) <= 1e-12  # no jump in acceleration
        jerk = np.gradient(acc, t)
        assert np.abs(jerk).max() == pytest.approx(peak_jerk * v / ti**2, rel=2e-3)


def test_ease_in_out_bad_input():
    with pytest.raises(ValueError, match="longer than the duration"):
        EaseInOut(10.0, 5.0, 3.0, 2.5)
    with pytest.raises(ValueError, match=">= 0"):
        EaseInOut(10.0, 5.0, -1.0)
    with pytest.raises(ValueError, match="ramp"):
        EaseInOut(10.0, 5.0, 1.0, ramp="cubic")
    with pytest.raises(ValueError, match="length"):
        EaseInOut(0.0, 5.0, 1.0)


# ------------------------------------------------------------------ keyed speed
def test_keyed_speed_matches_scipy_pchip_and_antiderivative():
    times = np.cumsum(RNG.uniform(0.3, 2.0, 9))
    speeds = RNG.uniform(0.0, 4.0, 9)
    speeds[3] = 0.0  # a stop in the middle
    prof = KeyedSpeed(times, speeds)
    ref = PchipInterpolator(times, speeds)
    t = np.linspace(times[0], times[-1], 4001)
    assert np.abs(prof.speed(t) - ref(t)).max() <= 1e-12 * speeds.max()
    dist = ref.antiderivative()
    assert np.abs(prof.distance(t) - (dist(t) - dist(times[0]))).max() <= 1e-12 * prof.length
    assert prof.start == times[0] and prof.duration == pytest.approx(times[-1] - times[0])
    assert prof.speed(t).min() >= 0.0  # monotone interpolation never undershoots
    assert np.abs(prof.acceleration(t[1:-1]) - ref.derivative()(t[1:-1])).max() <= 1e-10 * speeds.max()


def test_keyed_speed_never_negative_on_random_keys():
    for _ in range(20):
        n = int(RNG.integers(2, 12))
        times = np.cumsum(RNG.uniform(0.05, 3.0, n))
        speeds = RNG.uniform(0, 1, n) ** 4 * 10  # many near-zero keys next to large ones
        prof = KeyedSpeed(times, speeds)
        t = np.linspace(times[0], times[-1], 3000)
        assert prof.speed_curve(t).min() >= -1e-14 * speeds.max()
        assert (np.diff(prof.distance(t)) >= -1e-12).all()


def test_keyed_speed_linear_matches_trapezoid():
    times = np.array([0.0, 1.0, 2.5, 4.0])
    speeds = np.array([0.0, 3.0, 1.0, 2.0])
    prof = KeyedSpeed(times, speeds, interpolation="linear")
    t = np.linspace(0, 4, 801)
    # the trapezoid rule is exact on a piecewise-linear speed when the grid holds the keys
    ref = cumulative_trapezoid(np.interp(t, times, speeds), t, initial=0)
    assert np.abs(prof.distance(t) - ref).max() <= 1e-12 * prof.length
    assert prof.length == pytest.approx(np.sum(0.5 * (speeds[1:] + speeds[:-1]) * np.diff(times)), rel=1e-14)


def test_keyed_speed_from_curve_exact_and_checked():
    # a cubic speed curve, integrated exactly (against scipy quad)
    ctrl = np.array([[[1.0], [3.0], [0.5], [2.0]], [[2.0], [3.5], [0.2], [1.0]]])
    curve = PiecewiseBezier([0.0, 2.0, 3.0], ctrl, scalar=True)
    prof = KeyedSpeed.from_curve(curve)
    for t in (0.3, 1.7, 2.0, 2.9, 3.0):
        ref = quad(lambda u: float(curve(u)), 0, t, epsabs=0, epsrel=1e-13)[0]
        assert prof.distance(t) == pytest.approx(ref, rel=1e-13)
    # a Catmull-Rom through non-negative keys that overshoots below zero is rejected
    keys = np.array([4.0, 0.05, 0.0, 0.05, 4.0])
    overshoot = CatmullRom(keys, alpha=0.0)
    assert overshoot(np.linspace(*overshoot.domain, 2001)).min() < 0  # it really does dip
    with pytest.raises(ValueError, match="goes negative"):
        KeyedSpeed.from_curve(overshoot)
    with pytest.raises(ValueError, match="scalar"):
        KeyedSpeed.from_curve(CatmullRom(RNG.normal(size=(4, 2))))
    scaled = prof.scaled_to(10.0)
    assert scaled.length == pytest.approx(10.0, rel=1e-14)
    assert scaled.speed(1.0) == pytest.approx(prof.speed(1.0) * 10.0 / prof.length, rel=1e-14)


def test_keyed_speed_bad_input():
    with pytest.raises(ValueError, match=">= 0"):
        KeyedSpeed([0, 1, 2], [1.0, -0.5, 1.0])
    with pytest.raises(ValueError, match="increasing"):
        KeyedSpeed([0, 2, 1], [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="one per time"):
        KeyedSpeed([0, 1, 2], [1.0, 1.0])
    with pytest.raises(ValueError, match="at least 2"):
        KeyedSpeed([0.0], [1.0])
    with pytest.raises(ValueError, match="zero throughout"):
        KeyedSpeed([0, 1], [0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        KeyedSpeed([0, 1], [np.nan, 1.0])
    with pytest.raises(ValueError, match="interpolation"):
        KeyedSpeed([0, 1], [1.0, 1.0], interpolation="spline")


# ------------------------------------------------------------------ onto a path
def test_path_distance_rules():
    L = 10.0
    d = np.array([0.0, 2.0, 7.0])
    assert np.array_equal(path_distance(d, L, offset=3.0), [3.0, 5.0, 10.0])
    assert np.array_equal(path_distance(d, L, reverse=True), [10.0, 8.0, 3.0])
    assert np.array_equal(path_distance(d, L, offset=1.0, reverse=True), [9.0, 7.0, 2.0])
    assert np.allclose(path_distance([0.0, 12.0, 25.0], L, offset=1.0, cyclic=True), [1.0, 3.0, 6.0])
    assert np.allclose(path_distance([0.0, 12.0], L, reverse=True, cyclic=True), [0.0, 8.0])
    with pytest.raises(ValueError, match="past the end"):
        path_distance([0.0, 12.0], L)
    with pytest.raises(ValueError, match="past the start"):
        path_distance([0.0, 12.0], L, reverse=True)
    assert np.array_equal(path_distance([0.0, 12.0], L, clamp=True), [0.0, 10.0])
    assert path_distance(L * (1 + 1e-14), L) == L  # rounding-level excess is clamped
    with pytest.raises(ValueError, match="zero-length"):
        path_distance([0.0], 0.0)
    with pytest.raises(ValueError, match="distance"):
        path_distance([np.nan], L)


def test_constant_speed_along_a_path_and_looping():
    path = CatmullRom(RNG.normal(size=(8, 3)), alpha=0.5, cyclic=True)
    table = path.arclength()
    L = table.length
    frames = np.arange(0, 121, dtype=float)
    prof = ConstantSpeed(length=2.5 * L, duration=120.0)  # two and a half laps
    t = parameters_at_times(table, prof, frames, offset=0.3 * L)
    s = table.s(t)
    steps = np.mod(np.diff(s), L)
    assert np.allclose(steps, 2.5 * L / 120, rtol=1e-9)
    assert s[0] == pytest.approx(0.3 * L, rel=1e-12)
    # backwards round the loop
    back = parameters_at_times(table, prof, frames, reverse=True)
    assert np.allclose(np.mod(-np.diff(table.s(back)), L), 2.5 * L / 120, rtol=1e-9)
    # on an open path the same profile is an error unless clamped
    open_path = CatmullRom(RNG.normal(size=(8, 3)), alpha=0.5)
    with pytest.raises(ValueError, match="past the end"):
        parameters_at_times(open_path.arclength(), ConstantSpeed(1.0), [0.0, 1e6])
    held = parameters_at_times(open_path.arclength(), ConstantSpeed(1.0), [0.0, 1e6], clamp=True)
    assert held[-1] == open_path.domain[1]


def test_ease_along_path_reaches_the_end_exactly():
    path = CatmullRom(RNG.normal(size=(6, 3)), alpha=0.5)
    table = path.arclength()
    prof = EaseInOut(table.length, 48.0, 12.0, 6.0)
    t = parameters_at_times(table, prof, np.arange(49.0))
    assert t[0] == path.domain[0] and t[-1] == path.domain[1]
    assert np.allclose(table.s(t), prof.distance(np.arange(49.0)), atol=1e-10 * table.length)


@pytest.mark.parametrize("ramp", ["sine", "quintic", "linear"])
def test_ease_in_out_pickles_and_copies(ramp):
    # issue 16: a local lambda made EaseInOut unpicklable (multiprocessing)
    import copy
    import pickle

    prof = EaseInOut(10.0, 4.0, 1.0, 1.5, ramp=ramp)
    t = np.linspace(0.0, 4.0, 33)
    for other in (pickle.loads(pickle.dumps(prof)), copy.deepcopy(prof)):
        np.testing.assert_array_equal(other.distance(t), prof.distance(t))
        np.testing.assert_array_equal(other.speed(t), prof.speed(t))
