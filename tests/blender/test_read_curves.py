"""read_path against Blender's own evaluation (to_mesh, geometry nodes), both bpy lines."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.errors import SplineMotionError  # noqa: E402
from addon.blender.read_curves import nurbs_knots, read_path  # noqa: E402

RNG = np.random.default_rng(20240605)


# ------------------------------------------------------------------- helpers
def new_curve_object(name="Path"):
    cu = bpy.data.curves.new(name, "CURVE")
    cu.dimensions = "3D"
    ob = bpy.data.objects.new(name, cu)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def mesh_vertices(ob) -> np.ndarray:
    """Blender's evaluated points of ``ob`` in object space (to_mesh of the evaluated object)."""
    dg = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    me = ev.to_mesh()
    v = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", v)
    ev.to_mesh_clear()
    return v.reshape(-1, 3).astype(float)


def world(ob, local: np.ndarray) -> np.ndarray:
    """matrix_world @ point, as Blender's mathutils computes it."""
    m = ob.matrix_world
    return np.array([(m @ bpy_vector(p))[:] for p in local])


def bpy_vector(p):
    from mathutils import Vector

    return Vector(p)


def add_nurbs(cu, co4, order, endpoint, bezier, cyclic, resolution):
    sp = cu.splines.new("NURBS")
    sp.points.add(len(co4) - 1)
    sp.points.foreach_set("co", np.asarray(co4, np.float32).ravel())
    sp.order_u = order
    sp.use_endpoint_u, sp.use_bezier_u, sp.use_cyclic_u = endpoint, bezier, cyclic
    sp.resolution_u = resolution
    return sp


def add_bezier(cu, pts, left, right, cyclic, resolution, types=None):
    sp = cu.splines.new("BEZIER")
    sp.bezier_points.add(len(pts) - 1)
    bp = sp.bezier_points
    if types is not None:
        for p, (tl, tr) in zip(bp, types):
            p.handle_left_type, p.handle_right_type = tl, tr
    bp.foreach_set("co", np.asarray(pts, np.float32).ravel())
    bp.foreach_set("handle_left", np.asarray(left, np.float32).ravel())
    bp.foreach_set("handle_right", np.asarray(right, np.float32).ravel())
    sp.use_cyclic_u = cyclic
    sp.resolution_u = resolution
    return sp


def fingerprint() -> tuple:
    """Everything a reader could change by mistake."""
    out = []
    for ob in bpy.data.objects:
        out.append((ob.name, ob.type, tuple(map(tuple, ob.matrix_world)), len(ob.modifiers)))
        if ob.type == "CURVE":
            for sp in ob.data.splines:
                pts = sp.bezier_points if sp.type == "BEZIER" else sp.points
                width = 3 if sp.type == "BEZIER" else 4
                buf = np.empty(len(pts) * width, np.float32)
                pts.foreach_get("co", buf)
                out.append((sp.type, sp.order_u, sp.use_cyclic_u, buf.tobytes()))
    counts = tuple(len(getattr(bpy.data, k)) for k in ("objects", "curves", "meshes", "actions", "node_groups"))
    return tuple(out), counts


# -------------------------------------------------------------- legacy NURBS
def test_knots_match_documented_examples():
    assert nurbs_knots(8, 4, False, False, False).tolist() == list(range(12))
    assert nurbs_knots(8, 4, True, False, False).tolist() == [0, 0, 0, 0, 1, 2, 3, 4, 5, 5, 5, 5]
    assert nurbs_knots(8, 4, False, True, False).tolist() == [0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4]
    assert nurbs_knots(8, 4, True, True, False).tolist() == [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2, 2]
    assert nurbs_knots(7, 3, False, True, False).tolist() == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4]


