"""Smooth Rotation on unevenly spaced keys (review 4): Catmull-Rom and Smooth (C2) swing
far off the keyed path while hitting every key, so the operator says so (a WARNING; the
keys are still written). The premise is measured in Blender (frame_set); the keys' turn is
mathutils' angle between them. Also the review's messages: B-Spline on Euler keys, the
Rotation Mode as Blender names it, a zero quaternion key on a bone, a bone named twice."""

from __future__ import annotations

import math
import re

import bpy
import numpy as np
import pytest
from mathutils import Quaternion

import addon
from addon.blender import anim, cli
from tests.blender.scenes import select_bones

UNEVEN = (1, 30, 32, 60)  # a quick 90-degree snap between 30 and 32, as in a hit
EVEN = (1, 21, 41, 61)


def snap_keys():
    """The reviewer's keys: 1 and 30 are 40 degrees apart, then a 90-degree snap about X."""
    z = Quaternion((0, 0, 1), math.radians(40))
    return [Quaternion((0, 0, 1), 0.0), z, Quaternion((1, 0, 0), math.radians(90)) @ z,
            Quaternion((1, 0, 0), math.radians(100)) @ Quaternion((0, 0, 1), math.radians(60))]


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 100
    return scene


def keyed_bone(frames, quats):
    """Add > Armature; its bone keyed (Quaternion mode, the default) in Pose Mode, selected."""
    bpy.ops.object.armature_add()
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones[0]
    for f, q in zip(frames, quats):
        pb.rotation_quaternion = q
        pb.keyframe_insert("rotation_quaternion", frame=f)
    select_bones(arm, {pb.name})
    return arm, pb


def keyed_cube(frames, quats):
    """Add > Cube in Quaternion mode, keyed, selected."""
    bpy.ops.mesh.primitive_cube_add()
    ob = bpy.context.active_object
    ob.rotation_mode = "QUATERNION"
    for f, q in zip(frames, quats):
        ob.rotation_quaternion = q
        ob.keyframe_insert("rotation_quaternion", frame=f)
    return ob


def played(scene, owner, f0, f1, step=0.25):
    """The rotations (mathutils) Blender plays for ``owner`` from f0 to f1 every ``step`` frames."""
    out = []
    for f in np.arange(f0, f1 + step / 2, step):
        scene.frame_set(int(math.floor(f)), subframe=float(f - math.floor(f)))
        out.append(owner.matrix_basis.to_quaternion())
    return out


def angle(a, b) -> float:
    """Radians: the angle between the rotations of two quaternions (q and -q alike)."""
    return 2 * math.acos(min(1.0, abs(a.normalized().dot(b.normalized()))))


def turn(qs) -> float:
    """Degrees: the sum of the angles between consecutive rotations."""
    return math.degrees(sum(angle(a, b) for a, b in zip(qs, qs[1:])))


def warnings(capfd) -> list[str]:
    return [line for line in capfd.readouterr().out.splitlines() if line.startswith("Warning:")]


@pytest.mark.parametrize("method", ["CATMULL_ROM", "C2"])
def test_uneven_keys_warn_with_the_worst_segment_and_still_write(scene, capfd, method):
    keys = snap_keys()
    arm, pb = keyed_bone(UNEVEN, keys)
    capfd.readouterr()
    assert bpy.ops.spline_motion.smooth_rotation(method=method) == {"FINISHED"}
    said = warnings(capfd)
    qs = played(scene, pb, 1, 30)
    slerp = math.degrees(angle(keys[0], keys[1]))
    # the premise: Blender plays far more than slerp's 40 degrees over 1..30
    assert abs(slerp - 40.0) < 1e-4 and turn(qs) > 1.5 * slerp
    assert len(said) == 1, said
    m = re.search(r"Armature: Bone: between the keys at frames (\S+) and (\S+) the smoothed rotation turns "
                  r"(\d+) degrees, where the keys turn (\d+) degrees", said[0])
    assert m, said[0]
    assert (m.group(1), m.group(2)) == ("1", "30")
    assert abs(float(m.group(3)) - turn(qs)) <= 0.01 * turn(qs) + 1 and abs(float(m.group(4)) - slerp) <= 1
    assert "add keys" in said[0] and "Squad or Slerp" in said[0]
    # a warning, not a refusal: the keys are written (a key per frame), through the keys
    fc = anim.channels(arm).find('pose.bones["Bone"].rotation_quaternion', 0)
    assert len(fc.keyframe_points) == 60
    for f, q in zip(UNEVEN, keys):
        scene.frame_set(f)
        assert angle(pb.matrix_basis.to_quaternion(), q) < 1e-3


