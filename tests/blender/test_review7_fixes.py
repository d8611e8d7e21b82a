"""What the seventh new-user review found, measured through Blender (``frame_set``,
``matrix_world``):

- live bakes read "up to date" after edits of a keyed parent's F-curves that change how
  its keys play (interpolation, easing, Back's overshoot, a modifier's settings,
  extrapolation): the child played up to 1.2 L off its path. The inputs fingerprint now
  covers all of it, and Update Bakes brings it back;
- the path's Twist Method (Follow Path orientation) and, with Banking, the scene's Unit
  Scale were not inputs; Time Remapping neither (and baking with it on was blamed on
  drivers): now inputs, and baking with Time Remapping on is refused saying so;
- Smooth Rotation on axis-angle keys whose first key is the identity rewrote its unused
  axis, which Linear extrapolation then played (0.83 off before the keys);
- sparse keys that cannot meet the tolerance were an Info line: a WARNING now, with the
  float32 rounding that decides it.
"""

from __future__ import annotations

import math
import re

import bpy
import numpy as np
import pytest
from mathutils import Euler

import addon
from addon.blender import anim, recipes
from tests.blender.scene_state import scene_fingerprint
from tests.blender.scenes import add_road, polyline_distance, push_down, segment_points, select


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 40
    return scene


def _road():
    return add_road(location=(0.5, -1.0, 0.0), rotation=(0.0, 0.0, 0.4), resolution=64)


def _off_path(ob, road) -> float:
    """Largest distance (over frames 1..40) of ``ob``'s world position from the road."""
    pts = segment_points(road, 20001)
    far = 0.0
    for f in range(1, 41, 3):
        bpy.context.scene.frame_set(f)
        far = max(far, polyline_distance(ob.matrix_world.translation, pts))
    return far


def _parented_car():
    """Add > Empty 'Rig' keyed in location and Z rotation at 1, 20, 40 (Bezier keys);
    an Empty 'Car' parented to it (Ctrl+P) and baked along the road."""
    bpy.ops.object.empty_add(location=(0.0, 0.0, 0.0))
    rig = bpy.context.active_object
    rig.name = "Rig"
    for f, x, rz in ((1, 0.0, 0.0), (20, 1.5, 0.6), (40, 2.0, 1.0)):
        rig.location.x, rig.rotation_euler.z = x, rz
        rig.keyframe_insert("location", index=0, frame=f)
        rig.keyframe_insert("rotation_euler", index=2, frame=f)
    bpy.ops.object.empty_add(location=(3.0, 0.0, 0.0))
    car = bpy.context.active_object
    car.name = "Car"
    select([car], rig)
    assert bpy.ops.object.parent_set(type="OBJECT") == {"FINISHED"}
    road = _road()
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    assert _off_path(car, road) < 1e-5
    return rig, car, road


def _constant(fc):
    for k in fc.keyframe_points:
        k.interpolation = "CONSTANT"


def _back(fc):
    for k in fc.keyframe_points:
        k.interpolation = "BACK"


def _back_amount(fc):
    for k in fc.keyframe_points:
        k.interpolation = "BACK"
    yield
    for k in fc.keyframe_points:
        k.back = 3.0


def _elastic(fc):
    for k in fc.keyframe_points:
        k.interpolation = "ELASTIC"


def _noise_strength(fc):
    fc.modifiers.new("NOISE").strength = 0.5
    yield
    fc.modifiers[0].strength = 2.0


def _linear_extrapolation(fc):
    fc.extrapolation = "LINEAR"


EDITS = [_constant, _back, _back_amount, _elastic, _noise_strength, _linear_extrapolation]


@pytest.mark.parametrize("edit", EDITS, ids=[e.__name__.strip("_") for e in EDITS])
def test_parent_keys_played_differently_make_the_bake_stale(scene, edit):
    rig, car, road = _parented_car()
    fc = anim.channels(rig).find("location", 0)
    steps = edit(fc)
    if steps is not None:  # a setting present when baking, changed after
        next(steps)
        select([car], road)
        assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
        assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.UP_TO_DATE
        next(steps, None)
    assert _off_path(car, road) > 1e-3  # the premise: the car no longer plays on the road
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.CHANGED
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert _off_path(car, road) < 1e-5
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.UP_TO_DATE


def test_twist_method_and_unit_scale_are_inputs(scene):
    rig, car, road = _parented_car()
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve(orientation="FOLLOW") == {"FINISHED"}
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.UP_TO_DATE
    road.data.twist_mode = "Z_UP"
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.CHANGED
    road.data.twist_mode = "MINIMUM"
    assert bpy.ops.spline_motion.bake_along_curve(orientation="BANK") == {"FINISHED"}
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.UP_TO_DATE
    scene.unit_settings.scale_length = 0.1
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.CHANGED


