"""``spline_motion.smooth_rotation``: rotation along a spherical spline through the
keyed orientations of each selected object, written back in the object's own rotation
mode (hemisphere-continuous quaternions, continuous Euler angles, or continuous axis
angle), replacing its rotation keys between the first and the last key.

Keys are read as orientations (``read_keys.rotation_keys``: any rotation mode, made
hemisphere-consistent), so a quaternion key stored as -q turns the short way. Euler
keys are the animator's values: by default the result passes through each keyed Euler
value at its key and turns as many whole times between keys as the keys play
(``core.turns``; keys about several axes: in-between keys from the playback); axis-angle
keys keep their played turns too; ``shortest_turns`` turns the short way instead (Blender's
Discontinuity (Euler) Filter, then smooth). By default the spline passes through every
key at its frame. Components without keys keep their value and are written back only
when the result moves them.
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from . import anim, properties
from .bones import channel_group, in_pose_mode, is_bone, label, selected_bones
from .errors import SplineMotionError
from .ops_common import (
    SplineMotionOperator,
    check_editable,
    check_frame_span,
    fit_sparse,
    progress,
    rotation_channel_values,
    selected_others,
)
from .ops_retime import sparse_warning, whole_key_frames
from .read_keys import COMPONENTS, needed_components, no_keys_advice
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


def _playback_quats(owner, path: str, values: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) Blender plays for Euler or axis-angle channel values (..., 3 or 4)
    (an axis-angle axis is normalized; a zero axis is the identity, as in Blender)."""
    from ..core.euler import from_euler
    from .read_keys import axis_angle_to_quaternion

    if path == "rotation_euler":
        return from_euler(values, owner.rotation_mode)
    return axis_angle_to_quaternion(values)


SUB_TURN = np.pi / 4  # radians: a segment with extra turns about several axes is cut into pieces turning less


def _one_axis(quats: np.ndarray, axes: np.ndarray, k: np.ndarray) -> bool:
    """True when every orientation (..., 4) is the first one turned about one fixed world
    axis, and that axis is the one the extra turns ``k`` (m,) spin about (``axes`` (m, 3))."""
    from ..core.quaternion import conjugate, multiply, to_rotation_vector

    q = quats.reshape(-1, 4)
    rel = to_rotation_vector(multiply(q, conjugate(q[:1])))
    a = axes[np.flatnonzero(k)[0]]
    return bool(np.linalg.norm(np.cross(rel, a), axis=-1).max() < 1e-6
                and np.abs(np.cross(axes[k != 0], a)).max() < 1e-6)


def _with_turns(owner, path: str, method: str, curve, frames: np.ndarray, evaluators, keyed: np.ndarray):
    """(curve, note): ``curve`` turning as many whole extra times between keys as the Euler
    or axis-angle keys play; ``curve`` itself when the keys never turn more than the short
    way. Keys about one axis: ``core.turns.WithTurns`` (exactly the method applied to the
    keyed angles). Keys about several axes: each segment with extra turns gets keys of
    Blender's own playback in between (every piece turns less than ``SUB_TURN``), and the
    method runs through all keys: smooth by construction, through every key, turning as
    played."""
    from ..core.quaternion import make_continuous
    from ..core.rotation_methods import rotation_curve as core_rotation_curve
    from ..core.turns import WithTurns, extra_turns

    t = _segment_samples(frames, _samples_per_segment(keyed))
    playback = _playback_quats(owner, path, np.stack([e(t) for e in evaluators], axis=-1))
    k, axes = extra_turns(curve(t.ravel()).reshape(t.shape + (4,)), playback)
    if not k.any():
        return curve, ""
    if method == "BSPLINE":
        raise SplineMotionError(
            f"the keys of {label(owner)} turn more than half a turn between keys, which B-Spline cannot keep "
            "(it passes near the keys, not through them): pick a method that passes through the keys, or turn "
            "on Shortest Turns")
    extra = int(np.abs(k).sum())
    if _one_axis(playback, axes, k):
        # one axis for every segment, the turns signed along it: a segment without extra
        # turns has no axis of its own (its rounding noise would pick one, even reversed)
        a = axes[np.flatnonzero(k)[0]]
        k = k * np.where(axes @ a < 0, -1, 1)
        axes = np.broadcast_to(a, axes.shape).copy()
        spun = WithTurns(curve, frames, k, axes, lambda times, q: core_rotation_curve(method.lower(), times, q))
        return spun, f"kept {extra} whole turn(s) more than the short way between keys"
    from ..core.quaternion import angle_between

    turn = angle_between(playback[:, 1:], playback[:, :-1]).sum(axis=1)  # played turn per segment (m,)
    pieces = np.where(k != 0, np.ceil(turn / SUB_TURN), 1).astype(int)
    inner = np.concatenate([frames[i] + np.arange(1, n) / n * (frames[i + 1] - frames[i])
                            for i, n in enumerate(pieces)] + [np.zeros(0)])
    times = np.unique(np.concatenate([frames, inner]))
    quats = make_continuous(_playback_quats(owner, path, np.stack([e(times) for e in evaluators], axis=-1)))
    dense = rotation_curve(method, times, quats)
    t2 = _segment_samples(times, _samples_per_segment(np.stack([e(times) for e in evaluators], axis=1)))
    p2 = _playback_quats(owner, path, np.stack([e(t2) for e in evaluators], axis=-1))
    if extra_turns(dense(t2.ravel()).reshape(t2.shape + (4,)), p2)[0].any():
        raise SplineMotionError(f"the keys of {label(owner)} spin about several axes too fast to follow; "
                                "turn on Shortest Turns or add keys")
    return dense, (f"kept {extra} whole turn(s) more than the short way between keys "
                   f"({inner.size} in-between keys from Blender's playback)")


