"""What the sixth new-user review found, measured through Blender (``frame_set``,
``matrix_world``, ``matrix_basis``, ``fcurve.evaluate``):

- a path hooked to the object it moves (Ctrl+H > Hook to Selected Object, or to an Empty
  parented to it; a hook to a bone under the baked bone): the keys dragged their own path
  and the cube played up to 0.8 off it, reported as a success. Refused now, scene unchanged;
- muted F-curves: Smooth Rotation read the muted keys and wrote keys Blender does not
  play (up to 94 degrees off); Bake Along Curve's refusal blamed drivers. Both refused
  before writing now, naming the muted F-curve or group (a muted group mutes up to 4.3
  only: measured);
- Smooth Rotation on F-curves with Linear extrapolation changed what plays beyond the
  keys (7 to 152 degrees); now the end keys extrapolate as before.
"""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from mathutils import Quaternion, Vector

import addon
from addon.blender import anim
from tests.blender.scene_state import scene_fingerprint
from tests.blender.scenes import add_road, drawn_polyline, polyline_distance, push_down, select, select_bones


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 50
    return scene


def angle(a: Quaternion, b: Quaternion) -> float:
    """Radians between two rotations, accurate for small angles (atan2 of a* b)."""
    d = a.conjugated() @ b
    return 2.0 * math.atan2(Vector((d.x, d.y, d.z)).length, abs(d.w))


# ------------------------------------------------------------------- hooks to the baked
def _road_hooked_to(target, handles: str = "FREE_ALIGN"):
    """Add > Curve > Bezier (subdivided: 3 points, V > ``handles``), Edit Mode, the middle
    point selected, ``target`` selected too: Ctrl+H > Hook to Selected Object."""
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.0, 0.0, 0.0))
    road = bpy.context.active_object
    road.name = "Road"
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.curve.select_all(action="SELECT")
    bpy.ops.curve.subdivide()
    bpy.ops.curve.handle_type_set(type=handles)
    bpy.ops.curve.select_all(action="DESELECT")
    road.data.splines[0].bezier_points[1].select_control_point = True
    target.select_set(True)
    assert bpy.ops.object.hook_add_selob() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    return road


def _cube(location=(5.0, 5.0, 0.0)):
    bpy.ops.mesh.primitive_cube_add(size=0.4, location=location)
    return bpy.context.active_object


def _bake(objects, road):
    select(objects, road)
    return bpy.ops.spline_motion.bake_along_curve()


@pytest.mark.parametrize("handles", ["FREE_ALIGN", "AUTOMATIC"])
def test_path_hooked_to_the_baked_object_is_refused(scene, handles):
    cube = _cube()
    road = _road_hooked_to(cube, handles)
    assert road.modifiers[0].type == "HOOK" and road.modifiers[0].object == cube
    # the premise, in Blender: moving the cube moves the path it would be baked along
    dg = bpy.context.evaluated_depsgraph_get()
    before = [v.co.copy() for v in road.evaluated_get(dg).to_mesh().vertices]
    cube.location.x += 1.0
    bpy.context.view_layer.update()
    after = [v.co.copy() for v in road.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh().vertices]
    assert max((a - b).length for a, b in zip(before, after)) > 0.5
    cube.location.x -= 1.0
    bpy.context.view_layer.update()
    state = scene_fingerprint()
    with pytest.raises(RuntimeError, match=r"the path Road moves with Cube, which this bake moves \(its Hook "
                                           r"modifier '.*' uses Cube\)"):
        _bake([cube], road)
    assert scene_fingerprint() == state


def test_path_hooked_to_an_empty_parented_to_the_baked_object_is_refused(scene):
    cube = _cube()
    bpy.ops.object.empty_add(location=(5.0, 5.0, 1.0))
    empty = bpy.context.active_object
    select([empty], cube)
    assert bpy.ops.object.parent_set(type="OBJECT") == {"FINISHED"}  # Ctrl+P > Object
    for ob in bpy.context.view_layer.objects:
        ob.select_set(False)
    road = _road_hooked_to(empty)
    state = scene_fingerprint()
    with pytest.raises(RuntimeError, match=r"moves with Cube.*uses Empty, whose parent is Cube"):
        _bake([cube], road)
    assert scene_fingerprint() == state


