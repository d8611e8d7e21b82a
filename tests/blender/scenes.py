"""Test scenes built as animators build them, shared by the Blender test modules.

Plain builder functions only (no pytest fixtures): a test module defines its own
fixtures and calls these. bpy 4.2 crashed at exit when a test module imported a fixture
from another test module (blender-facts, "Found while building").
"""

from __future__ import annotations

import bpy
import numpy as np
from mathutils import Quaternion


def prepare(scene, frames):
    """The add-on registered (as a user who enabled it) and the scene's frame range
    ``frames`` (first, last): what each module's ``scene`` fixture does on the clean scene."""
    import addon

    addon.register()
    scene.frame_start, scene.frame_end = frames
    return scene


# ------------------------------------------------------------------- selection
def select(objects, active) -> None:
    """Select exactly ``objects`` and ``active`` (clicked last: the active object)."""
    for ob in bpy.context.view_layer.objects:
        ob.select_set(False)
    for ob in objects:
        ob.select_set(True)
    active.select_set(True)
    bpy.context.view_layer.objects.active = active


def select_bones(arm, names, check: bool = True) -> None:
    """Select exactly the pose bones ``names`` of ``arm`` (PoseBone.select from 5.0,
    Bone.select in 4.x); ``check``: assert Blender's context lists them (Pose Mode)."""
    for pb in arm.pose.bones:
        if "select" in pb.bl_rna.properties:
            pb.select = pb.name in names
        else:
            pb.bone.select = pb.name in names
    bpy.context.view_layer.update()
    if check:
        assert sorted(pb.name for pb in bpy.context.selected_pose_bones) == sorted(names)


# ------------------------------------------------------------------- rigs
def make_rig(scale=(1.3, 1.3, 1.3), root_keys=(), move_frames=None, mid_key=None, root_scale_key=False,
             extra=False):
    """Add > Armature 'Rig' at (1, -2, 0.5), rotated (0.3, -0.2, 0.7) and scaled ``scale``;
    in Edit Mode the chain Root -> Mid (connected) -> Tip (``extra``: a free bone 'Free'
    under Root); then in Pose Mode Root keyed in rotation at ``root_keys`` ((frame,
    Quaternion), ...), ``root_scale_key`` a scale key on Root at frame 1, ``mid_key`` a
    rotation key (a Quaternion) on Mid at frame 1, and ``move_frames`` (first, last) the
    armature object keyed in location from where it stands to (0.2, 0.1, -0.3) further.
    Left in Pose Mode."""
    bpy.ops.object.armature_add(location=(1.0, -2.0, 0.5))
    arm = bpy.context.active_object
    arm.name = "Rig"
    arm.rotation_euler = (0.3, -0.2, 0.7)
    arm.scale = scale
    bpy.ops.object.mode_set(mode="EDIT")
    eb = arm.data.edit_bones
    root = eb[0]
    root.name = "Root"
    mid = eb.new("Mid")
    mid.head, mid.tail = root.tail, (0.3, 0.0, 2.0)
    mid.parent, mid.use_connect = root, True
    tip = eb.new("Tip")
    tip.head, tip.tail = (0.4, 0.1, 2.2), (0.4, 0.6, 2.9)
    tip.parent = mid
    if extra:
        free = eb.new("Free")
        free.head, free.tail = (-0.5, 0.0, 0.5), (-0.5, 0.4, 0.9)
        free.parent = root
    bpy.ops.object.mode_set(mode="POSE")
    pose = arm.pose.bones
    for f, q in root_keys:
        pose["Root"].rotation_quaternion = q
        pose["Root"].keyframe_insert("rotation_quaternion", frame=f)
    if root_scale_key:
        pose["Root"].keyframe_insert("scale", frame=1)
    if mid_key is not None:
        pose["Mid"].rotation_quaternion = Quaternion(mid_key)
        pose["Mid"].keyframe_insert("rotation_quaternion", frame=1)
    if move_frames is not None:  # the armature object moves too
        for f, d in zip(move_frames, ((0.0, 0.0, 0.0), (0.2, 0.1, -0.3))):
            arm.location = (1.0 + d[0], -2.0 + d[1], 0.5 + d[2])
            arm.keyframe_insert("location", frame=f)
    return arm


