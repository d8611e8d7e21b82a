"""Operators on pose bones, read back through Blender (frame_set, the evaluated
``matrix_world @ pose_bone.matrix`` and ``pose_bone.matrix_basis``), with mathutils'
slerp as the peer for rotations.

The rig, as an animator builds it: an armature object that is translated, rotated and
scaled (Add > Armature), a three-bone chain made in Edit Mode (Root, Mid connected to
it, Tip), the root with rotation keys; the armature object has keys of its own.
"""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from mathutils import Euler, Matrix, Quaternion

import addon
from addon.blender import anim
from tests.blender import scenes
from tests.blender.scene_state import _fcurve_bytes, scene_fingerprint

KEY_FRAMES = (1, 21, 41, 61, 81)


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 100
    return scene


def axis_quat(axis, deg):
    return Quaternion(axis, math.radians(deg))


def qangle(a, b) -> float:
    """Angle between the rotations of two quaternions (q and -q are the same rotation);
    the atan2 form stays exact near 0, where acos of the dot product loses digits."""
    a = np.array(Quaternion(a).normalized(), dtype=float)
    b = np.array(Quaternion(b).normalized(), dtype=float)
    if a @ b < 0:
        b = -b
    return 4 * math.atan2(np.linalg.norm(a - b), np.linalg.norm(a + b))


def make_rig(scene):
    """The armature 'Rig' (translated, rotated, scaled (1.5, 0.8, 1.2)) with Root -> Mid
    (connected) -> Tip, Root keyed in rotation at 1, 41, 81 and in scale, the armature
    object keyed in location at 1 and 81."""
    return scenes.make_rig(scale=(1.5, 0.8, 1.2), root_keys=(
        (1, Quaternion()), (41, axis_quat((1, 0.2, 0), 40)), (81, axis_quat((0.2, 1, 0.3), -30))),
        move_frames=(1, 81), root_scale_key=True)


def sign_flip_keys():
    """Keys 50..60 degrees apart about slowly turning axes, one stored as -q."""
    qs = [Quaternion()]
    for deg, axis in ((50, (0, 0.2, 1)), (60, (0.1, 0.3, 1)), (55, (0.2, 0.3, 1)), (60, (0.3, 0.2, 1))):
        qs.append(qs[-1] @ axis_quat(axis, deg))
    qs[2] = -qs[2]  # a key stored as -q: Blender interpolates per component and turns the long way
    return qs


def key_mid(arm, keys):
    pb = arm.pose.bones["Mid"]
    for f, q in zip(KEY_FRAMES, keys):
        pb.rotation_quaternion = q
        pb.keyframe_insert("rotation_quaternion", frame=f)


# the middle axes of XZY and ZYX stay far from 90 degrees (gimbal lock)
EULERS = [(0, 0, 0), (0.8, 0.1, 0.3), (1.5, -0.4, 0.5), (2.2, 0.3, 0.2), (2.9, 0.5, -0.3)]


def key_tip(arm, mode="XZY"):
    pb = arm.pose.bones["Tip"]
    pb.rotation_mode = mode
    for f, e in zip(KEY_FRAMES, EULERS):
        pb.rotation_euler = e
        pb.keyframe_insert("rotation_euler", frame=f)
    pb.location = (0.1, 0.0, 0.0)
    pb.keyframe_insert("location", frame=1)


def select_bones(arm, names):
    """Select exactly ``names`` (``scenes.select_bones``)."""
    scenes.select_bones(arm, names, check=False)


def fcurves(arm) -> dict:
    return {(fc.data_path, fc.array_index): _fcurve_bytes(fc) for fc in anim.channels(arm)}


def readback(scene, arm, name, frames):
    """Per frame: the bone's channel rotation (matrix_basis) and its world matrix."""
    basis, world = [], []
    for f in frames:
        scene.frame_set(int(f))
        pb = arm.pose.bones[name]
        basis.append(pb.matrix_basis.to_quaternion())
        world.append(Matrix(arm.matrix_world @ pb.matrix))
    return basis, world


