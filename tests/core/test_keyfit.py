"""Sparse key fitting against the truth: closed-form motions, scipy's Hermite spline,
scipy's rotations, numpy-quaternion, and a brute-force optimum."""

from __future__ import annotations

import numpy as np
import pytest
import quaternion as npq
from scipy.interpolate import CubicHermiteSpline
from scipy.spatial.transform import Rotation

from addon.core import Bezier
from addon.core.keyfit import (
    DEFAULT_ROTATION_TOL,
    EULER_ORDERS,
    FittedKeys,
    distance_error,
    euler_angle_error,
    euler_rates,
    fit_keys,
    linear_distance_error,
    quaternion_angle_error,
)

RNG = np.random.default_rng(7)


# ----------------------------------------------------------------- motions with exact slopes
def sine(amp=2.0, period=60.0):
    w = 2 * np.pi / period
    return (lambda t: amp * np.sin(w * t)[:, None]), (lambda t: amp * w * np.cos(w * t)[:, None])


def circle(radius=5.0, period=97.0):
    """Constant speed 2 pi radius / period per frame, in the xy plane, rising slowly in z."""
    w = 2 * np.pi / period

    def value(t):
        return np.stack([radius * np.cos(w * t), radius * np.sin(w * t), 0.01 * t], -1)

    def slope(t):
        return np.stack([-radius * w * np.sin(w * t), radius * w * np.cos(w * t), np.full_like(t, 0.01)], -1)

    return value, slope


def quintic(scale=1e-9):
    """f(t) = scale t^5: f - Hermite(a, b) = scale (t-a)^2 (t-b)^2 (t + 2(a+b)) exactly."""
    return (lambda t: scale * t[:, None] ** 5), (lambda t: 5 * scale * t[:, None] ** 4)


def quintic_segment_error(a, b, t, scale=1e-9):
    return np.abs(scale * (t - a) ** 2 * (t - b) ** 2 * (t + 2 * (a + b)))


def grid(t0, t1, spf):
    return np.linspace(t0, t1, int(round((t1 - t0) * spf)) + 1)


def hermite_max_error(fk: FittedKeys, value_fn, t0, t1, spf=8):
    """Max distance between scipy's Hermite through the keys and the exact motion."""
    t = grid(t0, t1, spf)
    spline = CubicHermiteSpline(fk.times, fk.values, fk.slopes)
    return float(np.linalg.norm(spline(t) - value_fn(t), axis=-1).max())


# ----------------------------------------------------------------- location
@pytest.mark.parametrize("tol", [1e-2, 1e-4, 1e-6])
def test_sine_within_tol_by_scipy(tol):
    v, s = sine()
    fk = fit_keys(0, 240, v, s, tol, float32=False)
    assert fk.within_tolerance and fk.max_error <= tol
    assert hermite_max_error(fk, v, 0, 240) <= tol * (1 + 1e-9)
    # between the check samples the error grows by no more than a little
    assert hermite_max_error(fk, v, 0, 240, spf=64) <= tol * 1.02
    assert np.all(fk.times == np.round(fk.times)), "keys sit at integer frames by default"


def test_circle_constant_speed_key_count_from_closed_form():
    # Hermite error of a circle arc over h frames: R (w h)^4 / 384 at the middle (radial)
    radius, period, tol = 5.0, 97.0, 1e-4
    v, s = circle(radius, period)
    fk = fit_keys(0, 1000, v, s, tol, float32=False)
    assert hermite_max_error(fk, v, 0, 1000) <= tol * (1 + 1e-9)
    w = 2 * np.pi / period
    h_star = (384 * tol / (radius * w**4)) ** 0.25  # the longest spacing within tol (ignoring z, linear)
    assert fk.max_error <= tol
    fewest_possible = int(np.ceil(1000 / h_star)) + 1
    uniform_integer = int(np.ceil(1000 / np.floor(h_star))) + 1
    # a key every floor(h_star) frames is the optimum here; blocks of keys are fitted side
    # by side, and where greedy paths never meet (a uniform motion) each block end may cost
    # one key: at most 2 % more than the optimum
    assert fewest_possible <= len(fk) <= 1.02 * uniform_integer
    assert np.diff(fk.times).max() <= h_star + 1e-9


