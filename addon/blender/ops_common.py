"""What every operator shares: error handling, frames, parents, progress.

Operators subclass ``SplineMotionOperator`` and implement ``run(context) -> str``:
everything is validated and computed before anything is written; a
``SplineMotionError`` becomes an ERROR report and {'CANCELLED'} (any other exception
is a bug: a traceback), ``self.warn(text)`` a WARNING report, the returned string the
INFO report.
"""

from __future__ import annotations

import contextlib

import bpy
import numpy as np

from ..core import channels
from . import anim, targets
from .errors import SplineMotionError

USER_ERRORS = (SplineMotionError,)


class SplineMotionOperator:
    """Mixin for the Spline Motion operators (with ``bpy.types.Operator``)."""

    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        self._warnings = []
        try:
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


# ------------------------------------------------------------------- frames
def scene_fps(scene) -> float:
    """Frames per second of the scene (fps / fps_base)."""
    return scene.render.fps / scene.render.fps_base


MAX_FRAMES = 1_000_000
"""The longest frame range one bake accepts (keys per channel at most this + 1): a
bounded memory use (see README, "Limits"), and a clear refusal instead of a stall."""


def check_frame_span(f0: float, f1: float, where: str = "the frame range") -> None:
    """Refuse a range longer than ``MAX_FRAMES`` frames with a message that says why."""
    if f1 - f0 > MAX_FRAMES:
        raise SplineMotionError(
            f"{where} {f0:g}..{f1:g} spans {f1 - f0:,.0f} frames; one bake handles at most {MAX_FRAMES:,}: "
            "bake a shorter range (or several ranges one after another)"
        )


def frame_range(scene, props) -> tuple[int, int]:
    """(first, last) frame from ``use_scene_range`` / ``frame_start`` / ``frame_end``."""
    if getattr(props, "use_scene_range", True):
        f0, f1 = scene.frame_start, scene.frame_end
        where = "the scene's frame range"
    else:
        f0, f1 = props.frame_start, props.frame_end
        where = "Start and End"
    if f1 <= f0:
        raise SplineMotionError(f"{where} is {f0}..{f1}: the last frame must come after the first; fix the range")
    check_frame_span(f0, f1, where)
    return int(f0), int(f1)


def key_frames(f0: float, f1: float, step: int = 1) -> np.ndarray:
    """f0, f0 + step, ... and always f1 (float frames)."""
    if step < 1:
        raise SplineMotionError(f"key every {step} frames: the step must be 1 or more")
    check_frame_span(f0, f1, "the keyed range")
    frames = np.arange(f0, f1, step, dtype=float)
    return np.append(frames, float(f1))


# ------------------------------------------------------------------- parents
# The basis-to-world maps come from the target model (``targets``): what Blender
# evaluates, parent-curve paths and linear constraints included.
_is_animated = targets.is_animated
parent_is_static = targets.is_static


def parent_matrices(scene, ob, frames: np.ndarray, progress=None) -> np.ndarray:
    """(n, 4, 4) basis-to-world maps at ``frames`` (one (1, 4, 4) when nothing above the
    object moves), measured from Blender's evaluation; the current frame is restored."""
    return targets.read_targets(bpy.context, scene or bpy.context.scene, [ob], np.atleast_1d(frames),
                                progress)[ob].maps


def world_to_location(ob, world: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Location channel values (n, 3) that put the object's origin at ``world`` (n, 3)
    under basis-to-world maps ``parents`` ((n or 1), 4, 4); delta location removed."""
    try:
        return channels.location_from_world(world, parents, ob.delta_location)
    except ValueError:
        raise SplineMotionError(f"the parent of {ob.name} has zero scale: no location can place the object") from None


def location_to_world(ob, location: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """World positions (n, 3) of location channel values (n, 3) (delta location added)."""
    return channels.location_to_world(location, parents, ob.delta_location)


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


def check_editable(ob, new_action: bool = False) -> None:
    """Refuse objects we cannot key without side effects: linked from a library, or
    sharing their action (and slot) with other objects, unless baking into a new action."""
    if ob.library is not None or (ob.animation_data and ob.animation_data.action
                                  and ob.animation_data.action.library is not None):
        raise SplineMotionError(f"{ob.name} is linked from another file and cannot be keyed; make it local first")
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


# ------------------------------------------------------------------- rotations
EULER_MODES = channels.EULER_MODES


def delta_rotation_quaternion(ob) -> np.ndarray:
    """The object's delta rotation as a quaternion (4,) (R_basis = R_delta @ R_channels)."""
    return channels.delta_quaternion(ob.rotation_mode, ob.delta_rotation_euler, ob.delta_rotation_quaternion)


def world_rotation_to_channels(ob, world_q: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Quaternions (n, 4) for the rotation channels that give the object the world
    orientations ``world_q`` (n, 4) under basis-to-world maps ``parents``; refuses
    mirrored objects and parents that mirror, shear or scale unevenly."""
    return targets.Target(ob, parents).channel_quaternions(world_q)


def rotation_channel_values(ob, quats: np.ndarray, reference=None) -> tuple[str, np.ndarray]:
    """The object's own rotation channel and its values for quaternions (n, 4),
    continuous from ``reference`` (values of that channel), by default the value its
    F-curves give at the current frame (the property's value where it has none)."""
    path = targets.rotation_path(ob.rotation_mode)
    if reference is None:
        reference = np.array(getattr(ob, path), dtype=float)
    return channels.rotation_values(quats, ob.rotation_mode, reference)


# ------------------------------------------------------------------- sparse keys
def fit_sparse(f0: float, f1: float, values, slopes, tol: float, error_fn=None, candidates=None, what: str = "keys"):
    """Sparse keys within ``tol`` (``core.keyfit.fit_keys``): keys on whole frames (and
    ``candidates``) first; where the motion turns too fast for that (a sharp corner),
    keys may also sit between frames. Returns (FittedKeys, notes for the report)."""
    from ..core.keyfit import fit_keys

    fit = fit_keys(f0, f1, values, slopes, tol, error_fn=error_fn, candidates=candidates)
    notes = []
    if not fit.within_tolerance:
        fit = fit_keys(f0, f1, values, slopes, tol, error_fn=error_fn, any_frame=True, min_spacing=0.125)
        notes.append(f"{what} needed keys between frames to stay within the tolerance")
        if not fit.within_tolerance:
            notes.append(f"{what} error {fit.max_error:.3g} is above the tolerance {tol:.3g}")
    return fit, notes
