"""Rotation curves: oracles (scipy, numpy-quaternion, splines), continuity at every joint,
keys, unit norm, antipodal keys, exact derivatives, constant angular speed, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import quaternion as npq
import splines.quaternion as sq
from scipy.spatial.transform import Rotation, RotationSpline
from scipy.spatial.transform import Slerp as ScipySlerp

from addon.core import NURBS, BSpline
from addon.core import quaternion as Q
from addon.core.cumulative import (
    CumulativeBezier,
    CumulativeBSpline,
    CumulativeCatmullRom,
    CumulativeHermite,
    CumulativeNURBS,
)
from addon.core.interpolating_rotation import InterpolatingBSpline
from addon.core.rotation_curves import ConstantAngularSpeed, Slerp, SphericalCatmullRom, Squad
from addon.core.rotation_methods import ROTATION_METHODS, rotation_curve

RNG = np.random.default_rng(7)


def _keys(n: int, step: float, seed: int = 0, flip: bool = True):
    """Non-uniform times and keys turning about ``step`` rad per key, random signs."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.3, 2.0, n))
    q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(n, 3)) * step / np.sqrt(3)))
    if flip:
        q = q * np.where(rng.uniform(size=(n, 1)) < 0.5, -1.0, 1.0)
    return t, q


T, QK = _keys(12, 0.8, seed=1)
INTERPOLATING = {
    "slerp": lambda t, q: Slerp(t, q),
    "squad": lambda t, q: Squad(t, q),
    "catmull_rom": lambda t, q: SphericalCatmullRom(t, q),
    "cumulative_catmull_rom": lambda t, q: CumulativeCatmullRom(t, q),
    "c2": lambda t, q: InterpolatingBSpline(t, q),
    "hermite": lambda t, q: CumulativeHermite(t, q, np.random.default_rng(3).normal(size=(len(t), 3))),
}
OTHERS = {
    "bspline": lambda t, q: CumulativeBSpline(q, 3, domain=(t[0], t[-1])),
    "bspline_clamped_5": lambda t, q: CumulativeBSpline(q, 5, clamped=True),
    "nurbs": lambda t, q: CumulativeNURBS(
        q, 3, np.concatenate([[0] * 4, np.sort(np.random.default_rng(4).uniform(0, 1, len(q) - 4)), [1] * 4]),
        weights=np.random.default_rng(5).uniform(0.3, 3.0, len(q))),
    "bezier": lambda t, q: CumulativeBezier(q[:10], 3, [0.0, 1.0, 2.5, 3.0]),
}
ALL = {**INTERPOLATING, **OTHERS}


def _angle(a, b) -> np.ndarray:
    return Q.angle_between(a, b)


def _inner(curve) -> np.ndarray:
    return curve.breakpoints[1:-1]


def _jumps(curve):
    """Exact one-sided jumps at every inner joint: orientation, angular velocity, acceleration."""
    k = _inner(curve)
    dq = _angle(curve(k, side="left"), curve(k)).max()
    dv = np.linalg.norm(curve.angular_velocity(k, side="left") - curve.angular_velocity(k), axis=-1).max()
    da = np.linalg.norm(curve.angular_acceleration(k, side="left") - curve.angular_acceleration(k), axis=-1).max()
    return dq, dv, da


def _integral(f, a: float, b: float, breaks: np.ndarray, panels: int = 64) -> float:
    """Composite 16-point Gauss-Legendre integral of f over [a, b], split at breaks."""
    edges = np.unique(np.concatenate([[a, b], breaks[(breaks > a) & (breaks < b)]]))
    x, w = np.polynomial.legendre.leggauss(16)
    sub = np.concatenate([np.linspace(lo, hi, panels + 1)[:-1] for lo, hi in zip(edges[:-1], edges[1:])] + [[b]])
    lo, width = sub[:-1, None], np.diff(sub)[:, None]
    nodes = lo + 0.5 * width * (x + 1)
    return float(np.sum(f(nodes) * 0.5 * width * w))


def _fd_jump(acc, k: np.ndarray, delta: float = 1e-6) -> float:
    """Acceleration jump seen by sampling just either side of each joint (any curve)."""
    return float(np.linalg.norm(acc(k + delta) - acc(k - delta), axis=-1).max())


# ------------------------------------------------------------------ oracles
def test_slerp_matches_scipy():
    tt = np.linspace(T[0], T[-1], 3001)
    ref = ScipySlerp(T, Rotation.from_quat(QK[:, [1, 2, 3, 0]]))(tt).as_quat()[:, [3, 0, 1, 2]]
    assert _angle(Slerp(T, QK)(tt), ref).max() < 1e-14


