"""``spline_motion.bake_along_curve``: selected objects move along the active curve.

World-space arc length of the exact curve (``read_path`` + ``ArcLengthTable``), a
speed profile mapping frames to distance, optional orientation along the path
(rotation-minimizing frames, tilt, banking), then location (and rotation) keys in
each object's own parent space, written by the one writer. Everything is computed
for every object before anything is written.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import bpy
import numpy as np

from . import properties, recipes
from .errors import SplineMotionError
from .ops_common import (
    SplineMotionOperator,
    _is_animated,
    check_editable,
    check_hierarchy,
    constraint_warning,
    fit_sparse,
    frame_range,
    key_frames,
    parent_is_static,
    parent_matrices,
    progress,
    rotation_channel_values,
    scene_fps,
    selected_others,
    world_rotation_to_channels,
    world_to_location,
)
from .write import ChannelKeys, validate, write_channels

ARC_TOL = 1e-10  # relative tolerance of the arc-length table
FD_STEP = 1e-3  # frames: central differences of rotation slopes for sparse keys


# ------------------------------------------------------------------- motion
@dataclass
class PathMotion:
    """The exact motion along a path, as functions of the frame (vectorized).

    ``position(frames)`` -> (n, 3) world; ``velocity(frames)`` -> (n, 3) world units per
    frame; ``orientation(frames)`` -> (n, 4) world rotation quaternions (w, x, y, z), or
    None when the orientation is left unchanged.
    """

    path: object
    table: object
    f0: int
    f1: int
    profile: object  # a core SpeedProfile over frames
    wrap: bool
    opts: object
    frames_fn: object = None
    notes: list = field(default_factory=list)

    @property
    def length(self) -> float:
        return float(self.table.length)

    def distances(self, frames) -> np.ndarray:
        from ..core.speed_profiles import path_distance

        d = self.profile.distance(np.asarray(frames, dtype=float))
        return path_distance(d, self.length, self.opts.start_offset, self.opts.reverse, self.wrap, clamp=True)

    def parameters(self, frames) -> np.ndarray:
        return self.table.t(self.distances(frames))

    def position(self, frames) -> np.ndarray:
        return self.path.curve(self.parameters(frames))

    def velocity(self, frames) -> np.ndarray:
        """d position / d frame: the unit tangent times the profile's speed."""
        frames = np.asarray(frames, dtype=float)
        speed = self.profile.speed(frames) * (-1.0 if self.opts.reverse else 1.0)
        d = self.path.curve.derivative(self.parameters(frames))
        unit = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-300)
        return unit * speed[:, None]

    def orientation(self, frames, t=None) -> np.ndarray | None:
        """World rotations (n, 4) at frames (``t``: their path parameters, if known)."""
        if self.frames_fn is None:
            return None
        return self.frames_fn(self.parameters(frames) if t is None else t, frames)


