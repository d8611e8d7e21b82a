"""Review fixes of Bake Along Curve, measured through Blender (frame_set, evaluated
matrix_world): constraints acting in part of the range are refused (or baked right),
never baked off the path with FINISHED."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

import addon
from addon.blender import anim
from tests.blender.test_targets import FRAMES, bake, empty, off_path, played, polyline, select


@pytest.fixture
def scene(scene):
    """Its own fixture (bpy 4.2 crashed at exit when a test module imported a fixture from another)."""
    addon.register()
    scene.frame_start, scene.frame_end = FRAMES
    yield scene
    addon.unregister()


RANGE = (1, 100)


def open_path():
    """Add > Curve > Bezier, scaled 2 (Path Animation on, as the primitive has it)."""
    bpy.ops.curve.primitive_bezier_curve_add()
    ob = bpy.context.object
    ob.scale = (2.0, 2.0, 2.0)
    return ob


def cube():
    bpy.ops.mesh.primitive_cube_add(size=0.2)
    return bpy.context.object


def moving_empty():
    target = empty("Hand", location=(3.0, -2.0, 0.0))
    target.keyframe_insert("location", frame=1)
    target.keyframe_insert("rotation_euler", frame=1)
    target.location, target.rotation_euler = (0.0, 5.0, 2.0), (0.5, 0.0, 2.0)
    target.keyframe_insert("location", frame=100)
    target.keyframe_insert("rotation_euler", frame=100)
    return target


def baked_or_refused(ob, path) -> tuple[bool, float]:
    """(FINISHED?, largest distance off the path Blender plays over the range)."""
    try:
        ok = bake([ob], path) == {"FINISHED"}
    except RuntimeError as err:
        print(f"\nrefused: {err}")
        ok = False
    return ok, off_path(played(bpy.context.scene, ob, range(RANGE[0], RANGE[1] + 1)), polyline(path))


@pytest.fixture
def long_scene(scene):
    scene.frame_start, scene.frame_end = RANGE
    return scene


def keyed(con, prop, values):
    for f, v in values:
        setattr(con, prop, v)
        con.keyframe_insert(prop, frame=f)


@pytest.mark.parametrize("case", ["keyed", "constant"])
def test_child_of_with_partial_influence_is_refused_naming_it_and_the_frames(long_scene, case):
    path, ob = open_path(), cube()
    con = ob.constraints.new("CHILD_OF")
    con.target = moving_empty()
    if case == "keyed":  # a pick-up and drop: 1 -> 0.3 -> 1 over frames 40..46
        keyed(con, "influence", ((40, 1.0), (43, 0.3), (46, 1.0)))
    else:
        con.influence = 0.5
    before = played(long_scene, ob, (1, 43, 100))
    with pytest.raises(RuntimeError) as err:
        bake([ob], path)
    msg = str(err.value)
    print(f"\n{case}: {msg}")
    assert "'Child Of'" in msg and "depends on its own" in msg
    if case == "keyed":
        assert "frames 41..45" in msg and "animated" in msg
    else:
        assert "influence 0.5" in msg
    assert np.abs(played(long_scene, ob, (1, 43, 100)) - before).max() == 0.0  # unchanged


def test_child_of_with_influence_keyed_off_and_on_outside_the_range_plays_on_the_path(long_scene):
    """Influence keyed (so probed at every frame) but 1 throughout: baked through."""
    path, ob = open_path(), cube()
    con = ob.constraints.new("CHILD_OF")
    con.target = moving_empty()
    keyed(con, "influence", ((1, 1.0), (100, 1.0)))
    ok, err = baked_or_refused(ob, path)
    assert ok and err < 1e-4, err


def test_limit_distance_acting_mid_range_is_refused_naming_it(long_scene):
    path = open_path()
    poly = polyline(path)
    ob = cube()
    obstacle = empty("Obstacle", location=tuple(poly[int(0.40 * (len(poly) - 1))] + np.array([0.0, 0.0, 0.1])))
    con = ob.constraints.new("LIMIT_DISTANCE")
    con.target, con.distance, con.limit_mode = obstacle, 0.2, "LIMITDIST_OUTSIDE"
    with pytest.raises(RuntimeError, match="'Limit Distance'.* act on its own motion"):
        bake([ob], path)  # before: FINISHED, 0.0998 off the path at frames 30..37
    assert ob.animation_data is None or not ob.animation_data.action  # nothing written


def test_limit_location_with_max_z_keyed_down_is_refused(long_scene):
    path = open_path()
    bp = path.data.splines[0].bezier_points
    bp[0].handle_right, bp[1].handle_left = (-0.5, 0.5, 1.0), (0.5, -0.5, 1.0)
    ob = cube()
    con = ob.constraints.new("LIMIT_LOCATION")
    con.use_max_z = True
    keyed(con, "max_z", ((30, 10.0), (37, 0.0), (45, 10.0)))
    with pytest.raises(RuntimeError, match="Limit Location"):
        bake([ob], path)  # before: FINISHED, 0.39 off the path at frames 37..38
    assert tuple(ob.location) == (0.0, 0.0, 0.0)  # nothing written


# ------------------------------------------------------------------ sparse rotation keys at the range end
def _angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (radians) between the unit-column rotations of two 4x4 world matrices, from
    the skew part of Ra^T Rb (linear in the difference: float32 matrices resolve ~1e-7)."""
    ra = a[:3, :3] / np.linalg.norm(a[:3, :3], axis=0)
    rb = b[:3, :3] / np.linalg.norm(b[:3, :3], axis=0)
    d = ra.T @ rb
    return float(np.arcsin(min(1.0, 0.5 * np.linalg.norm([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]]))))


