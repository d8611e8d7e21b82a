"""A character linked from another file and given a library override (Object > Library
Override > Make), as productions animate rigs: its action is linked, so it can be keyed
only into a local copy (New Action); a non-editable (system) override and a linked
action without New Action are refused with the scene unchanged; a bake of an override
works but is not stored for Update Bakes (Blender cannot add items to an add-on's
collection property on an override), and says so. Results read back through Blender
(``frame_set``, ``matrix_world``, the pose bone's ``rotation_quaternion``), also after
saving and reopening the shot.
"""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from mathutils import Quaternion, Vector

import addon
from addon.blender import anim
from tests.blender.scene_state import _fcurve_bytes, scene_fingerprint
from tests.blender.scenes import add_road, segment_points, select, select_bones

Z = Vector((0.0, 0.0, 1.0))
HEAD_KEYS = ((1, Quaternion()), (11, Quaternion(Z, 1.4)), (21, -Quaternion(Z, 2.6)), (31, Quaternion((1, 0, 0), 1.0)))
"""The Head bone's keys: the one at 21 stored as -q (a sign flip), 1.2 rad on from 11."""


def _build_library(path: str) -> None:
    """lib.blend: collection CharColl with the armature Char (Spine -> Head, Head keyed
    with HEAD_KEYS), Prop (a cube keyed in rotation) and Bare (a cube with no action)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    coll = bpy.data.collections.new("CharColl")
    scene.collection.children.link(coll)
    bpy.context.view_layer.active_layer_collection = bpy.context.view_layer.layer_collection.children["CharColl"]
    bpy.ops.object.armature_add(location=(0.5, 0.0, 0.0))
    arm = bpy.context.active_object
    arm.name = "Char"
    bpy.ops.object.mode_set(mode="EDIT")
    eb = arm.data.edit_bones
    eb[0].name = "Spine"
    head = eb.new("Head")
    head.head, head.tail, head.parent = (0.0, 0.0, 1.0), (0.0, 0.0, 1.5), eb["Spine"]
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones["Head"]
    for f, q in HEAD_KEYS:
        pb.rotation_quaternion = q
        pb.keyframe_insert("rotation_quaternion", frame=f)
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.mesh.primitive_cube_add(location=(2.0, 0.0, 0.0))
    prop = bpy.context.active_object
    prop.name = "Prop"
    for f, z in ((1, 0.0), (31, 2.0)):
        prop.rotation_euler.z = z
        prop.keyframe_insert("rotation_euler", index=2, frame=f)
    bpy.ops.mesh.primitive_cube_add(location=(-2.0, 0.0, 0.0))
    bpy.context.active_object.name = "Bare"
    bpy.ops.wm.save_as_mainfile(filepath=path)


@pytest.fixture
def shot(tmp_path):
    """A new shot (frames 1..31) linking CharColl from lib.blend as a collection instance,
    overridden with Make Library Override; {name: override object}, every override left
    non-editable (system) until a test makes it editable."""
    lib = str(tmp_path / "lib.blend")
    _build_library(lib)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 31
    with bpy.data.libraries.load(lib, link=True) as (_src, dst):
        dst.collections = ["CharColl"]
    inst = bpy.data.objects.new("CharInst", None)
    inst.instance_type, inst.instance_collection = "COLLECTION", dst.collections[0]
    scene.collection.objects.link(inst)
    bpy.context.view_layer.objects.active = inst
    inst.select_set(True)
    assert bpy.ops.object.make_override_library() == {"FINISHED"}
    obs = {ob.name: ob for ob in bpy.context.view_layer.objects if ob.override_library is not None}
    assert sorted(obs) == ["Bare", "Char", "Prop"] and all(ob.library is None for ob in obs.values())
    for ob in obs.values():
        ob.override_library.is_system_override = True
    return obs


def _editable(ob):
    ob.override_library.is_system_override = False
    return ob


def _pose(arm, bone: str) -> None:
    select([], arm)
    bpy.ops.object.mode_set(mode="POSE")
    select_bones(arm, {bone}, check=False)


def _played_head(arm, frames) -> list[Quaternion]:
    scene = bpy.context.scene
    out = []
    for f in frames:
        scene.frame_set(f)
        out.append(arm.pose.bones["Head"].rotation_quaternion.copy())
    return out


def _angle(a: Quaternion, b: Quaternion) -> float:
    d = min(1.0, abs(a.dot(b)) / (a.magnitude * b.magnitude))
    return 2.0 * math.acos(d)


def test_bone_of_an_override_smooths_into_a_local_copy_of_the_linked_action(shot, tmp_path):
    arm = _editable(shot["Char"])
    linked = arm.animation_data.action
    assert linked.library is not None
    source = next(ob for ob in bpy.data.objects if ob.name == "Char" and ob.library is not None)  # the linked one
    before = sorted(_fcurve_bytes(fc) for fc in anim.channels(source))
    _pose(arm, "Head")
    assert bpy.ops.spline_motion.smooth_rotation(new_action=True) == {"FINISHED"}
    action = arm.animation_data.action
    assert action is not linked and action.library is None
    assert sorted(_fcurve_bytes(fc) for fc in anim.channels(source)) == before  # the linked action as it was
    played = _played_head(arm, range(1, 32))
    for f, q in HEAD_KEYS:  # the keys are hit
        assert _angle(played[f - 1], q) < 1e-5
    turn = sum(_angle(a, b) for a, b in zip(played[10:20], played[11:21]))  # frames 11..21
    assert abs(turn - 1.2) < 0.12, turn  # the short way through the sign flip, not 2 pi - 1.2
    # saved and reopened, the override keeps its local action and plays the same
    bpy.ops.object.mode_set(mode="OBJECT")
    shot_file = str(tmp_path / "shot.blend")
    bpy.ops.wm.save_as_mainfile(filepath=shot_file)
    bpy.ops.wm.open_mainfile(filepath=shot_file)
    arm = next(ob for ob in bpy.data.objects if ob.name == "Char" and ob.library is None)
    assert arm.animation_data.action.library is None
    again = _played_head(arm, range(1, 32))
    assert max(_angle(a, b) for a, b in zip(played, again)) < 1e-6


def test_linked_action_without_new_action_is_refused(shot):
    arm = _editable(shot["Char"])
    _pose(arm, "Head")
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="linked from .*turn on New Action"):
        bpy.ops.spline_motion.smooth_rotation()
    assert scene_fingerprint() == before
    assert arm.animation_data.action.library is not None


def test_non_editable_override_is_refused(shot):
    prop = shot["Prop"]
    select([], prop)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="Make Editable"):
        bpy.ops.spline_motion.smooth_rotation(new_action=True)
    assert scene_fingerprint() == before


def _bake(obs, road, **props):
    select(obs, road)
    return bpy.ops.spline_motion.bake_along_curve(**props)


def _positions(ob, frames) -> np.ndarray:
    """World positions (n, 3) at frames (n,) (sub-frames allowed), as Blender plays them."""
    scene = bpy.context.scene
    out = []
    for f in frames:
        whole = math.floor(f)
        scene.frame_set(whole, subframe=f - whole)
        out.append(np.array(ob.matrix_world.translation, np.float64))
    return np.array(out)


def test_override_without_action_bakes_along_a_local_path_and_says_it_is_not_live(shot):
    bare = _editable(shot["Bare"])
    road = add_road(location=(0.0, 1.0, 0.0), rotation=(0.0, 0.0, 0.4))
    assert _bake([bare], road) == {"FINISHED"}
    assert len(bare.spline_motion_bakes) == 0 and len(road.spline_motion_bakes) == 0
    pos = _positions(bare, range(1, 32))
    pts = segment_points(road, 100001)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])  # by chords: 1e-9
    gap = np.linalg.norm(pos[:, None, :] - pts[None, :, :], axis=2)
    assert gap.min(axis=1).max() < 1e-5 * arc[-1]  # on the path
    s = arc[gap.argmin(axis=1)]  # where along it (to 1e-5 of its length, the sampling)
    np.testing.assert_allclose(s, np.linspace(0.0, arc[-1], 31), atol=3e-5 * arc[-1])  # k/N of L by frame k


def test_override_with_linked_action_bakes_with_new_action_and_keeps_its_other_keys(shot):
    prop = _editable(shot["Prop"])
    linked = prop.animation_data.action
    road = add_road(location=(0.0, 1.0, 0.0), rotation=(0.0, 0.0, 0.4))
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="turn on New Action"):
        _bake([prop], road)
    assert scene_fingerprint() == before
    assert _bake([prop], road, new_action=True) == {"FINISHED"}
    assert prop.animation_data.action is not linked and prop.animation_data.action.library is None
    scene = bpy.context.scene
    for f, z in ((1, 0.0), (16, 1.0), (31, 2.0)):  # the linked rotation keys still play, in the copy
        scene.frame_set(f)
        assert abs(prop.rotation_euler.z - z) < 1e-6


def test_linked_object_without_override_is_refused(tmp_path):
    """An object linked straight into the scene (no override) cannot be keyed at all."""
    lib = str(tmp_path / "lib.blend")
    _build_library(lib)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    with bpy.data.libraries.load(lib, link=True) as (_src, dst):
        dst.objects = ["Prop"]
    prop = dst.objects[0]
    bpy.context.scene.collection.objects.link(prop)
    select([], prop)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="linked from another file.*library override"):
        bpy.ops.spline_motion.smooth_rotation(new_action=True)
    assert scene_fingerprint() == before