def test_path_hooked_to_another_object_still_bakes_on_the_path(scene):
    """The control: a hook to an Empty that is not baked bakes (the car on the drawn path)."""
    bpy.ops.object.empty_add(location=(0.0, 1.0, 0.0))
    empty = bpy.context.active_object
    for ob in bpy.context.view_layer.objects:
        ob.select_set(False)
    road = _road_hooked_to(empty)
    road.data.resolution_u = 512  # the drawn polyline close to the curve (the bake reads the curve itself)
    empty.location.z += 0.5
    cube = _cube()
    assert _bake([cube], road) == {"FINISHED"}
    drawn = drawn_polyline(road)
    far = 0.0
    for f in (1, 13, 25, 37, 50):
        scene.frame_set(f)
        far = max(far, polyline_distance(cube.matrix_world.translation, drawn))
    assert far < 1e-4  # on the drawn polyline (its chords sag less than 1e-5 at this resolution)


def test_path_hooked_to_a_bone_under_the_baked_bone_is_refused(scene):
    """Pose Mode, bake the bone Root; the road is hooked to Root's child Tip (a Hook
    modifier with the bone as its target): baking Root moves Tip, which moves the road."""
    bpy.ops.object.armature_add(location=(0.0, -3.0, 0.0))
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    eb = arm.data.edit_bones
    eb[0].name = "Root"
    tip = eb.new("Tip")
    tip.head, tip.tail, tip.parent = (0.0, 0.5, 1.0), (0.0, 0.5, 1.5), eb["Root"]
    free = eb.new("Free")
    free.head, free.tail = (1.0, 0.0, 0.0), (1.0, 0.0, 0.5)
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.curve.primitive_bezier_curve_add()
    road = bpy.context.active_object
    road.name = "Road"
    hook = road.modifiers.new("Hook-Tip", "HOOK")
    hook.object, hook.subtarget = arm, "Tip"
    hook.vertex_indices_set([1])  # the first point's control point (handle, point, handle)
    select([], arm)
    bpy.ops.object.mode_set(mode="POSE")
    scene.spline_motion.bake_path = road if isinstance(
        type(scene.spline_motion).bl_rna.properties["bake_path"], bpy.types.PointerProperty) else road.name
    select_bones(arm, {"Root"})
    state = scene_fingerprint()
    with pytest.raises(RuntimeError, match=r"the path Road moves with Armature: Root, which this bake moves "
                                           r"\(its Hook modifier 'Hook-Tip' uses Armature \(Tip\)\)"):
        bpy.ops.spline_motion.bake_along_curve(path="Road")
    assert scene_fingerprint() == state
    select_bones(arm, {"Free"})  # a bone the hook does not follow bakes
    assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}


# ------------------------------------------------------------------- muted F-curves
def _keyed_bone():
    """Add > Armature; the bone keyed in quaternion rotation at 1, 10, 20, 30; selected."""
    bpy.ops.object.armature_add()
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones[0]
    for f, q in ((1, Quaternion()), (10, Quaternion((1, 0, 0), math.radians(90))),
                 (20, Quaternion((1, 0, 0), math.radians(60)) @ Quaternion((0, 0, 1), math.radians(90))),
                 (30, Quaternion((0, 1, 0), math.radians(30)))):
        pb.rotation_quaternion = q
        pb.keyframe_insert("rotation_quaternion", frame=f, group="Bone")  # grouped as the UI does
    select_bones(arm, {"Bone"})
    return arm, pb


