"""Bake Along Curve on pose bones, read back through Blender only (``frame_set``, the
evaluated ``armature.matrix_world @ pose_bone.matrix``), against an independent arc
length (scipy's adaptive quadrature of the Bezier polynomial's speed, in float64) and a
dense float64 sampling of the same polynomial for where each head is.

The rig, as an animator builds it: Add > Armature, moved, rotated and scaled; a
three-bone chain made in Edit Mode (Root, Mid connected to it, Tip free under Mid), the
root with rotation keys and the armature object with location keys; the path from Add >
Curve > Bezier, rotated and scaled (unevenly); bones picked in Pose Mode.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from mathutils import Quaternion
from scipy.integrate import quad

import addon
from addon.blender import anim
from tests.blender import scenes
from tests.blender.scene_state import _curve_bytes, _fcurve_bytes, scene_fingerprint

F0, F1 = 1, 60
TIP = 'pose.bones["Tip"]'


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = F0, F1
    return scene


def make_path(scale=(1.8, 0.9, 1.3)):
    """Add > Curve > Bezier, rotated and scaled, with one handle lifted (a 3D path)."""
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.5, 1.0, 0.2), rotation=(0.2, 0.1, 0.6))
    path = bpy.context.active_object
    path.name = "Road"
    path.scale = scale
    path.data.splines[0].bezier_points[1].handle_left.z += 0.7
    return path


def make_rig(scale=(1.3, 1.3, 1.3), moving=True, extra=False):
    """The armature 'Rig' (translated, rotated, scaled) with Root -> Mid (connected) ->
    Tip, Root keyed in rotation at 1, 30, 60, Mid at 1, and (``moving``) the armature
    object keyed in location at 1 and 60; ``extra`` adds a free bone 'Free' under Root.
    Left in Pose Mode."""
    return scenes.make_rig(scale=scale, root_keys=(
        (1, Quaternion()), (30, Quaternion((1, 0.2, 0), 0.7)), (60, Quaternion((0.2, 1, 0.3), -0.5))),
        mid_key=Quaternion((0, 0, 1), 0.3), move_frames=(1, 60) if moving else None, extra=extra)


select_bones = scenes.select_bones


def fingerprint(arm) -> tuple:
    """The scene's fingerprint plus every pose bone's channel values and rest data."""
    bones = tuple((pb.name, tuple(pb.location), tuple(pb.rotation_quaternion), tuple(pb.rotation_euler),
                   tuple(pb.scale), pb.rotation_mode) for pb in arm.pose.bones)
    return scene_fingerprint(), bones


def fcurves(arm, skip: str = "\0") -> dict:
    return {(fc.data_path, fc.array_index): _fcurve_bytes(fc) for fc in anim.channels(arm)
            if not fc.data_path.startswith(skip)}


# ------------------------------------------------------------------ the path's truth
class BezierTruth:
    """The path's first spline in world space as the float64 cubic Bernstein polynomial
    of its stored points and handles: total length by scipy.integrate.quad, and a dense
    sampling to project heads on."""

    def __init__(self, ob, per_segment=20000):
        bps = ob.data.splines[0].bezier_points
        mw = np.array(ob.matrix_world)
        self.segs = []
        for a, b in zip(bps[:-1], bps[1:]):
            ctrl = np.array([a.co, a.handle_right, b.handle_left, b.co], dtype=float)
            self.segs.append(ctrl @ mw[:3, :3].T + mw[:3, 3])
        self.lengths = [quad(lambda u, c=c: np.linalg.norm(self.d(c, u)), 0, 1, epsabs=1e-13, epsrel=1e-13,
                             limit=200)[0] for c in self.segs]
        self.length = float(sum(self.lengths))
        u = np.linspace(0, 1, per_segment)
        pts, us = [], []
        for i, c in enumerate(self.segs):
            pts.append(self.p(c, u))
            us.append(i + u)
        self.dense, self.u = np.concatenate(pts), np.concatenate(us)
        chords = np.linalg.norm(np.diff(self.dense, axis=0), axis=1)
        self.arc = np.concatenate([[0.0], np.cumsum(chords)])
        self.arc *= self.length / self.arc[-1]  # chords of a dense sampling, scaled to the quadrature length

    @staticmethod
    def p(c, u):
        u = np.asarray(u, dtype=float)[..., None]
        return (1 - u) ** 3 * c[0] + 3 * (1 - u) ** 2 * u * c[1] + 3 * (1 - u) * u**2 * c[2] + u**3 * c[3]

    @staticmethod
    def d(c, u):
        u = np.asarray(u, dtype=float)[..., None]
        return 3 * ((1 - u) ** 2 * (c[1] - c[0]) + 2 * (1 - u) * u * (c[2] - c[1]) + u**2 * (c[3] - c[2]))

    def project(self, points):
        """Distance (n,) to the path, arc length (n,) and unit tangent (n, 3) at the foot."""
        dense = self.dense
        near = np.clip(np.linalg.norm(points[:, None] - dense[None], axis=-1).argmin(axis=1), 1, len(dense) - 2)
        best_d, best_s, best_u = np.full(len(points), np.inf), np.zeros(len(points)), np.zeros(len(points))
        for lo in (near - 1, near):
            a, b = dense[lo], dense[lo + 1]
            t = np.clip(np.einsum("ij,ij->i", points - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0, 1)
            dist = np.linalg.norm(a + t[:, None] * (b - a) - points, axis=1)
            better = dist < best_d
            best_d[better] = dist[better]
            best_s[better] = (self.arc[lo] + t * (self.arc[lo + 1] - self.arc[lo]))[better]
            best_u[better] = (self.u[lo] + t * (self.u[lo + 1] - self.u[lo]))[better]
        seg = np.minimum(best_u.astype(int), len(self.segs) - 1)
        tang = np.array([self.d(self.segs[i], uu - i) for i, uu in zip(seg, best_u)])
        return best_d, best_s, tang / np.linalg.norm(tang, axis=1, keepdims=True)


def played(scene, arm, name, frames):
    """Heads (n, 3) and unit Y axes (n, 3) of a bone as Blender plays it."""
    heads, ys = [], []
    for f in frames:
        scene.frame_set(int(f))
        m = np.array(arm.matrix_world @ arm.pose.bones[name].matrix)
        heads.append(m[:3, 3])
        ys.append(m[:3, 1] / np.linalg.norm(m[:3, 1]))
    return np.array(heads), np.array(ys)


def angles(a, b) -> np.ndarray:
    """Angles (n,) between unit vectors (n, 3): the atan2 form, exact near 0 (arccos of the
    dot product is not: float32 axes give arccos(1 - 6e-8) = 3.5e-4)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def check_on_path(truth, heads, frames):
    """On the path to 1e-5 L, even arc-length steps, distance by frame k = k/N of L."""
    off, s, _ = truth.project(heads)
    length = truth.length
    assert off.max() < 1e-5 * length
    floor = float(np.spacing(np.float32(np.abs(heads).max())))
    steps = np.diff(s)
    assert steps.max() - steps.min() < max(1e-5, 2 * floor)
    assert np.abs(s - length * (frames - frames[0]) / (frames[-1] - frames[0])).max() < 1e-5 * length
    return off, steps, s


