"""What every operator shares: error handling, progress, selection checks.

The frame-range, world-map and sparse-fit helpers live in ``frame_ranges``,
``world_maps`` and ``sparse``; their names are re-exported here.

Operators subclass ``SplineMotionOperator`` and implement ``run(context) -> str``:
everything is validated and computed before anything is written; a
``SplineMotionError`` becomes an ERROR report and {'CANCELLED'} (any other exception
is a bug: a traceback), ``self.warn(text)`` a WARNING report, the returned string the
INFO report.
"""

from __future__ import annotations

import contextlib

from . import anim
from .errors import SplineMotionError
from .frame_ranges import MAX_FRAMES, check_frame_span, frame_range, key_frames, scene_fps  # noqa: F401
from .sparse import fit_sparse  # noqa: F401
from .world_maps import (  # noqa: F401
    EULER_MODES,
    _is_animated,
    delta_rotation_quaternion,
    location_to_world,
    parent_is_static,
    parent_matrices,
    rotation_channel_values,
    world_rotation_to_channels,
    world_to_location,
)

USER_ERRORS = (SplineMotionError,)


class SplineMotionOperator:
    """Mixin for the Spline Motion operators (with ``bpy.types.Operator``)."""

    bl_options = {"REGISTER", "UNDO"}
    modes = ("OBJECT", "POSE")
    """The modes (``context.mode``) the operator runs in: objects in Object Mode, bones in
    Pose Mode; anywhere else it refuses (``check_mode``). None: every mode."""

    def execute(self, context):
        self._warnings = []
        try:
            if self.modes is not None:
                check_mode(context, self.bl_label, self.modes)
            message = self.run(context)
        except USER_ERRORS as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        for warning in getattr(self, "_warnings", ()):
            self.report({"WARNING"}, warning)
        self.report({"INFO"}, message)
        return {"FINISHED"}

    @classmethod
    def poll_selection(cls, context, message: str) -> bool:
        """Poll for operators on the selected objects: False, with ``message``, when none are."""
        if not context.selected_objects:
            cls.poll_message_set(message)
            return False
        return True

    def warn(self, text: str) -> None:
        """Report ``text`` as a WARNING once the operator has finished."""
        if not hasattr(self, "_warnings"):
            self._warnings = []
        self._warnings.append(text)


def check_mode(context, what: str, modes=("OBJECT", "POSE")) -> None:
    """Refuse to run ``what`` (an operator's label) outside ``modes`` (``context.mode``
    values): in Edit Mode the selection is of points or edit bones, not of the objects or
    pose bones the operators key, and an armature's object would be taken for its bones."""
    mode = getattr(context, "mode", "OBJECT")
    if mode in modes:
        return
    ob = context.active_object
    if ob is None:
        raise SplineMotionError(f"{what} works in Object Mode (on objects) or Pose Mode (on bones), not in the "
                                f"current mode ({mode.replace('_', ' ').title()}): switch to Object Mode first")
    item = ob.bl_rna.properties["mode"].enum_items.get(ob.mode)
    mode_name = item.name if item is not None else ob.mode.title()
    if ob.type == "ARMATURE" and ob.mode == "EDIT" and "POSE" in modes:
        raise SplineMotionError(
            f"{what} works on bones in Pose Mode and on objects in Object Mode; '{ob.name}' is in Edit Mode, where "
            f"bones are edited, not posed or keyed: switch to Pose Mode (Ctrl+Tab) for its bones, or to Object "
            "Mode (Tab) for the armature object; nothing was changed")
    raise SplineMotionError(
        f"{what} works on objects in Object Mode (and on bones in Pose Mode); '{ob.name}' is in {mode_name}: "
        "switch to Object Mode (Tab) first; nothing was changed")


# ------------------------------------------------------------------- progress
@contextlib.contextmanager
def progress(context, total: int, threshold: int | None = None):
    """``window_manager.progress_begin/update/end`` around a long task; yields
    ``update(fraction)``. Short tasks (total <= threshold) show nothing."""
    if threshold is None:
        from .preferences import get_preferences

        threshold = int(get_preferences(context).progress_frames)
    wm = getattr(context, "window_manager", None)
    if wm is None or total <= threshold:
        yield lambda fraction: None
        return
    wm.progress_begin(0, 1000)
    try:
        yield lambda fraction: wm.progress_update(int(1000 * min(max(fraction, 0.0), 1.0)))
    finally:
        wm.progress_end()


# ------------------------------------------------------------------- selection
def selected_others(context, exclude=None) -> list:
    """Selected objects other than ``exclude``, in name order (stable results)."""
    obs = [ob for ob in context.selected_objects if ob is not exclude]
    return sorted(obs, key=lambda ob: ob.name)


def check_hierarchy(objects: list, path_ob=None) -> None:
    """Refuse baking an object together with one of its ancestors (the child would get
    the parent's new motion on top of its own), or a path that a baked object carries."""
    baked = set(objects)
    for ob in objects:
        p = ob.parent
        while p is not None:
            if p in baked:
                raise SplineMotionError(
                    f"{ob.name} is a child of {p.name}, which is baked too: bake {p.name} alone (its children "
                    f"follow it), or clear the parent of {ob.name}"
                )
            p = p.parent
    p = path_ob.parent if path_ob is not None else None
    while p is not None:
        if p in baked:
            raise SplineMotionError(f"the path {path_ob.name} is a child of {p.name}, which is being baked; "
                                    "unparent the path or bake another object")
        p = p.parent


