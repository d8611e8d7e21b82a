"""``spline_motion.retime_motion``: keep the path through an object's keyed positions
and re-time it to constant world-space speed between its first and last location key.

The path is a Catmull-Rom spline through the world positions at the key frames
(centripetal by default), or the path the location F-curves trace now (as Blender
evaluates them). Its exact arc length gives, for each frame of the keyed range, the
point at distance (f - first) / (last - first) * L; the location keys in that range
are replaced by keys every N frames (or sparse keys within a tolerance), on whole
frames plus the first and last key frame.

Holds (consecutive keys at the same place) stay holds: each moving stretch between
holds is re-timed to constant speed within its own frames (``keep_holds``, default on).
Components without keys (location keyed on X only) keep their value and are written
back only when the result moves them.
"""

from __future__ import annotations

import bpy
import numpy as np

from . import anim, properties
from .bones import (
    channel_group,
    check_location_bone,
    in_pose_mode,
    is_bone,
    label,
    owner_is_static,
    owner_maps,
    selected_bones,
    to_location,
    to_world,
)
from .errors import SplineMotionError
from .ops_common import (
    SplineMotionOperator,
    check_editable,
    check_frame_span,
    fit_sparse,
    key_frames,
    selected_others,
)
from .ops_curve import _distinct
from .write import TRANSFORM_GROUP, ChannelKeys, validate, write_channels

ARC_TOL = 1e-10
# F-curves evaluate in float32 (as Blender does): a tighter tolerance only chases rounding noise.
FCURVE_ARC_TOL = 1e-7