# ------------------------------------------------------------------ bakes
def test_bone_head_along_a_rotated_scaled_bezier(scene):
    path = make_path()
    arm = make_rig(scale=(1.5, 0.8, 1.2))  # location only: uneven armature scale is fine
    select_bones(arm, {"Tip"})
    others = fcurves(arm, skip=TIP)
    arm_basis = np.array(arm.matrix_basis)
    path_data, path_mw = _curve_bytes(path.data), np.array(path.matrix_world)
    assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}
    frames = np.arange(F0, F1 + 1)
    heads, _ = played(scene, arm, "Tip", frames)
    truth = BezierTruth(path)
    check_on_path(truth, heads, frames)
    chans = anim.channels(arm)
    assert all(len(chans.find(f"{TIP}.location", i).keyframe_points) == len(frames) for i in range(3))
    assert chans.find(f"{TIP}.location", 0).group.name == "Tip"
    assert fcurves(arm, skip=TIP) == others  # every other bone's F-curves and the armature's, bit for bit
    assert chans.find(f"{TIP}.rotation_quaternion", 0) is None  # orientation untouched: no rotation keys
    assert np.array_equal(np.array(arm.matrix_basis), arm_basis)
    assert _curve_bytes(path.data) == path_data and np.array_equal(np.array(path.matrix_world), path_mw)
    assert arm.mode == "POSE" and bpy.context.active_object == arm


