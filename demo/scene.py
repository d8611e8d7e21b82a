"""The demo scene, built from nothing with bpy.

- ``Road``: an uneven Bezier road (irregular point spacing and handle lengths, hills),
  at Blender's default resolution.
- ``Car``: baked along the road by Spline Motion (constant speed, follows the road).
- ``Car Follow Path``: the same car on the same road with Blender's Follow Path
  constraint, its offset keyed linearly from 0 to 1 over the same frames (the fairest
  Follow Path setup: no ease in/out).
- ``Camera Path``: a NURBS path (order 4, endpoint, uneven weights) above the road, and
  ``Camera`` baked along it looking forward.
- ``Prop``: a spinning prop keyed with quaternions, one key stored as -q (a sign flip
  that makes Blender spin it the long way round), smoothed by Spline Motion.
- ``Arm``: a small rig (Add > Armature, two bones made in Edit Mode: Upper -> Forearm),
  the forearm keyed with quaternions turning 80 degrees per key about its own axis,
  one key stored as -q; its pose bone is smoothed by Spline Motion (``smooth --bones``).
"""

from __future__ import annotations

import bpy
import numpy as np

ROAD_POINTS = np.array([
    [0.0, 0.0, 0.0], [6.0, 1.0, 0.5], [9.0, 7.0, 1.5], [4.0, 12.0, 1.0], [-3.0, 10.0, 0.0],
    [-9.0, 14.0, 2.0], [-14.0, 6.0, 1.0],
])
# Tangent handle lengths, deliberately uneven (short, long, short...).
ROAD_HANDLES = np.array([2.5, 1.0, 3.5, 1.2, 2.8, 0.8, 2.0])

CAMERA_POINTS = np.array([
    [-4.0, -6.0, 6.0], [8.0, -4.0, 7.0], [14.0, 8.0, 9.0], [2.0, 18.0, 8.0], [-12.0, 16.0, 7.0], [-18.0, 2.0, 6.0],
])
CAMERA_WEIGHTS = np.array([1.0, 2.5, 0.6, 1.8, 0.7, 1.0])


def _link(ob, scene):
    scene.collection.objects.link(ob)
    return ob


