"""The target model: what a channel value does in the world, as Blender plays it.

A target (an object) is read once into plain numbers:

- ``maps``: per frame, the 4x4 map P(f) from its basis (location / rotation / scale,
  deltas included) to world space, measured from Blender's own evaluation:
  P(f) = matrix_world(f) @ inv(matrix_basis(f)). It contains everything above the
  object's channels: the parent chain (objects, bones, vertices), the path transform of
  a parent Curve with Path Animation, and constraints whose effect does not depend on
  the object's own channels (Child Of, Follow Path, ...). Whether it does not is
  *measured* (a probe with another basis at two frames); where it does, the target is
  refused, naming the constraints. One ``frame_set`` pass serves every target.
- ``time``: the NLA time of the action it writes into (tweak mode: action frame =
  scale * scene frame + offset, measured with ``nla_tweak_strip_time_to_scene``).
- ``start``: channel values at the start of the range from the F-curves (not from the
  current frame), so that continuity (quaternion sign, Euler turns) does not depend on
  where the user scrubbed.

Channel values from world motion: ``addon.core.channels``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import bpy
import numpy as np
from mathutils import Matrix

from ..core import channels as core_channels
from . import anim
from .errors import SplineMotionError

PROBE_TOL = 1e-6  # relative: a map that changes more than this with the basis is refused
_PROBE = np.array([[0.8, -0.36, 0.48, 0.37], [0.6, 0.48, -0.64, -0.21], [0.0, 0.8, 0.6, 0.29], [0, 0, 0, 1.0]])
"""A basis change for the probe: a rotation (orthonormal 3x3) and a translation."""


# ------------------------------------------------------------------- what moves
def active_constraints(ob) -> list:
    """Constraints of ``ob`` that act now, or may act at another frame (a property of
    theirs is keyed or driven)."""
    animated = animated_constraints(ob)
    return [c for c in getattr(ob, "constraints", ())
            if (c.enabled and c.influence > 0) or c.name in animated]


def animated_constraints(ob) -> set[str]:
    """Names of the constraints of ``ob`` with a keyed or driven property."""
    ad = getattr(ob, "animation_data", None)
    if ad is None or not len(getattr(ob, "constraints", ())):
        return set()
    paths = [d.data_path for d in ad.drivers]
    chans = anim.channels(ob) if ad.action is not None else None
    if chans is not None:
        paths += [fc.data_path for fc in chans if not fc.mute]
    if any(len(t.strips) and not t.mute for t in ad.nla_tracks):  # NLA strips may key any of them
        return {c.name for c in ob.constraints}
    out = set()
    for p in paths:
        if p.startswith('constraints["'):
            out.add(p[len('constraints["'):].split('"]', 1)[0])
    return out


def is_animated(ob) -> bool:
    """Animation, drivers, NLA or constraints on ``ob`` (or on its data)."""
    for idb in (ob, getattr(ob, "data", None)):
        ad = getattr(idb, "animation_data", None)
        if ad is not None and (ad.action is not None or len(ad.drivers) or len(ad.nla_tracks)):
            return True
    return bool(active_constraints(ob))


def is_static(ob) -> bool:
    """True when the basis-to-world map of ``ob`` cannot change over time: no
    constraints on it, and a chain of plain object parents none of which moves or is a
    Curve with Path Animation."""
    if active_constraints(ob):
        return False
    child, p = ob, ob.parent
    while p is not None:
        if child.parent_type != "OBJECT" or is_animated(p):
            return False
        if p.type == "CURVE" and p.data.use_path:
            return False
        child, p = p, p.parent
    return True


# ------------------------------------------------------------------- the model
@dataclass
class Target:
    """One object, read once (see the module docstring). ``maps`` is (n, 4, 4) at
    ``frames`` or (1, 4, 4) for every frame."""

    ob: object
    maps: np.ndarray
    time_scale: float = 1.0
    time_offset: float = 0.0
    start: dict = field(default_factory=dict)

    @property
    def static(self) -> bool:
        return len(self.maps) == 1

    def action_frames(self, frames) -> np.ndarray:
        """Action (F-curve) frames of scene frames."""
        return self.time_scale * np.asarray(frames, dtype=float) + self.time_offset

    @property
    def delta_location(self) -> np.ndarray:
        return np.array(self.ob.delta_location, dtype=float)

    def location(self, world: np.ndarray) -> np.ndarray:
        try:
            return core_channels.location_from_world(world, self.maps, self.delta_location)
        except ValueError as err:
            raise SplineMotionError(f"{self.ob.name}: {err}") from None

    def world(self, location: np.ndarray) -> np.ndarray:
        return core_channels.location_to_world(location, self.maps, self.delta_location)

    def channel_quaternions(self, world_q: np.ndarray) -> np.ndarray:
        ob = self.ob
        own = np.array(ob.scale) * np.array(ob.delta_scale)
        if (own <= 0).any():
            raise SplineMotionError(
                f"{ob.name} has a negative or zero scale {tuple(round(float(v), 4) for v in own)}: its axes are "
                "mirrored, so no rotation can point them along the path; use positive scale (rotate instead of "
                "mirroring)"
            )
        dq = core_channels.delta_quaternion(ob.rotation_mode, ob.delta_rotation_euler, ob.delta_rotation_quaternion)
        try:
            return core_channels.rotation_from_world(world_q, self.maps, dq)
        except ValueError:
            cause = scaled_follow_path_above(ob)
            if cause is not None:
                raise SplineMotionError(uneven_follow_path_message(ob.name, cause)) from None
            raise SplineMotionError(
                f"the parent of {ob.name} mirrors, shears or scales unevenly: its axes cannot follow the path "
                "exactly; apply the parent's scale, or bake without orientation"
            ) from None

    def rotation_values(self, quats: np.ndarray) -> tuple[str, np.ndarray]:
        """(data path, values) continuous from the F-curve value at the start of the range."""
        path = rotation_path(self.ob.rotation_mode)
        return core_channels.rotation_values(quats, self.ob.rotation_mode, self.start[path])


def rotation_path(mode: str) -> str:
    if mode == "QUATERNION":
        return "rotation_quaternion"
    return "rotation_euler" if mode in core_channels.EULER_MODES else "rotation_axis_angle"


# ------------------------------------------------------------------- reading
def start_values(ob, data_path: str, action_frame: float) -> np.ndarray:
    """The channel's values at ``action_frame`` as its F-curves give them (the property's
    value for components without an F-curve); ``ob`` an object or a pose bone."""
    values = np.array(getattr(ob, data_path), dtype=float)
    chans = anim.channels(ob.id_data)  # a pose bone's F-curves are its armature's
    fpath = ob.path_from_id(data_path)
    if chans is not None:
        for i in range(values.size):
            fc = chans.find(fpath, i)
            if fc is not None and not fc.mute:
                values[i] = fc.evaluate(action_frame)
    return values


def nla_time(ob, f0: float, f1: float) -> tuple[float, float]:
    """(scale, offset) with action frame = scale * scene frame + offset over f0..f1, or
    SplineMotionError when the action the keys go into is not played as written there."""
    ad = ob.animation_data
    if ad is None:
        return 1.0, 0.0
    has_strips = any(len(t.strips) and not t.mute for t in ad.nla_tracks)
    where = "the strip being tweaked" if ad.use_tweak_mode else "its active action"
    if (ad.action_blend_type != "REPLACE" or abs(ad.action_influence - 1.0) > 1e-9) and (
            has_strips or ad.action is not None):
        raise SplineMotionError(
            f"{ob.name}: {where} blends {ad.action_blend_type.title()} at influence {ad.action_influence:g}, so keys "
            "written into it would not play as baked; set Blending to Replace and Influence to 1 (NLA editor, "
            "sidebar), or bake into an action without blending"
        )
    if not ad.use_tweak_mode:
        return 1.0, 0.0
    owned = [s for t in ad.nla_tracks for s in t.strips if s.action == ad.action]
    strip = next((s for s in owned if s.active), owned[0] if len(owned) == 1 else None)
    if strip is not None:
        one_pass = strip.frame_start + (strip.action_frame_end - strip.action_frame_start) * strip.scale
        inside = strip.frame_start - 1e-6 <= f0 and f1 <= min(one_pass, strip.frame_end) + 1e-6
    if strip is None or not inside:
        raise SplineMotionError(
            f"{ob.name} is in NLA tweak mode on a strip that does not cover frames {f0:g}..{f1:g} with one pass "
            "of its action (the range starts before it, or it repeats or holds inside the range): bake a range "
            "inside one repeat of the strip, or leave tweak mode"
        )
    frames = np.arange(np.floor(f0), max(np.ceil(f1), np.floor(f0) + 1.0) + 1.0)
    mapped = np.array([ad.nla_tweak_strip_time_to_scene(float(f), invert=True) for f in frames])
    scale = (mapped[-1] - mapped[0]) / (frames[-1] - frames[0])
    offset = mapped[0] - scale * frames[0]
    if not scale > 0 or np.abs(scale * frames + offset - mapped).max() > 1e-4:
        raise SplineMotionError(
            f"{ob.name} is in NLA tweak mode on a strip whose time mapping over frames {f0:g}..{f1:g} is not a "
            "plain offset and scale; bake a range inside one repeat of the strip, or leave tweak mode"
        )
    return float(scale), float(offset)


_CHANNELS = ("location", "rotation_euler", "rotation_quaternion", "rotation_axis_angle", "scale")
_IDENTITY = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (1.0, 1.0, 1.0))


def _save(ob) -> tuple:
    return tuple(tuple(getattr(ob, name)) for name in _CHANNELS)


def _set(ob, values) -> None:
    for name, value in zip(_CHANNELS, values):
        setattr(ob, name, value)


def static_map(ob) -> np.ndarray:
    """The map of an object whose parents stand still (``is_static``): exact, and
    independent of the object's own channels."""
    if ob.parent is None:
        return np.eye(4)
    return np.array(ob.parent.matrix_world) @ np.array(ob.matrix_parent_inverse)


