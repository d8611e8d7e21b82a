"""Sparse keys measured by Blender: FittedKeys written into real F-curves (FREE handles,
BEZIER), then ``fcurve.evaluate`` at 8 samples per frame and ``matrix_world`` at every
frame against the exact motion built in addon.core.

F-curves store keys and handles as float32 and Blender evaluates them in float32; the
fitter measures its error on the float32-rounded keys, and the tests hold Blender to
the same tolerance (no extra slack)."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from addon.blender import anim
from addon.core import NURBS, Bezier
from addon.core.arclength import ArcLengthCurve
from addon.core.cumulative import CumulativeBezier, CumulativeBSpline, CumulativeHermite, CumulativeNURBS
from addon.core.euler import to_euler_sequence
from addon.core.keyfit import (
    DEFAULT_LOCATION_TOL,
    DEFAULT_ROTATION_TOL,
    euler_angle_error,
    euler_rates,
    fit_keys,
    quaternion_angle_error,
)
from addon.core.quaternion import conjugate, from_axis_angle, multiply
from addon.core.rotation_methods import ROTATION_METHODS, rotation_curve
from addon.core.speed_profiles import EaseInOut

F0, F1 = 1, 250
SPF = 8


# ----------------------------------------------------------------- writing and reading back
def _enum(prop: str, item: str, owner=None) -> int:
    owner = owner or bpy.types.Keyframe
    return owner.bl_rna.properties[prop].enum_items[item].value


def write_keys(ob, data_path: str, fk) -> list:
    """One F-curve per channel: keys, FREE handles, BEZIER, in bulk (foreach_set)."""
    chans = anim.channels(ob, create=True)
    left, right = fk.handles()
    co = fk.co()
    free, bezier = _enum("handle_left_type", "FREE"), _enum("interpolation", "BEZIER")
    curves = []
    for c in range(fk.channels):
        fc = chans.ensure(data_path, c)
        kp = fc.keyframe_points
        kp.add(len(fk))
        kp.foreach_set("co", co[:, c].astype(np.float32).ravel())
        kp.foreach_set("handle_left", left[:, c].astype(np.float32).ravel())
        kp.foreach_set("handle_right", right[:, c].astype(np.float32).ravel())
        kp.foreach_set("handle_left_type", np.full(len(fk), free, np.int32))
        kp.foreach_set("handle_right_type", np.full(len(fk), free, np.int32))
        kp.foreach_set("interpolation", np.full(len(fk), bezier, np.int32))
        fc.update()
        curves.append(fc)
    return curves


def evaluate(curves, times) -> np.ndarray:
    """Blender's own F-curve evaluation, (n, c)."""
    return np.array([[fc.evaluate(float(t)) for fc in curves] for t in times])


def check_grid(f0=F0, f1=F1):
    return np.linspace(f0, f1, (f1 - f0) * SPF + 1)


def world_samples(scene, ob, frames, what: str):
    out = []
    for f in frames:
        scene.frame_set(int(f))
        m = ob.matrix_world
        out.append(tuple(m.translation) if what == "location" else tuple(m.to_quaternion()))
    return np.array(out)


def angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle in [0, pi] between quaternion rows (w, x, y, z), by scipy in float64
    (mathutils works in float32: its rotation_difference angle is 0 below ~0.02 degree)."""
    ra = Rotation.from_quat(np.asarray(a, dtype=float)[:, [1, 2, 3, 0]])
    rb = Rotation.from_quat(np.asarray(b, dtype=float)[:, [1, 2, 3, 0]])
    return (ra.inv() * rb).magnitude()


# ----------------------------------------------------------------- exact motions (addon.core)
ROAD = np.array([[0.0, 0.0, 0.0], [6.0, 1.0, 0.5], [9.0, 7.0, 1.5], [4.0, 12.0, 1.0], [-3.0, 10.0, 0.0],
                 [-9.0, 14.0, 2.0], [-14.0, 6.0, 1.0]])
HANDLE_LENGTHS = np.array([2.5, 1.0, 3.5, 1.2, 2.8, 0.8, 2.0])


def bezier_path():
    """An uneven Bezier path (tangent handles of uneven lengths), as a legacy curve stores it."""
    d = np.gradient(ROAD, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return Bezier(ROAD, ROAD - HANDLE_LENGTHS[:, None] * d, ROAD + HANDLE_LENGTHS[:, None] * d)


def nurbs_path():
    """Order 4, clamped knots, uneven weights."""
    pts = np.array([[-4.0, -6.0, 6.0], [8.0, -4.0, 7.0], [14.0, 8.0, 9.0], [2.0, 18.0, 8.0], [-12.0, 16.0, 7.0],
                    [-18.0, 2.0, 6.0]])
    knots = np.array([0, 0, 0, 0, 1, 2, 3, 3, 3, 3], dtype=float)
    return NURBS(pts, 3, knots, weights=[1.0, 2.5, 0.6, 1.8, 0.7, 1.0])


def path_motion(curve, f0=F0, f1=F1, ease=40.0):
    """Position and velocity (per frame) along ``curve`` by arc length, easing in and out,
    and the frames where it crosses the curve's joints (its curvature may jump there)."""
    alc = ArcLengthCurve(curve)
    profile = EaseInOut(alc.length, f1 - f0, ease_in=ease, start=f0)

    def value(t):
        return alc(profile.distance(t))

    def slope(t):
        return alc.derivative(profile.distance(t), 1) * profile.speed(t)[:, None]

    # frames of the joints: invert the distance (increasing) by interpolation, then Newton
    s_joint = alc.breakpoints[1:-1]
    t = np.linspace(f0, f1, 20 * (f1 - f0) + 1)
    tj = np.interp(s_joint, profile.distance(t), t)
    for _ in range(4):
        tj = tj - (profile.distance(tj) - s_joint) / profile.speed(tj)
    return value, slope, tj


def _quats(n, seed=3):
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(n, 3))
    turns = np.cumsum(rng.uniform(0.6, 1.6, n))  # 35 to 90 degrees between keys
    return from_axis_angle(axes, turns)


KEY_TIMES = np.array([1.0, 40.0, 71.0, 120.0, 160.0, 205.0, 250.0])


def rotation_curves():
    """Every method of ``rotation_methods`` (plain and at constant angular speed), and the
    cumulative-basis curves it does not name (uniform B-spline, composite Bezier, NURBS
    with weights, Hermite with angular velocities)."""
    q = _quats(KEY_TIMES.size)
    w = np.random.default_rng(5).normal(scale=0.02, size=(KEY_TIMES.size, 3))
    q10 = _quats(10, seed=9)
    curves = {}
    for method in ROTATION_METHODS:
        curves[method] = rotation_curve(method, KEY_TIMES, q)
        curves[f"{method}, constant angular speed"] = rotation_curve(method, KEY_TIMES, q, constant_angular_speed=True)
    curves.update({
        "CumulativeBSpline": CumulativeBSpline(q10, 3, clamped=True, domain=(F0, F1)),
        "CumulativeBezier": CumulativeBezier(q, 3, breakpoints=[F0, 120.0, F1]),
        "CumulativeNURBS": CumulativeNURBS(q10, 3, np.concatenate([[F0] * 4, [30, 70, 95, 150, 170, 220], [F1] * 4]),
                                           weights=[1, 2, 0.5, 1, 3, 1, 0.7, 1, 1.5, 1]),
        "CumulativeHermite": CumulativeHermite(KEY_TIMES, q, w),
    })
    return curves


