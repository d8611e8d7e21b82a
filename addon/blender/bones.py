"""Pose bones as operator targets: which bones an operator acts on, and their channels.

In Pose Mode (the active object is an armature in Pose Mode) the operators act on
``context.selected_pose_bones`` (4.x keeps the flag on ``Bone.select``, 5.0 on
``PoseBone.select``; the context list works on both). A bone's channels are F-curves of
its armature object's action, ``pose.bones["name"].rotation_quaternion`` etc., grouped
by bone name (``PoseBone.path_from_id``; for an object it gives the plain name).
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from ..core import channels as core_channels
from .errors import SplineMotionError
from .targets import (
    Target,
    active_constraints,
    nla_time,
    scaled_follow_path_above,
    start_values,
    uneven_follow_path_message,
)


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
        kind = armature.type.lower()
        raise SplineMotionError(f"{armature.name} is {'an' if kind[0] in 'aeiou' else 'a'} {kind} object, not an "
                                "armature: "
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


# ------------------------------------------------------------------- location work
STATIC_TOL = 1e-6  # relative: bone maps that differ less (float32 pose matrices) stand still
def check_location_bone(pb, what: str) -> None:
    """Refuse a bone whose location channels cannot place its head as asked: connected
    to its parent, Relations settings under which the location does not map to the world
    as its pose does (Local Location off, Inherit Rotation off, Inherit Scale not Full),
    constraints on it or IK in its armature (the pose then depends on its channels),
    or a locked location."""
    bone, name = pb.bone, label(pb)
    if bone.use_connect:
        raise SplineMotionError(
            f"{name} is connected to its parent (Bone Properties > Relations > Connected): its head stays on the "
            f"parent's tail, so its location cannot move it; {what} needs a bone that is not connected")
    if not bone.use_local_location or not bone.use_inherit_rotation or bone.inherit_scale != "FULL":
        raise SplineMotionError(
            f"{name} has Relations settings under which its location keys do not follow its pose (Local "
            "Location off, Inherit Rotation off, or Inherit Scale other than Full): turn them back to the "
            f"defaults for {what}")
    own = active_constraints(pb)
    if own:
        raise SplineMotionError(f"{name} has constraints ({', '.join(c.name for c in own)}) that change where its "
                                f"location puts it: mute them for {what}")
    ik = [f"{p.name}: {c.name}" for p in pb.id_data.pose.bones for c in active_constraints(p)
          if c.type in {"IK", "SPLINE_IK"}]
    if ik:
        raise SplineMotionError(f"the armature {pb.id_data.name} has IK ({', '.join(ik)}), which moves the bones it "
                                f"solves for: mute it for {what}")
    if any(pb.lock_location):
        raise SplineMotionError(f"{name} has a locked location (the lock icons in the Bone tab): unlock it for "
                                f"{what}")


def bone_maps(scene, pb, frames) -> np.ndarray:
    """(n, 4, 4) maps from the bone's channels (its basis) to world space at ``frames``:
    P(f) = armature.matrix_world @ pose_bone.matrix @ inv(pose_bone.matrix_basis), as
    Blender evaluates them (``frame_set``; the current frame is restored). Exact for a
    bone that ``check_location_bone`` accepts (its pose is then linear in its basis)."""
    return bones_maps(scene, [pb], frames)[0]


def bones_maps(scene, bones: list, frames, progress=None) -> np.ndarray:
    """``bone_maps`` of several bones (m, n, 4, 4) in one ``frame_set`` pass."""
    frames = np.atleast_1d(np.asarray(frames, dtype=float))
    out = np.empty((len(bones), len(frames), 4, 4))
    cur, sub = scene.frame_current, scene.frame_subframe
    try:
        for i, f in enumerate(frames):
            whole = int(np.floor(f))
            scene.frame_set(whole, subframe=float(f - whole))
            for k, pb in enumerate(bones):
                basis = np.array(pb.matrix_basis)
                if abs(np.linalg.det(basis[:3, :3])) < 1e-12:
                    raise SplineMotionError(f"{label(pb)} has zero scale at frame {f:g}: where its location puts "
                                            "it cannot be measured")
                out[k, i] = world_matrix(pb) @ np.linalg.inv(basis)
            if progress is not None and i % 64 == 0:
                progress(0.5 * i / len(frames))
    finally:
        scene.frame_set(cur, subframe=sub)
    return out


def world_matrix(owner) -> np.ndarray:
    """The world matrix (4, 4) of an object, or of a pose bone (``armature.matrix_world @
    pose_bone.matrix``: its translation is the head), as evaluated now."""
    if is_bone(owner):
        return np.array(owner.id_data.matrix_world) @ np.array(owner.matrix)
    return np.array(owner.matrix_world)


def delta_location(owner) -> np.ndarray:
    """The delta location (3,) of an object; a bone has none."""
    return np.zeros(3) if is_bone(owner) else np.array(owner.delta_location, dtype=float)


def owner_maps(scene, owner, frames) -> np.ndarray:
    """Maps ((n or 1), 4, 4) from the location channels of ``owner`` (an object or a pose
    bone) to world space at ``frames``, frames of the action its keys are in (in NLA
    tweak mode measured at the scene frames the strip plays them at)."""
    from .anim import scene_frame

    ad = owner.id_data.animation_data
    if ad is not None and ad.use_tweak_mode:
        frames = np.array([scene_frame(owner.id_data, f) for f in np.atleast_1d(np.asarray(frames, dtype=float))])
    if is_bone(owner):
        return bone_maps(scene, owner, frames)
    from .world_maps import parent_matrices

    return parent_matrices(scene, owner, frames)


def owner_is_static(scene, owner, f0: float, f1: float) -> bool:
    """True when the map of ``owner`` does not change over f0..f1 (a bone's is measured
    at every whole frame and both ends)."""
    if not is_bone(owner):
        from .world_maps import parent_is_static

        return parent_is_static(owner)
    maps = bone_maps(scene, owner, np.unique(np.concatenate([[f0], np.arange(np.ceil(f0), np.floor(f1) + 1), [f1]])))
    return bool(np.abs(maps - maps[:1]).max() <= STATIC_TOL * max(1.0, float(np.abs(maps[0]).max())))


def to_world(owner, location: np.ndarray, maps: np.ndarray) -> np.ndarray:
    """World positions (n, 3) of location channel values (n, 3) of an object or a bone."""
    if is_bone(owner):
        from ..core.channels import location_to_world as core_to_world

        return core_to_world(location, maps, delta_location(owner))
    from .world_maps import location_to_world

    return location_to_world(owner, location, maps)


def to_location(owner, world: np.ndarray, maps: np.ndarray) -> np.ndarray:
    """Location channel values (n, 3) that put an object's origin (a bone's head) at ``world``."""
    if is_bone(owner):
        from ..core.channels import location_from_world

        try:
            return location_from_world(world, maps, delta_location(owner))
        except ValueError:
            raise SplineMotionError(f"the parent of {label(owner)} has zero scale: no location can place the "
                                    "bone") from None
    from .world_maps import world_to_location

    return world_to_location(owner, world, maps)


# ------------------------------------------------------------------- bakes along a path
def check_bake_bones(bones: list, path_ob, new_action: bool, orientation: bool) -> None:
    """Refuse bones that Bake Along Curve cannot key so that Blender plays the path:
    the armature not editable (linked, shared action), what ``check_location_bone``
    refuses, a locked rotation when orientation is baked, a bone baked together with one
    of its ancestors (it would get the ancestor's new motion on top of its own), and a
    path that a baked bone carries."""
    from .ops_common import check_editable

    for arm in {pb.id_data.name: pb.id_data for pb in bones}.values():
        check_editable(arm, new_action)
        if arm.data.pose_position == "REST":
            raise SplineMotionError(f"{arm.name} shows its Rest Position, where poses do not play: set Pose "
                                    "Position to Pose Position (Armature properties, Skeleton), then bake")
        q = arm
        while q is not None:  # a live bake moving the armature: not with live bakes of its bones
            own = [r for r in getattr(q, "spline_motion_bakes", ()) if not r.bone]
            if own:
                along = own[0].path
                raise SplineMotionError(
                    f"{q.name} moves by a live bake{f' along {along.name}' if along else ''}, which Update Bakes "
                    f"re-bakes, and a live bake of bones under a live-baked object is not supported (each would "
                    f"have to follow the other). Forget {q.name}'s live bake first (Spline Motion panel, Live Bakes: "
                    "Forget), then bake the bones")
            q = q.parent
    baked = {(pb.id_data.name, pb.name) for pb in bones}
    for pb in bones:
        check_location_bone(pb, "Bake Along Curve")
        if orientation and (any(pb.lock_rotation) or (pb.lock_rotations_4d and pb.lock_rotation_w
                                                      and pb.rotation_mode in {"QUATERNION", "AXIS_ANGLE"})):
            raise SplineMotionError(f"{label(pb)} has a locked rotation (the lock icons in the Bone tab): unlock "
                                    "it to bake with orientation, or bake with Orientation: Unchanged")
        p = pb.parent
        while p is not None:
            if (pb.id_data.name, p.name) in baked:
                raise SplineMotionError(f"{label(pb)} is a child of {p.name}, which is baked too: bake {p.name} alone "
                                        f"(its children follow it), or bake {pb.name} alone")
            p = p.parent
    q = path_ob
    while q.parent is not None:
        if q.parent_type == "BONE" and q.parent.type == "ARMATURE":
            pb = q.parent.pose.bones.get(q.parent_bone)
            while pb is not None:
                if (q.parent.name, pb.name) in baked:
                    raise SplineMotionError(f"the path {path_ob.name} is carried by the bone {q.parent.name}: "
                                            f"{pb.name}, which is being baked; unparent the path or bake other "
                                            "bones")
                pb = pb.parent
        q = q.parent


def bone_channel_keys(pb, keys: list) -> list:
    """``keys`` of channel names ("location", "rotation_quaternion", ...) as the bone's
    own F-curves: ``pose.bones["name"].location`` ... in the bone's group."""
    from dataclasses import replace

    return [replace(k, data_path=pb.path_from_id(k.data_path), group=pb.name) for k in keys]


@dataclass
class BoneTarget(Target):
    """A pose bone (``ob``) in the target model (``targets.Target``): ``maps`` from its
    channels to world space, armature.matrix_world @ pose_bone.matrix @
    inv(pose_bone.matrix_basis) per frame (``bones_maps``); the time of its armature's
    action; no delta transforms."""

    @property
    def delta_location(self) -> np.ndarray:
        return np.zeros(3)

    def location(self, world: np.ndarray) -> np.ndarray:
        return to_location(self.ob, world, self.maps)

    def channel_quaternions(self, world_q: np.ndarray) -> np.ndarray:
        pb = self.ob
        if (np.array(pb.scale) <= 0).any():
            raise SplineMotionError(
                f"{label(pb)} has a negative or zero scale {tuple(round(float(v), 4) for v in pb.scale)}: its axes "
                "are mirrored, so no rotation can point them along the path; use positive scale")
        try:
            return core_channels.rotation_from_world(world_q, self.maps, np.array([1.0, 0.0, 0.0, 0.0]))
        except ValueError:
            cause = scaled_follow_path_above(pb)
            if cause is not None:
                raise SplineMotionError(uneven_follow_path_message(label(pb), cause)) from None
            raise SplineMotionError(
                f"the armature {pb.id_data.name} or the parent bones of {pb.name} mirror, shear or scale unevenly "
                "(object scale or bone scale): the bone's axes cannot follow the path exactly; apply the armature's "
                "scale (Ctrl+A > Scale), key even scale on the parent bones, or bake without orientation") from None


_START_CHANNELS = ("location", "rotation_euler", "rotation_quaternion", "rotation_axis_angle")


def read_bone_targets(scene, bones: list, frames: np.ndarray, progress=None) -> dict:
    """{pose bone: BoneTarget} over the scene ``frames`` (n,), one ``frame_set`` pass for
    all (the current frame is restored); NLA time of each armature's action and start
    values from its F-curves. For bones ``check_location_bone`` accepts."""
    frames = np.asarray(frames, dtype=float)
    f0, f1 = float(frames[0]), float(frames[-1])
    maps = bones_maps(scene, bones, frames, progress)
    targets = {}
    for k, pb in enumerate(bones):
        scale, offset = nla_time(pb.id_data, f0, f1)
        a0 = scale * f0 + offset
        start = {name: start_values(pb, name, a0) for name in _START_CHANNELS}
        targets[pb] = BoneTarget(pb, maps[k], scale, offset, start)
    return targets
