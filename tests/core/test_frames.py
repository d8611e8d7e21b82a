"""Frames along a path: RMF against the helix closed form, no flips, axes against
mathutils' to_track_quat, tilt, banking, closed loops, bad input."""

from __future__ import annotations

import bpy  # noqa: F401  (mathutils comes with the bpy module)
import mathutils
import numpy as np
import pytest

from addon.core import Bezier, BSpline, CatmullRom, Polyline
from addon.core import quaternion as Q
from addon.core.frames import (
    AXES,
    GRAVITY,
    PathFrames,
    double_reflection,
    local_axes,
    path_orientation,
    rotation_minimizing_frames,
)


class Helix:
    """The exact helix (a cos t, a sin t, b t), with the curve interface frames need."""

    def __init__(self, a: float, b: float, turns: int = 2):
        self.a, self.b = a, b
        self.domain = (0.0, 2 * np.pi * turns)
        self.breakpoints = np.linspace(0, 2 * np.pi * turns, 4 * turns + 1)
        self.cyclic = False

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return np.stack([self.a * np.cos(t), self.a * np.sin(t), self.b * t], axis=-1)

    def derivative(self, t, order=1):
        t = np.asarray(t, dtype=float)
        a, b = self.a, self.b
        if order == 1:
            return np.stack([-a * np.sin(t), a * np.cos(t), b + 0 * t], axis=-1)
        return np.stack([-a * np.cos(t), -a * np.sin(t), 0 * t], axis=-1)


def _twist_error(samples: int) -> float:
    a, b = 2.0, 0.7
    helix = Helix(a, b)
    c = np.hypot(a, b)
    t = np.linspace(*helix.domain, 1001)
    m = PathFrames(helix, samples=samples)(t)
    n = m[..., :, 1]
    frenet_n = np.stack([-np.cos(t), -np.sin(t), 0 * t], axis=-1)
    frenet_b = np.stack([b * np.sin(t), -b * np.cos(t), a + 0 * t], axis=-1) / c
    angle = np.unwrap(np.arctan2(np.sum(n * frenet_b, -1), np.sum(n * frenet_n, -1)))
    # closed form: the minimal frame turns against the torsion, d(angle)/ds = -tau = -b / c^2
    return float(np.abs(angle - (angle[0] - b * t / c)).max())


def test_helix_twist_matches_the_closed_form_at_fourth_order():
    errors = [_twist_error(s) for s in (8, 16, 32)]
    assert errors[-1] < 1e-8
    assert errors[0] / errors[1] > 14 and errors[1] / errors[2] > 14  # O(h^4), Wang et al.
    assert _twist_error(64) < 1e-9


def test_frames_are_orthonormal_and_follow_the_tangent():
    rng = np.random.default_rng(1)
    path = CatmullRom(rng.normal(size=(9, 3)) * 3)
    t = np.linspace(*path.domain, 3001)
    m = PathFrames(path)(t)
    np.testing.assert_allclose(np.einsum("...ji,...jk->...ik", m, m), np.broadcast_to(np.eye(3), m.shape), atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(m), 1.0, atol=1e-13)
    tan = path.derivative(t)
    np.testing.assert_allclose(m[..., :, 0], tan / np.linalg.norm(tan, axis=-1, keepdims=True), atol=1e-13)
    # a function of t alone: evaluating a subset gives the same frames
    frames = PathFrames(path)
    sub = t[::7][::-1]
    np.testing.assert_allclose(frames(sub), frames(t)[::7][::-1], atol=0)


class Wrapped:
    """A curve seen only through the frame interface (no PiecewiseBezier fast path)."""

    def __init__(self, curve):
        self._c = curve
        self.domain, self.breakpoints, self.cyclic = curve.domain, curve.breakpoints, curve.cyclic

    def __call__(self, t):
        return self._c(t)

    def derivative(self, t, order=1):
        return self._c.derivative(t, order)


