"""Live bakes of pose bones: a Bake Along Curve of bones is stored (one recipe per bone,
on the armature object), and Update Bakes, Auto Update, Forget and ``rebake`` follow it.

Read back through Blender only (``frame_set``, the evaluated ``armature.matrix_world @
pose_bone.matrix``), against the path's own Bezier polynomial in float64 (scipy's
quadrature for its length, a dense sampling to project heads on: ``test_bones_bake``).

The rig, as an animator builds it: Add > Armature, moved, rotated and scaled; in Edit
Mode the chain Root -> Mid (connected) -> Tip (free) and a free bone 'Free' under Root;
in Pose Mode Root keyed in rotation at three frames. The path: Add > Curve > Bezier,
rotated and unevenly scaled, a handle lifted; bones picked in Pose Mode, the path named
in Path.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from mathutils import Quaternion

from addon.blender import anim, cli, recipes
from addon.blender.ops_update import update_bakes
from tests.blender import scenes
from tests.blender.test_bones_bake import BezierTruth, check_on_path, make_path, played

F0, F1 = 1, 40
TIP = 'pose.bones["Tip"]'
FREE = 'pose.bones["Free"]'
SPACING = 0.8


@pytest.fixture
def scene(scene):
    return scenes.prepare(scene, (F0, F1))


def make_rig():
    """'Rig' at (1, -2, 0.5), rotated and scaled 1.3, with Root keyed in rotation at 1, 20, 40."""
    return scenes.make_rig(scale=(1.3, 1.3, 1.3), extra=True, root_keys=(
        (1, Quaternion()), (20, Quaternion((1, 0.2, 0), 0.7)), (40, Quaternion((0.2, 1, 0.3), -0.5))))


def bake(names=("Tip",), **kwargs):
    """Path, rig, the bones ``names`` selected in Pose Mode and baked along the path."""
    path = make_path()
    arm = make_rig()
    scenes.select_bones(arm, set(names))
    assert bpy.ops.spline_motion.bake_along_curve(path="Road", **kwargs) == {"FINISHED"}
    return path, arm


def edit_path(path, dx=0.6) -> None:
    """Move the path's last point and its handles (Edit Mode work, done on the data)."""
    bp = path.data.splines[0].bezier_points[1]
    bp.co.x += dx
    bp.handle_left.x += 1.3 * dx
    bp.handle_right.y -= 0.7 * dx


def edit_root_keys(arm, replay: bool = True) -> None:
    """Re-key Root's rotation at frame 20 (as in the Graph Editor: the key and its handles
    move); ``replay``: the pose plays the keys again at the current frame (``frame_set``,
    which sends no depsgraph update to handlers: not before an Auto Update check)."""
    pb = arm.pose.bones["Root"]
    pb.rotation_quaternion = Quaternion((0.3, 0.1, 1.0), 0.9)
    pb.keyframe_insert("rotation_quaternion", frame=20)
    if replay:
        bpy.context.scene.frame_set(bpy.context.scene.frame_current)


def heads(scene, arm, name="Tip"):
    frames = np.arange(F0, F1 + 1)
    return played(scene, arm, name, frames)[0], frames


def on_path(scene, path, arm, name="Tip") -> bool:
    """True when the bone's head plays on ``path`` (1e-5 of its length), frame k at k/N of it."""
    bpy.context.view_layer.update()
    h, frames = heads(scene, arm, name)
    try:
        check_on_path(BezierTruth(path), h, frames)
    except AssertionError:
        return False
    return True


def others(arm, skip=(TIP,)) -> tuple:
    """Every F-curve of the armature's action but the baked bones', bit for bit, and its transform."""
    from tests.blender.scene_state import _fcurve_bytes

    curves = tuple(sorted(_fcurve_bytes(fc) for fc in anim.channels(arm)
                          if not fc.data_path.startswith(tuple(skip))))
    return curves, np.array(arm.matrix_basis, np.float64).tobytes(), tuple(arm.location), tuple(arm.scale)


def key_values(arm, data_path=f"{TIP}.location", index=0) -> np.ndarray:
    kp = anim.channels(arm).find(data_path, index).keyframe_points
    buf = np.empty(2 * len(kp), np.float32)
    kp.foreach_get("co", buf)
    return buf.reshape(-1, 2)


