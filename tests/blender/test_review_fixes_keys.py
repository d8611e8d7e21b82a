"""Review fixes for Smooth Rotation / Retime keys: axis-angle spins, spins about several
axes, measured against Blender's own playback (frame_set + matrix_world, F-curve values)."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest

import addon
from addon.blender import anim


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 100
    return scene


def world_quats(scene, ob, frames) -> np.ndarray:
    """World orientations (n, 4) as Blender plays them at ``frames`` (subframes too)."""
    out = []
    for t in frames:
        whole = int(math.floor(t))
        scene.frame_set(whole, subframe=float(t - whole))
        out.append(np.array(ob.matrix_world.to_quaternion(), dtype=float))
    return np.array(out)


def step_angles(q: np.ndarray) -> np.ndarray:
    """Angles (n - 1,) between consecutive unit quaternions (radians)."""
    return pair_angles(q[:-1], q[1:])


def pair_angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angles (n,) between unit quaternions a, b (n, 4): 4 atan2(|a - b|, |a + b|) on the
    same hemisphere (acos loses small angles)."""
    b = np.where((np.einsum("ij,ij->i", a, b) < 0)[:, None], -b, b)
    return 4 * np.arctan2(np.linalg.norm(a - b, axis=1), np.linalg.norm(a + b, axis=1))


def angular_velocity(q: np.ndarray) -> np.ndarray:
    """World rotation vectors (n - 1, 3) from each sample to the next (radians per step)."""
    from mathutils import Quaternion

    out = []
    for a, b in zip(q[:-1], q[1:]):
        d = Quaternion(b) @ Quaternion(a).conjugated()
        if d.w < 0:
            d.negate()
        axis, angle = d.to_axis_angle()
        out.append(np.array(axis) * angle)
    return np.array(out)


def axis_angle_ob(scene, frames, degrees):
    bpy.ops.mesh.primitive_cylinder_add()
    ob = bpy.context.active_object
    ob.rotation_mode = "AXIS_ANGLE"
    for f, d in zip(frames, degrees):
        ob.rotation_axis_angle = (math.radians(d), 0.0, 0.0, 1.0)
        ob.keyframe_insert("rotation_axis_angle", frame=f)
    return ob


@pytest.mark.parametrize("end", [720.0, 270.0, 400.0])
def test_axis_angle_spin_kept(scene, end):
    """An axis-angle wheel keyed 0 -> end degrees about Z turns as Blender played it (not the short way)."""
    ob = axis_angle_ob(scene, (1, 49), (0.0, end))
    fr = np.arange(1, 49.01, 0.25)
    before = step_angles(world_quats(scene, ob, fr)).sum()
    assert math.degrees(before) == pytest.approx(end, abs=0.1)
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    after = step_angles(world_quats(scene, ob, fr)).sum()
    assert math.degrees(after) == pytest.approx(end, abs=0.1)
    angle = anim.channels(ob).find("rotation_axis_angle", 0)
    assert angle.evaluate(49) == pytest.approx(math.radians(end), abs=1e-5)
    assert angle.evaluate(1) == pytest.approx(0.0, abs=1e-5)


def test_axis_angle_shortest_turns(scene):
    """Shortest Turns applies to axis-angle keys too: 0 -> 270 turns 90 degrees the other way."""
    ob = axis_angle_ob(scene, (1, 49), (0.0, 270.0))
    assert bpy.ops.spline_motion.smooth_rotation(shortest_turns=True) == {"FINISHED"}
    after = step_angles(world_quats(scene, ob, np.arange(1, 49.01, 0.25))).sum()
    assert math.degrees(after) == pytest.approx(90.0, abs=0.1)


@pytest.mark.parametrize("method", ["CATMULL_ROM", "C2"])
def test_spin_about_two_axes_smooth_at_keys(scene, method):
    """Euler X 0/60/60/120, Z 0/0/400/420 at 1/21/41/61: no kink at the keys, keyed values
    hit, total turn as played."""
    bpy.ops.mesh.primitive_cube_add()
    ob = bpy.context.active_object
    frames = (1, 21, 41, 61)
    xs, zs = (0, 60, 60, 120), (0, 0, 400, 420)
    for f, x, z in zip(frames, xs, zs):
        ob.rotation_euler = (math.radians(x), 0.0, math.radians(z))
        ob.keyframe_insert("rotation_euler", frame=f)
    segments = [np.arange(a, b + 0.01, 0.125) for a, b in ((1, 21), (21, 41), (41, 61))]
    played = np.array([step_angles(world_quats(scene, ob, g)).sum() for g in segments])
    w_play = angular_velocity(world_quats(scene, ob, np.arange(1, 62)))
    assert bpy.ops.spline_motion.smooth_rotation(method=method) == {"FINISHED"}
    turned = np.array([step_angles(world_quats(scene, ob, g)).sum() for g in segments])
    assert turned[1] == pytest.approx(played[1], rel=0.01)  # the spin: 400 degrees as played
    # the other segments turn a little more (the smooth motion carries speed through the keys), never a turn
    np.testing.assert_allclose(turned, played, rtol=0.35)
    w = angular_velocity(world_quats(scene, ob, np.arange(1, 62)))
    jumps = np.linalg.norm(np.diff(w, axis=0), axis=1)  # jumps[i]: change of velocity at frame i + 2
    at_keys = jumps[[19, 39]]
    elsewhere = np.delete(jumps, [18, 19, 38, 39])
    play_jumps = np.linalg.norm(np.diff(w_play, axis=0), axis=1)
    assert at_keys.max() <= elsewhere.max()
    assert at_keys.max() <= play_jumps[[19, 39]].max()
    chans = anim.channels(ob)
    for i, vals in ((0, xs), (2, zs)):
        fc = chans.find("rotation_euler", index=i)
        got = np.array([fc.evaluate(f) for f in frames])
        np.testing.assert_allclose(got, np.radians(vals), atol=1e-5)


