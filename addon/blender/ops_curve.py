"""``spline_motion.keys_to_curve``: a new Bezier curve object through the keyed
positions of each selected object, in world space, so the path can be seen, edited
and baked along.

The curve is a Catmull-Rom spline through the world positions at the key frames,
written exactly as a Blender Bezier spline (each Catmull-Rom segment is a cubic
Bezier: its handles are the segment's inner control points)."""

from __future__ import annotations

import bpy
import numpy as np

from . import properties
from .bones import check_location_bone, in_pose_mode, is_bone, label, owner_maps, selected_bones, to_world
from .errors import SplineMotionError
from .ops_common import SplineMotionOperator, selected_others


def keyed_world_positions(scene, ob) -> tuple[np.ndarray, np.ndarray]:
    """Key frames (n,) and world positions (n, 3) of the location keys of ``ob`` (an
    object, or a pose bone: its head, through the armature object, the rest pose and the
    parent chain as Blender evaluates them)."""
    from .read_keys import keyed_components, location_keys, no_keys_advice

    if is_bone(ob):
        check_location_bone(ob, "a curve through its keys")
        if not keyed_components(ob.id_data, ob.path_from_id("location"), 3):
            raise SplineMotionError(f"{label(ob)} has no keys on location; key it first"
                                    f"{no_keys_advice(ob.id_data, ob.path_from_id('location'))}")
    frames, local = location_keys(ob.id_data, ob)
    frames = np.asarray(frames, dtype=float)
    local = np.asarray(local, dtype=float)
    return frames, to_world(ob, local, owner_maps(scene, ob, frames))


def _distinct(points: np.ndarray, name: str) -> np.ndarray:
    """Drop consecutive duplicate positions (a hold between keys); at least two must remain."""
    if not np.isfinite(points).all():
        raise SplineMotionError(f"{name} has location keys that are not finite numbers (NaN or infinity); fix them")
    size = max(float(np.ptp(points, axis=0).max()), 1.0)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9 * size])
    out = points[keep]
    if len(out) < 2:
        raise SplineMotionError(f"{name} does not move between its location keys: there is no path to draw")
    return out


def curve_through(points: np.ndarray, alpha: float):
    """The core Catmull-Rom curve through ``points`` (n, 3)."""
    from ..core import CatmullRom

    return CatmullRom(points, alpha=alpha)


def new_curve_object(name: str, curve, collection) -> bpy.types.Object:
    """A Curve object with one Bezier spline equal to ``curve`` (cubic, polynomial)."""
    pts, left, right = curve.to_blender_handles()
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    spline = data.splines.new("BEZIER")
    spline.bezier_points.add(len(pts) - 1)
    bps = spline.bezier_points
    free = np.zeros(len(pts), dtype=np.int32) + bpy.types.BezierSplinePoint.bl_rna.properties[
        "handle_left_type"].enum_items["FREE"].value
    bps.foreach_set("handle_left_type", free)
    bps.foreach_set("handle_right_type", free)
    bps.foreach_set("co", pts.astype(np.float32).ravel())
    bps.foreach_set("handle_left", left.astype(np.float32).ravel())
    bps.foreach_set("handle_right", right.astype(np.float32).ravel())
    spline.use_cyclic_u = bool(curve.cyclic)
    ob = bpy.data.objects.new(name, data)
    collection.objects.link(ob)
    return ob


def run_keys_to_curve(context, scene, objects, opts) -> tuple[str, list]:
    """A curve object per object (or pose bone); returns the report and the new objects.
    The new curves become the selection, the last one active; for bones the armature
    stays active in Pose Mode."""
    if not objects:
        raise SplineMotionError("select the objects (or, in Pose Mode, the bones) whose location keys should become "
                                "a curve")
    plans = []
    for ob in objects:
        frames, world = keyed_world_positions(scene, ob)
        if len(frames) < 2:
            raise SplineMotionError(f"{label(ob)} has {len(frames)} location key(s); a curve needs at least two")
        curve = curve_through(_distinct(world, label(ob)), float(opts.alpha))
        plans.append((ob, curve))
    made = []
    for ob, curve in plans:
        holder = ob.id_data
        collection = holder.users_collection[0] if holder.users_collection else scene.collection
        made.append(new_curve_object(f"{ob.name} Path", curve, collection))
    names = ", ".join(m.name for m in made)
    if any(is_bone(ob) for ob in objects):
        return f"Made {names} through the keyed head positions (Catmull-Rom, alpha {opts.alpha:g}, exact Bezier)", made
    for ob in context.selected_objects:  # the new curves become the selection, the last one active
        ob.select_set(False)
    for ob in made:
        ob.select_set(True)
    context.view_layer.objects.active = made[-1]
    return f"Made {names} through the keyed positions (Catmull-Rom, alpha {opts.alpha:g}, exact Bezier)", made


class SPLINE_MOTION_OT_keys_to_curve(SplineMotionOperator, bpy.types.Operator):
    """Make a Bezier curve object through the keyed positions of each selected object (in world space), to see,
    edit or bake along the path"""

    bl_idname = "spline_motion.keys_to_curve"
    bl_label = "Keys to Curve"
    __annotations__ = properties.curve_props()

    @classmethod
    def poll(cls, context):
        return cls.poll_selection(context, "Select objects with location keys")

    def run(self, context) -> str:
        targets = selected_bones(context) if in_pose_mode(context) else selected_others(context)
        if in_pose_mode(context) and not targets:
            raise SplineMotionError("no bones selected: select the bones whose location keys should become a curve")
        text, _made = run_keys_to_curve(context, context.scene, targets, self)
        return text


CLASSES = (SPLINE_MOTION_OT_keys_to_curve,)