def test_quintic_against_closed_form_error_and_optimum():
    v, s = quintic()
    t0, t1, tol = 0.0, 200.0, 1e-4
    fk = fit_keys(t0, t1, v, s, tol, float32=False)
    t = grid(t0, t1, 8)
    seg = np.clip(np.searchsorted(fk.times, t, side="right") - 1, 0, len(fk) - 2)
    err = quintic_segment_error(fk.times[seg], fk.times[seg + 1], t)
    assert err.max() <= tol * (1 + 1e-9)
    assert abs(err.max() - fk.max_error) <= 1e-9 * tol + 1e-15
    # the fewest keys: greedy furthest reach is optimal here (the error grows with b)
    keys, a = [t0], t0
    while a < t1:
        bs = np.arange(a + 1, t1 + 1)
        ok = [quintic_segment_error(a, b, grid(a, b, 8)).max() <= tol for b in bs]
        a = bs[np.flatnonzero(ok).max()]
        keys.append(a)
    assert len(fk) <= len(keys) + 1


def brute_force_fewest_keys(value_fn, slope_fn, t0, t1, tol, spf=8, float32=False):
    """Fewest integer keys by dynamic programming over all segments (Hermite in numpy)."""
    frames = np.arange(t0, t1 + 1, dtype=float)
    n = frames.size
    vals, slopes = value_fn(frames), slope_fn(frames)
    ok = np.zeros((n, n), bool)
    for i in range(n):
        for j in range(i + 1, n):
            spline = CubicHermiteSpline(frames[[i, j]], vals[[i, j]], slopes[[i, j]])
            t = grid(frames[i], frames[j], spf)
            ok[i, j] = np.linalg.norm(spline(t) - value_fn(t), axis=-1).max() <= tol
    best = np.full(n, n + 1)
    best[0] = 1
    for j in range(1, n):
        best[j] = (best[:j][ok[:j, j]] + 1).min(initial=n + 1)
    return int(best[-1])


def test_near_the_fewest_keys():
    v, s = circle(3.0, 40.0)
    tol = 1e-3
    fk = fit_keys(0, 80, v, s, tol, float32=False)
    fewest = brute_force_fewest_keys(v, s, 0, 80, tol)
    assert fewest <= len(fk) <= fewest + 1


def test_cubic_is_exact_with_two_keys():
    coef = RNG.normal(size=(4, 2))

    def v(t):
        return np.polynomial.polynomial.polyval(t, coef).T

    def s(t):
        return np.polynomial.polynomial.polyval(t, np.polynomial.polynomial.polyder(coef)).T

    fk = fit_keys(-3.5, 41.25, v, s, 1e-9, float32=False)
    assert len(fk) == 2 and list(fk.times) == [-3.5, 41.25]
    assert fk.max_error < 1e-9
    assert hermite_max_error(fk, v, -3.5, 41.25) < 1e-9


@pytest.mark.parametrize("make", [sine, circle])
def test_key_counts_fall_as_tol_grows(make):
    v, s = make()
    counts = [len(fit_keys(0, 500, v, s, tol)) for tol in (1e-5, 1e-4, 1e-3, 1e-2, 1e-1)]
    assert all(a >= b for a, b in zip(counts, counts[1:])), counts
    assert counts[0] > 2 * counts[-1], counts


def test_candidates():
    v, s = sine(1.0, 37.0)
    allowed = np.arange(0, 101, 5.0)
    fc = fit_keys(0, 100, v, s, 1e-2, candidates=allowed)
    assert set(fc.times) <= set(allowed)
    fk = fit_keys(0.3, 100.7, v, s, 1e-4, float32=False)
    assert fk.times[0] == 0.3 and fk.times[-1] == 100.7
    assert np.array_equal(fk.times[1:-1], np.round(fk.times[1:-1])), "keys sit on whole frames inside"
    assert hermite_max_error(fk, v, 0.3, 100.7) <= 1e-4 * 1.02


