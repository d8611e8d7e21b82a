"""retime_motion and keys_to_curve keep what the keys say (issue 12, items 2, 3, 4, 11):
keys on one channel, holds, keys off whole frames, stepped keys. Read back through
Blender (frame_set, matrix_world, F-curve keys)."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest

import addon
from addon.blender import anim


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 120
    return scene


def cube():
    bpy.ops.mesh.primitive_cube_add()
    return bpy.context.active_object


def key_location(ob, frames, points, index=None):
    for f, p in zip(frames, points):
        if index is None:
            ob.location = p
            ob.keyframe_insert("location", frame=f)
        else:
            ob.location[index] = p
            ob.keyframe_insert("location", index=index, frame=f)


def run(op, ob, **kw):
    for o in bpy.context.view_layer.objects:
        o.select_set(o is ob)
    bpy.context.view_layer.objects.active = ob
    return getattr(bpy.ops.spline_motion, op)(**kw)


def world(scene, ob, frames):
    out = []
    for f in frames:
        whole = int(math.floor(f))
        scene.frame_set(whole, subframe=float(f - whole))
        out.append(np.array(ob.matrix_world.translation))
    return np.array(out)


def key_frames(ob, path="location"):
    return {fc.array_index: np.array([kp.co[0] for kp in fc.keyframe_points])
            for fc in anim.channels(ob) if fc.data_path == path}


def test_location_keyed_on_x_only(scene):
    ob = cube()
    ob.location = (0, 3, -1)
    key_location(ob, (1, 30, 60), (0, 2, 10), index=0)
    assert run("retime_motion", ob) == {"FINISHED"}
    assert set(key_frames(ob)) == {0}  # only X was keyed, and only X is written
    p = world(scene, ob, np.arange(1, 61))
    assert np.allclose(p[:, 1:], [3, -1], atol=1e-6)
    step = np.diff(p[:, 0])
    assert step.max() - step.min() < 1e-4 and abs(p[-1, 0] - 10) < 1e-5


def test_keys_to_curve_from_one_channel(scene):
    ob = cube()
    ob.location = (0, 3, -1)
    key_location(ob, (1, 30, 60), (0, 2, 10), index=0)
    assert run("keys_to_curve", ob) == {"FINISHED"}
    curve = [o for o in bpy.data.objects if o.type == "CURVE"][0]
    pts = np.array([bp.co for bp in curve.data.splines[0].bezier_points]) @ np.array(curve.matrix_world)[:3, :3].T
    pts += np.array(curve.matrix_world.translation)
    assert np.allclose(pts[:, 1:], [3, -1], atol=1e-5) and np.allclose(pts[[0, -1], 0], [0, 10], atol=1e-5)


@pytest.mark.parametrize("path_source", ["CATMULL_ROM", "FCURVES"])
def test_holds_stay_holds(scene, path_source):
    """Keys at (10, 0, 0) on frames 40 and 80 stay there in between; the moves before and
    after are each at constant speed within their own frames."""
    ob = cube()
    key_location(ob, (1, 20, 40, 80, 100, 120), [(0, 0, 0), (4, 3, 0), (10, 0, 0), (10, 0, 0), (12, 5, 0),
                                                  (12, 5, 0)])
    assert run("retime_motion", ob, path_source=path_source) == {"FINISHED"}
    p = world(scene, ob, np.arange(40, 81))
    assert np.abs(p - [10, 0, 0]).max() < 1e-6
    p = world(scene, ob, np.arange(100, 121))
    assert np.abs(p - [12, 5, 0]).max() < 1e-6
    for a, b in ((1, 40), (80, 100)):
        step = np.linalg.norm(np.diff(world(scene, ob, np.arange(a, b + 1)), axis=0), axis=1)
        # chords of a constant-speed arc: they shorten only where the path bends hard (at the hold's corner)
        assert (step.max() - step.min()) / step.mean() < (2e-3 if path_source == "FCURVES" else 1e-2)
        assert np.median(np.abs(step - np.median(step))) < 1e-4 * step.mean()


def test_holds_option_off_goes_through(scene):
    ob = cube()
    key_location(ob, (1, 40, 80, 120), [(0, 0, 0), (10, 0, 0), (10, 0, 0), (20, 0, 0)])
    assert run("retime_motion", ob, keep_holds=False) == {"FINISHED"}
    x = world(scene, ob, np.arange(1, 121))[:, 0]  # one speed from the first to the last key: 20 / 119 a frame
    assert np.abs(x - 20 * np.arange(0, 120) / 119).max() < 1e-4


def test_keys_on_whole_frames(scene):
    ob = cube()
    key_location(ob, (1.5, 20.25, 40.75), [(0, 0, 0), (4, 3, 0), (10, 0, 2)])
    assert run("retime_motion", ob) == {"FINISHED"}
    for frames in key_frames(ob).values():
        inner = frames[1:-1]
        assert frames[0] == 1.5 and frames[-1] == 40.75
        assert np.array_equal(inner, np.arange(2, 41)), inner


def test_smooth_keys_on_whole_frames(scene):
    ob = cube()
    for f, z in ((1.5, 0), (20.25, 50), (40.75, 90)):
        ob.rotation_euler[2] = math.radians(z)
        ob.keyframe_insert("rotation_euler", index=2, frame=f)
    assert run("smooth_rotation", ob) == {"FINISHED"}
    frames = key_frames(ob, "rotation_euler")[2]
    assert set(np.setdiff1d(frames, np.arange(2, 41))) == {1.5, 20.25, 40.75}


def test_stepped_keys_with_fcurves_say_why(scene):
    ob = cube()
    key_location(ob, (1, 30, 60), [(0, 0, 0), (6, 0, 0), (12, 0, 0)])
    for fc in anim.channels(ob):
        for kp in fc.keyframe_points:
            kp.interpolation = "CONSTANT"
    with pytest.raises(RuntimeError, match="stepped.*Through Keys"):
        run("retime_motion", ob, path_source="FCURVES")
    assert run("retime_motion", ob, path_source="CATMULL_ROM") == {"FINISHED"}


def test_cli_keeps_holds_and_no_holds_option(scene, tmp_path):
    from addon.blender import cli

    ob = cube()
    ob.name = "Box"
    key_location(ob, (1, 40, 80, 120), [(0, 0, 0), (10, 0, 0), (10, 0, 0), (20, 0, 0)])
    src = tmp_path / "box.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    for extra, want in (([], 10.0), (["--no-holds"], 20 * 59 / 119)):
        out = tmp_path / f"out{len(extra)}.blend"
        assert cli.main(["retime", str(src), "--objects", "Box", "-o", str(out), *extra]) == 0
        bpy.ops.wm.open_mainfile(filepath=str(out))
        x = anim.channels(bpy.data.objects["Box"]).find("location", 0).evaluate(60)
        assert abs(x - want) < 1e-4
