"""The one F-curve writer: keys into an ID's F-curves, in bulk, on both animation APIs.

Every operator writes through ``write_channels``. It replaces, in each channel it is
given, only the keys inside the baked frame range; keys outside that range, other
channels and other IDs stay bit-for-bit as they were. Keys move with
``keyframe_points.add`` and ``foreach_set`` (float32, enum *values* read from
``bl_rna``), never one key at a time.

Two kinds of keys:

- dense (``slopes`` is None): LINEAR interpolation. Blender then shows exactly the
  baked value at each key and a straight line in between, which is the honest reading
  of a sample every frame or every N frames (a Bezier segment with automatic handles
  would invent an ease between two samples). The handles are Blender's own automatic
  ones (AUTO_CLAMPED, computed by Blender's ``handles_recalc``), so switching the keys to
  Bezier in the Graph Editor gives Blender's usual smooth curve through the samples.
- sparse (``slopes`` given): BEZIER interpolation with FREE handles at one third of the
  key spacing in time, so each segment is exactly the cubic Hermite with those values
  and slopes (what ``addon.core.keyfit`` fits).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import bpy
import numpy as np

from . import anim
from .errors import SplineMotionError

TRANSFORM_GROUP = "Object Transforms"

# Per-key fields copied as they are for the keys that stay: (name, components, dtype).
# The enums are stored as chars: a uint8 buffer matches that storage and foreach moves it
# in one copy (an int32 buffer goes key by key, 10 to 15 times slower).
_FIELDS = (
    ("co", 2, np.float32),
    ("handle_left", 2, np.float32),
    ("handle_right", 2, np.float32),
    ("interpolation", 1, np.uint8),
    ("handle_left_type", 1, np.uint8),
    ("handle_right_type", 1, np.uint8),
    ("easing", 1, np.uint8),
    ("type", 1, np.uint8),
    ("back", 1, np.float32),
    ("amplitude", 1, np.float32),
    ("period", 1, np.float32),
    ("select_control_point", 1, bool),
    ("select_left_handle", 1, bool),
    ("select_right_handle", 1, bool),
)

# Keys closer than this (in frames) to the baked range count as inside it.
FRAME_EPS = 1e-4


def enum_value(struct, prop: str, item: str) -> int:
    """The stored value of enum ``item`` of ``struct.prop`` (what foreach_set takes)."""
    return struct.bl_rna.properties[prop].enum_items[item].value


def _enums() -> dict[str, int]:
    kf = bpy.types.Keyframe
    return {
        "LINEAR": enum_value(kf, "interpolation", "LINEAR"),
        "BEZIER": enum_value(kf, "interpolation", "BEZIER"),
        "AUTO_CLAMPED": enum_value(kf, "handle_left_type", "AUTO_CLAMPED"),
        "FREE": enum_value(kf, "handle_left_type", "FREE"),
        "KEYFRAME": enum_value(kf, "type", "KEYFRAME"),
    }


@dataclass
class ChannelKeys:
    """Keys for one F-curve.

    data_path, index : the animated property, e.g. ("location", 2).
    frames : (n,) strictly increasing key frames.
    values : (n,) key values (stored as float32 by Blender).
    slopes : optional (n,) d value / d frame: sparse BEZIER keys with FREE handles at a
        third of the spacing; None: dense LINEAR keys.
    group : the F-curve group used when the channel has to be created.
    """

    data_path: str
    index: int
    frames: np.ndarray
    values: np.ndarray
    slopes: np.ndarray | None = None
    group: str = TRANSFORM_GROUP
    slopes_left: np.ndarray | None = None  # (n,) incoming slopes where they differ (a corner); None: ``slopes``

    def __post_init__(self):
        self.frames = np.asarray(self.frames, dtype=float).reshape(-1)
        self.values = np.asarray(self.values, dtype=float).reshape(-1)
        if self.slopes is not None:
            self.slopes = np.asarray(self.slopes, dtype=float).reshape(-1)
        if self.slopes_left is not None:
            self.slopes_left = np.asarray(self.slopes_left, dtype=float).reshape(-1)


@dataclass
class WriteResult:
    """What ``write_channels`` did."""

    action: object
    keys_written: int = 0
    keys_replaced: int = 0
    channels: list[str] = field(default_factory=list)


def fcurve_index(chans) -> dict:
    """{(data_path, index): F-curve} of ``chans`` (``anim.Channels`` or None), read in one pass;
    the first of duplicates, as ``find``: many channels then cost no search each."""
    index: dict = {}
    for fc in chans or ():
        index.setdefault((fc.data_path, fc.array_index), fc)
    return index


def validate(id_data, keys: list[ChannelKeys], frame_range: tuple[float, float] | None = None) -> None:
    """Raise SplineMotionError (a ValueError) when ``keys`` cannot be written to ``id_data``
    (nothing is touched)."""
    if not keys:
        raise SplineMotionError("nothing to write: no channels were given")
    seen = set()
    sizes: dict[str, int] = {}  # data path -> size of its property (resolved once)
    ad = getattr(id_data, "animation_data", None)
    drivers = ad.drivers if ad is not None and len(ad.drivers) else None
    existing_fcurves = fcurve_index(anim.channels(id_data)) if len(keys) > 8 else None
    chans = anim.channels(id_data) if existing_fcurves is None else None
    for ck in keys:
        name = f"{ck.data_path}[{ck.index}]"
        if (ck.data_path, ck.index) in seen:
            raise SplineMotionError(f"channel {name} is given twice")
        seen.add((ck.data_path, ck.index))
        size = sizes.get(ck.data_path)
        if size is None:
            try:
                prop = id_data.path_resolve(ck.data_path)
            except ValueError:
                raise SplineMotionError(f"{id_data.name} has no property '{ck.data_path}' to key") from None
            size = sizes[ck.data_path] = len(prop) if hasattr(prop, "__len__") and not isinstance(prop, str) else 1
        if not 0 <= ck.index < max(size, 1):
            raise SplineMotionError(f"channel {name}: index out of range for a property of size {size}")
        n = ck.frames.size
        if n == 0:
            raise SplineMotionError(f"channel {name}: no keys")
        if ck.values.shape != (n,) or (ck.slopes is not None and ck.slopes.shape != (n,)):
            raise SplineMotionError(f"channel {name}: frames, values and slopes must have the same length")
        for arr, what in ((ck.frames, "frames"), (ck.values, "values"), (ck.slopes, "slopes")):
            if arr is not None and not np.isfinite(arr).all():
                raise SplineMotionError(f"channel {name}: {what} contain NaN or infinite numbers")
        if n > 1 and not (np.diff(ck.frames) > 0).all():
            raise SplineMotionError(f"channel {name}: key frames must be strictly increasing")
        if frame_range is not None:
            lo, hi = frame_range
            if ck.frames[0] < lo - FRAME_EPS or ck.frames[-1] > hi + FRAME_EPS:
                raise SplineMotionError(f"channel {name}: keys lie outside the frame range {lo:g}..{hi:g}")
        if np.abs(ck.values).max() > 3.0e38:
            raise SplineMotionError(f"channel {name}: values too large for float32 F-curve keys")
        if drivers is not None and drivers.find(ck.data_path, index=ck.index) is not None:
            raise SplineMotionError(f"{id_data.name}: {name} is driven by a driver, which would override the baked "
                                    "keys; remove the driver first")
        if existing_fcurves is not None:
            existing = existing_fcurves.get((ck.data_path, ck.index))
        else:
            existing = chans.find(ck.data_path, ck.index) if chans is not None else None
        if existing is not None and len(existing.modifiers):
            raise SplineMotionError(f"{id_data.name}: the F-curve of {name} has modifiers, which would change the "
                                    "baked motion; remove or apply them first")
        why = anim.muted(existing) if existing is not None else None
        if why is not None:
            raise SplineMotionError(f"{id_data.name}: the F-curve of {name} is muted{why}, so Blender would not "
                                    "play the keys written there; unmute it first")


def read_key_fields(fc) -> dict[str, np.ndarray]:
    """Every per-key field of ``fc`` (``_FIELDS``) as arrays: (n, 2) for points, (n,) else."""
    kp = fc.keyframe_points
    n = len(kp)
    out = {}
    for name, width, dtype in _FIELDS:
        arr = np.empty(n * width, dtype=dtype)
        kp.foreach_get(name, arr)
        out[name] = arr.reshape(n, width) if width > 1 else arr
    return out


def write_key_fields(fc, data: dict[str, np.ndarray], n: int, kept: np.ndarray) -> None:
    """Replace all keys of ``fc`` by ``data``. Fields in ``_DEFAULT_FIELDS`` are given
    only for the kept keys (rows where ``kept``); new keys keep the defaults Blender
    gives them (easing, back, amplitude, period, selection)."""
    kp = fc.keyframe_points
    kp.clear()
    kp.add(n)
    for name, width, dtype in _FIELDS:
        arr = data[name]
        if name in _DEFAULT_FIELDS:
            if not kept.any():
                continue
            full = np.empty(n * width, dtype=dtype)
            kp.foreach_get(name, full)
            full = full.reshape(n, width) if width > 1 else full
            full[kept] = arr
            arr = full
        kp.foreach_set(name, np.ascontiguousarray(arr, dtype=dtype).reshape(-1))


_DEFAULT_FIELDS = frozenset(("easing", "back", "amplitude", "period", "select_control_point",
                             "select_left_handle", "select_right_handle"))


def hermite_handles(frames: np.ndarray, values: np.ndarray, slopes: np.ndarray,
                    slopes_left: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """FREE handles (n, 2) at a third of the key spacing: each Bezier segment is then
    the cubic Hermite in time through the values with the given slopes (the left
    handles with ``slopes_left`` when given: corners). End handles mirror the inner
    spacing (one key: a third of a frame)."""
    frames = np.asarray(frames, dtype=float)
    gaps = np.diff(frames)
    if gaps.size == 0:
        gaps = np.array([1.0])
    left_gap = np.concatenate([gaps[:1], gaps])[: frames.size] / 3.0
    right_gap = np.concatenate([gaps, gaps[-1:]])[: frames.size] / 3.0
    incoming = slopes if slopes_left is None else slopes_left
    left = np.stack([frames - left_gap, values - incoming * left_gap], axis=-1)
    right = np.stack([frames + right_gap, values + slopes * right_gap], axis=-1)
    return left, right


def _new_rows(ck: ChannelKeys, enums: dict) -> dict[str, np.ndarray]:
    """Per-key fields of the new keys (the fields in ``_DEFAULT_FIELDS`` keep Blender's
    defaults for new keys)."""
    nn = ck.frames.size
    co = np.stack([ck.frames, ck.values], axis=-1)
    if ck.slopes is None:
        kind, interp = enums["AUTO_CLAMPED"], enums["LINEAR"]
        left = right = co  # placeholders: Blender computes the automatic handles
    else:
        kind, interp = enums["FREE"], enums["BEZIER"]
        left, right = hermite_handles(ck.frames, ck.values, ck.slopes, ck.slopes_left)
    return {
        "co": co, "handle_left": left, "handle_right": right,
        "interpolation": np.full(nn, interp, np.uint8),
        "handle_left_type": np.full(nn, kind, np.uint8),
        "handle_right_type": np.full(nn, kind, np.uint8),
        "type": np.full(nn, enums["KEYFRAME"], np.uint8),
    }


def _write_channel(fc, ck: ChannelKeys, lo: float, hi: float, enums: dict) -> int:
    """Replace the keys of ``fc`` inside [lo, hi] by ``ck``; returns how many were replaced.

    Without keys to keep (a new channel, or all its keys inside the range) only what
    differs from Blender's new-key defaults is set, then ``handles_recalc()`` computes the
    automatic handles. With keys to keep, every field of every key is written, and after
    ``fc.update()`` the kept keys get their handles back exactly as they were (update()
    would move the automatic handles of the keys next to the new ones)."""
    kp = fc.keyframe_points
    n_old = len(kp)
    nn = ck.frames.size
    # Every old key's frame is read (a script can leave keys out of frame order, and the
    # first and last would then not say whether one lies outside: it would be lost).
    old_co = np.empty(2 * n_old, np.float32)
    if n_old:
        kp.foreach_get("co", old_co)
    of = old_co[0::2].astype(float)
    before = of < lo - FRAME_EPS
    after = of > hi + FRAME_EPS
    if not (before.any() or after.any()):
        kp.clear()
        kp.add(nn)
        co = np.empty((nn, 2), np.float32)
        co[:, 0], co[:, 1] = ck.frames, ck.values
        kp.foreach_set("co", co.ravel())
        if ck.slopes is None:
            kp.foreach_set("interpolation", np.full(nn, enums["LINEAR"], np.uint8))
        else:
            new = _new_rows(ck, enums)
            kp.foreach_set("interpolation", new["interpolation"])
            for name in ("handle_left_type", "handle_right_type"):
                kp.foreach_set(name, new[name])
            for name in ("handle_left", "handle_right"):
                kp.foreach_set(name, new[name].astype(np.float32).ravel())
        # the frames are strictly increasing (validated): fc.update() would only add a
        # sort that moves nothing; the automatic handles are computed here
        kp.handles_recalc()
        return n_old
    nb, na = int(before.sum()), int(after.sum())
    new = _new_rows(ck, enums)
    old = read_key_fields(fc)
    n = nb + nn + na
    data = {}
    for name, width, dtype in _FIELDS:
        if name in _DEFAULT_FIELDS:
            data[name] = np.concatenate([old[name][before], old[name][after]]).astype(dtype)
        else:
            rows = np.asarray(new[name]).reshape((nn, width) if width > 1 else (nn,))
            data[name] = np.concatenate([old[name][before], rows, old[name][after]]).astype(dtype)
    kept = np.concatenate([np.ones(nb, bool), np.zeros(nn, bool), np.ones(na, bool)])
    write_key_fields(fc, data, n, kept)
    fc.update()
    for name in ("handle_left", "handle_right"):
        now = np.empty(2 * n, np.float32)
        kp.foreach_get(name, now)
        now = now.reshape(n, 2)
        now[kept] = data[name][kept]
        kp.foreach_set(name, now.ravel())
    return n_old - nb - na


MADE_BY = "spline_motion_new_action"
"""Custom property marking an action that a New Action bake made (a re-bake reuses it)."""


def reuses_action(action) -> bool:
    """True when New Action bakes into ``action`` itself (one it made, used only here)."""
    return action is not None and bool(action.get(MADE_BY)) and action.users == 1


def copy_action(id_data, name: str | None = None):
    """Give ``id_data`` a copy of its action (or a new one) and return its Channels.

    The original action is left as it was (a fake user is set so that saving the file
    keeps it; an action linked from a library stays there and the copy is local); the
    copy keeps every other channel, so only the baked ones differ. When the current
    action is one a New Action bake made (and only this ID uses it), it is
    reused: three bakes in a row leave one new action, not a chain of copies.
    """
    ad = id_data.animation_data
    old = ad.action if ad is not None else None
    name = name or f"{id_data.name}_SplineMotion"
    if old is None:
        chans = anim.new_action(id_data, name)
        chans.action[MADE_BY] = True
        return chans
    if reuses_action(old):  # the action the last New Action bake made: bake into it again
        return anim.channels(id_data, create=True)
    ident = ad.action_slot.identifier if anim.LAYERED and ad.action_slot is not None else None
    if old.library is None:  # a linked action is kept by its library file
        old.use_fake_user = True
    new = old.copy()
    new.name = name
    new[MADE_BY] = True
    ad.action = new
    if anim.LAYERED and ident is not None:
        slot = next((s for s in new.slots if s.identifier == ident), None)
        if slot is not None:
            ad.action_slot = slot
    return anim.channels(id_data, create=True)


def write_channels(
    id_data,
    keys: list[ChannelKeys],
    frame_range: tuple[float, float] | None = None,
    new_action: bool = False,
    action_name: str | None = None,
    validated: bool = False,
    keep_extrapolation: bool = False,
) -> WriteResult:
    """Write ``keys`` into the F-curves of ``id_data``.

    frame_range : (first, last) frame whose existing keys are replaced in every given
        channel; default, per channel, its first to its last new key.
    new_action : bake into a copy of the current action (see ``copy_action``), leaving
        the original intact.
    validated : the caller has just run ``validate`` on the same keys and range (not run again).
    keep_extrapolation : where the keys replace the end keys of an F-curve with Linear
        extrapolation, keep what it plays beyond them (``linear_extrapolation_ends``):
        for rewrites that keep the end values (smoothing, re-timing), not for bakes.
    Validates everything first (``ValueError``, nothing changed), then writes.
    """
    if not validated:
        validate(id_data, keys, frame_range)
    ends = linear_extrapolation_ends(id_data, keys) if keep_extrapolation else []
    enums = _enums()
    chans = copy_action(id_data, action_name) if new_action else anim.channels(id_data, create=True)
    result = WriteResult(action=chans.action)
    index = fcurve_index(chans) if len(keys) > 8 else None  # many channels: one pass, no search each
    for ck in keys:
        lo, hi = frame_range if frame_range is not None else (ck.frames[0], ck.frames[-1])
        fc = chans.find(ck.data_path, ck.index) if index is None else index.get((ck.data_path, ck.index))
        if fc is None:
            fc = chans.new(ck.data_path, ck.index, ck.group)
        replaced = _write_channel(fc, ck, float(lo), float(hi), enums)
        result.keys_written += ck.frames.size
        result.keys_replaced += replaced
        result.channels.append(f"{ck.data_path}[{ck.index}]")
    keep_linear_extrapolation(ends)
    id_data.update_tag()
    return result


# ------------------------------------------------------------------- undo of one write
@dataclass
class Snapshot:
    """What ``write_channels`` may change on one ID, to put it back (``restore``). The
    keys are kept in a copy of the action (one C-level copy, no per-key reads);
    ``discard`` drops it when the write stays."""

    id_data: object
    had_anim: bool
    action: object
    slot_identifier: str | None
    fake_user: bool
    existed: dict  # (data_path, index) -> whether the channel had an F-curve
    values: dict  # data_path -> the property's value
    backup: object = None  # a copy of the action (writing into it), or None


def snapshot(id_data, keys: list[ChannelKeys], new_action: bool = False) -> Snapshot:
    ad = id_data.animation_data
    action = ad.action if ad is not None else None
    slot = ad.action_slot if anim.LAYERED and ad is not None and action is not None else None
    chans = anim.channels(id_data) if action is not None else None
    existed = {(ck.data_path, ck.index): chans is not None and chans.find(ck.data_path, ck.index) is not None
               for ck in keys}
    values = {ck.data_path: tuple(id_data.path_resolve(ck.data_path)) for ck in keys}
    in_place = action is not None and (not new_action or reuses_action(action))
    backup = action.copy() if in_place and any(existed.values()) else None
    if backup is not None:
        backup.use_fake_user = False
    return Snapshot(id_data, ad is not None, action, slot.identifier if slot is not None else None,
                    bool(action.use_fake_user) if action is not None else False, existed, values, backup)


def discard(snap: Snapshot) -> None:
    if snap.backup is not None:
        bpy.data.actions.remove(snap.backup)
        snap.backup = None


def _backup_channels(snap: Snapshot):
    if not anim.LAYERED:
        return anim.Channels(snap.backup, snap.backup.fcurves, snap.backup)
    slot = next(s for s in snap.backup.slots if s.identifier == snap.slot_identifier)
    bag = anim._channelbag(snap.backup, slot, create=False)
    return anim.Channels(snap.backup, bag.fcurves, bag)


def restore(snap: Snapshot) -> None:
    """Put back the animation of ``snap.id_data`` as it was when the snapshot was taken
    (an action made by the write is removed)."""
    id_data = snap.id_data
    ad = id_data.animation_data
    made = ad.action if ad is not None and ad.action is not snap.action else None
    if not snap.had_anim:
        id_data.animation_data_clear()
    elif made is not None or snap.action is None:
        ad.action = snap.action
        if snap.action is not None:
            snap.action.use_fake_user = snap.fake_user
            if snap.slot_identifier is not None:
                ad.action_slot = next(s for s in snap.action.slots if s.identifier == snap.slot_identifier)
    else:
        chans = anim.channels(id_data)
        saved = _backup_channels(snap) if snap.backup is not None else None
        for (path, index), existed in snap.existed.items():
            fc = chans.find(path, index)
            if not existed:
                if fc is not None:
                    chans.remove(fc)
            else:
                data = read_key_fields(saved.find(path, index))
                n = len(data["co"])
                write_key_fields(fc, data, n, np.ones(n, dtype=bool))
        if anim.LAYERED and snap.slot_identifier is None and ad.action_slot is not None:
            slot = ad.action_slot
            ad.action_slot = None
            snap.action.slots.remove(slot)
    discard(snap)
    if made is not None and made.users == 0:
        bpy.data.actions.remove(made)
    for path, value in snap.values.items():
        _set_path(id_data, path, value)


def _set_path(id_data, data_path: str, value) -> None:
    """``id_data.<data_path> = value`` for a plain name or a nested path (``pose.bones["B"].location``)."""
    owner, dot, name = data_path.rpartition(".")
    setattr(id_data.path_resolve(owner) if dot else id_data, name, value)


# ------------------------------------------------------------------- Linear extrapolation
@dataclass
class LinearEnd:
    """One end of an F-curve with Linear extrapolation that a write replaces (its first
    key, ``side`` -1, or its last, +1): the slope (value per frame) Blender played beyond
    ``frame`` before the write, times ``scale``, the factor from the played channel
    vector to the written one there (a quaternion written as -q or normalized plays the
    same rotation along c times the same slope)."""

    id_data: object
    data_path: str
    index: int
    side: int
    frame: float
    slope: float
    value: float | None = None  # the end key's value to keep instead of the written one (see _end_scale)


def _end_scale(id_data, data_path: str, index: int, frame: float, written: dict) -> tuple[float, float | None]:
    """(c, value): c with written ~ c * played at ``frame`` for the part of the vector
    property ``data_path`` that component ``index`` belongs to (a quaternion; an
    axis-angle's axis), 1 for everything else (locations, Euler angles, an axis-angle's
    angle); ``value``, when the written axis of an axis-angle is not along the played one
    (an angle of 0 there: any axis plays the same rotation), the played value to keep on
    the end key (so the extrapolated axis stays the old one), else None. ``written``:
    {index: value at frame} of the keys to write."""
    base = data_path.rsplit(".", 1)[-1]
    if base == "rotation_quaternion":
        part = range(4)
    elif base == "rotation_axis_angle" and index > 0:
        part = range(1, 4)
    else:
        return 1.0, None
    chans = anim.channels(id_data)
    static = id_data.path_resolve(data_path)
    v, w = np.empty(len(part)), np.empty(len(part))
    for j, i in enumerate(part):
        fc = chans.find(data_path, i) if chans is not None else None
        v[j] = fc.evaluate(frame) if fc is not None else static[i]
        w[j] = written.get(i, v[j])
    vv = float(v @ v)
    if vv == 0:  # a zero axis (angle 0 or not): keep it, so the extrapolated axis stays the old one
        return (1.0, float(v[index - 1])) if len(part) == 3 else (1.0, None)
    c = float(w @ v) / vv
    if len(part) == 3 and float(np.linalg.norm(w - c * v)) > 1e-6 * max(float(np.linalg.norm(w)), 1e-30):
        return 1.0, float(v[index - 1])
    return c, None


def linear_extrapolation_ends(id_data, keys: list[ChannelKeys]) -> list[LinearEnd]:
    """Before writing ``keys`` into ``id_data``: each end of an existing F-curve with
    Linear extrapolation (and no modifiers) whose end key the write replaces (no old key
    beyond the written ones), with the slope Blender played beyond it (``fcurve.evaluate``
    one frame out: exact, the extrapolation is a straight line)."""
    chans = anim.channels(id_data)
    if chans is None:
        return []
    out = []
    by_path: dict = {}
    for ck in keys:
        by_path.setdefault(ck.data_path, {})[ck.index] = ck
    for path, cks in by_path.items():
        for i, ck in cks.items():
            fc = chans.find(path, i)
            if fc is None or fc.extrapolation != "LINEAR" or len(fc.modifiers) or len(fc.keyframe_points) < 2:
                continue
            kp = fc.keyframe_points
            for side, frame, old in ((-1, float(ck.frames[0]), kp[0].co[0]), (1, float(ck.frames[-1]), kp[-1].co[0])):
                if side * (old - frame) > FRAME_EPS:  # an old key beyond the written ones stays the end
                    continue
                k = 0 if side < 0 else -1
                written = {j: float(c.values[k]) for j, c in cks.items()}
                slope = side * (fc.evaluate(frame + side) - fc.evaluate(frame))
                c, value = _end_scale(id_data, path, i, frame, written)
                out.append(LinearEnd(id_data, path, i, side, frame, slope * c, value))
    return out


def keep_linear_extrapolation(ends: list[LinearEnd]) -> None:
    """After writing: give each end of ``ends`` an end key from which Linear
    extrapolation plays what it played before beyond the written frames. Blender
    extrapolates from a Bezier end key along its outer handle (from a Linear one towards
    its neighbour), so the end key becomes Bezier with Free handles, its outer handle
    along the old slope; a first segment that was Linear keeps its straight line (its
    inner handles at a third of it); the last key's own interpolation plays nothing."""
    for e in ends:
        fc = anim.channels(e.id_data).find(e.data_path, e.index)
        kp = fc.keyframe_points if fc is not None else ()
        if len(kp) < 2:
            continue
        if e.value is not None:  # keep the old end value (an axis-angle's axis at angle 0): handles move along
            key = kp[0] if e.side < 0 else kp[-1]
            dy = e.value - key.co[1]
            key.co[1] = e.value
            key.handle_left[1] += dy
            key.handle_right[1] += dy
        if e.side < 0:
            first, second = kp[0], kp[1]
            (x0, y0), (x1, y1) = first.co, second.co
            if first.interpolation == "LINEAR":
                second.handle_left_type = second.handle_right_type = "FREE"
                first.interpolation = "BEZIER"
                first.handle_left_type = first.handle_right_type = "FREE"
                first.handle_right = (x0 + (x1 - x0) / 3.0, y0 + (y1 - y0) / 3.0)
                second.handle_left = (x0 + 2.0 * (x1 - x0) / 3.0, y0 + 2.0 * (y1 - y0) / 3.0)
            first.handle_left_type = first.handle_right_type = "FREE"
            first.handle_left = (x0 - 1.0, y0 - e.slope)
        else:
            last = kp[-1]
            xn, yn = last.co
            last.interpolation = "BEZIER"
            last.handle_left_type = last.handle_right_type = "FREE"
            last.handle_right = (xn + 1.0, yn + e.slope)