def test_smoothing_a_muted_channel_is_refused(scene):
    arm, pb = _keyed_bone()
    fc = anim.channels(arm).find('pose.bones["Bone"].rotation_quaternion', 1)
    fc.mute = True
    pb.rotation_quaternion = Quaternion()  # what the muted X then plays: the static value
    scene.frame_set(10)
    assert abs(pb.rotation_quaternion.x) < 1e-6 < abs(fc.evaluate(10))  # Blender plays no muted keys
    state = scene_fingerprint()
    with pytest.raises(RuntimeError, match=r'rotation_quaternion\[1\] is muted, so Blender would not play'):
        bpy.ops.spline_motion.smooth_rotation()
    assert scene_fingerprint() == state


def test_a_muted_group_is_refused_where_it_mutes_and_smoothed_where_it_plays(scene):
    """Muting a group (``ActionGroup.mute``) mutes its channels up to Blender 4.3; with
    layered actions (4.4 on) they still play. Measured, then: refused where Blender plays
    nothing (scene unchanged), smoothed as any other keys where it plays them."""
    arm, pb = _keyed_bone()
    fc = anim.channels(arm).find('pose.bones["Bone"].rotation_quaternion', 0)
    assert fc.group is not None and fc.group.name == "Bone"
    fc.group.mute = True
    pb.rotation_quaternion = Quaternion((1, 0, 0), 0.5)
    scene.frame_set(10)
    plays = angle(pb.rotation_quaternion, Quaternion((1, 0, 0), math.radians(90))) < 1e-6
    assert plays or angle(pb.rotation_quaternion, Quaternion((1, 0, 0), 0.5)) < 1e-6  # the key, or nothing
    assert plays == (bpy.app.version >= (4, 4, 0))
    if not plays:
        state = scene_fingerprint()
        with pytest.raises(RuntimeError, match=r"is muted \(its group 'Bone' is\)"):
            bpy.ops.spline_motion.smooth_rotation()
        assert scene_fingerprint() == state
        return
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    scene.frame_set(20)
    key = Quaternion((1, 0, 0), math.radians(60)) @ Quaternion((0, 0, 1), math.radians(90))
    assert angle(pb.matrix_basis.to_quaternion(), key) < 1e-5


def test_baking_into_a_muted_location_channel_is_refused_before_writing(scene):
    road = add_road()
    cube = _cube()
    cube.keyframe_insert("location", frame=1)
    anim.channels(cube).find("location", 1).mute = True
    state = scene_fingerprint()
    with pytest.raises(RuntimeError, match=r"the F-curve of location\[1\] is muted"):
        _bake([cube], road)
    assert scene_fingerprint() == state


def test_keys_to_curve_from_muted_keys_is_refused(scene):
    cube = _cube((0.0, 0.0, 0.0))
    for f, x in ((1, 0.0), (10, 2.0), (20, 3.0)):
        cube.location = (x, 0.5 * x, 0.0)
        cube.keyframe_insert("location", frame=f)
    anim.channels(cube).find("location", 0).mute = True
    select([], cube)
    n = len(bpy.data.objects)
    with pytest.raises(RuntimeError, match=r"location\[0\].* is muted: Blender does not play its keys"):
        bpy.ops.spline_motion.keys_to_curve()
    assert len(bpy.data.objects) == n


# ------------------------------------------------------------------- Linear extrapolation
SUB = np.arange(1.0, 50.001, 0.25)


def _played(pb) -> list[Quaternion]:
    scene = bpy.context.scene
    out = []
    for f in SUB:
        scene.frame_set(int(f), subframe=float(f - int(f)))
        out.append(pb.matrix_basis.to_quaternion())
    return out