def test_squad_matches_numpy_quaternion_for_non_uniform_times():
    for seed, step in ((2, 0.3), (3, 1.0)):  # keys up to 104 degrees apart
        t, q = _keys(30, step, seed=seed)
        tt = np.concatenate([np.linspace(t[0], t[-1], 3001), t])  # numpy-quaternion takes absolute times too
        r = npq.as_quat_array(Q.make_continuous(q))  # it expects sign-continuous input
        ref = npq.as_float_array(npq.squad(r, t, tt))
        assert _angle(Squad(t, q)(tt), ref).max() < 1e-13
    # keys up to 144 degrees apart: numpy-quaternion's inner slerp flips to the other sign
    # mid-segment (a half-turn jump); ours keeps its sign and stays continuous
    t, q = _keys(30, 1.6, seed=4)
    tt = np.linspace(t[0], t[-1], 30001)
    ref = npq.as_float_array(npq.squad(npq.as_quat_array(Q.make_continuous(q)), t, tt))
    ours = Squad(t, q)(tt)
    assert _angle(ref[1:], ref[:-1]).max() > 3.0
    assert _angle(ours[1:], ours[:-1]).max() < 0.01
    t, q = _keys(2, 1.0)
    tt = np.linspace(t[0], t[-1], 50)
    assert _angle(Squad(t, q)(tt), Slerp(t, q)(tt)).max() < 1e-14  # two keys: squad is slerp


def test_spherical_catmull_rom_matches_splines_package_on_inner_segments():
    t, q = _keys(10, 0.9, seed=6)
    ref = sq.CatmullRom([sq.UnitQuaternion.from_unit_xyzw(x[[1, 2, 3, 0]]) for x in Q.make_continuous(q)], grid=t)
    tt = np.linspace(t[1], t[-2], 801)  # the end segments use a different natural end (see below)
    curve = SphericalCatmullRom(t, q)
    assert _angle(curve(tt), np.array([x.wxyz for x in ref.evaluate(tt)])).max() < 1e-13
    # splines' own angular velocity (the last de Casteljau level's log) is an approximation
    # on the sphere (off by 1e-3 here); the exact one is the derivative of its values
    h = 1e-5
    x = tt[1:-1:10]
    ends = [np.array([v.wxyz for v in ref.evaluate(x + d)]) for d in (-h, h)]
    ends = [e * np.sign(np.sum(e * curve(x), axis=-1, keepdims=True)) for e in ends]
    w_fd = 2 * Q.multiply((ends[1] - ends[0]) / (2 * h), Q.conjugate(curve(x)))[:, 1:]
    np.testing.assert_allclose(curve.angular_velocity(x), w_fd, atol=1e-8)
    # natural ends: zero angular acceleration at the first and last key (to first order in the
    # segment's turn); the splines package puts the second control halfway to the key instead
    accel = np.linalg.norm(curve.angular_acceleration(t[[0, -1]], side="right"), axis=-1)
    inner = np.linalg.norm(curve.angular_acceleration(t[1:-1]), axis=-1)
    assert accel.max() < 0.2 * inner.max()


def test_interpolating_c2_is_as_smooth_as_scipy_rotation_spline_and_close_on_dense_keys():
    t, q = _keys(15, 0.6, seed=8)
    ours = InterpolatingBSpline(t, q)
    sp = RotationSpline(t, Rotation.from_quat(q[:, [1, 2, 3, 0]]))
    k = t[1:-1]
    ours_fd = _fd_jump(ours.angular_acceleration, k)
    scipy_fd = _fd_jump(lambda x: sp(x, 2), k)
    squad_fd = _fd_jump(Squad(t, q).angular_acceleration, k)
    assert ours_fd < 1e-4 and scipy_fd < 1e-4 and squad_fd > 1e-1  # both C2, squad is not
    assert _jumps(ours)[2] < 1e-11  # exact one-sided: rounding level
    # keys sampled from one smooth motion, ever denser: the two C2 natural interpolants tend
    # to the same curve (their difference falls as h^2, faster than either's distance to the keys)
    diffs = []
    for n in (50, 100, 200):
        s = np.linspace(0, 1, n)
        qd = Q.from_rotation_vector(np.stack([2 * np.sin(6 * s), 1.5 * np.cos(4 * s), np.sin(9 * s)], axis=-1))
        ours = InterpolatingBSpline(100 * s, qd)
        sp = RotationSpline(100 * s, Rotation.from_quat(qd[:, [1, 2, 3, 0]]))
        tt = np.linspace(0, 100, 4001)
        diffs.append(_angle(ours(tt), sp(tt).as_quat()[:, [3, 0, 1, 2]]).max())
    assert diffs[-1] < 1e-4 and diffs[0] / diffs[1] > 3.5 and diffs[1] / diffs[2] > 3.5, diffs


