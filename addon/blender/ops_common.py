"""What every operator shares: error handling, frames, parents, progress.

Operators subclass ``SplineMotionOperator`` and implement ``run(context) -> str``:
everything is validated and computed before anything is written; a
``SplineMotionError`` or ``ValueError`` becomes an ERROR report and {'CANCELLED'},
the returned string becomes the INFO report.
"""

from __future__ import annotations

import contextlib

import bpy
import numpy as np

from . import anim
from .errors import SplineMotionError

USER_ERRORS = (SplineMotionError, ValueError)


class SplineMotionOperator:
    """Mixin for the Spline Motion operators (with ``bpy.types.Operator``)."""

    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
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
def _is_animated(ob) -> bool:
    ad = ob.animation_data
    if ad is not None and (ad.action is not None or len(ad.drivers) or len(ad.nla_tracks)):
        return True
    return any(c.enabled and c.influence > 0 for c in ob.constraints)


def parent_is_static(ob) -> bool:
    """True when nothing above ``ob`` moves over time: no parent, or a chain of object
    parents without animation, drivers or constraints."""
    p = ob.parent
    while p is not None:
        if _is_animated(p) or p.parent_type not in {"OBJECT"}:
            return False
        p = p.parent
    return ob.parent_type == "OBJECT" or ob.parent is None


def _parent_matrix_now(ob) -> np.ndarray:
    """The 4x4 map from the object's basis (location, rotation, scale) to world space,
    as Blender evaluates the scene now."""
    if ob.parent is None:
        return np.eye(4)
    if ob.parent_type == "OBJECT":
        return np.array(ob.parent.matrix_world) @ np.array(ob.matrix_parent_inverse)
    # Bone, vertex and other parents: what world space makes of the basis.
    return np.array(ob.matrix_world) @ np.linalg.inv(np.array(ob.matrix_basis))


def parent_matrices(scene, ob, frames: np.ndarray, progress=None) -> np.ndarray:
    """(n, 4, 4) basis-to-world maps at ``frames`` (one (1, 4, 4) when the parent chain
    does not move). Moving parents are evaluated frame by frame with ``frame_set``;
    the current frame is restored."""
    if parent_is_static(ob):
        return _parent_matrix_now(ob)[None]
    cur, sub = scene.frame_current, scene.frame_subframe
    out = np.empty((len(frames), 4, 4))
    try:
        for i, f in enumerate(frames):
            whole = int(np.floor(f))
            scene.frame_set(whole, subframe=float(f - whole))
            out[i] = _parent_matrix_now(ob)
            if progress is not None and i % 64 == 0:
                progress(i / len(frames))
    finally:
        scene.frame_set(cur, subframe=sub)
    return out