def _linear_keys(pb, mode: str):
    """Keys at 10, 20, 30, 40 (the third stored as -q in quaternion mode), every F-curve
    set to Linear extrapolation (Channel > Extrapolation Mode > Linear)."""
    pb.rotation_mode = mode
    qs = [Quaternion((0, 0, 1), 0.2), Quaternion((1, 0, 0), 1.0), -Quaternion((0, 1, 0), 1.3),
          Quaternion((0.3, 0.2, 1), 2.0)]
    prev = None
    for f, q in zip((10, 20, 30, 40), qs):
        if mode == "QUATERNION":
            pb.rotation_quaternion = q
            pb.keyframe_insert("rotation_quaternion", frame=f)
        elif mode == "AXIS_ANGLE":
            axis, ang = q.to_axis_angle()
            pb.rotation_axis_angle = (ang, *(2.0 * axis))  # an axis of length 2: Blender normalizes it
            pb.keyframe_insert("rotation_axis_angle", frame=f)
        else:
            e = q.to_euler(mode) if prev is None else q.to_euler(mode, prev)
            prev = e
            pb.rotation_euler = e
            pb.keyframe_insert("rotation_euler", frame=f)
    for fc in anim.channels(pb.id_data):
        fc.extrapolation = "LINEAR"


@pytest.mark.parametrize("mode,key_mode", [("QUATERNION", "EVERY"), ("QUATERNION", "SPARSE"), ("XYZ", "EVERY"),
                                           ("ZXY", "SPARSE"), ("AXIS_ANGLE", "EVERY")])
def test_linear_extrapolation_plays_as_before_beyond_the_keys(scene, mode, key_mode):
    bpy.ops.object.armature_add()
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones[0]
    _linear_keys(pb, mode)
    select_bones(arm, {"Bone"})
    before = _played(pb)
    outside = (SUB < 10) | (SUB > 40)
    far = max(angle(a, b) for a, b in zip(before[:4 * 9], before[1:4 * 9 + 1]))
    assert far > 1e-3  # the premise: it does move beyond the keys
    assert bpy.ops.spline_motion.smooth_rotation(key_mode=key_mode, shortest_turns=mode not in (
        "QUATERNION", "AXIS_ANGLE")) == {"FINISHED"}
    after = _played(pb)
    off = [angle(a, b) for a, b, o in zip(before, after, outside) if o]
    assert max(off) < 1e-5, max(off)
    for f in (10, 20, 30, 40):  # the keys are still hit
        i = int(round((f - 1) * 4))
        assert angle(before[i], after[i]) < 1e-5


def test_first_segment_of_an_every_frame_smoothing_stays_straight(scene):
    """The first key becomes a Bezier key (so that Blender extrapolates along its handle);
    its segment to the next key still plays the straight line between them."""
    bpy.ops.object.armature_add()
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones[0]
    _linear_keys(pb, "QUATERNION")
    select_bones(arm, {"Bone"})
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    for fc in anim.channels(arm):
        kp = fc.keyframe_points
        (x0, y0), (x1, y1) = kp[0].co, kp[1].co
        assert kp[0].interpolation == "BEZIER" and kp[1].interpolation == "LINEAR"
        for u in np.linspace(0.0, 1.0, 9):
            line = y0 + (y1 - y0) * u
            assert abs(fc.evaluate(x0 + u * (x1 - x0)) - line) < 1e-6 * max(1.0, abs(line))


def test_constant_extrapolation_keeps_linear_end_keys(scene):
    """With Constant extrapolation (Blender's default) nothing beyond the keys depends on
    the end keys: they stay Linear, as every smoothed key."""
    arm, pb = _keyed_bone()
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    for fc in anim.channels(arm):
        ipo = {k.interpolation for k in fc.keyframe_points}
        assert ipo == {"LINEAR"}


def test_retime_keeps_what_linear_extrapolation_plays_beyond_the_keys(scene):
    """Retime Motion rewrites the location keys between the first and the last: beyond
    them, Linear extrapolation plays the same positions as before (0.38 and 0.50 off)."""
    cube = _cube((0.0, 0.0, 0.0))
    for f, p in ((10, (0, 0, 0)), (20, (2, 1, 0)), (30, (3, 3, 1)), (40, (5, 3, 2))):
        cube.location = p
        cube.keyframe_insert("location", frame=f)
    for fc in anim.channels(cube):
        fc.extrapolation = "LINEAR"
    select([], cube)

    def played():
        out = []
        for f in SUB:
            scene.frame_set(int(f), subframe=float(f - int(f)))
            out.append(np.array(cube.matrix_world.translation, dtype=float))
        return np.array(out)

    before = played()
    assert bpy.ops.spline_motion.retime_motion() == {"FINISHED"}
    after = played()
    outside = (SUB < 10) | (SUB > 40)
    assert np.linalg.norm(before[outside] - before[outside][:1], axis=1).max() > 1.0  # it moves out there
    assert np.linalg.norm(after[outside] - before[outside], axis=1).max() < 1e-5
    inside = (SUB >= 10) & (SUB <= 40)
    assert np.linalg.norm(after[inside] - before[inside], axis=1).max() > 0.05  # and was re-timed inside