ROTATION_PATHS = {"QUATERNION": "rotation_quaternion", "XZY": "rotation_euler", "AXIS_ANGLE": "rotation_axis_angle"}


@pytest.mark.parametrize("mode", list(ROTATION_PATHS))
def test_follow_path_points_the_bone_along_the_tangent(scene, mode):
    path = make_path()
    arm = make_rig()
    arm.pose.bones["Tip"].rotation_mode = mode
    select_bones(arm, {"Tip"})
    others = fcurves(arm, skip=TIP)
    assert bpy.ops.spline_motion.bake_along_curve(path="Road", orientation="FOLLOW") == {"FINISHED"}
    frames = np.arange(F0, F1 + 1)
    heads, ys = played(scene, arm, "Tip", frames)
    truth = BezierTruth(path)
    check_on_path(truth, heads, frames)
    _, _, tangent = truth.project(heads)
    assert angles(ys, tangent).max() < 1e-5  # the bone's length (its Y axis) along the path
    assert len(anim.channels(arm).find(f"{TIP}.{ROTATION_PATHS[mode]}", 0).keyframe_points) == len(frames)
    assert fcurves(arm, skip=TIP) == others


def test_two_bones_of_one_armature_into_a_new_action(scene):
    path = make_path()
    arm = make_rig(extra=True)
    old = arm.animation_data.action
    old_curves = fcurves(arm)
    select_bones(arm, {"Tip", "Free"})
    assert bpy.ops.spline_motion.bake_along_curve(path="Road", new_action=True, spacing=0.5) == {"FINISHED"}
    assert arm.animation_data.action != old and len(bpy.data.actions) == 2  # one copy for both bones
    frames = np.arange(F0, F1 + 1)
    truth = BezierTruth(path)
    tip = truth.project(played(scene, arm, "Tip", frames)[0])
    free = truth.project(played(scene, arm, "Free", frames)[0])
    assert max(tip[0].max(), free[0].max()) < 1e-5 * truth.length
    lead, follow = np.maximum(tip[1], free[1]), np.minimum(tip[1], free[1])
    on = lead > 0.5 + 1e-4  # the follower keeps 0.5 behind along the path, once the leader is that far
    assert on.sum() > 40 and np.abs(lead[on] - follow[on] - 0.5).max() < 1e-5 * truth.length
    assert np.abs(follow[~on]).max() < 1e-4 + 1e-5 * truth.length  # before that it waits at the start
    arm.animation_data.action = old
    if anim.LAYERED:
        arm.animation_data.action_slot = old.slots[0]
    assert fcurves(arm) == old_curves  # the original action as it was


def test_sparse_keys_on_a_bone_with_a_still_chain(scene):
    path = make_path()
    arm = make_rig(moving=False)
    for fc in [fc for fc in anim.channels(arm)]:  # nothing above the bones moves
        anim.channels(arm).remove(fc)
    for pb in arm.pose.bones:
        pb.rotation_quaternion = (1, 0, 0, 0)
    select_bones(arm, {"Tip"})
    tol, rtol = 1e-4, 1e-3
    assert bpy.ops.spline_motion.bake_along_curve(path="Road", key_mode="SPARSE", tolerance_location=tol,
                                                  orientation="FOLLOW", tolerance_rotation=rtol) == {"FINISHED"}
    for channel in ("location", "rotation_quaternion"):
        n = len(anim.channels(arm).find(f"{TIP}.{channel}", 0).keyframe_points)
        assert n < (F1 - F0 + 1) / 3
    frames = np.arange(F0, F1 + 1)
    truth = BezierTruth(path)
    heads, ys = played(scene, arm, "Tip", frames)
    off, s, tangent = truth.project(heads)
    assert angles(ys, tangent).max() < 1.05 * rtol + 1e-5
    assert off.max() < tol + 1e-5 * truth.length
    assert np.abs(s - truth.length * (frames - F0) / (F1 - F0)).max() < 1.05 * tol + 1e-5 * truth.length