def world_to_location(ob, world: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Location channel values (n, 3) that put the object's origin at ``world`` (n, 3)
    under basis-to-world maps ``parents`` ((n or 1), 4, 4); delta location removed."""
    lin = parents[:, :3, :3]
    off = parents[:, :3, 3]
    if np.abs(np.linalg.det(lin)).min() < 1e-12:
        raise SplineMotionError(f"the parent of {ob.name} has zero scale: no location can place the object")
    inv = np.linalg.inv(lin)
    if len(inv) == 1:  # a parent that stands still: one matrix for every frame
        local = (world - off[0]) @ inv[0].T
    else:
        local = np.einsum("nij,nj->ni", inv, world - off)
    return local - np.array(ob.delta_location)


def location_to_world(ob, location: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """World positions (n, 3) of location channel values (n, 3) (delta location added)."""
    loc = location + np.array(ob.delta_location)
    return np.einsum("nij,nj->ni", parents[:, :3, :3], loc) + parents[:, :3, 3]


def constraint_warning(ob) -> str | None:
    active = [c.name for c in ob.constraints if c.enabled and c.influence > 0]
    if active:
        return (f"{ob.name} has constraints ({', '.join(active)}) that also move it; the baked keys are "
                "right only without them")
    return None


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


def scene_of(context):
    scene = getattr(context, "scene", None) or bpy.context.scene
    return scene


# ------------------------------------------------------------------- rotations
EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


def delta_rotation_quaternion(ob) -> np.ndarray:
    """The object's delta rotation as a quaternion (4,) (Blender applies it before the
    rotation channels: R_basis = R_delta @ R_channels)."""
    from ..core.euler import from_euler

    if ob.rotation_mode in EULER_MODES:
        return from_euler(np.array(ob.delta_rotation_euler), ob.rotation_mode)
    if ob.rotation_mode == "QUATERNION":
        q = np.array(ob.delta_rotation_quaternion, dtype=float)
        return q / np.linalg.norm(q)
    return np.array([1.0, 0.0, 0.0, 0.0])


def world_rotation_to_channels(ob, world_q: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Quaternions (n, 4) (w, x, y, z) for the rotation channels that give the object
    the world orientations ``world_q`` (n, 4) under basis-to-world maps ``parents``
    ((n or 1), 4, 4). Refuses mirrored objects and parents that mirror, shear or scale
    unevenly (no rotation can then align the object's axes with the path)."""
    from ..core.quaternion import conjugate, from_matrix, multiply

    lin = parents[:, :3, :3]
    gram = np.einsum("nji,njk->nik", lin, lin)
    scale2 = np.trace(gram, axis1=1, axis2=2) / 3.0
    own = np.array(ob.scale) * np.array(ob.delta_scale)
    if (own <= 0).any():
        raise SplineMotionError(
            f"{ob.name} has a negative or zero scale {tuple(round(float(v), 4) for v in own)}: its axes are mirrored, "
            "so no rotation can point them along the path; use positive scale (rotate instead of mirroring)"
        )
    if np.linalg.det(lin).min() <= 0 or np.abs(gram / scale2[:, None, None] - np.eye(3)).max() > 1e-6:
        raise SplineMotionError(
            f"the parent of {ob.name} mirrors, shears or scales unevenly: its axes cannot follow the path exactly; "
            "apply the parent's scale, or bake without orientation"
        )
    # rotation and uniform scale above the object: exact, in quaternions
    q_parent = from_matrix(lin / np.sqrt(scale2)[:, None, None])
    basis = multiply(conjugate(q_parent), world_q)
    return multiply(conjugate(delta_rotation_quaternion(ob)), basis)


def rotation_channel_values(ob, quats: np.ndarray, reference=None) -> tuple[str, np.ndarray]:
    """The object's own rotation channel and its values for quaternions (n, 4):
    ("rotation_quaternion", (n, 4)) hemisphere-continuous, ("rotation_euler", (n, 3))
    continuous Euler angles in the object's order, or ("rotation_axis_angle", (n, 4))
    (angle, x, y, z) continuous. Continuity starts from ``reference`` (values of that
    channel), by default the object's current value."""
    from ..core.euler import to_euler_sequence
    from ..core.quaternion import make_continuous, to_axis_angle

    mode = ob.rotation_mode
    if mode == "QUATERNION":
        ref = np.array(ob.rotation_quaternion) if reference is None else np.asarray(reference, dtype=float)
        return "rotation_quaternion", make_continuous(quats, reference=ref)
    if mode in EULER_MODES:
        ref = np.array(ob.rotation_euler) if reference is None else np.asarray(reference, dtype=float)
        return "rotation_euler", to_euler_sequence(quats, mode, compat=ref)
    ref = np.array(ob.rotation_axis_angle) if reference is None else np.asarray(reference, dtype=float)
    q = make_continuous(quats)
    axis, angle = to_axis_angle(q, continuous=True)
    # the angle continues from the reference's turn count
    angle = angle + 2 * np.pi * np.round((ref[0] - angle[0]) / (2 * np.pi)) if np.dot(axis[0], ref[1:]) >= 0 else angle
    return "rotation_axis_angle", np.column_stack([angle, axis])


# ------------------------------------------------------------------- sparse keys
def fit_sparse(f0: float, f1: float, values, slopes, tol: float, error_fn=None, candidates=None, what: str = "keys"):
    """Sparse keys within ``tol`` (``core.keyfit.fit_keys``) on whole frames (and
    ``candidates``): never more keys than frames. Where the motion turns too fast for
    that (a sharp corner), there is a key on every frame and the fit says its largest
    error between frames. Returns (FittedKeys, notes for the report)."""
    from ..core.keyfit import fit_keys

    fit = fit_keys(f0, f1, values, slopes, tol, error_fn=error_fn, candidates=candidates)
    notes = []
    if not fit.within_tolerance:
        notes.append(f"{what} has a key on every frame where the tolerance {tol:.3g} cannot be met; the largest "
                     f"error between frames is {fit.max_error:.3g}")
    return fit, notes
