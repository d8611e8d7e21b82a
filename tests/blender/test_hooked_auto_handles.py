"""A Hook (Ctrl+H) on a point of a Bezier path with Automatic handles: Blender moves the
point and recalculates the Automatic handles from the moved points (the hooked point's
and its neighbours'). Before, Bake Along Curve refused every such path ("the modified
splines of a legacy Curve cannot be read"); from Blender 4.3 it reads the path from the
evaluated geometry and the object plays on the path Blender draws; 4.2 cannot read the
recalculated handles and refuses, saying why and what to do.

Truth: Blender's own evaluation. The evaluated geometry's points and handles evaluated
in the cubic Bernstein form (dense, float64), checked against Blender's
tessellated polyline (the evaluated mesh); the baked object as Blender plays it."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from mathutils import Vector

import addon
from tests.blender.scene_state import scene_fingerprint
from tests.blender.scenes import drawn_polyline, played_positions, select

F0, F1 = 1, 40
DENSE = 4000  # samples per segment of the truth


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = F0, F1
    return scene


def _hooked_road(handles="AUTOMATIC"):
    """Add > Curve > Bezier (rotated, scaled), Edit Mode: select all, Subdivide, V >
    ``handles``; select the middle point, Ctrl+H > Hook to New Object; Object Mode; move
    the hook's Empty. Returns (road, hook)."""
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.5, 1.0, 0.2), rotation=(0.2, 0.1, 0.6))
    road = bpy.context.active_object
    road.name, road.scale = "Road", (2.0, 1.5, 1.0)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.curve.select_all(action="SELECT")
    bpy.ops.curve.subdivide()
    bpy.ops.curve.handle_type_set(type=handles)
    bpy.ops.curve.select_all(action="DESELECT")
    mid = road.data.splines[0].bezier_points[1]
    mid.select_control_point = mid.select_left_handle = mid.select_right_handle = True
    assert bpy.ops.object.hook_add_newob() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    hook = next(o for o in bpy.data.objects if o.type == "EMPTY")
    hook.location += Vector((0.4, 1.1, 0.5))
    bpy.context.view_layer.update()
    return road, hook


def _truth(road) -> np.ndarray:
    """(k, 3) world points of the path Blender evaluates: its evaluated points and
    recalculated handles (evaluated geometry) in the cubic Bernstein form."""
    ev = road.evaluated_get(bpy.context.evaluated_depsgraph_get())
    geometry = ev.evaluated_geometry()  # its Curves live as long as it does
    geo = geometry.curves
    n = len(geo.points)
    arr = {}
    for name in ("position", "handle_left", "handle_right"):
        buf = np.empty(3 * n, np.float32)
        geo.attributes[name].data.foreach_get("vector", buf)
        arr[name] = buf.reshape(-1, 3).astype(float)
    m = np.array(ev.matrix_world, dtype=float)
    t = np.linspace(0.0, 1.0, DENSE + 1)[:, None]
    pts = []
    for i in range(n - 1):  # the cubic Bernstein form in float64
        p0, p1 = arr["position"][i], arr["handle_right"][i]
        p2, p3 = arr["handle_left"][i + 1], arr["position"][i + 1]
        seg = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3
        pts.append(seg if i == 0 else seg[1:])
    pts = np.concatenate(pts)
    return pts @ m[:3, :3].T + m[:3, 3]


def _mesh(road) -> np.ndarray:
    return drawn_polyline(road)


def _played(scene, ob) -> np.ndarray:
    return played_positions(scene, ob, range(F0, F1 + 1))


def _car():
    bpy.ops.mesh.primitive_cube_add(size=0.3, location=(4.0, -3.0, 0.0))
    return bpy.context.active_object


def _project(points: np.ndarray, poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distance of each point (k, 3) to the polyline ``poly`` (m, 3), arc length along
    the polyline at the nearest point)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    seg = np.linalg.norm(ab, axis=1)
    t = np.clip(((points[:, None] - a) * ab).sum(-1) / np.maximum(seg**2, 1e-300), 0.0, 1.0)
    dist = np.linalg.norm(a + t[..., None] * ab - points[:, None], axis=-1)
    k = dist.argmin(axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    return dist[np.arange(len(points)), k], arc[k] + t[np.arange(len(points)), k] * seg[k]


def _segment_distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    return _project(points, poly)[0]


def test_a_hooked_point_with_auto_handles_is_baked_on_the_path_blender_draws(scene):
    """4.3 and later read the recalculated handles; 4.2 refuses, saying why and what to do."""
    road, _hook = _hooked_road()
    car = _car()
    select([car], road)
    if not hasattr(bpy.types.Object, "evaluated_geometry"):  # Blender 4.2
        before = scene_fingerprint()
        with pytest.raises(RuntimeError) as err:
            bpy.ops.spline_motion.bake_along_curve()
        text = str(err.value)
        assert "recalculates" in text and "V > Free" in text and "apply the Hook" in text
        assert scene_fingerprint() == before
        return
    truth = _truth(road)
    length = float(np.linalg.norm(np.diff(truth, axis=0), axis=1).sum())
    # the evaluated handles are what Blender tessellates (the truth is Blender's path) ...
    assert _segment_distance(_mesh(road), truth).max() < 1e-6 * length
    # ... and the unhooked first point's Automatic handle moved with the hooked neighbour
    ev = road.evaluated_get(bpy.context.evaluated_depsgraph_get())
    geometry = ev.evaluated_geometry()
    buf = np.empty(3 * len(geometry.curves.points), np.float32)
    geometry.curves.attributes["handle_right"].data.foreach_get("vector", buf)
    stored = np.array(road.data.splines[0].bezier_points[0].handle_right)
    assert np.linalg.norm(buf[:3] - stored) > 1e-2
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    world = _played(scene, car)
    off, along = _project(world, truth)
    assert off.max() < 1e-5 * length
    k = np.arange(F1 - F0 + 1)
    assert np.abs(along - k / (F1 - F0) * length).max() < 1e-5 * length  # constant speed, start to end


def test_free_handles_made_from_the_auto_ones_bake_on_every_line(scene):
    """The way out of the 4.2 message: Edit Mode, select all, V > Free; the path is then
    read with the Hook applied, on every Blender line (checked against Blender's
    polyline at resolution 64)."""
    road, _hook = _hooked_road()
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.curve.select_all(action="SELECT")
    bpy.ops.curve.handle_type_set(type="FREE_ALIGN")
    bpy.ops.object.mode_set(mode="OBJECT")
    road.data.resolution_u = 64
    car = _car()
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    mesh = _mesh(road)
    length = float(np.linalg.norm(np.diff(mesh, axis=0), axis=1).sum())
    assert _segment_distance(_played(scene, car), mesh).max() < 1e-3 * length
