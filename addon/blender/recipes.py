"""Bake recipes: what ``bake_along_curve`` did, stored on each baked object (for a pose
bone: on its armature object, one recipe per bone, named by ``bone``; recipes stored
before that field read as the object's own).

A recipe (``SplineMotionBake``, in the collection ``Object.spline_motion_bakes``) holds
the path object, every option of the bake (JSON of all the operator's properties, so
options added later are carried without change), the frame range, the channels it
keyed, and two fingerprints (BLAKE2b, hex):

- ``inputs``: what the keys were computed from: the path's control data (legacy
  splines or Curves attributes; the evaluated path when modifiers or shape keys shape
  it) and its world matrix, the target's parent chain (its world map when it stands
  still; when it moves: the transforms, deltas, keys, constraints' settings and
  parents of every object that moves it (parents and constraint targets, recursively)
  and a parent curve's Path Animation and its keys), the target's delta transforms
  and rotation mode, the frame range, and the scene's frame rate when the timing or
  banking uses it; for a pose bone, what places its head (``_bone_parts``: the
  armature object, the bone's rest data, its parent chain's pose, keys, drivers and
  constraints). Keyed channels are hashed by their F-curves, never by their value at
  the current frame (scrubbing changes nothing);
- ``keys``: the keys the bake wrote (every field of every key in the baked range of the
  baked channels): a different value later means the keys were edited by hand.

The recipe lives in the .blend as the object's custom data, so it survives save and
reopen and is copied with the object (Shift+D: the copy keeps the recipe and follows the
path too, as a Follow Path constraint would; a path duplicated with it is remapped to
the new path by Blender; ``owner``, the name of the object the bake was made for, tells
the copy, which Update Bakes takes out of the original's bake group). ``record`` is the one hook ``ops_bake.run_bake``
calls after writing; ``state`` compares a recipe with the scene now.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import uuid
from types import SimpleNamespace

import bpy
import numpy as np
from bpy.props import CollectionProperty, IntProperty, PointerProperty, StringProperty

from . import anim, properties
from .errors import SplineMotionError
from .frame_ranges import frame_range, scene_fps
from .targets import is_animated, is_static, nla_time, static_map

UP_TO_DATE, CHANGED, EDITED, NO_PATH = "UP_TO_DATE", "CHANGED", "EDITED", "NO_PATH"
NO_BONE = "NO_BONE"  # a bone recipe whose bone is no longer in its armature (deleted or renamed)
IN_STRIP = "IN_STRIP"  # the keys are in an NLA strip with no active action (tweak mode left, or pushed down)
STATE_TEXT = {UP_TO_DATE: "up to date", CHANGED: "path changed", EDITED: "edited by hand", NO_PATH: "path missing",
              NO_BONE: "bone missing", IN_STRIP: "keys in an NLA strip"}
KEY_EPS = 1e-3  # frames: keys this close to the baked range belong to it


class SplineMotionBake(bpy.types.PropertyGroup):
    """One bake of this object along a path (written by Bake Along Curve)"""

    path: PointerProperty(type=bpy.types.Object, name="Path", description="The curve object this bake follows")
    bake_id: StringProperty(name="Bake", description="Identifies the objects baked together in one bake")
    order: IntProperty(name="Order", description="This object's place among the objects baked together (with "
                       "Spacing: its slot in the train, 0 the leader, each next one Spacing further behind)", min=0)
    owner: StringProperty(name="Owner", description="The name of the object this bake was made for (a copy made "
                          "with Shift+D has another name: it is not a member of the original's bake)")
    options: StringProperty(name="Options", description="Every option of the bake (JSON)")
    frame_start: IntProperty(name="Start", description="First baked frame")
    frame_end: IntProperty(name="End", description="Last baked frame")
    channels: StringProperty(name="Channels", description="The keyed channels (JSON list of [data_path, index])")
    inputs: StringProperty(name="Inputs Fingerprint", description="Fingerprint of what the keys were computed from")
    keys: StringProperty(name="Keys Fingerprint", description="Fingerprint of the keys the bake wrote")
    bone: StringProperty(name="Bone", description="The pose bone this bake moved, by name, in the armature object "
                         "that carries the recipe; empty when the bake moved the object itself")


# ------------------------------------------------------------------ options
def option_names() -> list[str]:
    """Names of every option of ``bake_along_curve`` (the path is stored as the recipe's ``path``)."""
    return [name for name in properties.bake_props() if name != "path"]


def _plain(value):
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    return list(value)


def options_json(opts) -> str:
    """Every bake option of ``opts`` (operator or namespace) as JSON (floats exact)."""
    return json.dumps({name: _plain(getattr(opts, name)) for name in option_names() if hasattr(opts, name)},
                      sort_keys=True)


@functools.lru_cache(maxsize=1)
def _defaults() -> tuple:
    from .cli import defaults

    return tuple(vars(defaults(properties.bake_props())).items())


@functools.lru_cache(maxsize=256)
def _stored(options: str) -> tuple:
    return tuple(json.loads(options or "{}").items())


def options_of(recipe) -> SimpleNamespace:
    """The bake options of a recipe: the operator's defaults, then the stored values."""
    return SimpleNamespace(**{**dict(_defaults()), **dict(_stored(recipe.options))})


def channels_of(recipe) -> list[tuple[str, int]]:
    return [(p, int(i)) for p, i in json.loads(recipe.channels or "[]")]


# ------------------------------------------------------------------ fingerprints
def _digest(parts) -> str:
    h = hashlib.blake2b(digest_size=16)
    for part in parts:
        h.update(part if isinstance(part, bytes) else repr(part).encode())
        h.update(b"|")
    return h.hexdigest()


def _floats(coll, attr: str, width: int) -> bytes:
    buf = np.empty(len(coll) * width, np.float32)
    coll.foreach_get(attr, buf)
    return buf.tobytes()


def _attribute(data, name: str) -> bytes:
    attr = data.attributes.get(name)
    if attr is None:
        return b"-"
    field = "vector" if attr.data_type in {"FLOAT_VECTOR", "FLOAT2"} else "value"
    width = {"FLOAT_VECTOR": 3, "FLOAT2": 2}.get(attr.data_type, 1)
    dtype = np.float32 if attr.data_type.startswith("FLOAT") else (bool if attr.data_type == "BOOLEAN" else np.int32)
    buf = np.empty(len(attr.data) * width, dtype)
    attr.data.foreach_get(field, buf)
    return buf.tobytes()


CURVES_ATTRIBUTES = ("position", "handle_left", "handle_right", "nurbs_weight", "tilt", "curve_type", "cyclic",
                     "nurbs_order", "knots_mode")


def _path_parts(path_ob) -> list:
    """The path's control data and world matrix, as bytes."""
    if path_ob is None:
        return [b"no path"]
    parts = [path_ob.type, np.array(path_ob.matrix_world, np.float64).tobytes(),
             getattr(path_ob.data, "twist_mode", None)]  # Follow Path orientation follows the Twist Method
    data = path_ob.data
    shaped = any(m.show_viewport for m in getattr(path_ob, "modifiers", ())) or getattr(data, "shape_keys", None)
    if shaped:  # what Blender makes of the data: read the evaluated path
        from .hooked_paths import read_hooked_path

        for i in range(len(data.curves) if path_ob.type == "CURVES" else len(data.splines)):
            try:
                path = read_hooked_path(path_ob, spline_index=i)
                parts += [np.asarray(path.curve.control_points, np.float64).tobytes(), repr(path.tilt)]
            except SplineMotionError as err:
                parts.append(str(err))
        return parts
    if path_ob.type == "CURVES":
        parts.append(_floats(data.curve_offset_data, "value", 1) if hasattr(data, "curve_offset_data") else b"")
        parts += [_attribute(data, name) for name in CURVES_ATTRIBUTES]
        return parts
    for sp in data.splines:
        parts.append((sp.type, sp.order_u, sp.use_cyclic_u, sp.use_endpoint_u, sp.use_bezier_u,
                      sp.tilt_interpolation))
        if sp.type == "BEZIER":
            bps = sp.bezier_points
            parts += [_floats(bps, "co", 3), _floats(bps, "handle_left", 3), _floats(bps, "handle_right", 3),
                      _floats(bps, "tilt", 1)]
        else:
            parts += [_floats(sp.points, "co", 4), _floats(sp.points, "tilt", 1)]
    return parts


def _uint8(coll, attr: str) -> bytes:
    buf = np.empty(len(coll), np.uint8)
    coll.foreach_get(attr, buf)
    return buf.tobytes()


def _fcurve_part(fc) -> tuple:
    """Everything of an F-curve that decides what it plays, as bytes: its path, mute
    (and a muted group's, where that mutes it), extrapolation, every key's co, handles,
    interpolation, easing and Back / Elastic parameters, and each modifier's type and
    settings (Noise strength, Cycles modes, ...). More than plays at times (the handles
    of Linear keys): an update then re-bakes the same keys."""
    kp = fc.keyframe_points
    mods = tuple((m.type, m.mute, m.active, _settings(m)) for m in fc.modifiers)
    return (fc.data_path, fc.array_index, fc.mute, anim.muted(fc), fc.extrapolation, mods,
            _floats(kp, "co", 2), _floats(kp, "handle_left", 2), _floats(kp, "handle_right", 2),
            _uint8(kp, "interpolation"), _uint8(kp, "easing"),
            _floats(kp, "back", 1), _floats(kp, "amplitude", 1), _floats(kp, "period", 1))


def _fcurves_parts(ob, keep=None) -> list:
    """``_fcurve_part`` of every F-curve of ``ob``'s action (``keep(data_path)``: only those)."""
    chans = anim.channels(ob) if ob.animation_data else None
    if chans is None:
        return [b"no keys"]
    return [_fcurve_part(fc) for fc in chans if keep is None or keep(fc.data_path)]


_SKIP_PROPS = {"rna_type", "name", "is_valid", "is_override_data_editable", "active", "show_expanded"}


def _settings(struct) -> tuple:
    """The plain settings of an RNA struct (a constraint): every editable bool, int,
    float, enum and string property (read-only ones are results, such as an IK's error);
    pointers (the targets) are walked by ``dependencies``."""
    out = []
    for prop in struct.bl_rna.properties:
        if prop.identifier in _SKIP_PROPS or prop.is_readonly or prop.type in {"POINTER", "COLLECTION"}:
            continue
        value = getattr(struct, prop.identifier, None)
        out.append((prop.identifier, _plain(value) if not isinstance(value, (bool, int, float, str)) else value))
    return tuple(out)


def _constraint_targets(c) -> list:
    """The objects a constraint reads (its target, pole target, Armature's targets)."""
    obs = [getattr(c, attr, None) for attr in ("target", "pole_target")]
    obs += [t.target for t in getattr(c, "targets", ())]
    return [o for o in obs if isinstance(o, bpy.types.Object)]


def dependencies(ob) -> list:
    """Every object that moves ``ob`` besides its own keys: its parents and the targets of
    its and their constraints, recursively (each once: a cycle ends the walk)."""
    seen, out, todo = {ob.as_pointer()}, [], [ob]
    while todo:
        p = todo.pop(0)
        for q in [p.parent, *(t for c in p.constraints for t in _constraint_targets(c))]:
            if q is not None and q.as_pointer() not in seen:
                seen.add(q.as_pointer())
                out.append(q)
                todo.append(q)
    return out


def _curve_settings(ob) -> list:
    """A Curve's Path Animation (it moves its Follow Path children and constraints) and its keys."""
    if ob.type != "CURVE":
        return []
    d = ob.data
    parts = [tuple(getattr(d, a, None) for a in ("use_path", "path_duration", "eval_time", "use_path_follow",
                                                  "use_stretch", "use_deform_bounds", "use_path_clamp"))]
    ad = d.animation_data
    if ad is not None and ad.action is not None:
        parts += [ad.action.name, *_fcurves_parts(d)]
    return parts


def _moves(p, own: bool) -> list:
    """What of ``p`` moves the target: its parenting, constraints' settings and (for
    the objects it depends on, ``own`` False) transforms, deltas, keys and path settings."""
    parts = [p.name, getattr(p.parent, "name", None), p.parent_type, p.parent_bone,
             np.array(p.matrix_parent_inverse, np.float64).tobytes()]
    parts += [(c.type, c.name, _settings(c), tuple(t.name for t in _constraint_targets(c))) for c in p.constraints]
    if not own:
        animated = _animated_paths(p)
        basis = ((p.rotation_mode, _channel_values(p, TRANSFORMS, "", animated))
                 if any(path in TRANSFORMS for path, _i in animated)
                 else np.array(p.matrix_basis, np.float64).tobytes())  # keyed: matrix_basis is the frame's
        ad = p.animation_data
        nla = _nla_part(ad, with_keys=True) if ad is not None and len(ad.nla_tracks) else None  # strips move it too
        parts += [basis, tuple(p.delta_location),
                  tuple(p.delta_rotation_euler), tuple(p.delta_rotation_quaternion), tuple(p.delta_scale),
                  is_animated(p), *_fcurves_parts(p), *_curve_settings(p), nla]
        if p.type in {"CURVE", "CURVES"}:
            parts += _path_parts(p)
    return parts


def _target_parts(ob) -> list:
    """The target's parent chain, constraints (and their targets) and delta transforms, as bytes."""
    parts = [ob.rotation_mode, tuple(ob.delta_location), tuple(ob.delta_rotation_euler),
             tuple(ob.delta_rotation_quaternion), tuple(ob.delta_scale), tuple(np.sign(ob.scale))]
    if is_static(ob):
        return parts + [np.array(static_map(ob), np.float64).tobytes()]
    # what moves it (not sampled frame by frame: that is the bake's work)
    parts += _moves(ob, own=True)
    for p in dependencies(ob):
        parts += _moves(p, own=False)
    return parts


TRANSFORMS = ("location", "rotation_euler", "rotation_quaternion", "rotation_axis_angle", "scale")
DELTAS = ("delta_location", "delta_rotation_euler", "delta_rotation_quaternion", "delta_scale")


def _animated_paths(ob) -> set[tuple[str, int]]:
    """(data path, index) of the channels of ``ob`` that an unmuted F-curve of its action
    or a driver sets; with NLA strips playing, every transform channel of ``ob`` and of
    its pose bones may be set by them: ("*", -1) is in the set."""
    ad = ob.animation_data
    if ad is None:
        return set()
    out = {(d.data_path, d.array_index) for d in ad.drivers}
    chans = anim.channels(ob) if ad.action is not None else None
    if chans is not None:
        out |= {(fc.data_path, fc.array_index) for fc in chans if not fc.mute}
    if any(len(t.strips) and not t.mute for t in ad.nla_tracks):
        out |= {("*", -1)} | {(name, -1) for name in TRANSFORMS}
    return out


def _channel_values(struct, names, prefix: str, animated: set) -> list:
    """The values of the channels ``names`` of ``struct`` (an object or a pose bone, its
    data paths ``prefix + name``) that nothing animates; an animated one (``animated``,
    see ``_animated_paths``) is None: its value is the current frame's, its F-curve or
    driver is hashed instead."""
    every = ("*", -1) in animated
    out = []
    for name in names:
        vals = tuple(getattr(struct, name))
        out.append((name, tuple(None if every or (prefix + name, i) in animated else float(v)
                                for i, v in enumerate(vals))))
    return out


def constraint_subtargets(c) -> list[tuple]:
    """(object, bone name) pairs a constraint reads: target / subtarget, pole, Armature's targets."""
    pairs = [(getattr(c, "target", None), getattr(c, "subtarget", "")),
             (getattr(c, "pole_target", None), getattr(c, "pole_subtarget", ""))]
    pairs += [(t.target, t.subtarget) for t in getattr(c, "targets", ())]
    return [(o, sub) for o, sub in pairs if isinstance(o, bpy.types.Object)]


def bone_chain(pb) -> list:
    """The pose bones that place ``pb``: itself, its parents, and the bones of its own
    armature that their constraints read (each with its parents), each once, ``pb`` first."""
    arm, seen, out, todo = pb.id_data, set(), [], [pb]
    while todo:
        b = todo.pop(0)
        while b is not None and b.name not in seen:
            seen.add(b.name)
            out.append(b)
            todo += [arm.pose.bones[sub] for c in b.constraints for o, sub in constraint_subtargets(c)
                     if o == arm and sub in arm.pose.bones]
            b = b.parent
    return out


def _rest_part(bone) -> tuple:
    """A bone's rest data: parent, rest matrix (armature space), head and tail, and the
    Relations flags that decide how its parent moves it."""
    return (bone.name, getattr(bone.parent, "name", None), np.array(bone.matrix_local, np.float64).tobytes(),
            tuple(bone.head_local), tuple(bone.tail_local), bone.use_connect, bone.use_inherit_rotation,
            bone.inherit_scale, bone.use_local_location, getattr(bone, "use_relative_parent", None))


def _constraints_part(struct) -> list:
    return [(c.type, c.name, _settings(c), tuple(t.name for t in _constraint_targets(c))) for c in struct.constraints]


def _driver_part(d) -> tuple:
    """A driver: its channel, type, expression and variables' targets (the targets' values are not read)."""
    drv = d.driver
    variables = tuple((v.name, v.type, tuple((getattr(t.id, "name", None), t.data_path, t.bone_target,
                                              t.transform_type, t.transform_space) for t in v.targets))
                      for v in drv.variables)
    return (d.data_path, d.array_index, d.mute, drv.type, drv.expression, drv.use_self, variables,
            len(d.modifiers), _floats(d.keyframe_points, "co", 2))


def _action_fcurves(action) -> list:
    """Every F-curve of ``action`` (each layer, strip and slot's channelbag on layered
    actions): what its strips can play."""
    if action is None:
        return []
    if not anim.LAYERED:
        return list(action.fcurves)
    return [fc for layer in action.layers for st in layer.strips for bag in st.channelbags for fc in bag.fcurves]


def _strip_part(s, with_keys: bool) -> tuple:
    """An NLA strip's settings; its influence and time as their F-curves where animated
    (the value is the current frame's), and with ``with_keys`` the keys of its action."""
    animated = (s.use_animated_influence, s.use_animated_time, s.use_animated_time_cyclic)
    own = tuple(_fcurve_part(fc) for fc in s.fcurves) if any(animated) else ()
    keys = tuple(_fcurve_part(fc) for fc in _action_fcurves(s.action)) if with_keys else ()
    return (s.name, getattr(s.action, "name", None), getattr(getattr(s, "action_slot", None), "identifier", None),
            s.frame_start, s.frame_end, s.action_frame_start, s.action_frame_end, s.scale, s.repeat, s.blend_type,
            None if s.use_animated_influence else s.influence, s.mute, s.extrapolation, s.use_reverse,
            s.blend_in, s.blend_out, s.use_auto_blend, animated, own, keys)


def _nla_part(ad, with_keys: bool = False) -> tuple:
    """The NLA settings of an ID's animation: action blending, tweak mode, tracks and
    strips (``_strip_part``; ``with_keys``: the keys of their actions too)."""
    if ad is None:
        return ("no animation",)
    strips = tuple((t.name, t.mute, t.is_solo, tuple(_strip_part(s, with_keys) for s in t.strips))
                   for t in ad.nla_tracks)
    return (getattr(ad.action, "name", None), ad.action_blend_type, ad.action_influence, ad.use_tweak_mode, strips)


def _bone_prefix(path: str) -> str | None:
    """``pose.bones["name"]`` at the start of a bone's data path, or None for a path of
    the object itself (names are escaped as ``path_from_id`` writes them)."""
    if not path.startswith('pose.bones["'):
        return None
    end = path.find('"]', 12)
    while end > 0 and (end - len(path[:end].rstrip("\\"))) % 2:  # an escaped quote: look further
        end = path.find('"]', end + 1)
    return path[:end + 2] if end > 0 else path


_BATCH: dict = {}  # inside ``batch()``: {"on": True, armature pointer: {bone prefix or None: [F-curves]}}


@contextlib.contextmanager
def batch():
    """Inside the block, which must not change any F-curve, each armature's F-curves are
    grouped by bone once for all the bone recipes read there (``stale_recipes``)."""
    _BATCH.clear()
    _BATCH["on"] = True
    try:
        yield
    finally:
        _BATCH.clear()


def _fcurves_by_bone(arm, chans) -> dict:
    """{``pose.bones["name"]`` or None (the object's own): [F-curves]} of the armature's action."""
    key = arm.as_pointer()
    if key in _BATCH:
        return _BATCH[key]
    out = {}
    for fc in chans:
        out.setdefault(_bone_prefix(fc.data_path), []).append(fc)
    if _BATCH.get("on"):
        _BATCH[key] = out
    return out


def _bone_path_filter(pb, chain: list):
    """``keep(data_path, driver=False)`` for the armature's F-curves and drivers a bake of
    ``pb`` reads: the armature object's own (not a bone's), every channel of the other
    bones of ``chain``, and the bone's own other than its transform (its baked channels
    and what does not move its head); a driver on its transform too (it would override
    the baked keys: the update then refuses, saying so)."""
    own = pb.path_from_id()
    others = {b.path_from_id() for b in chain if b != pb}
    skip = {f"{own}.{name}" for name in TRANSFORMS}

    def keep(path: str, driver: bool = False) -> bool:
        prefix = _bone_prefix(path)
        if prefix is None or prefix in others:
            return True
        return prefix == own and (driver or path not in skip)

    return keep


def _bone_parts(pb) -> list:
    """What places the head of the pose bone ``pb`` besides its own channels, as bytes:
    the armature object as an object's parent is hashed (parents, constraints, transform
    and deltas, keys and drivers of the object, NLA, Pose Position) and what moves it
    (``dependencies``); the rest data of the bone and of its ``bone_chain``; those bones'
    channel values, keys, drivers and constraints (and the objects those constraints
    read); the bone's own rotation mode and constraints; and every IK in the armature.
    Each F-curve's path is read once (a rig's action may hold thousands; in ``batch()``
    once for all its bones' recipes); the kept ones are hashed in path order."""
    arm = pb.id_data
    chain = bone_chain(pb)
    keep = _bone_path_filter(pb, chain)
    ad = arm.animation_data
    chans = anim.channels(arm) if ad is not None and ad.action is not None else None
    kept = []
    if chans is not None:
        groups = _fcurves_by_bone(arm, chans)
        for prefix in {None, *(b.path_from_id() for b in chain)}:
            kept += [fc for fc in groups.get(prefix, ()) if keep(fc.data_path)]
        kept.sort(key=lambda fc: (fc.data_path, fc.array_index))
    drivers = [d for d in (ad.drivers if ad is not None else ()) if keep(d.data_path, driver=True)]
    animated = {(fc.data_path, fc.array_index) for fc in kept if not fc.mute}
    animated |= {(d.data_path, d.array_index) for d in drivers}
    if ad is not None and any(len(t.strips) and not t.mute for t in ad.nla_tracks):
        animated.add(("*", -1))  # NLA strips may set any channel: values are not read
    parts = ["bone", pb.name, arm.data.pose_position, arm.rotation_mode, *_moves(arm, own=True),
             _channel_values(arm, TRANSFORMS + DELTAS, "", animated),
             *([_fcurve_part(fc) for fc in kept] if chans is not None else [b"no keys"]),
             tuple(_driver_part(d) for d in drivers), _nla_part(ad)]
    if arm.data.animation_data is not None:
        parts += _fcurves_parts(arm.data)
    parts += [pb.rotation_mode, *_constraints_part(pb)]
    for b in chain:
        parts.append(_rest_part(b.bone))
        if b != pb:
            parts += [b.rotation_mode, _channel_values(b, TRANSFORMS, b.path_from_id() + ".", animated),
                      *_constraints_part(b)]
    parts += [(b.name, *_constraints_part(b)) for b in arm.pose.bones
              if any(c.type in {"IK", "SPLINE_IK"} for c in b.constraints)]
    seen = {arm.as_pointer()}
    for o in [arm, *(o for b in chain for c in b.constraints for o, _sub in constraint_subtargets(c))]:
        for q in ([o] if o != arm else []) + dependencies(o):
            if q.as_pointer() not in seen:
                seen.add(q.as_pointer())
                parts += _moves(q, own=False)
    return parts


def inputs_fingerprint(scene, ob, path_ob, opts) -> str:
    """Fingerprint of everything the keys of ``ob`` (an object, or a pose bone:
    ``_bone_parts``) were computed from."""
    try:
        span = frame_range(scene, opts)
    except SplineMotionError as err:
        span = str(err)
    uses_fps = opts.timing in {"DURATION", "SPEED"} or opts.orientation == "BANK"
    unit = scene.unit_settings.scale_length if opts.orientation == "BANK" else None  # banking's gravity
    remap = (scene.render.frame_map_old, scene.render.frame_map_new)  # Time Remapping plays the keys elsewhere
    target = _bone_parts(ob) if isinstance(ob, bpy.types.PoseBone) else _target_parts(ob)
    return _digest([span, scene_fps(scene) if uses_fps else None, unit, remap, *_path_parts(path_ob), *target])


KEYS_V3 = "k3:"  # prefix of the current keys fingerprint
KEYS_V2 = "k2:"  # prefix of the previous one (recipes stored before it hold the v1 digest)


def _key_field(kp, attr: str, width: int, dtype) -> np.ndarray:
    buf = np.empty(width * len(kp), dtype)
    kp.foreach_get(attr, buf)
    return buf.reshape(-1, width) if width > 1 else buf


def _keys_in_range(kp, f0: float, f1: float, known=None) -> tuple[np.ndarray, slice | np.ndarray]:
    """(co of every key, (N, 2) float32; which of them lie in [f0, f1] give or take KEY_EPS).
    ``known``: the ChannelKeys just written into this F-curve; when the F-curve holds as
    many keys (so only those), co is theirs in float32, the bits Blender stores, unread."""
    if known is not None and len(kp) == known.frames.size:
        co = np.stack([known.frames, known.values], axis=-1).astype(np.float32)
    else:
        co = _key_field(kp, "co", 2, np.float32)
    x = co[:, 0]
    every = len(kp) == 0 or (x[0] >= f0 - KEY_EPS and x[-1] <= f1 + KEY_EPS)  # keys are sorted by frame
    return co, (slice(None) if every else (x >= f0 - KEY_EPS) & (x <= f1 + KEY_EPS))


def _channel_parts(ob, channels: list[tuple[str, int]], f0: float, f1: float, rows, written=None) -> list:
    """What the fingerprints hash, channel by channel: "missing", or the F-curve's mute
    and modifier count and the bytes of ``rows(kp, co, inside, ends_play)`` (arrays of
    its keys; ``ends_play``: the F-curve's extrapolation is not Constant or it has
    modifiers, so its first and last keys' outer handles and the last key's
    interpolation may play)."""
    chans = anim.channels(ob) if ob.animation_data else None
    parts = []
    for data_path, index in channels:
        fc = chans.find(data_path, index) if chans is not None else None
        if fc is None:
            parts.append(b"missing")
            continue
        kp = fc.keyframe_points
        co, inside = _keys_in_range(kp, f0, f1, (written or {}).get((data_path, index)))
        ends_play = fc.extrapolation != "CONSTANT" or len(fc.modifiers) > 0
        parts += [fc.mute, len(fc.modifiers)] + [r.tobytes() for r in rows(kp, co, inside, ends_play)]
    return parts


def keys_fingerprint(ob, channels: list[tuple[str, int]], f0: float, f1: float, written=None) -> str:
    """Fingerprint of what the keys of ``ob`` in [f0, f1] on ``channels`` play, key by key
    only what its interpolation uses: frame, value and interpolation of every key; the
    easing as Blender applies it (AUTO as the type's default) of eased keys (SINE ...
    ELASTIC); Back's overshoot, Elastic's amplitude and period of those keys; the right
    handle of a Bezier key and the left handle of a key after one (of a first Bezier key:
    its extrapolation). Handle types, and easing on Constant, Linear or Bezier keys, play
    nothing and are not hashed (an edit of them does not read as a hand edit); neither
    do, on an F-curve with Constant extrapolation and no modifiers (no Cycles), the last
    key's interpolation (and easing), its right handle and the first key's left handle
    (with Linear extrapolation they set the slope beyond the keys and are hashed). A bake's
    LINEAR keys cost one enum read per channel (and no float read with ``written``:
    {(data path, index): ChannelKeys} just written, see ``_keys_in_range``). Starts with
    ``KEYS_V3``."""
    from .easing import BACK, EASING_TYPES, ELASTIC, direction

    bezier = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["BEZIER"].value
    linear = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value
    eased_types = np.array(sorted(EASING_TYPES.values()), np.uint8)

    def rows(kp, co, inside, ends_play=True):
        interp_all = _key_field(kp, "interpolation", 1, np.uint8)
        if not ends_play and interp_all.size:
            interp_all[-1] = linear  # the last key's interpolation plays nothing: one value for all
        interp = interp_all[inside]
        out = [co[inside], interp]
        eased = np.isin(interp, eased_types)
        if eased.any():
            easing = _key_field(kp, "easing", 1, np.uint8)[inside]
            out.append(np.where(eased, direction(interp, easing), 255).astype(np.uint8))
            for kind, attrs in ((BACK, ("back",)), (ELASTIC, ("amplitude", "period"))):
                used = interp == kind
                if used.any():
                    out += [np.where(used, _key_field(kp, a, 1, np.float32)[inside], 0).astype(np.float32)
                            for a in attrs]
        right = interp_all == bezier
        left = np.concatenate([right[:1] & ends_play, right[:-1]])  # after a Bezier key; a first one extrapolates
        if right[inside].any() or left[inside].any():
            for a, used in (("handle_left", left), ("handle_right", right)):
                out.append(np.where(used[:, None], _key_field(kp, a, 2, np.float32), 0).astype(np.float32)[inside])
        return out

    return KEYS_V3 + _digest(_channel_parts(ob, channels, f0, f1, rows, written))


def _keys_fingerprint_v2(ob, channels: list[tuple[str, int]], f0: float, f1: float, written=None) -> str:
    """The fingerprint recipes stored before ``KEYS_V3`` (``KEYS_V2``): frame and value,
    interpolation, easing and handle types of every key in range, and the handle
    positions and easing parameters of them all where an interpolation in range uses
    them (Bezier; Back, Elastic), to compare files baked by earlier versions."""
    enum = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items
    bezier = enum["BEZIER"].value
    params = (enum["BACK"].value, enum["ELASTIC"].value)

    def rows(kp, co, inside, _ends_play=True):
        interp = _key_field(kp, "interpolation", 1, np.uint8)[inside]
        out = [co[inside], interp] + [_key_field(kp, a, 1, np.uint8)[inside]
                                      for a in ("easing", "handle_left_type", "handle_right_type")]
        if np.any(interp == bezier):
            out += [_key_field(kp, a, 2, np.float32)[inside] for a in ("handle_left", "handle_right")]
        if np.any(np.isin(interp, params)):
            out += [_key_field(kp, a, 1, np.float32)[inside] for a in ("back", "amplitude", "period")]
        return out

    return KEYS_V2 + _digest(_channel_parts(ob, channels, f0, f1, rows, written))


def _keys_fingerprint_v1(ob, channels: list[tuple[str, int]], f0: float, f1: float) -> str:
    """The fingerprint recipes stored before ``KEYS_V2`` (co, both handles and
    interpolation of every key in range), to compare files baked by earlier versions."""

    def rows(kp, co, inside, _ends_play=True):
        return [co[inside]] + [_key_field(kp, a, 2, np.float32)[inside] for a in ("handle_left", "handle_right")] + [
            _key_field(kp, "interpolation", 1, np.int32)[inside]]

    return _digest(_channel_parts(ob, channels, f0, f1, rows))


# ------------------------------------------------------------------ record / state
_REBAKE: dict = {}  # while an update re-runs a bake: {"bake_id": ..., "order": {object name: order}}


def rebake_slots() -> dict | None:
    """{object name: slot} while an update re-runs a bake with Spacing (each object
    keeps its place in the train, ``_followers`` of ops_bake), else None."""
    return _REBAKE.get("order") if _REBAKE else None


@contextlib.contextmanager
def rebaking(bake_id: str, order: dict):
    """Inside the block, ``record`` keeps the recipe's bake id and order (an update, not a new bake)."""
    _REBAKE.update(bake_id=bake_id, order=order)
    try:
        yield
    finally:
        _REBAKE.clear()


def recordable(ob) -> bool:
    """True when a bake of ``ob`` (an object, or a pose bone: its armature object carries
    the recipe) can be stored for Update Bakes: not a library override (Blender cannot add
    items to an add-on's collection property on an override)."""
    owner = ob.id_data if isinstance(ob, bpy.types.PoseBone) else ob
    return isinstance(owner, bpy.types.Object) and getattr(owner, "override_library", None) is None


def bone_name(ob) -> str:
    """The ``bone`` field of a recipe for a bake of ``ob``: the bone's name, "" for an object."""
    return ob.name if isinstance(ob, bpy.types.PoseBone) else ""


def target_of(ob, recipe):
    """What ``recipe`` (carried by the object ``ob``) moves: ``ob`` itself, or its pose bone
    ``recipe.bone`` (None when the armature no longer has it). Recipes stored before the
    ``bone`` field read as the object's."""
    if not recipe.bone:
        return ob
    pose = ob.pose if ob.type == "ARMATURE" else None
    return pose.bones.get(recipe.bone) if pose is not None else None


def target_label(ob, recipe) -> str:
    """How reports name what ``recipe`` moves: "Car", or "Rig: Tip" for a bone."""
    return f"{ob.name}: {recipe.bone}" if recipe.bone else ob.name


def bone_recipes(ob) -> list:
    """The recipes of bones that ``ob`` (an armature object) carries."""
    return [r for r in getattr(ob, "spline_motion_bakes", ()) if r.bone]


def object_recipes(ob) -> list:
    """The recipes that move ``ob`` itself (not one of its bones)."""
    return [r for r in getattr(ob, "spline_motion_bakes", ()) if not r.bone]


def record(scene, plan, path_ob, opts) -> None:
    """Store the recipe of a finished bake on each baked object (the hook of ``run_bake``)
    that is ``recordable``. A recipe whose frame range overlaps the new one is replaced
    (its keys were)."""
    f0, f1 = plan.motion.f0, plan.motion.f1
    bake_id = _REBAKE.get("bake_id") or uuid.uuid4().hex
    order = _REBAKE.get("order", {})
    stored = options_json(opts)
    spacing = float(getattr(opts, "spacing", 0.0))
    lags = getattr(plan, "lags", {})
    for i, (ob, keys) in enumerate(plan.keys.items()):
        if not recordable(ob):  # library overrides: not recorded
            continue
        owner, bone = ob.id_data, bone_name(ob)  # a bone's recipe goes on its armature object
        coll = owner.spline_motion_bakes
        for j in reversed(range(len(coll))):
            r = coll[j]
            if r.bone == bone and (r.bake_id == bake_id or (r.frame_start <= f1 and f0 <= r.frame_end)):
                coll.remove(j)
        chans = [(k.data_path, int(k.index)) for k in keys]
        r = coll.add()
        name = f"{owner.name}: {bone}" if bone else owner.name
        slot = order.get(name, i)
        if spacing > 0 and len(plan.keys) > 1 and ob in lags:
            slot = round(lags[ob] / spacing)  # its place in the train
        r.path, r.bake_id, r.order, r.owner, r.bone = path_ob, bake_id, slot, owner.name, bone
        r.options, r.frame_start, r.frame_end, r.channels = stored, f0, f1, json.dumps(chans)
        r.inputs = inputs_fingerprint(scene, ob, path_ob, opts)
        r.keys = recipe_keys(owner, r, written={(k.data_path, int(k.index)): k for k in keys})


def path_present(recipe, scene) -> bool:
    """True when the recipe's path still exists in ``scene`` as a curve object."""
    p = recipe.path
    return p is not None and p.type in {"CURVE", "CURVES"} and p.name in scene.objects


def _action_span(ob, f0: float, f1: float) -> tuple[float, float]:
    """The scene frames f0..f1 in the frames of the action the keys went into (NLA tweak
    mode maps them through the strip); unmapped when the action is not played as written
    (its keys then differ from the recorded ones anyway, and read as edited)."""
    try:
        scale, offset = nla_time(ob, f0, f1)
    except SplineMotionError:
        return f0, f1
    return scale * f0 + offset, scale * f1 + offset


def recipe_keys(ob, recipe, written=None, fingerprint=None) -> str:
    """The keys fingerprint of ``recipe``'s channels over its frames (in action frames)."""
    a0, a1 = _action_span(ob, recipe.frame_start, recipe.frame_end)
    if fingerprint is not None:
        return fingerprint(ob, channels_of(recipe), a0, a1)
    return keys_fingerprint(ob, channels_of(recipe), a0, a1, written=written)


def _keys_edited(ob, recipe) -> bool:
    """Keys compared with the digest of the version that stored the recipe (v3, v2, v1)."""
    stored = recipe.keys
    fingerprint = (keys_fingerprint if stored.startswith(KEYS_V3) else
                   _keys_fingerprint_v2 if stored.startswith(KEYS_V2) else _keys_fingerprint_v1)
    return recipe_keys(ob, recipe, fingerprint=fingerprint) != recipe.keys


def _inputs_changed(scene, ob, recipe) -> bool:
    return inputs_fingerprint(scene, target_of(ob, recipe), recipe.path, options_of(recipe)) != recipe.inputs


def state(scene, ob, recipe) -> str:
    """UP_TO_DATE, CHANGED (inputs changed), EDITED (keys edited by hand), NO_PATH,
    NO_BONE (a bone recipe whose bone is gone), or IN_STRIP (``keys_in_strips``). ``ob`` is the object that carries the
    recipe (for a bone: its armature object, whose action holds the keys)."""
    if target_of(ob, recipe) is None:
        return NO_BONE
    if keys_in_strips(ob):
        return IN_STRIP
    if _keys_edited(ob, recipe):
        return EDITED
    if not path_present(recipe, scene):
        return NO_PATH
    return CHANGED if _inputs_changed(scene, ob, recipe) else UP_TO_DATE


def stale(scene, ob, recipe) -> bool:
    """``state(...) == CHANGED``, cheaply: the keys are read only when the inputs changed."""
    return (target_of(ob, recipe) is not None and not keys_in_strips(ob) and path_present(recipe, scene)
            and _inputs_changed(scene, ob, recipe) and not _keys_edited(ob, recipe))


def keys_in_strips(ob) -> bool:
    """True when ``ob`` plays no active action but NLA strips (an action pushed down, or
    tweak mode left): its baked keys are in a strip, which an update must not cover with
    a new action."""
    ad = ob.animation_data
    return (ad is not None and ad.action is None and not ad.use_tweak_mode
            and any(s.action is not None for t in ad.nla_tracks for s in t.strips))


def baked_objects(scene) -> list:
    """Objects of ``scene`` that carry recipes."""
    return [ob for ob in scene.objects if len(ob.spline_motion_bakes)]


CLASSES = (SplineMotionBake,)


def register_extra() -> None:
    bpy.types.Object.spline_motion_bakes = CollectionProperty(
        type=SplineMotionBake, name="Spline Motion Bakes",
        description="What Bake Along Curve did to this object (path, options, fingerprints), for Update Bakes",
    )


def unregister_extra() -> None:
    if hasattr(bpy.types.Object, "spline_motion_bakes"):
        del bpy.types.Object.spline_motion_bakes
