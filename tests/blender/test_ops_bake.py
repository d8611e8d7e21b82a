"""spline_motion.bake_along_curve, read back only through Blender (frame_set, matrix_world,
fcurve.evaluate) and measured against an independent oracle of the true curve (scipy:
quad for arc length, brentq for its inverse, BSpline for NURBS).

Figures (printed with -s): per scene, for our bake, for the float32 floor (an exact
bake rounded to float32 keys) and for Follow Path in the same scene, the largest
distance from the true curve, the largest error of the distance travelled by frame k
against k/N of the length (both relative to the length), and the spread of the
per-frame arc-length steps (max |step / mean - 1|).
"""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import BSpline

import addon
from addon.blender import anim

FRAMES = (1, 121)


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = FRAMES
    return scene


# ------------------------------------------------------------------ oracle curves
GL_X, GL_W = np.polynomial.legendre.leggauss(16)


class BezierOracle:
    """World-space composite cubic Bezier from Blender's points (independent of addon.core)."""

    def __init__(self, ob):
        m = np.array(ob.matrix_world)
        sp = ob.data.splines[0]
        bps = sp.bezier_points
        segs = []
        for a, b in zip(bps[:-1], bps[1:]):
            ctrl = np.array([a.co, a.handle_right, b.handle_left, b.co])
            segs.append(ctrl @ m[:3, :3].T + m[:3, 3])
        self.segs = np.array(segs)
        self.domain = (0.0, float(len(segs)))

    def _seg(self, t):
        t = np.asarray(t, dtype=float)
        i = np.clip(np.floor(t).astype(int), 0, len(self.segs) - 1)
        return self.segs[i], (t - i)[..., None]

    def point(self, t):
        c, u = self._seg(t)
        v = 1 - u
        return v**3 * c[..., 0, :] + 3 * v * v * u * c[..., 1, :] + 3 * v * u * u * c[..., 2, :] + u**3 * c[..., 3, :]

    def deriv(self, t):
        c, u = self._seg(t)
        v = 1 - u
        return 3 * (v * v * (c[..., 1, :] - c[..., 0, :]) + 2 * v * u * (c[..., 2, :] - c[..., 1, :])
                    + u * u * (c[..., 3, :] - c[..., 2, :]))

    def deriv2(self, t):
        c, u = self._seg(t)
        return 6 * ((1 - u) * (c[..., 2, :] - 2 * c[..., 1, :] + c[..., 0, :])
                    + u * (c[..., 3, :] - 2 * c[..., 2, :] + c[..., 1, :]))

    def breaks(self):
        return np.arange(len(self.segs) + 1, dtype=float)


class NurbsOracle:
    """World-space NURBS through scipy's BSpline on homogeneous points, with the knot
    vector Blender derives for an endpoint spline (blender-facts.md)."""

    def __init__(self, ob):
        m = np.array(ob.matrix_world)
        sp = ob.data.splines[0]
        assert sp.use_endpoint_u and not sp.use_bezier_u and not sp.use_cyclic_u
        k = sp.order_u
        pts = np.array([p.co for p in sp.points])
        n = len(pts)
        xyz = pts[:, :3] @ m[:3, :3].T + m[:3, 3]
        w = pts[:, 3]
        inner = np.arange(1, n - k + 1, dtype=float)
        knots = np.concatenate([np.zeros(k), inner, np.full(k, n - k + 1.0)])
        self.spl = BSpline(knots, np.column_stack([xyz * w[:, None], w]), k - 1)
        self.d1 = self.spl.derivative(1)
        self.d2 = self.spl.derivative(2)
        self.domain = (0.0, float(n - k + 1))
        self._breaks = np.unique(knots)

    def point(self, t):
        h = self.spl(t)
        return h[..., :3] / h[..., 3:]

    def deriv(self, t):
        h, d = self.spl(t), self.d1(t)
        return (d[..., :3] * h[..., 3:] - h[..., :3] * d[..., 3:]) / h[..., 3:] ** 2

    def deriv2(self, t):
        h, d, dd = self.spl(t), self.d1(t), self.d2(t)
        w, w1, w2 = h[..., 3:], d[..., 3:], dd[..., 3:]
        c = h[..., :3] / w
        c1 = (d[..., :3] - w1 * c) / w
        return (dd[..., :3] - 2 * w1 * c1 - w2 * c) / w

    def breaks(self):
        return self._breaks