def mode_name(owner) -> str:
    """The Rotation Mode of ``owner`` (an object or a pose bone) as Blender's menu names it
    ("XYZ Euler", "Quaternion (WXYZ)", "Axis Angle")."""
    return owner.bl_rna.properties["rotation_mode"].enum_items[owner.rotation_mode].name


_ROTATION_KINDS = {"rotation_euler": "Euler", "rotation_quaternion": "quaternion", "rotation_axis_angle": "axis-angle"}


class FCurveIndex:
    """The F-curves of one ID by (data path, index), read in one pass over its channels:
    every bone of an armature then finds its own without a scan over all of them."""

    def __init__(self, ob):
        from . import anim

        self.channels = anim.channels(ob)
        self.by_path: dict[str, dict[int, object]] = {}
        for fc in self.channels or ():
            self.by_path.setdefault(fc.data_path, {}).setdefault(fc.array_index, fc)  # the first, as find()

    def find(self, data_path: str, index: int):
        """The F-curve of (data_path, index), or None."""
        return self.by_path.get(data_path, {}).get(index)

    def keyed(self, data_path: str, size: int) -> list[int]:
        """Indices of the components of ``data_path`` that have keys (``read_keys.keyed_components``)."""
        return [i for i in range(size) if (fc := self.find(data_path, i)) is not None and len(fc.keyframe_points)]


@dataclass
class RotationKeys:
    """The rotation keys of one target, read once.

    path, size, fpath : its rotation channel, components, and F-curve data path
        (``pose.bones["name"].rotation_*`` for a bone).
    keep_turns : Euler / axis-angle keys whose played whole turns are kept.
    evaluators : per component, ``KeyedChannel`` (keyed; evaluated as ``FCurveEvaluator``) or
        ``StaticChannel``.
    keyed : the components with keys.
    frames : (k,) the union of the key frames; values : (k, size) the channel values
        there (as Blender plays them); quats : (k, 4) the keyed orientations, unit.
    """

    path: str
    size: int
    fpath: str
    keep_turns: bool
    evaluators: list
    keyed: list[int]
    frames: np.ndarray
    values: np.ndarray
    quats: np.ndarray

    @property
    def span(self) -> tuple[float, float]:
        """(first, last) key frame."""
        return float(self.frames[0]), float(self.frames[-1])