def test_unreachable_tolerance_is_reported():
    """Never more keys than frames: where whole-frame keys cannot follow, one key a frame
    (exact values and slopes) and the largest error between frames, measured here."""
    v, s = sine(1.0, 4.0)  # a period of 4 frames: integer keys cannot follow within 1e-6
    fk = fit_keys(0, 40, v, s, 1e-6)
    assert not fk.within_tolerance and fk.max_error > 1e-6
    assert np.array_equal(fk.times, np.arange(41.0))  # every frame, no more
    assert np.allclose(fk.values, v(fk.times)) and np.allclose(fk.slopes, s(fk.times))
    assert abs(hermite_max_error(fk, v, 0, 40) - fk.max_error) < 1e-3 * fk.max_error + 1e-7
    v, s = sine(1.0, 0.3)  # faster than any key spacing can follow
    fk = fit_keys(0, 10, v, s, 1e-6)
    assert not fk.within_tolerance and fk.max_error > 1e-6 and len(fk) == 11


def test_a_fast_wiggle_gets_a_key_a_frame_only_there():
    # slow sine with a fast wiggle in frames 40..44: keys on every frame go there only
    def v(t):
        return (np.sin(t / 20) + 0.05 * np.exp(-((t - 42) / 1.2) ** 2))[:, None]

    def s(t):
        return (np.cos(t / 20) / 20 - 0.05 * np.exp(-((t - 42) / 1.2) ** 2) * 2 * (t - 42) / 1.44)[:, None]

    tol = 1e-5
    fk = fit_keys(0, 100, v, s, tol, float32=False)
    assert not fk.within_tolerance and len(fk) <= 101
    assert np.array_equal(fk.times, np.round(fk.times))
    gaps = np.diff(fk.times)
    assert (gaps[(fk.times[:-1] > 38) & (fk.times[:-1] < 46)] == 1).any()
    assert gaps.max() > 3  # sparse away from the wiggle


def test_float32_model_matches_independent_bezier():
    """Round keys and handles to float32 as an F-curve stores them; the 2-D Bezier
    (frame, value) through them, evaluated by addon.core.Bezier, stays within tol."""
    v, s = circle(50.0, 300.0)
    t0, t1, tol = 9000.0, 10000.0, 1e-4  # large frames: float32 frames are 1/1024 apart
    fk = fit_keys(t0, t1, v, s, tol)
    assert fk.stored_as_float32 and fk.max_error <= tol
    left, right = fk.handles()
    co = fk.co()
    f32 = lambda a: a.astype(np.float32).astype(float)  # noqa: E731
    worst = 0.0
    u = np.linspace(0, len(fk) - 1, (len(fk) - 1) * 400 + 1)
    for c in range(fk.channels):
        curve = Bezier(f32(co[:, c]), f32(left[:, c]), f32(right[:, c]))
        xy = curve(u)
        worst = max(worst, float(np.abs(xy[:, 1] - v(xy[:, 0])[:, c]).max()))
    assert worst <= tol * 1.02
    # without rounding the keys would look better than Blender will show them
    plain = fit_keys(t0, t1, v, s, tol, float32=False)
    assert plain.max_error <= tol


def test_handles_are_hermite_at_one_third():
    v, s = circle()
    fk = fit_keys(0, 200, v, s, 1e-3, float32=False)
    left, right = fk.handles()
    h = np.diff(fk.times)
    assert np.allclose(right[:-1, :, 0] - fk.times[:-1, None], h[:, None] / 3)
    assert np.allclose(fk.times[1:, None] - left[1:, :, 0], h[:, None] / 3)
    assert np.allclose(right[:, :, 1] - fk.values, (right[:, :, 0] - fk.times[:, None]) * fk.slopes)
    spline = CubicHermiteSpline(fk.times, fk.values, fk.slopes)
    u = np.linspace(0, len(fk) - 1, 2001)
    for c in range(3):
        xy = Bezier(fk.co()[:, c], left[:, c], right[:, c])(u)
        assert np.allclose(xy[:, 1], spline(xy[:, 0])[:, c], atol=1e-12)
    t = np.linspace(-5, 205, 999)
    assert np.allclose(fk(t), spline(np.clip(t, 0, 200)), atol=1e-12)


