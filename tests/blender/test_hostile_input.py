"""The hostile-input catalogue: every case through the operators (and the CLI where it
applies) must end in a clear message, never a traceback, with the scene unchanged
bit for bit (``scene_fingerprint``) and no file written."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import bpy
import pytest

import addon
from addon.blender import cli
from addon.blender.ops_common import MAX_FRAMES
from tests.blender.scene_state import scene_fingerprint


@pytest.fixture(autouse=True)
def registered(scene):
    addon.register()
    yield scene
    addon.unregister()


def _link(scene, ob):
    scene.collection.objects.link(ob)
    return ob


def _bezier(scene, pts=((0, 0, 0), (4, 1, 0), (8, 0, 1)), name="Path"):
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("BEZIER")
    sp.bezier_points.add(len(pts) - 1)
    for bp, p in zip(sp.bezier_points, pts):
        bp.co = p
        bp.handle_left_type = bp.handle_right_type = "AUTO"
    return _link(scene, bpy.data.objects.new(name, data))


def _mover(scene, name="Mover"):
    ob = _link(scene, bpy.data.objects.new(name, None))
    ob.location = (1.0, 2.0, 3.0)
    ob.keyframe_insert("location", frame=3)
    return ob


def _select(active, *others):
    for ob in bpy.data.objects:
        ob.select_set(False)
    for ob in (*others, active):
        if ob is not None:
            ob.select_set(True)
    bpy.context.view_layer.objects.active = active


# Each case builds its scene and returns (operator, kwargs, phrase the message must contain).
def case_no_active_object(scene):
    _mover(scene).select_set(True)
    bpy.context.view_layer.objects.active = None
    return bpy.ops.spline_motion.bake_along_curve, {}, ""


def case_non_curve_active(scene):
    mover = _mover(scene)
    mesh = _link(scene, bpy.data.objects.new("Box", bpy.data.meshes.new("Box")))
    _select(mesh, mover)
    return bpy.ops.spline_motion.bake_along_curve, {}, ""


def case_empty_curve(scene):
    data = bpy.data.curves.new("Empty", "CURVE")
    path = _link(scene, bpy.data.objects.new("Empty", data))
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {}, "spline"


def case_one_point_spline(scene):
    path = _bezier(scene, pts=((1, 1, 1),))
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {}, "point"


def case_zero_length_spline(scene):
    path = _bezier(scene, pts=((1, 1, 1),) * 3)
    for bp in path.data.splines[0].bezier_points:
        bp.handle_left_type = bp.handle_right_type = "FREE"
        bp.handle_left = bp.handle_right = (1, 1, 1)
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {}, "length"


def case_nan_coordinates(scene):
    path = _bezier(scene)
    path.data.splines[0].bezier_points[1].co = (math.nan, 0, 0)
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {}, "NaN"


def case_huge_coordinates(scene):
    path = _bezier(scene, pts=((0, 0, 0), (1e30, 1e30, 0), (2e30, 0, 0)))
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {}, "scale the scene"


def case_invalid_nurbs(scene):
    data = bpy.data.curves.new("Bad", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("NURBS")
    sp.points.add(3)  # 4 points
    for i, p in enumerate(sp.points):
        p.co = (i, (i % 2), 0, 1)
    sp.order_u = 4
    sp.use_bezier_u = True  # Bezier mode of order 4 needs a fifth point
    assert sp.valid_message(0)
    path = _link(scene, bpy.data.objects.new("Bad", data))
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {}, sp.valid_message(0)


def case_frame_end_before_start(scene):
    path = _bezier(scene)
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {"use_scene_range": False, "frame_start": 90,
                                                     "frame_end": 10}, "last frame"


def case_ten_million_frames(scene):
    path = _bezier(scene)
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {"use_scene_range": False, "frame_start": 1,
                                                     "frame_end": 10_000_000}, f"{MAX_FRAMES:,}"


def case_ten_million_keyed_frames(scene):
    mover = _mover(scene)
    mover.location = (5, 0, 0)
    mover.keyframe_insert("location", frame=10_000_000)
    mover.location = (9, 1, 0)
    mover.keyframe_insert("location", frame=5_000_000)
    _select(mover)
    return bpy.ops.spline_motion.retime_motion, {}, f"{MAX_FRAMES:,}"


def case_library_linked_object(scene, tmp_path):
    lib_path = tmp_path / "library.blend"
    ob = bpy.data.objects.new("LibMover", None)
    scene.collection.objects.link(ob)
    bpy.data.libraries.write(str(lib_path), {ob}, fake_user=True)
    bpy.data.objects.remove(ob)
    with bpy.data.libraries.load(str(lib_path), link=True) as (src, dst):
        dst.objects = ["LibMover"]
    linked = dst.objects[0]
    scene.collection.objects.link(linked)
    path = _bezier(scene)
    _select(path, linked)
    return bpy.ops.spline_motion.bake_along_curve, {}, "linked"


def case_shared_action(scene):
    a = _mover(scene, "A")
    b = _link(scene, bpy.data.objects.new("B", None))
    b.animation_data_create()
    b.animation_data.action = a.animation_data.action
    if hasattr(b.animation_data, "action_slot"):
        b.animation_data.action_slot = a.animation_data.action_slot
    path = _bezier(scene)
    _select(path, a)
    return bpy.ops.spline_motion.bake_along_curve, {}, "B"


def case_rotation_mode_changed_after_keying(scene):
    ob = _link(scene, bpy.data.objects.new("Spinner", None))
    for f, z in ((1, 0.0), (10, 1.0), (20, 2.5)):
        ob.rotation_euler = (0, 0, z)
        ob.keyframe_insert("rotation_euler", frame=f)
    ob.rotation_mode = "QUATERNION"
    _select(ob)
    return bpy.ops.spline_motion.smooth_rotation, {}, "rotation mode was changed to quaternion"


def case_smooth_without_keys(scene):
    ob = _link(scene, bpy.data.objects.new("Still", None))
    _select(ob)
    return bpy.ops.spline_motion.smooth_rotation, {}, "Still"


def case_retime_one_key(scene):
    _select(_mover(scene))
    return bpy.ops.spline_motion.retime_motion, {}, "key"


def case_keys_to_curve_one_key(scene):
    _select(_mover(scene))
    return bpy.ops.spline_motion.keys_to_curve, {}, "key"


def case_offset_beyond_open_path(scene):
    path = _bezier(scene)
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {"start_offset": 1e6}, "offset"


def case_parent_and_child_both_selected(scene):
    parent = _mover(scene, "Car")
    wheel = _link(scene, bpy.data.objects.new("Wheel", None))
    wheel.parent = parent
    path = _bezier(scene)
    _select(path, parent, wheel)
    return bpy.ops.spline_motion.bake_along_curve, {}, "child of"


def case_follow_under_mirrored_parent(scene):
    rig = _link(scene, bpy.data.objects.new("Rig", None))
    rig.rotation_euler = (0.2, 0.3, 0.4)
    rig.scale = (-1.0, 1.0, 1.0)
    mover = _mover(scene)
    mover.parent = rig
    path = _bezier(scene)
    _select(path, mover)
    return bpy.ops.spline_motion.bake_along_curve, {"orientation": "FOLLOW"}, "mirrors"


def case_follow_under_unevenly_scaled_parent(scene):
    rig = _link(scene, bpy.data.objects.new("Rig", None))
    rig.rotation_euler = (0.2, 0.3, 0.4)
    rig.scale = (2.0, 1.0, 0.5)
    mover = _mover(scene)
    mover.parent = rig
    path = _bezier(scene)
    _select(path, mover)
    return bpy.ops.spline_motion.bake_along_curve, {"orientation": "FOLLOW"}, "unevenly"


def case_follow_with_negative_own_scale(scene):
    mover = _mover(scene)
    mover.scale = (-1.0, 1.0, 1.0)
    path = _bezier(scene)
    _select(path, mover)
    return bpy.ops.spline_motion.bake_along_curve, {"orientation": "FOLLOW"}, "negative"


def case_driver_on_baked_channel(scene):
    mover = _mover(scene)
    drv = mover.driver_add("location", 0).driver
    drv.expression = "12.0"
    path = _bezier(scene)
    _select(path, mover)
    return bpy.ops.spline_motion.bake_along_curve, {}, "driver"


def case_fcurve_modifier_on_baked_channel(scene):
    from addon.blender import anim

    mover = _mover(scene)
    anim.channels(mover).find("location", 0).modifiers.new("NOISE")
    path = _bezier(scene)
    _select(path, mover)
    return bpy.ops.spline_motion.bake_along_curve, {}, "modifiers"


def case_path_with_shape_keys(scene):
    path = _bezier(scene)
    path.shape_key_add(name="Basis")
    raised = path.shape_key_add(name="Raised")
    raised.value = 1.0
    _select(path, _mover(scene))
    return bpy.ops.spline_motion.bake_along_curve, {}, "shape keys"


def case_measure_too_many_samples(scene):
    mover = _mover(scene)
    _select(mover)
    return bpy.ops.spline_motion.measure_motion, {"use_scene_range": False, "frame_start": 1,
                                                  "frame_end": 100_000, "samples_per_frame": 64}, "evaluations"


CASES = [v for k, v in sorted(globals().items()) if k.startswith("case_")]


@pytest.mark.parametrize("build", CASES, ids=[c.__name__[5:] for c in CASES])
def test_operator_refuses_cleanly(registered, build, tmp_path):
    scene = registered
    args = (scene, tmp_path) if "tmp_path" in build.__code__.co_varnames[: build.__code__.co_argcount] else (scene,)
    op, kwargs, phrase = build(*args)
    scene.frame_set(scene.frame_current)  # let Blender apply the animation it has pending first
    before = scene_fingerprint()
    with pytest.raises(RuntimeError) as err:
        op(**kwargs)  # an ERROR report reaches Python as RuntimeError
    message = str(err.value)
    assert "Traceback" not in message, message
    if "poll()" in message:  # refused before running: the operator's poll message
        assert "active object" in message
    else:
        assert message.startswith("Error:") and phrase.lower() in message.lower(), message
    assert scene_fingerprint() == before


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def saved(registered, tmp_path):
    scene = registered
    _bezier(scene, name="Road")
    _mover(scene, "Car")
    path = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def _cli_fails(argv, capsys) -> str:
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code != 0
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert lines and "Traceback" not in err, err
    return lines[-1]


def test_cli_missing_input(tmp_path, capsys):
    line = _cli_fails(["bake", str(tmp_path / "nope.blend"), "--objects", "Car", "--curve", "Road"], capsys)
    assert "nope.blend" in line
    assert not list(tmp_path.iterdir())


def test_cli_corrupt_input(tmp_path, capsys):
    bad = tmp_path / "corrupt.blend"
    bad.write_bytes(b"BLENDER-v300" + bytes(range(256)) * 40)
    before = _digest(bad)
    line = _cli_fails(["bake", str(bad), "--objects", "Car", "--curve", "Road"], capsys)
    assert "corrupt.blend" in line
    assert _digest(bad) == before and sorted(p.name for p in tmp_path.iterdir()) == ["corrupt.blend"]


def test_cli_unwritable_output(saved, capsys):
    before = _digest(saved)
    blocker = saved.parent / "a_file"  # a file where the output's folder should be
    blocker.write_text("not a folder")
    line = _cli_fails(["bake", str(saved), "--objects", "Car", "--curve", "Road", "-o",
                       str(blocker / "out.blend")], capsys)
    assert "out.blend" in line or "a_file" in line
    assert _digest(saved) == before
    assert sorted(p.name for p in saved.parent.iterdir()) == ["a_file", "shot.blend"]


def test_cli_refuses_to_overwrite_input(saved, capsys):
    before = _digest(saved)
    line = _cli_fails(["bake", str(saved), "--objects", "Car", "--curve", "Road", "-o", str(saved)], capsys)
    assert "overwrite" in line
    assert _digest(saved) == before


@pytest.mark.parametrize("argv, phrase", [
    (["bake", "--objects", "Car", "--curve", "Nowhere"], "Nowhere"),
    (["bake", "--objects", "Ghost", "--curve", "Road"], "Ghost"),
    (["bake", "--objects", "Car", "--curve", "Car"], "not a Curve"),
    (["bake", "--objects", "Car", "--curve", "Road", "--frames", "50", "10"], "last frame"),
    (["bake", "--objects", "Car", "--curve", "Road", "--frames", "1", "20000000"], f"{MAX_FRAMES:,}"),
    (["smooth", "--objects", "Car"], "Car"),
    (["bake", "--objects", "Car", "--curve", "Road", "--offset", "-5"], "--offset must be at least 0"),
    (["bake", "--objects", "Car", "--curve", "Road", "--spline", "-1"], "--spline must be"),
    (["bake", "--objects", "Car", "--curve", "Road", "--speed", "inf"], "finite"),
    (["bake", "--objects", "Car", "--curve", "Road", "--ease-in", "-20"], "--ease-in must be at least 0"),
    (["measure", "--object", "Car", "--frames", "1", "3000000"], f"{MAX_FRAMES:,}"),
])
def test_cli_bad_requests(saved, capsys, argv, phrase):
    before = _digest(saved)
    argv = [argv[0], str(saved), *argv[1:]]
    line = _cli_fails(argv, capsys)
    assert phrase.lower() in line.lower(), line
    assert _digest(saved) == before
    assert sorted(p.name for p in saved.parent.iterdir()) == ["shot.blend"]


def test_shared_action_bakes_into_a_new_action_when_asked(registered):
    scene = registered
    case_shared_action(scene)
    a, b = bpy.data.objects["A"], bpy.data.objects["B"]
    scene.frame_set(1)
    b_before = [tuple(b.matrix_world.translation)]
    shared = a.animation_data.action
    assert bpy.ops.spline_motion.bake_along_curve(new_action=True) == {"FINISHED"}
    assert a.animation_data.action != shared and b.animation_data.action == shared
    scene.frame_set(1)
    assert [tuple(b.matrix_world.translation)] == b_before
    scene.frame_set(scene.frame_end)
    assert (a.matrix_world.translation - bpy.data.objects["Path"].matrix_world @ bpy.data.objects["Path"].data.splines[
        0].bezier_points[-1].co).length < 1e-4
