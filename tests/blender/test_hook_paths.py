"""A Hook (Ctrl+H) that moves points of a Bezier path whose handles Blender recalculates
(Vector, Automatic, Aligned): Blender moves the points, then recalculates those handles
from the moved points, and draws (and Follow Path follows) that path. Before, a path
with Vector handles passed the check against Blender's polyline (a Vector-Vector segment
is one evaluated point, so only its two ends were compared) and was baked with the
stored, hook-moved handles: the car played up to 0.37 off the path, its length up to
8 % long. With Bevel or Extrude the check was skipped and Automatic handles were baked
0.19 off. Now such a path is read from Blender's evaluated geometry (4.3 and later) or
refused with a message that says what to do (4.2; with Bevel/Extrude, whose evaluated
geometry is only the bevelled mesh, on every line).

Truth: Blender's own evaluation. A Follow Path constraint (Fixed Position, offset
factor swept 0..1) on the same curve gives the path Blender plays; the baked object is
read back as Blender plays it (frame_set, matrix_world)."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from mathutils import Vector

import addon
from tests.blender.scene_state import scene_fingerprint
from tests.blender.scenes import drawn_polyline, played_positions, select

F0, F1 = 1, 40
HAS_GEOMETRY = hasattr(bpy.types.Object, "evaluated_geometry")  # Blender 4.3 and later


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = F0, F1
    return scene


def _hooked_road(handles: str, with_handles: bool = True, move: bool = True):
    """Add > Curve > Bezier, Edit Mode: select all, Subdivide (3 points), V > ``handles``;
    select the middle point (``with_handles``: and its handles), Ctrl+H > Hook to New
    Object; Object Mode; move the Empty (``move``). Resolution 128."""
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.2, -0.4, 0.1), rotation=(0.1, 0.0, 0.3))
    road = bpy.context.active_object
    road.name = "Road"
    road.data.resolution_u = 128
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.curve.select_all(action="SELECT")
    bpy.ops.curve.subdivide()
    bpy.ops.curve.handle_type_set(type=handles)
    bpy.ops.curve.select_all(action="DESELECT")
    mid = road.data.splines[0].bezier_points[1]
    mid.select_control_point = True
    mid.select_left_handle = mid.select_right_handle = with_handles
    assert bpy.ops.object.hook_add_newob() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    hook = next(o for o in bpy.data.objects if o.type == "EMPTY")
    if move:
        hook.location += Vector((0.3, 1.2, 0.4))
    bpy.context.view_layer.update()
    return road


def _car():
    bpy.ops.mesh.primitive_cube_add(size=0.3, location=(4.0, -3.0, 0.0))
    return bpy.context.active_object


def _follow_path(road, n: int = 801) -> np.ndarray:
    """(n, 3) world positions of a Follow Path (Fixed Position) object on ``road`` at
    offset factors 0..1; the helper object is removed afterwards."""
    bpy.ops.object.empty_add(location=(0.0, 0.0, 0.0))
    probe = bpy.context.active_object
    con = probe.constraints.new("FOLLOW_PATH")
    con.target, con.use_fixed_location = road, True
    out = []
    for u in np.linspace(0.0, 1.0, n):
        con.offset_factor = float(u)
        bpy.context.view_layer.update()
        out.append(np.array(probe.matrix_world.translation))
    bpy.data.objects.remove(probe)
    bpy.context.view_layer.update()
    return np.array(out)


def _mesh(road) -> np.ndarray:
    return drawn_polyline(road)


def _played(scene, ob) -> np.ndarray:
    return played_positions(scene, ob, range(F0, F1 + 1))


def _project(points: np.ndarray, poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distance of each point (k, 3) to the polyline ``poly`` (m, 3), arc length along
    the polyline at the nearest point)."""
    a, ab = poly[:-1], np.diff(poly, axis=0)
    seg = np.linalg.norm(ab, axis=1)
    t = np.clip(((points[:, None] - a) * ab).sum(-1) / np.maximum(seg**2, 1e-300), 0.0, 1.0)
    dist = np.linalg.norm(a + t[..., None] * ab - points[:, None], axis=-1)
    k = dist.argmin(axis=1)
    rows = np.arange(len(points))
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    return dist[rows, k], arc[k] + t[rows, k] * seg[k]


def _assert_refused(*words):
    before = scene_fingerprint()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.spline_motion.bake_along_curve()
    text = str(err.value)
    assert all(w in text for w in words), text
    assert scene_fingerprint() == before