# ----------------------------------------------------------------- rotation
def test_quaternion_angle_error_against_scipy():
    a = RNG.normal(size=(500, 4)) * RNG.uniform(0.2, 3, (500, 1))
    tiny = Rotation.from_rotvec(RNG.normal(size=(500, 3)) * 1e-7)
    b_rot = Rotation.from_quat(a[:, [1, 2, 3, 0]]) * tiny
    b = b_rot.as_quat()[:, [3, 0, 1, 2]] * np.where(RNG.random((500, 1)) < 0.5, -1, 1)
    b[:250] = RNG.normal(size=(250, 4))  # half far apart, half 1e-7 rad apart, signs mixed
    ref = (Rotation.from_quat(a[:, [1, 2, 3, 0]]).inv() * Rotation.from_quat(b[:, [1, 2, 3, 0]])).magnitude()
    got = quaternion_angle_error(a, b)
    assert np.allclose(got[:250], ref[:250], atol=1e-12)
    assert np.allclose(got[250:], ref[250:], rtol=1e-6, atol=1e-15)


@pytest.mark.parametrize("order", EULER_ORDERS)
def test_euler_angle_error_against_scipy(order):
    e1, e2 = RNG.uniform(-7, 7, (2, 300, 3))
    seq = [("XYZ".index(ax)) for ax in order]
    r1 = Rotation.from_euler(order.lower(), e1[:, seq])
    r2 = Rotation.from_euler(order.lower(), e2[:, seq])
    ref = (r1.inv() * r2).magnitude()
    assert np.allclose(euler_angle_error(order)(e1, e2), ref, atol=1e-12)


def two_axis_rotation():
    """q(t) = qa(t) qb(t), turns about two fixed axes at varying rates (numpy-quaternion)."""
    na, nb = np.array([0.0, 0.0, 1.0]), np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
    alpha = lambda t: 0.02 * t + 0.4 * np.sin(t / 30)  # noqa: E731
    dalpha = lambda t: 0.02 + 0.4 / 30 * np.cos(t / 30)  # noqa: E731
    beta = lambda t: 1.2 * np.sin(t / 45)  # noqa: E731
    dbeta = lambda t: 1.2 / 45 * np.cos(t / 45)  # noqa: E731

    def axis_quat(n, ang):
        return npq.from_float_array(np.concatenate([np.cos(ang / 2)[:, None], np.sin(ang / 2)[:, None] * n], 1))

    def d_axis_quat(n, ang, dang):
        return npq.from_float_array(
            np.concatenate([-np.sin(ang / 2)[:, None], np.cos(ang / 2)[:, None] * n], 1) * (dang / 2)[:, None]
        )

    def value(t):
        return npq.as_float_array(axis_quat(na, alpha(t)) * axis_quat(nb, beta(t)))

    def slope(t):
        qa, qb = axis_quat(na, alpha(t)), axis_quat(nb, beta(t))
        dqa, dqb = d_axis_quat(na, alpha(t), dalpha(t)), d_axis_quat(nb, beta(t), dbeta(t))
        return npq.as_float_array(dqa * qb + qa * dqb)

    return value, slope


def test_quaternion_fit_within_tol_by_scipy():
    v, s = two_axis_rotation()
    tol = DEFAULT_ROTATION_TOL
    fk = fit_keys(0, 600, v, s, tol, error_fn=quaternion_angle_error)
    assert fk.within_tolerance and fk.values.shape[1] == 4
    t = grid(0, 600, 8)
    fitted = CubicHermiteSpline(fk.times, fk.values, fk.slopes)(t)
    r_fit = Rotation.from_quat(fitted[:, [1, 2, 3, 0]])  # scipy normalizes, as Blender does
    r_ref = Rotation.from_quat(v(t)[:, [1, 2, 3, 0]])
    assert (r_fit.inv() * r_ref).magnitude().max() <= tol * 1.001  # float32 rounding is in fk.max_error
    assert len(fk) < 600 / 10