def test_cli_bakes_the_named_bones(scene, tmp_path, capsys):
    from addon.blender import cli

    make_path()
    arm = make_rig()
    src, out = tmp_path / "rig.blend", tmp_path / "baked.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    assert cli.main(["bake", str(src), "--objects", "Rig", "Rig", "--bones", "Tip", "--curve", "Road",
                     "-o", str(out)]) == 1
    assert "--bones needs exactly one armature" in capsys.readouterr().err
    assert cli.main(["bake", str(src), "--objects", "Rig", "--bones", "Mid", "--curve", "Road", "-o", str(out)]) == 1
    assert "Rig: Mid is connected to its parent" in capsys.readouterr().err
    assert cli.main(["bake", str(src), "--objects", "Rig", "--bones", "Tip", "--curve", "Road", "--orientation",
                     "follow", "-o", str(out)]) == 0
    assert "Baked Rig: Tip along" in capsys.readouterr().out
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene, arm = bpy.context.scene, bpy.data.objects["Rig"]
    frames = np.arange(F0, F1 + 1)
    heads, ys = played(scene, arm, "Tip", frames)
    truth = BezierTruth(bpy.data.objects["Road"])
    check_on_path(truth, heads, frames)
    assert angles(ys, truth.project(heads)[2]).max() < 1e-5


def test_job_bundle_checks_the_bones_option(scene, tmp_path, capsys):
    from addon.blender import cli

    shot = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(shot))
    argv = ["job-bundle", str(shot), "-o", str(tmp_path / "bundle"), "--task", "bake", "--", "--curve", "Road"]
    assert cli.main([*argv, "--objects", "Rig", "Other", "--bones", "Tip"]) == 1
    assert "--bones needs exactly one armature" in capsys.readouterr().err
    assert not (tmp_path / "bundle").exists()
    assert cli.main([*argv, "--objects", "Rig", "--bones", "Tip"]) == 0
    assert "--bones" in (tmp_path / "bundle" / "template.yaml").read_text()


# ------------------------------------------------------------------ refusals
def _driven(arm):
    fc = arm.pose.bones["Tip"].driver_add("location", 1)
    fc.driver.expression = "0.1"


def _constrained(arm):
    c = arm.pose.bones["Tip"].constraints.new("COPY_ROTATION")
    c.target = bpy.data.objects["Road"]


def _locked_location(arm):
    arm.pose.bones["Tip"].lock_location[2] = True


def _locked_rotation(arm):
    arm.pose.bones["Tip"].lock_rotation[0] = True


def _ik(arm):
    c = arm.pose.bones["Mid"].constraints.new("IK")  # on another bone: it moves the whole chain
    c.target = bpy.data.objects["Road"]


def _uneven(arm):
    arm.scale = (1.5, 0.8, 1.2)
    arm.keyframe_insert("scale", frame=1)


def _shared(arm):
    twin = arm.copy()
    bpy.context.scene.collection.objects.link(twin)


def _with_parent(arm):
    select_bones(arm, {"Tip", "Root"})


def _connected(arm):
    select_bones(arm, {"Mid"})


def _muted(arm):
    """The Tip's location F-curves muted: the keys would be written but not played (refused before writing)."""
    pb = arm.pose.bones["Tip"]
    pb.keyframe_insert("location", frame=1)
    for fc in anim.channels(arm):
        if fc.data_path == f"{TIP}.location":
            fc.mute = True


def _rest_position(arm):
    arm.data.pose_position = "REST"


def _live_baked(arm):
    """The armature object itself baked along a ring (a live bake Update Bakes re-bakes)."""
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.curve.primitive_bezier_circle_add(radius=3.0)
    ring = bpy.context.active_object
    ring.name = "Ring"
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob is arm)
    bpy.context.view_layer.objects.active = arm
    assert bpy.ops.spline_motion.bake_along_curve(path="Ring") == {"FINISHED"}
    assert len(arm.spline_motion_bakes) == 1
    bpy.ops.object.mode_set(mode="POSE")
    select_bones(arm, {"Tip"})