class Arc:
    """Arc length of an oracle curve: 16-point Gauss-Legendre on fine panels (exact to
    rounding for these smooth pieces), checked against scipy's adaptive quad."""

    def __init__(self, oracle, panels_per_piece: int = 64):
        self.o = oracle
        br = oracle.breaks()
        self.edges = np.unique(np.concatenate([np.linspace(a, b, panels_per_piece + 1) for a, b in
                                               zip(br[:-1], br[1:])]))
        self.cum = np.concatenate([[0.0], np.cumsum(self._gl(self.edges[:-1], self.edges[1:]))])
        self.length = float(self.cum[-1])
        ref = sum(quad(lambda x: np.linalg.norm(oracle.deriv(x)), a, b, epsabs=1e-13, epsrel=1e-13, limit=400)[0]
                  for a, b in zip(br[:-1], br[1:]))
        assert abs(ref - self.length) < 1e-11 * self.length

    def _gl(self, a, b):
        a, b = np.asarray(a, float), np.asarray(b, float)
        x = 0.5 * (b - a)[..., None] * GL_X + 0.5 * (a + b)[..., None]
        return 0.5 * (b - a) * (np.linalg.norm(self.o.deriv(x), axis=-1) * GL_W).sum(-1)

    def s(self, t):
        t = np.asarray(t, float)
        p = np.clip(np.searchsorted(self.edges, t, side="right") - 1, 0, len(self.edges) - 2)
        return self.cum[p] + self._gl(self.edges[p], t)

    def t(self, s):
        s = np.clip(np.asarray(s, float), 0.0, self.length)
        t = np.interp(s, self.cum, self.edges)
        a, b = self.o.domain
        for _ in range(30):
            step = (self.s(t) - s) / np.linalg.norm(self.o.deriv(t), axis=-1)
            t = np.clip(t - step, a, b)
            if np.abs(step).max() < 1e-15:
                break
        return t


def project(oracle, points):
    """Parameters (n,) of the curve points nearest to ``points`` (n, 3): the nearest of
    dense samples, refined by Newton on (C(t) - p) . C'(t) = 0."""
    a, b = oracle.domain
    grid = np.linspace(a, b, 20001)
    samples = oracle.point(grid)
    idx = np.argmin(((points[:, None, :] - samples[None]) ** 2).sum(-1), axis=1)
    t = grid[idx]
    h = 2 * (grid[1] - grid[0])
    for _ in range(30):
        d = oracle.point(t) - points
        d1, d2 = oracle.deriv(t), oracle.deriv2(t)
        step = np.clip((d * d1).sum(-1) / ((d1 * d1).sum(-1) + (d * d2).sum(-1)), -h, h)
        t = np.clip(t - step, a, b)
        if np.abs(step).max() < 1e-15:
            break
    return t


def figures(oracle, arc, world):
    """(max distance from curve / L, max |s_k - k/N L| / L, max |step/mean - 1|)."""
    n = len(world) - 1
    length = arc.length
    ts = project(oracle, world)
    off = np.linalg.norm(oracle.point(ts) - world, axis=-1).max()
    s = arc.s(ts)
    travelled = np.abs(s - np.arange(n + 1) / n * length).max()
    steps = np.diff(s)
    return off / length, travelled / length, np.abs(steps / steps.mean() - 1).max()


def exact_bake(oracle, arc, n):
    """The exact constant-speed positions at frames 0..n."""
    return oracle.point(arc.t(np.arange(n + 1) / n * arc.length))


def track(scene, ob):
    out = []
    for f in range(FRAMES[0], FRAMES[1] + 1):
        scene.frame_set(f)
        out.append(np.array(ob.matrix_world.translation))
    return np.array(out)