@pytest.mark.parametrize("order", ["XYZ", "ZXY"])
def test_euler_fit_within_tol_by_scipy(order):
    def v(t):
        return np.stack([0.8 * np.sin(t / 25), 0.01 * t, 0.5 * np.cos(t / 40)], -1)

    def s(t):
        return np.stack([0.8 / 25 * np.cos(t / 25), np.full_like(t, 0.01), -0.5 / 40 * np.sin(t / 40)], -1)

    tol = DEFAULT_ROTATION_TOL
    fk = fit_keys(0, 500, v, s, tol, error_fn=euler_angle_error(order), float32=False)
    assert fk.within_tolerance
    t = grid(0, 500, 8)
    seq = [("XYZ".index(ax)) for ax in order]
    fitted = CubicHermiteSpline(fk.times, fk.values, fk.slopes)(t)
    r_fit = Rotation.from_euler(order.lower(), fitted[:, seq])
    r_ref = Rotation.from_euler(order.lower(), v(t)[:, seq])
    assert (r_fit.inv() * r_ref).magnitude().max() <= tol * (1 + 1e-6)
    # the angle error is looser than a per-channel distance of the same size
    strict = fit_keys(0, 500, v, s, tol, float32=False)
    assert len(fk) <= len(strict)


# ----------------------------------------------------------------- input
def test_default_error_is_euclidean_distance():
    a, b = RNG.normal(size=(2, 50, 3))
    assert np.allclose(distance_error(a, b), np.linalg.norm(a - b, axis=1))


def test_single_frame_range():
    v, s = sine()
    fk = fit_keys(12, 12, v, s, 1e-4)
    assert len(fk) == 1 and fk.max_error == 0.0
    left, right = fk.handles()
    assert left.shape == right.shape == (1, 1, 2)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"t0": 10, "t1": 0}, "reversed"),
        ({"tol": 0.0}, "tol must be a positive"),
        ({"tol": float("nan")}, "tol must be a positive"),
        ({"samples_per_frame": 0}, "samples_per_frame"),
        ({"samples_per_frame": 2.5}, "samples_per_frame"),
        ({"candidates": [5, 500]}, "candidates must lie"),
        ({"t1": float("inf")}, "finite"),
        ({"value_fn": lambda t: np.full((t.size, 2), np.nan)}, "NaN"),
        ({"value_fn": lambda t: np.zeros((3, 2))}, "value_fn must return"),
        ({"slope_fn": lambda t: np.zeros((t.size, 3))}, "channels"),
        ({"error_fn": lambda f, e: np.zeros(3)}, "error_fn must return one error per sample"),
    ],
)
def test_bad_input(kwargs, message):
    args = {"t0": 0, "t1": 50, "value_fn": lambda t: np.zeros((t.size, 2)),
            "slope_fn": lambda t: np.zeros((t.size, 2)), "tol": 1e-4}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        fit_keys(**args)


def test_bad_euler_order():
    with pytest.raises(ValueError, match="order must be one of"):
        euler_angle_error("XYX")