def _measured_map(ob, depsgraph) -> np.ndarray:
    ev = ob.evaluated_get(depsgraph)
    try:
        return np.array(ev.matrix_world) @ np.linalg.inv(np.array(ev.matrix_basis))
    except np.linalg.LinAlgError:
        raise SplineMotionError(
            f"{ob.name} has a zero delta scale on an axis: where its channels put it cannot be measured; give it a "
            "delta scale other than 0"
        ) from None


INDEPENDENT = {"CHILD_OF", "FOLLOW_PATH"}
"""Constraint types whose effect, at full influence, does not depend on the object's own channels."""


def suspects(ob) -> list:
    """The active constraints of ``ob`` that may make its world motion depend on its own
    channels: those of other types than ``INDEPENDENT``, or with partial or animated
    influence; all of them when none is."""
    animated = animated_constraints(ob)
    cons = active_constraints(ob)
    return [c for c in cons if c.type not in INDEPENDENT or c.influence < 1.0 or c.name in animated] or cons


def frame_spans(frames) -> str:
    """'frames 40..46, 60' (or 'frame 37') for the sorted frames ``frames``."""
    frames = [float(f) for f in frames]
    spans, start = [], 0
    for i in range(1, len(frames) + 1):
        if i == len(frames) or frames[i] - frames[i - 1] > 1.0 + 1e-9:
            a, b = frames[start], frames[i - 1]
            spans.append(f"{a:g}" if a == b else f"{a:g}..{b:g}")
            start = i
    word = "frame" if len(frames) == 1 else "frames"
    return f"{word} " + ", ".join(spans[:6]) + (", ..." if len(spans) > 6 else "")