def test_time_remapping_is_refused_and_an_input(scene):
    rig, car, road = _parented_car()
    scene.render.frame_map_old, scene.render.frame_map_new = 100, 150
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.CHANGED
    select([car], road)
    scene.frame_set(scene.frame_current)  # the animated values as the remapped time plays them
    state = scene_fingerprint()
    with pytest.raises(RuntimeError, match=r"Time Remapping is on \(.*Old 100, New 150\)"):
        bpy.ops.spline_motion.bake_along_curve()
    assert scene_fingerprint() == state


def test_axis_angle_identity_first_key_keeps_its_extrapolation(scene):
    """An Empty in Axis Angle mode keyed at 10, 22, 35, 50, the first key the identity
    (angle 0 about Z), Linear extrapolation: beyond the keys it plays as before."""
    scene.frame_start, scene.frame_end = 1, 70
    ob = bpy.data.objects.new("Prop", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "AXIS_ANGLE"
    for f, r in zip((10, 22, 35, 50), ((0, 0, 0), (0.6, 0.2, 1.0), (1.4, -0.3, 2.2), (0.8, 0.9, 3.5))):
        axis, ang = Euler(r).to_quaternion().to_axis_angle()
        ob.rotation_axis_angle = (ang, *axis)
        ob.keyframe_insert("rotation_axis_angle", frame=f)
    for fc in anim.channels(ob):
        fc.extrapolation = "LINEAR"
    frames = [f + s for f in list(range(1, 10)) + list(range(51, 70)) for s in (0.0, 0.5)]

    def played():
        out = []
        for f in frames:
            scene.frame_set(int(f), subframe=f - int(f))
            out.append(np.array(ob.matrix_world, float))
        return np.array(out)

    before = played()
    assert np.abs(before[: 18] - before[:1]).max() > 0.1  # it turns before the first key
    select([], ob)
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    assert np.abs(played() - before).max() < 1e-5
    for f in (10, 22, 35, 50):  # keys hit
        scene.frame_set(f)
        assert math.isfinite(ob.rotation_axis_angle[0])


def test_sparse_keys_short_of_the_tolerance_give_a_warning(scene, capfd):
    """A road with a sharp corner (Vector handles) and a tight tolerance: whole-frame keys
    cannot follow it there; the bake says so as a WARNING, not only in its Info."""
    road = _road()
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.curve.select_all(action="SELECT")
    bpy.ops.curve.subdivide()
    bpy.ops.curve.handle_type_set(type="VECTOR")
    bpy.ops.object.mode_set(mode="OBJECT")
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    select([car], road)
    capfd.readouterr()
    assert bpy.ops.spline_motion.bake_along_curve(key_mode="SPARSE", tolerance_location=1e-6) == {"FINISHED"}
    out = capfd.readouterr().out
    assert re.search(r"Warning: Car: location has a key on every frame where the tolerance 1e-06 cannot be "
                     r"met", out), out


def _tweak(ob, start: int):
    """Push the action down to an NLA strip at ``start`` and edit it in tweak mode."""
    push_down(ob, start, tweak=True)


def _speeds(ob, frames) -> np.ndarray:
    scene = bpy.context.scene
    pts = []
    for f in frames:
        scene.frame_set(f)
        pts.append(np.array(ob.matrix_world.translation, float))
    return np.linalg.norm(np.diff(np.array(pts), axis=0), axis=1)


def test_retime_in_tweak_mode_on_a_moved_strip(scene):
    """An object's location keys at action frames 1..40 on a strip at 51, in tweak mode:
    Retime Motion re-times them (it was refused, the strip said not to cover 1..40) at a
    constant world speed over scene frames 51..90; keys to curve follows them too."""
    scene.frame_start, scene.frame_end = 1, 120
    bpy.ops.mesh.primitive_cube_add(size=0.3)
    cube = bpy.context.active_object
    for f, p in ((1, (0, 0, 0)), (8, (2, 1, 0)), (30, (3, 3, 1)), (40, (5, 3, 2))):
        cube.location = p
        cube.keyframe_insert("location", frame=f)
    _tweak(cube, 51)
    select([], cube)
    assert bpy.ops.spline_motion.retime_motion() == {"FINISHED"}
    steps = _speeds(cube, range(51, 91))
    assert np.ptp(steps) < 2e-2 * steps.mean()  # constant speed (chords of a curved path: within 2 %)
    n = len(bpy.data.objects)
    assert bpy.ops.spline_motion.keys_to_curve() == {"FINISHED"}
    assert len(bpy.data.objects) == n + 1


def test_bone_retime_in_tweak_mode_measures_its_chain_where_the_strip_plays(scene):
    """A bone under a parent keyed in the same action, the action on a strip at 51 in tweak
    mode: the parent's motion is measured at the scene frames the strip plays (before, at
    the action frames: a wrong chain), so the re-timed head moves at a constant world speed."""
    scene.frame_start, scene.frame_end = 1, 120
    bpy.ops.object.armature_add()
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    eb = arm.data.edit_bones
    eb[0].name = "Root"
    hand = eb.new("Hand")
    hand.head, hand.tail, hand.parent = (0.5, 0.0, 1.0), (0.5, 0.0, 1.4), eb["Root"]
    bpy.ops.object.mode_set(mode="POSE")
    root, hand = arm.pose.bones["Root"], arm.pose.bones["Hand"]
    for f, a in ((1, 0.0), (40, 1.2)):
        root.rotation_quaternion = Euler((0.0, 0.0, a)).to_quaternion()
        root.keyframe_insert("rotation_quaternion", frame=f)
    for f, p in ((1, (0, 0, 0)), (10, (1, 0.5, 0)), (40, (2, 2, 1))):
        hand.location = p
        hand.keyframe_insert("location", frame=f)
    _tweak(arm, 51)
    from tests.blender.scenes import select_bones

    select_bones(arm, {"Hand"})
    assert bpy.ops.spline_motion.retime_motion() == {"FINISHED"}
    pts = []
    for f in range(51, 91):
        scene.frame_set(f)
        pts.append(np.array((arm.matrix_world @ hand.matrix).translation, float))
    steps = np.linalg.norm(np.diff(np.array(pts), axis=0), axis=1)
    assert np.ptp(steps) < 2e-2 * steps.mean()


def test_update_after_leaving_tweak_mode_points_to_the_strip(scene):
    """Baked in tweak mode, then tweak mode left: the keys are in the strip, there is no
    active action. Update Bakes (even with Force) skips it saying to tweak the strip; it
    used to read 'edited by hand' and Force made a new action over the strip."""
    road = _road()
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    car.keyframe_insert("location", frame=1)
    car.keyframe_insert("location", frame=40)  # the strip covers the bake's frames 1..40
    _tweak(car, 1)
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    car.animation_data.use_tweak_mode = False
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.IN_STRIP  # not "edited by hand"
    assert not recipes.stale(scene, car, car.spline_motion_bakes[0])
    actions = len(bpy.data.actions)
    state = scene_fingerprint()
    from addon.blender.ops_update import update_bakes

    for force in (False, True):
        out = update_bakes(bpy.context, scene, force=force)
        assert [o.status for o in out] == ["skipped"] and "NLA strip" in out[0].detail and "Tab" in out[0].detail
    assert len(bpy.data.actions) == actions and car.animation_data.action is None
    assert scene_fingerprint() == state


def _strip_move(s):
    s.frame_end += 10
    s.frame_start += 10


def _strip_scale(s):
    s.scale = 1.5


def _strip_influence(s):
    s.use_animated_influence = True
    s.influence = 0.5  # keyed at the current frame by Blender


def _strip_keys(s):
    from addon.blender.recipes import _action_fcurves

    for fc in _action_fcurves(s.action):
        k = fc.keyframe_points[1]
        k.co.y += 0.4
        k.handle_left.y += 0.4
        k.handle_right.y += 0.4


STRIP_EDITS = [_strip_move, _strip_scale, _strip_influence, _strip_keys]


@pytest.mark.parametrize("edit", STRIP_EDITS, ids=[e.__name__.strip("_") for e in STRIP_EDITS])
def test_a_parent_playing_from_nla_strips_is_watched(scene, edit):
    """The parent's keys pushed down to an NLA strip: moving, scaling or re-weighting the
    strip, or editing its keys, moves the child off its path: CHANGED, and Update Bakes
    brings it back (it read up to date, 0.03 to 0.06 L off)."""
    rig, car, road = _parented_car()
    ad = rig.animation_data
    push_down(rig, 1)
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    assert _off_path(car, road) < 1e-5
    edit(ad.nla_tracks[0].strips[0])
    bpy.context.view_layer.update()
    assert _off_path(car, road) > 1e-3
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.CHANGED
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert _off_path(car, road) < 1e-5


def test_an_animated_strip_influence_does_not_flicker_the_state(scene):
    """A strip influence keyed 0.5 -> 1.0: the bake reads up to date at every frame (the
    influence's F-curve is the input, not its value at the current frame)."""
    rig, car, road = _parented_car()
    strip = push_down(rig, 1)
    strip.use_animated_influence = True
    for f, v in ((1, 0.5), (40, 1.0)):
        strip.influence = v
        strip.keyframe_insert("influence", frame=f)
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    for f in (1, 20, 40):
        scene.frame_set(f)
        assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.UP_TO_DATE


def test_axis_angle_zero_axis_first_key_keeps_its_extrapolation(scene):
    scene.frame_start, scene.frame_end = 1, 40
    ob = bpy.data.objects.new("Prop", None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = "AXIS_ANGLE"
    for f, value in ((10, (0.0, 0.0, 0.0, 0.0)), (20, (0.8, 0.3, 0.4, 0.87)), (30, (1.6, 0.0, 1.0, 0.2))):
        ob.rotation_axis_angle = value
        ob.keyframe_insert("rotation_axis_angle", frame=f)
    for fc in anim.channels(ob):
        fc.extrapolation = "LINEAR"

    def played():
        out = []
        for f in list(range(1, 10)) + list(range(31, 40)):
            scene.frame_set(f)
            out.append(np.array(ob.matrix_world, float))
        return np.array(out)

    before = played()
    select([], ob)
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    assert np.abs(played() - before).max() < 1e-5