def loc_ob(scene, keys):
    """An empty keyed on location at (frame, (x, y, z)) keys."""
    bpy.ops.object.empty_add()
    ob = bpy.context.active_object
    for f, v in keys:
        ob.location = v
        ob.keyframe_insert("location", frame=f)
    return ob


def world_locs(scene, ob, frames) -> np.ndarray:
    out = []
    for t in frames:
        whole = int(math.floor(t))
        scene.frame_set(whole, subframe=float(t - whole))
        out.append(np.array(ob.matrix_world.translation, dtype=float))
    return np.array(out)


def test_sparse_slerp_keeps_an_off_frame_key(scene):
    """Slerp, sparse keys, a quaternion key at 15.5: the result passes through it (was 1.70 degrees off)."""
    from mathutils import Quaternion

    ks = [Quaternion(), Quaternion((0, 0, 1), 2.0), Quaternion((1, 1, 0), 2.5), Quaternion((0, 1, 1), 1.0)]
    frames = [1, 15.5, 33, 60]
    bpy.ops.object.empty_add()
    ob = bpy.context.active_object
    ob.rotation_mode = "QUATERNION"
    for f, q in zip(frames, ks):
        ob.rotation_quaternion = q
        ob.keyframe_insert("rotation_quaternion", frame=f)
    assert bpy.ops.spline_motion.smooth_rotation(method="SLERP", key_mode="SPARSE") == {"FINISHED"}
    got = world_quats(scene, ob, frames)
    want = np.array([list(q.normalized()) for q in ks])
    off = pair_angles(got, want)
    assert np.degrees(off).max() < 1e-3
    n = len(anim.channels(ob).find("rotation_quaternion", 0).keyframe_points)
    assert n <= 60 + 1  # whole frames 1..60 plus the off-frame key


@pytest.mark.parametrize("frames", [(1.5, 20, 40, 60), (1.5, 20.25, 40.75, 60.5)])
def test_retime_sparse_fcurve_path_off_frame_ends(scene, frames):
    """Retime (F-Curves path), sparse keys, range ends off whole frames: within the tolerance of
    the every-frame result at every whole frame (was 0.0435 off at frame 2)."""
    places = [(0, 0, 0), (3, 1, 0), (5, 4, 0), (9, 4, 2)]
    whole = np.arange(math.ceil(frames[0]), math.floor(frames[-1]) + 1)
    ob = loc_ob(scene, zip(frames, places))
    assert bpy.ops.spline_motion.retime_motion(path_source="FCURVES", key_mode="EVERY") == {"FINISHED"}
    ref = world_locs(scene, ob, whole)
    bpy.data.objects.remove(ob)
    ob = loc_ob(scene, zip(frames, places))
    tol = 1e-4
    assert bpy.ops.spline_motion.retime_motion(path_source="FCURVES", key_mode="SPARSE",
                                               tolerance_location=tol) == {"FINISHED"}
    err = np.linalg.norm(world_locs(scene, ob, whole) - ref, axis=1)
    assert err.max() < 1.2 * tol


def test_retime_sparse_off_frame_hold_is_keyed(scene):
    """A hold starting at 30.25 stays exactly at its place from 30.25 (was 0.0195 off at 30.5)."""
    keys = [(1.5, (0, 0, 0)), (10.5, (0, 0, 0)), (30.25, (5, 2, 0)), (40.75, (5, 2, 0)), (50.5, (8, 0, 0))]
    ob = loc_ob(scene, keys)
    assert bpy.ops.spline_motion.retime_motion(key_mode="SPARSE") == {"FINISHED"}
    held = world_locs(scene, ob, np.arange(30.25, 40.76, 0.25))
    assert np.abs(held - [5, 2, 0]).max() < 1e-5
    kf = [k.co[0] for k in anim.channels(ob).find("location", 0).keyframe_points]
    assert any(abs(f - 30.25) < 1e-6 for f in kf) and any(abs(f - 40.75) < 1e-6 for f in kf)