def describe(constraints, ob) -> str:
    """"'Child Of' (Child Of, influence 0.5), ..." for a message."""
    animated = animated_constraints(ob)
    out = []
    for c in constraints:
        what = c.type.replace("_", " ").title()
        if c.name in animated:
            what += ", animated"
        elif c.influence < 1.0:
            what += f", influence {c.influence:.3g}"
        out.append(f"'{c.name}' ({what})")
    return ", ".join(out)


def _scaled_follow_path(ob):
    """(constraint, target) for a Follow Path constraint of ``ob`` to a scaled curve, or None."""
    for c in active_constraints(ob):
        tgt = getattr(c, "target", None)
        if c.type == "FOLLOW_PATH" and tgt is not None:
            scale = np.linalg.norm(np.array(tgt.matrix_world)[:3, :3], axis=0)
            if np.abs(scale - 1.0).max() > 1e-6:
                return c, tgt
    return None


def _uneven(ob) -> tuple | None:
    """The world scale (3,) of ``ob`` rounded for a message when it is not even, else None."""
    scale = np.linalg.norm(np.array(ob.matrix_world)[:3, :3], axis=0)
    if scale.min() > 0 and scale.max() / scale.min() - 1.0 <= 1e-6:
        return None
    return tuple(round(float(v), 4) for v in scale)


