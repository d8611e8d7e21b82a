"""``spline_motion.smooth_rotation``: rotation along a spherical spline through the
keyed orientations of each selected object, written back in the object's own rotation
mode (hemisphere-continuous quaternions, continuous Euler angles, or continuous axis
angle), replacing its rotation keys between the first and the last key.

Keys are read as orientations (``read_keys.rotation_keys``: any rotation mode, made
hemisphere-consistent), so a quaternion key stored as -q turns the short way. Euler
keys are the animator's values: by default the result passes through each keyed Euler
value at its key and turns as many whole times between keys as the keys play
(``core.turns``); ``shortest_turns`` turns the short way instead (Blender's
Discontinuity (Euler) Filter, then smooth). By default the spline passes through every
key at its frame. Components without keys keep their value and are written back only
when the result moves them.
"""

from __future__ import annotations

import bpy
import numpy as np

from . import properties
from .bones import channel_group, in_pose_mode, is_bone, label, selected_bones
from .errors import SplineMotionError
from .ops_common import (
    SplineMotionOperator,
    check_editable,
    check_frame_span,
    fit_sparse,
    rotation_channel_values,
    selected_others,
)
from .ops_retime import sparse_warning, whole_key_frames
from .read_keys import COMPONENTS
from .write import TRANSFORM_GROUP, ChannelKeys, validate, write_channels

FD_STEP = 1e-3  # frames: central differences of Euler / axis-angle slopes for sparse keys


KEY_MATCH = 1e-5  # radians: a written Euler value at a key frame this close to the keyed one is that value


def rotation_curve(method: str, frames: np.ndarray, quats: np.ndarray, constant_angular_speed: bool = False):
    """The core rotation curve for ``method`` (an operator enum: SLERP, SQUAD,
    CATMULL_ROM, C2, BSPLINE) through keys (frames (n,), quats (n, 4)), re-timed to
    constant angular speed over the same frames when asked."""
    from ..core.rotation_methods import rotation_curve as core_rotation_curve

    if len(frames) < 2:
        raise SplineMotionError(f"smoothing needs at least 2 rotation keys, found {len(frames)}")
    try:
        return core_rotation_curve(method.lower(), frames, quats, constant_angular_speed=constant_angular_speed)
    except ValueError as err:
        raise SplineMotionError(f"{method.replace('_', ' ').title()} cannot use these keys: {err}") from None


def _segment_samples(frames: np.ndarray, per_segment: int) -> np.ndarray:
    """(m, s) frames from each key to the next (both included), s = per_segment."""
    u = np.linspace(0.0, 1.0, per_segment)
    t = frames[:-1, None] + u[None] * np.diff(frames)[:, None]
    t[:, -1] = frames[1:]
    return t


def _samples_per_segment(euler: np.ndarray) -> int:
    """Enough samples per segment that the keyed Euler playback turns less than pi / 8
    between samples (the angular speed is at most the sum of the channel rates)."""
    widest = float(np.abs(np.diff(euler, axis=0)).sum(axis=1).max())
    return int(min(16 + np.ceil(8.0 * widest / np.pi), 4096))


def _with_turns(owner, method: str, curve, frames: np.ndarray, evaluators, euler: np.ndarray):
    """``curve`` with the whole extra turns that the Euler keys of ``owner`` (an object
    or a pose bone) play between keys (``core.turns``); ``curve`` itself when the keys
    turn less than that."""
    from ..core.euler import from_euler
    from ..core.rotation_methods import rotation_curve as core_rotation_curve
    from ..core.turns import WithTurns, extra_turns

    t = _segment_samples(frames, _samples_per_segment(euler))
    playback = from_euler(np.stack([e(t) for e in evaluators], axis=-1), owner.rotation_mode)
    k, axes = extra_turns(curve(t.ravel()).reshape(t.shape + (4,)), playback)
    if not k.any():
        return curve
    if method == "BSPLINE":
        raise SplineMotionError(
            f"the Euler keys of {label(owner)} turn more than half a turn between keys, which B-Spline cannot keep "
            "(it passes near the keys, not through them): pick a method that passes through the keys, or turn "
            "on Shortest Turns")
    return WithTurns(curve, frames, k, axes, lambda times, q: core_rotation_curve(method.lower(), times, q))


