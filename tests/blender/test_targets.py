"""The target model through Blender: what Blender plays after a bake is measured with
frame_set and the evaluated matrix_world, against a dense polyline of the path (the
cubic Bernstein form of Blender's points and handles, in float64), in scenes built as
animators build them (Add-menu primitives, Ctrl+P, constraints, NLA strips and tweak
mode)."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest

import addon
from addon.blender import anim
from addon.blender.ops_bake import CHECKS, run_bake
from tests.blender.scene_state import _fcurve_bytes, scene_fingerprint

FRAMES = (1, 61)
N_POLY = 4000  # polyline points per Bezier segment: chord sag ~4e-8 on a radius-2 circle


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = FRAMES
    yield scene
    addon.unregister()


def circle(scene, radius=2.0, location=(0.0, 0.0, 0.0)):
    """Add > Curve > Circle (Path Animation on, as the primitive has it)."""
    bpy.ops.curve.primitive_bezier_circle_add(radius=radius, location=location)
    return bpy.context.object


def empty(name, location=(0.0, 0.0, 0.0)):
    bpy.ops.object.empty_add(location=location)
    ob = bpy.context.object
    ob.name = name
    return ob


def select(objects, active):
    bpy.context.view_layer.update()
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob in objects)
    bpy.context.view_layer.objects.active = active


def parent_ctrl_p(child, parent, kind="OBJECT"):
    select([child, parent], parent)
    assert bpy.ops.object.parent_set(type=kind) == {"FINISHED"}


def polyline(path_ob) -> np.ndarray:
    """World points (m, 3) densely along the first (cyclic) Bezier spline."""
    sp = path_ob.data.splines[0]
    bps = list(sp.bezier_points)
    pairs = list(zip(bps, bps[1:] + (bps[:1] if sp.use_cyclic_u else [])))
    u = np.linspace(0.0, 1.0, N_POLY)[:, None]
    bern = np.hstack([(1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3])
    pts = [bern @ np.array([a.co, a.handle_right, b.handle_left, b.co], dtype=float) for a, b in pairs]
    m = np.array(path_ob.matrix_world)
    return np.concatenate(pts) @ m[:3, :3].T + m[:3, 3]


def off_path(points: np.ndarray, poly: np.ndarray) -> float:
    """Largest distance (float) from ``points`` (n, 3) to the polyline ``poly`` (m, 3)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    out = []
    for p in points:
        u = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
        out.append(np.linalg.norm(a + u[:, None] * ab - p, axis=-1).min())
    return float(max(out))


def played(scene, ob, frames=range(FRAMES[0], FRAMES[1] + 1)) -> np.ndarray:
    out = []
    for f in frames:
        scene.frame_set(f)
        out.append(np.array(ob.matrix_world.translation))
    return np.array(out)


def length(poly) -> float:
    return float(np.linalg.norm(np.diff(poly, axis=0), axis=1).sum())


def bake(objects, path, **kw):
    select(objects, path)
    return bpy.ops.spline_motion.bake_along_curve(**kw)


def fcurves(ob) -> tuple:
    return tuple(sorted(_fcurve_bytes(fc) for fc in anim.channels(ob)))


# ------------------------------------------------------------------ defect 1: parent curve paths
@pytest.mark.parametrize("kind", ["OBJECT", "FOLLOW", "PATH_CONST"])
def test_child_of_the_path_curve_is_baked_onto_the_path(scene, kind):
    path = circle(scene)
    mover = empty("Mover", location=(0.5, 0.3, 0.0))
    parent_ctrl_p(mover, path, kind)
    assert bake([mover], path) == {"FINISHED"}
    poly = polyline(path)
    err = off_path(played(scene, mover), poly)
    print(f"\nCtrl+P {kind}: off the path {err:.3g} (L = {length(poly):.4g})")
    assert err < 1e-5 * length(poly)