def scaled_follow_path_above(owner) -> tuple | None:
    """(what follows, how, curve, its world scale) for the first Follow Path above the
    channels of ``owner`` (an object or a pose bone) to an unevenly scaled curve: a Follow
    Path constraint of the owner, of a parent bone, of its armature or of an object
    above, or a parent Curve followed with Follow Path (Ctrl+P Follow Path, Path
    Animation's Follow). Blender turns the follower along the curve inside the curve's
    scale, which shears its axes: no rotation keys can then point them along a path.
    None when there is no such Follow Path."""
    chain = []
    pb = owner if isinstance(owner, bpy.types.PoseBone) else None
    if pb is not None:
        while pb is not None:
            chain.append((f"the bone {pb.name}", pb))
            pb = pb.parent
        ob = owner.id_data
    else:
        ob = owner
    while ob is not None:
        chain.append((f"'{ob.name}'", ob))
        p = ob.parent
        if p is not None and p.type == "CURVE" and ob.parent_type == "OBJECT" and p.data.use_path and (
                p.data.use_path_follow):
            scale = _uneven(p)
            if scale is not None:
                return f"'{ob.name}'", "its parent, with Path Animation's Follow on: Ctrl+P > Follow Path", p, scale
        ob = p
    for who, item in chain:
        for c in active_constraints(item):
            tgt = getattr(c, "target", None)
            if c.type == "FOLLOW_PATH" and tgt is not None and tgt.type == "CURVE":
                scale = _uneven(tgt)
                if scale is not None:
                    follow = ", Follow Curve on" if c.use_curve_follow else ""
                    return who, f"its Follow Path constraint '{c.name}'{follow}", tgt, scale
    return None


def uneven_follow_path_message(name: str, cause: tuple) -> str:
    """The refusal of orientation for ``name`` moved by ``scaled_follow_path_above``'s cause."""
    who, how, curve, scale = cause
    return (f"{name} cannot turn along the path: {who} follows the curve '{curve.name}' ({how}), which is scaled "
            f"unevenly {scale}, and Blender turns what follows a curve inside the curve's scale, which shears the "
            f"axes of {name}; apply the scale of '{curve.name}' (select it, Ctrl+A > Scale), or bake without "
            "orientation")


def _refuse_constraints(ob, frames) -> None:
    scaled = _scaled_follow_path(ob)
    if scaled is not None:
        c, tgt = scaled
        scale = tuple(round(float(v), 4) for v in np.linalg.norm(np.array(tgt.matrix_world)[:3, :3], axis=0))
        raise SplineMotionError(
            f"{ob.name} has a Follow Path constraint ('{c.name}') to '{tgt.name}', which is scaled {scale}: Blender "
            "then moves the object by its own location times the curve's scale but turns it without that scale, so "
            "no keys can make it follow the path exactly; apply the curve's scale (Ctrl+A > Scale) or mute the "
            "constraint, and bake again"
        )
    raise SplineMotionError(
        f"{ob.name} has constraints ({describe(suspects(ob), ob)}) whose effect depends on its own location or "
        f"rotation at {frame_spans(frames)}, so keys cannot make it follow the path exactly there: mute them (the "
        "eye icon in the Constraints tab), keep their influence at 0 or 1, or bake a range where they do not act"
    )


