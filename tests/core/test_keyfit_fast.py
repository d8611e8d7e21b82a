"""The fast paths of the sparse key fit against the straightforward computations: the
Euler error by angle addition, the float32 room, the two-ended greedy, and the
reported max_error against an independent dense measurement of the float32 F-curve."""

from __future__ import annotations

import numpy as np
import pytest

from addon.core import keyfit
from addon.core.keyfit import (
    DEFAULT_ROTATION_TOL,
    EULER_ORDERS,
    check_grid,
    distance_error,
    euler_angle_error,
    fit_keys,
    linear_distance_error,
    quaternion_angle_error,
)
from addon.core.quaternion import from_axis_angle

RNG = np.random.default_rng(15)


def circle(radius=5.0, period=97.0):
    w = 2 * np.pi / period

    def value(t):
        return np.stack([radius * np.cos(w * t), radius * np.sin(w * t), 0.01 * t], -1)

    def slope(t):
        return np.stack([-radius * w * np.sin(w * t), radius * w * np.cos(w * t), np.full_like(t, 0.01)], -1)

    return value, slope


def tumble(order="XYZ"):
    """Euler angles (radians) of a smooth tumble, with exact slopes."""
    w = np.array([0.013, 0.021, 0.008])
    amp = np.array([2.0, 0.9, 3.0])

    def value(t):
        return amp * np.sin(w * t[:, None] + np.array([0.1, 0.5, 0.9])) + 0.002 * t[:, None]

    def slope(t):
        return amp * w * np.cos(w * t[:, None] + np.array([0.1, 0.5, 0.9])) + 0.002

    return value, slope


def spin():
    """Quaternions of a turn about a slowly wandering axis, with exact slopes."""
    def parts(t):
        axis = np.stack([np.cos(0.01 * t), np.sin(0.01 * t), np.full_like(t, 0.5)], -1)
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        return axis, 0.03 * t

    def value(t):
        axis, ang = parts(t)
        return from_axis_angle(axis, ang)

    def slope(t, h=1e-4):
        return (value(t + h) - value(t - h)) / (2 * h)

    return value, slope


# ----------------------------------------------------------------- the Euler error by angle addition
@pytest.mark.parametrize("order", EULER_ORDERS)
def test_euler_quaternions_near_the_exact_equal_the_direct_ones(order):
    e = RNG.uniform(-40, 40, (3, 4000))
    scale = np.repeat([1e-12, 1e-7, 1e-5, 1e-4, 1.9e-3, 2.1e-3, 0.3, 4.0], 500)  # both sides of _SMALL_HALF
    f = e + RNG.normal(size=e.shape) * scale
    err = euler_angle_error(order)
    ref = err.reference(e)
    direct = keyfit._euler_quaternions_cm(f, order)
    assert np.allclose(keyfit._near_quaternions_cm(f, ref, order), direct, rtol=0, atol=2e-15)
    straight = keyfit._quaternion_angle_cm(direct, keyfit._euler_quaternions_cm(e, order))
    got = err.against(f, ref)
    assert np.allclose(got, straight, rtol=0, atol=2e-15)
    assert np.array_equal(err(f.T, e.T), got)
    # non-finite fitted angles give NaN as before
    f[0, 0], f[1, 1] = np.nan, np.inf
    with np.errstate(invalid="ignore"):
        assert np.isnan(err.against(f, ref)[:2]).all()


# ----------------------------------------------------------------- the float32 room
def _room_straight(exact, error):
    """The room as it was computed before (row-major, the error's own reference)."""
    step = keyfit._BLENDER_ULPS * float(np.finfo(np.float32).eps) * np.abs(exact).max(axis=1, keepdims=True)
    ref = error.reference(np.ascontiguousarray(exact.T))
    room = np.zeros(exact.shape[0])
    for pattern in (np.ones(exact.shape[1]), (-1.0) ** np.arange(exact.shape[1])):
        e = error.against(np.ascontiguousarray((exact + step * pattern).T), ref)
        room = np.maximum(room, np.where(np.isfinite(e), e, np.inf))
    return room


@pytest.mark.parametrize("kind", ["distance", "linear", "quaternion", "euler"])
def test_float32_room_equals_the_straightforward_one(kind):
    t = np.linspace(0, 500, 4001)
    if kind == "quaternion":
        exact, error = spin()[0](t), quaternion_angle_error
    elif kind == "euler":
        exact, error = tumble()[0](t) * 30.0, euler_angle_error("ZXY")  # many turns: large angles
    else:
        exact = circle(300.0)[0](t)
        error = distance_error if kind == "distance" else linear_distance_error(np.diag([2.0, 0.5, 1.0]))
    cm = np.ascontiguousarray(exact.T)
    got = keyfit._float32_room(cm, error, np.asarray(error.reference(cm)))
    want = _room_straight(exact, error)
    if kind == "euler":  # the fitted side by angle addition: equal to rounding
        assert np.allclose(got, want, rtol=1e-8, atol=1e-15)
    else:
        assert np.array_equal(got, want)


