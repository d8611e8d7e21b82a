"""Reading from Blender: 10,000-point splines, and eased F-curves read for a retime.

Splines: ``read_path`` against a Python loop over points (both build the same core
curves) and against the floor, the least work the read needs: the ``foreach_get`` of
the point data (Bezier), plus core's Bezier extraction of the same NURBS (NURBS);
the core construction of the curve from arrays is shown beside it, and for Bezier the
least segment work (``foreach_get``, the world matrix, the (m, 4, 3) control points
filled once) and read_path's stages on their own. F-curves: a SINE
eased F-curve's values and slopes at 10,000 frames, vectorized, against the same keys
with Bezier interpolation (the floor: the vectorized Bezier path) and against
``fcurve.evaluate`` per sample (what was done before); then Retime Motion (F-Curves
path) on SINE keys against the same keys with Bezier interpolation. Every time is the
best of several interleaved runs in this process. Needs the bpy module.
"""

from __future__ import annotations

import numpy as np

from . import timing
from .timing import Row, best_time

N = 10_000
SECTION = "read 10k-point splines"


def _scene():
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    rng = np.random.default_rng(5)
    pts = np.cumsum(rng.normal(size=(N, 3)), axis=0)
    objects = {}
    for kind in ("BEZIER", "NURBS"):
        cu = bpy.data.curves.new(kind, "CURVE")
        cu.dimensions = "3D"
        sp = cu.splines.new(kind)
        if kind == "BEZIER":
            sp.bezier_points.add(N - 1)
            bp = sp.bezier_points
            bp.foreach_set("co", pts.astype(np.float32).ravel())
            bp.foreach_set("handle_left", (pts - 0.3).astype(np.float32).ravel())
            bp.foreach_set("handle_right", (pts + 0.3).astype(np.float32).ravel())
        else:
            sp.points.add(N - 1)
            sp.points.foreach_set("co", np.c_[pts, rng.uniform(0.5, 2, N)].astype(np.float32).ravel())
            sp.order_u = 4
            sp.use_endpoint_u = True
        ob = bpy.data.objects.new(kind, cu)
        bpy.context.scene.collection.objects.link(ob)
        objects[kind] = ob
    return objects


def _loop_read(ob):
    """Baseline: the same reading with a Python loop over points (attribute access)."""
    from addon.blender import read_curves as rc

    sp = ob.data.splines[0]
    if sp.type == "BEZIER":
        bp = sp.bezier_points
        spl = rc._Spline(
            "BEZIER",
            np.array([p.co[:] for p in bp]),
            sp.use_cyclic_u,
            sp.resolution_u,
            "loop",
            left=np.array([p.handle_left[:] for p in bp]),
            right=np.array([p.handle_right[:] for p in bp]),
            tilt=np.array([p.tilt for p in bp]),
            radius=np.array([p.radius for p in bp]),
        )
    else:
        co = np.array([p.co[:] for p in sp.points])
        spl = rc._Spline("NURBS", co[:, :3], sp.use_cyclic_u, sp.resolution_u, "loop",
                         weights=co[:, 3], order=sp.order_u,
                         tilt=np.array([p.tilt for p in sp.points]),
                         radius=np.array([p.radius for p in sp.points]))
        spl.knots = rc.nurbs_knots(co.shape[0], sp.order_u, sp.use_endpoint_u, sp.use_bezier_u, sp.use_cyclic_u)
    curve, tilt, radius = rc._build(spl)
    return curve.transformed(np.array(ob.matrix_world))


def _arrays_loop(ob):
    sp = ob.data.splines[0]
    pts = sp.bezier_points if sp.type == "BEZIER" else sp.points
    out = [np.array([p.co[:] for p in pts]), np.array([p.tilt for p in pts]), np.array([p.radius for p in pts])]
    if sp.type == "BEZIER":
        out += [np.array([p.handle_left[:] for p in pts]), np.array([p.handle_right[:] for p in pts])]
    return out


def _arrays_foreach(ob):
    from addon.blender.read_curves import _get

    sp = ob.data.splines[0]
    pts = sp.bezier_points if sp.type == "BEZIER" else sp.points
    n = len(pts)
    out = [_get(pts, "co", n, 3 if sp.type == "BEZIER" else 4), _get(pts, "tilt", n), _get(pts, "radius", n)]
    if sp.type == "BEZIER":
        out += [_get(pts, "handle_left", n, 3), _get(pts, "handle_right", n, 3)]
    return out