def _pointer_objects(struct) -> list:
    """The objects that the Object-valued properties of ``struct`` (a modifier or a
    constraint) point to, each with its bone (``subtarget``) when it names one."""
    import bpy

    out = []
    for prop in struct.bl_rna.properties:
        if prop.type == "POINTER" and getattr(prop.fixed_type, "identifier", "") == "Object":
            ob = getattr(struct, prop.identifier, None)
            if isinstance(ob, bpy.types.Object):
                out.append((ob, getattr(struct, "subtarget", "") or None))
    for t in getattr(struct, "targets", ()):  # Armature constraint targets
        if getattr(t, "target", None) is not None:
            out.append((t.target, getattr(t, "subtarget", "") or None))
    return out


def path_sources(path_ob) -> list[tuple]:
    """What moves or deforms ``path_ob``, transitively: [(object, bone name or None, how)]
    for its modifiers' objects (a Hook's target, a Lattice, an Armature: bone None when
    the whole rig deforms it, marked ``"*"``), its parents (a parent bone by name) and
    constraint targets, and theirs; ``how`` says the way, from the path (for messages)."""
    todo = [(path_ob, None, "")]
    seen = {(path_ob.as_pointer(), None)}
    out = []

    def add(ob, bone, how):
        if (ob.as_pointer(), bone) not in seen:
            seen.add((ob.as_pointer(), bone))
            out.append((ob, bone, how))
            todo.append((ob, bone, how))

    for m in getattr(path_ob, "modifiers", ()):
        if m.show_viewport or m.show_render:
            for ob, bone in _pointer_objects(m):
                bone = bone or ("*" if m.type == "ARMATURE" else None)
                named = f" ({bone})" if bone and bone != "*" else ""
                add(ob, bone, f"its {m.type.title()} modifier '{m.name}' uses {ob.name}{named}")
    while todo:
        ob, bone, how = todo.pop(0)
        then = f"{how}, " if how else ""
        if bone not in (None, "*") and ob.pose is not None and bone in ob.pose.bones:
            for c in ob.pose.bones[bone].constraints:
                if not c.mute:
                    for q, sub in _pointer_objects(c):
                        add(q, sub, f"{then}whose bone {bone} has a constraint to {q.name}")
        if ob.parent is not None:
            pb = ob.parent_bone if ob.parent_type == "BONE" and ob.parent_bone else None
            add(ob.parent, pb, f"{then}whose parent is {ob.parent.name}{f' (bone {pb})' if pb else ''}"
                if how else f"its parent is {ob.parent.name}")
        for c in ob.constraints:
            if not c.mute:
                for q, sub in _pointer_objects(c):
                    add(q, sub, f"{then}{'whose' if how else 'its'} {c.type.replace('_', ' ').title()} constraint "
                                f"follows {q.name}")
    return out


def check_path_sources(baked: list, path_ob) -> None:
    """Refuse a bake whose path moves with what it bakes: a Hook (or Lattice, Armature,
    parent, constraint, ...) through which a baked object, or a baked bone or a bone
    under it, moves the path: the keys would drag their own path (Blender plays them off
    it). ``baked``: the objects or pose bones of the bake."""
    objects = {ob.as_pointer() for ob in baked if not hasattr(ob, "bone")}
    bones = [pb for pb in baked if hasattr(pb, "bone")]
    for ob, bone, how in path_sources(path_ob):
        hit = None
        if ob.as_pointer() in objects:
            hit = ob.name
        elif bone is not None:
            for pb in bones:
                if pb.id_data != ob:
                    continue
                if bone == "*":
                    hit = f"{ob.name}: {pb.name}"
                elif bone in ob.pose.bones:
                    moved = ob.pose.bones[bone]
                    if moved == pb or pb in moved.parent_recursive:
                        hit = f"{ob.name}: {pb.name}"
                if hit:
                    break
        if hit:
            raise SplineMotionError(
                f"the path {path_ob.name} moves with {hit}, which this bake moves ({how}): the keys would drag "
                f"their own path and play off it; bake something that does not move the path, or remove, apply or "
                f"retarget that link first"
            )


def check_editable(ob, new_action: bool = False) -> None:
    """Refuse objects we cannot key without side effects: linked from a library (a
    library override is keyable once editable), playing an action linked from a library
    (keyable only into a local copy: New Action), or sharing their action (and slot) with
    other objects, unless baking into a new action."""
    if ob.library is not None:
        raise SplineMotionError(f"{ob.name} is linked from another file and cannot be keyed; make it local, "
                                "or make a library override of it (Object > Library Override > Make)")
    override = getattr(ob, "override_library", None)
    if override is not None and override.is_system_override:
        raise SplineMotionError(f"{ob.name} is a library override that is not editable; make it editable "
                                "first (Object > Library Override > Make Editable)")
    action = ob.animation_data.action if ob.animation_data else None
    if action is not None and action.library is not None and not new_action:
        raise SplineMotionError(
            f"{ob.name} plays the action '{action.name}' linked from {action.library.filepath}, which cannot be "
            "keyed: turn on New Action (a local copy is keyed, the linked action stays as it is), or make the "
            "action local first"
        )
    others = [] if new_action else anim.sharing_users(ob)
    if others:
        action = ob.animation_data.action.name
        raise SplineMotionError(
            f"{ob.name} shares its action '{action}' with {', '.join(others)}; baking would move them too: "
            "turn on New Action, or make the action single-user first"
        )


def active_object(context):
    ob = context.active_object
    if ob is None:
        raise SplineMotionError("no active object: click an object to make it active")
    return ob
