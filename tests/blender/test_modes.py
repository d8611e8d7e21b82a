"""Operators outside Object and Pose Mode: in Edit Mode of an armature, a mesh or a curve
every operator that keys or measures targets refuses with an ERROR that says which mode
to switch to, and changes nothing (before, Bake Along Curve with Path set baked the
armature object itself from Armature Edit Mode, and every other operator acted on the
objects behind the edit)."""

from __future__ import annotations

import bpy
import pytest

import addon
from tests.blender.scene_state import scene_fingerprint

OPERATORS = {
    "bake_along_curve": dict(path="Road"),
    "smooth_rotation": {},
    "retime_motion": {},
    "keys_to_curve": {},
    "measure_motion": {},
}


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 30
    return scene


def _keyed(kind: str):
    """A road (Add > Curve > Bezier) and an Add-menu armature, cube or Bezier curve keyed
    in location and rotation at frames 1, 15, 30, made active and put in Edit Mode (Tab)."""
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.0, 3.0, 0.0))
    bpy.context.active_object.name = "Road"
    add = {"ARMATURE": bpy.ops.object.armature_add, "MESH": bpy.ops.mesh.primitive_cube_add,
           "CURVE": bpy.ops.curve.primitive_bezier_curve_add}[kind]
    add(location=(0.0, 0.0, 0.0))
    ob = bpy.context.active_object
    ob.name = "Thing"
    for f, x in ((1, 0.0), (15, 1.0), (30, 3.0)):
        ob.location.x = x
        ob.rotation_euler.z = 0.5 * x
        ob.keyframe_insert("location", frame=f)
        ob.keyframe_insert("rotation_euler", frame=f)
    bpy.ops.object.mode_set(mode="EDIT")
    return ob


@pytest.mark.parametrize("op", list(OPERATORS))
@pytest.mark.parametrize("kind", ["ARMATURE", "MESH", "CURVE"])
def test_edit_mode_refuses_and_changes_nothing(scene, kind, op):
    ob = _keyed(kind)
    assert ob.mode == "EDIT"
    before = scene_fingerprint()
    with pytest.raises(RuntimeError) as err:
        getattr(bpy.ops.spline_motion, op)(**OPERATORS[op])
    text = str(err.value)
    assert "Edit Mode" in text and "'Thing'" in text and "nothing was changed" in text
    if kind == "ARMATURE":  # the two ways out: bones in Pose Mode, the armature object in Object Mode
        assert "switch to Pose Mode" in text and "Object Mode (Tab) for the armature object" in text
    else:
        assert "switch to Object Mode (Tab)" in text
    assert scene_fingerprint() == before
    assert ob.mode == "EDIT"


def test_armature_edit_mode_then_pose_mode_bakes_the_bone_not_the_armature(scene):
    """The way out the message gives works: in Pose Mode the selected bone is baked and the
    armature object keeps its own keys bit for bit."""
    from addon.blender import anim
    from tests.blender.scene_state import _fcurve_bytes

    arm = _keyed("ARMATURE")
    own = sorted(_fcurve_bytes(fc) for fc in anim.channels(arm))
    with pytest.raises(RuntimeError):
        bpy.ops.spline_motion.bake_along_curve(path="Road")
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones[0]
    if "select" in pb.bl_rna.properties:
        pb.select = True
    else:
        pb.bone.select = True
    assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}
    chans = anim.channels(arm)
    assert chans.find(pb.path_from_id("location"), 0) is not None
    assert sorted(_fcurve_bytes(fc) for fc in chans if not fc.data_path.startswith("pose.")) == own


def test_update_bakes_still_runs_in_edit_mode_of_the_path(scene):
    """Update Bakes is the one that must run while the path is edited (Tab on the road)."""
    road = _keyed("MESH")  # a keyed cube; leave its Edit Mode and bake it along the road
    bpy.ops.object.mode_set(mode="OBJECT")
    cube = road
    road = bpy.data.objects["Road"]
    for o in bpy.context.view_layer.objects:
        o.select_set(o in (cube, road))
    bpy.context.view_layer.objects.active = road
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="EDIT")
    assert bpy.context.mode == "EDIT_CURVE"
    assert bpy.ops.spline_motion.update_bakes(force=True) == {"FINISHED"}


def test_other_modes_name_the_mode_too(scene):
    """Sculpt Mode on a keyed cube: refused, naming the mode by Blender's own name."""
    ob = _keyed("MESH")
    bpy.ops.object.mode_set(mode="SCULPT")
    before = scene_fingerprint()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.spline_motion.smooth_rotation()
    assert "'Thing' is in Sculpt Mode" in str(err.value) and "switch to Object Mode" in str(err.value)
    assert scene_fingerprint() == before and ob.mode == "SCULPT"