def _plan(ob, opts, owner=None) -> tuple[list[ChannelKeys], tuple[float, float], str]:
    """The rotation keys to write for ``owner`` (default ``ob`` itself; or a pose bone
    of the armature ``ob``, whose channels are F-curves of ``ob``), its keyed range and
    the report."""
    from ..core.keyfit import euler_angle_error, quaternion_angle_error
    from ..core.rotation_curves import ConstantAngularSpeed
    from ..core.turns import WithTurns
    from .read_keys import channel_evaluators, keyed_components, needed_components, rotation_keys, rotation_path

    owner = ob if owner is None else owner
    name = label(owner)
    check_editable(ob, opts.new_action)
    path, size = rotation_path(owner)
    fpath = owner.path_from_id(path)  # the F-curve data path (pose.bones["name"].rotation_* for a bone)
    if is_bone(owner) and not keyed_components(ob, fpath, size):
        raise SplineMotionError(f"{name} has no keys on {path} (its rotation mode is {owner.rotation_mode}); "
                                "key it first")
    evaluators = channel_evaluators(ob, fpath, size)
    frames, quats = rotation_keys(ob, owner)
    frames = np.asarray(frames, dtype=float)
    quats = np.asarray(quats, dtype=float)
    if len(frames) < 2:
        raise SplineMotionError(f"{name} has {len(frames)} rotation key(s); smoothing needs at least two")
    f0, f1 = float(frames[0]), float(frames[-1])
    check_frame_span(f0, f1, "the keyed range")
    keyed = np.stack([e(frames) for e in evaluators], axis=1)  # channel values at the keys
    keep_turns = path == "rotation_euler" and not getattr(opts, "shortest_turns", False)
    curve = rotation_curve(opts.method, frames, quats)
    if keep_turns:
        curve = _with_turns(owner, opts.method, curve, frames, evaluators, keyed)
    if opts.constant_angular_speed:
        try:
            curve = ConstantAngularSpeed(curve)
        except ValueError as err:
            raise SplineMotionError(f"{name}: {err}") from None
    reference = keyed[0] if keep_turns else _first_key_value(ob, f0, owner)
    # dense samples for continuity (less than pi / 8 between them), on the curve's own pieces
    dense = _segment_samples(np.asarray(curve.breakpoints, dtype=float),
                             _samples_per_segment(keyed) if keep_turns else 16).ravel()
    hit_keys = keep_turns and not opts.constant_angular_speed

    def values(t):
        t = np.asarray(t, dtype=float)
        grid = np.unique(np.concatenate([[f0], t, dense]))
        out = rotation_channel_values(owner, curve(grid), reference)[1][np.searchsorted(grid, t)]
        if hit_keys:  # the keyed Euler values themselves at their frames (checked, then exact)
            at = np.isin(t, frames)
            want = keyed[np.searchsorted(frames, t[at])]
            off = np.abs(out[at] - want).max() if at.any() else 0.0
            if off > KEY_MATCH:
                raise SplineMotionError(
                    f"the smoothed rotation of {name} cannot keep its keyed Euler values ({np.degrees(off):.3g} "
                    "degrees off at a key: keys at gimbal lock, or keys that turn about several axes at once); "
                    "turn on Shortest Turns")
            out[at] = want
        return out

    if opts.key_mode == "SPARSE":
        if path == "rotation_axis_angle":
            raise SplineMotionError(f"sparse rotation keys need {name} in Quaternion or Euler rotation mode "
                                    "(not Axis Angle); change its mode or key every N frames")

        def slopes(t):
            t = np.asarray(t, dtype=float)
            lo, hi = np.maximum(t - FD_STEP, f0), np.minimum(t + FD_STEP, f1)
            v = values(np.concatenate([lo, hi]))
            return (v[t.size:] - v[: t.size]) / (hi - lo)[:, None]

        err = quaternion_angle_error if path == "rotation_quaternion" else euler_angle_error(owner.rotation_mode)
        # keys may sit at the original key frames too
        cand = np.unique(np.concatenate([np.arange(np.ceil(f0), np.floor(f1) + 1), frames]))
        fit, more = fit_sparse(f0, f1, values, slopes, opts.tolerance_rotation, err, candidates=cand,
                               what="rotation")
        warned = sparse_warning(opts, owner, fit, "rotation", np.degrees(fit.max_error), "degrees")
        times, vals, slope = fit.times, fit.values, fit.slopes
        note = "; ".join([f"{len(fit)} sparse keys (max error {np.degrees(fit.max_error):.3g} deg)", *more, *warned])
    else:
        times = whole_key_frames(f0, f1, opts.key_step)
        if not opts.constant_angular_speed:  # hit every key at its own frame, subframe keys included
            times = np.unique(np.concatenate([times, frames]))
        vals, slope = values(times), None
        note = f"{len(times)} keys"
    static = np.array(getattr(owner, path), dtype=float)
    write = needed_components(keyed_components(ob, fpath, size), vals, static)
    group = channel_group(owner, TRANSFORM_GROUP)
    keys = [ChannelKeys(fpath, i, times, vals[:, i], None if slope is None else slope[:, i], group) for i in write]
    names = COMPONENTS[path]
    if len(write) < size:
        note += f"; wrote {', '.join(str(names[i]) for i in write)} (the others do not change)"
    turned = getattr(curve, "curve", curve)
    if isinstance(turned, WithTurns):
        note += f"; kept {int(np.abs(turned.turns).sum())} extra whole turn(s) between keys"
    return keys, (f0, f1), note