def test_object_warns_by_its_name(scene, capfd):
    ob = keyed_cube(UNEVEN, snap_keys())
    capfd.readouterr()
    assert bpy.ops.spline_motion.smooth_rotation(method="C2") == {"FINISHED"}
    said = warnings(capfd)
    assert len(said) == 1 and said[0].startswith("Warning: Cube: between the keys at frames 1 and 30"), said
    assert turn(played(scene, ob, 1, 30)) > 1.5 * 40


def test_squad_is_told_of_slerp_only(scene, capfd):
    """Squad also turns 39 degrees in 32..60 where the keys turn 22 (measured): the advice
    names Slerp, not Squad itself."""
    keys = snap_keys()
    _arm, pb = keyed_bone(UNEVEN, keys)
    capfd.readouterr()
    assert bpy.ops.spline_motion.smooth_rotation(method="SQUAD") == {"FINISHED"}
    said = warnings(capfd)
    played_turn = turn(played(scene, pb, 32, 60))
    keys_turn = math.degrees(angle(keys[2], keys[3]))
    assert played_turn > 1.5 * keys_turn and played_turn - keys_turn > 10
    assert len(said) == 1 and "frames 32 and 60" in said[0] and "use Slerp" in said[0], said
    assert "Squad or" not in said[0]


@pytest.mark.parametrize("method", ["CATMULL_ROM", "C2", "SQUAD"])
def test_even_keys_do_not_warn(scene, capfd, method):
    keys = snap_keys()
    _arm, pb = keyed_bone(EVEN, keys)
    capfd.readouterr()
    assert bpy.ops.spline_motion.smooth_rotation(method=method) == {"FINISHED"}
    assert warnings(capfd) == []
    for i in range(3):  # the premise: each segment turns close to its keys' angle
        keys_turn = math.degrees(angle(keys[i], keys[i + 1]))
        assert turn(played(scene, pb, EVEN[i], EVEN[i + 1])) < max(1.5 * keys_turn, keys_turn + 10)


def test_slerp_does_not_warn_on_uneven_keys(scene, capfd):
    _arm, pb = keyed_bone(UNEVEN, snap_keys())
    capfd.readouterr()
    assert bpy.ops.spline_motion.smooth_rotation(method="SLERP") == {"FINISHED"}
    assert warnings(capfd) == []
    assert abs(turn(played(scene, pb, 1, 30)) - 40.0) < 0.5  # float32 keys


def test_hold_and_wheel_do_not_warn(scene, capfd):
    """A turntable hold drifts a few degrees (documented), less than the 10-degree margin; a
    wheel keyed Z 0 -> 720 degrees turns twice as keyed: neither is an overshoot."""
    bpy.ops.mesh.primitive_cube_add()
    table = bpy.context.active_object
    for f, a in zip(EVEN, (0, 90, 90, 180)):
        table.rotation_euler = (0, 0, math.radians(a))
        table.keyframe_insert("rotation_euler", index=2, frame=f)
    bpy.ops.mesh.primitive_cylinder_add()
    wheel = bpy.context.active_object
    for f, a in ((1, 0), (40, 400), (80, 720)):
        wheel.rotation_euler = (0, 0, math.radians(a))
        wheel.keyframe_insert("rotation_euler", frame=f)
    table.select_set(True)
    capfd.readouterr()
    assert bpy.ops.spline_motion.smooth_rotation(method="CATMULL_ROM") == {"FINISHED"}
    assert warnings(capfd) == []
    held = Quaternion((0, 0, 1), math.radians(90))
    assert 0.5 < max(math.degrees(angle(q, held)) for q in played(scene, table, 21, 41)) < 10  # it drifts, a little
    assert abs(turn(played(scene, wheel, 1, 80)) - 720) < 1


