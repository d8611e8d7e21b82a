"""spline_motion.keys_to_curve and spline_motion.retime_motion, read back through
Blender (to_mesh of the evaluated curve, frame_set, matrix_world), with the
``splines`` package (Catmull-Rom, UnitSpeedAdapter) and dense F-curve sampling
(fcurve.evaluate) as oracles."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
import splines

import addon
from addon.blender import anim

KEYS = {1: (0.0, 0.0, 0.0), 11: (3.0, 1.0, 0.5), 41: (5.0, 5.0, -1.0), 61: (1.0, 7.0, 0.0), 70: (-2.0, 6.0, 1.0)}


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 80
    return scene


def select(obs):
    bpy.context.view_layer.update()
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob in obs)
    bpy.context.view_layer.objects.active = obs[0]


def keyed(scene, parent=None):
    ob = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(ob)
    if parent is not None:
        ob.parent = parent
    for f, p in KEYS.items():
        ob.location = p
        ob.keyframe_insert("location", frame=f)
    return ob


def rotated_parent(scene):
    p = bpy.data.objects.new("Rig", None)
    scene.collection.objects.link(p)
    p.location = (1.0, -1.0, 2.0)
    p.rotation_euler = (0.2, 0.4, -0.6)
    p.scale = (2.0, 1.0, 0.5)
    return p


def world_keys(parent):
    m = np.array(parent.matrix_world) if parent is not None else np.eye(4)
    pts = np.array(list(KEYS.values()))
    return pts @ m[:3, :3].T + m[:3, 3]


def track(scene, ob, frames):
    out = []
    for f in frames:
        scene.frame_set(int(f))
        out.append(np.array(ob.matrix_world.translation))
    return np.array(out)


def test_keys_to_curve_is_the_centripetal_catmull_rom(scene):
    parent = rotated_parent(scene)
    ob = keyed(scene, parent)
    select([ob])
    assert bpy.ops.spline_motion.keys_to_curve() == {"FINISHED"}
    curve_ob = bpy.data.objects["Mover Path"]
    assert curve_ob.type == "CURVE" and len(curve_ob.data.splines) == 1
    # the new curve is what the user works on next: selected and active, the source deselected
    assert bpy.context.view_layer.objects.active == curve_ob and curve_ob.select_get() and not ob.select_get()
    sp = curve_ob.data.splines[0]
    assert sp.type == "BEZIER" and len(sp.bezier_points) == len(KEYS)
    pts = world_keys(parent)
    co = np.array([bp.co for bp in sp.bezier_points])
    assert np.abs(co - pts).max() < 1e-5
    # Blender's evaluated points against the splines package's centripetal Catmull-Rom
    res = sp.resolution_u
    mesh = curve_ob.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
    got = np.array([v.co for v in mesh.vertices])
    cr = splines.CatmullRom(pts, alpha=0.5)
    grid = np.asarray(cr.grid)
    u = np.arange(res) / res
    params = np.concatenate([grid[i] + u * (grid[i + 1] - grid[i]) for i in range(len(pts) - 1)] + [grid[-1:]])
    want = np.array([cr.evaluate(t) for t in params])
    assert got.shape == want.shape
    assert np.abs(got - want).max() < 1e-5 * np.ptp(pts, axis=0).max()


def test_keys_to_curve_needs_two_keys(scene):
    ob = bpy.data.objects.new("Lonely", None)
    scene.collection.objects.link(ob)
    ob.keyframe_insert("location", frame=1)
    select([ob])
    n = len(bpy.data.objects)
    with pytest.raises(RuntimeError, match="location key"):
        bpy.ops.spline_motion.keys_to_curve()
    assert len(bpy.data.objects) == n


def test_retime_is_constant_world_speed_along_the_catmull_rom(scene):
    parent = rotated_parent(scene)
    ob = keyed(scene, parent)
    rot_before = ob.rotation_euler.copy()
    select([ob])
    assert bpy.ops.spline_motion.retime_motion() == {"FINISHED"}
    f0, f1 = min(KEYS), max(KEYS)
    frames = np.arange(f0, f1 + 1)
    got = track(scene, ob, frames)
    pts = world_keys(parent)
    unit = splines.UnitSpeedAdapter(splines.CatmullRom(pts, alpha=0.5))
    length = unit.grid[-1]
    s = (frames - f0) / (f1 - f0) * length
    s[-1] = length * (1 - 1e-12)  # the splines package refuses s = L
    sub = np.r_[0:len(s):4, len(s) - 1]  # the peer is slow: every 4th frame and the last
    want = np.array([unit.evaluate(x) for x in s[sub]])
    assert np.linalg.norm(got[sub] - want, axis=1).max() < 1e-5 * length
    # keys at the ends stay where they were; nothing else keyed
    assert np.abs(got[0] - pts[0]).max() < 1e-5 and np.abs(got[-1] - pts[-1]).max() < 1e-5
    assert {fc.data_path for fc in anim.channels(ob)} == {"location"}
    assert ob.rotation_euler == rot_before


def test_retime_along_the_fcurves_as_they_are(scene):
    ob = keyed(scene)
    f0, f1 = min(KEYS), max(KEYS)
    chans = anim.channels(ob)
    # the path the F-curves trace now, densely sampled by Blender itself
    dense_t = np.linspace(f0, f1, 200 * (f1 - f0) + 1)
    dense = np.array([[chans.find("location", i).evaluate(t) for i in range(3)] for t in dense_t])
    seg = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    select([ob])
    assert bpy.ops.spline_motion.retime_motion(path_source="FCURVES") == {"FINISHED"}
    frames = np.arange(f0, f1 + 1)
    got = track(scene, ob, frames)
    # on the old path, at equal distances along it
    d = np.linalg.norm(got[:, None, :] - dense[None], axis=-1)
    nearest = d.argmin(axis=1)
    assert d.min(axis=1).max() < 1e-4 * cum[-1]
    s = cum[nearest]
    want = (frames - f0) / (f1 - f0) * cum[-1]
    assert np.abs(s - want).max() < 2e-4 * cum[-1]


def _sparse_retime_error(scene, ob, tol):
    f0, f1 = min(KEYS), max(KEYS)
    select([ob])
    assert bpy.ops.spline_motion.retime_motion(key_mode="SPARSE", tolerance_location=tol) == {"FINISHED"}
    fcs = [anim.channels(ob).find("location", i) for i in range(3)]
    t = np.linspace(f0, f1, 8 * (f1 - f0) + 1)
    got = np.array([[fc.evaluate(x) for fc in fcs] for x in t])
    unit = splines.UnitSpeedAdapter(splines.CatmullRom(np.array(list(KEYS.values())), alpha=0.5))
    length = unit.grid[-1]
    s = np.minimum((t - f0) / (f1 - f0) * length, length * (1 - 1e-12))
    want = np.array([unit.evaluate(x) for x in s])
    frames = np.array([kp.co[0] for kp in fcs[0].keyframe_points])
    return np.linalg.norm(got - want, axis=1).max(), frames


def test_sparse_retime_within_tolerance(scene):
    ob = keyed(scene)
    f0, f1 = min(KEYS), max(KEYS)
    tol = 1e-3
    err, frames = _sparse_retime_error(scene, ob, tol)
    assert len(frames) < (f1 - f0) / 3
    assert err <= tol * 1.05


def test_sparse_retime_never_more_keys_than_frames(scene, capfd):
    """A tolerance whole-frame keys cannot meet at the Catmull-Rom joints (curvature
    jumps): a key on every frame there, never more than the frames, and a WARNING that
    says the largest error, which Blender shows."""
    ob = keyed(scene)
    f0, f1 = min(KEYS), max(KEYS)
    err, frames = _sparse_retime_error(scene, ob, 2e-5)
    assert len(frames) <= f1 - f0 + 1 and np.array_equal(frames, np.round(frames))
    out = capfd.readouterr().out
    import re

    said = float(re.search(r"Warning: .*largest error between frames is ([0-9.e+-]+) scene units", out).group(1))
    assert err > 2e-5 and abs(err - said) <= 0.05 * said + 1e-6