# ----------------------------------------------------------------- max_error against a dense measurement
def _bezier_at(p0, p1, p2, p3, t):
    """(x, y) Bezier segments (float) at x(u) = t, u found by bisection (x increasing)."""
    lo, hi = np.zeros_like(t), np.ones_like(t)

    def at(u, k):
        v = 1.0 - u
        return v**3 * p0[k] + 3 * v * v * u * p1[k] + 3 * v * u * u * p2[k] + u**3 * p3[k]

    for _ in range(64):
        mid = 0.5 * (lo + hi)
        right = at(mid, 0) < t
        lo, hi = np.where(right, mid, lo), np.where(right, hi, mid)
    u = 0.5 * (lo + hi)
    return at(u, 1)


def dense_max_error(fk, value_fn, error_fn, t0, t1, spf=8):
    """The largest error of the float32 F-curve of ``fk`` (keys and handles rounded as
    Blender stores them, evaluated exactly) on the check grid, per sample."""
    f32 = lambda a: np.asarray(a, dtype=np.float32).astype(float)  # noqa: E731
    grid = np.union1d(check_grid(t0, t1, spf), fk.times)
    seg = np.clip(np.searchsorted(fk.times, grid, side="right") - 1, 0, len(fk) - 2)
    fitted = np.empty((grid.size, fk.channels))
    left, right = fk.handles()
    co = fk.co()
    for c in range(fk.channels):
        p0, p1 = f32(co[seg, c].T), f32(right[seg, c].T)
        p2, p3 = f32(left[seg + 1, c].T), f32(co[seg + 1, c].T)
        fitted[:, c] = _bezier_at(p0, p1, p2, p3, grid)
    # a sample on a key belongs to both segments: measure it on the one before too
    err = np.asarray(error_fn(fitted, value_fn(grid)))
    on_key = np.isin(grid, fk.times[1:-1])
    prev = seg[on_key] - 1
    g = grid[on_key]
    before = np.empty((g.size, fk.channels))
    for c in range(fk.channels):
        before[:, c] = _bezier_at(f32(co[prev, c].T), f32(right[prev, c].T), f32(left[prev + 1, c].T),
                                  f32(co[prev + 1, c].T), g)
    return max(float(err.max()), float(np.asarray(error_fn(before, value_fn(g))).max(initial=0.0)))


@pytest.mark.parametrize("case", ["location", "far location", "quaternion", "euler"])
def test_max_error_is_the_dense_max_on_the_check_grid(case):
    t0, t1 = 0.0, 600.0
    if case == "location":
        (v, s), err, tol = circle(5.0, 97.0), distance_error, 1e-4
    elif case == "far location":
        (v, s), err, tol = circle(40.0, 300.0), distance_error, 1e-4
        t0, t1 = 9000.0, 9600.0  # float32 frames 1/1024 apart: the handle times round
    elif case == "quaternion":
        (v, s), err, tol = spin(), quaternion_angle_error, DEFAULT_ROTATION_TOL
    else:
        (v, s), err, tol = tumble(), euler_angle_error("XYZ"), DEFAULT_ROTATION_TOL
    fk = fit_keys(t0, t1, v, s, tol, error_fn=err)
    assert len(fk) > 5
    dense = dense_max_error(fk, v, err, t0, t1)
    # the fit solves x(u) = t to second order in the float32 rounding of the handle times: exact to
    # rounding where they round to nothing, close where they round by a part of the spacing (1-frame
    # segments near frame 9600 round by 1/2048 of it)
    assert fk.max_error == pytest.approx(dense, rel=1e-3 if case == "far location" else 1e-9, abs=1e-13)
    assert fk.max_error <= fk.worst_case
    # far out the float32 room (values near 95) leaves less than tol: the fit says so
    assert fk.within_tolerance == (case != "far location")


# ----------------------------------------------------------------- the two-ended greedy
def _forward_only(monkeypatch):
    real = keyfit._greedy
    monkeypatch.setattr(keyfit, "_greedy", lambda *args: real(*args[:-1], False))


@pytest.mark.parametrize("case", ["circle", "tumble", "spin", "fast circle"])
def test_both_ends_give_as_few_keys_as_the_greedy_forward(case, monkeypatch):
    t0, t1 = 0.0, 2000.0
    err, tol = None, 1e-4
    if case == "circle":
        v, s = circle(5.0, 97.0)
    elif case == "fast circle":
        v, s = circle(30.0, 40.0)  # keys every few frames
    elif case == "tumble":
        (v, s), err, tol = tumble(), euler_angle_error("YXZ"), DEFAULT_ROTATION_TOL
    else:
        (v, s), err, tol = spin(), quaternion_angle_error, DEFAULT_ROTATION_TOL
    both = fit_keys(t0, t1, v, s, tol, error_fn=err)
    _forward_only(monkeypatch)
    forward = fit_keys(t0, t1, v, s, tol, error_fn=err)
    assert both.within_tolerance and forward.within_tolerance
    assert len(both) <= len(forward)
    assert np.array_equal(both.times, np.round(both.times))