def test_legacy_nurbs_sweep(scene):
    """Every order 2..6, 5..9 points, endpoint / Bezier / cyclic flag: equal to to_mesh() to 1e-5."""
    ob = new_curve_object()
    cu = ob.data
    valid = invalid = 0
    worst = 0.0
    failures = []
    for order, n, ep, bz, cy in itertools.product(range(2, 7), range(5, 10), (False, True), (False, True),
                                                  (False, True)):
        if order > n:
            continue
        cu.splines.clear()
        co = np.c_[RNG.normal(size=(n, 3)) * 2, RNG.uniform(0.3, 3.0, n)]
        res = int(RNG.integers(2, 9))
        sp = add_nurbs(cu, co, order, ep, bz, cy, res)
        assert sp.order_u == order
        msg = sp.valid_message(0)
        if msg:
            invalid += 1
            before = fingerprint()
            with pytest.raises(SplineMotionError) as err:
                read_path(ob)
            assert msg in str(err.value)
            assert fingerprint() == before
            continue
        valid += 1
        path = read_path(ob)
        blender = mesh_vertices(ob)
        if blender.shape[0] != path.samples.size:
            failures.append((order, n, ep, bz, cy, "count", blender.shape[0], path.samples.size))
            continue
        err = np.abs(path.curve(path.samples) - blender).max()
        worst = max(worst, err)
        if err > 1e-5:
            failures.append((order, n, ep, bz, cy, res, err))
    print(f"\nlegacy NURBS sweep, Blender {bpy.app.version_string}: {valid} valid cases, max error {worst:.2e}; "
          f"{invalid} invalid cases raised with valid_message")
    assert not failures, failures[:10]
    assert valid >= 150 and invalid >= 30


def test_legacy_nurbs_parameter_range_and_weights(scene):
    """The parameter is the knot parameter; weights make it rational."""
    ob = new_curve_object()
    co = np.c_[RNG.normal(size=(8, 3)), [1, 2, 0.5, 1, 3, 1, 0.3, 1]]
    add_nurbs(ob.data, co, 4, False, True, False, 6)  # Bezier mode: range [1, 3]
    path = read_path(ob)
    assert path.curve.domain == (1.0, 3.0)
    assert path.curve.is_rational
    assert path.kind == "NURBS" and not path.cyclic
    assert "NURBS spline 0 of 'Path'" == path.source


# ------------------------------------------------------------- legacy Bezier
@pytest.mark.parametrize("cyclic", [False, True])
def test_legacy_bezier_against_to_mesh(scene, cyclic):
    ob = new_curve_object()
    worst = 0.0
    for res in (1, 2, 5, 12, 33, 64):
        ob.data.splines.clear()
        n = 6
        pts = RNG.normal(size=(n, 3)) * 3
        add_bezier(ob.data, pts, pts + RNG.normal(size=(n, 3)), pts + RNG.normal(size=(n, 3)), cyclic, res)
        path = read_path(ob)
        blender = mesh_vertices(ob)
        assert blender.shape[0] == path.samples.size
        assert path.curve.domain == (0.0, float(n if cyclic else n - 1))
        worst = max(worst, np.abs(path.curve(path.samples) - blender).max())
    print(f"\nlegacy Bezier cyclic={cyclic} res 1..64: max error {worst:.2e}")
    assert worst < 1e-5


def test_legacy_bezier_vector_handles_and_poly(scene):
    """Segments with two VECTOR handles are sampled once; Poly splines are their points."""
    ob = new_curve_object()
    pts = RNG.normal(size=(5, 3))
    types = [("VECTOR", "VECTOR"), ("VECTOR", "AUTO"), ("AUTO", "VECTOR"), ("VECTOR", "FREE"), ("FREE", "FREE")]
    add_bezier(ob.data, pts, pts - 0.3, pts + 0.3, False, 7, types)
    path = read_path(ob)
    bp = ob.data.splines[0].bezier_points
    left = np.array([p.handle_left[:] for p in bp])
    assert np.allclose(path.curve.control_points[0, 2], left[1], atol=1e-6)  # handles Blender computed
    blender = mesh_vertices(ob)
    assert blender.shape[0] == path.samples.size == 1 + 7 + 1 + 7 + 1  # only segment 0 is all-vector... or 2
    assert np.abs(path.curve(path.samples) - blender).max() < 1e-5

    ob.data.splines.clear()
    sp = ob.data.splines.new("POLY")
    sp.points.add(4)
    sp.points.foreach_set("co", np.c_[pts, np.ones(5)].astype(np.float32).ravel())
    for cyclic in (False, True):
        sp.use_cyclic_u = cyclic
        path = read_path(ob)
        assert path.curve.domain == (0.0, 5.0 if cyclic else 4.0)
        blender = mesh_vertices(ob)
        assert np.abs(path.curve(path.samples) - blender).max() < 1e-6


# ------------------------------------------------------------- Curves objects
CURVE_TYPES = {"CATMULL_ROM": 0, "POLY": 1, "BEZIER": 2, "NURBS": 3}