def test_keys_to_curve_on_a_child_of_a_path_curve_draws_where_it_moves(scene):
    path = circle(scene)
    mover = empty("Mover")
    parent_ctrl_p(mover, path)
    for f, x in ((1, 0.0), (20, 3.0), (40, 3.0)):
        mover.location = (x, 0.5 * x, 0.0)
        mover.keyframe_insert("location", frame=f)
    mover.keyframe_insert("location", frame=60)
    select([mover], mover)
    assert bpy.ops.spline_motion.keys_to_curve() == {"FINISHED"}
    drawn = next(ob for ob in bpy.data.objects if ob.type == "CURVE" and ob is not path)
    m = np.array(drawn.matrix_world)
    co = np.array([tuple(bp.co) for bp in drawn.data.splines[0].bezier_points]) @ m[:3, :3].T + m[:3, 3]
    want = played(scene, mover, (1, 20, 40, 60))
    # every keyed world position is a point of the drawn curve
    assert min(np.linalg.norm(co - w, axis=1).min() for w in want) < 1e-5
    assert max(np.linalg.norm(co - w, axis=1).min() for w in want) < 1e-5


# ------------------------------------------------------------------ defect 2: re-bake bit-identical
@pytest.mark.parametrize("mode", ["XYZ", "QUATERNION", "AXIS_ANGLE"])
def test_rebake_at_any_current_frame_is_bit_identical(scene, mode):
    path = circle(scene)
    car = empty("Car")
    car.rotation_mode = mode
    opts = dict(orientation="FOLLOW", loop=True, timing="DURATION", duration=0.8)  # about 2 laps in 61 frames
    assert bake([car], path, **opts) == {"FINISHED"}
    first = fcurves(car)
    for frame in (200, 30, -40):
        scene.frame_set(frame)
        assert bake([car], path, **opts) == {"FINISHED"}
        assert fcurves(car) == first, f"re-bake at frame {frame} changed the keys"


def test_rotation_continues_from_a_kept_key_before_the_range(scene):
    path = circle(scene)
    scene.frame_start = 11
    car = empty("Car")
    car.rotation_euler = (0.0, 0.0, 6 * math.pi + 0.1)  # three turns keyed before the range
    car.keyframe_insert("rotation_euler", frame=1)
    scene.frame_set(300)
    car.rotation_euler = (0.0, 0.0, 0.0)  # a value at the current frame, not keyed
    assert bake([car], path, orientation="FOLLOW") == {"FINISHED"}
    fc = anim.channels(car).find("rotation_euler", 2)
    assert fc.evaluate(1) == pytest.approx(6 * math.pi + 0.1, abs=1e-5)
    assert abs(fc.evaluate(11) - fc.evaluate(1)) < math.pi  # no extra turn between the kept key and the bake


def test_quaternion_sign_continues_from_a_kept_key_before_the_range(scene):
    path = circle(scene)
    scene.frame_start = 11
    car = empty("Car")
    car.rotation_mode = "QUATERNION"
    car.rotation_quaternion = (-0.9, 0.0, 0.0, -0.43)  # keyed as -q (w < 0)
    car.keyframe_insert("rotation_quaternion", frame=1)
    scene.frame_set(200)
    car.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    assert bake([car], path, orientation="FOLLOW") == {"FINISHED"}
    chans = anim.channels(car)
    q1 = np.array([chans.find("rotation_quaternion", i).evaluate(1) for i in range(4)])
    q11 = np.array([chans.find("rotation_quaternion", i).evaluate(11) for i in range(4)])
    assert np.dot(q1, q11) > 0  # Blender interpolates the short way from the kept key


# ------------------------------------------------------------------ defect 3: NLA
def nla_mover(strip_start=101.0, scale=1.0, repeat=1.0):
    """An Empty keyed x 0 -> 10 over 1..50, pushed down to a strip at ``strip_start``,
    then in tweak mode on that strip."""
    ob = empty("Mover")
    ob.keyframe_insert("location", frame=1)
    ob.location = (10.0, 0.0, 0.0)
    ob.keyframe_insert("location", frame=50)
    ad = ob.animation_data
    action = ad.action
    track = ad.nla_tracks.new()
    strip = track.strips.new("Move", int(strip_start), action)
    strip.scale, strip.repeat = scale, repeat
    ad.action = None
    track.select = strip.select = True
    ad.nla_tracks.active = track
    ad.use_tweak_mode = True
    return ob, strip


@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_tweak_mode_bake_is_mapped_through_the_strip(scene, scale):
    scene.frame_start, scene.frame_end = 101, 150
    path = circle(scene)
    mover, strip = nla_mover(scale=scale)
    assert bake([mover], path) == {"FINISHED"}
    poly = polyline(path)
    world = played(scene, mover, range(101, 151))
    err = off_path(world, poly)
    print(f"\ntweak mode, strip scale {scale}: off the path {err:.3g}")
    assert err < 1e-5 * length(poly)
    assert np.linalg.norm(np.diff(world, axis=0), axis=1).min() > 0.1  # it moves on every frame