# ----------------------------------------------------------------- breaks, float32 room, Euler rates
def test_breaks_take_corners_exactly():
    """Constant speed along a polyline: corners at non-integer frames. With the corners
    as breaks (and left slopes) two keys per straight piece are exact."""
    pts = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 9.0], [-2.0, 9.0]])
    seg_len = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    corner_t = 0.37 + np.cumsum(seg_len) / 0.13  # 0.13 units per frame
    times = np.concatenate([[0.37], corner_t])
    dirs = np.diff(pts, axis=0) / seg_len[:, None] * 0.13

    def v(t):
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, 2)
        return pts[i] + dirs[i] * (t - times[i])[:, None]

    def s(t, side="right"):
        return dirs[np.clip(np.searchsorted(times, t, side=side) - 1, 0, 2)]

    fk = fit_keys(times[0], times[-1], v, s, 1e-6, breaks=times[1:-1], left_slope_fn=lambda t: s(t, "left"),
                  float32=False)
    assert np.allclose(fk.times, times) and fk.max_error < 1e-12
    assert np.allclose(fk.incoming_slopes[1:], dirs) and np.allclose(fk.slopes[:-1], dirs)
    left, right = fk.handles()
    assert np.allclose((fk.values[1:] - left[1:, :, 1]) / (fk.times[1:, None] - left[1:, :, 0]), dirs)
    without = fit_keys(times[0], times[-1], v, s, 1e-6, float32=False)
    assert not without.within_tolerance  # integer keys cannot turn a corner


def test_float32_margin():
    v, s = circle(5.0, 97.0)
    fk = fit_keys(0, 300, v, s, 1e-4)
    eps32 = float(np.finfo(np.float32).eps)
    assert 0 < fk.margin < 1e-5
    assert np.isclose(fk.margin, 3 * eps32 * 5.0 * np.sqrt(3), rtol=0.01)  # |z| stays below 5: x, y set the scale
    assert fk.max_error <= fk.worst_case <= 1e-4
    assert fk.worst_case <= fk.max_error + fk.margin
    # the room follows the size of the values: far from the origin it grows
    far = fit_keys(0, 300, lambda t: v(t) + 100.0, s, 1e-4)
    assert np.isclose(far.margin, 3 * eps32 * 105.0 * np.sqrt(3), rtol=0.01)
    assert len(far) > len(fk)
    assert fit_keys(0, 300, v, s, 1e-4, float32=False).margin == 0.0
    with pytest.raises(ValueError, match="float32 floor"):
        fit_keys(0, 300, v, s, 1e-6)


@pytest.mark.parametrize("order", EULER_ORDERS)
def test_euler_rates_against_closed_form(order):
    """Euler angles e(t) in closed form; omega from scipy's rotations (central difference
    of the rotation, 1e-6 frames); euler_rates must give back e'(t)."""
    t = np.linspace(0, 40, 23)

    def e(t):
        return np.stack([0.3 * np.sin(t / 5), 0.02 * t - 0.4, np.cos(0.07 * t)], -1)

    de = np.stack([0.3 / 5 * np.cos(t / 5), np.full_like(t, 0.02), -0.07 * np.sin(0.07 * t)], -1)
    seq = [("XYZ".index(ax)) for ax in order]
    h = 1e-6
    r_plus = Rotation.from_euler(order.lower(), e(t + h)[:, seq])
    r_minus = Rotation.from_euler(order.lower(), e(t - h)[:, seq])
    omega = (r_plus * r_minus.inv()).as_rotvec() / (2 * h)
    assert np.allclose(euler_rates(e(t), omega, order), de, atol=1e-8)