def the_recipe(arm, bone="Tip"):
    (r,) = [r for r in arm.spline_motion_bakes if r.bone == bone]
    return r


# ------------------------------------------------------------------ recording
def test_bone_bake_is_stored_on_the_armature_and_says_nothing_about_not_storing(scene):
    from addon.blender import properties
    from addon.blender.cli import defaults
    from addon.blender.ops_bake import run_bake

    path = make_path()
    arm = make_rig()
    scene.spline_motion.auto_update = True
    warnings = []
    text = run_bake(bpy.context, scene, [arm.pose.bones["Tip"]], path, defaults(properties.bake_props()),
                    warn=warnings.append)
    assert "not stored" not in text and not warnings
    r = the_recipe(arm)
    assert (r.path, r.owner, r.frame_start, r.frame_end) == (path, "Rig", F0, F1)
    assert ['pose.bones["Tip"].location', 0] in recipes.json.loads(r.channels)
    assert recipes.state(scene, arm, r) == recipes.UP_TO_DATE and len(path.spline_motion_bakes) == 0
    scene.frame_set(23)  # scrubbing (Root's keys play another pose) changes nothing the bake read
    assert recipes.state(scene, arm, r) == recipes.UP_TO_DATE
    assert on_path(scene, path, arm)


def test_follow_path_bake_records_its_rotation_channels(scene):
    path, arm = bake(orientation="FOLLOW")
    chans = [tuple(c) for c in recipes.json.loads(the_recipe(arm).channels)]
    assert (f"{TIP}.rotation_quaternion", 3) in chans and (f"{TIP}.location", 2) in chans
    edit_path(path)
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.CHANGED
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert on_path(scene, path, arm)
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.UP_TO_DATE


# ------------------------------------------------------------------ (a) (b) (g) what makes it stale
def _edit_armature(arm):
    arm.location.x += 0.7
    arm.rotation_euler.z -= 0.4


def _edit_rotation_mode(arm):
    arm.rotation_mode = "ZXY"  # the same Euler angles, another order: the armature turns


def _edit_rest(arm):
    """Edit Mode: Tip's rest head moved (its rest matrix changes), back to Pose Mode."""
    bpy.ops.object.mode_set(mode="EDIT")
    tip = arm.data.edit_bones["Tip"]
    tip.head.x += 0.3
    tip.tail.x += 0.3
    bpy.ops.object.mode_set(mode="POSE")


@pytest.mark.parametrize("edit", ["path", "root keys", "armature", "rotation mode", "rest"])
def test_an_edit_makes_the_bake_changed_and_update_brings_the_head_back(scene, edit, capsys):
    path, arm = bake()
    assert on_path(scene, path, arm)
    if edit == "path":
        edit_path(path)
    elif edit == "root keys":
        edit_root_keys(arm)
    elif edit == "armature":
        _edit_armature(arm)
    elif edit == "rotation mode":
        _edit_rotation_mode(arm)
    else:
        _edit_rest(arm)
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.CHANGED
    assert not on_path(scene, path, arm)  # the edit moved the head off the path
    before = others(arm)
    outcomes = update_bakes(bpy.context, scene)
    assert [o.line() for o in outcomes] == ["Rig: Tip: updated (along Road)"]
    bpy.context.view_layer.update()
    h, frames = heads(scene, arm)
    truth = BezierTruth(path)
    off, steps, _s = check_on_path(truth, h, frames)
    with capsys.disabled():
        print(f"\n{edit} edited, Blender {bpy.app.version_string}: off/L {off.max() / truth.length:.2g}, "
              f"step spread/L {(steps.max() - steps.min()) / truth.length:.2g}")
    assert others(arm) == before  # every other bone's F-curves and the armature's transform, bit for bit
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.UP_TO_DATE
    tip = (key_values(arm).tobytes(), key_values(arm, index=2).tobytes())
    assert [o.status for o in update_bakes(bpy.context, scene)] == ["up to date"]
    assert (key_values(arm).tobytes(), key_values(arm, index=2).tobytes()) == tip