def test_tweak_mode_strip_repeating_inside_the_range_is_refused_unchanged(scene):
    scene.frame_start, scene.frame_end = 101, 200
    path = circle(scene)
    mover, _strip = nla_mover(repeat=2.0)
    select([mover, path], path)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="tweak mode"):
        bake([mover], path)
    assert scene_fingerprint() == before


def test_active_action_blending_over_a_strip_is_refused_unchanged(scene):
    path = circle(scene)
    mover = empty("Mover")
    mover.keyframe_insert("location", frame=1)
    mover.location = (0.0, 5.0, 0.0)
    mover.keyframe_insert("location", frame=61)
    ad = mover.animation_data
    track = ad.nla_tracks.new()
    track.strips.new("Base", 1, ad.action)
    ad.action = bpy.data.actions.new("Top")
    ad.action_blend_type = "ADD"
    select([mover, path], path)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="blends Add"):
        bake([mover], path)
    assert scene_fingerprint() == before


# ------------------------------------------------------------------ defect 4: constraints
def test_child_of_a_moving_empty_is_baked_through(scene):
    path = circle(scene)
    rig = empty("Rig")
    rig.keyframe_insert("location", frame=1)
    rig.location = (5.0, 0.0, 1.0)
    rig.keyframe_insert("location", frame=61)
    mover = empty("Mover")
    con = mover.constraints.new("CHILD_OF")
    con.target = rig
    assert bake([mover], path) == {"FINISHED"}
    poly = polyline(path)
    err = off_path(played(scene, mover), poly)
    print(f"\nChild Of a moving empty: off the path {err:.3g}")
    assert err < 1e-5 * length(poly)


def test_follow_path_constraint_to_the_same_curve_is_baked_through(scene):
    path = circle(scene)
    mover = empty("Mover")
    con = mover.constraints.new("FOLLOW_PATH")
    con.target = path
    con.use_curve_follow = True
    path.data.update_tag()
    assert bake([mover], path) == {"FINISHED"}
    poly = polyline(path)
    err = off_path(played(scene, mover), poly)
    print(f"\nFollow Path constraint: off the path {err:.3g}")
    assert err < 1e-5 * length(poly)


def test_track_to_with_follow_orientation_is_refused_naming_it(scene):
    path = circle(scene)
    target = empty("Look", location=(0.0, 0.0, 5.0))
    mover = empty("Mover")
    con = mover.constraints.new("DAMPED_TRACK")
    con.name = "Look At"
    con.target = target
    con2 = mover.constraints.new("LIMIT_LOCATION")
    con2.use_max_x, con2.max_x = True, 0.5
    select([mover, path], path)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="Limit Location"):
        bake([mover], path, orientation="FOLLOW")
    assert scene_fingerprint() == before


# ------------------------------------------------------------------ defect 7: one pass
def test_objects_under_one_animated_rig_share_one_pass(scene):
    path = circle(scene, radius=6.0)
    rig = empty("Rig")
    rig.keyframe_insert("location", frame=1)
    rig.location = (1.0, 2.0, 0.0)
    rig.keyframe_insert("location", frame=61)
    wagons = [empty(f"Wagon{i}") for i in range(4)]
    for w in wagons:
        parent_ctrl_p(w, rig)
    calls = []

    def count(scene_, *_args):
        calls.append(scene_.frame_current)

    bpy.app.handlers.frame_change_post.append(count)
    try:
        assert bake(wagons, path) == {"FINISHED"}
    finally:
        bpy.app.handlers.frame_change_post.remove(count)
    n = FRAMES[1] - FRAMES[0] + 1
    print(f"\n4 wagons, {n} frames: {len(calls)} frame changes")
    assert len(calls) <= n + 2 + CHECKS + 1  # one measuring pass, the check after writing, the restores
    poly = polyline(path)
    for w in wagons:
        assert off_path(played(scene, w, range(1, 62, 10)), poly) < 1e-5 * length(poly)


# ------------------------------------------------------------------ defects 5 and 8: warnings
def _opts(**kw):
    from addon.blender import cli, properties

    opts = cli.defaults(properties.bake_props())
    for k, v in kw.items():
        setattr(opts, k, v)
    return opts