def test_sparse_rotation_keys_stay_within_the_tolerance_up_to_the_last_frame(scene):
    """Truth: the same motion baked dense at 10x the frame rate over 10x the frames (the
    same seconds), compared with the sparse bake at every tenth of a frame."""
    scene.render.fps, scene.frame_start, scene.frame_end = 240, 1, 1491
    bpy.ops.curve.primitive_bezier_curve_add(location=(0, 0, 0), rotation=(0.3, 0.2, 0.1))
    path = bpy.context.object
    path.scale = (3.0, 3.0, 3.0)
    bp = path.data.splines[0].bezier_points
    bp[1].co, bp[1].handle_left, bp[1].handle_right = (2, 1, 0.5), (1, 2, 0), (3, -1, 1)
    dense, sparse = cube(), cube()
    assert bake([dense], path, orientation="FOLLOW") == {"FINISHED"}
    scene.render.fps, scene.frame_end = 24, 150
    assert bake([sparse], path, orientation="FOLLOW", key_mode="SPARSE") == {"FINISHED"}
    tol = np.radians(0.01)  # the default rotation tolerance
    worst = (0.0, 0.0)
    for big in range(1, 1492):
        scene.frame_set(big)
        truth = np.array(dense.matrix_world)
        f = 1 + (big - 1) / 10
        scene.frame_set(int(f), subframe=f - int(f))
        err = _angle(truth, np.array(sparse.matrix_world))
        worst = max(worst, (err, f))
    print(f"\nsparse rotation: worst {np.degrees(worst[0]):.4g} deg at frame {worst[1]:g} (tolerance 0.01 deg)")
    assert worst[0] < tol * 1.1  # before: 0.0685 deg at frame 149.7 (the end slope was halved)


def test_a_rotation_tolerance_that_cannot_be_met_is_worded_in_degrees():
    from addon.blender.sparse import fit_sparse

    def values(t):  # a corner: 1 radian per frame, turning back at frame 5.5
        return np.abs(np.asarray(t, float)[:, None] - 5.5)

    def slopes(t):
        return np.sign(np.asarray(t, float)[:, None] - 5.5)

    _fit, notes = fit_sparse(1, 10, values, slopes, np.radians(0.01), what="rotation", degrees=True)
    print(notes)
    assert "tolerance 0.01 deg" in notes[0] and "deg" in notes[0].rsplit("is", 1)[1]