def test_a_parent_named_with_a_quote_and_a_backslash_is_read(scene):
    """Bone names are escaped in data paths (``pose.bones["Ro\\"ot\\\\"]``): a parent so
    named still has its keys read."""
    path = make_path()
    arm = make_rig()
    arm.pose.bones["Root"].name = 'Ro"ot\\'
    scenes.select_bones(arm, {"Tip"})
    assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}
    assert any(fc.data_path.startswith('pose.bones["Ro\\"ot\\\\"]') for fc in anim.channels(arm))
    pb = arm.pose.bones['Ro"ot\\']
    pb.rotation_quaternion = Quaternion((0.3, 0.1, 1.0), 0.9)
    pb.keyframe_insert("rotation_quaternion", frame=20)
    scene.frame_set(scene.frame_current)  # the pose plays the keys again: only the keys changed
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.CHANGED
    assert [o.status for o in update_bakes(bpy.context, scene)] == ["updated"]
    assert on_path(scene, path, arm)


def test_edits_that_do_not_move_the_head_leave_it_up_to_date(scene):
    """Other bones (not above Tip) and Tip's own scale are not inputs of its bake."""
    path, arm = bake()
    free = arm.pose.bones["Free"]
    free.location = (0.1, 0.2, 0.3)
    free.keyframe_insert("location", frame=5)
    arm.pose.bones["Tip"].scale = (1.2, 1.2, 1.2)
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.UP_TO_DATE


def test_a_parent_bone_constraint_target_moving_rebakes_under_auto_update(scene):
    """Root copies the rotation of an Empty (Add > Empty); turning the Empty turns the
    chain: the bake reads CHANGED, and under Auto Update follows."""
    path = make_path()
    arm = make_rig()
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.object.empty_add(location=(3.0, 3.0, 0.0))
    handle = bpy.context.active_object
    handle.name = "Handle"
    scenes.select([arm], arm)
    bpy.ops.object.mode_set(mode="POSE")
    c = arm.pose.bones["Root"].constraints.new("COPY_ROTATION")
    c.target, c.mix_mode = handle, "ADD"
    scenes.select_bones(arm, {"Tip"})
    assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}
    handle.rotation_euler.x += 0.5
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.CHANGED
    scene.spline_motion.auto_update = True
    bpy.context.view_layer.update()  # turned on: the stale bake is brought up to date
    assert on_path(scene, path, arm)
    handle.rotation_euler.y -= 0.4
    bpy.context.view_layer.update()  # the handler sees the Empty move
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.UP_TO_DATE
    assert on_path(scene, path, arm)


def test_a_driver_added_on_a_baked_channel_makes_the_update_fail_saying_why(scene):
    path, arm = bake()
    keys = key_values(arm, index=1).copy()
    arm.pose.bones["Tip"].driver_add("location", 1)
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.CHANGED
    (o,) = update_bakes(bpy.context, scene)
    assert o.status == "failed" and 'pose.bones["Tip"].location[1] is driven by a driver' in o.line()
    assert np.array_equal(key_values(arm, index=1), keys)


def test_an_armature_in_edit_mode_waits(scene):
    path, arm = bake()
    edit_path(path)
    bpy.ops.object.mode_set(mode="EDIT")
    (o,) = update_bakes(bpy.context, scene)
    assert o.status == "skipped" and "Rig is in Edit Mode" in o.line()
    bpy.ops.object.mode_set(mode="POSE")
    assert [o.status for o in update_bakes(bpy.context, scene)] == ["updated"]
    assert on_path(scene, path, arm)


# ------------------------------------------------------------------ (c) hand edits
def test_hand_edit_reads_edited_and_is_kept_unless_forced(scene):
    path, arm = bake()
    fc = anim.channels(arm).find(f"{TIP}.location", 1)
    fc.keyframe_points[12].co.y += 0.5
    fc.update()
    edited = key_values(arm, index=1).copy()
    edit_path(path)
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.EDITED
    (o,) = update_bakes(bpy.context, scene)
    assert o.status == "skipped" and "Rig: Tip" in o.line() and "edited by hand" in o.line()
    assert np.array_equal(key_values(arm, index=1), edited)
    assert not on_path(scene, path, arm)
    assert bpy.ops.spline_motion.update_bakes(force=True) == {"FINISHED"}
    assert on_path(scene, path, arm)