def test_hold_that_swings_far_warns(scene, capfd):
    """A long hold (3..40) between two quick 90-degree snaps: C2 swings far inside it."""
    x90 = Quaternion((1, 0, 0), math.radians(90))
    _arm, pb = keyed_bone((1, 3, 40, 42), [Quaternion(), x90, x90, Quaternion()])
    capfd.readouterr()
    assert bpy.ops.spline_motion.smooth_rotation(method="C2") == {"FINISHED"}
    said = warnings(capfd)
    stray = max(math.degrees(angle(q, x90)) for q in played(scene, pb, 3, 40))
    assert stray > 10
    m = re.search(r"frames 3 and 40, a hold, the smoothed rotation strays (\d+) degrees from the held", said[0])
    assert len(said) == 1 and m, said
    # the figure is measured on whole frames (and 16 samples per segment): at least what Blender plays
    # on whole frames, at most what it plays at any sub-frame
    on_frames = max(math.degrees(angle(q, x90)) for q in played(scene, pb, 3, 40, step=1.0))
    assert 0.99 * on_frames - 1 <= float(m.group(1)) <= stray + 1


def test_bspline_on_euler_keys_says_it_passes_near_the_keys(scene):
    bpy.ops.object.armature_add()
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones[0]
    pb.rotation_mode = "XYZ"
    for f, a in ((1, 0), (20, 30), (40, 90), (60, 100)):
        pb.rotation_euler = (0, 0, math.radians(a))
        pb.keyframe_insert("rotation_euler", frame=f)
    select_bones(arm, {pb.name})
    with pytest.raises(RuntimeError) as err:
        bpy.ops.spline_motion.smooth_rotation(method="BSPLINE")
    text = str(err.value)
    assert "B-Spline passes near the keys, not through them" in text and "Armature: Bone" in text
    assert "Shortest Turns" in text and "gimbal" not in text
    assert bpy.ops.spline_motion.smooth_rotation(method="BSPLINE", shortest_turns=True) == {"FINISHED"}


def test_changed_mode_is_named_as_blender_shows_it(scene):
    ob = keyed_cube(UNEVEN, snap_keys())
    ob.rotation_mode = "XYZ"
    menu = ob.bl_rna.properties["rotation_mode"].enum_items["XYZ"].name
    assert menu == "XYZ Euler"
    with pytest.raises(RuntimeError, match="quaternion rotation keys, but its Rotation Mode was changed to XYZ Euler:"):
        bpy.ops.spline_motion.smooth_rotation()


def test_zero_quaternion_key_names_the_armature(scene):
    keyed_bone((1, 20), [Quaternion(), Quaternion((0, 0, 1), 1.0)])
    arm = bpy.context.active_object
    fc = anim.channels(arm).find('pose.bones["Bone"].rotation_quaternion', 0)
    for i in range(4):
        kp = anim.channels(arm).find('pose.bones["Bone"].rotation_quaternion', i).keyframe_points[1]
        kp.co[1] = 0.0
    fc.update()
    with pytest.raises(RuntimeError, match="Armature: Bone has a zero quaternion key at frame 20"):
        bpy.ops.spline_motion.smooth_rotation()


@pytest.mark.parametrize("argv, message", [
    (["--objects", "Armature", "--bones", "Bone", "Bone"], "--bones names the bone 'Bone' twice"),
    (["--objects", "Cube", "Cube"], "--objects names the object 'Cube' twice"),
])
def test_cli_name_given_twice(scene, tmp_path, capsys, argv, message):
    keyed_bone(UNEVEN, snap_keys())
    bpy.ops.object.mode_set(mode="OBJECT")
    keyed_cube(UNEVEN, snap_keys())
    path = tmp_path / "rig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    assert cli.main(["smooth", str(path), *argv]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and "channel" not in err, err


def test_cli_reports_the_warning(scene, tmp_path, capsys):
    keyed_cube(UNEVEN, snap_keys())
    path = tmp_path / "cube.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    assert cli.main(["smooth", str(path), "--objects", "Cube", "--method", "c2"]) == 0
    out = capsys.readouterr().out
    assert "WARNING: Cube: between the keys at frames 1 and 30" in out, out
