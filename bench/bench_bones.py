"""Pose bones: smoothing the quaternion rotation of 60 bones over 2,000 frames (frames
1..2001, a key every 100 frames, sign flips included), against Blender's own ``nla.bake`` of the same
bones (Visual Keying, pose only, a key every frame) in the same run.

- ``nla.bake``: the baseline (it samples what Blender plays: one ``frame_set`` a frame);
- ``smooth_rotation``: the operator on the same selection, a key every frame;
- its time split, the operator's own steps over every bone: checks (``check_target``),
  reading the keys (``FCurveIndex``, ``read_rotation_keys``), computing the keys
  (``compute_all``: bones keyed on the same frames in one array pass) and writing them
  (``write_planned``: one ``write_channels`` call for the armature, with its validation;
  ``validate_s`` is that validation alone).

Each figure is the best of several runs, each on a freshly built rig, in rounds (each round
runs nla.bake, the operator, its split and the floor in turn, so that all see the same load on
a shared machine): wall time, and the CPU time of the same runs as ``cpu_s``; the operator's row
gives how many times faster than nla.bake it is on both (``x_faster_wall``, ``x_faster_cpu``).
The write floor is Blender's least work for the same keys: ``keyframe_points.add`` and
``foreach_set("co")`` alone into the same F-curves (the write adds the interpolation, Blender's
automatic handles, ``handles_recalc``, and the checks).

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


ROUNDS = 3  # each round: nla.bake once, the operator OUR_RUNS times, the split and the write floor once
OUR_RUNS = 2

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


def _timed(fn) -> tuple[float, float, object]:
    """(wall s, CPU s, result) of one call of ``fn``."""
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w, time.process_time() - c, out


def _split_once(bpy) -> dict[str, tuple[float, float]]:
    """(wall, CPU) seconds of each step of the operator's pipeline on a fresh rig, and of
    Blender's floor for the same keys: ``keyframe_points.add`` and ``foreach_set("co")`` alone
    into the same F-curves (emptied first, not timed)."""
    from addon.blender import anim
    from addon.blender import ops_rotation as R
    from addon.blender.bones import selected_bones
    from addon.blender.write import validate

    _scene, arm = _rig(bpy)
    bones = selected_bones(bpy.context)
    clock = _Clock()
    index = clock("read", R.FCurveIndex, arm)
    clock("checks", lambda: [R.check_target(arm, pb, OPTS, index) for pb in bones])
    targets = clock("read", lambda: [(arm, pb, R.read_rotation_keys(arm, pb, OPTS, index), index) for pb in bones])
    plans = clock("compute", R.compute_all, OPTS, targets)
    keys = [k for _pb, ks, _r, _n in plans for k in ks]
    clock("validate", validate, arm, keys, plans[0][2])
    clock("write", R.write_planned, plans)
    chans = anim.channels(arm)
    fcurves = [chans.find(k.data_path, k.index) for k in keys]
    cos = [np.stack([k.frames, k.values], axis=-1).astype(np.float32).ravel() for k in keys]
    for fc in fcurves:
        fc.keyframe_points.clear()

    def floor():
        for fc, co in zip(fcurves, cos):
            fc.keyframe_points.add(co.size // 2)
            fc.keyframe_points.foreach_set("co", co)

    clock("floor", floor)
    return clock.seconds


def _best(runs: list[tuple[float, float]]) -> tuple[float, float]:
    """(best wall, best CPU) of (wall, CPU) pairs."""
    return min(r[0] for r in runs), min(r[1] for r in runs)


def run() -> list[Row]:
    import bpy

    from addon.blender import anim
    from addon.blender.bones import selected_bones

    def fresh():
        _rig(bpy)
        assert len(selected_bones(bpy.context)) == BONES

    nla, ours, splits = [], [], []
    keys = 0
    for _ in range(ROUNDS):  # in turn, so that both see the same load on a shared machine
        fresh()
        nla.append(_timed(lambda: bpy.ops.nla.bake(
            frame_start=1, frame_end=FRAMES, only_selected=True, visual_keying=True, bake_types={"POSE"},
            use_current_action=False))[:2])
        for _ in range(OUR_RUNS):
            fresh()
            w, c, result = _timed(lambda: bpy.ops.spline_motion.smooth_rotation())
            assert result == {"FINISHED"}
            ours.append((w, c))
            keys = sum(len(fc.keyframe_points) for fc in anim.channels(bpy.context.active_object))
        splits.append(_split_once(bpy))
    (nla_w, nla_c), (our_w, our_c) = _best(nla), _best(ours)
    split = {k: _best([s[k] for s in splits]) for k in splits[0]}
    base, op = "nla.bake (visual keying, pose)", "smooth_rotation (Catmull-Rom)"
    floor = "  write floor (keyframe_points.add + foreach_set co)"
    rows = [
        Row(SECTION, base, nla_w, runs=ROUNDS, extra={"cpu_s": round(nla_c, 3)}),
        Row(SECTION, op, our_w, baseline=base, runs=ROUNDS * OUR_RUNS,
            extra={"cpu_s": round(our_c, 3), "x_faster_wall": round(nla_w / our_w, 2),
                   "x_faster_cpu": round(nla_c / our_c, 2), "keys": keys}),
    ]
    for step, name in (("checks", "  checks (editable, key kinds; per bone)"),
                       ("read", "  read keys (F-curve index, evaluators)"),
                       ("compute", "  compute (curves, channel values, keys)"),
                       ("write", "  write (write_channels, one call)")):
        extra = {"cpu_s": round(split[step][1], 4)}
        if step == "write":
            extra["validate_s"] = round(split["validate"][0], 4)
            extra["validate_cpu_s"] = round(split["validate"][1], 4)
        rows.append(Row(SECTION, name, split[step][0], baseline=op, runs=ROUNDS, extra=extra,
                        floor=floor if step == "write" else None))
    rows.append(Row(SECTION, floor, split["floor"][0], baseline=op, runs=ROUNDS,
                    extra={"cpu_s": round(split["floor"][1], 4), "keys": keys}))
    return rows