def _timing(opts, length: float, fps: float, f0: int, f1: int, cyclic: bool):
    """(speed profile over frames, wrap, notes) for the timing options."""
    from ..core.speed_profiles import ConstantSpeed, EaseInOut

    offset = float(opts.start_offset)
    loop = bool(opts.loop)
    if loop and not cyclic:
        raise SplineMotionError("Loop needs a cyclic path: make the spline cyclic (Alt+C) or turn Loop off")
    if offset >= length and not loop:
        raise SplineMotionError(f"the start offset {offset:g} is not shorter than the path ({length:.6g}); "
                                "use a smaller offset")
    span = float(f1 - f0)
    ease_in, ease_out = float(opts.ease_in), float(opts.ease_out)
    travel = length if loop else length - offset  # a loop goes a whole lap from the offset
    if opts.timing == "RANGE":
        frames_total = span
    elif opts.timing == "DURATION":
        if not opts.duration > 0:
            raise SplineMotionError("the duration must be more than 0 seconds")
        frames_total = float(opts.duration) * fps
    else:
        if not opts.speed > 0:
            raise SplineMotionError("the speed must be more than 0")
        cruise = float(opts.speed) / fps
        frames_total = travel / cruise + 0.5 * (ease_in + ease_out)
    if loop and opts.timing != "RANGE" and frames_total < span:
        # keep the cruise speed and go round until the end of the range
        cruise = travel / (frames_total - 0.5 * (ease_in + ease_out))
        frames_total = span
        travel = cruise * (span - 0.5 * (ease_in + ease_out))
    if ease_in + ease_out > frames_total + 1e-9:
        raise SplineMotionError(f"ease in ({ease_in:g}) and ease out ({ease_out:g}) together last longer than the "
                                f"motion ({frames_total:.6g} frames); shorten them")
    try:
        if ease_in > 0 or ease_out > 0:
            profile = EaseInOut(travel, frames_total, ease_in, ease_out, start=f0)
        else:
            profile = ConstantSpeed(duration=frames_total, length=travel, start=f0)
    except ValueError as err:
        raise SplineMotionError(f"timing: {err}") from None
    notes = []
    if frames_total < span - 1e-9:
        notes.append(f"reaches the end at frame {f0 + frames_total:.6g} and holds there")
    return profile, loop, notes


def _orientation_fn(path, opts):
    """World orientation (n, 3, 3) at curve parameters along the path, or None."""
    if opts.orientation == "NONE":
        return None
    from ..core import frames as core_frames

    forward = properties.AXIS_NAMES[opts.forward_axis]
    up = properties.AXIS_NAMES[opts.up_axis]
    if forward.lstrip("-") == up.lstrip("-"):
        raise SplineMotionError(f"the forward axis ({forward}) and the up axis ({up}) must differ")
    tilt = path.tilt if opts.use_tilt else None
    bank = opts.orientation == "BANK"
    try:
        return core_frames.path_orientation(path.curve, forward=forward, up=up, tilt=tilt,
                                            bank=opts.bank_factor if bank else 0.0, bank_max=opts.bank_max)
    except ValueError as err:
        raise SplineMotionError(f"cannot orient along {path.source}: {err}") from None


def plan_motion(context, scene, path_ob, opts) -> PathMotion:
    """Read the path and build the exact motion (no scene change)."""
    from ..blender.read_curves import read_path
    from ..core.arclength import ArcLengthTable

    f0, f1 = frame_range(scene, opts)
    path = read_path(path_ob, spline_index=opts.spline_index, join=opts.join_splines)
    try:
        table = ArcLengthTable(path.curve, tol=ARC_TOL)
    except ValueError as err:
        raise SplineMotionError(f"cannot measure {path.source}: {err}") from None
    if not table.length > 1e-9 * max(1.0, float(np.abs(path.curve.control_points).max())):
        raise SplineMotionError(f"{path.source} has zero length: move its points apart")
    profile, wrap, notes = _timing(opts, table.length, scene_fps(scene), f0, f1, path.cyclic)
    motion = PathMotion(path, table, f0, f1, profile, wrap, opts, notes=notes)
    orient = _orientation_fn(path, opts)
    if orient is not None:
        fps = scene_fps(scene)

        def frames_fn(t, frames):
            # banking reads the speed along the path in world units per second
            speed = np.abs(profile.speed(np.asarray(frames, dtype=float))) * fps if opts.orientation == "BANK" else None
            return orient.quaternions(t, speed=speed)

        motion.frames_fn = frames_fn
    return motion


# ------------------------------------------------------------------- keys
def _location_keys(ob, world: np.ndarray, frames: np.ndarray, parents: np.ndarray) -> list[ChannelKeys]:
    loc = world_to_location(ob, world, parents)
    return [ChannelKeys("location", i, frames, loc[:, i]) for i in range(3)]


