"""Review fixes for Smooth Rotation / Retime keys: axis-angle spins, spins about several
axes, measured against Blender's own playback (frame_set + matrix_world, F-curve values)."""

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
    scene.frame_start, scene.frame_end = 1, 100
    return scene


def world_quats(scene, ob, frames) -> np.ndarray:
    """World orientations (n, 4) as Blender plays them at ``frames`` (subframes too)."""
    out = []
    for t in frames:
        whole = int(math.floor(t))
        scene.frame_set(whole, subframe=float(t - whole))
        out.append(np.array(ob.matrix_world.to_quaternion(), dtype=float))
    return np.array(out)


def step_angles(q: np.ndarray) -> np.ndarray:
    """Angles (n - 1,) between consecutive unit quaternions (radians)."""
    w = np.abs(np.einsum("ij,ij->i", q[:-1], q[1:]))
    return 2 * np.arccos(np.clip(w, -1.0, 1.0))


def angular_velocity(q: np.ndarray) -> np.ndarray:
    """World rotation vectors (n - 1, 3) from each sample to the next (radians per step)."""
    from mathutils import Quaternion

    out = []
    for a, b in zip(q[:-1], q[1:]):
        d = Quaternion(b) @ Quaternion(a).conjugated()
        if d.w < 0:
            d.negate()
        axis, angle = d.to_axis_angle()
        out.append(np.array(axis) * angle)
    return np.array(out)


def axis_angle_ob(scene, frames, degrees):
    bpy.ops.mesh.primitive_cylinder_add()
    ob = bpy.context.active_object
    ob.rotation_mode = "AXIS_ANGLE"
    for f, d in zip(frames, degrees):
        ob.rotation_axis_angle = (math.radians(d), 0.0, 0.0, 1.0)
        ob.keyframe_insert("rotation_axis_angle", frame=f)
    return ob


@pytest.mark.parametrize("end", [720.0, 270.0, 400.0])
def test_axis_angle_spin_kept(scene, end):
    """An axis-angle wheel keyed 0 -> end degrees about Z turns as Blender played it (not the short way)."""
    ob = axis_angle_ob(scene, (1, 49), (0.0, end))
    fr = np.arange(1, 49.01, 0.25)
    before = step_angles(world_quats(scene, ob, fr)).sum()
    assert math.degrees(before) == pytest.approx(end, abs=0.1)
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    after = step_angles(world_quats(scene, ob, fr)).sum()
    assert math.degrees(after) == pytest.approx(end, abs=0.1)
    angle = anim.channels(ob).find("rotation_axis_angle", 0)
    assert angle.evaluate(49) == pytest.approx(math.radians(end), abs=1e-5)
    assert angle.evaluate(1) == pytest.approx(0.0, abs=1e-5)


def test_axis_angle_shortest_turns(scene):
    """Shortest Turns applies to axis-angle keys too: 0 -> 270 turns 90 degrees the other way."""
    ob = axis_angle_ob(scene, (1, 49), (0.0, 270.0))
    assert bpy.ops.spline_motion.smooth_rotation(shortest_turns=True) == {"FINISHED"}
    after = step_angles(world_quats(scene, ob, np.arange(1, 49.01, 0.25))).sum()
    assert math.degrees(after) == pytest.approx(90.0, abs=0.1)


@pytest.mark.parametrize("method", ["CATMULL_ROM", "C2"])
def test_spin_about_two_axes_smooth_at_keys(scene, method):
    """Euler X 0/60/60/120, Z 0/0/400/420 at 1/21/41/61: no kink at the keys, keyed values
    hit, total turn as played."""
    bpy.ops.mesh.primitive_cube_add()
    ob = bpy.context.active_object
    frames = (1, 21, 41, 61)
    xs, zs = (0, 60, 60, 120), (0, 0, 400, 420)
    for f, x, z in zip(frames, xs, zs):
        ob.rotation_euler = (math.radians(x), 0.0, math.radians(z))
        ob.keyframe_insert("rotation_euler", frame=f)
    segments = [np.arange(a, b + 0.01, 0.125) for a, b in ((1, 21), (21, 41), (41, 61))]
    played = np.array([step_angles(world_quats(scene, ob, g)).sum() for g in segments])
    w_play = angular_velocity(world_quats(scene, ob, np.arange(1, 62)))
    assert bpy.ops.spline_motion.smooth_rotation(method=method) == {"FINISHED"}
    turned = np.array([step_angles(world_quats(scene, ob, g)).sum() for g in segments])
    assert turned[1] == pytest.approx(played[1], rel=0.01)  # the spin: 400 degrees as played
    # the other segments turn a little more (the smooth motion carries speed through the keys), never a turn
    np.testing.assert_allclose(turned, played, rtol=0.35)
    w = angular_velocity(world_quats(scene, ob, np.arange(1, 62)))
    jumps = np.linalg.norm(np.diff(w, axis=0), axis=1)  # jumps[i]: change of velocity at frame i + 2
    at_keys = jumps[[19, 39]]
    elsewhere = np.delete(jumps, [18, 19, 38, 39])
    play_jumps = np.linalg.norm(np.diff(w_play, axis=0), axis=1)
    assert at_keys.max() <= elsewhere.max()
    assert at_keys.max() <= play_jumps[[19, 39]].max()
    chans = anim.channels(ob)
    for i, vals in ((0, xs), (2, zs)):
        fc = chans.find("rotation_euler", index=i)
        got = np.array([fc.evaluate(f) for f in frames])
        np.testing.assert_allclose(got, np.radians(vals), atol=1e-5)
