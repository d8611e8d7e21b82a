"""Legacy Bezier paths whose points a Hook moves while their handles are not Free.

After a Hook modifier moves a legacy Curve's points, Blender recalculates the Automatic,
Vector and Aligned handles from the moved points (of the hooked points and of their
neighbours): the path Follow Path follows is not the stored points with the Hook applied
(``read_curves.read_path`` refuses it). From Blender 4.3, ``Object.evaluated_geometry()``
gives those moved points and recalculated handles (a Curves geometry, in the curve
object's space): the path is read exactly from them, and checked against the evaluated
polyline. Blender 4.2 has no such access, and a curve with Bevel or Extrude evaluates to its
bevelled mesh only: such paths are refused, saying why and what to do.
"""

from __future__ import annotations

import bpy
import numpy as np

from . import read_curves as rc
from .errors import SplineMotionError

POINT_TOL = 1e-4  # relative to the spline's size: our points against Blender's evaluated polyline


def _applies(ob, spline_index: int, join: bool) -> bool:
    """A legacy Curve whose enabled modifiers are plain Hooks (no falloff, no vertex
    group), read one spline at a time, that spline Bezier with a handle other than Free."""
    mods = [m for m in ob.modifiers if m.show_viewport]
    if ob.type != "CURVE" or join or not mods or any(
            m.type != "HOOK" or m.object is None or m.vertex_group
            or (m.falloff_type != "NONE" and m.falloff_radius > 0) for m in mods):
        return False
    splines = ob.data.splines
    if not -len(splines) <= spline_index < len(splines):
        return False
    sp = splines[spline_index % len(splines)]
    return sp.type == "BEZIER" and any(
        bp.handle_left_type != "FREE" or bp.handle_right_type != "FREE" for bp in sp.bezier_points)


def _refusal(ob) -> SplineMotionError:
    return SplineMotionError(
        f"a Hook moves points of the path '{ob.name}', and Blender then recalculates its Automatic, Vector and "
        "Aligned handles from the moved points; Blender 4.2 does not let Python read those recalculated handles, "
        "so the path cannot be read exactly: set the handles of the path to Free (Edit Mode: select all, V > "
        "Free; they then stay where they are and move only with the Hook), or apply the Hook modifiers, and bake "
        "again (Blender 4.3 and later read such paths)")


def _mesh_refusal(ob, what: str, fix: str) -> SplineMotionError:
    return SplineMotionError(
        f"a Hook moves points of the path '{ob.name}', and Blender then recalculates its Automatic, Vector and "
        f"Aligned handles from the moved points; {what}, Blender gives Python only the mesh made from the curve, "
        f"not those handles, so the path cannot be read exactly: {fix}, or set the path's handles to Free, or "
        "apply the Hook modifiers, and bake again")


def _volume_refusal(ob) -> SplineMotionError:
    return _mesh_refusal(ob, "with Bevel Depth, Extrude or a Bevel Object",
                         "set Bevel Depth and Extrude to 0 and clear the Bevel Object while you bake (Object Data > "
                         "Geometry)")


def _filled(data) -> bool:
    """A 2D curve whose Fill Mode makes a face (Blender evaluates it to a mesh only)."""
    return getattr(data, "dimensions", "3D") == "2D" and getattr(data, "fill_mode", "NONE") != "NONE"


def _geometry_refusal(ob) -> SplineMotionError:
    """Blender 4.3+ evaluated the path to something other than its splines one to one."""
    data = ob.data
    if _filled(data):
        return _mesh_refusal(ob, f"on a 2D curve with Fill Mode {data.fill_mode.title()}",
                             "set Fill Mode to None while you bake (Object Data > Shape)")
    return SplineMotionError(
        f"a Hook moves points of the path '{ob.name}', and Blender then recalculates its Automatic, Vector and "
        "Aligned handles from the moved points; Blender's evaluated geometry of this path does not hold its "
        "splines one for one, so the path cannot be read exactly: set the handles of the path to Free (Edit Mode: "
        "select all, V > Free), or apply the Hook modifiers, and bake again")


