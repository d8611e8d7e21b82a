"""Smoothing a whole rig at once: bones keyed on the same frames are computed together (one
array pass for all their curves). Read back through Blender (``frame_set``, the bones'
``matrix_basis``) against the ``splines`` package's spherical Catmull-Rom as the peer, and,
as a regression check beside that oracle, the keys of each bone smoothed alone (one curve
at a time) must be the very same bytes as those written for the whole rig.
"""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
import splines.quaternion as sq
from mathutils import Quaternion

import addon
from addon.blender import anim
from tests.blender import scenes
from tests.blender.scene_state import _fcurve_bytes

KEY_FRAMES = (1, 21, 41, 61, 81)
ARMS = ("ArmL", "ArmR", "Neck", "Spine")  # quaternion bones keyed on KEY_FRAMES
OTHERS = ("Tail", "Head")  # keyed on other frames (Tail) or in Euler mode (Head)


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 100
    return scene


def _keys(seed: int) -> list[Quaternion]:
    """Keys 40..70 degrees apart about random axes, one stored as -q (a sign flip)."""
    rng = np.random.default_rng(seed)
    qs = [Quaternion(rng.normal(size=3), rng.uniform(0.2, 1.0))]
    for _ in KEY_FRAMES[1:]:
        qs.append(qs[-1] @ Quaternion(rng.normal(size=3), math.radians(rng.uniform(40, 70))))
    qs[2] = -qs[2]
    return qs


def make_rig(scene):
    """An armature (moved, turned, scaled) with six bones under a root, keyed as above."""
    bpy.ops.object.armature_add(location=(1.0, -2.0, 0.5))
    arm = bpy.context.active_object
    arm.rotation_euler = (0.3, -0.2, 0.7)
    arm.scale = (1.5, 0.8, 1.2)
    bpy.ops.object.mode_set(mode="EDIT")
    eb = arm.data.edit_bones
    eb[0].name = "Root"
    for i, name in enumerate(ARMS + OTHERS):
        b = eb.new(name)
        b.head, b.tail = (0.2 * i, 0.0, 1.0), (0.2 * i, 0.3, 1.6)
        b.parent = eb["Root"]
    bpy.ops.object.mode_set(mode="POSE")
    pose = arm.pose.bones
    for seed, name in enumerate(ARMS):
        for f, q in zip(KEY_FRAMES, _keys(seed)):
            pose[name].rotation_quaternion = q
            pose[name].keyframe_insert("rotation_quaternion", frame=f)
    for f, q in zip((1, 31, 81), _keys(9)):
        pose["Tail"].rotation_quaternion = q
        pose["Tail"].keyframe_insert("rotation_quaternion", frame=f)
    pose["Head"].rotation_mode = "ZXY"
    for f, e in zip(KEY_FRAMES, ((0, 0, 0), (0.5, 0.1, 0.3), (0.9, -0.4, 0.5), (1.2, 0.3, 0.2), (1.6, 0.5, -0.3))):
        pose["Head"].rotation_euler = e
        pose["Head"].keyframe_insert("rotation_euler", frame=f)
    return arm


def select_bones(arm, names):
    """Select exactly ``names`` (``scenes.select_bones``, without asking the context)."""
    scenes.select_bones(arm, names, check=False)


def fcurves(arm) -> dict:
    return {(fc.data_path, fc.array_index): _fcurve_bytes(fc) for fc in anim.channels(arm)}


def angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angles between the rotations of quaternions a, b (..., 4) (either sign; the atan2 form
    stays exact near 0, where acos of the dot product loses digits)."""
    a = np.asarray(a, dtype=float) / np.linalg.norm(a, axis=-1, keepdims=True)
    b = np.asarray(b, dtype=float) / np.linalg.norm(b, axis=-1, keepdims=True)
    b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -b, b)
    return 4 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


def test_a_rig_smoothed_at_once_plays_the_spherical_catmull_rom_through_each_bones_keys(scene):
    arm = make_rig(scene)
    keyed = {name: [np.array(q) for q in _keys(seed)] for seed, name in enumerate(ARMS)}
    select_bones(arm, ARMS + OTHERS)
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    frames = np.arange(KEY_FRAMES[1], KEY_FRAMES[-2] + 1)  # inner segments: the peer's ends differ
    played = {name: [] for name in ARMS}
    for f in frames:
        scene.frame_set(int(f))
        for name in ARMS:
            played[name].append(np.array(arm.pose.bones[name].matrix_basis.to_quaternion()))
    for name in ARMS:
        q = np.array(keyed[name])
        q = q * np.where(np.cumsum(np.r_[False, np.sum(q[1:] * q[:-1], axis=-1) < 0]) % 2, -1.0, 1.0)[:, None]
        peer = sq.CatmullRom([sq.UnitQuaternion.from_unit_xyzw(x[[1, 2, 3, 0]]) for x in q],
                             grid=list(map(float, KEY_FRAMES)))
        want = np.array([v.wxyz for v in peer.evaluate(frames.astype(float))])
        assert angle(np.array(played[name]), want).max() < 1e-5, name  # float32 keys
        fc = anim.channels(arm).find(f'pose.bones["{name}"].rotation_quaternion', index=0)
        assert len(fc.keyframe_points) == KEY_FRAMES[-1] - KEY_FRAMES[0] + 1  # a key every frame


def test_each_bone_smoothed_alone_writes_the_same_keys_as_the_whole_rig(scene):
    arm = make_rig(scene)
    select_bones(arm, ARMS + OTHERS)
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    together = fcurves(arm)
    alone = {}
    for name in ARMS + OTHERS:
        bpy.ops.object.mode_set(mode="OBJECT")
        bpy.ops.wm.read_factory_settings(use_empty=True)
        addon.register()
        bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 100
        arm = make_rig(bpy.context.scene)
        select_bones(arm, [name])
        assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
        alone.update({k: v for k, v in fcurves(arm).items() if f'"{name}"' in k[0]})
    assert set(alone) == {k for k in together if any(f'"{n}"' in k[0] for n in ARMS + OTHERS)}
    for k, v in alone.items():
        assert together[k] == v, k