@pytest.mark.parametrize("setup, kwargs, message", [
    (_rest_position, {}, "Rig shows its Rest Position"),
    (_live_baked, {}, "Rig moves by a live bake along Ring, which Update Bakes re-bakes"),
    (None, {"path": "Rig"}, "the path 'Rig' is an armature object"),
    (_connected, {}, "Rig: Mid is connected to its parent"),
    (_driven, {}, r"pose.bones\[\"Tip\"\].location\[1\] is driven by a driver"),
    (_constrained, {}, "Rig: Tip has constraints"),
    (_ik, {}, r"the armature Rig has IK \(Mid: IK\)"),
    (_locked_location, {}, "Rig: Tip has a locked location"),
    (_locked_rotation, {"orientation": "FOLLOW"}, "Rig: Tip has a locked rotation"),
    (_uneven, {"orientation": "FOLLOW"}, "scale unevenly"),
    (_shared, {}, "shares its action"),
    (_with_parent, {}, "Rig: Tip is a child of"),
    (_muted, {}, r"the F-curve of pose.bones\[\"Tip\"\].location\[0\] is muted"),
    (None, {"path": ""}, "in Pose Mode, Bake Along Curve needs the path named in Path"),
    (None, {"path": "Rig"}, "not a Curve or Curves object"),
    (None, {"key_mode": "SPARSE"}, "sparse keys need everything that moves Rig: Tip"),
])
def test_refusals_leave_the_scene_unchanged(scene, setup, kwargs, message):
    make_path()
    arm = make_rig()
    select_bones(arm, {"Tip"})
    if setup is not None:
        setup(arm)
    scene.frame_set(scene.frame_current)
    before = fingerprint(arm)
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.spline_motion.bake_along_curve(**{"path": "Road", **kwargs})
    assert fingerprint(arm) == before


def test_unselected_bones_keep_their_pose(scene):
    """A bake of Tip changes no other bone's evaluated pose at any frame (Mid and Root play as keyed)."""
    make_path()
    arm = make_rig()
    frames = np.arange(F0, F1 + 1, 7)
    before = {n: played(scene, arm, n, frames)[0] for n in ("Root", "Mid")}
    select_bones(arm, {"Tip"})
    assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}
    for n, heads in before.items():
        assert np.array_equal(played(scene, arm, n, frames)[0], heads)


def test_path_property_moves_every_selected_object(scene):
    """Object Mode with Path set: the active object need not be the path; every selected object moves."""
    path = make_path()
    bpy.ops.object.select_all(action="DESELECT")
    movers = []
    for name in ("A", "B"):
        bpy.ops.mesh.primitive_cube_add(location=(3.0, 0.0, 0.0))
        bpy.context.active_object.name = name
        movers.append(bpy.context.active_object)
    movers[0].select_set(True)  # both selected, B active (no curve active: the old rule has no path)
    with pytest.raises(RuntimeError, match="no path: select the objects to move, then the path last"):
        bpy.ops.spline_motion.bake_along_curve()
    assert bpy.ops.spline_motion.bake_along_curve(path="Road") == {"FINISHED"}
    frames = np.arange(F0, F1 + 1)
    truth = BezierTruth(path)
    for ob in movers:
        heads = []
        for f in frames:
            scene.frame_set(int(f))
            heads.append(np.array(ob.matrix_world.translation))
        check_on_path(truth, np.array(heads), frames)
    assert path.animation_data is None  # the path itself is not baked
    for ob in bpy.context.view_layer.objects:  # only the path selected: nothing to move, said so
        ob.select_set(ob is path)
    with pytest.raises(RuntimeError, match="no objects to move: select the objects to move along Road"):
        bpy.ops.spline_motion.bake_along_curve(path="Road")


def test_panel_path_field_hands_the_curve_name_to_the_button(scene):
    """The panel's Path (an object picked in a search field) reaches the operator as the object's name."""
    from addon.blender.properties import copy_to_operator

    path = make_path()
    s = scene.spline_motion
    props = type("OperatorProperties", (), {})()
    props.bl_rna = bpy.ops.spline_motion.bake_along_curve.get_rna_type()
    s.bake_path = path
    copy_to_operator(s, props, "spline_motion.bake_along_curve")
    assert props.path == "Road"
    s.bake_path = None
    copy_to_operator(s, props, "spline_motion.bake_along_curve")
    assert props.path == ""