def test_cumulative_basis_is_the_euclidean_nurbs_basis():
    """Btilde_i from the rotation curve equals the cumulative basis of the Euclidean NURBS
    (Bezier extraction, another code path) with identity control points."""
    curve = OTHERS["nurbs"](T, QK)
    n = curve.control_rotations.shape[0]
    tt = np.linspace(*curve.domain, 777)
    cum = np.tril(np.ones((n, n)))  # point k holds 1 in coordinates i <= k: coordinate i is Btilde_i
    euclid = NURBS(cum, 3, curve.knots, curve.weights)
    for order in (0, 1, 2):
        first, local = curve.basis(tt, order)
        dense = np.zeros(tt.shape + (n,))
        np.put_along_axis(dense, first[:, None] + np.arange(4), local, axis=1)
        expect = euclid.derivative(tt, order) if order else euclid(tt)
        got = np.cumsum(dense[:, ::-1], axis=1)[:, ::-1]
        np.testing.assert_allclose(got, expect, atol=1e-9 * max(1.0, np.abs(expect).max()))


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_cumulative_bspline_about_one_axis_is_the_euclidean_bspline_of_angles(degree):
    """Factors about one axis commute: the curve turns by the B-spline of the key angles."""
    angles = np.cumsum(RNG.uniform(-1.2, 1.2, 9))
    axis = np.array([0.3, -0.5, 0.8])
    q = Q.from_axis_angle(axis, angles)
    curve = CumulativeBSpline(q, degree, clamped=True)
    scalar = BSpline(angles, degree, clamped=True)
    tt = np.linspace(*curve.domain, 501)
    ref = Q.from_axis_angle(axis, scalar(tt))
    assert _angle(curve(tt), ref).max() < 1e-13
    w = curve.angular_velocity(tt)
    np.testing.assert_allclose(w, scalar.derivative(tt)[:, None] * axis / np.linalg.norm(axis), atol=1e-12)


def test_cumulative_curves_are_invariant_to_the_world_frame():
    r = Q.normalize(RNG.normal(size=4))
    for name, make in ALL.items():
        if name == "hermite":
            continue  # its angular velocities are given in the world frame
        a, b = make(T, QK), make(T, Q.multiply(r, QK))
        tt = np.linspace(*a.domain, 301)
        assert _angle(Q.multiply(r, a(tt)), b(tt)).max() < 1e-12, name


def test_hermite_hits_keys_with_the_given_angular_velocities():
    w = RNG.normal(size=(len(T), 3))
    for frame in ("world", "body"):
        c = CumulativeHermite(T, QK, w, frame=frame)
        assert _angle(c(T), QK).max() < 1e-13
        np.testing.assert_allclose(c.angular_velocity(T[:-1], frame=frame), w[:-1], atol=1e-12)
        np.testing.assert_allclose(c.angular_velocity(T[1:], frame=frame, side="left"), w[1:], atol=1e-12)


# --------------------------------------------------------------- properties
@pytest.mark.parametrize("name", list(ALL))
def test_unit_norm_and_exact_derivatives(name):
    curve = ALL[name](T, QK)
    a, b = curve.domain
    tt = RNG.uniform(a, b, 20000)
    assert np.abs(np.linalg.norm(curve(tt), axis=-1) - 1).max() < 1e-12
    # derivatives against a 5-point stencil away from the joints
    x = np.linspace(a, b, 397)[5:-5]
    x = x[np.min(np.abs(x[:, None] - curve.breakpoints[None]), axis=1) > 1e-3]
    h = 1e-4
    f = [curve(x + j * h) for j in (-2, -1, 0, 1, 2)]
    f = [v * np.sign(np.sum(v * f[2], axis=-1, keepdims=True)) for v in f]
    d1 = (f[0] - 8 * f[1] + 8 * f[3] - f[4]) / (12 * h)
    d2 = (-f[0] + 16 * f[1] - 30 * f[2] + 16 * f[3] - f[4]) / (12 * h * h)
    q, dq, ddq = curve.derivatives(x, 2)
    q, dq, ddq = (v * np.sign(np.sum(q * f[2], axis=-1, keepdims=True)) for v in (q, dq, ddq))
    assert np.abs(q - f[2]).max() < 1e-14
    scale = 1 + np.abs(ddq).max()
    assert np.abs(dq - d1).max() < 1e-8 * scale, np.abs(dq - d1).max()
    assert np.abs(ddq - d2).max() < 2e-5 * scale, np.abs(ddq - d2).max()
    # body and world frames describe the same motion
    wb = curve.angular_velocity(x, frame="body")
    np.testing.assert_allclose(Q.rotate(q, wb), curve.angular_velocity(x), atol=1e-11 * scale)
    np.testing.assert_allclose(curve.speed(x), np.linalg.norm(wb, axis=-1), atol=1e-11 * scale)