RUNS = 25  # rounds: a 10k read takes a few ms, and on a loaded machine 7 rounds left 2x of noise
_HAS_FLOOR = "floor" in getattr(Row, "__dataclass_fields__", {})


def _best(fns: dict, runs: int = RUNS) -> dict:
    """Best wall time of each function over ``runs`` interleaved rounds (load changes
    from moment to moment on a shared machine: each round times every case)."""
    best_of = getattr(timing, "best_of", None)
    if best_of is not None:
        return best_of(fns, runs=runs)
    out = dict.fromkeys(fns, float("inf"))
    for _ in range(runs):
        for name, fn in fns.items():
            out[name] = min(out[name], best_time(fn, 1))
    return out


def _row(section, name, seconds, baseline=None, floor=None, runs=RUNS, **extra) -> Row:
    """A row with its baseline ((name, seconds) of a row in the same section) and its floor
    (a row's name): both where the table knows floors, else the floor is the ratio column."""
    if _HAS_FLOOR:
        return Row(section, name, seconds, baseline[0] if baseline else None, extra=extra, floor=floor, runs=runs)
    if floor and baseline:  # one ratio column: the floor's; the baseline's ratio as a figure
        extra = {f"x {baseline[0]}": seconds / baseline[1], **extra}
    return Row(section, name, seconds, floor or (baseline[0] if baseline else None), extra={"runs": runs, **extra})


def _nurbs_floor(ob):
    """The least work of a NURBS read: foreach_get of its points, core's Bezier extraction of them."""
    from addon.blender.read_curves import _get, nurbs_knots
    from addon.core.bspline_basis import bezier_extraction

    sp = ob.data.splines[0]
    n = len(sp.points)
    co = _get(sp.points, "co", n, 4).astype(float)
    knots = nurbs_knots(n, sp.order_u, sp.use_endpoint_u, sp.use_bezier_u, sp.use_cyclic_u)
    return bezier_extraction(knots, sp.order_u - 1, np.c_[co[:, :3] * co[:, 3:], co[:, 3:]])


def _bezier_segments_floor(ob):
    """The least work of a Bezier read: the ``foreach_get`` of its point data, the world
    matrix on points and handles (three (n, 3) products), and the control points
    (m, 4, 3) filled once from them (what every segment form needs)."""
    co, tilt, radius, left, right = _arrays_foreach(ob)
    mat = np.array(ob.matrix_world)
    lin_t, off = np.ascontiguousarray(mat[:3, :3].T), mat[:3, 3]
    pts, left, right = (np.dot(a.astype(float), lin_t) + off for a in (co, left, right))
    m = len(pts) - 1
    ctrl = np.empty((m, 4, 3))
    ctrl[:, 0], ctrl[:, 1], ctrl[:, 2], ctrl[:, 3] = pts[:m], right[:m], left[1:], pts[1:]
    return ctrl, tilt.astype(float), radius.astype(float)


def _read_stages(ob) -> dict:
    """read_path's stages on their own: {name: function} (each starts from Blender)."""
    from addon.blender import read_curves as rc

    sp = ob.data.splines[0]
    mat = np.array(ob.matrix_world)

    def world():
        spl = rc._read_legacy(sp, 0, ob.name)
        rc._to_world(spl, mat)
        return spl

    spl = world()
    return {
        "BEZIER  stage: read (foreach_get, float64, vector handles)": lambda: rc._read_legacy(sp, 0, ob.name),
        "BEZIER  stage: read + world matrix": world,
        "BEZIER  stage: build (checks, Bezier, zero-length test)": lambda: rc._build(spl),
    }