def rotation_fit_args(curve):
    """value, slope and the derivative jumps (keys of C0 curves) for fit_keys.

    At a break the slopes are taken 1e-9 frames to its side: ConstantAngularSpeed
    maps its breakpoints through the arc-length table, and at the mapped time the
    original curve is reached a rounding error early, so side="right" alone gives the
    slope from the left there (reported to the rotation helper)."""
    breaks = curve.breakpoints[1:-1]
    lo, hi = curve.domain

    def nudged(t, step):
        at_break = np.isin(t, breaks)
        return np.where(at_break, np.clip(t + step, lo, hi), t)

    def value(t):
        return curve(t)

    def slope(t):
        return curve.derivatives(nudged(t, 1e-9), 1)[1]

    def left(t):
        return curve.derivatives(nudged(t, -1e-9), 1, side="left")[1]

    return {"value_fn": value, "slope_fn": slope, "breaks": breaks, "left_slope_fn": left}



def bound(fk, tol: float) -> float:
    """What Blender may show: tol when the fit met it; else the largest error the fit
    reports (it then has a key on every frame where tol cannot be met), plus float32 room."""
    return tol if fk.within_tolerance else fk.worst_case * 1.01 + fk.margin


def assert_keys_on_frames(fk, breaks=()):
    """Keys on whole frames (the ends and breaks aside), never more than the frames."""
    inner = fk.times[1:-1]
    off = inner[inner != np.round(inner)]
    assert set(np.round(off, 9)) <= set(np.round(np.asarray(breaks, dtype=float), 9))
    assert np.diff(fk.times).min() >= 1.0 - 1e-9 or len(breaks)
    assert len(fk) <= np.floor(fk.times[-1]) - np.ceil(fk.times[0]) + 1 + 2 + len(breaks)

# ----------------------------------------------------------------- location
@pytest.mark.parametrize(("make_path", "fewer"), [(bezier_path, 3), (nurbs_path, 4)])
def test_location_along_path_with_ease(scene, make_path, fewer):
    """``fewer``: at least that many times fewer keys than a key every frame, at about
    0.2 units per frame (the Bezier path is deliberately uneven: tight turns near its
    short handles need dense keys)."""
    value, slope, joints = path_motion(make_path())
    tol = DEFAULT_LOCATION_TOL
    fk = fit_keys(F0, F1, value, slope, tol, breaks=joints)
    assert_keys_on_frames(fk, joints)
    ob = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(ob)
    curves = write_keys(ob, "location", fk)
    t = check_grid()
    blender = np.linalg.norm(evaluate(curves, t) - value(t), axis=1)
    frames = np.arange(F0, F1 + 1)
    world = np.linalg.norm(world_samples(scene, ob, frames, "location") - value(frames.astype(float)), axis=1)
    print(f"{make_path.__name__}: {len(fk)} keys over {F1 - F0} frames; fit {fk.max_error:.3g}, "
          f"fcurve.evaluate {blender.max():.3g}, matrix_world {world.max():.3g} (tol {tol:g})")
    assert blender.max() <= bound(fk, tol)
    assert world.max() <= bound(fk, tol)
    assert len(fk) * fewer <= F1 - F0 + 1


def test_long_smooth_path_key_count(scene):
    """1,000 frames along the NURBS path, measured by Blender at every 8th of a frame."""
    f0, f1 = 1, 1001
    value, slope, joints = path_motion(nurbs_path(), f0, f1, ease=100.0)
    fk = fit_keys(f0, f1, value, slope, DEFAULT_LOCATION_TOL, breaks=joints)
    ob = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(ob)
    curves = write_keys(ob, "location", fk)
    t = check_grid(f0, f1)
    blender = np.linalg.norm(evaluate(curves, t) - value(t), axis=1).max()
    keys_per_second = len(fk) / ((f1 - f0) / 24.0)
    print(f"1000-frame path: {len(fk)} keys = {keys_per_second:.2f} keys/s at 24 fps (every frame: 24); "
          f"fcurve.evaluate max error {blender:.3g}")
    assert blender <= DEFAULT_LOCATION_TOL
    assert keys_per_second * 10 <= 24.0