def test_fast_path_and_interface_path_give_the_same_frames():
    rng = np.random.default_rng(11)
    path = CatmullRom(rng.normal(size=(10, 3)) * 2)
    t = np.concatenate([np.linspace(*path.domain, 2001), path.breakpoints])  # also exactly at grid nodes
    fast, plain = PathFrames(path).quaternions(t), PathFrames(Wrapped(path)).quaternions(t)
    assert Q.angle_between(fast, plain).max() < 1e-13
    o_fast = path_orientation(path, forward="-X", up="Z", tilt=lambda u: 0.3 * np.sin(u))
    o_plain = path_orientation(Wrapped(path), forward="-X", up="Z", tilt=lambda u: 0.3 * np.sin(u))
    assert Q.angle_between(o_fast.quaternions(t), o_plain.quaternions(t)).max() < 1e-13
    assert o_fast.quaternions(t[:7]).shape == (7, 4) and o_fast.quaternions(float(t[3])).shape == (4,)


def test_array_rmf_on_a_planar_curve_keeps_the_binormal():
    s = np.linspace(0, 6, 500)
    x = np.stack([s, np.sin(s), 0 * s], axis=-1)  # inflections at every pi
    tan = np.stack([1 + 0 * s, np.cos(s), 0 * s], axis=-1)
    m = double_reflection(x, tan, up=(0, 0, 1))
    assert np.abs(m[:, :, 1] - [0, 0, 1]).max() < 1e-13  # the normal stays world up, no flip
    q = rotation_minimizing_frames(x, tan)
    assert (np.sum(q[1:] * q[:-1], axis=-1) > 0).all()


def _bend(tan: np.ndarray) -> np.ndarray:
    return np.arctan2(np.linalg.norm(np.cross(tan[1:], tan[:-1]), axis=-1), np.sum(tan[1:] * tan[:-1], axis=-1))


@pytest.mark.parametrize("lift", [0.0, 0.8])
def test_no_flip_through_a_vertical_tangent_and_an_s_bend(lift):
    pts = np.array([(0, 0, 0), (2, 0, 0), (3, 0, 1), (3, 0, 3), (2, 0, 4), (2, 0, 6), (3, 0, 7), (5, 0, 7)], float)
    pts[:, 1] = lift * np.sin(np.arange(len(pts)))  # lift 0: planar (vertical plane); else twisted
    path = CatmullRom(pts)
    t = np.linspace(*path.domain, 4001)
    tan = path.derivative(t)
    tan /= np.linalg.norm(tan, axis=-1, keepdims=True)
    if lift == 0.0:
        assert np.abs(tan[:, 2]).max() > 1 - 1e-6  # the path goes straight up somewhere
    bend = _bend(tan)
    for forward, up in (("Y", "Z"), ("-Z", "Y"), ("X", "-Y")):
        q = path_orientation(path, forward=forward, up=up).quaternions(t)
        step = Q.angle_between(q[1:], q[:-1])
        assert (step <= bend + 1e-9).all(), (step - bend).max()
    world = path_orientation(path, up_mode="world").quaternions(t)
    if lift == 0.0:  # world up (Track To style) turns half way round at the vertical tangent
        assert Q.angle_between(world[1:], world[:-1]).max() > 3.0


def test_world_up_mode_matches_mathutils_to_track_quat():
    rng = np.random.default_rng(2)
    path = CatmullRom(rng.normal(size=(8, 3)) * 3)
    t = np.linspace(*path.domain, 60)
    tan = path.derivative(t)
    for forward in AXES:
        for up in ("X", "Y", "Z"):
            if forward[-1] == up:
                continue
            q = path_orientation(path, forward=forward, up=up, up_mode="world").quaternions(t)
            ref = np.array([mathutils.Vector(x).to_track_quat(forward, up) for x in tan])
            assert Q.angle_between(q, ref).max() < 2e-6, (forward, up)


