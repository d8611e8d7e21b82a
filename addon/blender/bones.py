"""Pose bones as operator targets: which bones an operator acts on, and their channels.

In Pose Mode (the active object is an armature in Pose Mode) the operators act on
``context.selected_pose_bones`` (4.x keeps the flag on ``Bone.select``, 5.0 on
``PoseBone.select``; the context list works on both). A bone's channels are F-curves of
its armature object's action, ``pose.bones["name"].rotation_quaternion`` etc., grouped
by bone name (``PoseBone.path_from_id``; for an object it gives the plain name).
"""

from __future__ import annotations

import bpy

from .errors import SplineMotionError


def in_pose_mode(context) -> bool:
    """True when the active object is an armature in Pose Mode."""
    ob = getattr(context, "active_object", None)
    return ob is not None and ob.type == "ARMATURE" and ob.mode == "POSE"


def selected_bones(context) -> list:
    """The selected pose bones, ordered by (armature name, bone name) for stable results."""
    bones = list(getattr(context, "selected_pose_bones", None) or ())
    return sorted(bones, key=lambda pb: (pb.id_data.name, pb.name))


def named_bones(armature, names: list[str]) -> list:
    """The pose bones of ``armature`` called ``names`` (CLI ``--bones``); refuses a
    missing bone or an object that is not an armature."""
    if armature.type != "ARMATURE":
        raise SplineMotionError(f"{armature.name} is a {armature.type.lower()} object, not an armature: "
                                "bones need the armature object")
    out = []
    for name in names:
        pb = armature.pose.bones.get(name)
        if pb is None:
            raise SplineMotionError(f"{armature.name} has no bone named {name!r}")
        out.append(pb)
    return out


def label(owner) -> str:
    """How reports name an object or a pose bone (``Armature: Bone``)."""
    return f"{owner.id_data.name}: {owner.name}" if is_bone(owner) else owner.name


def is_bone(owner) -> bool:
    """True for a pose bone (its channels live on its armature object)."""
    return isinstance(owner, bpy.types.PoseBone)


def channel_group(owner, default: str) -> str:
    """The F-curve group of a new channel: the bone's name for a bone (as Blender keys
    them), ``default`` for an object."""
    return owner.name if is_bone(owner) else default


def refuse_bones(context, operator: str) -> None:
    """Refuse in Pose Mode an operator that does not act on pose bones yet (rather than
    acting on the armature object behind the user's back)."""
    if in_pose_mode(context):
        raise SplineMotionError(f"{operator} does not support pose bones yet; leave Pose Mode to use it on "
                                "objects (Smooth Rotation works on the selected bones)")