def test_hooked_filled_2d_path_is_refused_for_its_fill(scene):
    """A Bezier circle (Automatic handles), Shape 2D with Fill Mode Both, a point hooked
    to a new Empty that then moves: Blender evaluates it to a filled mesh only. From 4.3
    the refusal names the fill (not Blender 4.2); with Fill Mode None it bakes."""
    bpy.ops.curve.primitive_bezier_circle_add()
    road = bpy.context.active_object
    road.data.dimensions, road.data.fill_mode = "2D", "BOTH"
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.curve.select_all(action="DESELECT")
    road.data.splines[0].bezier_points[1].select_control_point = True
    assert bpy.ops.object.hook_add_newob() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    next(o for o in bpy.data.objects if o.type == "EMPTY").location += Vector((0.3, 0.2, 0.0))
    cube = _cube((3.0, 0.0, 0.0))
    state = scene_fingerprint()
    modern = bpy.app.version >= (4, 3, 0)
    message = r"on a 2D curve with Fill Mode Both.*set Fill Mode to None" if modern else r"Blender 4\.2 does not"
    with pytest.raises(RuntimeError, match=message):
        _bake([cube], road)
    assert scene_fingerprint() == state
    if modern:
        road.data.fill_mode = "NONE"
        assert _bake([cube], road) == {"FINISHED"}


def test_keys_pushed_down_to_an_nla_strip_are_pointed_to(scene):
    arm, _pb = _keyed_bone()
    push_down(arm, 1)
    with pytest.raises(RuntimeError, match=r"no keys on .*NLA strip.*tweak mode"):
        bpy.ops.spline_motion.smooth_rotation()
    bpy.ops.object.mode_set(mode="OBJECT")
    cube = _cube((0.0, 0.0, 0.0))
    for f, x in ((1, 0.0), (10, 2.0)):
        cube.location.x = x
        cube.keyframe_insert("location", frame=f)
    push_down(cube, 1)
    select([], cube)
    with pytest.raises(RuntimeError, match=r"NLA strip.*tweak mode"):
        bpy.ops.spline_motion.retime_motion()


def test_armature_in_object_mode_with_bone_keys_points_to_pose_mode(scene):
    arm, _pb = _keyed_bone()
    bpy.ops.object.mode_set(mode="OBJECT")
    select([], arm)
    with pytest.raises(RuntimeError, match=r"no keys on rotation.*switch to Pose Mode and select the bones"):
        bpy.ops.spline_motion.smooth_rotation()


def test_reports_in_tweak_mode_give_scene_frames(scene, capfd):
    """A bone's action on an NLA strip at frame 11, scale 2, edited in tweak mode: the
    reports name the frames the user sees (scene frames, through the strip, measured with
    Blender's own mapping), the action's frames beside them."""
    arm, pb = _keyed_bone()
    ad = arm.animation_data
    strip = ad.nla_tracks.new().strips.new("Pose", 11, ad.action)
    strip.scale = 2.0
    strip.select = True
    ad.action = None
    ad.use_tweak_mode = True
    seen = [ad.nla_tweak_strip_time_to_scene(f) for f in (1.0, 30.0)]
    assert seen == [11.0, 69.0]
    capfd.readouterr()
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    out = capfd.readouterr().out
    assert "frames 11..69 (action frames 1..30)" in out, out