def _first_key_value(ob, frame: float, owner=None):
    """The stored rotation channel values of ``owner`` (default ``ob``; or a pose bone of
    ``ob``) at ``frame`` (continuity starts there)."""
    from . import anim
    from .read_keys import rotation_path

    owner = ob if owner is None else owner
    path, size = rotation_path(owner)
    chans = anim.channels(ob)
    out = np.array(getattr(owner, path), dtype=float)
    if chans is not None:
        for i in range(size):
            fc = chans.find(owner.path_from_id(path), i)
            if fc is not None:
                out[i] = fc.evaluate(frame)
    return out


def run_smooth(context, scene, objects, opts) -> str:
    """Smooth the rotation of ``objects`` (objects, or pose bones whose channels are
    F-curves of their armature object); returns the report. Everything is planned and
    validated before anything is written."""
    if not objects:
        raise SplineMotionError("select the objects (or, in Pose Mode, the bones) whose rotation keys should be "
                                "smoothed")
    plans = [(owner, *_plan(owner.id_data, opts, owner)) for owner in objects]
    for owner, keys, rng, _note in plans:
        validate(owner.id_data, keys, rng)
    parts = []
    for owner, keys, rng, note in plans:
        write_channels(owner.id_data, keys, frame_range=rng, new_action=opts.new_action)
        channel = keys[0].data_path.rsplit(".", 1)[-1]
        parts.append(f"{label(owner)} ({channel}, frames {rng[0]:g}..{rng[1]:g}, {note})")
    how = dict((m[0], m[1]) for m in properties.ROTATION_METHODS)[opts.method]
    speed = ", constant angular speed" if opts.constant_angular_speed else ""
    turns = ", shortest turns" if getattr(opts, "shortest_turns", False) else ""
    return f"Smoothed rotation with {how}{speed}{turns}: " + "; ".join(parts)


class SPLINE_MOTION_OT_smooth_rotation(SplineMotionOperator, bpy.types.Operator):
    """Rotate the selected objects (in Pose Mode: the selected bones) along a spherical spline through their keyed
    orientations (no flips, no gimbal jumps), written in each one's own rotation mode"""

    bl_idname = "spline_motion.smooth_rotation"
    bl_label = "Smooth Rotation"
    __annotations__ = properties.rotation_props()

    @classmethod
    def poll(cls, context):
        return cls.poll_selection(context, "Select objects with rotation keys")

    def run(self, context) -> str:
        if in_pose_mode(context):
            bones = selected_bones(context)
            if not bones:
                raise SplineMotionError("no bones selected: select the bones whose rotation keys should be smoothed")
            return run_smooth(context, context.scene, bones, self)
        return run_smooth(context, context.scene, selected_others(context), self)


CLASSES = (SPLINE_MOTION_OT_smooth_rotation,)