@pytest.mark.parametrize("forward", AXES)
@pytest.mark.parametrize("up", AXES)
def test_axes_forward_along_the_tangent_up_along_the_minimal_normal(forward, up):
    if forward[-1] == up[-1]:
        with pytest.raises(ValueError):
            local_axes(forward, up)
        return
    rng = np.random.default_rng(3)
    path = CatmullRom(rng.normal(size=(6, 3)))
    t = np.linspace(*path.domain, 41)
    rot = path_orientation(path, forward=forward, up=up)(t)
    frames = PathFrames(path)(t)
    f, u = (np.eye(3)["XYZ".index(a[-1])] * (-1 if a.startswith("-") else 1) for a in (forward, up))
    np.testing.assert_allclose(rot @ f, frames[..., :, 0], atol=1e-13)
    np.testing.assert_allclose(rot @ u, frames[..., :, 1], atol=1e-13)
    # the first normal is world up, made perpendicular to the tangent
    z = np.array([0, 0, 1.0]) - frames[0, 2, 0] * frames[0, :, 0]
    np.testing.assert_allclose(rot[0] @ u, z / np.linalg.norm(z), atol=1e-13)


def test_tilt_rolls_right_handed_about_the_tangent():
    rng = np.random.default_rng(4)
    path = CatmullRom(rng.normal(size=(6, 3)))
    t = np.linspace(*path.domain, 101)
    tilt = Polyline(np.array([0.0, 2.0, -1.0, 0.5, 3.0, 0.0])).reparameterized(path.breakpoints)
    plain = path_orientation(path)(t)
    rolled = path_orientation(path, tilt=tilt)(t)
    angle = np.reshape(tilt(t), t.shape)
    tan, n = plain[..., :, 1], plain[..., :, 2]  # forward Y, up Z
    expect = np.cos(angle)[:, None] * n + np.sin(angle)[:, None] * np.cross(tan, n)
    np.testing.assert_allclose(rolled[..., :, 2], expect, atol=1e-13)
    np.testing.assert_allclose(rolled[..., :, 1], tan, atol=1e-13)
    np.testing.assert_allclose(path_orientation(path, tilt=0.3)(t), path_orientation(path, tilt=np.full(101, 0.3))(t))


def _circle(radius: float) -> BSpline:
    """A closed planar circle-like cyclic B-spline (constant curvature is not needed here)."""
    a = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    return BSpline(np.stack([radius * np.cos(a), radius * np.sin(a), 0 * a], axis=-1), 3, cyclic=True)


def test_banking_on_a_turn_leans_into_it_as_a_coordinated_turn():
    radius, speed = 20.0, 15.0
    path = _circle(radius)
    t = np.linspace(*path.domain, 200, endpoint=False)
    orient = path_orientation(path, bank=1.0, bank_max=np.radians(80), speed=speed, bank_smoothing=0.0)
    rot = orient(t)
    pos = path(t)
    d1, d2 = path.derivative(t), path.derivative(t, 2)
    kappa = np.linalg.norm(np.cross(d1, d2), axis=-1) / np.linalg.norm(d1, axis=-1) ** 3
    raw = np.arctan(speed**2 * kappa / GRAVITY)
    assert raw.max() < 0.8 * np.radians(80)
    expect = raw  # the physical roll itself, below 80 % of Max Bank
    up = rot[..., :, 2]  # the object's Z
    flat = path_orientation(path)(t)[..., :, 2]
    lean = np.arccos(np.clip(np.sum(up * flat, axis=-1), -1, 1))
    np.testing.assert_allclose(lean, expect, atol=1e-9)
    toward_centre = -pos / np.linalg.norm(pos, axis=-1, keepdims=True)
    assert (np.sum((up - flat) * toward_centre, axis=-1) > 0).all()  # into the turn
    hard = path_orientation(path, bank=50.0, bank_max=np.radians(30), speed=speed)
    lean = np.arccos(np.clip(np.sum(hard(t)[..., :, 2] * flat, axis=-1), -1, 1))
    assert lean.max() <= np.radians(30) + 1e-12 and lean.max() > np.radians(29)


