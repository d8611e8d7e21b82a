"""Live bakes after the new-user review: bake groups (trains) updated as a whole,
Shift+D copies out of the original's train, fingerprints that see every input, stale
keys of a shrunk range removed.

Every check reads the scene back as Blender plays it (``frame_set`` + evaluated
``matrix_world``) against the independent oracle of ``test_ops_bake`` (own Bezier
evaluation, Gauss-Legendre arc length checked by scipy, Newton projection).
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from addon.blender import anim
from tests.blender.scenes import edit_road, prepare
from tests.blender.scenes import select as _select
from tests.blender.test_ops_bake import FRAMES, Arc, BezierOracle, bezier_path, project, track

SPACING = 0.7
TOL = 1e-4  # path units (the road is ~25 long): distance off the path, error of a gap


@pytest.fixture
def scene(scene):
    return prepare(scene, FRAMES)


def _train(scene, n=3):
    """Cubes (Add menu) standing along the road, baked together with Spacing: Car0 leads."""
    road = bezier_path(scene)
    oracle = BezierOracle(road)
    cars = []
    for k in range(n):
        bpy.ops.mesh.primitive_cube_add(size=0.3, location=tuple(oracle.point(np.array([1.5 - 0.3 * k]))[0]))
        cars.append(bpy.context.active_object)
        cars[-1].name = f"Car{k}"
    _select(cars, road)
    assert bpy.ops.spline_motion.bake_along_curve(spacing=SPACING, start_offset=SPACING * n) == {"FINISHED"}
    return road, cars


def _edit_road(road):
    edit_road(road)
    bpy.context.view_layer.update()


def _along(scene, road, *objects):
    """(max distance off the road, arc lengths (m, frames)) of each object as Blender plays it."""
    bpy.context.view_layer.update()
    oracle = BezierOracle(road)
    arc = Arc(oracle)
    off, s = 0.0, []
    for ob in objects:
        world = track(scene, ob)
        t = project(oracle, world)
        off = max(off, float(np.linalg.norm(oracle.point(t) - world, axis=-1).max()))
        s.append(arc.s(t))
    return off, np.array(s)


def _gaps_ok(scene, road, cars) -> bool:
    """Every car on the road, each exactly SPACING behind the one before, at every frame."""
    off, s = _along(scene, road, *cars)
    return off < TOL and np.abs(s[:-1] - s[1:] - SPACING).max() < TOL


def _keys(ob) -> np.ndarray:
    out = []
    for fc in anim.channels(ob):
        buf = np.empty(2 * len(fc.keyframe_points))
        fc.keyframe_points.foreach_get("co", buf)
        out.append(buf)
    return np.concatenate(out)


# ------------------------------------------------------------------ 1. bake groups
@pytest.mark.parametrize("who", [0, 2])
def test_active_scope_on_one_car_rebakes_the_whole_train_in_its_slots(scene, who):
    road, cars = _train(scene)
    assert _gaps_ok(scene, road, cars)
    _edit_road(road)
    _select([cars[who]], cars[who])
    assert bpy.ops.spline_motion.update_bakes(scope="ACTIVE") == {"FINISHED"}
    assert _gaps_ok(scene, road, cars)


def test_hand_edited_car_keeps_the_whole_train_unless_forced(scene, capfd):
    road, cars = _train(scene)
    fc = anim.channels(cars[0]).find("location", 2)
    fc.keyframe_points[99].co.y += 0.2
    fc.update()
    before = [_keys(c) for c in cars]
    _edit_road(road)
    capfd.readouterr()
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    out = capfd.readouterr()
    text = out.out + out.err
    assert "Car0: skipped (edited by hand" in text and "3 skipped" in text
    assert "Car1: skipped (baked together with Car0, edited by hand" in text
    assert all(np.array_equal(_keys(c), b) for c, b in zip(cars, before))
    assert bpy.ops.spline_motion.update_bakes(force=True) == {"FINISHED"}
    assert _gaps_ok(scene, road, cars)


def test_up_to_date_member_is_rebaked_with_its_group(scene):
    from addon.blender import recipes

    road, cars = _train(scene, 2)
    r1 = cars[1].spline_motion_bakes[0]
    r1.inputs = "stale"  # only the follower is stale: the leader must come along
    _edit_road(road)
    r0 = cars[0].spline_motion_bakes[0]
    r0.inputs = recipes.inputs_fingerprint(scene, cars[0], road, recipes.options_of(r0))  # "up to date"
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert _gaps_ok(scene, road, cars)


# ------------------------------------------------------------------ 2. Shift+D
def test_shift_d_copy_of_the_leader_leaves_the_original_train_alone(scene):
    road, cars = _train(scene, 2)
    _select([cars[0]], cars[0])
    bpy.ops.object.duplicate()
    copy = bpy.context.active_object
    assert copy not in cars
    fc = anim.channels(copy).find("location", 0)  # the copy's action is its own (Shift+D copies actions)
    fc.keyframe_points[30].co.y += 0.5
    fc.update()
    edited = _keys(copy)
    _edit_road(road)
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert _gaps_ok(scene, road, cars)  # the train follows the edited road, gaps exactly SPACING
    assert np.array_equal(_keys(copy), edited)  # the copy's hand edit is kept (it is its own bake now)
    assert copy.spline_motion_bakes[0].bake_id != cars[0].spline_motion_bakes[0].bake_id


def test_shift_d_copy_of_a_follower_bakes_alone_at_the_leaders_place(scene):
    road, cars = _train(scene, 2)
    _select([cars[1]], cars[1])
    bpy.ops.object.duplicate()
    copy = bpy.context.active_object
    _edit_road(road)
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert _gaps_ok(scene, road, cars)
    off, s = _along(scene, road, cars[0], copy)
    assert off < TOL and np.abs(s[0] - s[1]).max() < TOL


# ------------------------------------------------------------------ 3. fingerprint inputs
def _on_road(scene, road, ob) -> bool:
    """The object plays on the road, at constant speed from its start to its end."""
    off, s = _along(scene, road, ob)
    length = Arc(BezierOracle(road)).length
    return off < TOL and np.abs(s[0] - np.linspace(0, length, len(s[0]))).max() < TOL


def _child_of_mover(scene):
    road = bezier_path(scene)
    bpy.ops.object.empty_add(location=(3.0, -2.0, 0.0))
    target = bpy.context.active_object
    target.keyframe_insert("location", frame=FRAMES[0])
    target.location = (0.0, 5.0, 2.0)
    target.keyframe_insert("location", frame=FRAMES[1])
    bpy.ops.mesh.primitive_cube_add(size=0.3)
    ob = bpy.context.active_object
    ob.constraints.new("CHILD_OF").target = target
    _select([ob], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    assert _on_road(scene, road, ob)
    return road, target, ob


def _stale(scene, ob) -> bool:
    from addon.blender import recipes

    bpy.context.view_layer.update()
    return recipes.state(scene, ob, ob.spline_motion_bakes[0]) == recipes.CHANGED


@pytest.mark.parametrize("edit", ["key", "delta", "influence"])
def test_child_of_target_edits_make_the_bake_stale(scene, edit):
    road, target, ob = _child_of_mover(scene)
    if edit == "key":
        fc = anim.channels(target).find("location", 0)
        fc.keyframe_points[-1].co.y = -4.0
        fc.update()
    elif edit == "delta":
        target.delta_location = (0.0, 0.0, 1.0)
    else:
        ob.constraints[0].influence = 0.5
    assert _stale(scene, ob)
    assert not _on_road(scene, road, ob)  # the edit moved it off the road: the stale state is true
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert _on_road(scene, road, ob)


def _follow_path_child(scene):
    road = bezier_path(scene)
    bpy.ops.mesh.primitive_cube_add(size=0.3, location=(3.0, 0.0, 0.0))
    ob = bpy.context.active_object
    _select([ob], road)
    bpy.ops.object.parent_set(type="FOLLOW")  # Ctrl+P > Follow Path: the curve's Path Animation moves it
    bpy.context.view_layer.update()
    _select([ob], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    assert _on_road(scene, road, ob)
    return road, ob


@pytest.mark.parametrize("edit", ["frames", "eval_time_key", "use_path"])
def test_parent_curve_path_animation_edits_make_the_bake_stale(scene, edit):
    road, ob = _follow_path_child(scene)
    d = road.data
    if edit == "frames":
        d.path_duration = 50
    elif edit == "eval_time_key":
        for frame, value in ((FRAMES[0], 0.0), (FRAMES[1], 60.0)):  # key Evaluation Time
            d.eval_time = value
            d.keyframe_insert("eval_time", frame=frame)
    else:
        d.use_path = False
    assert _stale(scene, ob)
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert _on_road(scene, road, ob)


# ------------------------------------------------------------------ 4. a shorter range
def test_shrinking_the_range_removes_the_old_keys_outside_it_and_keeps_the_users(scene):
    road = bezier_path(scene)
    bpy.ops.mesh.primitive_cube_add(size=0.3)
    ob = bpy.context.active_object
    ob.location.x = 5.0
    ob.keyframe_insert("location", index=0, frame=FRAMES[1] + 20)  # the user's key, after the baked range
    _select([ob], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    scene.frame_end = 60
    bpy.context.view_layer.update()
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    frames = {i: _keys_of(ob, "location", i)[:, 0] for i in range(3)}
    assert np.array_equal(frames[0], np.r_[np.arange(1, 61), FRAMES[1] + 20])
    assert np.array_equal(frames[1], np.arange(1, 61)) and np.array_equal(frames[2], np.arange(1, 61))
    world = track(scene, ob)  # frames FRAMES[0]..FRAMES[1]
    end = world[60 - FRAMES[0]]
    assert np.abs(world[60 - FRAMES[0]:, 1:] - end[1:]).max() < 1e-6  # y, z hold at the new end
    oracle = BezierOracle(road)
    assert np.linalg.norm(end - oracle.point(np.array([oracle.domain[1]]))[0]) < TOL


def _keys_of(ob, data_path, index) -> np.ndarray:
    kp = anim.channels(ob).find(data_path, index).keyframe_points
    buf = np.empty(2 * len(kp))
    kp.foreach_get("co", buf)
    return buf.reshape(-1, 2)


# ------------------------------------------------------------------ 5. messages
def test_update_on_alt_d_copies_sharing_an_action_says_what_to_do_there(scene, capfd):
    road = bezier_path(scene)
    bpy.ops.mesh.primitive_cube_add(size=0.3)
    ob = bpy.context.active_object
    _select([ob], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    _select([ob], ob)
    bpy.ops.object.duplicate(linked=True)  # Alt+D: the copy shares the action
    copy = bpy.context.active_object
    assert copy.animation_data.action == ob.animation_data.action
    before = _keys(ob)
    _edit_road(road)
    capfd.readouterr()
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    out = capfd.readouterr()
    text = out.out + out.err
    assert "failed" in text and "make the action single-user" in text and "bake it again with New Action" in text
    assert "turn on New Action" not in text
    assert np.array_equal(_keys(ob), before)  # nothing written