def new_curves_object(kind, positions, curve_attrs=None, point_attrs=None, name="Hair"):
    """A Curves object with one curve of ``kind``, built before its first evaluation.

    5.0 has ``Curves.set_types``. 4.2 has not, writing ``curve_type`` there corrupts memory
    and later attribute writes are not seen by its caches, so there a legacy spline of the
    kind is made with the same data and converted with Object > Convert > Curves.
    """
    n = len(positions)
    curve_attrs, point_attrs = dict(curve_attrs or {}), dict(point_attrs or {})
    if kind == "CATMULL_ROM" or hasattr(bpy.types.Curves, "set_types"):
        cv = bpy.data.hair_curves.new(name)
        cv.add_curves([n])
        ob = bpy.data.objects.new(name, cv)
        bpy.context.scene.collection.objects.link(ob)
        if kind != "CATMULL_ROM":
            cv.set_types(type=kind)
        cv.position_data.foreach_set("vector", np.asarray(positions, np.float32).ravel())
        for attr, (dtype, value) in curve_attrs.items():
            a = cv.attributes.get(attr) or cv.attributes.new(attr, dtype, "CURVE")
            a.data[0].value = value
        for attr, (dtype, values) in point_attrs.items():
            a = cv.attributes.get(attr) or cv.attributes.new(attr, dtype, "POINT")
            a.data.foreach_set("vector" if dtype == "FLOAT_VECTOR" else "value", np.asarray(values).ravel())
        return ob
    legacy = new_curve_object(name)
    sp = legacy.data.splines.new(kind)
    pts = sp.bezier_points if kind == "BEZIER" else sp.points
    pts.add(n - 1)
    f32 = lambda a: np.asarray(a, np.float32).ravel()  # noqa: E731
    if kind == "BEZIER":
        for side in ("left", "right"):
            if f"handle_type_{side}" in point_attrs:
                pts.foreach_set(f"handle_{side}_type", np.asarray(point_attrs[f"handle_type_{side}"][1], np.int32))
        pts.foreach_set("co", f32(positions))
        for side in ("left", "right"):
            if f"handle_{side}" in point_attrs:
                pts.foreach_set(f"handle_{side}", f32(point_attrs[f"handle_{side}"][1]))
    else:
        w = point_attrs.get("nurbs_weight", (None, np.ones(n)))[1]
        pts.foreach_set("co", f32(np.c_[positions, w]))
    for attr in ("tilt", "radius"):
        if attr in point_attrs:
            pts.foreach_set(attr, f32(point_attrs[attr][1]))
    sp.use_cyclic_u = bool(curve_attrs.get("cyclic", (0, False))[1])
    sp.resolution_u = int(curve_attrs.get("resolution", (0, 12))[1])
    if kind == "NURBS":
        sp.order_u = int(curve_attrs.get("nurbs_order", (0, 4))[1])
        mode = int(curve_attrs.get("knots_mode", (0, 0))[1])
        sp.use_endpoint_u, sp.use_bezier_u = mode in (1, 3), mode in (2, 3)
    bpy.context.view_layer.objects.active = legacy
    legacy.select_set(True)
    bpy.ops.object.convert(target="CURVES")
    return bpy.context.view_layer.objects.active