# ------------------------------------------------------------------ the path's Twist Method
def helix_ramp(twist: str):
    """A Bezier spiral ramp around world Z (radius 2, climbing 0.1 per half radian, about
    4.8 turns), auto handles, with the given Twist Method."""
    bpy.ops.curve.primitive_bezier_curve_add()
    path = bpy.context.object
    path.data.splines.remove(path.data.splines[0])
    sp = path.data.splines.new("BEZIER")
    sp.bezier_points.add(59)
    for i, p in enumerate(sp.bezier_points):
        a = 0.5 * i
        p.co = (2 * np.cos(a), 2 * np.sin(a), 0.1 * i)
        p.handle_left_type = p.handle_right_type = "AUTO"
    path.data.twist_mode = twist
    return path


def axes(scene, ob, frames) -> np.ndarray:
    """Unit world columns (k, 3, 3) of ``ob`` at ``frames``."""
    out = []
    for f in frames:
        scene.frame_set(f)
        m = np.array(ob.matrix_world)[:3, :3]
        out.append(m / np.linalg.norm(m, axis=0))
    return np.array(out)


def test_z_up_twist_keeps_the_up_axis_up_on_a_spiral_ramp_as_follow_path_does(scene):
    scene.frame_start, scene.frame_end = 1, 200
    path = helix_ramp("Z_UP")
    car = cube()
    assert bake([car], path, orientation="FOLLOW") == {"FINISHED"}
    ref = cube()  # Blender's own Follow Path constraint, Forward Y, Up Z
    con = ref.constraints.new("FOLLOW_PATH")
    con.target, con.use_curve_follow, con.use_fixed_location = path, True, True
    con.forward_axis, con.up_axis = "FORWARD_Y", "UP_Z"
    frames = range(1, 201)
    ours = axes(scene, car, frames)
    theirs = []
    for f in frames:
        con.offset_factor = (f - 1) / 199
        theirs.append(axes(scene, ref, [f])[0])
    theirs = np.array(theirs)
    fwd, up = ours[:, :, 1], ours[:, :, 2]
    want = np.array([0.0, 0.0, 1.0]) - fwd[:, 2:3] * fwd
    want /= np.linalg.norm(want, axis=1, keepdims=True)
    print(f"\nZ-Up: baked up.z min {up[:, 2].min():.4f}; Follow Path up.z min {theirs[:, 2, 2].min():.4f}")
    assert np.abs(up - want).max() < 1e-5  # world Z made perpendicular to the forward axis
    assert up[:, 2].min() > 0.99  # before: -0.96 (rotation-minimizing, upside down at the end)
    assert abs(up[:, 2].min() - theirs[:, 2, 2].min()) < 2e-3


def test_minimum_twist_is_the_rotation_minimizing_frame_as_follow_path_plays_it(scene):
    scene.frame_start, scene.frame_end = 1, 200
    path = helix_ramp("MINIMUM")
    car = cube()
    assert bake([car], path, orientation="FOLLOW") == {"FINISHED"}
    ref = cube()
    con = ref.constraints.new("FOLLOW_PATH")
    con.target, con.use_curve_follow, con.use_fixed_location = path, True, True
    con.forward_axis, con.up_axis, con.offset_factor = "FORWARD_Y", "UP_Z", 1.0
    end_ours, end_theirs = axes(scene, car, [200])[0], axes(scene, ref, [200])[0]
    print(f"\nMinimum: up.z at the end {end_ours[2, 2]:.4f} (Follow Path {end_theirs[2, 2]:.4f})")
    assert abs(end_ours[2, 2] - end_theirs[2, 2]) < 5e-3


def test_tangent_twist_is_refused_naming_it(scene):
    path = helix_ramp("TANGENT")
    car = cube()
    with pytest.raises(RuntimeError, match="Twist Method .* is Tangent"):
        bake([car], path, orientation="FOLLOW")
    assert car.animation_data is None
    assert bake([car], path) == {"FINISHED"}  # without orientation the twist does not matter