def slerp_through(keys, frames):
    """mathutils slerp through the keys (short way) at whole ``frames``."""
    out = []
    for f in frames:
        i = min(np.searchsorted(KEY_FRAMES, f, side="right") - 1, len(KEY_FRAMES) - 2)
        a, b = Quaternion(keys[i]), Quaternion(keys[i + 1])
        if a.dot(b) < 0:
            b = -b
        out.append(a.slerp(b, (f - KEY_FRAMES[i]) / (KEY_FRAMES[i + 1] - KEY_FRAMES[i])))
    return out


def per_frame(qs):
    return np.array([qangle(a, b) for a, b in zip(qs[:-1], qs[1:])])


def check_smooth(basis, keys, frames, method="CATMULL_ROM"):
    """Keys hit at their frames; SLERP turns as mathutils' slerp every frame; an
    interpolating spline turns at most 10 % faster than the slerp's fastest segment
    (through a corner it runs an arc, longer than the chord) and within 10 % in total."""
    for f, q in zip(KEY_FRAMES, keys):
        assert qangle(basis[f - frames[0]], q) < 1e-5
    ours, slerp = per_frame(basis), per_frame(slerp_through(keys, frames))
    if method == "SLERP":
        assert np.abs(ours - slerp).max() < 5e-5  # angles between float32 quaternions
    assert ours.max() <= 1.1 * slerp.max()
    assert abs(ours.sum() - slerp.sum()) < 0.1 * slerp.sum()


@pytest.mark.parametrize("method", ["CATMULL_ROM", "SLERP", "SQUAD"])
def test_quaternion_bone_with_a_sign_flip(scene, method):
    arm = make_rig(scene)
    keys = sign_flip_keys()
    key_mid(arm, keys)
    key_tip(arm)
    frames = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 1)
    before_basis, before_world = readback(scene, arm, "Mid", frames)
    assert per_frame(before_basis).sum() > 1.5 * per_frame(slerp_through(keys, frames)).sum()  # the flip plays
    other = {k: v for k, v in fcurves(arm).items() if "Mid" not in k[0]}
    tip_world = readback(scene, arm, "Tip", KEY_FRAMES)[1]
    select_bones(arm, {"Mid"})
    assert [pb.name for pb in bpy.context.selected_pose_bones] == ["Mid"]
    assert bpy.ops.spline_motion.smooth_rotation(method=method) == {"FINISHED"}
    basis, world = readback(scene, arm, "Mid", frames)
    check_smooth(basis, keys, frames, method)
    # the world matrix at the keys is what it was (the parent chain and the armature untouched)
    for f in KEY_FRAMES:
        i = f - frames[0]
        assert np.abs(np.array(world[i]) - np.array(before_world[i])).max() < 1e-5
    # the child's world pose at the keys follows (it depends on Mid's keyed orientation only)
    for a, b in zip(readback(scene, arm, "Tip", KEY_FRAMES)[1], tip_world):
        assert np.abs(np.array(a) - np.array(b)).max() < 1e-5
    now = fcurves(arm)
    assert {k: v for k, v in now.items() if "Mid" not in k[0]} == other  # every other F-curve bit for bit
    assert len([fc for fc in anim.channels(arm) if fc.data_path == 'pose.bones["Mid"].rotation_quaternion']) == 4


def test_one_keyed_component_gets_new_channels_in_the_bone_group(scene):
    arm = make_rig(scene)
    pb = arm.pose.bones["Mid"]
    for f, x in ((1, 0.0), (41, 1.0), (81, 3.0)):  # keys on X only: W stays 1, Blender normalizes
        pb.rotation_quaternion = (1.0, x, 0.0, 0.0)
        pb.keyframe_insert("rotation_quaternion", index=1, frame=f)
    select_bones(arm, {"Mid"})
    assert bpy.ops.spline_motion.smooth_rotation(method="SLERP") == {"FINISHED"}
    path = 'pose.bones["Mid"].rotation_quaternion'
    chans = anim.channels(arm)
    made = chans.find(path, 0)
    assert made is not None and made.group is not None and made.group.name == "Mid"
    assert chans.find(path, 2) is None and chans.find(path, 3) is None  # the turn is about X only
    basis = readback(scene, arm, "Mid", (1, 21, 41, 81))[0]
    for q, angle in zip(basis, (0.0, None, 2 * math.atan(1.0), 2 * math.atan(3.0))):
        if angle is not None:
            assert qangle(q, Quaternion((1, 0, 0), angle)) < 1e-5
    assert qangle(basis[1], Quaternion((1, 0, 0), math.atan(1.0))) < 1e-5  # halfway: the slerp