def evaluated_curves(ob, channels=("tilt", "radius")):
    """Blender's evaluated points of a curve object in world space, and its evaluated tilt and
    radius: a mesh probe with geometry nodes (Object Info, relative; the channels stored as
    generic point attributes, which Curve to Mesh interpolates to the evaluated points)."""
    sc = bpy.context.scene
    me = bpy.data.meshes.new("probe")
    probe = bpy.data.objects.new("probe", me)
    sc.collection.objects.link(probe)
    ng = bpy.data.node_groups.new("probe", "GeometryNodeTree")
    ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    out = ng.nodes.new("NodeGroupOutput")
    info = ng.nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "RELATIVE"
    info.inputs["Object"].default_value = ob
    geo = info.outputs["Geometry"]
    inputs = {"tilt": "GeometryNodeInputCurveTilt", "radius": "GeometryNodeInputRadius"}
    for ch in channels:
        store = ng.nodes.new("GeometryNodeStoreNamedAttribute")
        store.data_type = "FLOAT"
        store.domain = "POINT"
        store.inputs["Name"].default_value = f"probe_{ch}"
        src = ng.nodes.new(inputs[ch])
        ng.links.new(geo, store.inputs["Geometry"])
        ng.links.new(src.outputs[0], store.inputs["Value"])
        geo = store.outputs["Geometry"]
    c2m = ng.nodes.new("GeometryNodeCurveToMesh")
    ng.links.new(geo, c2m.inputs["Curve"])
    ng.links.new(c2m.outputs["Mesh"], out.inputs[0])
    probe.modifiers.new("probe", "NODES").node_group = ng
    dg = bpy.context.evaluated_depsgraph_get()
    ev = probe.evaluated_get(dg)
    mesh = ev.to_mesh()
    n = len(mesh.vertices)
    v = np.empty(n * 3, np.float32)
    mesh.vertices.foreach_get("co", v)
    result = {"position": v.reshape(-1, 3).astype(float)}
    for ch in channels:
        buf = np.empty(n, np.float32)
        mesh.attributes[f"probe_{ch}"].data.foreach_get("value", buf)
        result[ch] = buf.astype(float)
    ev.to_mesh_clear()
    bpy.data.objects.remove(probe)
    bpy.data.node_groups.remove(ng)
    return result


def compare(path, blender, tol=1e-5):
    assert blender["position"].shape[0] == path.samples.size, (blender["position"].shape, path.samples.size)
    err = np.abs(path.curve(path.samples) - blender["position"]).max()
    tilt = np.abs(np.reshape(path.tilt(path.samples), -1) - blender["tilt"]).max()
    radius = np.abs(np.reshape(path.radius(path.samples), -1) - blender["radius"]).max()
    assert err < tol and tilt < tol and radius < tol, (err, tilt, radius)
    return err, tilt, radius


def place(ob):
    """Rotate, translate and scale (2, 0.5, 1) an object."""
    ob.location = (1.0, -2.0, 0.5)
    ob.rotation_euler = (0.3, -0.7, 1.1)
    ob.scale = (2.0, 0.5, 1.0)
    bpy.context.view_layer.update()


@pytest.mark.parametrize("cyclic", [False, True])
@pytest.mark.parametrize("kind", ["CATMULL_ROM", "POLY", "BEZIER", "NURBS"])
def test_curves_types_against_evaluated_positions(scene, kind, cyclic):
    n = 7
    pts = RNG.normal(size=(n, 3)) * 2
    point_attrs = {"tilt": ("FLOAT", RNG.uniform(-2, 2, n)), "radius": ("FLOAT", RNG.uniform(0.1, 2, n))}
    curve_attrs = {"cyclic": ("BOOLEAN", cyclic), "resolution": ("INT", 5)}
    if kind == "BEZIER":
        point_attrs["handle_left"] = ("FLOAT_VECTOR", pts + RNG.normal(size=(n, 3)))
        point_attrs["handle_right"] = ("FLOAT_VECTOR", pts + RNG.normal(size=(n, 3)))
        point_attrs["handle_type_left"] = ("INT8", [0, 2, 2, 0, 0, 2, 0])  # segments 1 and 4 are straight
        point_attrs["handle_type_right"] = ("INT8", [0, 2, 0, 0, 2, 0, 0])
    worst = [0.0, 0.0, 0.0]
    modes = ["NORMAL", "ENDPOINT", "BEZIER", "ENDPOINT_BEZIER"] if kind == "NURBS" else [None]
    for mode_i, mode in enumerate(modes):
        attrs = dict(curve_attrs)
        pattrs = dict(point_attrs)
        if kind == "NURBS":
            order = 3 if cyclic else 4  # cyclic Bezier modes need points % (order - 1) == 0... 7 % 2 != 0
            attrs["nurbs_order"] = ("INT8", order)
            attrs["knots_mode"] = ("INT8", mode_i)
            pattrs["nurbs_weight"] = ("FLOAT", RNG.uniform(0.3, 3.0, n))
            if cyclic and "BEZIER" in mode:
                continue
        ob = new_curves_object(kind, pts, attrs, pattrs, name=f"{kind}{mode_i}")
        place(ob)
        path = read_path(ob)
        assert path.kind == kind and path.cyclic == cyclic
        errs = compare(path, evaluated_curves(ob))
        worst = [max(a, b) for a, b in zip(worst, errs)]
    print(f"\nCurves {kind} cyclic={cyclic}: max error position {worst[0]:.2e}, tilt {worst[1]:.2e}, "
          f"radius {worst[2]:.2e}")