def _assert_plays_follow_path(scene, road, car):
    """The car plays on Follow Path's path, start to end at constant speed (so the length
    baked is Blender's). Without volume the truth is Blender's evaluated polyline (which
    keeps the corners that Follow Path's samples would cut), checked first to be the path
    Follow Path plays."""
    truth = follow = _follow_path(road)
    if not (road.data.bevel_depth or road.data.extrude):
        truth = _mesh(road)
        size = float(np.linalg.norm(np.diff(truth, axis=0), axis=1).sum())
        assert _project(follow, truth)[0].max() < 1e-5 * size
    length = float(np.linalg.norm(np.diff(truth, axis=0), axis=1).sum())
    off, along = _project(_played(scene, car), truth)
    assert off.max() < 1e-4 * length
    k = np.arange(F1 - F0 + 1)
    assert np.abs(along - k / (F1 - F0) * length).max() < 2e-4 * length


@pytest.mark.parametrize("handles", ["VECTOR", "AUTOMATIC", "ALIGNED"])
@pytest.mark.parametrize("with_handles", [True, False], ids=["point+handles", "point only"])
def test_a_hook_on_recalculated_handles_bakes_on_the_path_blender_plays(scene, handles, with_handles):
    """4.3 and later: on Follow Path's path (before: 0.09 / 0.37 off with Vector
    handles); 4.2: refused, scene unchanged, saying what to do, except where Blender
    recalculates nothing (Aligned handles moved with their point keep their alignment):
    baked there too, on Follow Path's path."""
    road = _hooked_road(handles, with_handles)
    car = _car()
    select([car], road)
    if not HAS_GEOMETRY and not (handles == "ALIGNED" and with_handles):
        _assert_refused("recalculates", "V > Free", "apply the Hook")
        return
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    _assert_plays_follow_path(scene, road, car)


@pytest.mark.parametrize("volume", ["bevel_depth", "extrude"])
@pytest.mark.parametrize("handles", ["VECTOR", "AUTOMATIC"])
def test_a_hook_on_recalculated_handles_with_volume_is_refused(scene, volume, handles):
    """Bevel or Extrude: Blender evaluates the curve to its bevelled mesh only, whose
    recalculated handles Python cannot read: refused on every line (before: baked 0.19
    off Follow Path's path), scene unchanged."""
    road = _hooked_road(handles)
    setattr(road.data, volume, 0.1)
    car = _car()
    select([car], road)
    _assert_refused("recalculates", "Free", "apply the Hook", "Bevel" if HAS_GEOMETRY else "4.2")


def test_free_handles_with_a_hook_and_bevel_bake_on_every_line(scene):
    """The way out: V > Free (the Hook then only moves what it holds); with Bevel Depth
    the path is baked with the Hook applied, on Follow Path's path, on every line."""
    road = _hooked_road("AUTOMATIC")
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.curve.select_all(action="SELECT")
    bpy.ops.curve.handle_type_set(type="FREE_ALIGN")
    bpy.ops.object.mode_set(mode="OBJECT")
    road.data.bevel_depth = 0.1
    car = _car()
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    _assert_plays_follow_path(scene, road, car)


@pytest.mark.parametrize("handles", ["VECTOR", "AUTOMATIC"])
def test_a_hook_not_moved_yet_bakes_on_every_line(scene, handles):
    """A Hook just added (its Empty not moved) moves nothing, so nothing is recalculated:
    baked with the stored handles on every line, 4.2 too, on Follow Path's path."""
    road = _hooked_road(handles, move=False)
    car = _car()
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    _assert_plays_follow_path(scene, road, car)


@pytest.mark.parametrize("handles", ["VECTOR", "AUTOMATIC"])
def test_moving_the_hook_again_re_bakes_on_the_new_path(scene, handles):
    """Update Bakes after the hook's Empty moves again: the bake reads CHANGED, and the
    re-bake plays on Follow Path's new path (before, with Vector handles, it re-baked
    as wrong as the first bake)."""
    from addon.blender import recipes

    road = _hooked_road(handles)
    car = _car()
    select([car], road)
    if not HAS_GEOMETRY:  # 4.2: nothing baked, so nothing to update
        _assert_refused("recalculates", "V > Free")
        assert not car.spline_motion_bakes and not bpy.ops.spline_motion.update_bakes.poll()
        return
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    hook = next(o for o in bpy.data.objects if o.type == "EMPTY")
    hook.location += Vector((-0.5, 0.6, -0.3))
    bpy.context.view_layer.update()
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.CHANGED
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.UP_TO_DATE
    _assert_plays_follow_path(scene, road, car)
