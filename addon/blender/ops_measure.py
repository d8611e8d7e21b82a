"""``spline_motion.measure_motion``: length and speed of the active object (in Pose
Mode: the active bone's head, ``armature.matrix_world @ pose_bone.matrix``) as Blender
evaluates it now (parents, constraints, drivers and all), frame by frame."""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from . import properties
from .bones import in_pose_mode, is_bone, label
from .errors import SplineMotionError
from .frame_ranges import MAX_FRAMES, frame_range, scene_fps
from .ops_common import SplineMotionOperator, active_object, progress
from .write import ChannelKeys, write_channels


@dataclass
class Measurement:
    """Motion sampled by Blender.

    times : (n,) frames sampled. positions : (n, 3) world positions of the origin (of
    a bone: its head).
    steps : (n-1,) distances between samples. speeds : (n-1,) scene units per second
    over each step. turns : (n-1,) radians turned over each step (world orientation).
    frames : (k,) whole frames; frame_speed : (k,) speed over the frame ending there
    (the first frame takes the speed of the frame after it).
    """

    times: np.ndarray
    positions: np.ndarray
    steps: np.ndarray
    speeds: np.ndarray
    turns: np.ndarray
    angular_speeds: np.ndarray
    frames: np.ndarray
    frame_speed: np.ndarray

    @property
    def length(self) -> float:
        return float(self.steps.sum())


def _rotation_angles(mats: np.ndarray) -> np.ndarray:
    """Angle (radians) between consecutive orientations of (n, 3, 3) matrices (scale removed)."""
    rot = mats / np.linalg.norm(mats, axis=1, keepdims=True)
    rel = np.einsum("nji,njk->nik", rot[:-1], rot[1:])
    skew = rel - np.swapaxes(rel, 1, 2)
    sin = 0.5 * np.linalg.norm(np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=-1), axis=-1)
    cos = 0.5 * (np.trace(rel, axis1=1, axis2=2) - 1.0)
    return np.arctan2(sin, cos)


def world_matrix(owner) -> np.ndarray:
    """The evaluated world matrix (4, 4) of an object, or of a pose bone (its head and
    axes: ``armature.matrix_world @ pose_bone.matrix``)."""
    if is_bone(owner):
        return np.array(owner.id_data.matrix_world) @ np.array(owner.matrix)
    return np.array(owner.matrix_world)


def measure(scene, ob, f0: int, f1: int, samples_per_frame: int = 1, report_progress=None) -> Measurement:
    """Sample the world matrix of ``ob`` (an object or a pose bone, ``world_matrix``) at
    ``samples_per_frame`` times per frame over f0..f1 (``frame_set`` per sample; the
    current frame is restored)."""
    if f1 <= f0:
        raise SplineMotionError(f"frame range {f0}..{f1}: the last frame must come after the first")
    spf = int(samples_per_frame)
    if not 1 <= spf <= 64:
        raise SplineMotionError(f"samples per frame must be 1 to 64, got {spf}")
    n = (f1 - f0) * spf + 1
    if n > MAX_FRAMES + 1:
        raise SplineMotionError(
            f"measuring {f0}..{f1} at {spf} samples per frame means {n:,} evaluations of the scene; at most "
            f"{MAX_FRAMES:,}: measure a shorter range or with fewer samples"
        )
    times = f0 + np.arange(n) / spf
    mats = np.empty((n, 4, 4))
    cur, sub = scene.frame_current, scene.frame_subframe
    try:
        for i in range(n):
            whole = f0 + i // spf
            scene.frame_set(whole, subframe=(i % spf) / spf)
            mats[i] = world_matrix(ob)
            if report_progress is not None and i % 64 == 0:
                report_progress(i / n)
    finally:
        scene.frame_set(cur, subframe=sub)
    pos = mats[:, :3, 3]
    steps = np.linalg.norm(np.diff(pos, axis=0), axis=-1)
    dt = 1.0 / (spf * scene_fps(scene))
    turns = _rotation_angles(mats[:, :3, :3])
    per_frame = steps.reshape(f1 - f0, spf).sum(axis=1) * scene_fps(scene)
    frames = np.arange(f0, f1 + 1, dtype=float)
    frame_speed = np.concatenate([per_frame[:1], per_frame])
    return Measurement(times, pos, steps, steps / dt, turns, turns / dt, frames, frame_speed)


def run_measure(scene, ob, f0: int, f1: int, samples_per_frame: int = 1, key_speed: bool = False,
                report_progress=None, digits: int = 6) -> str:
    """Measure ``ob`` (an object or a pose bone) over f0..f1 (``measure``), optionally
    key its speed into its custom property "speed" (a bone's: an F-curve of its
    armature), store the figures in the scene's settings, and return the
    report (figures to ``digits`` significant digits). The one path for the operator
    and the CLI."""
    if key_speed:
        old = ob.get("speed")
        if old is not None and not isinstance(old, (int, float)):
            raise SplineMotionError(f"{label(ob)} already has a custom property \"speed\" that is not a number; "
                                    "rename it or turn off Key Speed")
    m = measure(scene, ob, f0, f1, samples_per_frame, report_progress)
    if key_speed:
        if "speed" not in ob:
            ob["speed"] = 0.0
            ui = ob.id_properties_ui("speed")
            what = "the bone's head" if is_bone(ob) else "the object"
            ui.update(description=f"Speed of {what} in scene units per second (Spline Motion)", min=0.0)
        write_channels(ob.id_data, [ChannelKeys(ob.path_from_id('["speed"]'), 0, m.frames, m.frame_speed,
                                                group="Spline Motion")], frame_range=(f0, f1))
    settings = getattr(scene, "spline_motion", None)
    if settings is not None:
        settings.measured_object = label(ob)
        settings.measured_length = m.length
        settings.measured_speed_min = float(m.speeds.min())
        settings.measured_speed_mean = float(m.speeds.mean())
        settings.measured_speed_max = float(m.speeds.max())
    ratio = m.speeds.max() / m.speeds.min() if m.speeds.min() > 0 else float("inf")
    g = f".{digits}g"
    head = " (head)" if is_bone(ob) else ""
    text = (f"{label(ob)}{head}, frames {f0}..{f1}: length {m.length:{g}}, speed min {m.speeds.min():{g}} / "
            f"mean {m.speeds.mean():{g}} / max {m.speeds.max():{g}} per second (max/min {ratio:{g}}); "
            f"turn rate max {np.degrees(m.angular_speeds.max()):.4g} deg/s")
    if key_speed:
        text += f"; keyed \"speed\" on {len(m.frames)} frames"
    return text


class SPLINE_MOTION_OT_measure_motion(SplineMotionOperator, bpy.types.Operator):
    """Measure the length travelled and the speed of the active object (in Pose Mode: the active bone's head) as
    Blender evaluates it"""

    bl_idname = "spline_motion.measure_motion"
    bl_label = "Measure Motion"
    __annotations__ = properties.measure_props()

    @classmethod
    def poll(cls, context):
        if context.active_object is None:
            cls.poll_message_set("Make the object to measure the active object")
            return False
        return True

    def run(self, context) -> str:
        scene = context.scene
        ob = active_object(context)
        if in_pose_mode(context):
            ob = context.active_pose_bone
            if ob is None:
                raise SplineMotionError("no active bone: click the bone to measure")
        f0, f1 = frame_range(scene, self)
        with progress(context, (f1 - f0) * self.samples_per_frame + 1) as update:
            return run_measure(scene, ob, f0, f1, self.samples_per_frame, self.key_speed, update)


CLASSES = (SPLINE_MOTION_OT_measure_motion,)