def _check_keys_kind(ob, owner, path: str, fpath: str, keep_turns: bool, fcurves: FCurveIndex | None = None) -> None:
    """Refuse keys of another rotation mode than that of ``owner`` (the object ``ob`` or one
    of its pose bones; its mode was changed after keying), and stepped (Constant) keys more
    than half a turn apart when turns should be kept (stepped keys play no rotation between
    them, so no turns either). ``fpath``: the F-curve data path of ``path``."""
    from .read_keys import CONSTANT

    fcurves = FCurveIndex(ob) if fcurves is None else fcurves
    if fcurves.channels is None:
        return
    prefix = fpath[: len(fpath) - len(path)]  # 'pose.bones["name"].' for a bone, '' for an object
    mine = list(fcurves.by_path.get(fpath, {}).values())
    if not mine:
        other = sorted({_ROTATION_KINDS[p[len(prefix):]] for p in fcurves.by_path
                        if p.startswith(prefix) and p[len(prefix):] in _ROTATION_KINDS})
        if other:
            raise SplineMotionError(
                f"{label(owner)} has {' and '.join(other)} rotation keys, but its Rotation Mode was changed to "
                f"{mode_name(owner)}: set the mode back, or key the rotation in this mode")
        return
    if not keep_turns:
        return
    for fc in mine:
        ipo = np.empty(len(fc.keyframe_points), dtype=np.int32)
        fc.keyframe_points.foreach_get("interpolation", ipo)
        co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
        fc.keyframe_points.foreach_get("co", co)
        if ((ipo[:-1] == CONSTANT) & (np.abs(np.diff(co[1::2].astype(float))) > np.pi)).any():
            raise SplineMotionError(
                f"{label(owner)} has stepped (Constant) rotation keys: they jump from key to key with no rotation "
                "between them, so there are no turns to keep; turn on Shortest Turns to smooth through the keyed "
                "orientations the short way (or make the keys Bezier or Linear)")


def _keeps_turns(owner, opts) -> bool:
    """Whether the played whole turns of the keys are kept: Euler and axis-angle keys,
    unless Shortest Turns is on."""
    return owner.rotation_mode != "QUATERNION" and not getattr(opts, "shortest_turns", False)


def check_target(ob, owner, opts, fcurves: FCurveIndex) -> None:
    """Refuse what cannot be smoothed before anything is read: an ID that cannot be keyed,
    keys of another rotation mode, stepped keys whose turns should be kept, a bone
    without keys on its rotation channel."""
    from .read_keys import rotation_path

    check_editable(ob, opts.new_action)
    path, size = rotation_path(owner)
    fpath = owner.path_from_id(path)
    _check_keys_kind(ob, owner, path, fpath, _keeps_turns(owner, opts), fcurves)
    if is_bone(owner) and not fcurves.keyed(fpath, size):
        raise SplineMotionError(f"{label(owner)} has no keys on {path} (its Rotation Mode is {mode_name(owner)}); "
                                f"key it first{no_keys_advice(ob, fpath)}")


class KeyedChannel:
    """A keyed F-curve read for its keys only (``co`` (n, 2) float32 frame, value), with the
    ``FCurveEvaluator`` protocol: the evaluator (handles, interpolation) is read when values
    off the keys are asked for. Quaternion keys on shared frames need no more."""

    def __init__(self, fcurve, co: np.ndarray):
        self.fcurve = fcurve
        self.co = co
        self._evaluator = None

    @classmethod
    def read(cls, fcurve):
        """The keys of ``fcurve``; a full ``FCurveEvaluator`` where it has modifiers or keys out
        of time order (which it refuses with its message, or reads)."""
        from .read_keys import FCurveEvaluator

        kp = fcurve.keyframe_points
        co = np.empty(2 * len(kp), np.float32)
        kp.foreach_get("co", co)
        co = co.reshape(-1, 2)
        if len(fcurve.modifiers) or not co.shape[0] or (np.diff(co[:, 0]) < 0).any():
            return FCurveEvaluator(fcurve)
        return cls(fcurve, co)

    def evaluator(self):
        """The full ``FCurveEvaluator`` of the F-curve (read once)."""
        from .read_keys import FCurveEvaluator

        if self._evaluator is None:
            self._evaluator = FCurveEvaluator(self.fcurve)
        return self._evaluator

    def __call__(self, frames) -> np.ndarray:
        return self.evaluator()(frames)

    def derivative(self, frames) -> np.ndarray:
        return self.evaluator().derivative(frames)


def _at_key_frames(evaluator, frames: np.ndarray) -> np.ndarray:
    """The evaluator's values at ``frames`` (k,); a channel keyed at exactly those frames
    plays its key values there, which are taken as they are (no evaluation)."""
    co = evaluator.co
    if co.shape[0] == frames.size and co.shape[0] and np.array_equal(co[:, 0].astype(float), frames):
        return co[:, 1].astype(float)
    return evaluator(frames)