def _spline_rows() -> list[Row]:
    from addon.blender.read_curves import _read_legacy, read_path
    from addon.core import Bezier

    objects = _scene()
    rows = []
    for kind, ob in objects.items():
        fast = read_path(ob).curve
        slow = _loop_read(ob)
        diff = float(np.abs(fast.control_points - slow.control_points).max())
        spl = _read_legacy(ob.data.splines[0], 0, ob.name)
        floor = f"{kind} floor: foreach_get" + (" + core Bezier extraction" if kind == "NURBS" else "")
        cases = {
            f"{kind} read_path (foreach_get)": lambda ob=ob: read_path(ob),
            f"{kind} point data only: foreach_get": lambda ob=ob: _arrays_foreach(ob),
        }
        if kind == "NURBS":
            cases[floor] = lambda ob=ob: (_arrays_foreach(ob), _nurbs_floor(ob))
            cases[f"{kind} core: Bezier extraction alone"] = lambda ob=ob: _nurbs_floor(ob)
        else:
            cases[f"{kind} core: Bezier(points, handles) from arrays"] = lambda spl=spl: Bezier(spl.points, spl.left,
                                                                                                 spl.right)
            least = f"{kind} least segments: foreach_get + world matrix + control points"
            cases[least] = lambda ob=ob: _bezier_segments_floor(ob)
            cases.update(_read_stages(ob))
        times = _best(cases)
        if kind == "BEZIER":
            times[floor] = times[f"{kind} point data only: foreach_get"]
        base = f"{kind} python loop over points"
        loop = best_time(lambda ob=ob: _loop_read(ob), 3)
        rows.append(Row(SECTION, base, loop))
        rows.append(_row(SECTION, floor, times[floor]))
        rows.append(_row(SECTION, f"{kind} read_path (foreach_get)", times[f"{kind} read_path (foreach_get)"],
                         (base, loop), floor, points=N, segments=fast.n_segments, max_diff=diff))
        for name, sec in times.items():
            if "core:" in name or "least" in name or "stage:" in name:
                rows.append(_row(SECTION, name, sec, floor=floor))
        if kind == "BEZIER":  # read_path against the least segment work too
            rows.append(_row(SECTION, f"{kind} read_path against the least segments", times[f"{kind} read_path "
                             "(foreach_get)"], floor=least))
        base = f"{kind} point data only: python loop"
        loop = best_time(lambda ob=ob: _arrays_loop(ob), 3)
        rows.append(Row(SECTION, base, loop))
        rows.append(_row(SECTION, f"{kind} point data only: foreach_get", times[f"{kind} point data only: foreach_get"],
                         (base, loop)))
    return rows


EASE_SECTION = "read eased F-curves"
KEYS = {1: (0.0, 0.0, 0.0), 11: (3.0, 1.0, 0.5), 41: (5.0, 5.0, -1.0), 61: (1.0, 7.0, 0.0), 70: (-2.0, 6.0, 1.0)}


def _keyed(interpolation: str):
    import bpy

    from addon.blender.anim import channels

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 80
    ob = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(ob)
    for f, p in KEYS.items():
        ob.location = p
        ob.keyframe_insert("location", frame=f)
    for fc in channels(ob):
        for k in fc.keyframe_points:
            k.interpolation = interpolation
    return ob


def _retime(interpolation: str) -> float:
    import time

    import bpy

    import addon

    addon.register()
    try:
        ob = _keyed(interpolation)
        bpy.context.view_layer.update()
        ob.select_set(True)
        bpy.context.view_layer.objects.active = ob
        start = time.perf_counter()
        bpy.ops.spline_motion.retime_motion(path_source="FCURVES")
        return time.perf_counter() - start
    finally:
        addon.unregister()


def _easing_rows() -> list[Row]:
    from addon.blender.anim import channels
    from addon.blender.read_keys import FCurveEvaluator

    frames = np.sort(np.random.default_rng(3).uniform(1, 70, N))
    floor = f"BEZIER keys: values + slopes at {N} frames, vectorized"
    rows = []
    for ipo in ("BEZIER", "SINE"):  # each scene replaces the last: time while its F-curve lives
        fc = channels(_keyed(ipo)).find("location", 0)

        def vectorized(fc=fc):
            ev = FCurveEvaluator(fc)
            return ev(frames), ev.derivative(frames)

        name = f"{ipo} keys: values + slopes at {N} frames, vectorized"
        if ipo == "BEZIER":
            rows.append(_row(EASE_SECTION, name, _best({name: vectorized})[name]))
            continue
        def per_sample(ev=fc.evaluate, h=1e-3):
            return ([ev(float(f)) for f in frames], [(ev(float(f) + h) - ev(float(f) - h)) / (2 * h) for f in frames])

        before = f"SINE keys: per-sample fcurve.evaluate (before), {N} frames"
        slow = best_time(per_sample, 3)
        rows.append(_row(EASE_SECTION, before, slow, runs=3))
        rows.append(_row(EASE_SECTION, name, _best({name: vectorized})[name], (before, slow), floor))
    retime_floor = "Retime Motion, F-Curves path, BEZIER keys"
    rows.append(_row(EASE_SECTION, retime_floor, min(_retime("BEZIER") for _ in range(3)), runs=3))
    rows.append(_row(EASE_SECTION, "Retime Motion, F-Curves path, SINE keys", min(_retime("SINE") for _ in range(3)),
                     floor=retime_floor, runs=3))
    return rows


def run() -> list[Row]:
    try:
        import bpy  # noqa: F401
    except ImportError:
        return []
    return _spline_rows() + _easing_rows()
