"""spline_motion.smooth_rotation, read back through Blender (frame_set, matrix_world,
fcurve.evaluate) with mathutils as the oracle for rotations."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from mathutils import Euler, Quaternion

import addon
from addon.blender import anim
from addon.blender.ops_rotation import rotation_curve

KEY_FRAMES = (1, 17, 40, 52, 90)


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 100
    return scene


def axis_quat(axis, deg):
    return Quaternion(axis, math.radians(deg))


def quaternion_keys():
    qs = [axis_quat((0, 0, 1), 0), axis_quat((0.2, 0.1, 1), 120), axis_quat((1, 0.5, 0.2), 100),
          axis_quat((0, 1, 0.3), 160), axis_quat((0.3, -1, 0.2), 140)]
    qs[2] = -qs[2]  # a key stored as -q: Blender would spin the long way round
    return qs


def world_quats(scene, ob, frames):
    out = []
    for f in frames:
        scene.frame_set(int(f))
        out.append(ob.matrix_world.to_quaternion())
    return out


def qangle(a, b) -> float:
    """Angle between the rotations of two quaternions (q and -q are the same rotation)."""
    a, b = Quaternion(a).normalized(), Quaternion(b).normalized()
    return 4 * math.atan2((a - b).magnitude if a.dot(b) >= 0 else (a + b).magnitude,
                          (a + b).magnitude if a.dot(b) >= 0 else (a - b).magnitude)


def turns(qs):
    return np.array([qangle(a, b) for a, b in zip(qs[:-1], qs[1:])])


def select(obs):
    bpy.context.view_layer.update()
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob in obs)
    bpy.context.view_layer.objects.active = obs[0]


def test_sign_flip_quaternion_keys(scene):
    ob = bpy.data.objects.new("Prop", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "QUATERNION"
    keys = quaternion_keys()
    for f, q in zip(KEY_FRAMES, keys):
        ob.rotation_quaternion = q
        ob.keyframe_insert("rotation_quaternion", frame=f)
    frames = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 1)
    blender_before = turns(world_quats(scene, ob, frames))
    select([ob])
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    got = world_quats(scene, ob, frames)
    # keys hit at their frames (as Blender evaluates the baked F-curves)
    for f, q in zip(KEY_FRAMES, keys):
        assert qangle(got[f - KEY_FRAMES[0]], q) < 1e-5
    # unit norm of the stored quaternions at every frame
    chans = anim.channels(ob)
    comps = np.array([[chans.find("rotation_quaternion", i).evaluate(f) for i in range(4)] for f in frames])
    assert np.abs(np.linalg.norm(comps, axis=1) - 1).max() < 1e-6
    # no per-frame turn larger than the spline's own
    ours = turns(got)
    quats = np.array([list(q) for q in keys])
    spline = rotation_curve("CATMULL_ROM", np.array(KEY_FRAMES, float), quats)
    sq = [Quaternion(q) for q in spline(frames.astype(float))]
    assert ours.max() <= turns(sq).max() + 1e-6
    # the short way: Blender's per-component interpolation of -q turns far more
    short_total = sum(qangle(a, b) for a, b in zip(keys[:-1], keys[1:]))
    assert ours.sum() < 1.5 * short_total < blender_before.sum()
    # hemisphere-continuous channels: no component jumps between frames
    assert np.abs(np.diff(comps, axis=0)).max() < 0.2


def test_euler_object_gets_continuous_euler(scene):
    ob = bpy.data.objects.new("Spinner", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "ZXY"
    eulers = [(0, 0, 0), (0.3, 0.1, math.radians(120)), (0.2, -0.4, math.radians(-170)), (1.2, 0.3, 2.5),
              (0.1, 1.5, -3.0)]
    for f, e in zip(KEY_FRAMES, eulers):
        ob.rotation_euler = e
        ob.keyframe_insert("rotation_euler", frame=f)
    select([ob])
    # Shortest Turns: Z -170 -> 143 degrees turns 47 the short way, not 313 as the keys play
    assert bpy.ops.spline_motion.smooth_rotation(method="SQUAD", shortest_turns=True) == {"FINISHED"}
    frames = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 1)
    got = world_quats(scene, ob, frames)
    for f, e in zip(KEY_FRAMES, eulers):
        want = Euler(e, "ZXY").to_quaternion()
        assert qangle(got[f - KEY_FRAMES[0]], want) < 1e-5
    chans = anim.channels(ob)
    vals = np.array([[chans.find("rotation_euler", i).evaluate(f) for i in range(3)] for f in frames])
    assert np.abs(np.diff(vals, axis=0)).max() < 0.5  # continuous: no 2 pi jumps
    assert {fc.data_path for fc in chans} == {"rotation_euler"}


def gentle_keys():
    """Keys 45 degrees apart (the C2 solve needs neighbours well below 90 degrees apart)."""
    qs = [Quaternion()]
    for axis in ((0.2, 0.1, 1), (1, 0.5, 0.2), (0, 1, 0.3), (0.3, -1, 0.2)):
        qs.append(qs[-1] @ axis_quat(axis, 45))
    qs[2] = -qs[2]
    return qs


@pytest.mark.parametrize("method", ["SLERP", "SQUAD", "CATMULL_ROM", "C2"])
def test_interpolating_methods_hit_the_keys(scene, method):
    ob = bpy.data.objects.new("Prop", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "QUATERNION"
    keys = quaternion_keys() if method != "C2" else gentle_keys()
    for f, q in zip(KEY_FRAMES, keys):
        ob.rotation_quaternion = q
        ob.keyframe_insert("rotation_quaternion", frame=f)
    select([ob])
    assert bpy.ops.spline_motion.smooth_rotation(method=method) == {"FINISHED"}
    got = world_quats(scene, ob, KEY_FRAMES)
    assert max(qangle(g, q) for g, q in zip(got, keys)) < 1e-5


def test_axis_angle_object(scene):
    ob = bpy.data.objects.new("AA", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "AXIS_ANGLE"
    keys = quaternion_keys()
    for f, q in zip(KEY_FRAMES, keys):
        axis, angle = q.to_axis_angle()
        ob.rotation_axis_angle = (angle, *axis)
        ob.keyframe_insert("rotation_axis_angle", frame=f)
    select([ob])
    assert bpy.ops.spline_motion.smooth_rotation(method="SQUAD") == {"FINISHED"}
    got = world_quats(scene, ob, KEY_FRAMES)
    assert max(qangle(g, q) for g, q in zip(got, keys)) < 1e-5


def test_sparse_rotation_keys_stay_within_tolerance(scene):
    ob = bpy.data.objects.new("Prop", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "QUATERNION"
    keys = quaternion_keys()
    for f, q in zip(KEY_FRAMES, keys):
        ob.rotation_quaternion = q
        ob.keyframe_insert("rotation_quaternion", frame=f)
    quats = np.array([list(q) for q in keys])
    spline = rotation_curve("CATMULL_ROM", np.array(KEY_FRAMES, float), quats)
    select([ob])
    tol = math.radians(0.01)
    assert bpy.ops.spline_motion.smooth_rotation(key_mode="SPARSE", tolerance_rotation=tol) == {"FINISHED"}
    chans = anim.channels(ob)
    n_keys = len(chans.find("rotation_quaternion", 0).keyframe_points)
    assert n_keys < (KEY_FRAMES[-1] - KEY_FRAMES[0]) / 3
    t = np.linspace(KEY_FRAMES[0], KEY_FRAMES[-1], 8 * (KEY_FRAMES[-1] - KEY_FRAMES[0]) + 1)
    comps = np.array([[chans.find("rotation_quaternion", i).evaluate(x) for i in range(4)] for x in t])
    exact = spline(t)
    err = [qangle(c, e) for c, e in zip(comps, exact)]
    assert max(err) <= tol * 1.01


def test_needs_rotation_keys(scene):
    ob = bpy.data.objects.new("Still", None)
    scene.collection.objects.link(ob)
    ob.keyframe_insert("location", frame=1)
    select([ob])
    with pytest.raises(RuntimeError, match="rotation"):
        bpy.ops.spline_motion.smooth_rotation()
    assert {fc.data_path for fc in anim.channels(ob)} == {"location"}


def test_constant_angular_speed(scene):
    ob = bpy.data.objects.new("Prop", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "QUATERNION"
    keys = quaternion_keys()
    for f, q in zip(KEY_FRAMES, keys):
        ob.rotation_quaternion = q
        ob.keyframe_insert("rotation_quaternion", frame=f)
    select([ob])
    assert bpy.ops.spline_motion.smooth_rotation(constant_angular_speed=True) == {"FINISHED"}
    frames = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 1)
    got = world_quats(scene, ob, frames)
    quats = np.array([list(q) for q in keys])
    spline = rotation_curve("CATMULL_ROM", np.array(KEY_FRAMES, float), quats, constant_angular_speed=True)
    speed = spline.speed(frames.astype(float))
    assert np.abs(speed / speed.mean() - 1).max() < 1e-9  # the spline turns at one rate
    # Blender plays exactly that spline: per-frame turns equal the spline's own (which vary a little only
    # where the path bends on the sphere, a chord-versus-arc effect)
    want = turns([Quaternion(q) for q in spline(frames.astype(float))])
    assert np.abs(turns(got) - want).max() < 1e-5
    assert qangle(got[0], keys[0]) < 1e-5 and qangle(got[-1], keys[-1]) < 1e-5