def test_tight_turns_next_to_breaks_stay_on_whole_frames():
    """A path with tight turns near its joints, taken with ease in/out: joints are breaks
    at non-integer frames; the other keys stay on whole frames at least a frame apart, never
    more than one a frame, and the fit says its largest error (measured here)."""
    from addon.core.arclength import ArcLengthCurve
    from addon.core.speed_profiles import EaseInOut

    pts = np.array([[0.0, 0, 0], [6, 1, 0.5], [9, 7, 1.5], [4, 12, 1], [-3, 10, 0], [-9, 14, 2], [-14, 6, 1]])
    d = np.gradient(pts, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    lengths = np.array([2.5, 1.0, 3.5, 1.2, 2.8, 0.8, 2.0])[:, None]
    alc = ArcLengthCurve(Bezier(pts, pts - lengths * d, pts + lengths * d))
    prof = EaseInOut(alc.length, 249, ease_in=40, start=1)
    joints = np.interp(alc.breakpoints[1:-1], prof.distance(np.linspace(1, 250, 20001)), np.linspace(1, 250, 20001))
    for _ in range(4):
        joints -= (prof.distance(joints) - alc.breakpoints[1:-1]) / prof.speed(joints)

    def v(t):
        return alc(prof.distance(t))

    def s(t):
        return alc.derivative(prof.distance(t), 1) * prof.speed(t)[:, None]

    fk = fit_keys(1, 250, v, s, 1e-4, breaks=joints)
    assert set(np.round(joints, 9)) <= set(np.round(fk.times, 9))
    off = fk.times[fk.times != np.round(fk.times)]
    assert set(np.round(off, 9)) <= set(np.round(joints, 9))  # only the joints leave whole frames
    assert len(fk) <= 250 + joints.size
    assert not fk.within_tolerance
    assert abs(hermite_max_error(fk, v, 1, 250) - fk.max_error) <= 0.02 * fk.max_error


# ----------------------------------------------------------------- what the faster search must not skip
def bump(value_fn, slope_fn, at, width, height, direction):
    """A Gaussian bump (``width`` frames, ``height`` high along ``direction``) added at frame ``at``."""
    direction = np.asarray(direction, dtype=float)

    def value(t):
        return value_fn(t) + height * np.exp(-0.5 * ((t - at) / width) ** 2)[:, None] * direction

    def slope(t):
        g = np.exp(-0.5 * ((t - at) / width) ** 2)
        return slope_fn(t) - height * (g * (t - at) / width**2)[:, None] * direction

    return value, slope


def test_an_error_peak_between_the_search_samples_is_measured():
    """Keys are chosen on a sub-grid of the check grid (whole and half frames); a bump
    0.05 frames wide at frame 100.375, a check sample only the full grid has, must still
    be measured: its segment fails, the fit says so (max_error = the bump, as scipy's
    Hermite through the keys measures it on the full grid) and keys sit on the frames
    around it."""
    v, s = bump(*circle(), at=100.375, width=0.05, height=5e-4, direction=[0.0, 0.0, 1.0])
    fk = fit_keys(0, 240, v, s, 1e-4, float32=False)
    assert not fk.within_tolerance
    truth = hermite_max_error(fk, v, 0, 240)
    assert truth > 4.9e-4  # the bump itself: the keys cannot follow it between frames
    assert abs(fk.max_error - truth) <= 1e-9
    assert {100.0, 101.0} <= set(fk.times)
    # elsewhere the keys stay as sparse as without the bump
    plain = fit_keys(0, 240, *circle(), 1e-4, float32=False)
    assert len(fk) <= len(plain) + 2


def test_linear_distance_error_is_the_mapped_distance():
    m = RNG.normal(size=(3, 3))
    a, b = RNG.normal(size=(2, 40, 3))
    assert np.allclose(linear_distance_error(m)(a, b), np.linalg.norm((a - b) @ m.T, axis=1), rtol=1e-12)


@pytest.mark.parametrize("order", EULER_ORDERS)
def test_euler_search_error_agrees_to_first_order(order):
    """The Euler error's cheaper form (used only to choose keys) against scipy's angle:
    relative difference of the order of the angle changes themselves."""
    e = RNG.uniform(-3, 3, (400, 3))
    d = RNG.normal(size=(400, 3)) * np.logspace(-6, -3, 400)[:, None]
    seq = [("XYZ".index(ax)) for ax in order]
    ref = (Rotation.from_euler(order.lower(), e[:, seq]).inv() * Rotation.from_euler(order.lower(), (e + d)[:, seq])
           ).magnitude()
    got = euler_angle_error(order).search(e + d, e)
    cos_mid = np.abs(np.cos(e[:, "XYZ".index(order[1])]))
    keep = cos_mid > 0.1  # away from gimbal lock
    assert np.all(np.abs(got[keep] / ref[keep] - 1) <= 20 * np.linalg.norm(d[keep], axis=1) / cos_mid[keep])
