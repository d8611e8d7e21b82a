"""Pose bones: smoothing the quaternion rotation of 60 bones over 2,000 frames (frames
1..2001, a key every 100 frames, sign flips included), against Blender's own ``nla.bake`` of the same
bones (Visual Keying, pose only, a key every frame) in the same run.

- ``nla.bake``: the baseline (it samples what Blender plays: one ``frame_set`` a frame);
- ``smooth_rotation``: the operator on the same selection, a key every frame;
- its time split, the operator's own steps over every bone: checks (``check_target``),
  reading the keys (``FCurveIndex``, ``read_rotation_keys``), computing the keys
  (``compute_keys``) and writing them (``write_planned``: one ``write_channels`` call for
  the armature, with its validation; ``validate_s`` is that validation alone).

Each figure is the best of several runs, each on a freshly built rig (wall time; the CPU
time of the same runs is given as ``cpu_s``, steadier on a shared machine).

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


NLA_RUNS = 3  # nla.bake takes seconds a run
OUR_RUNS = 5


def _best_of(runs: int, setup, fn) -> tuple[float, float, object]:
    """(best wall s, best CPU s, last result) of ``fn(*setup())`` over ``runs`` runs, each
    after a fresh ``setup()`` (not timed)."""
    wall = cpu = float("inf")
    out = None
    for _ in range(runs):
        args = setup()
        w, c = time.perf_counter(), time.process_time()
        out = fn(*args)
        wall, cpu = min(wall, time.perf_counter() - w), min(cpu, time.process_time() - c)
    return wall, cpu, out


OPTS = type("Opts", (), {"method": "CATMULL_ROM", "constant_angular_speed": False, "shortest_turns": False,
                         "key_mode": "EVERY", "key_step": 1, "new_action": False, "tolerance_rotation": 1e-3})()


class _Clock:
    """Wall and CPU seconds of the steps of one run, summed by step name."""

    def __init__(self):
        self.seconds: dict[str, tuple[float, float]] = {}

    def __call__(self, name: str, fn, *args):
        w, c = time.perf_counter(), time.process_time()
        out = fn(*args)
        w, c = time.perf_counter() - w, time.process_time() - c
        old = self.seconds.get(name, (0.0, 0.0))
        self.seconds[name] = (old[0] + w, old[1] + c)
        return out


def _split_once(bpy) -> dict[str, tuple[float, float]]:
    """(wall, CPU) seconds of each step of the operator's pipeline on a fresh rig."""
    from addon.blender import ops_rotation as R
    from addon.blender.bones import selected_bones
    from addon.blender.write import validate

    _scene, arm = _rig(bpy)
    bones = selected_bones(bpy.context)
    clock = _Clock()
    index = clock("read", R.FCurveIndex, arm)
    clock("checks", lambda: [R.check_target(arm, pb, OPTS, index) for pb in bones])
    rks = clock("read", lambda: [R.read_rotation_keys(arm, pb, OPTS, index) for pb in bones])
    plans = clock("compute", lambda: [(pb, *R.compute_keys(arm, pb, OPTS, rk, index)) for pb, rk in zip(bones, rks)])
    keys = [k for _pb, ks, _r, _n in plans for k in ks]
    clock("validate", validate, arm, keys, plans[0][2])
    clock("write", R.write_planned, plans)
    return clock.seconds


def _split(bpy) -> dict[str, tuple[float, float]]:
    """Best (wall, CPU) seconds of each step over OUR_RUNS runs."""
    runs = [_split_once(bpy) for _ in range(OUR_RUNS)]
    return {k: (min(r[k][0] for r in runs), min(r[k][1] for r in runs)) for k in runs[0]}


def run() -> list[Row]:
    import bpy

    from addon.blender import anim
    from addon.blender.bones import selected_bones

    def fresh():
        _rig(bpy)
        assert len(selected_bones(bpy.context)) == BONES
        return ()

    nla, nla_cpu, _ = _best_of(NLA_RUNS, fresh, lambda: bpy.ops.nla.bake(
        frame_start=1, frame_end=FRAMES, only_selected=True, visual_keying=True, bake_types={"POSE"},
        use_current_action=False))
    ours, ours_cpu, result = _best_of(OUR_RUNS, fresh, lambda: bpy.ops.spline_motion.smooth_rotation())
    assert result == {"FINISHED"}
    keys = sum(len(fc.keyframe_points) for fc in anim.channels(bpy.context.active_object))
    split = _split(bpy)
    base, op = "nla.bake (visual keying, pose)", "smooth_rotation (Catmull-Rom)"
    rows = [
        Row(SECTION, base, nla, extra={"cpu_s": round(nla_cpu, 3), "runs": NLA_RUNS}),
        Row(SECTION, op, ours, baseline=base,
            extra={"cpu_s": round(ours_cpu, 3), "cpu_ratio": round(ours_cpu / nla_cpu, 4), "runs": OUR_RUNS,
                   "keys": keys}),
    ]
    for step, name in (("checks", "  checks (editable, key kinds; per bone)"),
                       ("read", "  read keys (F-curve index, evaluators)"),
                       ("compute", "  compute (curves, channel values, keys)"),
                       ("write", "  write (write_channels, one call)")):
        extra = {"cpu_s": round(split[step][1], 4)}
        if step == "write":
            extra["validate_s"] = round(split["validate"][0], 4)
        rows.append(Row(SECTION, name, split[step][0], baseline=op, extra=extra))
    return rows