@pytest.mark.parametrize("name", list(INTERPOLATING))
def test_interpolating_methods_hit_their_keys(name):
    curve = INTERPOLATING[name](T, QK)
    assert _angle(curve(T), QK).max() < 1e-12
    assert _angle(curve(T[1:], side="left"), QK[1:]).max() < 1e-12


@pytest.mark.parametrize("name", list(ROTATION_METHODS))
def test_antipodal_keys_never_make_a_long_turn(name):
    canon = Q.make_continuous(QK)
    signs = np.where(np.arange(len(QK)) % 2 == 0, 1.0, -1.0)[:, None]  # every other key stored as -q
    a = rotation_curve(name, T, canon)
    b = rotation_curve(name, T, canon * signs)
    tt = np.linspace(T[0], T[-1], 2001)
    assert _angle(a(tt), b(tt)).max() < 1e-12  # signs of the input do not matter
    if name in ("slerp", "squad", "catmull_rom", "c2", "cumulative_catmull_rom"):
        turned = a.total_angle()
        shortest = _angle(canon[:-1], canon[1:]).sum()
        assert turned < 2.0 * shortest  # a long turn would add about 2 pi - 2 theta per key
    # a key repeated as -q: the curve stands still between the two
    q2 = np.concatenate([canon[:3], -canon[2:3], canon[3:]])
    t2 = np.concatenate([T[:3], [T[2] + 0.5], T[3:] + 0.5])
    if name in ("slerp",):
        assert rotation_curve(name, t2, q2).speed(np.linspace(t2[2], t2[3], 9)[:-1]).max() < 1e-12


def test_continuity_at_every_joint():
    """C0 everywhere; C1 for squad and Catmull-Rom; C2 for the cumulative B-spline and the
    interpolating curve, whose acceleration jumps are at rounding level (exact one-sided)
    and at the finite-difference floor, far below squad's."""
    table = {name: _jumps(make(T, QK)) for name, make in ALL.items()}
    for name, (dq, _dv, _da) in table.items():
        assert dq < 1e-13, (name, dq)
    for name in ("squad", "catmull_rom", "cumulative_catmull_rom", "hermite", "c2", "bspline", "nurbs",
                 "bspline_clamped_5"):
        assert table[name][1] < 1e-11, (name, table[name])
    for name in ("c2", "bspline", "nurbs", "bspline_clamped_5"):
        assert table[name][2] < 1e-10, (name, table[name])
    for name in ("squad", "catmull_rom", "cumulative_catmull_rom"):
        assert table[name][2] > 1e-2, (name, table[name])  # C1 only: the test can see a jump
    assert table["slerp"][1] > 1e-2 and table["bezier"][1] > 1e-2  # C0 only
    k = T[1:-1]
    fd = {name: _fd_jump(ALL[name](T, QK).angular_acceleration, k) for name in ("squad", "c2", "bspline")}
    fd["bspline"] = _fd_jump(ALL["bspline"](T, QK).angular_acceleration, _inner(ALL["bspline"](T, QK)))
    assert fd["c2"] < 1e-4 and fd["bspline"] < 1e-4 and fd["squad"] > 1e3 * fd["c2"]


def test_c2_has_natural_ends_and_converges_on_wide_keys():
    for seed, step in ((10, 0.4), (11, 1.5), (12, 2.2)):
        t, q = _keys(25, step, seed=seed)
        c = InterpolatingBSpline(t, q)
        assert c.key_error() < 1e-13
        assert np.linalg.norm(c.angular_acceleration(t[[0, -1]], side="left"), axis=-1).max() < 1e-10
    t, q = _keys(2, 1.0)
    c = InterpolatingBSpline(t, q)
    tt = np.linspace(t[0], t[1], 30)
    assert _angle(c(tt), Slerp(t, q)(tt)).max() < 1e-13  # two keys, natural ends: the geodesic