def test_animated_path_data_is_a_warning(scene):
    path = circle(scene)
    bp = path.data.splines[0].bezier_points[0]
    bp.keyframe_insert("co", frame=1)
    mover = empty("Mover")
    warnings = []
    text = run_bake(bpy.context, scene, [mover], path, _opts(), warn=warnings.append)
    assert "Baked" in text
    assert any("curve data is animated" in w for w in warnings)


def test_far_from_the_origin_warns_with_figures(scene):
    path = circle(scene, radius=2.0, location=(1e6, 5e6, 0.0))
    mover = empty("Mover")
    warnings = []
    run_bake(bpy.context, scene, [mover], path, _opts(), warn=warnings.append)
    assert any("float32" in w and "5e+06" in w for w in warnings), warnings
    near = circle(scene, radius=2.0, location=(3.0, 1.0, 0.0))
    warnings.clear()
    run_bake(bpy.context, scene, [mover], near, _opts(), warn=warnings.append)
    assert not warnings


# ------------------------------------------------------------------ defect 6: modifiers on the path
def bezier_curve_path(scene):
    """Add > Curve > Bezier (two points with handles), at the origin."""
    bpy.ops.curve.primitive_bezier_curve_add()
    return bpy.context.object


def polyline_open(points, left, right) -> np.ndarray:
    u = np.linspace(0.0, 1.0, N_POLY)[:, None]
    bern = np.hstack([(1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3])
    segs = [bern @ np.array([points[k], right[k], left[k + 1], points[k + 1]]) for k in range(len(points) - 1)]
    return np.concatenate(segs)


@pytest.mark.parametrize("strength", [1.0, 0.5])
def test_hooked_path_is_read_as_the_hook_moves_it(scene, strength):
    path = bezier_curve_path(scene)
    bps = path.data.splines[0].bezier_points
    pts = np.array([tuple(b.co) for b in bps])
    left = np.array([tuple(b.handle_left) for b in bps])
    right = np.array([tuple(b.handle_right) for b in bps])
    hook = empty("Hook")
    mod = path.modifiers.new("Hook", "HOOK")
    mod.object = hook  # hooked where it stands (the modifier's inverse matrix), then moved up by 3
    mod.strength = strength
    mod.vertex_indices_set([0, 1, 2])  # the first point with both its handles
    bpy.context.view_layer.update()
    hook.location = (0.0, 0.0, 3.0)
    lift = np.array([0.0, 0.0, 3.0 * strength])
    pts[0] += lift
    left[0] += lift
    right[0] += lift
    mover = empty("Mover")
    assert bake([mover], path) == {"FINISHED"}
    poly = polyline_open(pts, left, right)
    err = off_path(played(scene, mover, range(1, 62, 5)), poly)
    print(f"\nHook strength {strength}: off the hooked path {err:.3g}")
    assert err < 1e-5 * length(poly)


def test_road_with_bevel_and_edge_split_follows_its_centre_line(scene):
    path = circle(scene)
    path.data.bevel_depth = 0.3
    path.modifiers.new("EdgeSplit", "EDGE_SPLIT")
    poly = polyline(path)
    mover = empty("Mover")
    assert bake([mover], path) == {"FINISHED"}
    assert off_path(played(scene, mover, range(1, 62, 5)), poly) < 1e-5 * length(poly)


@pytest.mark.parametrize("kind, setup, name", [
    ("HOOK", lambda m, h: (setattr(m, "object", h), setattr(m, "falloff_radius", 0.5)), "Grab"),
    ("LATTICE", lambda m, h: None, "Grab"),
])
def test_unreadable_path_modifier_is_refused_naming_it(scene, kind, setup, name):
    path = bezier_curve_path(scene)
    hook = empty("Hook", location=(0.0, 0.0, 3.0))
    mod = path.modifiers.new(name, kind)
    setup(mod, hook)
    if kind == "HOOK":
        mod.vertex_indices_set([0, 1, 2])
    mover = empty("Mover")
    select([mover, path], path)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match=f"'{name}'"):
        bpy.ops.spline_motion.bake_along_curve()
    assert scene_fingerprint() == before