@pytest.mark.parametrize("failing", ["first join", "both joins"])
def test_failed_joins_fall_back(failing, monkeypatch):
    """Where a join fails its check, the other join, else the greedy forward between
    them, still meets tol (forced here: the joins are reported failing)."""
    real = keyfit._bad_joins
    calls = []

    def bad(prob, ia, ib, tol, min_spacing, eps):
        calls.append(ia.size)
        out = real(prob, ia, ib, tol, min_spacing, eps)
        return np.ones_like(out) if failing == "both joins" or len(calls) % 2 == 1 else out

    monkeypatch.setattr(keyfit, "_bad_joins", bad)
    v, s = circle(5.0, 97.0)
    fk = fit_keys(0.0, 3000.0, v, s, 1e-4)
    assert calls and fk.within_tolerance
    assert np.array_equal(fk.times, np.round(fk.times)) and np.all(np.diff(fk.times) >= 1)
    monkeypatch.setattr(keyfit, "_bad_joins", real)
    plain = fit_keys(0.0, 3000.0, v, s, 1e-4)
    assert len(plain) <= len(fk) <= len(plain) + 3 * len(calls)


# ----------------------------------------------------------------- a chain of segments measured once per sample
def _problem(monkeypatch, *args, **kwargs):
    """The full-grid problem of a fit (captured), and the fit."""
    seen = {}
    real = keyfit._solve

    def solve(prob, sub, *rest):
        seen["prob"] = prob
        return real(prob, sub, *rest)

    monkeypatch.setattr(keyfit, "_solve", solve)
    fk = fit_keys(*args, **kwargs)
    return seen["prob"], fk


@pytest.mark.parametrize("case", ["location", "euler", "no float32"])
def test_a_chain_of_segments_measures_as_each_segment_alone(case, monkeypatch):
    if case == "euler":
        (v, s), err, tol = tumble(), euler_angle_error("ZYX"), DEFAULT_ROTATION_TOL
    else:
        (v, s), err, tol = circle(5.0, 97.0), None, 1e-4
    prob, fk = _problem(monkeypatch, 0.0, 700.0, v, s, tol, error_fn=err, float32=case != "no float32",
                        candidates=np.arange(0.0, 700.5, 0.5))
    keys = np.searchsorted(prob.cand_t, fk.times)
    for ia, ib in [(keys[:-1], keys[1:]), (keys[3:9], keys[4:10]), (np.arange(0, 60), np.arange(1, 61))]:
        with_room, bare = prob.segment_errors_both(ia, ib)
        err_s, starts, idx = prob._sample_errors(ia, ib)  # each segment on its own samples
        assert np.array_equal(bare, np.maximum.reduceat(err_s, starts))
        assert np.array_equal(with_room, np.maximum.reduceat(err_s + prob.room[idx], starts))
        assert np.array_equal(prob.segment_errors(ia, ib, room=False), bare)
        assert np.array_equal(prob.segment_errors(ia, ib), with_room)
    assert fk.max_error == prob.segment_errors_both(keys[:-1], keys[1:])[1].max()


# ----------------------------------------------------------------- the check grid of whole-frame keys
def _check_samples_general(t0, t1, spf, cand, step):
    """The check grid, candidate indices and search mask the general way (a union)."""
    uniform = check_grid(t0, t1, spf)
    eps = 1e-9 * max(1.0, abs(t0), abs(t1))
    near = np.clip(np.searchsorted(cand, uniform), 1, cand.size - 1)
    dist = np.minimum(np.abs(uniform - cand[near - 1]), np.abs(cand[near] - uniform))
    kept_at = np.flatnonzero(dist > eps)
    grid = np.union1d(cand, uniform[kept_at])
    cand_grid = np.searchsorted(grid, cand)
    search = np.zeros(grid.size, bool)
    search[np.searchsorted(grid, uniform[kept_at][kept_at % step == 0])] = True
    search[cand_grid] = True
    return grid, cand_grid, search


@pytest.mark.parametrize("t0, t1", [(0.0, 1.0), (1.0, 250.0), (-37.0, 411.0), (9000.0, 10000.0), (1e6, 1e6 + 300.0)])
@pytest.mark.parametrize("spf", [1, 2, 3, 5, 8, 13])
def test_whole_frame_check_grid_is_the_union(t0, t1, spf):
    cand = np.arange(t0, t1 + 1.0)
    step = max(1, spf // keyfit._SEARCH_SPF)
    got = keyfit._check_samples(t0, t1, spf, cand, step)
    want = _check_samples_general(t0, t1, spf, cand, step)
    for a, b in zip(got, want):
        assert np.array_equal(a, b)
    # off-frame ends and extra candidates take the general way, as before
    for t0b, t1b, extra in [(t0 + 0.25, t1, []), (t0, t1 - 0.5, []), (t0, t1, [t0 + 0.5])]:
        c = np.unique(np.concatenate([[t0b, t1b], np.arange(np.ceil(t0b), np.floor(t1b) + 1.0), extra]))
        for a, b in zip(keyfit._check_samples(t0b, t1b, spf, c, step), _check_samples_general(t0b, t1b, spf, c, step)):
            assert np.array_equal(a, b)