def _wide_keys(n: int, lo_deg: float, hi_deg: float, seed: int, h_lo: float, h_hi: float):
    """Keys turning lo..hi degrees about random axes between neighbours, at uneven times."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(h_lo, h_hi, n))
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = np.radians(rng.uniform(lo_deg, hi_deg, n))
    return t, Q.cumulative_product(Q.from_rotation_vector(axis * angle[:, None]))


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("spacing", [(0.3, 2.0), (0.05, 3.0)])
def test_c2_converges_on_keys_90_to_120_degrees_apart_at_uneven_times(seed, spacing):
    t, q = _wide_keys(20, 90, 120, seed, *spacing)
    assert _angle(q[1:], q[:-1]).min() > np.radians(89.9)
    c = InterpolatingBSpline(t, q)
    assert c.key_error() < 1e-12  # through every key
    assert _angle(c(t), q).max() < 1e-12
    ends = np.linalg.norm(c.angular_acceleration(t[[0, -1]], side="left"), axis=-1)
    assert ends.max() < 1e-9 * np.linalg.norm(c.angular_acceleration(t[1:-1]), axis=-1).max()  # natural ends
    k = t[1:-1]  # C2 at every key: the acceleration seen just either side agrees
    scale = np.linalg.norm(c.angular_acceleration(k), axis=-1).max()
    assert _fd_jump(c.angular_acceleration, k, 1e-7) < 1e-4 * scale


@pytest.mark.parametrize("seed", [5, 6])
def test_c2_on_wild_keys_hits_them_or_names_the_methods_that_work(seed):
    rng = np.random.default_rng(seed)  # random orientations at very uneven times, some near half turns apart
    t, q = np.cumsum(rng.uniform(0.01, 3, 200)), rng.normal(size=(200, 4))
    try:
        c = InterpolatingBSpline(t, q)
    except ValueError as err:  # within a bounded number of Newton passes
        assert "did not converge" in str(err) and "'catmull_rom'" in str(err) and "'squad'" in str(err)
    else:
        assert c.key_error() < 1e-12


# ----------------------------------------------------- constant angular speed
@pytest.mark.parametrize("name", ["slerp", "squad", "catmull_rom", "c2", "bspline"])
def test_constant_angular_speed(name):
    base = rotation_curve(name, T, QK)
    curve = ConstantAngularSpeed(base)
    assert curve.domain == base.domain
    tt = np.linspace(T[0], T[-1], 2001)
    # the same path on the sphere ...
    assert _angle(curve(tt), base(curve.original_time(tt))).max() < 1e-13
    # ... at one rate: the angle turned up to each time, integrated independently (composite
    # 16-point Gauss-Legendre of the original curve's angular speed up to the original time)
    for t in np.random.default_rng(13).uniform(T[0], T[-1], 6):
        tau = float(curve.original_time(t))
        turned = _integral(base.speed, T[0], tau, base.breakpoints)
        assert abs(turned - curve.angular_speed * (t - T[0])) < 1e-9 * curve.total_angle_turned
    np.testing.assert_allclose(curve.speed(tt), curve.angular_speed, rtol=1e-12)
    assert _angle(curve(tt[[0, -1]]), base(tt[[0, -1]])).max() < 1e-13
    x = np.linspace(T[0], T[-1], 101)[1:-1]
    x = x[np.min(np.abs(x[:, None] - curve.breakpoints[None]), axis=1) > 1e-3]
    h = 1e-5
    w_fd = (curve.angular_velocity(x + h) - curve.angular_velocity(x - h)) / (2 * h)
    np.testing.assert_allclose(curve.angular_acceleration(x), w_fd, atol=1e-4 * (1 + np.abs(w_fd).max()))
    if name == "slerp":  # closed form: the total angle is the sum of the key steps
        assert abs(curve.total_angle_turned - _angle(QK[:-1], QK[1:]).sum()) < 1e-9


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "call",
    [
        lambda: Slerp(T[:1], QK[:1]),  # too few keys
        lambda: Squad(T, np.vstack([QK[:-1], np.zeros(4)])),  # zero quaternion
        lambda: SphericalCatmullRom(T, np.vstack([QK[:-1], [np.nan, 0, 0, 1]])),  # NaN
        lambda: InterpolatingBSpline(T[::-1], QK),  # decreasing times
        lambda: CumulativeCatmullRom(np.concatenate([T[:3], T[2:3], T[4:]]), QK),  # repeated time
        lambda: Slerp(T[:-1], QK),  # mismatched lengths
        lambda: CumulativeBSpline(QK[:3], 3),  # fewer controls than the degree needs
        lambda: CumulativeNURBS(QK, 3, np.arange(5.0)),  # wrong knot count
        lambda: CumulativeNURBS(QK, 3, np.arange(16.0), weights=-np.ones(12)),
        lambda: CumulativeBezier(QK[:5], 3),  # 3 m + 1 controls needed
        lambda: CumulativeHermite(T, QK, np.zeros((3, 3))),
        lambda: Slerp(T, QK)(T[-1] + 1.0),  # outside the domain
        lambda: Slerp(T, QK)(np.nan),
        lambda: Slerp(T, QK).angular_velocity(T, frame="local"),
        lambda: Slerp(T, QK)(T, side="up"),
        lambda: ConstantAngularSpeed(Slerp(T[:2], np.vstack([QK[:1], -QK[:1]]))),  # does not turn
        lambda: rotation_curve("bezier", T, QK),
    ],
)
def test_bad_input_raises_a_clear_value_error(call):
    with pytest.raises(ValueError) as info:
        call()
    assert len(str(info.value)) > 15


def test_constant_angular_speed_lands_on_original_breakpoints():
    """At the re-timed time of a key, a one-sided evaluation uses the intended side of
    the original key (Slerp is only C0 there, so the two sides differ)."""
    from addon.core import ConstantAngularSpeed, Slerp
    from addon.core.quaternion import from_axis_angle

    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.5, 3, 8))
    base = Slerp(times, from_axis_angle(rng.normal(size=(8, 3)), rng.uniform(0, 2, 8)))
    retimed = ConstantAngularSpeed(base)
    inner_orig = base.breakpoints[1:-1]
    inner = retimed.breakpoints[1:-1]
    assert np.array_equal(retimed.original_time(inner), inner_orig)
    for side in ("left", "right"):
        w_re = retimed.angular_velocity(inner, side=side)
        w_or = base.angular_velocity(inner_orig, side=side)
        # same direction of turn on the same side of each key
        cos = np.sum(w_re * w_or, axis=-1) / (np.linalg.norm(w_re, axis=-1) * np.linalg.norm(w_or, axis=-1))
        assert (cos > 1 - 1e-9).all()


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize("method", sorted(ROTATION_METHODS))
def test_constant_angular_speed_through_a_hold_is_clean(method):
    # issue 17: a repeated key (a hold: zero angular speed) made 0 / 0 and NaN in the
    # re-timing's inverse (RuntimeWarning); every value and derivative stays finite
    q = Q.from_rotation_vector(np.array([[0, 0, 0], [0, 0, 0], [0.5, 0.2, 0], [0.5, 0.2, 0], [1, 0, 0.3]]))
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    curve = rotation_curve(method, t, q, constant_angular_speed=True)
    tt = np.linspace(0.0, 4.0, 41)
    for d in curve.derivatives(tt, 2):
        assert np.isfinite(d).all()
    turned = np.linalg.norm(curve.angular_velocity(tt[1:-1]), axis=-1)
    # where it moves, it moves at the one constant rate
    moving = turned > 1e-9
    assert moving.sum() >= 30
    np.testing.assert_allclose(turned[moving], curve.angular_speed, rtol=1e-7)


def test_a_turn_far_below_rounding_is_no_turn_to_retime():
    """Keys 2.65e-159 rad apart (found by hypothesis: 1 / sigma^3 overflowed and the
    inverse got NaN) are refused as not turning, as identical keys are; a turn of
    1e-9 rad is still re-timed and stays finite."""
    q = np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 2.65045311e-159]])
    with pytest.raises(ValueError, match="does not turn"):
        ConstantAngularSpeed(Slerp(np.array([0.0, 1.0]), q))
    small = np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 5e-10]])
    r = ConstantAngularSpeed(Slerp(np.array([0.0, 1.0]), small))(np.linspace(0.0, 1.0, 11))
    assert np.isfinite(r).all()
    assert np.allclose(2 * np.arctan2(r[:, 3], r[:, 0]), np.linspace(0.0, 1e-9, 11), rtol=1e-6, atol=1e-20)