# ------------------------------------------------------------------- live bakes
def convoy(scene):
    """A road (``test_ops_bake.bezier_path``), a car (an Empty) and a van (Add > Cube)
    parented with Ctrl+P to a rotated, scaled rig (Add > Empty); both baked along the road
    by the operator, as a user would. Returns (road, car, van)."""
    from tests.blender.test_ops_bake import bezier_path

    road = bezier_path(scene)
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    bpy.ops.object.empty_add(location=(-2.0, 1.0, 0.5), rotation=(0.5, 0.1, -0.3))
    rig = bpy.context.active_object
    rig.name, rig.scale = "Rig", (1.3, 1.3, 1.3)
    bpy.ops.mesh.primitive_cube_add(size=0.5, location=(3.0, 0.0, 0.0))
    van = bpy.context.active_object
    van.name = "Van"
    select([van], rig)
    bpy.ops.object.parent_set(type="OBJECT")
    select([car, van], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    return road, car, van


def edit_road(road, dx=1.0) -> None:
    """Move a point of the road and both its handles (the road is re-shaped, not moved)."""
    bp = road.data.splines[0].bezier_points[2]
    bp.co.x += dx
    bp.handle_left.x += 1.3 * dx
    bp.handle_right.y -= 0.7 * dx


# ------------------------------------------------------------------- roads and measures
def add_road(location=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0), resolution: int | None = None):
    """Add > Curve > Bezier named 'Road' (one segment), at ``location`` and ``rotation``;
    ``resolution``: its Resolution U."""
    bpy.ops.curve.primitive_bezier_curve_add(location=location, rotation=rotation)
    road = bpy.context.active_object
    road.name = "Road"
    if resolution is not None:
        road.data.resolution_u = resolution
    return road


def segment_points(road, n: int) -> np.ndarray:
    """The first Bezier segment of ``road``'s first spline in world space at n parameters,
    by the Bernstein formula in float64 (an oracle independent of the add-on): (n, 3)."""
    bp = road.data.splines[0].bezier_points
    p0, p1, p2, p3 = (np.array(v, float) for v in (bp[0].co, bp[0].handle_right, bp[1].handle_left, bp[1].co))
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t ** 2 * p2 + t ** 3 * p3
    m = np.array(road.matrix_world, float)
    return pts @ m[:3, :3].T + m[:3, 3]


def polyline_distance(p, pts: np.ndarray) -> float:
    """Distance from the point ``p`` (3,) to the polyline through ``pts`` (n, 3): to its
    nearest chord, not its nearest vertex."""
    p = np.asarray(p, float)
    a, ab = pts[:-1], np.diff(pts, axis=0)
    u = np.clip(((p - a) * ab).sum(axis=1) / (ab * ab).sum(axis=1), 0.0, 1.0)[:, None]
    return float(np.linalg.norm(a + u * ab - p, axis=1).min())


def push_down(ob, start: int, tweak: bool = False):
    """NLA Editor > Push Down: ``ob``'s action into a new strip at ``start`` (selected),
    no active action left; ``tweak``: then edit the strip in tweak mode (Tab). The strip."""
    ad = ob.animation_data
    strip = ad.nla_tracks.new().strips.new(ad.action.name, start, ad.action)
    strip.select = True
    ad.action = None
    ad.use_tweak_mode = tweak
    return strip


def drawn_polyline(road) -> np.ndarray:
    """(k, 3) world points of the polyline Blender draws for ``road`` (the evaluated
    curve's mesh; for a curve without volume, its tessellated path)."""
    ev = road.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = ev.to_mesh()
    try:
        verts = np.empty(3 * len(mesh.vertices), np.float32)
        mesh.vertices.foreach_get("co", verts)
    finally:
        ev.to_mesh_clear()
    m = np.array(ev.matrix_world, dtype=float)
    return verts.reshape(-1, 3).astype(float) @ m[:3, :3].T + m[:3, 3]


def played_positions(scene, ob, frames) -> np.ndarray:
    """(n, 3) world positions of ``ob`` as Blender plays them at the whole ``frames``;
    the scene is left at the first of them."""
    out = []
    for f in frames:
        scene.frame_set(f)
        out.append(np.array(ob.matrix_world.translation))
    scene.frame_set(frames[0])
    return np.array(out)
