"""Baking 10,000 frames of location and rotation along a path, three ways, in one run.

- Spline Motion ``bake_along_curve`` (exact arc length, rotation-minimizing frames,
  LINEAR keys through the one bulk writer), with the compute / write split;
- Blender's ``bpy.ops.nla.bake`` of the equivalent Follow Path setup (constraint with
  Follow Curve, offset keyed linearly from 0 to 1, visual keying);
- a ``keyframe_insert`` loop writing the same values, timed on a subset of frames in
  the middle of the range (the keys before it already in place, written in bulk) and
  scaled to the whole range: each insert costs about the same as the average one of
  the full loop (an insert moves the keys after it, so the loop is O(n^2) at worst).

Accuracy of the two bakes is measured from the written keys against the true curve
(exact arc length of Blender's own spline): the largest deviation of a per-frame step
from the mean (relative) and the largest distance from the curve (relative to L).

The operator's time is split by stage (read targets, compute, validate, snapshot,
write, the after-write check, the live-bake record), each the best over the runs, and
set beside the floor: the same 60,006 keys written with ``keyframe_points.add`` and one
``foreach_set("co")`` per channel alone, and the least a dense bake writes (that, plus
LINEAR interpolation and Blender's automatic handles). The machine is shared and noisy:
``nla.bake``, the operator and the floors are timed in interleaved rounds in one process
and each ratio is of the best times (wall; the CPU times are given beside). The compute
stage is then split by function (each alone, this thread's CPU time, best of rounds).
Needs the bpy module.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from types import SimpleNamespace

import numpy as np

from .timing import Row, best_time

FRAMES = 10_000
SUBSET = 500  # frames of the keyframe_insert loop actually timed
SECTION = "bake 10k frames loc+rot"
ROUNDS = 5  # interleaved rounds of nla.bake / the operator / the floors
PER_ROUND = 3  # operator and floor calls per round

# The stages of ``run_bake``, as (module attribute, row name); the time of each call is
# recorded while the operator runs (``_stage_timers``).
STAGES = (
    ("read_targets", "read targets (parents, NLA time, start values)"),
    ("plan_bake", "compute (path, arc length, frames, channel values)"),
    ("validate", "validate the keys"),
    ("snapshot", "snapshot (to put the channels back on refusal)"),
    ("write_channels", "write (add, foreach_set, handles)"),
    ("_verify", "check what Blender plays (frame_set)"),
    ("discard", "discard the snapshot"),
    ("record", "record the live-bake recipe (fingerprints)"),
)


def _road(bpy, scene):
    data = bpy.data.curves.new("Road", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("BEZIER")
    pts = np.array([[0, 0, 0], [6, 1, 0.5], [9, 7, 1.5], [4, 12, 1], [-3, 10, 0], [-9, 14, 2], [-14, 6, 1]], float)
    tangent = np.gradient(pts, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    hlen = np.array([2.5, 1.0, 3.5, 1.2, 2.8, 0.8, 2.0])
    sp.bezier_points.add(len(pts) - 1)
    for bp, p, d, h in zip(sp.bezier_points, pts, tangent, hlen):
        bp.handle_left_type = bp.handle_right_type = "FREE"
        bp.co, bp.handle_left, bp.handle_right = p, p - h * d, p + h * d
    ob = bpy.data.objects.new("Road", data)
    scene.collection.objects.link(ob)
    return ob


def _scene(bpy):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 1 + FRAMES
    road = _road(bpy, scene)
    return scene, road


def _key_values(ob, data_path: str, n: int) -> np.ndarray:
    from addon.blender import anim

    chans = anim.channels(ob)
    out = []
    for i in range(n):
        kp = chans.find(data_path, i).keyframe_points
        co = np.empty(2 * len(kp), np.float32)
        kp.foreach_get("co", co)
        out.append(co[1::2].astype(float))
    return np.stack(out, axis=1)


def _accuracy(road, world: np.ndarray) -> dict:
    """Step spread and distance from the true curve of world positions (n, 3) at frames."""
    from addon.blender.read_curves import read_path
    from addon.core.arclength import ArcLengthTable
    from addon.core.projection import nearest_parameters

    curve = read_path(road).curve
    table = ArcLengthTable(curve, tol=1e-12)
    t = nearest_parameters(curve, world, samples=4001)
    steps = np.diff(table.s(t))
    off = np.linalg.norm(curve(t) - world, axis=-1).max()
    return {"step_spread": float(np.abs(steps / steps.mean() - 1).max()), "off_curve_rel": float(off / table.length)}


def _clocks() -> np.ndarray:
    """(wall, CPU of this process) in seconds: on a shared machine the CPU time is the
    steadier figure of the two (it leaves out the waits for a core)."""
    return np.array([time.perf_counter(), time.process_time()])


def _best(fn, repeat: int) -> np.ndarray:
    """(best wall, best CPU) seconds of ``fn()`` over ``repeat`` calls."""
    out = np.full(2, np.inf)
    for _ in range(repeat):
        start = _clocks()
        fn()
        out = np.minimum(out, _clocks() - start)
    return out


@contextmanager
def _stage_timers(ops_bake, recipes):
    """Record the (wall, CPU) time of every call of each ``STAGES`` function while the
    block runs: yields {attribute: [(2,) seconds, ...]}."""
    times = {name: [] for name, _ in STAGES}
    saved = []

    def timed(fn, name):
        def call(*args, **kwargs):
            start = _clocks()
            try:
                return fn(*args, **kwargs)
            finally:
                times[name].append(_clocks() - start)
        return call

    for name, _ in STAGES:
        mod = recipes if name == "record" else ops_bake
        saved.append((mod, name, getattr(mod, name)))
        setattr(mod, name, timed(getattr(mod, name), name))
    try:
        yield times
    finally:
        for mod, name, fn in saved:
            setattr(mod, name, fn)


def _floor_writers(bpy, scene, keys):
    """(co alone, co + LINEAR + handles): write ``keys`` (ChannelKeys) into fresh F-curves
    of another object with nothing but ``keyframe_points.add`` and ``foreach_set`` (the
    second adds the interpolation and Blender's automatic handles, what a dense bake
    needs at the least)."""
    from addon.blender import anim

    ob = bpy.data.objects.new("Floor", None)
    scene.collection.objects.link(ob)
    chans = anim.channels(ob, create=True)
    fcs = [chans.new(k.data_path, k.index, "Floor") for k in keys]
    cos = [np.stack([k.frames, k.values], axis=-1).astype(np.float32).ravel() for k in keys]
    linear = [np.full(k.frames.size, 1, np.uint8) for k in keys]  # uint8: the enum's own storage

    def co_alone():
        for fc, co in zip(fcs, cos):
            kp = fc.keyframe_points
            kp.clear()
            kp.add(co.size // 2)
            kp.foreach_set("co", co)

    def dense():
        for fc, co, lin in zip(fcs, cos, linear):
            kp = fc.keyframe_points
            kp.clear()
            kp.add(co.size // 2)
            kp.foreach_set("co", co)
            kp.foreach_set("interpolation", lin)
            kp.handles_recalc()

    return co_alone, dense


def _follow_path_baker(bpy, scene, road):
    """Blender's own: Follow Path with a linear offset, baked with nla.bake (visual keying).
    Returns (bake, the object)."""
    from addon.blender import anim

    fp = bpy.data.objects.new("FollowPath", None)
    scene.collection.objects.link(fp)
    con = fp.constraints.new("FOLLOW_PATH")
    con.target = road
    con.use_fixed_location = True
    con.use_curve_follow = True
    for f, v in ((1, 0.0), (1 + FRAMES, 1.0)):
        con.offset_factor = v
        fp.keyframe_insert(f'constraints["{con.name}"].offset_factor', frame=f)
    for fc in anim.channels(fp):
        for kp in fc.keyframe_points:
            kp.interpolation = "LINEAR"
    road.update_tag(refresh={"DATA"})
    bpy.context.view_layer.update()

    def nla_bake():
        chans = anim.channels(fp)  # start from the Follow Path setup alone each time
        for fc in chans:
            if not fc.data_path.startswith("constraints"):
                chans.remove(fc)
        for o in bpy.context.view_layer.objects:
            o.select_set(o is fp)
        bpy.context.view_layer.objects.active = fp
        bpy.ops.nla.bake(frame_start=1, frame_end=1 + FRAMES, only_selected=True, visual_keying=True,
                         clear_constraints=False, use_current_action=True, bake_types={"OBJECT"})

    return nla_bake, fp


COMPUTE_SECTION = "bake 10k frames: compute by function"
COMPUTE_RUNS = 15


def _compute_rows(ctx, scene, mover, road, opts) -> list[Row]:
    """The compute stage by function, each alone on the same data, this thread's CPU time
    (best of interleaved rounds): where the compute's milliseconds go."""
    from addon.blender import ops_bake, targets
    from addon.blender.read_curves import read_path
    from addon.core.arclength import ArcLengthTable

    from .timing import best_of

    frames = np.arange(scene.frame_start, scene.frame_end + 1, dtype=float)
    motion, path = ops_bake.plan_motion(ctx, scene, road, opts)
    dist = motion.distances(frames)
    t = motion.parameters(frames)
    world = motion.curve(t)
    rot = motion.orientation(frames, t)
    target = targets.read_targets(ctx, scene, [mover], frames)[mover]
    chan_q = target.channel_quaternions(rot)
    whole = "compute stage (plan_bake less read_targets)"
    cases = {
        "plan_bake": lambda: ops_bake.plan_bake(ctx, scene, [mover], road, opts),
        "read_targets": lambda: targets.read_targets(ctx, scene, [mover], frames),
        "read_path (the 7-point road)": lambda: read_path(road),
        "ArcLengthTable (tol 1e-10)": lambda: ArcLengthTable(path.curve, tol=ops_bake.ARC_TOL),
        "path_orientation init (RMF on the grid)": lambda: ops_bake._orientation_fn(path, opts, scene, road),
        "distances (speed profile)": lambda: motion.distances(frames),
        "arc-length inverse t(s), 10k targets": lambda: motion.table.t(dist),
        "positions curve(t)": lambda: motion.curve(t),
        "orientation quaternions (RMF step, roll, axes)": lambda: motion.orientation(frames, t),
        "target.location (world to channels)": lambda: target.location(world),
        "channel_quaternions (world to channel rotation)": lambda: target.channel_quaternions(rot),
        "rotation_values (continuous Euler)": lambda: target.rotation_values(chan_q),
    }
    best = best_of(cases, runs=COMPUTE_RUNS, clock=time.thread_time)
    total = best.pop("plan_bake") - best.pop("read_targets")
    rows = [Row(COMPUTE_SECTION, whole, total, extra={"clock": "thread CPU", "runs": COMPUTE_RUNS})]
    rows += [Row(COMPUTE_SECTION, f"  {name}", sec, baseline=whole) for name, sec in best.items()]
    rows.append(Row(COMPUTE_SECTION, "  rest (keys, checks, glue; total less the parts)",
                    max(total - sum(best.values()), 0.0), baseline=whole))
    return rows