# ------------------------------------------------------------------ refusals worded for what they are
@pytest.mark.parametrize("how", ["constraint", "ctrl_p_path_constraint"])
def test_follow_path_to_a_scaled_curve_is_refused_naming_the_constraint_and_the_scale(scene, how):
    bpy.ops.curve.primitive_bezier_curve_add(location=(1, 0, 0), rotation=(0, 0, 0.4))
    path = bpy.context.object
    path.scale = (2.0, 2.0, 2.0)
    ob = cube()
    ob.location = (4.0, 0.0, 0.0)
    if how == "constraint":
        ob.constraints.new("FOLLOW_PATH").target = path
    else:
        select([ob, path], path)
        assert bpy.ops.object.parent_set(type="PATH_CONST") == {"FINISHED"}
    before = played(scene, ob, (1, 30, 61))
    with pytest.raises(RuntimeError, match=r"Follow Path constraint \('.+'\) to 'B.zierCurve', which is scaled "
                                           r"\(2.0, 2.0, 2.0\)"):
        bake([ob], path)  # before: "plays 4 away ... something else moves it"
    assert np.abs(played(scene, ob, (1, 30, 61)) - before).max() == 0.0


@pytest.mark.parametrize("channel", ["delta_location", "delta_rotation_euler"])
def test_keyed_delta_transforms_are_refused_saying_so(scene, channel):
    bpy.ops.curve.primitive_bezier_curve_add()
    path = bpy.context.object
    ob = cube()
    ob.keyframe_insert(channel, frame=1)
    setattr(ob, channel, (0.0, 0.0, 1.5))
    ob.keyframe_insert(channel, frame=61)
    with pytest.raises(RuntimeError, match=f"animated delta transforms \\({channel} keyed"):
        bake([ob], path, orientation="FOLLOW")  # before: "plays turned 85.9 degrees ... something else moves it"
    assert [fc.data_path for fc in anim.channels(ob)] == [channel] * 3  # nothing written


def test_forward_and_up_on_one_axis_must_not_be_parallel(scene):
    bpy.ops.curve.primitive_bezier_curve_add()
    path = bpy.context.object
    ob = cube()
    with pytest.raises(RuntimeError, match=r"forward axis \(Z\) and the up axis \(-Z\) must not be parallel"):
        bake([ob], path, orientation="FOLLOW", forward_axis="POS_Z", up_axis="NEG_Z")


def test_cli_bake_in_a_scene_without_the_objects_says_so(scene, tmp_path, capsys):
    from addon.blender import cli

    bpy.ops.curve.primitive_bezier_curve_add()
    bpy.context.object.name = "Road"
    empty("Car")
    bpy.ops.scene.new(type="EMPTY")
    bpy.context.scene.name = "Empty"
    bpy.context.window.scene = bpy.data.scenes["Scene"]
    src = tmp_path / "in.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    out = tmp_path / "out.blend"
    code = cli.main(["bake", str(src), "--objects", "Car", "--curve", "Road", "--scene", "Empty", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 1 and "not in scene 'Empty'" in err and "'Scene'" in err, err  # before: "plays 2 away"
    assert not out.exists()


def test_a_train_on_a_cyclic_path_without_loop_starts_together_and_ends_spaced(scene):
    """As the README says: on a cyclic path without Loop every car starts at the first
    point, and at the end they stand Spacing apart behind the leader, back at that point."""
    scene.frame_start, scene.frame_end = 1, 100
    bpy.ops.curve.primitive_bezier_circle_add(radius=2.0)
    path = bpy.context.object
    cars = [empty(f"Car{i}", location=(2.0, 0.1 * i, 0.0)) for i in range(3)]
    assert bake(cars, path, spacing=0.5) == {"FINISHED"}
    first = np.array(path.matrix_world) @ np.append(np.array(path.data.splines[0].bezier_points[0].co), 1.0)
    start = np.array([played(scene, c, [1])[0] for c in cars])
    end = np.array([played(scene, c, [100])[0] for c in cars])
    assert np.abs(start - first[:3]).max() < 1e-5  # all at the first point
    d = np.sort(np.linalg.norm(end - first[:3], axis=1))
    chord = 2 * 2.0 * np.sin(np.array([0.0, 0.5, 1.0]) / (2 * 2.0))  # arcs 0, 0.5, 1 on a radius-2 circle
    print(f"\nends {d} vs chords {chord}")
    assert np.abs(d - chord).max() < 2e-3  # the Bezier circle is a circle to ~2.7e-4 of its radius