def _box(name: str, size=(1.0, 2.0, 0.6)):
    """A box mesh (the car), origin at its centre."""
    sx, sy, sz = (0.5 * s for s in size)
    verts = [(x, y, z) for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    return mesh


def road(scene):
    """The uneven Bezier road: tangent handles of uneven lengths."""
    data = bpy.data.curves.new("Road", "CURVE")
    data.dimensions = "3D"
    spline = data.splines.new("BEZIER")
    spline.bezier_points.add(len(ROAD_POINTS) - 1)
    pts = ROAD_POINTS
    tangent = np.gradient(pts, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    for bp, p, d, h in zip(spline.bezier_points, pts, tangent, ROAD_HANDLES):
        bp.co = p
        bp.handle_left_type = bp.handle_right_type = "FREE"
        bp.handle_left = p - h * d
        bp.handle_right = p + h * d
    return _link(bpy.data.objects.new("Road", data), scene)


def edit_road(road_ob) -> None:
    """Re-shape the road after the bake, as a layout artist would: move its middle point
    sideways and up, and swing that point's handles."""
    bp = road_ob.data.splines[0].bezier_points[len(road_ob.data.splines[0].bezier_points) // 2]
    shift = np.array([4.0, -3.0, 1.5])
    bp.co = np.array(bp.co) + shift
    bp.handle_left = np.array(bp.handle_left) + shift + np.array([0.8, 0.4, 0.0])
    bp.handle_right = np.array(bp.handle_right) + shift - np.array([0.8, 0.4, 0.0])


def camera_path(scene):
    """A NURBS path: order 4, endpoint knots, uneven weights."""
    data = bpy.data.curves.new("Camera Path", "CURVE")
    data.dimensions = "3D"
    spline = data.splines.new("NURBS")
    spline.points.add(len(CAMERA_POINTS) - 1)
    for pt, p, w in zip(spline.points, CAMERA_POINTS, CAMERA_WEIGHTS):
        pt.co = (*p, w)
    spline.order_u = 4
    spline.use_endpoint_u = True
    return _link(bpy.data.objects.new("Camera Path", data), scene)


def follow_path_car(scene, road_ob, frames: tuple[int, int]):
    """The reference: Follow Path with a linear offset from 0 to 1 over ``frames``."""
    car = _link(bpy.data.objects.new("Car Follow Path", _box("Car Follow Path")), scene)
    con = car.constraints.new("FOLLOW_PATH")
    con.target = road_ob
    con.use_fixed_location = True
    con.use_curve_follow = True
    con.forward_axis = "FORWARD_Y"
    con.up_axis = "UP_Z"
    for frame, value in zip(frames, (0.0, 1.0)):
        con.offset_factor = value
        car.keyframe_insert(f'constraints["{con.name}"].offset_factor', frame=frame)
    _linear(car)
    return car


def _linear(ob):
    from addon.blender import anim

    for fc in anim.channels(ob):
        for kp in fc.keyframe_points:
            kp.interpolation = "LINEAR"


def spinning_prop(scene, frames: tuple[int, int]):
    """Quaternion keys turning about a tilted axis by 100 degrees per key, the third
    key stored as -q (the sign flip)."""
    prop = _link(bpy.data.objects.new("Prop", _box("Prop", (1.0, 1.0, 1.0))), scene)
    prop.location = (0.0, 5.0, 4.0)
    prop.rotation_mode = "QUATERNION"
    axis = np.array([0.3, 0.4, 1.0])
    axis /= np.linalg.norm(axis)
    key_frames = np.linspace(frames[0], frames[1], 6).round().astype(int)
    for i, f in enumerate(key_frames):
        angle = np.radians(100.0) * i
        q = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
        if i == 2:
            q = -q
        prop.rotation_quaternion = q
        prop.keyframe_insert("rotation_quaternion", frame=int(f))
    return prop


ARM_TURN = 80.0  # degrees per key of the forearm
ARM_KEYS = 5


def arm_rig(scene, frames: tuple[int, int]):
    """The rig ``Arm`` (moved and turned) with Upper -> Forearm (connected), the
    forearm's quaternion keys turning ``ARM_TURN`` degrees per key about a tilted axis,
    the third key stored as -q. Left in Object Mode."""
    bpy.ops.object.armature_add(location=(6.0, -4.0, 0.0), rotation=(0.0, 0.0, 0.5))
    arm = bpy.context.active_object
    arm.name = "Arm"
    bpy.ops.object.mode_set(mode="EDIT")
    upper = arm.data.edit_bones[0]
    upper.name = "Upper"
    upper.head, upper.tail = (0.0, 0.0, 0.0), (0.0, 0.0, 1.5)
    fore = arm.data.edit_bones.new("Forearm")
    fore.head, fore.tail = (0.0, 0.0, 1.5), (0.0, 1.2, 2.0)
    fore.parent, fore.use_connect = upper, True
    bpy.ops.object.mode_set(mode="POSE")
    pb = arm.pose.bones["Forearm"]
    axis = np.array([0.2, 1.0, 0.3])
    axis /= np.linalg.norm(axis)
    key_frames = np.linspace(frames[0], frames[1], ARM_KEYS).round().astype(int)
    for i, f in enumerate(key_frames):
        angle = np.radians(ARM_TURN) * i
        q = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
        pb.rotation_quaternion = -q if i == 2 else q
        pb.keyframe_insert("rotation_quaternion", frame=int(f))
    bpy.ops.object.mode_set(mode="OBJECT")
    return arm


def build(frames: tuple[int, int] = (1, 250), fps: int = 24):
    """A fresh scene with every demo object; returns the scene."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.name = "Spline Motion Demo"
    scene.frame_start, scene.frame_end = frames
    scene.render.fps, scene.render.fps_base = fps, 1.0
    road_ob = road(scene)
    _link(bpy.data.objects.new("Car", _box("Car")), scene)
    follow_path_car(scene, road_ob, frames)
    camera_path(scene)
    cam = _link(bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera")), scene)
    scene.camera = cam
    spinning_prop(scene, frames)
    arm_rig(scene, frames)
    light = _link(bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN")), scene)
    light.rotation_euler = (0.6, 0.2, 0.4)
    return scene