def _rotation_keys(ob, rot: np.ndarray, frames: np.ndarray, parents: np.ndarray) -> list[ChannelKeys]:
    quats = world_rotation_to_channels(ob, rot, parents)
    path, values = rotation_channel_values(ob, quats)
    return [ChannelKeys(path, i, frames, values[:, i]) for i in range(values.shape[1])]


def _sparse_keys(ob, motion: PathMotion, opts) -> tuple[list[ChannelKeys], list[str]]:
    """Sparse location (and rotation) keys within the tolerances (static parents only)."""
    from ..core.keyfit import euler_angle_error, quaternion_angle_error

    if not parent_is_static(ob):
        raise SplineMotionError(f"sparse keys need {ob.name}'s parent to stand still; bake every N frames instead, "
                                "or remove the parent's animation")
    parents = parent_matrices(None, ob, np.zeros(1))
    lin = parents[0, :3, :3]
    f0, f1 = motion.f0, motion.f1
    keys, notes = [], []

    def loc_values(t):
        return world_to_location(ob, motion.position(t), parents)

    def loc_slopes(t):
        return np.linalg.solve(lin, motion.velocity(t).T).T

    def world_error(fitted, exact):
        return np.linalg.norm((fitted - exact) @ lin.T, axis=-1)

    fit, more = fit_sparse(f0, f1, loc_values, loc_slopes, opts.tolerance_location, world_error, what="location")
    keys += [ChannelKeys("location", i, fit.times, fit.values[:, i], fit.slopes[:, i]) for i in range(3)]
    notes.append(f"{len(fit)} location keys (max error {fit.max_error:.3g})")
    notes += more
    if motion.frames_fn is not None:
        def rot_values(t):
            t = np.asarray(t, dtype=float)
            # continuity along the sorted samples, seeded by the start of the range
            grid = np.unique(np.concatenate([[f0], t]))
            quats = world_rotation_to_channels(ob, motion.orientation(grid), parents)
            _path, vals = rotation_channel_values(ob, quats)
            return vals[np.searchsorted(grid, t)]

        def rot_slopes(t):
            t = np.asarray(t, dtype=float)
            both = np.concatenate([t - FD_STEP, t + FD_STEP])
            lo = np.clip(both, f0 - FD_STEP, f1 + FD_STEP)
            v = rot_values(lo)
            return (v[t.size:] - v[: t.size]) / (lo[t.size:] - lo[: t.size])[:, None]

        channel = rotation_channel_values(ob, np.array([[1.0, 0, 0, 0]]))[0]
        err = quaternion_angle_error if channel != "rotation_euler" else euler_angle_error(ob.rotation_mode)
        if channel == "rotation_axis_angle":
            raise SplineMotionError(f"sparse rotation keys need {ob.name} in Quaternion or Euler rotation mode "
                                    "(not Axis Angle); change its mode or bake every N frames")
        rfit, more = fit_sparse(f0, f1, rot_values, rot_slopes, opts.tolerance_rotation, err, what="rotation")
        keys += [ChannelKeys(channel, i, rfit.times, rfit.values[:, i], rfit.slopes[:, i])
                 for i in range(rfit.values.shape[1])]
        notes.append(f"{len(rfit)} rotation keys (max error {np.degrees(rfit.max_error):.3g} deg)")
        notes += more
    return keys, notes


@dataclass
class Plan:
    """Keys for every object, ready to write."""

    motion: PathMotion
    keys: dict
    notes: list