# ------------------------------------------------------------------ scenes
def bezier_path(scene):
    data = bpy.data.curves.new("Road", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("BEZIER")
    pts = [(0, 0, 0), (4, 1, 1), (6, 5, 0), (2, 8, -1), (-3, 6, 2)]
    hl = [(-1, -0.5, 0), (2.5, 0.2, 1.2), (6.5, 3.0, 0.2), (4.5, 8.5, -1), (-2, 7.5, 1.5)]
    hr = [(1.5, 0.2, 0), (5.8, 1.6, 0.8), (5.6, 6.5, -0.1), (0.0, 7.6, -0.8), (-4, 4.5, 2.5)]
    sp.bezier_points.add(len(pts) - 1)
    for bp, p, a, b in zip(sp.bezier_points, pts, hl, hr):
        bp.handle_left_type = bp.handle_right_type = "FREE"
        bp.co, bp.handle_left, bp.handle_right = p, a, b
    ob = bpy.data.objects.new("Road", data)
    scene.collection.objects.link(ob)
    return ob


def nurbs_path(scene):
    data = bpy.data.curves.new("Rail", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("NURBS")
    pts = [(0, 0, 0, 1), (3, -1, 1, 2.0), (6, 2, 0, 0.5), (5, 6, 1, 1.5), (1, 7, -1, 1), (-2, 4, 0, 0.8)]
    sp.points.add(len(pts) - 1)
    for p, co in zip(sp.points, pts):
        p.co = co
    sp.order_u = 4
    sp.use_endpoint_u = True
    ob = bpy.data.objects.new("Rail", data)
    scene.collection.objects.link(ob)
    return ob


def transform_path(ob):
    ob.location = (1.0, -2.0, 0.5)
    ob.rotation_euler = (0.3, -0.2, 0.7)
    ob.scale = (2.0, 0.5, 1.0)


def parented_mover(scene):
    empty = bpy.data.objects.new("Rig", None)
    scene.collection.objects.link(empty)
    empty.location = (-2.0, 1.0, 0.5)
    empty.rotation_euler = (0.5, 0.1, -0.3)
    empty.scale = (1.3, 1.3, 1.3)
    mover = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(mover)
    bpy.context.view_layer.update()
    mover.parent = empty
    mover.matrix_parent_inverse = empty.matrix_world.inverted()
    mover.delta_location = (0.1, 0.2, -0.3)
    return mover


def follow_path_object(scene, path):
    ob = bpy.data.objects.new("FollowPath", None)
    scene.collection.objects.link(ob)
    con = ob.constraints.new("FOLLOW_PATH")
    con.target = path
    con.use_fixed_location = True
    for f, v in zip(FRAMES, (0.0, 1.0)):
        con.offset_factor = v
        ob.keyframe_insert(f'constraints["{con.name}"].offset_factor', frame=f)
    for fc in anim.channels(ob):
        for kp in fc.keyframe_points:
            kp.interpolation = "LINEAR"
    path.update_tag(refresh={"DATA"})  # the path cache Follow Path reads is built on the next evaluation
    return ob


def select(objects, active):
    bpy.context.view_layer.update()
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob in objects)
    bpy.context.view_layer.objects.active = active


def world_to_local_f32(mover, world):
    """An exact bake as F-curves would store it: location keys rounded to float32."""
    m = np.array(mover.parent.matrix_world) @ np.array(mover.matrix_parent_inverse)
    local = np.linalg.solve(m[:3, :3], (world - m[:3, 3]).T).T - np.array(mover.delta_location)
    local32 = local.astype(np.float32).astype(float) + np.array(mover.delta_location)
    return local32 @ m[:3, :3].T + m[:3, 3]


@pytest.mark.parametrize("kind", ["bezier", "nurbs"])
def test_constant_speed_on_a_rotated_scaled_path_with_a_parented_mover(scene, kind, capsys):
    path = bezier_path(scene) if kind == "bezier" else nurbs_path(scene)
    transform_path(path)
    mover = parented_mover(scene)
    ref = follow_path_object(scene, path)
    bpy.context.view_layer.update()
    oracle = BezierOracle(path) if kind == "bezier" else NurbsOracle(path)
    arc = Arc(oracle)
    length = arc.length
    n = FRAMES[1] - FRAMES[0]
    exact = exact_bake(oracle, arc, n)

    select([mover, path], path)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    ours = track(scene, mover)
    fp = track(scene, ref)

    f_ours = figures(oracle, arc, ours)
    f_floor = figures(oracle, arc, world_to_local_f32(mover, exact))
    f_fp = figures(oracle, arc, fp)
    with capsys.disabled():
        print(f"\n{kind} path, length {length:.6f}, {n} frames, Blender {bpy.app.version_string}")
        for name, f in (("ours", f_ours), ("float32 floor", f_floor), ("Follow Path", f_fp)):
            print(f"  {name:<14} off-curve/L {f[0]:.3g}  travelled err/L {f[1]:.3g}  step spread {f[2]:.3g}")
    assert f_ours[0] <= 1e-5 and f_ours[1] <= 1e-5
    assert f_ours[2] <= max(1e-5, 2 * f_floor[2])
    # Follow Path measures in the curve's local space: on this scaled curve its steps differ by far more.
    assert f_fp[2] > 100 * max(f_ours[2], 1e-6)
    # The baked keys are ordinary LINEAR keys on location only (orientation untouched by default).
    chans = anim.channels(mover)
    assert {fc.data_path for fc in chans} == {"location"}
    assert all(len(fc.keyframe_points) == n + 1 for fc in chans)


def test_bake_defaults_key_every_frame_of_the_scene_range(scene):
    path = bezier_path(scene)
    mover = bpy.data.objects.new("M", None)
    scene.collection.objects.link(mover)
    select([mover, path], path)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    fc = anim.channels(mover).find("location", 0)
    frames = np.empty(2 * len(fc.keyframe_points), np.float32)
    fc.keyframe_points.foreach_get("co", frames)
    assert np.array_equal(frames[::2], np.arange(FRAMES[0], FRAMES[1] + 1, dtype=np.float32))
    scene.frame_set(FRAMES[0])
    assert np.allclose(mover.matrix_world.translation, (0, 0, 0), atol=1e-6)
    scene.frame_set(FRAMES[1])
    assert np.allclose(mover.matrix_world.translation, (-3, 6, 2), atol=1e-5)


def test_speed_and_duration_use_the_scene_fps(scene):
    path = bezier_path(scene)
    oracle = BezierOracle(path)
    arc = Arc(oracle)
    length = arc.length
    scene.render.fps = 30
    mover = bpy.data.objects.new("M", None)
    scene.collection.objects.link(mover)
    select([mover, path], path)
    speed = 3.0  # units per second: 0.1 per frame at 30 fps
    assert bpy.ops.spline_motion.bake_along_curve(timing="SPEED", speed=speed) == {"FINISHED"}
    ours = track(scene, mover)
    k = np.arange(len(ours))
    s_expect = np.minimum(k * speed / 30.0, length)
    x = oracle.point(arc.t(s_expect))
    assert np.linalg.norm(ours - x, axis=-1).max() < 1e-5 * length
    mover2 = bpy.data.objects.new("M2", None)
    scene.collection.objects.link(mover2)
    select([mover2, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(timing="DURATION", duration=2.0) == {"FINISHED"}
    ours2 = track(scene, mover2)
    # the whole path in 2 s = 60 frames, then it holds at the end
    x = oracle.point(arc.t(np.minimum(k / 60.0, 1.0) * length))
    assert np.linalg.norm(ours2 - x, axis=-1).max() < 1e-5 * length
    assert np.allclose(ours2[90], ours2[60], atol=1e-6)


def test_reverse_and_offset(scene):
    path = bezier_path(scene)
    oracle = BezierOracle(path)
    arc = Arc(oracle)
    length = arc.length
    mover = bpy.data.objects.new("M", None)
    scene.collection.objects.link(mover)
    select([mover, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(reverse=True, start_offset=2.0) == {"FINISHED"}
    ours = track(scene, mover)
    n = len(ours) - 1
    k = np.arange(n + 1)
    s = length - (2.0 + k / n * (length - 2.0))
    assert np.linalg.norm(ours - oracle.point(arc.t(s)), axis=-1).max() < 1e-5 * length


def test_other_channels_and_keys_outside_the_range_are_untouched(scene):
    path = bezier_path(scene)
    mover = bpy.data.objects.new("M", None)
    scene.collection.objects.link(mover)
    for f in (-20, -5, 150, 200):
        mover.location = (f, 0.5 * f, 1)
        mover.scale = (1 + f / 100, 1, 1)
        mover.keyframe_insert("location", frame=f)
        mover.keyframe_insert("scale", frame=f)
    other = bpy.data.objects.new("Other", None)
    scene.collection.objects.link(other)
    other.keyframe_insert("location", frame=3)

    def keys(ob):
        out = {}
        for fc in anim.channels(ob):
            kp = fc.keyframe_points
            arr = {}
            for name in ("co", "handle_left", "handle_right"):
                a = np.empty(2 * len(kp), np.float32)
                kp.foreach_get(name, a)
                arr[name] = a.reshape(-1, 2)
            for name in ("interpolation", "handle_left_type", "handle_right_type"):
                a = np.empty(len(kp), np.int32)
                kp.foreach_get(name, a)
                arr[name] = a
            out[(fc.data_path, fc.array_index)] = arr
        return out

    before, before_other = keys(mover), keys(other)
    select([mover, path], path)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    after, after_other = keys(mover), keys(other)
    for key, arr in before.items():
        new = after[key]
        if key[0] == "scale":
            assert all(np.array_equal(arr[n], new[n]) for n in arr)
            continue
        for name in arr:  # two keys before the range, two after: bit-for-bit
            assert np.array_equal(new[name][:2], arr[name][:2]) and np.array_equal(new[name][-2:], arr[name][-2:])
        assert len(new["co"]) == 4 + FRAMES[1] - FRAMES[0] + 1
    assert all(np.array_equal(before_other[k][n], after_other[k][n]) for k in before_other for n in before_other[k])


def scene_state():
    """Everything a bake could change, bit for bit."""
    out = {"actions": sorted(a.name for a in bpy.data.actions), "objects": {}}
    for ob in bpy.data.objects:
        rec = {"matrix": tuple(map(tuple, ob.matrix_basis)), "rot_mode": ob.rotation_mode}
        chans = anim.channels(ob)
        if chans is not None:
            for fc in chans:
                a = np.empty(2 * len(fc.keyframe_points), np.float32)
                fc.keyframe_points.foreach_get("co", a)
                rec[(fc.data_path, fc.array_index)] = a.tobytes()
        out["objects"][ob.name] = rec
    out["frame"] = bpy.context.scene.frame_current
    return out


@pytest.mark.parametrize("case", ["no_curve_active", "reversed_range", "zero_length", "offset_beyond",
                                  "bad_spline", "nan_point"])
def test_failed_bake_leaves_the_scene_unchanged(scene, case):
    path = bezier_path(scene)
    mover = bpy.data.objects.new("M", None)
    scene.collection.objects.link(mover)
    mover.keyframe_insert("location", frame=5)
    kwargs = {}
    active = path
    if case == "no_curve_active":
        active = mover
    elif case == "reversed_range":
        kwargs = {"use_scene_range": False, "frame_start": 50, "frame_end": 10}
    elif case == "zero_length":
        for bp in path.data.splines[0].bezier_points:
            bp.co = bp.handle_left = bp.handle_right = (1, 1, 1)
    elif case == "offset_beyond":
        kwargs = {"start_offset": 1000.0}
    elif case == "bad_spline":
        kwargs = {"spline_index": 3}
    elif case == "nan_point":
        path.data.splines[0].bezier_points[1].co = (math.nan, 0, 0)
    select([mover, path], active)
    before = scene_state()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.spline_motion.bake_along_curve(**kwargs)
    assert len(str(err.value)) > 20
    assert scene_state() == before


def test_two_objects_and_the_report(scene):
    path = bezier_path(scene)
    a = bpy.data.objects.new("A", None)
    b = bpy.data.objects.new("B", None)
    for ob in (a, b):
        scene.collection.objects.link(ob)
    select([a, b, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(key_step=10) == {"FINISHED"}
    for ob in (a, b):
        fc = anim.channels(ob).find("location", 1)
        frames = np.empty(2 * len(fc.keyframe_points), np.float32)
        fc.keyframe_points.foreach_get("co", frames)
        assert list(frames[::2]) == list(range(1, 121, 10)) + [121]


# ------------------------------------------------------------------ orientation
def world_axes(scene, ob, frames):
    """Unit world directions (n, 3, 3) of the object's local X, Y, Z axes (columns)."""
    out = []
    for f in frames:
        scene.frame_set(int(f))
        m = np.array(ob.matrix_world)[:3, :3]
        out.append(m / np.linalg.norm(m, axis=0))
    return np.array(out)


def climbing_path(scene):
    """A path with a vertical stretch (where a Z-up frame would flip) and an S-bend."""
    data = bpy.data.curves.new("Climb", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("BEZIER")
    pts = [(0, 0, 0), (4, 0, 0), (5, 0, 4), (5, 3, 6), (8, 3, 6)]
    hl = [(-1, 0, 0), (2.5, 0, 0), (5, 0, 2.5), (5, 1.5, 6), (7, 3, 6)]
    hr = [(1, 0, 0), (5, 0, 0), (5, 0, 5.5), (5, 4.5, 6), (9, 3, 6)]
    sp.bezier_points.add(len(pts) - 1)
    for bp, p, a, b in zip(sp.bezier_points, pts, hl, hr):
        bp.handle_left_type = bp.handle_right_type = "FREE"
        bp.co, bp.handle_left, bp.handle_right = p, a, b
    ob = bpy.data.objects.new("Climb", data)
    scene.collection.objects.link(ob)
    return ob


@pytest.mark.parametrize("mode", ["QUATERNION", "XYZ", "AXIS_ANGLE"])
def test_follow_orientation_no_flip_any_rotation_mode(scene, mode):
    path = climbing_path(scene)
    mover = parented_mover(scene)
    mover.rotation_mode = mode
    if mode == "XYZ":
        mover.delta_rotation_euler = (0.2, 0.0, 0.3)
    oracle = BezierOracle(path)
    select([mover, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(orientation="FOLLOW", forward_axis="POS_Y", up_axis="POS_Z") == {
        "FINISHED"}
    frames = np.arange(FRAMES[0], FRAMES[1] + 1)
    axes = world_axes(scene, mover, frames)
    pos = track(scene, mover)
    t = project(oracle, pos)
    tangent = oracle.deriv(t)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    fwd, up = axes[:, :, 1], axes[:, :, 2]
    assert (np.einsum("ij,ij->i", fwd, tangent) > 1 - 1e-6).all()  # +Y along the path
    assert np.abs(np.einsum("ij,ij->i", up, tangent)).max() < 1e-3
    # no flip, no twist: each frame turns by no more than the path's tangent turns over the step
    rel = np.einsum("nji,njk->nik", axes[:-1], axes[1:])
    turn = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    bend = np.arccos(np.clip(np.einsum("ij,ij->i", tangent[1:], tangent[:-1]), -1, 1))
    assert (turn <= bend + 2e-3).all()
    assert up[0] @ np.array([0, 0, 1.0]) > 0.999  # starts upright on the flat start


@pytest.mark.parametrize("mode", ["XYZ", "ZXY"])
def test_follow_writes_continuous_euler(scene, mode):
    """Away from gimbal lock (where Euler angles are singular whatever one does), the
    Euler keys are continuous, so Blender's interpolation between frames stays smooth."""
    path = bezier_path(scene)
    mover = bpy.data.objects.new("M", None)
    scene.collection.objects.link(mover)
    mover.rotation_mode = mode
    mover.rotation_euler = (0.0, 0.0, 4 * math.pi)  # continuity starts from the current value
    select([mover, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(orientation="FOLLOW") == {"FINISHED"}
    frames = np.arange(FRAMES[0], FRAMES[1] + 1)
    chans = anim.channels(mover)
    vals = np.array([[chans.find("rotation_euler", i).evaluate(f) for i in range(3)] for f in frames])
    assert np.abs(np.diff(vals, axis=0)).max() < 0.3  # the road turns by up to ~0.15 rad per frame
    assert abs(vals[0, 2] - 4 * math.pi) < math.pi  # no wrap back to [-pi, pi]
    # half frames: Blender's linear Euler interpolation stays between the neighbouring orientations
    axes = world_axes(scene, mover, frames)
    halves = []
    for f in frames[:-1]:
        scene.frame_set(int(f), subframe=0.5)
        m = np.array(mover.matrix_world)[:3, :3]
        halves.append(m / np.linalg.norm(m, axis=0))
    halves = np.array(halves)
    step = np.einsum("nji,njk->nik", axes[:-1], axes[1:])
    half = np.einsum("nji,njk->nik", axes[:-1], halves)
    ang = lambda r: np.arccos(np.clip((np.trace(r, axis1=1, axis2=2) - 1) / 2, -1, 1))  # noqa: E731
    assert (ang(half) <= ang(step) + 1e-4).all()


def test_tilt_rolls_about_the_path(scene):
    path = bezier_path(scene)
    a = bpy.data.objects.new("A", None)
    b = bpy.data.objects.new("B", None)
    for ob in (a, b):
        scene.collection.objects.link(ob)
    select([a, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(orientation="FOLLOW") == {"FINISHED"}
    for bp in path.data.splines[0].bezier_points:
        bp.tilt = 0.5
    select([b, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(orientation="FOLLOW") == {"FINISHED"}
    frames = np.arange(FRAMES[0], FRAMES[1] + 1, 10)
    ax_a, ax_b = world_axes(scene, a, frames), world_axes(scene, b, frames)
    assert np.allclose(ax_a[:, :, 1], ax_b[:, :, 1], atol=1e-5)  # same forward
    cos = np.einsum("ij,ij->i", ax_a[:, :, 2], ax_b[:, :, 2])
    sign = np.einsum("ij,ij->i", np.cross(ax_a[:, :, 2], ax_b[:, :, 2]), ax_a[:, :, 1])
    assert np.allclose(np.arctan2(sign, cos), 0.5, atol=1e-4)  # rolled by the tilt about the path


def test_banking_rolls_into_the_turn(scene):
    data = bpy.data.curves.new("Loop", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("BEZIER")
    k = 10 * 0.5523  # a Bezier circle of radius 10, three quarters of it, turning left
    pts = [(10, 0, 0), (0, 10, 0), (-10, 0, 0), (0, -10, 0)]
    hl = [(10, -k, 0), (k, 10, 0), (-10, k, 0), (-k, -10, 0)]
    hr = [(10, k, 0), (-k, 10, 0), (-10, -k, 0), (k, -10, 0)]
    sp.bezier_points.add(len(pts) - 1)
    for bp, p, a, b in zip(sp.bezier_points, pts, hl, hr):
        bp.handle_left_type = bp.handle_right_type = "FREE"
        bp.co, bp.handle_left, bp.handle_right = p, a, b
    path = bpy.data.objects.new("Loop", data)
    scene.collection.objects.link(path)
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    select([car, path], path)
    max_bank = math.radians(30)
    assert bpy.ops.spline_motion.bake_along_curve(orientation="BANK", bank_factor=1.0, bank_max=max_bank,
                                                  timing="SPEED", speed=8.0) == {"FINISHED"}
    frames = np.arange(30, 60)
    axes = world_axes(scene, car, frames)
    pos = track(scene, car)[frames - FRAMES[0]]
    up = axes[:, :, 2]
    to_centre = -pos[:, :2] / np.linalg.norm(pos[:, :2], axis=1, keepdims=True)
    lean = np.einsum("ij,ij->i", up[:, :2], to_centre)
    assert (lean > 0.05).all()  # the up axis leans towards the inside of the (left) turn
    assert np.degrees(np.arcsin(np.clip(np.linalg.norm(up[:, :2], axis=1), 0, 1))).max() <= 30 + 1e-3


# ------------------------------------------------------------------ sparse keys, new action
def test_sparse_bake_stays_within_tolerance(scene):
    path = nurbs_path(scene)
    transform_path(path)
    mover = bpy.data.objects.new("Sparse", None)
    dense = bpy.data.objects.new("Dense", None)
    for ob in (mover, dense):
        scene.collection.objects.link(ob)
        ob.rotation_mode = "QUATERNION"
    bpy.context.view_layer.update()  # matrix_world of the transformed path
    oracle = NurbsOracle(path)
    arc = Arc(oracle)
    tol, rtol = 1e-3, math.radians(0.05)  # within reach of keys on whole frames (a key a frame at most)
    select([mover, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(key_mode="SPARSE", tolerance_location=tol, tolerance_rotation=rtol,
                                                  orientation="FOLLOW", ease_in=20, ease_out=30) == {"FINISHED"}
    select([dense, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(orientation="FOLLOW", ease_in=20, ease_out=30) == {"FINISHED"}
    chans = anim.channels(mover)
    n_keys = len(chans.find("location", 0).keyframe_points)
    assert n_keys <= (FRAMES[1] - FRAMES[0]) / 2  # far fewer than a key per frame
    # location, measured by Blender at 8 samples per frame, against the true curve (oracle)
    t = np.linspace(FRAMES[0], FRAMES[1], 8 * (FRAMES[1] - FRAMES[0]) + 1)
    got = np.array([[chans.find("location", i).evaluate(x) for i in range(3)] for x in t])
    from addon.core.speed_profiles import EaseInOut

    prof = EaseInOut(arc.length, FRAMES[1] - FRAMES[0], 20, 30, start=FRAMES[0])
    want = oracle.point(arc.t(prof.distance(t)))
    assert np.linalg.norm(got - want, axis=1).max() <= tol * 1.001
    # rotation at every frame against the dense bake (exact at its keys)
    frames = np.arange(FRAMES[0], FRAMES[1] + 1)
    a, b = world_axes(scene, mover, frames), world_axes(scene, dense, frames)
    rel = np.einsum("nji,njk->nik", a, b)
    skew = rel - np.swapaxes(rel, 1, 2)
    sin = 0.5 * np.linalg.norm(np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], -1), axis=-1)
    angle = np.arctan2(sin, 0.5 * (np.trace(rel, axis1=1, axis2=2) - 1))  # accurate for small angles
    assert angle.max() <= rtol * 1.05 + 2e-6  # + the float32 rounding of Blender's matrices


def test_bake_into_a_new_action(scene):
    path = bezier_path(scene)
    mover = bpy.data.objects.new("M", None)
    scene.collection.objects.link(mover)
    mover.keyframe_insert("scale", frame=1)
    old = mover.animation_data.action
    select([mover, path], path)
    assert bpy.ops.spline_motion.bake_along_curve(new_action=True) == {"FINISHED"}
    new = mover.animation_data.action
    assert new is not old and old.use_fake_user
    assert {fc.data_path for fc in anim.channels(mover)} == {"location", "scale"}
    mover.animation_data.action = old
    if anim.LAYERED:
        mover.animation_data.action_slot = old.slots[0]
    assert {fc.data_path for fc in anim.channels(mover)} == {"scale"}


def test_moving_parent(scene):
    """The parent turns and travels while the child is baked: the child still runs along
    the curve at constant world speed (its location keys undo the parent's motion)."""
    path = bezier_path(scene)
    rig = bpy.data.objects.new("Rig", None)
    scene.collection.objects.link(rig)
    for f, (z, x) in ((FRAMES[0], (0.0, 0.0)), (FRAMES[1], (2.0, 5.0))):
        rig.rotation_euler = (0.3, 0.0, z)
        rig.location = (x, 1.0, 0.0)
        rig.keyframe_insert("rotation_euler", frame=f)
        rig.keyframe_insert("location", frame=f)
    mover = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(mover)
    mover.parent = rig
    bpy.context.view_layer.update()
    oracle = BezierOracle(path)
    arc = Arc(oracle)
    select([mover, path], path)
    scene.frame_set(40)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    assert scene.frame_current == 40  # the frame is restored after evaluating the parent
    ours = track(scene, mover)
    f = figures(oracle, arc, ours)
    assert f[0] <= 1e-5 and f[1] <= 1e-5 and f[2] <= 1e-4


def test_loop_on_a_cyclic_path(scene):
    data = bpy.data.curves.new("Ring", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("BEZIER")
    k = 5 * 0.5523
    pts = [(5, 0, 0), (0, 5, 0), (-5, 0, 0), (0, -5, 0)]
    hl = [(5, -k, 0), (k, 5, 0), (-5, k, 0), (-k, -5, 0)]
    hr = [(5, k, 0), (-k, 5, 0), (-5, -k, 0), (k, -5, 0)]
    sp.bezier_points.add(3)
    for bp, p, a, b in zip(sp.bezier_points, pts, hl, hr):
        bp.handle_left_type = bp.handle_right_type = "FREE"
        bp.co, bp.handle_left, bp.handle_right = p, a, b
    path = bpy.data.objects.new("Ring", data)
    scene.collection.objects.link(path)
    mover = bpy.data.objects.new("M", None)
    scene.collection.objects.link(mover)
    select([mover, path], path)
    with pytest.raises(RuntimeError, match="cyclic"):  # Loop on an open path is refused
        bpy.ops.spline_motion.bake_along_curve(loop=True)
    sp.use_cyclic_u = True
    fps = scene.render.fps / scene.render.fps_base
    assert bpy.ops.spline_motion.bake_along_curve(loop=True, timing="SPEED", speed=40.0) == {"FINISHED"}
    pos = track(scene, mover)
    assert np.abs(np.linalg.norm(pos[:, :2], axis=1) - 5).max() < 0.01  # on the (near-)circle all along
    ang = np.unwrap(np.arctan2(pos[:, 1], pos[:, 0]))
    turns = (ang[-1] - ang[0]) / (2 * np.pi)
    length = np.sum(np.linalg.norm(np.diff(pos, axis=0), axis=1))
    step = 40.0 / fps  # along the arc; the chord of a circle of radius 5 is a little shorter
    assert turns > 1.5 and length == pytest.approx(10 * np.sin(step / 10) * (len(pos) - 1), rel=1e-3)
    # over the frame range, a loop from a start offset goes one whole lap back to the offset
    assert bpy.ops.spline_motion.bake_along_curve(loop=True, start_offset=7.0) == {"FINISHED"}
    pos = track(scene, mover)
    ang = np.unwrap(np.arctan2(pos[:, 1], pos[:, 0]))
    assert (ang[-1] - ang[0]) == pytest.approx(2 * np.pi, abs=1e-3)
    assert np.abs(pos[-1] - pos[0]).max() < 1e-4