def test_retime_sparse_leaves_a_hold_at_speed(scene):
    """Hold 1-10 then 0.2 units/frame: the key at 10 has a flat left and a 0.2 right handle;
    the sparse result follows the every-frame result within the tolerance (was 0.029 off)."""
    keys = [(1, (0, 0, 0)), (10, (0, 0, 0)), (40, (6, 0, 0))]
    fr = np.arange(1, 40.01, 0.25)
    ob = loc_ob(scene, keys)
    assert bpy.ops.spline_motion.retime_motion(key_mode="EVERY") == {"FINISHED"}
    ref = world_locs(scene, ob, np.arange(1, 41))
    bpy.data.objects.remove(ob)
    ob = loc_ob(scene, keys)
    assert bpy.ops.spline_motion.retime_motion(key_mode="SPARSE", tolerance_location=1e-4) == {"FINISHED"}
    got = world_locs(scene, ob, fr)
    np.testing.assert_allclose(got[:, 0], np.where(fr < 10, 0.0, 0.2 * (fr - 10)), atol=1.2e-4)
    assert np.abs(world_locs(scene, ob, np.arange(1, 41)) - ref).max() < 1.2e-4
    fc = anim.channels(ob).find("location", 0)
    k10 = [k for k in fc.keyframe_points if abs(k.co[0] - 10) < 1e-6][0]
    left = (k10.co[1] - k10.handle_left[1]) / (k10.co[0] - k10.handle_left[0])
    right = (k10.handle_right[1] - k10.co[1]) / (k10.handle_right[0] - k10.co[0])
    assert abs(left) < 1e-6 and right == pytest.approx(0.2, abs=1e-4)


def euler_spin(scene, degrees, interpolation="BEZIER"):
    bpy.ops.mesh.primitive_cube_add()
    ob = bpy.context.active_object
    for f, d in zip((1, 25, 49), degrees):
        ob.rotation_euler = (0.0, 0.0, math.radians(d))
        ob.keyframe_insert("rotation_euler", frame=f)
    for fc in anim.channels(ob):
        for kp in fc.keyframe_points:
            kp.interpolation = interpolation
    return ob


def test_stepped_euler_keys_are_refused_clearly(scene):
    """Stepped Euler keys 0 -> 360 -> 720 play no rotation between keys: refused, saying so, keys kept."""
    ob = euler_spin(scene, (0, 360, 720), "CONSTANT")
    with pytest.raises(RuntimeError, match="stepped \\(Constant\\) rotation keys"):
        bpy.ops.spline_motion.smooth_rotation()
    assert len(anim.channels(ob).find("rotation_euler", 2).keyframe_points) == 3


def test_euler_keys_after_a_mode_change_are_refused_clearly(scene):
    """Euler keys on an object switched to Quaternion mode: the message names both."""
    ob = euler_spin(scene, (0, 90, 180))
    ob.rotation_mode = "QUATERNION"
    with pytest.raises(RuntimeError, match="Euler rotation keys, but its Rotation Mode was changed to Quaternion"):
        bpy.ops.spline_motion.smooth_rotation()


def test_sparse_rotation_note_in_degrees():
    """The sparse fit's note for rotation gives its tolerance and error in degrees."""
    from addon.blender.sparse import fit_sparse

    def values(t):
        return np.sin(3.0 * np.asarray(t))[:, None]

    def slopes(t):
        return 3.0 * np.cos(3.0 * np.asarray(t))[:, None]

    tol = math.radians(0.01)
    fit, notes = fit_sparse(0.0, 10.0, values, slopes, tol, what="rotation", degrees=True)
    assert not fit.within_tolerance
    assert f"tolerance {0.01:.3g} deg" in notes[0]
    assert f"{math.degrees(fit.max_error):.3g} deg" in notes[0]


def test_hold_under_a_rotating_parent_is_refused_clearly(scene):
    """Keys at the same local place (30, 45) under a turning parent: Keep Holds refuses (the
    world path does not hold there), keys kept; Keep Holds off re-times through it."""
    bpy.ops.mesh.primitive_cylinder_add()
    parent = bpy.context.active_object
    parent.keyframe_insert("rotation_euler", frame=1)
    parent.rotation_euler[2] = math.radians(120)
    parent.keyframe_insert("rotation_euler", frame=80)
    ob = loc_ob(scene, [(1, (0, 0, 0)), (10, (0, 0, 0)), (25, (4, 1, 0)), (30, (6, 3, 0)), (45, (6, 3, 0)),
                        (60, (8, 0, 1)), (80, (10, 2, 0))])
    bpy.ops.object.select_all(action="DESELECT")
    ob.select_set(True)
    parent.select_set(True)
    bpy.context.view_layer.objects.active = parent
    bpy.ops.object.parent_set(type="OBJECT", keep_transform=False)
    bpy.ops.object.select_all(action="DESELECT")
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    with pytest.raises(RuntimeError, match="holds still in its parent's space from frame 30 to 45"):
        bpy.ops.spline_motion.retime_motion()
    assert len(anim.channels(ob).find("location", 0).keyframe_points) == 7
    assert bpy.ops.spline_motion.retime_motion(keep_holds=False) == {"FINISHED"}