def test_float32_floor_at_large_frames(scene):
    """Frames 20000..20250: float32 frames are 1/512 apart there, so handle times round;
    the fitter measures the rounded keys, and Blender agrees."""
    value0, slope0, joints = path_motion(bezier_path())
    off = 20000.0

    def value(t):
        return value0(t - off)

    def slope(t):
        return slope0(t - off)

    fk = fit_keys(F0 + off, F1 + off, value, slope, DEFAULT_LOCATION_TOL, breaks=joints + off)
    naive = fit_keys(F0 + off, F1 + off, value, slope, DEFAULT_LOCATION_TOL, float32=False, breaks=joints + off)
    ob = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(ob)
    t = check_grid() + off
    blender = np.linalg.norm(evaluate(write_keys(ob, "location", fk), t) - value(t), axis=1).max()
    ob2 = bpy.data.objects.new("Naive", None)
    scene.collection.objects.link(ob2)
    blender_naive = np.linalg.norm(evaluate(write_keys(ob2, "location", naive), t) - value(t), axis=1).max()
    print(f"at frame 20000: float32-aware fit {len(fk)} keys, Blender {blender:.3g}; "
          f"float64 fit {len(naive)} keys, model {naive.max_error:.3g}, Blender {blender_naive:.3g}")
    assert blender <= bound(fk, DEFAULT_LOCATION_TOL)
    assert abs(blender - fk.max_error) <= 0.05 * DEFAULT_LOCATION_TOL  # the model is what Blender shows


def test_error_peak_between_search_samples(scene):
    """The fitter chooses keys on a sub-grid (whole and half frames) and checks them on
    the full check grid: a bump 0.05 frames wide and 5 tol high at frame 100.375 (on the
    check grid only) must be measured there. Blender's F-curves at 8 samples per frame
    show it, and stay within what the fit reports; a fit that skipped the full check
    would report tol and be caught."""
    value0, slope0, joints = path_motion(nurbs_path())
    at, width, height = 100.375, 0.05, 5 * DEFAULT_LOCATION_TOL
    up = np.array([0.0, 0.0, 1.0])

    def value(t):
        return value0(t) + height * np.exp(-0.5 * ((t - at) / width) ** 2)[:, None] * up

    def slope(t):
        g = np.exp(-0.5 * ((t - at) / width) ** 2)
        return slope0(t) - height * (g * (t - at) / width**2)[:, None] * up

    fk = fit_keys(F0, F1, value, slope, DEFAULT_LOCATION_TOL, breaks=joints)
    ob = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(ob)
    t = check_grid()
    blender = np.linalg.norm(evaluate(write_keys(ob, "location", fk), t) - value(t), axis=1)
    worst = float(t[np.argmax(blender)])
    print(f"bump at {at}: {len(fk)} keys, fit {fk.max_error:.3g}, fcurve.evaluate {blender.max():.3g} at {worst}")
    assert worst == at and blender.max() > 4 * DEFAULT_LOCATION_TOL  # Blender shows the bump
    assert not fk.within_tolerance
    assert blender.max() <= bound(fk, DEFAULT_LOCATION_TOL)
    assert {100.0, 101.0} <= set(fk.times)  # keys on the frames around it
    assert len(fk) * 4 <= F1 - F0 + 1  # sparse elsewhere