def _measure_pass(context, scene, moving: list, frames: np.ndarray, progress=None) -> np.ndarray:
    """(len(moving), n, 4, 4) maps over ``frames`` in one ``frame_set`` pass: at each
    frame the targets' channels are set to identity and the scene re-evaluated, so a map
    never depends on the channel values (a re-bake is bit-identical). Targets with
    constraints are probed at every frame (another basis, re-evaluated: the map must not
    change) and refused, naming the constraints and frames, where it does. Channels and
    the current frame are restored."""
    view_layer = context.view_layer
    depsgraph = context.evaluated_depsgraph_get()
    probed = [k for k, ob in enumerate(moving) if active_constraints(ob)]
    bad = {k: [] for k in probed}
    out = np.empty((len(moving), len(frames), 4, 4))
    saved = [_save(ob) for ob in moving]
    cur, sub = scene.frame_current, scene.frame_subframe
    try:
        for i, f in enumerate(frames):
            whole = int(np.floor(f))
            scene.frame_set(whole, subframe=float(f - whole))
            for ob in moving:
                _set(ob, _IDENTITY)
            view_layer.update()
            for k, ob in enumerate(moving):
                out[k, i] = _measured_map(ob, depsgraph)
            for k in probed:  # one at a time: another target's constraints may read this one
                if _probe(view_layer, depsgraph, moving[k], out[k, i]) > PROBE_TOL:
                    bad[k].append(f)
            if progress is not None and i % 64 == 0:
                progress(0.5 * i / len(frames))
    finally:
        for ob, values in zip(moving, saved):
            _set(ob, values)
        scene.frame_set(cur, subframe=sub)
    for k in probed:
        if bad[k]:
            _refuse_constraints(moving[k], bad[k])
    return out


def _probe(view_layer, depsgraph, ob, pmap: np.ndarray) -> float:
    """Give ``ob`` another basis, re-evaluate and return how far Blender's matrix_world
    is from ``pmap @ basis`` (relative) in what a bake sets: the location, and the
    directions of the axes (their lengths, the world scale, are not baked: Follow Path
    keeps the object's own scale on a scaled curve). The channels are put back to
    identity."""
    ob.matrix_basis = Matrix(_PROBE.tolist())  # rows (a bare list would be read as columns)
    view_layer.update()
    ev = ob.evaluated_get(depsgraph)
    want = pmap @ np.array(ev.matrix_basis)
    got = np.array(ev.matrix_world)
    err = float(np.abs(want[:3, 3] - got[:3, 3]).max() / max(1.0, np.abs(want[:3, 3]).max()))
    axes = [m[:3, :3] / np.maximum(np.linalg.norm(m[:3, :3], axis=0), 1e-300) for m in (want, got)]
    err = max(err, float(np.abs(axes[0] - axes[1]).max()))
    _set(ob, _IDENTITY)
    return err


def read_targets(context, scene, objects, frames: np.ndarray, progress=None) -> dict:
    """{object: Target} for ``objects`` over the scene ``frames`` (n,): one ``frame_set``
    pass over the frames serves every object whose map moves; the current frame and
    every channel are restored. NLA time and start values come from the F-curves."""
    frames = np.asarray(frames, dtype=float)
    f0, f1 = float(frames[0]), float(frames[-1])
    context.view_layer.update()
    moving = [ob for ob in objects if not is_static(ob)]
    maps = {ob: static_map(ob)[None] for ob in objects if ob not in moving}
    if moving:
        out = _measure_pass(context, scene, moving, frames, progress)
        maps.update({ob: out[k] for k, ob in enumerate(moving)})
    targets = {}
    for ob in objects:
        scale, offset = nla_time(ob, f0, f1)
        a0 = scale * f0 + offset
        start = {name: start_values(ob, name, a0) for name in _CHANNELS if name != "scale"}
        targets[ob] = Target(ob, maps[ob], scale, offset, start)
    return targets


def read_target(context, scene, ob, frames: np.ndarray) -> Target:
    return read_targets(context, scene, [ob], frames)[ob]