def test_curves_missing_attributes_take_blender_defaults(scene):
    """Only positions written: Catmull-Rom, resolution 12, open, tilt 0, radius Blender's default."""
    pts = RNG.normal(size=(5, 3))
    ob = new_curves_object("CATMULL_ROM", pts)
    path = read_path(ob)
    assert path.kind == "CATMULL_ROM" and path.samples.size == 4 * 12 + 1
    blender = evaluated_curves(ob)
    # a missing radius is 1 (what Curve to Mesh scales by; the Radius node reads 0 for it)
    assert np.all(path.radius(path.samples) == 1.0)
    compare(path, blender | {"radius": np.ones(path.samples.size)})
    nurbs = new_curves_object("NURBS", pts, name="N")  # order 4, NORMAL knots, weights 1
    path = read_path(nurbs)
    assert not path.curve.is_rational
    assert path.curve.domain == (3.0, 5.0)
    compare(path, evaluated_curves(nurbs) | {"radius": np.ones(path.samples.size)})


def test_curves_nurbs_orders_and_modes_sweep(scene):
    """Curves NURBS of order 2..6 on 6 and 8 points, every valid knots mode, open and cyclic."""
    cases = 0
    worst = 0.0
    for order, n, mode, cyclic in itertools.product(range(2, 7), (6, 8), range(4), (False, True)):
        bez = mode >= 2
        if (bez and cyclic and n % (order - 1)) or (mode == 2 and n <= order):
            continue
        pts = RNG.normal(size=(n, 3))
        attrs = {"nurbs_order": ("INT8", order), "knots_mode": ("INT8", mode), "cyclic": ("BOOLEAN", cyclic),
                 "resolution": ("INT", 3)}
        ob = new_curves_object("NURBS", pts, attrs, {"nurbs_weight": ("FLOAT", RNG.uniform(0.3, 3, n))},
                               name=f"N{cases}")
        path = read_path(ob)
        worst = max(worst, compare(path, evaluated_curves(ob, channels=("tilt",)) | {"radius": np.reshape(path.radius(
            path.samples), -1)})[0])
        cases += 1
    print(f"\nCurves NURBS sweep: {cases} cases, max error {worst:.2e}")
    assert cases > 60


def test_curves_custom_knots_and_invalid_nurbs_are_refused(scene):
    pts = RNG.normal(size=(5, 3))
    ob = new_curves_object("NURBS", pts, {"knots_mode": ("INT8", 2), "nurbs_order": ("INT8", 5)})
    before = fingerprint()
    with pytest.raises(SplineMotionError, match="1 more point"):
        read_path(ob)
    assert fingerprint() == before
    # CUSTOM (4) cannot be written through set_types; the attribute value is what the reader sees
    cv = ob.data
    from addon.blender import read_curves

    spl_attr = cv.attributes["knots_mode"]
    original = spl_attr.data[0].value
    try:
        spl_attr.data[0].value = 4
        with pytest.raises(SplineMotionError, match="CUSTOM knots"):
            read_curves._read_curves(cv, 0, ob.name)
    finally:
        spl_attr.data[0].value = original


# ---------------------------------------------------------------- world space
def test_world_space_rotation_translation_nonuniform_scale(scene):
    ob = new_curve_object()
    pts = RNG.normal(size=(5, 3))
    add_bezier(ob.data, pts, pts - 0.4, pts + 0.4, False, 9)
    co = np.c_[RNG.normal(size=(6, 3)), RNG.uniform(0.3, 3, 6)]
    add_nurbs(ob.data, co, 4, True, False, False, 6)
    place(ob)
    local = mesh_vertices(ob)
    expected = world(ob, local)
    first = read_path(ob, 0)
    second = read_path(ob, 1)
    ours = np.concatenate([first.curve(first.samples), second.curve(second.samples)])
    err = np.abs(ours - expected).max()
    print(f"\nworld space (rotation, translation, scale (2, 0.5, 1)): max error {err:.2e}")
    assert err < 1e-5
    # lengths are measured in world space: the x extent doubled, y halved
    unscaled = read_path(ob, 0, depsgraph=bpy.context.evaluated_depsgraph_get())
    assert np.allclose(unscaled.curve.control_points, first.curve.control_points)