@pytest.mark.parametrize("mode", ["XZY", "ZYX"])
def test_euler_bone_keeps_keyed_values(scene, mode):
    arm = make_rig(scene)
    key_tip(arm, mode)
    select_bones(arm, {"Tip"})
    before = scene_fingerprint()
    other = {k: v for k, v in fcurves(arm).items() if k[0] != 'pose.bones["Tip"].rotation_euler'}
    assert bpy.ops.spline_motion.smooth_rotation(method="SLERP") == {"FINISHED"}
    assert scene_fingerprint() != before
    chans = anim.channels(arm)
    path = 'pose.bones["Tip"].rotation_euler'
    for f, e in zip(KEY_FRAMES, EULERS):  # the keyed Euler values themselves
        assert np.abs([chans.find(path, i).evaluate(f) - e[i] for i in range(3)]).max() < 1e-6
    frames = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 1)
    keys = [Euler(e, mode).to_quaternion() for e in EULERS]
    basis = readback(scene, arm, "Tip", frames)[0]
    for f, q in zip(KEY_FRAMES, keys):
        assert qangle(basis[f - frames[0]], q) < 1e-5
    ours, slerp = per_frame(basis), per_frame(slerp_through(keys, frames))
    assert np.abs(ours - slerp).max() < 5e-5  # SLERP through the keys is the slerp (float32 quaternions)
    assert {k: v for k, v in fcurves(arm).items() if k[0] != path} == other


def test_all_selected_bones_in_one_run_into_a_new_action(scene):
    arm = make_rig(scene)
    keys = sign_flip_keys()
    key_mid(arm, keys)
    key_tip(arm)
    old = arm.animation_data.action
    old_curves = fcurves(arm)
    select_bones(arm, {"Mid", "Tip", "Root"})
    assert bpy.ops.spline_motion.smooth_rotation(new_action=True) == {"FINISHED"}
    new = arm.animation_data.action
    assert new != old and len(bpy.data.actions) == 2
    frames = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 1)
    check_smooth(readback(scene, arm, "Mid", frames)[0], keys, frames)
    root = readback(scene, arm, "Root", (1, 41, 81))[0]
    for q, want in zip(root, (Quaternion(), axis_quat((1, 0.2, 0), 40), axis_quat((0.2, 1, 0.3), -30))):
        assert qangle(q, want) < 1e-5
    # the original action is as it was
    arm.animation_data.action = old
    if anim.LAYERED:
        arm.animation_data.action_slot = old.slots[0]
    assert fcurves(arm) == old_curves


def test_shared_action_is_refused_and_nothing_changes(scene):
    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    twin = arm.copy()  # a second rig playing the same action
    scene.collection.objects.link(twin)
    select_bones(arm, {"Mid"})
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="shares its action"):
        bpy.ops.spline_motion.smooth_rotation()
    assert scene_fingerprint() == before


def test_bone_without_rotation_keys_is_named(scene):
    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    select_bones(arm, {"Mid", "Tip"})
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="Rig: Tip has no keys on rotation_quaternion"):
        bpy.ops.spline_motion.smooth_rotation()
    assert scene_fingerprint() == before


def test_bake_in_pose_mode_needs_the_path_named(scene):
    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    select_bones(arm, {"Mid"})
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="Error: in Pose Mode, Bake Along Curve needs the path named in Path"):
        bpy.ops.spline_motion.bake_along_curve()
    assert scene_fingerprint() == before


