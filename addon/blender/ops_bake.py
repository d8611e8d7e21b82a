"""``spline_motion.bake_along_curve``: selected objects move along the active curve.

World-space arc length of the exact curve (``read_path`` + ``ArcLengthTable``), a
speed profile mapping frames to distance, optional orientation along the path
(rotation-minimizing frames, tilt, banking), then location (and rotation) keys in
each object's own parent space, written by the one writer. Everything is computed
for every object before anything is written.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import bpy
import numpy as np

from ..core.path_motion import PathMotion, timing_profile
from . import anim, properties, recipes
from .bones import (
    bone_channel_keys,
    check_bake_bones,
    in_pose_mode,
    is_bone,
    label,
    owner_is_static,
    read_bone_targets,
    selected_bones,
    world_matrix,
)
from .errors import SplineMotionError
from .frame_ranges import frame_range, key_frames, scene_fps
from .ops_common import (
    SplineMotionOperator,
    check_editable,
    check_hierarchy,
    check_path_sources,
    progress,
    selected_others,
)
from .sparse import fit_sparse
from .targets import (
    active_constraints,
    describe,
    frame_spans,
    is_animated,
    is_static,
    read_targets,
    rotation_path,
    suspects,
)
from .write import ChannelKeys, discard, restore, snapshot, validate, write_channels

ARC_TOL = 1e-10  # relative tolerance of the arc-length table
FD_STEP = 1e-3  # frames: central differences of rotation slopes for sparse keys


# ------------------------------------------------------------------- motion
def twist_options(path_ob) -> dict:
    """``core.frames.path_orientation`` options for the path's Twist Method (legacy
    Curves; Curves objects have none and use Minimum): Minimum is the rotation-minimizing
    frame, Z-Up keeps the up axis at the curve's own +Z made perpendicular to the
    tangent (as Blender's Follow Path does); Tangent is refused."""
    mode = getattr(path_ob.data, "twist_mode", "MINIMUM") if path_ob.type == "CURVE" else "MINIMUM"
    if mode == "MINIMUM":
        return {}
    if mode == "Z_UP":
        z = np.array(path_ob.matrix_world)[:3, 2]
        if not np.linalg.norm(z) > 0:
            raise SplineMotionError(f"'{path_ob.name}' has a zero scale: its Z-Up twist has no up direction")
        return {"up_mode": "world", "world_up": tuple(z / np.linalg.norm(z))}
    raise SplineMotionError(
        f"the Twist Method of '{path_ob.name}' is {mode.title()}, which Bake Along Curve does not follow: set it "
        "to Minimum or Z-Up (Curve properties > Shape), or bake without orientation")


def _orientation_fn(path, opts, scene, path_ob):
    """World orientation (n, 3, 3) at curve parameters along the path, or None."""
    if opts.orientation == "NONE":
        return None
    from ..core import frames as core_frames

    twist = twist_options(path_ob)

    forward = properties.AXIS_NAMES[opts.forward_axis]
    up = properties.AXIS_NAMES[opts.up_axis]
    if forward.lstrip("-") == up.lstrip("-"):
        raise SplineMotionError(f"the forward axis ({forward}) and the up axis ({up}) must not be parallel: pick "
                                "an up axis at right angles to the forward one")
    tilt = path.tilt if opts.use_tilt else None
    bank = opts.orientation == "BANK"
    try:
        return core_frames.path_orientation(path.curve, forward=forward, up=up, tilt=tilt,
                                            bank=opts.bank_factor if bank else 0.0, bank_max=opts.bank_max,
                                            gravity=core_frames.gravity(scene.unit_settings.scale_length),
                                            **twist)
    except ValueError as err:
        raise SplineMotionError(f"cannot orient along {path.source}: {err}") from None


def plan_motion(context, scene, path_ob, opts):
    """Read the path and build the exact motion (no scene change): (PathMotion, Path)."""
    from ..core.arclength import ArcLengthTable
    from .hooked_paths import read_hooked_path

    f0, f1 = frame_range(scene, opts)
    path = read_hooked_path(path_ob, spline_index=opts.spline_index, join=opts.join_splines)
    try:
        table = ArcLengthTable(path.curve, tol=ARC_TOL)
    except ValueError as err:
        raise SplineMotionError(f"cannot measure {path.source}: {err}") from None
    if not table.length > 1e-9 * max(1.0, float(np.abs(path.curve.control_points).max())):
        raise SplineMotionError(f"{path.source} has zero length: move its points apart")
    fps = scene_fps(scene)
    try:
        profile, wrap, notes = timing_profile(
            opts.timing, table.length, fps, f0, f1, path.cyclic, offset=float(opts.start_offset),
            loop=bool(opts.loop), duration=float(opts.duration), speed=float(opts.speed),
            ease_in=float(opts.ease_in), ease_out=float(opts.ease_out))
    except ValueError as err:
        raise SplineMotionError(str(err)) from None
    orient = _orientation_fn(path, opts, scene, path_ob)
    frames_fn = None
    if orient is not None:
        bank = opts.orientation == "BANK"

        def frames_fn(t, frames):
            # banking reads the speed along the path in world units per second
            speed = np.abs(profile.speed(np.asarray(frames, dtype=float))) * fps if bank else None
            return orient.quaternions(t, speed=speed)

    motion = PathMotion(path.curve, table, f0, f1, profile, wrap, float(opts.start_offset), bool(opts.reverse),
                        frames_fn, notes=notes)
    return motion, path


# ------------------------------------------------------------------- keys
def _dense_keys(target, world: np.ndarray, rot, frames: np.ndarray) -> list[ChannelKeys]:
    """Location (and rotation) keys at the scene ``frames`` (written at action frames)."""
    at = target.action_frames(frames)
    loc = target.location(world)
    keys = [ChannelKeys("location", i, at, loc[:, i]) for i in range(3)]
    if rot is not None:
        path, values = target.rotation_values(target.channel_quaternions(rot))
        keys += [ChannelKeys(path, i, at, values[:, i]) for i in range(values.shape[1])]
    return keys


def _sparse_keys(target, motion: PathMotion, opts) -> tuple[list[ChannelKeys], list[str], list[str]]:
    """Sparse location (and rotation) keys within the tolerances (a static map only):
    (keys, notes for the report, warnings: where a tolerance cannot be met)."""
    from ..core.keyfit import distance_error, euler_angle_error, linear_distance_error, quaternion_angle_error

    ob, parents = target.ob, target.maps
    lin = parents[0, :3, :3]
    f0, f1 = motion.f0, motion.f1
    keys, notes = [], []
    scale = target.time_scale  # action frames per scene frame

    last = {}  # the path parameters at the frames asked last (the check grid: location, then rotation)

    def parameters(t):
        t = np.asarray(t, dtype=float)
        seen = last.get("frames")
        if seen is None or seen.shape != t.shape or not np.array_equal(seen, t):
            last["frames"], last["t"] = t.copy(), motion.parameters(t)
        return last["t"]

    def loc_values(t):
        return target.location(motion.curve(parameters(t)))

    def loc_slopes(t):
        return np.linalg.solve(lin, motion.velocity(t).T).T

    # distance in world units through the parent's linear map (prepared once on the check grid)
    world_error = distance_error if np.array_equal(lin, np.eye(3)) else linear_distance_error(lin)

    fit, more = fit_sparse(f0, f1, loc_values, loc_slopes, opts.tolerance_location, world_error, what="location")
    at = target.action_frames(fit.times)
    keys += [ChannelKeys("location", i, at, fit.values[:, i], fit.slopes[:, i] / scale) for i in range(3)]
    notes.append(f"{len(fit)} location keys (max error {fit.max_error:.3g})")
    short = list(more)
    if motion.orient is not None:
        channel = rotation_path(ob.rotation_mode)
        if channel == "rotation_axis_angle":
            raise SplineMotionError(f"sparse rotation keys need {ob.name} in Quaternion or Euler rotation mode "
                                    "(not Axis Angle); change its mode or bake every N frames")

        def rot_values(t):
            t = np.asarray(t, dtype=float)
            # continuity along the sorted samples, seeded by the F-curve value at the start
            ordered = t.size > 0 and t[0] == f0 and bool((t[1:] > t[:-1]).all())  # the check grid: as it is
            grid = t if ordered else np.unique(np.concatenate([[f0], t]))
            _path, vals = target.rotation_values(target.channel_quaternions(motion.orientation(grid, parameters(grid))))
            return vals if ordered else vals[np.searchsorted(grid, t)]

        def rot_slopes(t):
            # central differences inside, second-order one-sided ones within FD_STEP of the
            # range ends (past them the motion holds: a central difference would halve the slope)
            t = np.asarray(t, dtype=float)
            h = FD_STEP
            side = np.where(t - h < f0, 1.0, np.where(t + h > f1, -1.0, 0.0))[:, None]
            a = np.where(side[:, 0] == 0, t - h, t)
            b = np.where(side[:, 0] == 0, t + h, t + side[:, 0] * h)
            ends = np.flatnonzero(side[:, 0] != 0)  # the third point only where one-sided
            v = rot_values(np.concatenate([a, b, t[ends] + side[ends, 0] * 2 * h]))
            va, vb = v[: t.size], v[t.size: 2 * t.size]
            out = (vb - va) / (2 * h)
            vc = v[2 * t.size:]
            out[ends] = side[ends] * (-3 * va[ends] + 4 * vb[ends] - vc) / (2 * h)
            return out

        err = quaternion_angle_error if channel != "rotation_euler" else euler_angle_error(ob.rotation_mode)
        rfit, more = fit_sparse(f0, f1, rot_values, rot_slopes, opts.tolerance_rotation, err, what="rotation",
                                 degrees=True)
        at = target.action_frames(rfit.times)
        keys += [ChannelKeys(channel, i, at, rfit.values[:, i], rfit.slopes[:, i] / scale)
                 for i in range(rfit.values.shape[1])]
        notes.append(f"{len(rfit)} rotation keys (max error {np.degrees(rfit.max_error):.3g} deg)")
        short += more
    return keys, notes, short


def _float32_warning(ob, keys: list[ChannelKeys], tol: float) -> str | None:
    """A warning when float32 keys cannot resolve ``tol`` at the baked coordinates."""
    big = max((float(np.abs(k.values).max()) for k in keys if k.data_path == "location"), default=0.0)
    step = float(np.spacing(np.float32(big)))
    if step / 2 > tol:
        return (f"{ob.name}: its location keys reach {big:.6g}, where float32 keys (as Blender stores them) only "
                f"resolve steps of {step:.3g}: the motion is rounded by up to {step / 2:.3g}, {step / 2 / tol:.3g} "
                f"times the location tolerance {tol:.3g}; move the scene (or a parent) nearer the origin")
    return None


@dataclass
class Plan:
    """Keys for every object, ready to write: ``keys[ob]`` and the action-frame range
    ``ranges[ob]`` they replace."""

    motion: PathMotion
    source: str  # the path, as the report names it
    keys: dict
    ranges: dict
    notes: list
    warnings: list = field(default_factory=list)
    checks: dict = field(default_factory=dict)  # ob -> (frames (k,), world (k, 3), rotations (k, 4) or None)
    lags: dict = field(default_factory=dict)  # ob -> how far behind the leader along the path (path units)


def _shape_animated(data) -> bool:
    """Animation on the path's data other than Path Animation's evaluation time."""
    ad = getattr(data, "animation_data", None)
    if ad is None:
        return False
    if len(ad.drivers):
        return True
    chans = anim.channels(data) if ad.action is not None else None
    return chans is not None and any(fc.data_path not in {"eval_time", "path_duration"} for fc in chans)


def _path_warnings(path_ob) -> list[str]:
    what = []
    ad = path_ob.animation_data
    if (ad is not None and (ad.action is not None or len(ad.drivers) or len(ad.nla_tracks))) or not is_static(path_ob):
        what.append("its object moves (animation, parents or constraints)")
    if _shape_animated(path_ob.data):
        what.append("its curve data is animated")
    hooks = [m.object for m in path_ob.modifiers if m.type == "HOOK" and m.show_viewport and m.object is not None]
    if any(is_animated(h) or not is_static(h) for h in hooks):
        what.append("a Hook moves its points")
    keys = getattr(path_ob.data, "shape_keys", None)
    if keys is not None and keys.animation_data is not None:
        what.append("its shape keys are animated")
    if not what:
        return []
    return [f"the path '{path_ob.name}' is animated ({'; '.join(what)}): the bake follows its shape and place "
            f"at frame {bpy.context.scene.frame_current} only, not as it moves"]


def plan_bake(context, scene, objects, path_ob, opts, report_progress=None) -> Plan:
    """Validate and compute everything; the scene is not changed. ``objects`` are
    objects, or pose bones (all of them: one kind per bake)."""
    if path_ob is None or path_ob.type not in {"CURVE", "CURVES"}:
        raise SplineMotionError("the active object must be the path: a Curve or Curves object, selected last")
    old, new = scene.render.frame_map_old, scene.render.frame_map_new
    if old != new:
        raise SplineMotionError(
            f"Time Remapping is on (Output Properties > Frame Range > Time Stretching: Old {old}, New {new}): "
            "Blender then plays every key at a remapped frame, so the baked keys would not play at their frames; "
            "set Old and New to the same value while you bake")
    objects = [ob for ob in objects if ob is not path_ob]
    if not objects:
        raise SplineMotionError("select the objects to move, then the path last (it must be the active object)")
    bones = any(is_bone(ob) for ob in objects)
    if bones:
        if not all(is_bone(ob) for ob in objects):
            raise SplineMotionError("bake pose bones and objects in separate runs")
        check_bake_bones(objects, path_ob, opts.new_action, opts.orientation != "NONE")
    else:
        for ob in objects:
            check_editable(ob, opts.new_action)
        check_hierarchy(objects, path_ob)
        for ob in objects:
            _check_deltas(ob)
            _check_bone_bakes_below(ob)
    check_path_sources(objects, path_ob)
    motion, path = plan_motion(context, scene, path_ob, opts)
    notes, warnings = list(motion.notes), _path_warnings(path_ob)
    sparse = opts.key_mode == "SPARSE"
    if sparse:
        for ob in objects:
            if not (owner_is_static(scene, ob, motion.f0, motion.f1) if bones else is_static(ob)):
                raise SplineMotionError(
                    f"sparse keys need everything that moves {label(ob)} besides its own keys (parents, "
                    "constraints) to stand still; bake every N frames instead, or remove that animation")
    frames = key_frames(motion.f0, motion.f1, opts.key_step)
    if bones:
        tgts = read_bone_targets(scene, objects, frames[:1] if sparse else frames, report_progress)
    else:
        tgts = read_targets(context, scene, objects, frames[:1] if sparse else frames, report_progress)
    motions = _followers(motion, objects, float(getattr(opts, "spacing", 0.0)), notes)
    keys, ranges, checks, dense = {}, {}, {}, {}
    for i, ob in enumerate(objects):
        target, m = tgts[ob], motions[ob]
        if sparse:
            keys[ob], more, short = _sparse_keys(target, m, opts)
            notes += [f"{label(ob)}: {x}" for x in more]
            warnings += [f"{label(ob)}: {x}" for x in short]  # the tolerance not met somewhere: a WARNING
            check = np.unique(np.round(np.linspace(m.f0, m.f1, CHECKS)))
            checks[ob] = (check, m.position(check), m.orientation(check))
        else:
            if m.lag not in dense:  # one motion per distinct lag: computed once
                t = m.parameters(frames)
                dense[m.lag] = (m.curve(t), m.orientation(frames, t))
            world, rot = dense[m.lag]
            keys[ob] = _dense_keys(target, world, rot, frames)
            # where a constraint acts, it may act at any frame: check them all
            idx = np.arange(len(frames)) if active_constraints(ob) else _check_frames(frames)
            checks[ob] = (frames[idx], world[idx], None if rot is None else rot[idx])
        ranges[ob] = tuple(target.action_frames([m.f0, m.f1]))
        warning = _float32_warning(ob, keys[ob], opts.tolerance_location)
        if warning:
            warnings.append(warning)
        if bones:
            keys[ob] = bone_channel_keys(ob, keys[ob])
        if report_progress is not None:
            report_progress(0.5 + 0.3 * (i + 1) / len(objects))
    lags = {ob: motions[ob].lag for ob in objects}
    return Plan(motion, path.source, keys, ranges, notes, warnings, checks, lags)


_DELTAS = ("delta_location", "delta_rotation_euler", "delta_rotation_quaternion", "delta_scale")


def _check_bone_bakes_below(ob) -> None:
    """Refuse baking an object that is, or carries, an armature whose bones have live
    bakes: a live bake of both the armature object and its bones is not supported (the
    bones' re-bakes would depend on the object's, and the other way round)."""
    for q in [ob, *ob.children_recursive]:
        bones = [r.bone for r in recipes.bone_recipes(q)]
        if bones:
            names = ", ".join(sorted(set(bones)))
            raise SplineMotionError(
                f"the bones {names} of {q.name} move by live bakes, and a live bake of "
                f"{'the armature object' if q == ob else f'{ob.name}, which carries {q.name},'} as well is not "
                f"supported: bake {ob.name} without them (Spline Motion panel, Live Bakes: Forget on {q.name}'s bone "
                "bakes), or parent the armature to an object that is not baked along a path")


def _check_deltas(ob) -> None:
    """Refuse an object whose delta transforms are keyed or driven: the keys are
    computed around their value at one frame."""
    ad = ob.animation_data
    if ad is None:
        return
    chans = anim.channels(ob) if ad.action is not None else None
    paths = [d.data_path for d in ad.drivers] + ([fc.data_path for fc in chans if not fc.mute] if chans else [])
    found = sorted({p for p in paths if p in _DELTAS})
    if found:
        raise SplineMotionError(
            f"{ob.name} has animated delta transforms ({', '.join(found)} keyed or driven): the bake would put its "
            "keys around their value at one frame only; delete those keys (Object properties > Transform > Delta "
            "Transform) or move that motion into the ordinary channels, and bake again")


def _followers(motion: PathMotion, objects: list, spacing: float, notes: list) -> dict:
    """{object: its motion}: all the same with no spacing; else the object furthest
    along the path now (its world position projected on the path) leads and each next
    one lags ``spacing`` more behind, in distance along the path."""
    if spacing < 0:
        raise SplineMotionError(f"the spacing must be 0 or more, got {spacing:g}")
    if spacing == 0 or len(objects) < 2:
        return {ob: motion for ob in objects}
    from ..core.projection import nearest_parameters

    slots = recipes.rebake_slots()  # an update: every object (bone) keeps its slot of the original bake
    if slots is None or any(label(ob) not in slots for ob in objects):
        now = np.array([world_matrix(ob)[:3, 3] for ob in objects])  # an object's origin, a bone's head
        along = motion.along(motion.table.s(nearest_parameters(motion.curve, now)))
        order = sorted(range(len(objects)), key=lambda k: (-along[k], label(objects[k])))
        slots = {label(objects[k]): rank for rank, k in enumerate(order)}
    else:
        order = sorted(range(len(objects)), key=lambda k: (slots[label(objects[k])], label(objects[k])))
    if max(slots[label(ob)] for ob in objects) * spacing >= motion.length and motion.wrap:
        raise SplineMotionError(f"{len(objects)} objects {spacing:g} apart need more than the whole loop "
                                f"({motion.length:.6g}); use a smaller spacing")
    notes.append("in order along the path: " + ", ".join(label(objects[k]) for k in order))
    return {ob: replace(motion, lag=slots[label(ob)] * spacing, notes=[]) for ob in objects}


CHECKS = 5  # frames at which what Blender plays is compared with the plan after writing


def _check_frames(frames: np.ndarray) -> np.ndarray:
    """Indices of the first, last and a few inner frames."""
    return np.unique(np.round(np.linspace(0, len(frames) - 1, CHECKS)).astype(int))


def _played(scene, objects, frames) -> tuple[np.ndarray, np.ndarray]:
    """World positions (m, k, 3) and unit rotation matrices (m, k, 3, 3) of ``objects``
    as Blender plays them at ``frames`` (k,); the current frame is restored."""
    pos = np.empty((len(objects), len(frames), 3))
    rot = np.empty((len(objects), len(frames), 3, 3))
    cur, sub = scene.frame_current, scene.frame_subframe
    try:
        for i, f in enumerate(frames):
            scene.frame_set(int(f))
            for k, ob in enumerate(objects):
                m = world_matrix(ob)  # a pose bone: armature.matrix_world @ pose_bone.matrix
                pos[k, i] = m[:3, 3]
                rot[k, i] = m[:3, :3] / np.maximum(np.linalg.norm(m[:3, :3], axis=0), 1e-300)
    finally:
        scene.frame_set(cur, subframe=sub)
    return pos, rot


def _verify(scene, plan: Plan, opts) -> str | None:
    """Why what Blender plays after writing differs from the plan, or None."""
    from ..core.quaternion import from_matrix

    objects = list(plan.keys)
    frames = np.unique(np.concatenate([plan.checks[ob][0] for ob in objects]))
    pos, rot = _played(scene, objects, frames)
    sparse = opts.key_mode == "SPARSE"
    rtol = 1e-4 + (opts.tolerance_rotation if sparse else 0.0)
    for k, ob in enumerate(objects):
        at, world, quats = plan.checks[ob]
        idx = np.searchsorted(frames, at)
        tol = max(1e-5 * plan.motion.length, 8 * float(np.spacing(np.float32(np.abs(world).max()))))
        tol += opts.tolerance_location if sparse else 0.0
        err = np.linalg.norm(pos[k, idx] - world, axis=1)
        miss = err > tol
        what = f"plays {err.max():.3g} away from the path (more than {tol:.3g})"
        if quats is not None and not miss.any():
            q = from_matrix(rot[k, idx])
            angle = 2 * np.arccos(np.clip(np.abs((q * quats).sum(-1)), 0.0, 1.0))
            miss = angle > rtol
            what = f"is turned up to {np.degrees(angle.max()):.3g} degrees away from the path's orientation"
        if miss.any():
            where = frame_spans(at[miss])
            if active_constraints(ob):
                cons = describe(suspects(ob), ob)
                return (f"{label(ob)} {what} at {where}: its constraints ({cons}) act on its own motion "
                        "there; mute them (the eye icon in the "
                        "Constraints tab) or bake a range where they do not act")
            return (f"{label(ob)} {what} at {where}: something else moves it (drivers, constraints, NLA strips "
                    "above its action, or modifiers of its F-curves)")
    return None


def _writes(plan: Plan) -> list[tuple]:
    """(ID, keys, action-frame range) per ID to write: each object, and each armature
    with the keys of all its baked bones (one write, one snapshot per armature)."""
    out = {}
    for ob, keys in plan.keys.items():
        owner = ob.id_data
        if owner in out:
            out[owner][1].extend(keys)  # bones of one armature share its action's time: one range
        else:
            out[owner] = (owner, list(keys), plan.ranges[ob])
    return list(out.values())


def apply_plan(plan: Plan, opts, scene=None) -> int:
    """Write every object's keys, then (with ``scene``) measure what Blender plays at a
    few frames; when it is not the plan, put every channel back and refuse. Returns
    the number of keys written."""
    total = 0
    writes = _writes(plan)
    try:
        for ob, keys, rng in writes:  # validate all before writing any
            validate(ob, keys, rng)
    except ValueError as err:
        raise SplineMotionError(str(err)) from None
    snaps = [snapshot(ob, keys, opts.new_action) for ob, keys, _rng in writes]
    try:
        for ob, keys, rng in writes:
            res = write_channels(ob, keys, frame_range=rng, new_action=opts.new_action, validated=True)
            total += res.keys_written
        why = _verify(scene, plan, opts) if scene is not None else None
    except BaseException:
        for snap in reversed(snaps):
            restore(snap)
        raise
    if why is not None:
        for snap in reversed(snaps):
            restore(snap)
        raise SplineMotionError(
            f"after writing the keys, {why}; nothing was changed"
        )
    for snap in snaps:
        discard(snap)
    return total


def run_bake(context, scene, objects, path_ob, opts, report_progress=None, warn=None) -> str:
    """Bake ``objects`` along ``path_ob`` with options ``opts`` (the operator's
    properties or any object with the same attributes); returns the report. Warnings
    go to ``warn(text)`` (the operator's WARNING reports), or into the report after
    "WARNING:" when no ``warn`` is given."""
    plan = plan_bake(context, scene, objects, path_ob, opts, report_progress)
    total = apply_plan(plan, opts, scene)
    recipes.record(scene, plan, path_ob, opts)  # live bakes: what was done, for update_bakes
    m = plan.motion
    per_frame = getattr(m.profile, "cruise_speed", getattr(m.profile, "speed_value", None))
    names = ", ".join(label(ob) for ob in plan.keys)
    text = (f"Baked {names} along {plan.source}: length {m.length:.6g}, frames {m.f0}..{m.f1}, "
            f"{total} keys")
    if per_frame is not None:
        cruise = " cruise" if opts.ease_in > 0 or opts.ease_out > 0 else ""
        text += f",{cruise} speed {per_frame * scene_fps(scene):.6g} per second"
    overrides = [label(ob) for ob in plan.keys if not recipes.recordable(ob)]
    why = None
    if overrides:
        why = (f"the bake of {', '.join(overrides)} (a library override) is not stored for Update Bakes: "
               "bake again after changing the path")
    if why is not None:
        settings = getattr(scene, "spline_motion", None)
        if settings is not None and settings.auto_update:  # the user expects them to follow: say so loudly
            plan.warnings.append(f"{why} (Auto Update does not follow them)")
        else:
            plan.notes.append(why)
    if plan.notes:
        text += "; " + "; ".join(plan.notes)
    for w in plan.warnings:
        if warn is not None:
            warn(w)
        else:
            text += f"; WARNING: {w}"
    return text


def named_path(scene, name: str):
    """The path object called ``name`` (the ``path`` option): a Curve or Curves object in ``scene``."""
    ob = bpy.data.objects.get(name)
    if ob is None:
        raise SplineMotionError(f"there is no object named {name!r} to use as the path")
    if ob.type not in {"CURVE", "CURVES"}:
        kind = ob.type.lower()
        raise SplineMotionError(f"the path {name!r} is {'an' if kind[0] in 'aeiou' else 'a'} {kind} object, not a "
                                "Curve or Curves object")
    if scene.objects.get(name) is None:
        raise SplineMotionError(f"the path {name!r} is not in the scene {scene.name!r}")
    return ob


class SPLINE_MOTION_OT_bake_along_curve(SplineMotionOperator, bpy.types.Operator):
    """Key the selected objects (in Pose Mode, the selected bones) moving along a curve at constant speed in world
    space (measured by exact arc length), optionally turning with the path: the curve named by Path, or else the
    active one"""

    bl_idname = "spline_motion.bake_along_curve"
    bl_label = "Bake Along Curve"
    __annotations__ = properties.bake_props()

    @classmethod
    def poll(cls, context):
        if in_pose_mode(context):  # run() refuses with an ERROR that says why (no Path, no bones)
            return True
        if not context.selected_objects:
            cls.poll_message_set("Select the objects to move, then the path (or name it in Path)")
            return False
        return True  # run() says when neither Path nor the active object is a curve

    def run(self, context) -> str:
        scene = context.scene
        if in_pose_mode(context):
            if not self.path:
                raise SplineMotionError("in Pose Mode, Bake Along Curve needs the path named in Path (the curve "
                                        "cannot be selected in Pose Mode): set Path to a Curve or Curves object")
            path_ob = named_path(scene, self.path)
            objects = selected_bones(context)
            if not objects:
                raise SplineMotionError("no bones selected: select the bones to move along the path")
        elif self.path:
            path_ob = named_path(scene, self.path)
            objects = selected_others(context, exclude=path_ob)
            if not objects:
                raise SplineMotionError(f"no objects to move: select the objects to move along {path_ob.name} "
                                        "(the path named in Path)")
        else:
            path_ob = context.active_object
            if path_ob is None or path_ob.type not in {"CURVE", "CURVES"}:
                raise SplineMotionError("no path: select the objects to move, then the path last (a Curve or "
                                        "Curves object, active), or name the path in Path")
            objects = selected_others(context, exclude=path_ob)
        n = (scene.frame_end - scene.frame_start + 1) * max(len(objects), 1)
        with progress(context, n) as update:
            return run_bake(context, scene, objects, path_ob, self, update, warn=self.warn)


CLASSES = (SPLINE_MOTION_OT_bake_along_curve,)