# ------------------------------------------------------------------ (d) auto update
def test_auto_update_follows_a_path_edit_and_a_root_key_edit(scene):
    path, arm = bake()
    scene.spline_motion.auto_update = True
    bpy.context.view_layer.update()  # turned on: nothing is stale
    before = others(arm)
    edit_path(path)
    bpy.context.view_layer.update()  # the depsgraph handler re-bakes
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.UP_TO_DATE
    assert on_path(scene, path, arm)
    assert others(arm) == before
    edit_root_keys(arm, replay=False)
    bpy.context.view_layer.update()
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.UP_TO_DATE
    assert on_path(scene, path, arm)
    arm.pose.bones["Root"].location.z += 0.3  # posed in Pose Mode, not keyed (Root's location has no keys)
    bpy.context.view_layer.update()
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.UP_TO_DATE
    assert on_path(scene, path, arm)


# ------------------------------------------------------------------ (e) forget, select path, panel
def test_forget_keeps_the_keys_and_stops_following(scene):
    path, arm = bake()
    keys = key_values(arm).copy()
    assert bpy.ops.spline_motion.select_bake_path(index=0) == {"FINISHED"}
    assert bpy.context.active_object == path
    bpy.context.view_layer.objects.active = arm
    assert bpy.ops.spline_motion.forget_bake(index=0) == {"FINISHED"}
    assert len(arm.spline_motion_bakes) == 0
    edit_path(path)
    assert update_bakes(bpy.context, scene) == []
    assert np.array_equal(key_values(arm), keys)


def test_panel_lists_the_bone_bake(scene):
    from addon.blender import panel
    from tests.blender.test_register import _Layout

    path, arm = bake()
    labels = []

    class Recording(_Layout):
        def label(self, **kw):
            labels.append(kw.get("text"))

    holder = type("Panel", (), {"layout": Recording([])})()
    context = type("Context", (), {"scene": scene, "active_object": arm})()
    panel.SPLINE_MOTION_PT_live.draw(holder, context)
    assert "Bone: Tip" in labels and "State: up to date" in labels
    assert holder.layout.buttons["spline_motion.update_bakes"].bake == the_recipe(arm).bake_id


def test_scopes_and_the_panels_one_bake_update(scene):
    """Scope Selected without the armature leaves its bone bakes; Active (the armature in
    Pose Mode) updates them; the panel's Update of one bake (``bake``) updates that one only."""
    path = make_path()
    arm = make_rig()
    for name in ("Tip", "Free"):  # two separate bakes
        scenes.select_bones(arm, {name})
        assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}
    edit_path(path)
    arm.select_set(False)
    assert bpy.ops.spline_motion.update_bakes(scope="SELECTED") == {"FINISHED"}
    assert {r.bone: recipes.state(scene, arm, r) for r in arm.spline_motion_bakes} == {
        "Tip": recipes.CHANGED, "Free": recipes.CHANGED}
    tip_id = the_recipe(arm, "Tip").bake_id
    assert bpy.ops.spline_motion.update_bakes(scope="ACTIVE", bake=tip_id) == {"FINISHED"}
    assert {r.bone: recipes.state(scene, arm, r) for r in arm.spline_motion_bakes} == {
        "Tip": recipes.UP_TO_DATE, "Free": recipes.CHANGED}
    assert on_path(scene, path, arm, "Tip") and not on_path(scene, path, arm, "Free")
    assert bpy.ops.spline_motion.update_bakes(scope="ACTIVE") == {"FINISHED"}
    assert on_path(scene, path, arm, "Free")


def test_a_renamed_bone_reads_bone_missing_and_is_skipped(scene):
    path, arm = bake()
    keys = key_values(arm).copy()
    arm.pose.bones["Tip"].name = "Hand"  # Blender renames the F-curves' paths too
    edit_path(path)
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.NO_BONE
    (o,) = update_bakes(bpy.context, scene)
    assert o.status == "skipped" and "no longer in the armature" in o.line()
    assert np.array_equal(key_values(arm, 'pose.bones["Hand"].location'), keys)


def test_a_renamed_follower_is_named_as_the_missing_one(scene):
    """A train of Tip and Free; Free renamed: Free's outcome says its bone is gone, Tip's
    that it was baked together with the missing one (review 7 found Tip blamed)."""
    path, arm = bake(("Tip", "Free"), spacing=SPACING, start_offset=2 * SPACING)
    arm.pose.bones["Free"].name = "Spare"
    edit_path(path)
    outcomes = {o.name: o for o in update_bakes(bpy.context, scene)}
    assert {o.status for o in outcomes.values()} == {"skipped"}
    free = next(o for name, o in outcomes.items() if name.endswith("Free"))
    tip = next(o for name, o in outcomes.items() if name.endswith("Tip"))
    assert "its bone is no longer in the armature" in free.detail
    assert tip.detail.startswith("baked together with") and "Free" in tip.detail