def read_rotation_keys(ob, owner, opts, fcurves: FCurveIndex) -> RotationKeys:
    """The rotation keys of ``owner`` (``ob`` or one of its pose bones), each F-curve read
    once: the values at the union of the key frames (as ``read_keys.keyed_values``) and the
    orientations (as ``read_keys.rotation_keys``: quaternion keys normalized, signs kept)."""
    from .read_keys import StaticChannel, channel_evaluators, rotation_path

    path, size = rotation_path(owner)
    fpath = owner.path_from_id(path)
    keyed = fcurves.keyed(fpath, size)
    if not keyed:
        channel_evaluators(ob, fpath, size)  # refuses, with its message (no animation, no keys)
        raise SplineMotionError(f"{label(owner)} has no keys on {path}; key it first{no_keys_advice(ob, fpath)}")
    static = np.array(getattr(owner, path), dtype=float).reshape(-1)
    evaluators = [KeyedChannel.read(fcurves.find(fpath, i)) if i in keyed else StaticChannel(static[i])
                  for i in range(size)]
    frames = np.unique(np.concatenate([e.co[:, 0] for e in evaluators])).astype(float)
    values = np.stack([_at_key_frames(e, frames) for e in evaluators], axis=1)
    if path == "rotation_quaternion":
        norm = np.linalg.norm(values, axis=1, keepdims=True)
        if (norm == 0).any():
            f = frames[int(np.argmax(norm[:, 0] == 0))]
            raise SplineMotionError(f"{label(owner)} has a zero quaternion key at frame {f:g}; it is not a rotation")
        quats = values / norm
    else:
        quats = _playback_quats(owner, path, values)
    if len(frames) < 2:
        raise SplineMotionError(f"{label(owner)} has {len(frames)} rotation key(s); smoothing needs at least two")
    check_frame_span(float(frames[0]), float(frames[-1]), "the keyed range")
    return RotationKeys(path, size, fpath, _keeps_turns(owner, opts), evaluators, keyed, frames, values, quats)


OVERSHOOT_RATIO = 1.5  # a key segment turning more than this times the keys' own turn ...
OVERSHOOT_EXCESS = np.radians(10.0)  # ... and more than this (radians) beyond it swings off the keyed path
HOLD = np.radians(0.01)  # radians: keys closer than this are a hold
MEASURE_STEP = 1.0  # frames between the samples that measure a segment's turn (16 per segment at least) ...
MEASURE_SAMPLES = 200_000  # ... or, over a longer range, this many samples in all