TIP_KEYS = ((1, (0.0, 0.0, 0.0)), (11, (0.3, 0.1, 0.0)), (41, (0.9, -0.2, 0.4)), (51, (1.0, 0.3, 0.6)),
            (81, (0.4, 0.8, 1.0)))


def key_tip_location(arm):
    pb = arm.pose.bones["Tip"]
    for f, loc in TIP_KEYS:
        pb.location = loc
        pb.keyframe_insert("location", frame=f)


def heads(scene, arm, name, frames):
    out = []
    for f in frames:
        scene.frame_set(int(f))
        out.append(np.array(arm.matrix_world @ arm.pose.bones[name].head))
    return np.array(out)


def bezier_points(ob, per_segment=400):
    """World points of a Bezier curve object's first spline: the cubic Bernstein form of
    its stored points and handles, in float64 (mathutils' interpolate_bezier is float32)."""
    bps = ob.data.splines[0].bezier_points
    mw = np.array(ob.matrix_world)
    u = np.linspace(0.0, 1.0, per_segment)[:, None]
    pts = []
    for a, b in zip(bps[:-1], bps[1:]):
        p0, p1, p2, p3 = (np.array(v, dtype=float) for v in (a.co, a.handle_right, b.handle_left, b.co))
        seg = (1 - u) ** 3 * p0 + 3 * (1 - u) ** 2 * u * p1 + 3 * (1 - u) * u**2 * p2 + u**3 * p3
        pts.append(seg if not pts else seg[1:])
    local = np.concatenate(pts)
    return local @ mw[:3, :3].T + mw[:3, 3]


