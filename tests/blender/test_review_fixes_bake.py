"""Review fixes of Bake Along Curve, measured through Blender (frame_set, evaluated
matrix_world): constraints acting in part of the range are refused (or baked right),
never baked off the path with FINISHED."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from tests.blender.test_targets import bake, empty, off_path, played, polyline, scene  # noqa: F401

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
def long_scene(scene):  # noqa: F811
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


def test_sparse_rotation_keys_stay_within_the_tolerance_up_to_the_last_frame(scene):  # noqa: F811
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