def _measure_grid(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(grid, starts): sample frames over the keys (k,) (every key frame, a sample every
    ``MEASURE_STEP`` frames, at most ``MEASURE_SAMPLES`` of these, and 16 per segment at
    least) and the index of each key but the last in the grid, for ``np.add.reduceat`` of
    the sample-to-sample angles per segment."""
    f0, f1 = float(frames[0]), float(frames[-1])
    step = max(MEASURE_STEP, (f1 - f0) / MEASURE_SAMPLES)
    steps = np.ceil(f0) + step * np.arange(int(np.floor((f1 - np.ceil(f0)) / step)) + 1)  # whole frames
    grid = np.unique(np.concatenate([frames, steps[steps < f1], _segment_samples(frames, 16).ravel()]))
    return grid, np.searchsorted(grid, frames[:-1])


def segment_turns(quats: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """(..., m): the turn (radians) of each key segment: the sum of the angles between
    consecutive samples quats (..., g, 4) on a ``_measure_grid`` (a lower bound of the turn
    played, near it at a frame or finer)."""
    from ..core.quaternion import angle_between

    return np.add.reduceat(angle_between(quats[..., :-1, :], quats[..., 1:, :]), starts, axis=-1)


def swing_figures(quats: np.ndarray, keys: np.ndarray, frames: np.ndarray, grid: np.ndarray,
                  starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(turn, stray), each (..., m): per key segment, the turn (radians) of the rotations
    quats (..., g, 4) sampled at ``_measure_grid`` frames grid (g,), and their largest angle
    from the segment's first key (keys (..., k, 4) at frames (k,)); vectorized over the
    leading axes (bones smoothed together)."""
    from ..core.quaternion import angle_between

    seg = np.minimum(np.searchsorted(frames, grid, side="right") - 1, frames.size - 2)
    stray = np.maximum.reduceat(angle_between(quats, keys[..., seg, :]), starts, axis=-1)
    return segment_turns(quats, starts), stray


def overshoot_warning(opts, owner, rk: RotationKeys, quats: np.ndarray | None, grid: np.ndarray,
                      starts: np.ndarray, figures: tuple[np.ndarray, np.ndarray] | None = None) -> list[str]:
    """A WARNING (``ops_retime._warning``) when the result of ``owner`` (rotations quats
    (g, 4) at the ``_measure_grid`` frames ``grid``) swings off its keys: a key segment that
    turns more than ``OVERSHOOT_RATIO`` times what its keys turn and more than
    ``OVERSHOOT_EXCESS`` beyond it. The keys' turn is the angle between them (Slerp's), or
    for Euler / axis-angle keys whose played turns are kept the turn Blender plays from the
    keys, if more. A hold (keys less than ``HOLD`` apart) warns only when the result
    strays more than ``OVERSHOOT_EXCESS`` from the held orientation (the drift within
    holds is a known limit, README). B-Spline is not measured (it passes near the keys:
    a key segment's turn is not the keys'). ``figures``: ``swing_figures`` of quats when
    already measured (then quats may be None)."""
    from ..core.quaternion import angle_between
    from .ops_retime import _warning

    if opts.method == "BSPLINE":  # it passes near the keys, not through them: its segments are not the keys'
        return []
    turn, stray = figures if figures is not None else swing_figures(quats, rk.quats, rk.frames, grid, starts)
    keys = angle_between(rk.quats[:-1], rk.quats[1:])
    if rk.keep_turns:
        played = _playback_quats(owner, rk.path, np.stack([e(grid) for e in rk.evaluators], axis=-1))
        keys = np.maximum(keys, segment_turns(played, starts))
    hold = keys < HOLD
    over = np.where(hold, stray > OVERSHOOT_EXCESS,
                    (turn > OVERSHOOT_RATIO * keys) & (turn - keys > OVERSHOOT_EXCESS))
    if not over.any():
        return []
    i = int(np.argmax(np.where(over, np.where(hold, stray, turn - keys), -np.inf)))
    more = f" (and {int(over.sum()) - 1} more segment(s))" if over.sum() > 1 else ""
    how = dict((m[0], m[1]) for m in properties.ROTATION_METHODS)[opts.method]
    between = (f"{label(owner)}: between the keys at frames "
               f"{anim.frames_text(owner.id_data, rk.frames[i], rk.frames[i + 1], sep=' and ')}")
    what = (f"{between}, a hold, the smoothed rotation strays {np.degrees(stray[i]):.0f} degrees from the held "
            "orientation" if hold[i] else
            f"{between} the smoothed rotation turns {np.degrees(turn[i]):.0f} degrees, where the keys turn "
            f"{np.degrees(keys[i]):.0f} degrees")
    return _warning(opts, (
        f"{what}{more}: with unevenly spaced keys {how} swings off the keyed path; add keys there, space the keys "
        f"more evenly, or {_CLOSER.get(opts.method, 'use Squad or Slerp, which stay closer to it')}"))


_CLOSER = {"SQUAD": "use Slerp, which follows the keys' own path"}  # the advice of ``overshoot_warning``


def _smooth_curve(owner, opts, rk: RotationKeys):
    """(curve, note, warnings): the rotation curve of the method through the keys, with the
    played turns kept (``_with_turns``) and re-timed to constant angular speed when asked;
    ``overshoot_warning`` of its path."""
    from ..core.rotation_curves import ConstantAngularSpeed

    curve = rotation_curve(opts.method, rk.frames, rk.quats)
    turns_note = ""
    if rk.keep_turns:
        curve, turns_note = _with_turns(owner, rk.path, opts.method, curve, rk.frames, rk.evaluators, rk.values)
    grid, starts = _measure_grid(rk.frames)  # re-timing keeps the path: measured before it
    warned = overshoot_warning(opts, owner, rk, curve(grid), grid, starts)
    if opts.constant_angular_speed:
        try:
            curve = ConstantAngularSpeed(curve)
        except ValueError as err:
            raise SplineMotionError(f"{label(owner)}: {err}") from None
    return curve, turns_note, warned


def _channel_values(ob, owner, opts, rk: RotationKeys, curve, turns_note: str, fcurves: FCurveIndex | None = None):
    """values(t) -> (len(t), size): the channel values of ``curve`` at frames t, continuous
    from the first key (Euler: through the keyed values at their frames)."""
    f0, _ = rk.span
    # axis-angle keys that never turn more than the short way are read as orientations only
    keep_values = rk.keep_turns and (rk.path == "rotation_euler" or bool(turns_note))
    reference = rk.values[0] if keep_values else _first_key_value(ob, f0, owner, fcurves)
    # dense samples for continuity (less than pi / 8 between them), on the curve's own pieces
    dense = _segment_samples(np.asarray(curve.breakpoints, dtype=float),
                             _samples_per_segment(rk.values) if rk.keep_turns else 16).ravel()
    # Euler keys: the keyed values themselves (axis-angle: the keyed orientations, by construction)
    hit_keys = keep_values and rk.path == "rotation_euler" and not opts.constant_angular_speed
    frames, keyed = rk.frames, rk.values

    def values(t):
        t = np.asarray(t, dtype=float)
        grid = np.unique(np.concatenate([[f0], t, dense]))
        out = rotation_channel_values(owner, curve(grid), reference)[1][np.searchsorted(grid, t)]
        if hit_keys:  # the keyed Euler values themselves at their frames (checked, then exact)
            at = np.isin(t, frames)
            want = keyed[np.searchsorted(frames, t[at])]
            off = np.abs(out[at] - want).max() if at.any() else 0.0
            if off > KEY_MATCH and opts.method == "BSPLINE":
                raise SplineMotionError(
                    f"B-Spline passes near the keys, not through them, so the smoothed rotation of {label(owner)} "
                    f"cannot keep its keyed Euler values ({np.degrees(off):.3g} degrees off at a key); turn on "
                    "Shortest Turns, or pick a method that passes through the keys (Catmull-Rom, Smooth (C2), "
                    "Squad or Slerp)")
            if off > KEY_MATCH:
                raise SplineMotionError(
                    f"the smoothed rotation of {label(owner)} cannot keep its keyed Euler values "
                    f"({np.degrees(off):.3g} degrees off at a key: keys at gimbal lock, or keys that turn about "
                    "several axes at once); turn on Shortest Turns")
            out[at] = want
        return out

    return values


def _sparse_keys(owner, opts, rk: RotationKeys, values):
    """(times, values, slopes, incoming slopes, note) of sparse Bezier keys within the tolerance."""
    from ..core.keyfit import euler_angle_error, quaternion_angle_error

    if rk.path == "rotation_axis_angle":
        raise SplineMotionError(f"sparse rotation keys need {label(owner)} in Quaternion or Euler rotation mode "
                                "(not Axis Angle); change its mode or key every N frames")
    frames = rk.frames
    f0, f1 = rk.span

    def slopes(t, side=None):
        """Central differences; at a key frame one-sided (``side`` "left", default
        "right"): a Slerp turns a corner there."""
        t = np.asarray(t, dtype=float)
        at_key = np.isin(t, frames)
        ahead = at_key & (side != "left") & (t < f1)
        behind = at_key & ~ahead & (t > f0)
        lo = np.where(ahead, t, np.maximum(t - FD_STEP, f0))
        hi = np.where(behind, t, np.minimum(t + FD_STEP, f1))
        v = values(np.concatenate([lo, hi]))
        return (v[t.size:] - v[: t.size]) / (hi - lo)[:, None]

    err = quaternion_angle_error if rk.path == "rotation_quaternion" else euler_angle_error(owner.rotation_mode)
    # keys may sit at the original key frames too
    cand = np.unique(np.concatenate([np.arange(np.ceil(f0), np.floor(f1) + 1), frames]))
    # the key frames are always keys (on or off whole frames), with one-sided slopes there
    fit, more = fit_sparse(f0, f1, values, slopes, opts.tolerance_rotation, err, candidates=cand,
                           what="rotation", required=frames, left_slopes=lambda t: slopes(t, "left"),
                           degrees=True)
    warned = sparse_warning(opts, owner, fit, "rotation", np.degrees(fit.max_error), "degrees")
    note = "; ".join([f"{len(fit)} sparse keys (max error {np.degrees(fit.max_error):.3g} deg)", *more, *warned])
    return fit.times, fit.values, fit.slopes, fit.slopes_left, note


def _dense_keys(opts, rk: RotationKeys, values):
    """(times, values, None, None, note) of a key every ``key_step`` frames (values None
    when ``values`` is None: the times only)."""
    times = whole_key_frames(*rk.span, opts.key_step)
    if not opts.constant_angular_speed:  # hit every key at its own frame, subframe keys included
        times = np.unique(np.concatenate([times, rk.frames]))
    return times, None if values is None else values(times), None, None, f"{len(times)} keys"


def _channel_keys(owner, rk: RotationKeys, times, vals, slope, slope_in) -> tuple[list[ChannelKeys], str]:
    """The keys of the components to write (the keyed ones, and those the result moves),
    and what the report says of the others."""
    if len(rk.keyed) == rk.size:  # every component is keyed: every one is written
        write = list(range(rk.size))
    else:
        write = needed_components(rk.keyed, vals, np.array(getattr(owner, rk.path), dtype=float))
    group = channel_group(owner, TRANSFORM_GROUP)
    keys = [ChannelKeys(rk.fpath, i, times, vals[:, i], None if slope is None else slope[:, i], group,
                        slopes_left=None if slope_in is None else slope_in[:, i]) for i in write]
    names = COMPONENTS[rk.path]
    if len(write) == rk.size:
        return keys, ""
    return keys, f"; wrote {', '.join(str(names[i]) for i in write)} (the others do not change)"


def compute_keys(ob, owner, opts, rk: RotationKeys, fcurves: FCurveIndex | None = None):
    """(keys, frame range, note): the smoothed rotation keys of ``owner`` from its keys ``rk``."""
    curve, turns_note, warned = _smooth_curve(owner, opts, rk)
    values = _channel_values(ob, owner, opts, rk, curve, turns_note, fcurves)
    pick = _sparse_keys(owner, opts, rk, values) if opts.key_mode == "SPARSE" else _dense_keys(opts, rk, values)
    times, vals, slope, slope_in, note = pick
    keys, written = _channel_keys(owner, rk, times, vals, slope, slope_in)
    return keys, rk.span, "; ".join([note + written, *([turns_note] if turns_note else []), *warned])


def _plan(ob, opts, owner=None, fcurves: FCurveIndex | None = None) -> tuple[list[ChannelKeys], tuple[float, float],
                                                                           str]:
    """The rotation keys to write for ``owner`` (default ``ob`` itself; or a pose bone
    of the armature ``ob``, whose channels are F-curves of ``ob``), its keyed range and
    the report. ``fcurves``: the F-curves of ``ob`` indexed once (built when not given)."""
    owner = ob if owner is None else owner
    fcurves = FCurveIndex(ob) if fcurves is None else fcurves
    check_target(ob, owner, opts, fcurves)
    return compute_keys(ob, owner, opts, read_rotation_keys(ob, owner, opts, fcurves), fcurves)


def _first_key_value(ob, frame: float, owner=None, fcurves: FCurveIndex | None = None):
    """The stored rotation channel values of ``owner`` (default ``ob``; or a pose bone of
    ``ob``) at ``frame`` (continuity starts there)."""
    from .read_keys import rotation_path

    owner = ob if owner is None else owner
    fcurves = FCurveIndex(ob) if fcurves is None else fcurves
    path, size = rotation_path(owner)
    fpath = owner.path_from_id(path)
    out = np.array(getattr(owner, path), dtype=float)
    for i in range(size):
        fc = fcurves.find(fpath, i)
        if fc is not None:
            out[i] = fc.evaluate(frame)
    return out


def write_planned(plans, new_action: bool = False) -> None:
    """Write the planned keys ``plans`` [(owner, keys, frame range, note)]: one
    ``write_channels`` call per ID and frame range (all of an armature's bones at once),
    everything validated before anything is written."""
    groups: dict = {}
    for owner, keys, rng, _note in plans:
        groups.setdefault((owner.id_data.as_pointer(), rng), (owner.id_data, rng, []))[2].extend(keys)
    if len(groups) > 1:  # with one call, write_channels validates everything before writing
        for id_data, rng, keys in groups.values():
            validate(id_data, keys, rng)
    for id_data, rng, keys in groups.values():
        write_channels(id_data, keys, frame_range=rng, new_action=new_action, keep_extrapolation=True)


def _stacks(opts, targets: list) -> list[list[int]]:
    """Groups (indices into ``targets`` [(ob, owner, rk, fcurves)], two or more each) whose keys
    ``_compute_stack`` computes in one pass: quaternion channels keyed on the same frames,
    smoothed with Catmull-Rom, a key every N frames, at their own timing."""
    if opts.method != "CATMULL_ROM" or opts.constant_angular_speed or opts.key_mode == "SPARSE":
        return []
    by_frames: dict = {}
    for i, (_ob, _owner, rk, _fc) in enumerate(targets):
        if rk.path == "rotation_quaternion":
            by_frames.setdefault(rk.frames.tobytes(), []).append(i)
    return [group for group in by_frames.values() if len(group) > 1]


def _compute_stack(opts, targets: list) -> list:
    """[(keys, frame range, note)] for targets [(ob, owner, rk, fcurves)] of one ``_stacks``
    group: the same keys as ``compute_keys`` gives each of them (the curves of all built and
    evaluated in one array pass, ``core.rotation_methods.rotation_values_stack``)."""
    from ..core.quaternion import make_continuous
    from ..core.rotation_methods import rotation_values_stack

    rk0 = targets[0][2]
    f0, _ = rk0.span
    times, _, _, _, note = _dense_keys(opts, rk0, None)
    # as ``_channel_values``: the curve on the key times, dense samples per segment for continuity
    grid = np.unique(np.concatenate([[f0], times, _segment_samples(rk0.frames, 16).ravel()]))
    keyed = np.stack([rk.quats for _ob, _o, rk, _f in targets])
    quats = rotation_values_stack("catmull_rom", rk0.frames, keyed, grid)
    reference = np.stack([_first_key_value(ob, f0, owner, fc) for ob, owner, _rk, fc in targets])
    values = make_continuous(quats, reference=reference, axis=1)[:, np.searchsorted(grid, times)]
    # the turns are measured on the samples just evaluated (every key frame, 16 per segment, the key times)
    starts = np.searchsorted(grid, rk0.frames[:-1])
    turns, strays = swing_figures(quats, keyed, rk0.frames, grid, starts)
    out = []
    for (_ob, owner, rk, _fc), vals, turn, stray in zip(targets, values, turns, strays):
        keys, written = _channel_keys(owner, rk, times, vals, None, None)
        warned = overshoot_warning(opts, owner, rk, None, grid, starts, figures=(turn, stray))
        out.append((keys, rk.span, "; ".join([note + written, *warned])))
    return out


def plan_all(objects, opts, context=None) -> list:
    """[(owner, keys, frame range, note)] for every target in ``objects`` (objects or pose
    bones), the F-curves of each ID indexed once for all its bones; every target is checked
    and read before any is computed, and bones keyed alike are computed together. With
    ``context``, a progress indicator when the frames smoothed, summed over the targets,
    exceed the preferences' Progress Above."""
    indexes: dict = {}
    targets = []
    for owner in objects:
        ob = owner.id_data
        fcurves = indexes.get(ob.as_pointer())
        if fcurves is None:
            fcurves = indexes[ob.as_pointer()] = FCurveIndex(ob)
        check_target(ob, owner, opts, fcurves)
        targets.append((ob, owner, read_rotation_keys(ob, owner, opts, fcurves), fcurves))
    if context is None:
        return compute_all(opts, targets)
    frames = int(sum(rk.span[1] - rk.span[0] + 1 for _ob, _owner, rk, _fc in targets))
    with progress(context, frames) as update:
        return compute_all(opts, targets, update)


def compute_all(opts, targets: list, report_progress=None) -> list:
    """[(owner, keys, frame range, note)] for targets [(ob, owner, rk, fcurves)] (checked and
    read): groups of bones keyed alike in one pass (``_stacks``), the others one by one;
    ``report_progress(fraction)`` after each group and each target computed alone."""
    plans: list = [None] * len(targets)
    done = 0
    for group in _stacks(opts, targets):
        for i, plan in zip(group, _compute_stack(opts, [targets[i] for i in group])):
            plans[i] = (targets[i][1], *plan)
        done += len(group)
        if report_progress is not None:
            report_progress(done / len(targets))
    for i, (ob, owner, rk, fcurves) in enumerate(targets):
        if plans[i] is None:
            plans[i] = (owner, *compute_keys(ob, owner, opts, rk, fcurves))
            done += 1
            if report_progress is not None:
                report_progress(done / len(targets))
    return plans


def run_smooth(context, scene, objects, opts) -> str:
    """Smooth the rotation of ``objects`` (objects, or pose bones whose channels are
    F-curves of their armature object); returns the report. Everything is planned and
    validated before anything is written."""
    if not objects:
        raise SplineMotionError("select the objects (or, in Pose Mode, the bones) whose rotation keys should be "
                                "smoothed")
    plans = plan_all(objects, opts, context)
    write_planned(plans, opts.new_action)
    parts = []
    for owner, keys, rng, note in plans:
        channel = keys[0].data_path.rsplit(".", 1)[-1]
        parts.append(f"{label(owner)} ({channel}, frames {anim.frames_text(owner.id_data, *rng)}, {note})")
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