def plan_bake(context, scene, objects, path_ob, opts, report_progress=None) -> Plan:
    """Validate and compute everything; the scene is not changed."""
    if path_ob is None or path_ob.type not in {"CURVE", "CURVES"}:
        raise SplineMotionError("the active object must be the path: a Curve or Curves object, selected last")
    objects = [ob for ob in objects if ob is not path_ob]
    if not objects:
        raise SplineMotionError("select the objects to move, then the path last (it must be the active object)")
    for ob in objects:
        check_editable(ob, opts.new_action)
    check_hierarchy(objects, path_ob)
    motion = plan_motion(context, scene, path_ob, opts)
    keys, notes = {}, list(motion.notes)
    if not parent_is_static(path_ob) or _is_animated(path_ob):
        notes.append(f"the path '{path_ob.name}' is animated: the bake follows it where it is at frame "
                     f"{scene.frame_current}")
    frames = key_frames(motion.f0, motion.f1, opts.key_step)
    if opts.key_mode != "SPARSE":  # the same motion for every object: compute it once
        t = motion.parameters(frames)
        world = motion.path.curve(t)
        rot = motion.orientation(frames, t)
    for i, ob in enumerate(objects):
        warning = constraint_warning(ob)
        if warning:
            notes.append(warning)
        if opts.key_mode == "SPARSE":
            keys[ob], more = _sparse_keys(ob, motion, opts)
            notes += [f"{ob.name}: {m}" for m in more]
        else:
            parents = parent_matrices(scene, ob, frames, report_progress)
            keys[ob] = _location_keys(ob, world, frames, parents)
            if rot is not None:
                keys[ob] += _rotation_keys(ob, rot, frames, parents)
        if report_progress is not None:
            report_progress(0.8 * (i + 1) / len(objects))
    return Plan(motion, keys, notes)


def apply_plan(plan: Plan, opts) -> int:
    """Write every object's keys; returns the number of keys written."""
    total = 0
    f0, f1 = plan.motion.f0, plan.motion.f1
    for ob, keys in plan.keys.items():  # validate all before writing any
        validate(ob, keys, (f0, f1))
    for ob, keys in plan.keys.items():
        res = write_channels(ob, keys, frame_range=(f0, f1), new_action=opts.new_action)
        total += res.keys_written
    return total


def run_bake(context, scene, objects, path_ob, opts, report_progress=None) -> str:
    """Bake ``objects`` along ``path_ob`` with options ``opts`` (the operator's
    properties or any object with the same attributes); returns the report."""
    plan = plan_bake(context, scene, objects, path_ob, opts, report_progress)
    total = apply_plan(plan, opts)
    recipes.record(scene, plan, path_ob, opts)  # live bakes: what was done, for update_bakes
    m = plan.motion
    per_frame = getattr(m.profile, "cruise_speed", getattr(m.profile, "speed_value", None))
    names = ", ".join(ob.name for ob in plan.keys)
    text = (f"Baked {names} along {m.path.source}: length {m.length:.6g}, frames {m.f0}..{m.f1}, "
            f"{total} keys")
    if per_frame is not None:
        cruise = " cruise" if opts.ease_in > 0 or opts.ease_out > 0 else ""
        text += f",{cruise} speed {per_frame * scene_fps(scene):.6g} per second"
    if plan.notes:
        text += "; " + "; ".join(plan.notes)
    return text


class SPLINE_MOTION_OT_bake_along_curve(SplineMotionOperator, bpy.types.Operator):
    """Key the selected objects moving along the active curve at constant speed in world space (measured by exact
    arc length), optionally turning with the path"""

    bl_idname = "spline_motion.bake_along_curve"
    bl_label = "Bake Along Curve"
    __annotations__ = properties.bake_props()

    @classmethod
    def poll(cls, context):
        ob = context.active_object
        if ob is None or ob.type not in {"CURVE", "CURVES"}:
            cls.poll_message_set("The active object must be the path (a Curve or Curves object), selected last")
            return False
        if not any(o is not ob for o in context.selected_objects):
            cls.poll_message_set("Select the objects to move, then the path")
            return False
        return True

    def run(self, context) -> str:
        scene = context.scene
        path_ob = context.active_object
        objects = selected_others(context, exclude=path_ob)
        n = (scene.frame_end - scene.frame_start + 1) * max(len(objects), 1)
        with progress(context, n) as update:
            return run_bake(context, scene, objects, path_ob, self, update)


CLASSES = (SPLINE_MOTION_OT_bake_along_curve,)