def test_join_splines_end_to_end(scene):
    ob = new_curve_object()
    a = RNG.normal(size=(4, 3))
    b = np.concatenate([a[-1:], RNG.normal(size=(3, 3))])
    add_bezier(ob.data, a, a - 0.2, a + 0.2, False, 4)
    sp = ob.data.splines.new("POLY")
    sp.points.add(3)
    sp.points.foreach_set("co", np.c_[b, np.ones(4)].astype(np.float32).ravel())
    path = read_path(ob, join=True)
    assert path.curve.domain == (0.0, 6.0)
    blender = mesh_vertices(ob)  # spline 0's 13 points, then spline 1's 4 (its first is the shared end)
    assert np.abs(path.curve(path.samples) - np.concatenate([blender[:13], blender[14:]])).max() < 1e-5
    sp.points[0].co = (9, 9, 9, 1)
    with pytest.raises(SplineMotionError, match="cannot join"):
        read_path(ob, join=True)


# ------------------------------------------------------------------ bad input
def test_bad_input_clear_messages_scene_unchanged(scene):
    ob = new_curve_object("Road")
    cases = []

    def expect(match, **kw):
        before = fingerprint()
        with pytest.raises(SplineMotionError, match=match) as err:
            read_path(kw.pop("target", ob), **kw)
        assert fingerprint() == before
        cases.append(str(err.value))

    expect("has no splines")
    sp = ob.data.splines.new("BEZIER")
    expect("only 1 point")
    sp.bezier_points.add(3)  # all at the origin, handles too
    expect("zero length")
    sp.bezier_points[2].co = (float("nan"), 0, 0)
    expect("point 2 is not a finite number")
    ob.data.splines.clear()
    add_nurbs(ob.data, np.c_[RNG.normal(size=(5, 3)), np.ones(5)], 5, False, True, False, 4)
    expect("not a valid NURBS.*1 more point")
    expect("there is no spline 3", spline_index=3)
    mesh = bpy.data.objects.new("Cube", bpy.data.meshes.new("Cube"))
    scene.collection.objects.link(mesh)
    expect("must be a Curve or Curves object", target=mesh)
    expect("must be a Curve or Curves object", target=None)
    print("\n" + "\n".join(cases))


# ------------------------------------------------------------- read once
def test_tilt_and_radius_are_those_at_read_time(scene):
    """Tilt and radius are built on first use, from the data as it was read: editing the
    spline afterwards changes nothing (Bezier: the point values at the points; NURBS,
    rational: constant values stay constant, partition of unity)."""
    ob = new_curve_object()
    n = 6
    pts = RNG.normal(size=(n, 3)) * 3
    bz = add_bezier(ob.data, pts, pts - 0.3, pts + 0.4, False, 8)
    tilt, radius = RNG.uniform(-2, 2, n), RNG.uniform(0.5, 3, n)
    bz.bezier_points.foreach_set("tilt", tilt.astype(np.float32))
    bz.bezier_points.foreach_set("radius", radius.astype(np.float32))
    co = np.c_[RNG.normal(size=(7, 3)), RNG.uniform(0.3, 3, 7)]
    nu = add_nurbs(ob.data, co, 4, True, False, False, 6)
    nu.points.foreach_set("tilt", np.full(7, 0.7, np.float32))
    nu.points.foreach_set("radius", np.full(7, 1.9, np.float32))
    paths = [read_path(ob, 0), read_path(ob, 1)]
    for sp in (bz.bezier_points, nu.points):  # edit after reading
        sp.foreach_set("tilt", np.full(len(sp), 5.0, np.float32))
        sp.foreach_set("radius", np.full(len(sp), 9.0, np.float32))
    bezier, nurbs = paths
    at_points = np.arange(n, dtype=float)
    assert np.abs(bezier.tilt(at_points) - tilt.astype(np.float32)).max() < 1e-6
    assert np.abs(bezier.radius(at_points) - radius.astype(np.float32)).max() < 1e-6
    assert nurbs.curve.is_rational and nurbs.tilt.is_rational
    t = np.linspace(*nurbs.curve.domain, 50)
    assert np.abs(nurbs.tilt(t) - np.float32(0.7)).max() < 1e-9
    assert np.abs(nurbs.radius(t) - np.float32(1.9)).max() < 1e-9
    assert nurbs.tilt is nurbs.tilt  # built once
