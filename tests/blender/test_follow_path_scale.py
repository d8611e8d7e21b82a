"""Orientation under a Follow Path to an unevenly scaled curve is refused naming that
curve and its scale (before, a bone bake blamed the armature's scale, and an object
under Ctrl+P Follow Path "its parent's scale" with no word of Follow Path), and nothing
changes."""

from __future__ import annotations

import bpy
import pytest

import addon
from tests.blender.scene_state import scene_fingerprint


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 30
    return scene


def _rail_and_road():
    """Add > Curve > Bezier as the road; Add > Curve > Circle as a rail scaled (2, 0.5, 1)."""
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.0, 3.0, 0.0))
    bpy.context.active_object.name = "Road"
    bpy.ops.curve.primitive_bezier_circle_add(radius=2.0, location=(1.0, 0.0, 0.0))
    rail = bpy.context.active_object
    rail.name, rail.scale = "Rail", (2.0, 0.5, 1.0)
    return rail


def _follow(ob, rail, how):
    if how == "constraint":  # Object Constraints > Follow Path, Follow Curve on
        c = ob.constraints.new("FOLLOW_PATH")
        c.target, c.use_curve_follow = rail, True
    else:  # select the object, then the rail; Ctrl+P > Follow Path
        for o in bpy.context.view_layer.objects:
            o.select_set(o in (ob, rail))
        bpy.context.view_layer.objects.active = rail
        assert bpy.ops.object.parent_set(type="FOLLOW") == {"FINISHED"}
    for o in bpy.context.view_layer.objects:
        o.select_set(o is ob)
    bpy.context.view_layer.objects.active = ob


def _refusal(**kw) -> str:
    before = scene_fingerprint()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.spline_motion.bake_along_curve(path="Road", orientation="FOLLOW", **kw)
    assert scene_fingerprint() == before
    return str(err.value)


@pytest.mark.parametrize("how", ["constraint", "ctrl+p"])
def test_a_bone_under_a_rig_following_a_scaled_curve_names_the_curve(scene, how):
    rail = _rail_and_road()
    bpy.ops.object.armature_add(location=(0.0, 0.0, 0.0))
    arm = bpy.context.active_object
    arm.name = "Rig"
    _follow(arm, rail, how)
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones[0]
    if "select" in pb.bl_rna.properties:
        pb.select = True
    else:
        pb.bone.select = True
    text = _refusal()
    assert "'Rail'" in text and "(2.0, 0.5, 1.0)" in text and "Ctrl+A > Scale" in text
    assert "armature's scale" not in text and "apply the scale of 'Rail'" in text


def test_an_object_parented_with_follow_path_to_a_scaled_curve_names_the_curve(scene):
    rail = _rail_and_road()
    bpy.ops.object.empty_add(location=(0.5, 0.0, 0.0))
    car = bpy.context.active_object
    car.name = "Car"
    _follow(car, rail, "ctrl+p")
    text = _refusal()
    assert "'Rail'" in text and "(2.0, 0.5, 1.0)" in text and "Follow Path" in text
    assert "apply the scale of 'Rail'" in text


def test_an_evenly_scaled_curve_still_bakes_the_bone(scene):
    """The same rig on a rail scaled (2, 2, 2): nothing shears, the bake is done."""
    rail = _rail_and_road()
    rail.scale = (2.0, 2.0, 2.0)
    bpy.ops.object.armature_add(location=(0.0, 0.0, 0.0))
    arm = bpy.context.active_object
    _follow(arm, rail, "constraint")
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones[0]
    if "select" in pb.bl_rna.properties:
        pb.select = True
    else:
        pb.bone.select = True
    assert bpy.ops.spline_motion.bake_along_curve(path="Road", orientation="FOLLOW") == {"FINISHED"}
