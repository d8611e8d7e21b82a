"""One small helper over Blender's two animation APIs.

4.2 / 4.3 keep F-curves in ``Action.fcurves``. From 4.4 an action has slots and
layers, and an object's F-curves live in the channelbag of its slot on the
first keyframe strip; 5.0 has only that. ``channels(ob)`` hides the difference.
"""

from __future__ import annotations

import bpy

LAYERED = bpy.app.version >= (4, 4, 0)


class Channels:
    """The F-curves that animate one ID: find, create, remove, iterate."""

    def __init__(self, action, collection, groups_owner):
        self.action = action
        self._fcurves = collection
        self._groups = groups_owner

    def __iter__(self):
        return iter(list(self._fcurves))

    def __len__(self) -> int:
        return len(self._fcurves)

    def find(self, data_path: str, index: int = 0):
        """The F-curve for (data_path, index), or None."""
        return self._fcurves.find(data_path, index=index)

    def new(self, data_path: str, index: int = 0, group: str = ""):
        """A new, empty F-curve in ``group`` (created when missing)."""
        if not LAYERED:
            return self._fcurves.new(data_path, index=index, action_group=group)
        try:
            return self._fcurves.new(data_path, index=index, group_name=group)
        except TypeError:  # 4.4 / 4.5: no group_name argument
            fc = self._fcurves.new(data_path, index=index)
            if group:
                grp = self._groups.groups.get(group) or self._groups.groups.new(group)
                fc.group = grp
            return fc

    def ensure(self, data_path: str, index: int = 0, group: str = ""):
        """The F-curve for (data_path, index), created when missing."""
        return self.find(data_path, index) or self.new(data_path, index, group)

    def remove(self, fcurve) -> None:
        self._fcurves.remove(fcurve)


def _channelbag(action, slot, create: bool):
    if not action.layers:
        if not create:
            return None
        action.layers.new("Layer")
    layer = action.layers[0]
    if not layer.strips:
        if not create:
            return None
        layer.strips.new(type="KEYFRAME")
    strip = layer.strips[0]
    bag = strip.channelbag(slot, ensure=create)
    return bag


def channels(id_data, create: bool = False, action_name: str | None = None) -> Channels | None:
    """The F-curves animating ``id_data`` (an Object or any animatable ID).

    With ``create``, animation data, an action (named ``action_name`` or after the
    ID), a slot, a layer and a strip are made as needed. Without it, None when the
    ID has no action (or, 4.4+, no channelbag for its slot).
    """
    ad = id_data.animation_data
    if ad is None or ad.action is None:
        if not create:
            return None
        ad = ad or id_data.animation_data_create()
        ad.action = bpy.data.actions.new(action_name or f"{id_data.name}Action")
    action = ad.action
    if not LAYERED:
        return Channels(action, action.fcurves, action)
    slot = ad.action_slot
    if slot is None:
        if not create:
            return None
        slot = action.slots.new(id_type=id_data.id_type, name=id_data.name)
        ad.action_slot = slot
    bag = _channelbag(action, slot, create)
    if bag is None:
        return None
    return Channels(action, bag.fcurves, bag)


def new_action(id_data, name: str) -> Channels:
    """Give ``id_data`` a fresh, empty action (the old one is kept, unassigned)."""
    ad = id_data.animation_data or id_data.animation_data_create()
    ad.action = bpy.data.actions.new(name)
    return channels(id_data, create=True)


def sharing_users(id_data) -> list[str]:
    """Names of the other objects whose animation is the same F-curves as ``id_data``'s:
    the same action (4.2 / 4.3), or the same action and slot (4.4+). Baking into a shared
    action would move them too."""
    ad = id_data.animation_data
    if ad is None or ad.action is None:
        return []
    out = []
    for other in bpy.data.objects:
        oad = other.animation_data
        if other == id_data or oad is None or oad.action != ad.action:
            continue
        if LAYERED and oad.action_slot != ad.action_slot:
            continue
        out.append(other.name)
    return out


def muted(fc) -> str | None:
    """None when Blender plays F-curve ``fc``; else why not, as a clause to follow "is
    muted": '' when the F-curve itself is muted, " (its group 'G' is)" when its group is
    and that mutes it (up to 4.3; from 4.4, layered actions, a muted group's channels
    still play: measured with ``frame_set`` on 4.2, 4.5, 5.0 and 5.3)."""
    if fc.mute:
        return ""
    group = fc.group
    if not LAYERED and group is not None and group.mute:
        return f" (its group '{group.name}' is)"
    return None


def scene_frame(id_data, frame: float) -> float:
    """``frame`` of the action ``id_data`` plays, as a scene frame: mapped through the
    strip in NLA tweak mode (what the user sees in the timeline), else unchanged."""
    ad = getattr(id_data, "animation_data", None)
    if ad is not None and ad.use_tweak_mode:
        return float(ad.nla_tweak_strip_time_to_scene(float(frame)))
    return float(frame)


def frames_text(id_data, *frames: float, sep: str = "..") -> str:
    """Frames of ``id_data``'s action for a report, in scene frames (``scene_frame``):
    "11..77", or in NLA tweak mode "11..77 (action frames 1..34)"."""
    scene = [scene_frame(id_data, f) for f in frames]
    text = sep.join(f"{f:g}" for f in scene)
    if any(abs(a - b) > 1e-9 for a, b in zip(scene, frames)):
        text += f" (action frames {sep.join(f'{f:g}' for f in frames)})"
    return text