def test_a_shift_d_copy_of_the_armature_follows_the_path_too(scene):
    path, arm = bake()
    bpy.ops.object.mode_set(mode="OBJECT")
    scenes.select([arm], arm)
    bpy.ops.object.duplicate()
    copy = bpy.context.active_object
    assert copy != arm and [r.bone for r in copy.spline_motion_bakes] == ["Tip"]
    copy.location.y += 1.5  # the copy moved aside: its bone's keys now put the head elsewhere
    edit_path(path)
    outcomes = {o.name: o.status for o in update_bakes(bpy.context, scene)}
    assert outcomes == {"Rig: Tip": "updated", f"{copy.name}: Tip": "updated"}
    assert on_path(scene, path, arm) and on_path(scene, path, copy)
    assert the_recipe(arm).bake_id != the_recipe(copy).bake_id  # the copy's bake is its own


# ------------------------------------------------------------------ (f) bones baked together
def _gap(scene, path, arm):
    """Path distances (n,) of Tip and Free at every frame, and their distance off the path."""
    truth = BezierTruth(path)
    bpy.context.view_layer.update()
    out = []
    for name in ("Tip", "Free"):
        h, _frames = heads(scene, arm, name)
        off, s, _t = truth.project(h)
        out.append((off.max() / truth.length, s))
    return truth.length, out


def test_two_bones_with_spacing_rebake_as_a_group_in_their_slots(scene):
    path, arm = bake(("Tip", "Free"), spacing=SPACING, start_offset=2 * SPACING)
    tip, free = the_recipe(arm, "Tip"), the_recipe(arm, "Free")
    assert tip.bake_id == free.bake_id and {tip.order, free.order} == {0, 1}
    slots = {r.bone: r.order for r in arm.spline_motion_bakes}
    edit_path(path, dx=0.9)
    before = others(arm, skip=(TIP, FREE))
    scenes.select_bones(arm, {"Tip"})
    outcomes = update_bakes(bpy.context, scene, [arm])
    assert [o.line() for o in outcomes] == ["Rig: Free: updated (along Road)", "Rig: Tip: updated (along Road)"]
    assert {r.bone: r.order for r in arm.spline_motion_bakes} == slots
    assert len({r.bake_id for r in arm.spline_motion_bakes}) == 1
    length, ((off_t, s_t), (off_f, s_f)) = _gap(scene, path, arm)
    assert off_t < 1e-5 and off_f < 1e-5
    lead, follow = (s_t, s_f) if slots["Tip"] == 0 else (s_f, s_t)
    assert np.abs(lead - follow - SPACING).max() < 1e-5 * length  # Spacing apart, in the original order
    assert others(arm, skip=(TIP, FREE)) == before


def test_hand_edit_of_one_bone_keeps_the_whole_group(scene):
    path, arm = bake(("Tip", "Free"), spacing=SPACING, start_offset=2 * SPACING)
    fc = anim.channels(arm).find(f"{FREE}.location", 0)
    fc.keyframe_points[5].co.y += 0.4
    edit_path(path)
    keys = key_values(arm).copy()
    outcomes = {o.name: o for o in update_bakes(bpy.context, scene)}
    assert outcomes["Rig: Free"].status == "skipped" and outcomes["Rig: Tip"].status == "skipped"
    assert "baked together with Rig: Free" in outcomes["Rig: Tip"].line()
    assert np.array_equal(key_values(arm), keys)