def project(points, dense, arc):
    """Distance (n,) from each point to the polyline ``dense`` (m, 3) and the arc length
    (n,) of its foot (on the segments next to the nearest vertex)."""
    near = np.clip(np.linalg.norm(points[:, None] - dense[None], axis=-1).argmin(axis=1), 1, len(dense) - 2)
    best_d, best_s = np.full(len(points), np.inf), np.zeros(len(points))
    for lo in (near - 1, near):
        a, b = dense[lo], dense[lo + 1]
        u = np.clip(np.einsum("ij,ij->i", points - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0, 1)
        d = np.linalg.norm(a + u[:, None] * (b - a) - points, axis=1)
        better = d < best_d
        best_d[better] = d[better]
        best_s[better] = (arc[lo] + u * (arc[lo + 1] - arc[lo]))[better]
    return best_d, best_s


def test_keys_to_curve_and_retime_a_bone_head(scene):
    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    key_tip_location(arm)
    key_frames = [f for f, _ in TIP_KEYS]
    keyed = heads(scene, arm, "Tip", key_frames)  # through the armature, the rest pose and the moving chain
    other = {k: v for k, v in fcurves(arm).items() if k[0] != 'pose.bones["Tip"].location'}
    arm_basis = np.array(arm.matrix_basis)
    select_bones(arm, {"Tip"})
    assert bpy.ops.spline_motion.keys_to_curve() == {"FINISHED"}
    path = bpy.data.objects["Tip Path"]
    assert bpy.context.active_object == arm and arm.mode == "POSE"
    cos = np.array([np.array(path.matrix_world @ bp.co) for bp in path.data.splines[0].bezier_points])
    assert np.abs(cos - keyed).max() < 1e-5
    assert bpy.ops.spline_motion.retime_motion() == {"FINISHED"}
    frames = np.arange(1, 82)
    got = heads(scene, arm, "Tip", frames)
    assert np.abs(got[[0, -1]] - keyed[[0, -1]]).max() < 1e-5
    dense = bezier_points(path, 4000)  # the path through the keyed heads, with its arc length
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    length = arc[-1]
    off, s_got = project(got, dense, arc)
    assert off.max() < 1e-5 * length  # every frame's head on the path
    assert np.abs(s_got - length * (frames - 1) / 80).max() < 1e-5 * length  # distance by frame k is k/N of L
    assert {k: v for k, v in fcurves(arm).items() if k[0] != 'pose.bones["Tip"].location'} == other
    assert np.array_equal(np.array(arm.matrix_basis), arm_basis)


def test_connected_bone_refuses_location_work(scene):
    arm = make_rig(scene)
    pb = arm.pose.bones["Mid"]
    for f, x in ((1, 0.0), (41, 1.0)):
        pb.location = (x, 0.0, 0.0)
        pb.keyframe_insert("location", frame=f)
    select_bones(arm, {"Mid"})
    before = scene_fingerprint()
    for op in ("retime_motion", "keys_to_curve"):
        with pytest.raises(RuntimeError, match="Rig: Mid is connected to its parent"):
            getattr(bpy.ops.spline_motion, op)()
    assert scene_fingerprint() == before


def test_measure_the_active_bone_head(scene):
    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    key_tip(arm)
    scene.frame_start, scene.frame_end = 1, 81
    heads = []
    for f in range(1, 82):  # the head through the armature object, the rest pose and the animated chain
        scene.frame_set(f)
        heads.append(np.array(arm.matrix_world @ arm.pose.bones["Tip"].head))
    steps = np.linalg.norm(np.diff(heads, axis=0), axis=1)
    assert steps.min() > 0.0  # the head moves (the root and Mid turn, the armature object moves)
    select_bones(arm, {"Tip"})
    arm.data.bones.active = arm.data.bones["Tip"]
    assert bpy.ops.spline_motion.measure_motion(key_speed=True) == {"FINISHED"}
    s = scene.spline_motion
    assert s.measured_object == "Rig: Tip"
    assert abs(s.measured_length - steps.sum()) < 1e-5 * steps.sum()
    fps = scene.render.fps / scene.render.fps_base
    assert abs(s.measured_speed_max - steps.max() * fps) < 1e-5 * steps.max() * fps
    fc = anim.channels(arm).find('pose.bones["Tip"]["speed"]')
    assert fc is not None and abs(fc.evaluate(41) - steps[39] * fps) < 1e-4 * steps[39] * fps
    assert anim.channels(arm).find('["speed"]') is None  # nothing on the armature object itself


def test_cli_measures_a_bone(scene, tmp_path, capsys):
    from addon.blender import cli

    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    heads = []
    for f in (1, 2, 3):
        scene.frame_set(f)
        heads.append(np.array(arm.matrix_world @ arm.pose.bones["Tip"].head))
    src = tmp_path / "rig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    assert cli.main(["measure", str(src), "--object", "Rig", "--bone", "Tip", "--frames", "1", "3"]) == 0
    out = capsys.readouterr().out
    length = float(out.split("length ")[1].split(",")[0])
    assert "Rig: Tip (head), frames 1..3" in out
    assert abs(length - np.linalg.norm(np.diff(heads, axis=0), axis=1).sum()) < 1e-6


def test_cli_retimes_a_bone(scene, tmp_path, capsys):
    from addon.blender import cli

    arm = make_rig(scene)
    key_tip_location(arm)
    keyed = heads(scene, arm, "Tip", [f for f, _ in TIP_KEYS])
    src, out = tmp_path / "rig.blend", tmp_path / "retimed.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    assert cli.main(["retime", str(src), "--objects", "Rig", "Rig", "--bones", "Tip", "--output", str(out)]) == 1
    assert "--bones needs exactly one armature" in capsys.readouterr().err
    assert cli.main(["retime", str(src), "--objects", "Rig", "--bones", "Tip", "--output", str(out)]) == 0
    assert "Rig: Tip: length" in capsys.readouterr().out
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene, arm = bpy.context.scene, bpy.data.objects["Rig"]
    got = heads(scene, arm, "Tip", np.arange(1, 82))
    assert np.abs(got[[0, -1]] - keyed[[0, -1]]).max() < 1e-5
    steps = np.linalg.norm(np.diff(got, axis=0), axis=1)
    assert steps.max() < 1.01 * steps.mean()  # even spacing (chords of a gently curved path)


def test_sparse_bone_keys_stay_within_tolerance(scene):
    arm = make_rig(scene)
    keys = sign_flip_keys()
    key_mid(arm, keys)
    select_bones(arm, {"Mid"})
    frames = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 1)
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    dense = readback(scene, arm, "Mid", frames)[0]
    for i in range(4):  # the original keys again (only those: the smoothed ones are dropped), then sparse
        anim.channels(arm).find('pose.bones["Mid"].rotation_quaternion', i).keyframe_points.clear()
    key_mid(arm, keys)
    tol = math.radians(0.05)
    assert bpy.ops.spline_motion.smooth_rotation(key_mode="SPARSE", tolerance_rotation=tol) == {"FINISHED"}
    path = 'pose.bones["Mid"].rotation_quaternion'
    n_keys = len(anim.channels(arm).find(path, 0).keyframe_points)
    assert n_keys < len(frames) / 2
    sparse = readback(scene, arm, "Mid", frames)[0]
    assert max(qangle(a, b) for a, b in zip(sparse, dense)) < 1.05 * tol


