"""Pose bones: smoothing the quaternion rotation of 60 bones over 2,000 frames (frames
1..2001, a key every 100 frames, sign flips included), against Blender's own ``nla.bake`` of the same
bones (Visual Keying, pose only, a key every frame) in the same run.

- ``nla.bake``: the baseline (it samples what Blender plays: one ``frame_set`` a frame);
- ``smooth_rotation``: the operator on the same selection, a key every frame; its
  time split: reading and computing (``_plan`` for every bone) and writing
  (``write_channels``).

Needs the bpy module.
"""

from __future__ import annotations

import time

import numpy as np

from .timing import Row

BONES = 60
FRAMES = 2001  # 2,000 frames from the first key to the last
KEY_EVERY = 100
SECTION = f"pose bones {BONES} x {FRAMES - 1} frames"


def _rig(bpy):
    """An armature with BONES bones under one root, each with quaternion keys."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import addon

    addon.register()
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, FRAMES
    bpy.ops.object.armature_add()
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    eb = arm.data.edit_bones
    root = eb[0]
    root.name = "Root"
    for i in range(BONES):
        b = eb.new(f"B{i:02d}")
        b.head, b.tail = (0.1 * i, 0.0, 1.0), (0.1 * i, 0.0, 1.5)
        b.parent = root
    bpy.ops.object.mode_set(mode="POSE")
    rng = np.random.default_rng(3)
    from addon.core import quaternion as Q

    chans_frames = np.arange(1, FRAMES + 1, KEY_EVERY, dtype=float)  # 1, 101, ..., 2001
    for i in range(BONES):
        pb = arm.pose.bones[f"B{i:02d}"]
        q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(len(chans_frames), 3)) * 0.6))
        q[rng.random(len(q)) < 0.3] *= -1.0  # sign flips, as keys copied between rigs get them
        for f, qq in zip(chans_frames, q):
            pb.rotation_quaternion = qq
            pb.keyframe_insert("rotation_quaternion", frame=float(f))
    for pb in arm.pose.bones:
        if "select" in pb.bl_rna.properties:
            pb.select = pb.name != "Root"
        else:
            pb.bone.select = pb.name != "Root"
    bpy.context.view_layer.update()
    return scene, arm


def run() -> list[Row]:
    import bpy

    from addon.blender import ops_rotation
    from addon.blender.bones import selected_bones
    from addon.blender.write import write_channels

    scene, arm = _rig(bpy)
    start = time.perf_counter()
    bpy.ops.nla.bake(frame_start=1, frame_end=FRAMES, only_selected=True, visual_keying=True,
                     bake_types={"POSE"}, use_current_action=False)
    nla = time.perf_counter() - start

    scene, arm = _rig(bpy)
    assert len(selected_bones(bpy.context)) == BONES
    start = time.perf_counter()
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    ours = time.perf_counter() - start

    scene, arm = _rig(bpy)  # the split, with the operator's own pieces
    opts = type("Opts", (), {"method": "CATMULL_ROM", "constant_angular_speed": False, "shortest_turns": False,
                             "key_mode": "EVERY", "key_step": 1, "new_action": False, "tolerance_rotation": 1e-3})()
    bones = selected_bones(bpy.context)
    start = time.perf_counter()
    plans = [ops_rotation._plan(arm, opts, pb) for pb in bones]
    plan = time.perf_counter() - start
    start = time.perf_counter()
    for keys, rng, _note in plans:
        write_channels(arm, keys, frame_range=rng)
    write = time.perf_counter() - start
    keys = sum(k.frames.size for keys, _r, _n in plans for k in keys)
    return [
        Row(SECTION, "nla.bake (visual keying, pose)", nla),
        Row(SECTION, "smooth_rotation (Catmull-Rom)", ours, baseline="nla.bake (visual keying, pose)",
            extra={"keys": keys, "read+compute_s": round(plan, 4), "write_s": round(write, 4)}),
    ]