def test_a_child_bone_baked_on_its_own_follows_its_rebaked_parent_in_one_update(scene):
    """Free baked along Road; Leaf (a free child of Free) baked along Lane: an edit of Road
    re-bakes Free, which moves Leaf off Lane; the same update re-bakes Leaf too."""
    path = make_path()
    bpy.ops.curve.primitive_bezier_curve_add(location=(-1.0, 2.0, 1.0), rotation=(0.4, 0.0, -0.3))
    lane = bpy.context.active_object
    lane.name = "Lane"
    arm = make_rig()
    bpy.ops.object.mode_set(mode="EDIT")
    leaf = arm.data.edit_bones.new("Leaf")
    leaf.head, leaf.tail = (-0.5, 0.2, 1.2), (-0.5, 0.5, 1.6)
    leaf.parent = arm.data.edit_bones["Free"]
    bpy.ops.object.mode_set(mode="POSE")
    scenes.select_bones(arm, {"Free"})
    assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}
    scenes.select_bones(arm, {"Leaf"})
    assert bpy.ops.spline_motion.bake_along_curve(path="Lane") == {"FINISHED"}
    assert on_path(scene, path, arm, "Free") and on_path(scene, lane, arm, "Leaf")
    edit_path(path)
    assert recipes.state(scene, arm, the_recipe(arm, "Leaf")) == recipes.UP_TO_DATE  # its own inputs: not yet
    lines = [o.line() for o in update_bakes(bpy.context, scene)]
    assert lines == ["Rig: Free: updated (along Road)", "Rig: Leaf: updated (along Lane)"]
    assert on_path(scene, path, arm, "Free") and on_path(scene, lane, arm, "Leaf")


# ------------------------------------------------------------------ refusals, old recipes, the CLI
def test_baking_the_armature_object_with_live_bone_bakes_is_refused(scene):
    from tests.blender.scene_state import scene_fingerprint

    path, arm = bake()
    bpy.ops.object.mode_set(mode="OBJECT")
    scenes.select([arm], arm)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="the bones Tip of Rig move by live bakes"):
        bpy.ops.spline_motion.bake_along_curve(path="Road")
    assert scene_fingerprint() == before and len(arm.spline_motion_bakes) == 1


def test_a_recipe_without_the_bone_field_reads_as_the_objects(scene):
    """A file saved before bone bakes were stored has no ``bone`` in its recipes: they are objects' bakes."""
    from tests.blender.test_bones_bake import BezierTruth as Truth

    path = make_path()
    bpy.ops.object.empty_add(location=(2.0, 0.0, 0.0))
    car = bpy.context.active_object
    car.name = "Car"
    scenes.select([car], path)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    (r,) = car.spline_motion_bakes
    r.property_unset("bone")
    assert not r.is_property_set("bone") and r.bone == "" and recipes.target_of(car, r) == car
    assert recipes.state(scene, car, r) == recipes.UP_TO_DATE
    edit_path(path)
    assert recipes.state(scene, car, r) == recipes.CHANGED
    assert [o.line() for o in update_bakes(bpy.context, scene)] == ["Car: updated (along Road)"]
    frames = np.arange(F0, F1 + 1)
    h = []
    for f in frames:
        scene.frame_set(int(f))
        h.append(np.array(car.matrix_world.translation))
    check_on_path(Truth(path), np.array(h), frames)


def test_scrubbing_leaves_an_object_under_a_keyed_parent_up_to_date(scene):
    """The parent's keyed transform is read from its F-curves, not from the current frame."""
    from tests.blender.scenes import convoy

    road, _car, van = convoy(scene)
    rig = bpy.data.objects["Rig"]
    rig.keyframe_insert("location", frame=F0)
    rig.location.x += 3.0
    rig.keyframe_insert("location", frame=F1)
    scenes.select([van], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    for f in (F0, 17, F1):
        scene.frame_set(f)
        assert recipes.state(scene, van, van.spline_motion_bakes[0]) == recipes.UP_TO_DATE
    key = anim.channels(rig).find("location", 0).keyframe_points[1]
    key.co.y += 1.0
    assert recipes.state(scene, van, van.spline_motion_bakes[0]) == recipes.CHANGED


def test_rebake_cli_brings_a_saved_bone_bake_onto_the_edited_path(scene, tmp_path, capsys):
    path, arm = bake()
    edit_path(path)
    src = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    out = tmp_path / "shot_rebaked.blend"
    capsys.readouterr()
    assert cli.main(["rebake", str(src), "-o", str(out)]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if not x.startswith("Info:")]
    assert lines[0] == "Rig: Tip: updated (along Road)" and lines[1].startswith("saved")
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    path, arm = bpy.data.objects["Road"], bpy.data.objects["Rig"]
    assert recipes.state(scene, arm, the_recipe(arm)) == recipes.UP_TO_DATE
    assert on_path(scene, path, arm)