def test_bank_soft_limit_is_the_roll_then_saturates_smoothly():
    from addon.core.frames import gravity, soft_limit

    limit = np.radians(45)
    a = np.linspace(-np.radians(89), np.radians(89), 20001)
    out = soft_limit(a, limit)
    inside = np.abs(a) <= 0.8 * limit
    np.testing.assert_array_equal(out[inside], a[inside])  # within 1 %: exactly, up to 80 % of the limit
    assert (np.abs(out) < limit).all() and (np.diff(out) > 0).all()  # never above, monotone
    slope = np.gradient(out, a)
    assert np.abs(np.diff(slope)).max() < 1e-3  # no kink at the knee (C1)
    assert abs(soft_limit(np.radians(89), limit) - limit) < 0.01 * limit  # saturates
    assert gravity(1.0) == GRAVITY and abs(gravity(0.01) - 980.665) < 1e-9  # centimetre scenes


def test_banking_never_snaps_where_the_curvature_jumps():
    # a straight run into a quarter circle of radius 5 (G1 joint): the curvature jumps 0 -> 0.2
    k = 0.5523 * 5
    pts = np.array([(0, 0, 0), (10, 0, 0), (15, 5, 0)], float)
    right = np.array([(3, 0, 0), (10 + k, 0, 0), (15, 5 + k, 0)], float)
    left = np.array([(-3, 0, 0), (7, 0, 0), (15, 5 - k, 0)], float)
    path = Bezier(pts, left, right)
    t = np.linspace(*path.domain, 20001)
    raw = path_orientation(path, bank=1.0, speed=20.0, bank_smoothing=0.0).roll(t)
    smooth = path_orientation(path, bank=1.0, speed=20.0).roll(t)
    assert np.abs(np.diff(raw)).max() > 0.3  # without smoothing the roll snaps at the joint
    assert np.abs(np.diff(smooth)).max() < 4e-3  # smoothed: a gradual roll, no snap (< 1 % of the raw step)
    assert np.abs(smooth).max() <= np.radians(45) + 1e-12 and np.abs(smooth).max() > np.radians(20)


def test_closed_loop_frames_close_without_a_seam():
    rng = np.random.default_rng(5)
    a = np.linspace(0, 2 * np.pi, 9, endpoint=False)
    pts = np.stack([4 * np.cos(a), 4 * np.sin(a), rng.uniform(-2, 2, 9)], axis=-1)
    path = BSpline(pts, 3, cyclic=True)
    frames = PathFrames(path)
    assert abs(frames.twist_correction) > 1e-3  # this loop has holonomy
    lo, hi = path.domain
    np.testing.assert_allclose(frames(hi - 1e-9), frames(lo), atol=1e-7)
    t = np.linspace(lo, hi, 4001)
    q = frames.quaternions(t)
    assert Q.angle_between(q[1:], q[:-1]).max() < 0.02


@pytest.mark.parametrize(
    "call",
    [
        lambda p: path_orientation(p, forward="W"),
        lambda p: path_orientation(p, forward="Y", up="-Y"),
        lambda p: path_orientation(p, up_mode="sideways"),
        lambda p: path_orientation(p, bank=1.0)(np.linspace(*p.domain, 5)),  # no speed
        lambda p: path_orientation(p, bank=-1.0, speed=1.0),
        lambda p: path_orientation(p, bank_max=2.0),
        lambda p: path_orientation(p)(p.domain[1] + 1.0),
        lambda p: path_orientation(p, tilt=np.zeros(3))(np.linspace(*p.domain, 5)),
        lambda p: path_orientation(CatmullRom(np.random.default_rng(0).normal(size=(4, 2)))),
        lambda p: PathFrames(p, up=(0, 0, 0)),
        lambda p: PathFrames(p, samples=0),
        lambda p: double_reflection(np.zeros((3, 3)), np.zeros((3, 3))),
    ],
)
def test_bad_input_raises_a_clear_value_error(call):
    path = CatmullRom(np.random.default_rng(6).normal(size=(5, 3)))
    with pytest.raises(ValueError) as info:
        call(path)
    assert len(str(info.value)) > 15