# ----------------------------------------------------------------- rotation
@pytest.mark.parametrize("method", list(rotation_curves()))
def test_quaternion_rotation_every_method(scene, method):
    curve = rotation_curves()[method]
    tol = DEFAULT_ROTATION_TOL
    fk = fit_keys(F0, F1, tol=tol, error_fn=quaternion_angle_error, **rotation_fit_args(curve))
    assert_keys_on_frames(fk, curve.breakpoints[1:-1])
    assert fk.within_tolerance or "constant angular speed" in method  # joints between frames
    ob = bpy.data.objects.new("Spinner", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "QUATERNION"
    curves = write_keys(ob, "rotation_quaternion", fk)
    t = check_grid()
    blender = angle(evaluate(curves, t), curve(t))
    frames = np.arange(F0, F1 + 1)
    world = angle(world_samples(scene, ob, frames, "rotation"), curve(frames.astype(float)))
    print(f"{method}: {len(fk)} quaternion keys; fit {math.degrees(fk.max_error):.3g} deg, "
          f"fcurve.evaluate {math.degrees(blender.max()):.3g} deg, matrix_world {math.degrees(world.max()):.3g} deg")
    assert blender.max() <= bound(fk, tol)
    assert world.max() <= bound(fk, tol)
    assert len(fk) * 5 <= F1 - F0 + 1  # turns of 35 to 90 degrees between keys, within 0.01 degree


@pytest.mark.parametrize(("method", "order"), [("squad", "XYZ"), ("CumulativeBSpline", "ZXY"), ("slerp", "YZX"),
                                               ("catmull_rom, constant angular speed", "ZYX")])
def test_euler_rotation(scene, method, order):
    curve = rotation_curves()[method]
    tol = DEFAULT_ROTATION_TOL
    grid_cache = {}

    def value(t):
        # continuous Euler angles along the sorted samples (fit_keys asks for the whole grid once)
        e = to_euler_sequence(curve(t), order)
        grid_cache["t"], grid_cache["e"] = t, e
        return e

    def euler_at(t):
        idx = np.searchsorted(grid_cache["t"], t)
        return grid_cache["e"][idx]

    def rates(side):
        def fn(t):
            q, dq = curve.derivatives(t, 1, side=side)
            omega = 2 * multiply(dq, conjugate(q))[:, 1:]
            return euler_rates(euler_at(t), omega, order)
        return fn

    fk = fit_keys(F0, F1, value, rates("right"), tol, error_fn=euler_angle_error(order),
                  breaks=curve.breakpoints[1:-1], left_slope_fn=rates("left"))
    assert_keys_on_frames(fk, curve.breakpoints[1:-1])
    ob = bpy.data.objects.new("Spinner", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = order
    curves = write_keys(ob, "rotation_euler", fk)
    t = check_grid()
    from mathutils import Euler

    fitted = evaluate(curves, t)
    blender = angle(np.array([tuple(Euler(e, order).to_quaternion()) for e in fitted]), curve(t))
    frames = np.arange(F0, F1 + 1)
    world = angle(world_samples(scene, ob, frames, "rotation"), curve(frames.astype(float)))
    print(f"{method} Euler {order}: {len(fk)} keys; fit {math.degrees(fk.max_error):.3g} deg, "
          f"fcurve.evaluate {math.degrees(blender.max()):.3g} deg, matrix_world {math.degrees(world.max()):.3g} deg")
    assert blender.max() <= bound(fk, tol)
    assert world.max() <= bound(fk, tol)


def test_a_tolerance_below_the_float32_floor_is_refused_saying_what_works(scene):
    """Sparse keys along a road 280 units across at the default tolerance (1e-4): float32
    keys cannot hold values that large so closely (spacing about 3e-5 there, half of it
    on each side): a refusal naming the least workable tolerance, nothing written (it
    was a traceback, found by review); that tolerance then bakes."""
    import re

    import addon
    from tests.blender.scene_state import scene_fingerprint
    from tests.blender.test_ops_bake import bezier_path

    addon.register()
    scene.frame_start, scene.frame_end = 1, 81
    road = bezier_path(scene)
    road.scale = (40.0, 40.0, 40.0)
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    for ob in scene.objects:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = road
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="finer than float32 keys can hold") as err:
        bpy.ops.spline_motion.bake_along_curve(key_mode="SPARSE")
    assert scene_fingerprint() == before
    least = float(re.search(r"raise the tolerance to at least ([0-9.e-]+)", str(err.value)).group(1))
    size = 40.0 * 8.0  # the road's largest coordinate, about: float32 spacing there 3e-5
    assert np.spacing(np.float32(size)) <= least <= 40 * np.spacing(np.float32(size))  # a few ulps, 3 axes
    assert bpy.ops.spline_motion.bake_along_curve(key_mode="SPARSE", tolerance_location=least) == {"FINISHED"}