class _FCurvePath:
    """The world-space path that the location F-curves of ``owner`` (an object or a pose
    bone) trace, with the speed protocol of ``ArcLengthTable`` (domain, breakpoints, speed):
    the continuous curve Blender's values lie on (``FCurveEvaluator``, ``continuous``).
    Needs a static parent chain (a fixed basis-to-world map).

    Its parameter is the frame, except between breakpoints next to a frame where a channel's
    slope is infinite (Circ easing, like 1 / sqrt(distance)): there frame = lo + W sin^2(pi
    x / 2) at x = (parameter - lo) / W, whose slope vanishes at both ends, so the speed in the
    parameter is smooth and quadrature converges. Parameter and frame agree at every
    breakpoint (the keys among them)."""

    cyclic = False

    def __init__(self, owner, frames: np.ndarray, parent: np.ndarray):
        from .read_keys import channel_evaluators

        self.owner = owner
        self.parent = parent
        self.evals = channel_evaluators(owner.id_data, owner.path_from_id("location"), 3)
        self.domain = (float(frames[0]), float(frames[-1]))
        # the keys, and where eased segments change formula (bounces, the middle of ease in-out)
        b = np.unique(np.concatenate([np.asarray(frames, dtype=float), *(e.breakpoints for e in self.evals)]))
        self.breakpoints = b
        singular = np.unique(np.concatenate([e.singular_frames for e in self.evals]))
        mapped = np.isin(b[:-1], singular) | np.isin(b[1:], singular)
        self._lo, self._hi = b[:-1][mapped], b[1:][mapped]

    def frames(self, t, ends: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Frames at parameters t (float64, t's shape) and d frame / d parameter; ``ends``
        keeps x that far inside the mapped pieces (where the speed's limit is finite but the
        slope infinite)."""
        t = np.asarray(t, dtype=float)
        f, df = t.copy(), np.ones_like(t)
        if self._lo.size == 0:
            return f, df
        j = np.clip(np.searchsorted(self._lo, t, side="right") - 1, 0, self._lo.size - 1)
        lo, hi = self._lo[j], self._hi[j]
        inside = (t >= lo) & (t <= hi)
        w = hi - lo
        x = np.clip((t - lo) / w, ends, 1.0 - ends)
        half = 0.5 * np.pi * x
        # from the nearer end: the distance to a singular end keeps its relative precision
        near = np.where(x <= 0.5, lo + w * np.sin(half) ** 2, hi - w * np.cos(half) ** 2)
        f = np.where(inside, near, f)
        df = np.where(inside, 0.5 * np.pi * np.sin(np.pi * x), df)
        return f, df

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        f, _ = self.frames(t)
        local = np.stack([e(f, continuous=True) for e in self.evals], axis=-1)
        return to_world(self.owner, local.reshape(-1, 3), self.parent[None]).reshape(t.shape + (3,))

    def derivative(self, t) -> np.ndarray:
        """d position / d parameter (world)."""
        f, df = self.frames(t, ends=_MAPPED_ENDS)
        d = np.stack([e.derivative(f, continuous=True) for e in self.evals], axis=-1) * df[..., None]
        return d @ self.parent[:3, :3].T

    def speed(self, t) -> np.ndarray:
        return np.linalg.norm(self.derivative(t), axis=-1)


_MAPPED_ENDS = 1e-4  # the speed at a mapped piece's end is taken this far inside (relative 1e-8 off its limit)


HOLD_TOL = 1e-9  # relative to the size of the motion: consecutive keys this close are a hold


def whole_key_frames(f0: float, f1: float, step: int = 1) -> np.ndarray:
    """Key frames for a dense bake of [f0, f1]: f0, the whole frames ceil(f0), ceil(f0) +
    step, ... inside, and f1 (as Blender's own bake keys whole frames), increasing."""
    key_frames(np.floor(f0), np.ceil(f1), step)  # the step and span checks, with their messages
    whole = np.arange(np.ceil(f0), np.floor(f1) + 1.0, step, dtype=float)
    return np.unique(np.concatenate([[f0], whole, [f1]]))


def sparse_warning(opts, ob, fit, what: str, error: float, unit: str) -> list[str]:
    """Tell the user when sparse keys could not meet the tolerance (there is then a key on
    every frame there; ``error`` is the largest error between frames): a WARNING report
    through ``opts.warn`` (the operator), else a "WARNING: ..." note for the report (CLI)."""
    if fit.within_tolerance:
        return []
    text = (f"{label(ob)}: the {what} turns or moves too fast between frames for the tolerance; it has a key on "
            f"every frame there, and the largest error between frames is {error:.3g} {unit}")
    return _warning(opts, text)


def _warning(opts, text: str) -> list[str]:
    """A WARNING report through ``opts.warn`` (the operator; returns []), else a
    "WARNING: ..." note for the report (CLI)."""
    warn = getattr(opts, "warn", None)
    if callable(warn):
        warn(text)
        return []
    return [f"WARNING: {text}"]


def _check_stepped(owner) -> None:
    """Refuse the F-Curve path on stepped (Constant) location keys: there is no path between them."""
    from .read_keys import CONSTANT

    chans = anim.channels(owner.id_data)
    for i in range(3):
        fc = chans.find(owner.path_from_id("location"), i) if chans is not None else None
        if fc is None or len(fc.keyframe_points) < 2:
            continue
        ipo = np.empty(len(fc.keyframe_points), dtype=np.int32)
        fc.keyframe_points.foreach_get("interpolation", ipo)
        if (ipo[:-1] == CONSTANT).any():
            raise SplineMotionError(
                f"{label(owner)} has stepped (Constant) location keys: the F-curves jump from key to key and have no "
                "path between them to re-time; use Path: Through Keys (a spline through the keyed positions)")


def stretches(frames: np.ndarray, world: np.ndarray, keep_holds: bool) -> tuple[np.ndarray, np.ndarray]:
    """Holds between consecutive keys (k - 1,) bool, and the keys (indices) where moving
    stretches and holds meet (the first and last key included)."""
    size = max(float(np.ptp(world, axis=0).max()), 1.0)
    hold = np.linalg.norm(np.diff(world, axis=0), axis=1) <= HOLD_TOL * size
    if not keep_holds:
        return hold, np.array([0, len(frames) - 1])
    edge = np.zeros(len(frames), bool)
    edge[[0, -1]] = True
    edge[:-1] |= hold
    edge[1:] |= hold
    return hold, np.flatnonzero(edge)


def _check_parent_holds(name: str, frames: np.ndarray, local: np.ndarray, hold: np.ndarray) -> None:
    """Refuse keys in a row at the same place in the parent's space (a hold, as the animator
    keyed it) that a moving parent carries apart in the world (``hold`` (k - 1,): the world
    holds): Retime Motion works in the world, where that is not a hold."""
    size = max(float(np.ptp(local, axis=0).max()), 1.0)
    same = np.linalg.norm(np.diff(local, axis=0), axis=1) <= HOLD_TOL * size
    bad = np.flatnonzero(same & ~hold)
    if bad.size:
        i = int(bad[0])
        raise SplineMotionError(
            f"{name} holds still in its parent's space from frame {frames[i]:g} to {frames[i + 1]:g}, but the "
            "parent moves, so it is no hold in the world, where Retime Motion works; turn off Keep Holds to re-time "
            "through it at constant world speed")


def _plan(scene, owner, opts):
    """The location keys to write for ``owner`` (an object, or a pose bone whose channels
    are F-curves of its armature), its keyed range, length, speeds and report."""
    from ..core import CatmullRom
    from ..core.arclength import ArcLengthTable
    from .read_keys import keyed_components, location_keys, needed_components, no_keys_advice

    ob, name = owner.id_data, label(owner)
    check_editable(ob, opts.new_action)
    lpath = owner.path_from_id("location")
    if is_bone(owner):
        check_location_bone(owner, "re-timing")
        if not keyed_components(ob, lpath, 3):
            raise SplineMotionError(f"{name} has no keys on location; key it first{no_keys_advice(ob, lpath)}")
    frames, local = location_keys(ob, owner)
    frames = np.asarray(frames, dtype=float)
    local = np.asarray(local, dtype=float)
    if len(frames) < 2:
        raise SplineMotionError(f"{name} has {len(frames)} location key(s); re-timing needs at least two")
    f0, f1 = float(frames[0]), float(frames[-1])
    check_frame_span(f0, f1, "the keyed range")
    needs_static = opts.key_mode == "SPARSE" or opts.path_source == "FCURVES"
    static = (owner_is_static(scene, owner, anim.scene_frame(ob, f0), anim.scene_frame(ob, f1))
              if needs_static else False)
    if opts.key_mode == "SPARSE" and not static:
        raise SplineMotionError(f"sparse keys need {name}'s parent to stand still; key every N frames instead")
    world_keys = to_world(owner, local, owner_maps(scene, owner, frames))
    hold, edges = stretches(frames, world_keys, getattr(opts, "keep_holds", True))
    if not static and getattr(opts, "keep_holds", True):
        _check_parent_holds(name, frames, local, hold)
    if opts.path_source == "FCURVES":
        if not static:
            raise SplineMotionError(f"the F-curve path of {name} needs a parent that stands still; "
                                    "use the Catmull-Rom path")
        _check_stepped(owner)
        curve = _FCurvePath(owner, frames, owner_maps(scene, owner, frames)[0])
        key_param = frames
    else:
        curve = CatmullRom(_distinct(world_keys, name), alpha=float(opts.alpha))
        key_param = curve.times[np.concatenate([[0], np.cumsum(~hold)])]
    table = ArcLengthTable(curve, tol=FCURVE_ARC_TOL if opts.path_source == "FCURVES" else ARC_TOL)
    if not table.length > 0:
        raise SplineMotionError(f"{name} does not move between its location keys: nothing to re-time")
    unmeasured = []
    if opts.path_source == "FCURVES" and not table.converged:  # e.g. dense jerky Bezier keys: float32 noise
        unmeasured = _warning(opts, f"{name}: the length of its F-curve path could not be measured to the "
                              f"tolerance ({FCURVE_ARC_TOL:g} relative): its speed, from Blender's float32 "
                              "evaluation of the keys, is too noisy to integrate closer, so the re-timed speed may "
                              "be off by a little more than that; the Catmull-Rom path (Through Keys) is exact")
    s_edge = table.s(key_param[edges])
    s_edge[0], s_edge[-1] = 0.0, table.length
    s_edge = np.maximum.accumulate(s_edge)
    holds = [i for i in range(len(edges) - 1) if s_edge[i + 1] == s_edge[i]]
    for i in holds:  # a hold sits exactly on its keyed place
        s_edge[i + 1] = s_edge[i]
    f_edge = frames[edges]
    rates = np.diff(s_edge) / np.diff(f_edge)  # scene units per frame, per stretch (0 in a hold)

    def arc(t):
        return np.interp(np.asarray(t, dtype=float), f_edge, s_edge)

    def world_at(t):
        return curve(table.t(arc(t)))

    if opts.key_mode == "SPARSE":
        parents = owner_maps(scene, owner, frames[:1])
        lin = parents[0, :3, :3]

        def values(t):
            return to_location(owner, world_at(t), parents)

        def slopes(t, side="right"):
            """Slopes per frame; at a stretch end (a hold meets the motion: a corner) the
            slope on ``side`` of it (0 on the hold's side)."""
            t = np.asarray(t, dtype=float)
            s = arc(t)
            d = curve.derivative(table.t(s))
            size = np.linalg.norm(d, axis=-1, keepdims=True)
            # where the path's own parameter stops (a flat F-curve end), its direction along the arc
            ds = 1e-6 * table.length
            chord = curve(table.t(np.minimum(s + ds, table.length))) - curve(table.t(np.maximum(s - ds, 0.0)))
            d = np.where(size > 1e-9 * table.length, d, chord)
            unit = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-300)
            seg = np.clip(np.searchsorted(f_edge, t, side=side) - 1, 0, len(rates) - 1)
            return np.linalg.solve(lin, (unit * rates[seg][:, None]).T).T

        def world_error(fitted, exact):
            return np.linalg.norm((fitted - exact) @ lin.T, axis=-1)

        cand = np.unique(np.concatenate([np.arange(np.ceil(f0), np.floor(f1) + 1), f_edge]))
        # the hold ends are always keys, with one-sided slopes there (a hold end is a corner)
        fit, more = fit_sparse(f0, f1, values, slopes, opts.tolerance_location, world_error, candidates=cand,
                               what="location", required=f_edge,
                               left_slopes=lambda t: slopes(t, "left"))
        warned = sparse_warning(opts, owner, fit, "motion", fit.max_error, "scene units")
        times, loc, slope, slope_in = fit.times, fit.values, fit.slopes, fit.slopes_left
        note = "; ".join([f"{len(fit)} sparse keys (max error {fit.max_error:.3g})", *more, *warned])
    else:
        times = np.unique(np.concatenate([whole_key_frames(f0, f1, opts.key_step), f_edge]))
        loc, slope, slope_in = to_location(owner, world_at(times), owner_maps(scene, owner, times)), None, None
        note = f"{len(times)} keys"
    if holds:
        note += f"; kept {len(holds)} hold(s)"
    note = "; ".join([note, *unmeasured])
    write = needed_components(keyed_components(ob, lpath, 3), loc, np.array(owner.location, dtype=float))
    if len(write) < 3:
        note += f"; wrote location {', '.join('XYZ'[i] for i in write)} (the others do not change)"
    group = channel_group(owner, TRANSFORM_GROUP)
    keys = [ChannelKeys(lpath, i, times, loc[:, i], None if slope is None else slope[:, i], group,
                        slopes_left=None if slope_in is None else slope_in[:, i]) for i in write]
    moving = rates[rates > 0]
    return keys, (f0, f1), table.length, (float(moving.min()), float(moving.max())), note


def run_retime(context, scene, objects, opts) -> str:
    """Re-time the location keys of ``objects`` (objects, or pose bones whose channels are
    F-curves of their armature); returns the report."""
    from .ops_common import scene_fps

    if not objects:
        raise SplineMotionError("select the objects (or, in Pose Mode, the bones) whose location keys should be "
                                "re-timed")
    plans = [(ob, *_plan(scene, ob, opts)) for ob in objects]
    for ob, keys, rng, *_ in plans:
        validate(ob.id_data, keys, rng)
    parts = []
    for ob, keys, rng, length, (lo, hi), note in plans:
        write_channels(ob.id_data, keys, frame_range=rng, new_action=opts.new_action, keep_extrapolation=True)
        fps = scene_fps(scene)
        speed = f"{lo * fps:.6g}" if np.isclose(lo, hi, rtol=1e-9) else f"{lo * fps:.6g} to {hi * fps:.6g}"
        parts.append(f"{label(ob)}: length {length:.6g} over frames {anim.frames_text(ob.id_data, *rng)} at "
                     f"{speed} per second, {note}")
    return "Re-timed to constant speed: " + "; ".join(parts)


class SPLINE_MOTION_OT_retime_motion(SplineMotionOperator, bpy.types.Operator):
    """Re-time the keyed motion of the selected objects to constant world-space speed along the path through
    their keyed positions, between their first and last location key"""

    bl_idname = "spline_motion.retime_motion"
    bl_label = "Retime Motion"
    __annotations__ = properties.retime_props()

    @classmethod
    def poll(cls, context):
        return cls.poll_selection(context, "Select objects with location keys")

    def run(self, context) -> str:
        if in_pose_mode(context):
            bones = selected_bones(context)
            if not bones:
                raise SplineMotionError("no bones selected: select the bones whose location keys should be re-timed")
            return run_retime(context, context.scene, bones, self)
        return run_retime(context, context.scene, selected_others(context), self)


CLASSES = (SPLINE_MOTION_OT_retime_motion,)