# ------------------------------------------------------------------ the check after writing
@pytest.mark.parametrize("keyed, new_action", [(False, False), (True, False), (True, True)])
def test_what_blender_plays_is_checked_and_a_miss_is_put_back(scene, keyed, new_action):
    """A Limit Location that the probe (small channel values) does not reach, but the
    path does: the check after writing finds the object off the path, puts every key
    back and refuses."""
    path = circle(scene)
    mover = empty("Mover")
    if keyed:
        mover.keyframe_insert("location", frame=1)
        mover.location = (0.2, 0.1, 0.0)
        mover.keyframe_insert("location", frame=30)
        scene.frame_set(1)  # no unkeyed edit pending: the values are what the keys give
    con = mover.constraints.new("LIMIT_LOCATION")
    con.use_max_x, con.max_x = True, 1.0
    select([mover, path], path)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="away from the path"):
        bpy.ops.spline_motion.bake_along_curve(new_action=new_action)
    assert scene_fingerprint() == before


# ------------------------------------------------------------------ issue 12, items 10 and 12
def test_new_action_rebakes_reuse_the_action_they_made(scene):
    path = circle(scene)
    mover = empty("Mover")
    mover.keyframe_insert("scale", frame=1)
    original = mover.animation_data.action
    for speed in (2.0, 3.0, 4.0):
        assert bake([mover], path, new_action=True, timing="SPEED", speed=speed) == {"FINISHED"}
    made = mover.animation_data.action
    assert made is not original
    assert sorted(a.name for a in bpy.data.actions) == sorted([original.name, made.name])
    assert original.use_fake_user and original.users == 1  # the fake user keeps it
    assert anim.channels(mover).find("scale", 0) is not None  # the copy kept the other channels
    poly = polyline(path)
    assert off_path(played(scene, mover, range(1, 62, 10)), poly) < 1e-5 * length(poly)


def test_loop_with_a_duration_shorter_than_the_eases_says_what_to_change(scene):
    path = circle(scene)
    mover = empty("Mover")
    select([mover, path], path)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="lengthen the Duration") as err:
        bpy.ops.spline_motion.bake_along_curve(loop=True, timing="DURATION", duration=0.5, ease_in=20, ease_out=20)
    assert "positive finite" not in str(err.value)
    assert scene_fingerprint() == before


# ------------------------------------------------------------------ issue 12, item 5: Spacing
@pytest.mark.parametrize("timing", [dict(), dict(timing="SPEED", speed=9.0, ease_in=10.0)])
def test_spacing_keeps_a_train_exactly_apart_along_the_path(scene, timing):
    from tests.blender.test_ops_bake import Arc, BezierOracle, bezier_path, project

    path = bezier_path(scene)
    oracle = BezierOracle(path)
    arc = Arc(oracle)
    wagons = []
    for name, t in (("W0", 0.5), ("W1", 3.5), ("W2", 1.5), ("W3", 2.5)):  # W1 is furthest along
        wagons.append(empty(name, location=tuple(oracle.point(np.array([t]))[0])))
    spacing = 2.0
    assert bake(wagons, path, spacing=spacing, start_offset=3 * spacing, **timing) == {"FINISHED"}
    order = [bpy.data.objects[n] for n in ("W1", "W3", "W2", "W0")]
    s = np.array([arc.s(project(oracle, played(scene, w))) for w in order])  # (4, frames)
    gaps = s[0] - s[1:]  # behind the leader: spacing, 2 spacing, 3 spacing
    want = spacing * np.arange(1, 4)[:, None]
    err = np.abs(gaps - want).max()
    print(f"\nspacing {spacing} ({timing or 'Frame Range'}): gaps off by at most {err:.3g} (L = {arc.length:.4g})")
    assert err < 1e-5 * arc.length
    assert s[0].max() > 0.95 * arc.length  # the leader goes (nearly) to the end


def test_cli_spacing_bakes_the_same_train(scene, tmp_path):
    from addon.blender import cli
    from tests.blender.test_ops_bake import Arc, BezierOracle, bezier_path, project

    path = bezier_path(scene)
    oracle = BezierOracle(path)
    for name, t in (("A", 0.5), ("B", 2.5)):  # B is further along: it leads
        empty(name, location=tuple(oracle.point(np.array([t]))[0]))
    src = tmp_path / "train.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    out = tmp_path / "train_baked.blend"
    assert cli.main(["bake", str(src), "--objects", "A", "B", "--curve", "Road", "--spacing", "1.5",
                     "--offset", "1.5", "-o", str(out)]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    arc = Arc(BezierOracle(bpy.data.objects["Road"]))
    s = [arc.s(project(oracle, played(scene, bpy.data.objects[n]))) for n in ("B", "A")]
    assert np.abs(s[0] - s[1] - 1.5).max() < 1e-5 * arc.length
