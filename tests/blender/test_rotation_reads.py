"""Smooth Rotation reads each F-curve once (key values taken as they are where every channel
is keyed on the same frames, Blender's evaluation elsewhere) and writes each armature in one
call: checked against Blender's own evaluation of the keys, its refusals, and scenes left
bit-for-bit unchanged when any armature cannot be written."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from mathutils import Quaternion

from addon.blender import anim
from tests.blender.scene_state import scene_fingerprint
from tests.blender.test_bones import KEY_FRAMES, fcurves, key_mid, make_rig, qangle, select_bones, sign_flip_keys


@pytest.fixture
def scene(scene):
    import addon

    addon.register()
    scene.frame_start, scene.frame_end = 1, 100
    return scene


def played(arm, name, frames):
    """The quaternions Blender plays from the bone's rotation F-curves at ``frames``."""
    path = arm.pose.bones[name].path_from_id("rotation_quaternion")
    chans = {fc.array_index: fc for fc in anim.channels(arm) if fc.data_path == path}
    return [Quaternion([chans[i].evaluate(f) for i in range(4)]).normalized() for f in frames]


def test_channels_keyed_on_different_frames_are_read_as_blender_plays_them(scene):
    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    pb = arm.pose.bones["Mid"]
    # keys on one channel only, one of them between frames: the others play their curves there
    pb.rotation_quaternion = (0.7, 0.5, -0.3, 0.2)
    pb.keyframe_insert("rotation_quaternion", index=1, frame=30)
    pb.keyframe_insert("rotation_quaternion", index=2, frame=50.5)
    frames = sorted([*KEY_FRAMES, 30, 50.5])
    want = played(arm, "Mid", frames)
    select_bones(arm, {"Mid"})
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    got = played(arm, "Mid", frames)
    assert max(qangle(a, b) for a, b in zip(got, want)) < 1e-5
    path = pb.path_from_id("rotation_quaternion")
    for fc in (fc for fc in anim.channels(arm) if fc.data_path == path):
        co = np.empty(2 * len(fc.keyframe_points), np.float32)
        fc.keyframe_points.foreach_get("co", co)
        np.testing.assert_array_equal(co[0::2], np.union1d(np.arange(1, 82), [50.5]))  # every frame, and 50.5


def test_an_fcurve_modifier_is_refused_and_nothing_changes(scene):
    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    path = arm.pose.bones["Mid"].path_from_id("rotation_quaternion")
    fc = next(fc for fc in anim.channels(arm) if fc.data_path == path and fc.array_index == 2)
    fc.modifiers.new("NOISE")
    select_bones(arm, {"Mid"})
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="modifiers"):
        bpy.ops.spline_motion.smooth_rotation()
    assert scene_fingerprint() == before


def test_two_armatures_are_both_checked_before_either_is_written(scene):
    first = make_rig(scene)
    key_mid(first, sign_flip_keys())
    bpy.ops.object.mode_set(mode="OBJECT")
    second = make_rig(scene)
    key_mid(second, sign_flip_keys())
    bpy.ops.object.mode_set(mode="OBJECT")
    drv = second.pose.bones["Mid"].driver_add("rotation_quaternion", 0)
    drv.driver.expression = "1.0"
    for ob in (first, second):
        ob.select_set(True)
    bpy.context.view_layer.objects.active = first
    bpy.ops.object.mode_set(mode="POSE")
    select_bones(first, {"Mid"})
    select_bones(second, {"Mid"})
    assert sorted(pb.id_data.name for pb in bpy.context.selected_pose_bones) == sorted([first.name, second.name])
    before = fcurves(first)
    with pytest.raises(RuntimeError, match="driven by a driver"):
        bpy.ops.spline_motion.smooth_rotation()
    assert fcurves(first) == before  # the first armature (written first) was left as it was
    # without the driver both are smoothed in one run, each armature written once
    second.animation_data.drivers.remove(drv)
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    assert fcurves(first) != before
    for ob in (first, second):
        got = played(ob, "Mid", KEY_FRAMES)
        assert max(qangle(a, b) for a, b in zip(got, sign_flip_keys())) < 1e-5