def run() -> list[Row]:
    import bpy

    import addon
    from addon.blender import cli, ops_bake, properties, recipes

    addon.register()
    try:
        scene, road = _scene(bpy)
        mover = bpy.data.objects.new("Mover", None)
        scene.collection.objects.link(mover)
        opts = cli.defaults(properties.bake_props())
        opts.orientation = "FOLLOW"
        opts_loc = cli.defaults(properties.bake_props())
        ctx = bpy.context
        plan = ops_bake.plan_bake(ctx, scene, [mover], road, opts)
        n_keys = sum(k.frames.size for k in plan.keys[mover])

        def ours():
            ops_bake.run_bake(ctx, scene, [mover], road, opts)

        co_alone, dense = _floor_writers(bpy, scene, plan.keys[mover])
        nla_bake, fp = _follow_path_baker(bpy, scene, road)
        ours()  # first calls (imports, caches) are not timed
        nla_bake()
        best = {"nla": [], "ours": [], "co": [], "dense": []}
        with _stage_timers(ops_bake, recipes) as stages:
            for _ in range(ROUNDS):
                best["nla"].append(_best(nla_bake, 1))
                best["ours"].append(_best(ours, PER_ROUND))
                best["co"].append(_best(co_alone, PER_ROUND))
                best["dense"].append(_best(dense, PER_ROUND))
        # (wall, CPU) best over the rounds
        c_nla, c_ours, c_co, c_dense = (np.min(best[k], axis=0) for k in ("nla", "ours", "co", "dense"))
        t_nla, t_ours, t_co, t_dense = (float(c[0]) for c in (c_nla, c_ours, c_co, c_dense))
        c_stage = {name: np.min(times, axis=0) for name, times in stages.items()}
        c_stage["plan_bake"] = c_stage["plan_bake"] - c_stage["read_targets"]  # compute without read_targets
        t_stage = {name: float(c[0]) for name, c in c_stage.items()}
        t_loc = best_time(lambda: ops_bake.run_bake(ctx, scene, [mover], road, opts_loc), repeat=3)
        compute_rows = _compute_rows(ctx, scene, mover, road, opts)

        ours()
        ours_acc = _accuracy(road, _key_values(mover, "location", 3))
        exact = np.stack([k.values for k in plan.keys[mover][:3]], axis=1)  # float64, before the F-curves
        floor = _accuracy(road, exact.astype(np.float32).astype(float))
        ours_acc["float32_floor_step_spread"] = floor["step_spread"]
        fp.constraints[0].mute = True  # read the keys Blender baked, not the constraint
        nla_acc = _accuracy(road, _key_values(fp, "location", 3))

        # a keyframe_insert loop writing our values, on a subset
        frames = plan.keys[mover][0].frames
        loc = np.stack([k.values for k in plan.keys[mover][:3]], axis=1)
        rot = np.stack([k.values for k in plan.keys[mover][3:]], axis=1)
        loop_ob = bpy.data.objects.new("Loop", None)
        scene.collection.objects.link(loop_ob)

        from addon.blender.write import ChannelKeys, write_channels

        mid = len(frames) // 2 - SUBSET // 2
        write_channels(loop_ob, [ChannelKeys(k.data_path, k.index, k.frames[:mid], k.values[:mid])
                                 for k in plan.keys[mover]])
        start = time.perf_counter()
        for i in range(mid, mid + SUBSET):
            loop_ob.location = loc[i]
            loop_ob.rotation_euler = rot[i]
            loop_ob.keyframe_insert("location", frame=frames[i])
            loop_ob.keyframe_insert("rotation_euler", frame=frames[i])
        t_loop = (time.perf_counter() - start) * (len(frames) / SUBSET)
    finally:
        addon.unregister()

    base = "Blender nla.bake of Follow Path"
    floor_name = "floor: add + foreach_set co alone (same keys)"
    rows = [
        Row(SECTION, base, t_nla, extra={"frames": FRAMES, "rounds": ROUNDS, "cpu_ms": c_nla[1] * 1e3, **nla_acc}),
        Row(SECTION, "keyframe_insert loop (same values)", t_loop, baseline=base, scale=len(frames) / SUBSET),
        Row(SECTION, floor_name, t_co, extra={"keys": n_keys, "cpu_ms": c_co[1] * 1e3}),
        Row(SECTION, "floor + LINEAR + Blender's handles (dense least)", t_dense, baseline=floor_name,
            extra={"cpu_ms": c_dense[1] * 1e3}),
        Row(SECTION, "Spline Motion bake_along_curve", t_ours, baseline=base,
            extra={"keys": n_keys, "compute_ms": t_stage["plan_bake"] * 1e3,
                   "write_ms": t_stage["write_channels"] * 1e3,
                   "x_faster_than_nla_bake": t_nla / t_ours, "x_of_write_floor": t_ours / t_co,
                   "x_of_dense_floor": t_ours / t_dense, "x_faster_than_keyframe_insert": t_loop / t_ours,
                   "cpu_ms": c_ours[1] * 1e3, "cpu_x_faster_than_nla_bake": c_nla[1] / c_ours[1],
                   "cpu_x_of_write_floor": c_ours[1] / c_co[1],
                   **ours_acc}),
    ]
    rows += [Row(SECTION, f"  stage: {label}", t_stage[name], baseline=floor_name,
                 extra={"cpu_ms": c_stage[name][1] * 1e3}) for name, label in STAGES]
    rows += [
        Row(SECTION, "  rest: total less the stage bests (glue, run-to-run spread)",
            max(t_ours - sum(t_stage.values()), 0.0), baseline=floor_name,
            extra={"cpu_ms": max(c_ours[1] - sum(c[1] for c in c_stage.values()), 0.0) * 1e3}),
        Row(SECTION, "Spline Motion bake_along_curve, location only", t_loc, baseline=base,
            extra={"x_faster_than_nla_bake": t_nla / t_loc}),
    ]
    return rows + compute_rows


if __name__ == "__main__":  # pragma: no cover
    for row in run():
        print(SimpleNamespace(**row.__dict__))