def read_hooked_path(ob, spline_index: int = 0, join: bool = False, depsgraph=None):
    """``read_curves.read_path(ob, spline_index, join)``, and where it refuses a hooked
    Bezier spline with handles other than Free (see the module docstring), the path read
    from Blender's evaluated geometry (or, without it, a refusal that says what to do)."""
    try:
        return rc.read_path(ob, spline_index=spline_index, join=join, depsgraph=depsgraph)
    except SplineMotionError:
        if not _applies(ob, spline_index, join):
            raise
    dg = depsgraph or bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    if not hasattr(ev, "evaluated_geometry"):
        raise _refusal(ob) from None
    geometry = ev.evaluated_geometry()  # keep it: its Curves live as long as it does
    geo = geometry.curves
    count = len(ob.data.splines)
    if geo is None and rc._has_volume(ob.data):
        raise _volume_refusal(ob) from None
    if geo is None or len(geo.curves) != count:
        raise _geometry_refusal(ob) from None
    matrix = np.array(ev.matrix_world, dtype=float)
    index = spline_index % count
    parts, counts = None, []
    for i in range(count):
        spl = _evaluated_spline(ob, geo, i)
        counts.append(rc._samples(spl).size)
        if i == index:
            sp = ob.data.splines[i]
            rc._to_world(spl, matrix)
            curve, tilt, radius = rc._build(spl, rc._enum_idx(sp, "tilt_interpolation"),
                                            rc._enum_idx(sp, "radius_interpolation"))
            parts = (spl, curve, tilt, radius, rc._samples(spl))
    spl, curve, tilt, radius, samples = parts
    _check_polyline(ev, ob, spl, curve, samples, counts, index, matrix)
    return rc.Path(curve, tilt, radius, spl.cyclic, spl.source, spl.kind, samples)


def _evaluated_spline(ob, geo, i: int):
    """Spline ``i`` as ``read_curves`` reads it from the stored data, with the points and
    handles of the evaluated geometry (hooked points moved, handles recalculated)."""
    spl = rc._read_legacy(ob.data.splines[i], i, ob.name)
    if spl.kind != "BEZIER":
        return spl
    first, n = int(geo.curves[i].first_point_index), int(geo.curves[i].points_length)
    if n != len(spl.points):
        raise _geometry_refusal(ob)
    arrays = {}
    for name in ("position", "handle_left", "handle_right"):
        attr = geo.attributes.get(name)
        if attr is None:
            raise _geometry_refusal(ob)
        buf = np.empty(3 * len(geo.points), np.float32)
        attr.data.foreach_get("vector", buf)
        arrays[name] = buf.reshape(-1, 3)[first:first + n].astype(float)
    spl.points, spl.left, spl.right = arrays["position"], arrays["handle_left"], arrays["handle_right"]
    return spl


def _check_polyline(ev, ob, spl, curve, samples, counts, index, matrix) -> None:
    """Refuse unless Blender's evaluated polyline (the mesh of a curve without bevel or
    extrusion) lies on the path as read, at the parameters Blender samples."""
    data = ob.data
    if data.bevel_depth or data.extrude or data.bevel_object is not None:
        return  # the mesh is the bevelled surface: the evaluated geometry is then the only reading
    try:
        mesh = ev.to_mesh()
        try:
            verts = rc._get(mesh.vertices, "co", len(mesh.vertices), 3).astype(float)
        finally:
            ev.to_mesh_clear()
    except RuntimeError:
        raise _geometry_refusal(ob) from None
    verts = verts @ matrix[:3, :3].T + matrix[:3, 3]
    start = int(np.sum(counts[:index]))
    ours = curve(samples)
    size = max(float(np.ptp(ours, axis=0).max()), 1e-9)
    mine = verts[start:start + counts[index]]
    if verts.shape[0] != sum(counts) or max(float(np.abs(ours - mine).max()),
                                            rc.vector_segment_gap(spl, curve, samples, mine)) > POINT_TOL * size:
        raise SplineMotionError(
            f"the hooked path '{ob.name}' as Blender evaluates it does not match its evaluated control points "
            "and handles; apply the Hook modifiers (or set the path's handles to Free) and bake again")