def test_sparse_retime_needs_a_still_parent_chain(scene):
    arm = make_rig(scene)  # the root turns: the Tip's map moves
    key_tip_location(arm)
    select_bones(arm, {"Tip"})
    scene.frame_set(scene.frame_current)  # the channels as the keys play them (measuring sets frames)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="sparse keys need Rig: Tip's parent to stand still"):
        bpy.ops.spline_motion.retime_motion(key_mode="SPARSE")
    assert scene_fingerprint() == before
    for fc in [fc for fc in anim.channels(arm) if not fc.data_path.startswith('pose.bones["Tip"]')]:
        anim.channels(arm).remove(fc)  # nothing above the tip moves now
    arm.location = (1.0, -2.0, 0.5)
    for pb in arm.pose.bones:
        pb.rotation_quaternion = (1, 0, 0, 0)
    keyed = heads(scene, arm, "Tip", [f for f, _ in TIP_KEYS])
    assert bpy.ops.spline_motion.retime_motion(key_mode="SPARSE", tolerance_location=1e-4) == {"FINISHED"}
    got = heads(scene, arm, "Tip", np.arange(1, 82))
    assert np.abs(got[[0, -1]] - keyed[[0, -1]]).max() < 1e-5
    steps = np.linalg.norm(np.diff(got, axis=0), axis=1)
    assert np.abs(steps - steps.mean()).max() < 0.05 * steps.mean()


def test_driven_bone_rotation_is_refused(scene):
    arm = make_rig(scene)
    key_mid(arm, sign_flip_keys())
    fc = arm.pose.bones["Mid"].driver_add("rotation_quaternion", 1)
    fc.driver.expression = "0.1"
    select_bones(arm, {"Mid"})
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="driven by a driver"):
        bpy.ops.spline_motion.smooth_rotation()
    assert scene_fingerprint() == before


def test_cli_smooths_the_named_bones(scene, tmp_path, capsys):
    from addon.blender import cli

    arm = make_rig(scene)
    keys = sign_flip_keys()
    key_mid(arm, keys)
    key_tip(arm)
    src, out = tmp_path / "rig.blend", tmp_path / "smoothed.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    other = {k: v for k, v in fcurves(arm).items() if "Mid" not in k[0]}
    assert cli.main(["smooth", str(src), "--objects", "Rig", "--bones", "Nope", "--output", str(out)]) == 1
    assert "Rig has no bone named 'Nope'" in capsys.readouterr().err
    assert cli.main(["smooth", str(src), "--objects", "Rig", "--bones", "Mid", "--output", str(out)]) == 0
    assert "Rig: Mid (rotation_quaternion" in capsys.readouterr().out
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene, arm = bpy.context.scene, bpy.data.objects["Rig"]
    frames = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 1)
    check_smooth(readback(scene, arm, "Mid", frames)[0], keys, frames)
    assert {k: v for k, v in fcurves(arm).items() if "Mid" not in k[0]} == other
