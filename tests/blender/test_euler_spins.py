"""smooth_rotation keeps what Euler keys say (issue 12, items 1 and 2): each keyed Euler
value at its key, as many turns between keys as Blender plays, keys on one channel.

The truth is Blender's own playback of the keys before smoothing (frame_set +
matrix_world, F-curve values) and of what we wrote afterwards."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from mathutils import Euler

import addon
from addon.blender import anim


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 100
    return scene


def wheel(scene, frames, z_degrees, x_degrees=None, mode="XYZ", interpolation="BEZIER", every_channel=False):
    """A cylinder from the Add menu keyed on rotation_euler Z only (X too if given; all
    three with ``every_channel``)."""
    bpy.ops.mesh.primitive_cylinder_add()
    ob = bpy.context.active_object
    ob.rotation_mode = mode
    for i, (f, z) in enumerate(zip(frames, z_degrees)):
        ob.rotation_euler[2] = math.radians(z)
        ob.keyframe_insert("rotation_euler", index=2, frame=f)
        if x_degrees is not None:
            ob.rotation_euler[0] = math.radians(x_degrees[i])
            ob.keyframe_insert("rotation_euler", index=0, frame=f)
        if every_channel:
            ob.keyframe_insert("rotation_euler", frame=f)
    for fc in anim.channels(ob):
        for kp in fc.keyframe_points:
            kp.interpolation = interpolation
    return ob


def playback_turn(scene, ob, f0, f1, per_frame=8):
    """Total angle (radians) the object turns as Blender plays it: sum of the angles
    between world orientations sampled per_frame times a frame."""
    qs = []
    for t in np.linspace(f0, f1, int((f1 - f0) * per_frame) + 1):
        whole = int(math.floor(t))
        scene.frame_set(whole, subframe=float(t - whole))
        qs.append(np.array(ob.matrix_world.to_quaternion(), dtype=float))
    q = np.array(qs)
    # angle between consecutive samples, 2 atan2(|vec(a* b)|, |w(a* b)|) (acos loses small angles)
    w = np.einsum("ij,ij->i", q[:-1], q[1:])
    vec = q[:-1, :1] * q[1:, 1:] - q[1:, :1] * q[:-1, 1:] - np.cross(q[:-1, 1:], q[1:, 1:])
    return float(np.sum(2 * np.arctan2(np.linalg.norm(vec, axis=1), np.abs(w))))


def channel_values(ob, frame):
    chans = anim.channels(ob)
    return [chans.find("rotation_euler", i).evaluate(frame) if chans.find("rotation_euler", i) else None
            for i in range(3)]


def smooth(ob, **kw):
    for o in bpy.context.view_layer.objects:
        o.select_set(o is ob)
    return bpy.ops.spline_motion.smooth_rotation(**kw)


CASES = [
    ((1, 41), (0, 720)),
    ((1, 41), (0, 270)),
    ((1, 21, 41, 61), (0, 190, 380, 570)),
]


@pytest.mark.parametrize("every_channel", [True, False])
@pytest.mark.parametrize("method", ["CATMULL_ROM", "C2", "SQUAD", "SLERP"])
@pytest.mark.parametrize("frames,z", CASES)
def test_spins_are_kept(scene, frames, z, method, every_channel):
    ob = wheel(scene, frames, z, every_channel=every_channel)
    want = playback_turn(scene, ob, frames[0], frames[-1])
    assert smooth(ob, method=method) == {"FINISHED"}
    for f, deg in zip(frames, z):  # the keyed Euler values themselves
        assert abs(channel_values(ob, f)[2] - math.radians(deg)) < 1e-5
    got = playback_turn(scene, ob, frames[0], frames[-1])
    print(f"{method} {z}: keyed {math.degrees(want):.3f} deg played, smoothed {math.degrees(got):.3f}")
    assert abs(got - want) <= 0.01 * want, (math.degrees(got), math.degrees(want))
    if not every_channel:  # keys on one channel: only Z was keyed and only Z is written
        chans = anim.channels(ob)
        assert chans.find("rotation_euler", 0) is None and chans.find("rotation_euler", 1) is None


def test_wheel_turns_evenly_and_does_not_stop(scene):
    """0 -> 720 keyed as a linear spin: Catmull-Rom through two keys turns 18 degrees a frame."""
    ob = wheel(scene, (1, 41), (0, 720), interpolation="LINEAR")
    smooth(ob)
    scene.frame_set(21)
    assert abs(math.degrees(ob.rotation_euler[2]) - 360) < 1e-3
    scene.frame_set(11)
    assert abs(math.degrees(ob.matrix_world.to_euler("XYZ")[2]) - 180) < 1e-3 or \
        abs(abs(math.degrees(ob.matrix_world.to_euler("XYZ")[2])) - 180) < 1e-3


def test_shortest_turns_is_the_euler_filter(scene):
    """The option: a key 360 degrees off does not spin (as after Blender's Discontinuity Filter)."""
    ob = wheel(scene, (1, 41), (0, 270))
    smooth(ob, shortest_turns=True)
    turned = playback_turn(scene, ob, 1, 41)
    assert abs(math.degrees(turned) - 90) < 0.01
    assert abs(math.degrees(channel_values(ob, 41)[2]) + 90) < 1e-3  # the short way: -90


def test_spin_with_a_tilt_on_two_channels(scene):
    """A steered wheel: Z spins 720 while X tilts 0 -> 30 -> 0; keyed values hit, the turn as played."""
    frames = (1, 21, 41)
    ob = wheel(scene, frames, (0, 360, 720), x_degrees=(0, 30, 0))
    want = playback_turn(scene, ob, 1, 41)
    assert smooth(ob) == {"FINISHED"}
    for f, z, x in zip(frames, (0, 360, 720), (0, 30, 0)):
        v = channel_values(ob, f)
        assert abs(v[2] - math.radians(z)) < 1e-5 and abs(v[0] - math.radians(x)) < 1e-5
    got = playback_turn(scene, ob, 1, 41)
    assert abs(got - want) <= 0.01 * want


def test_sparse_keys_keep_the_spin(scene):
    ob = wheel(scene, (1, 21, 41, 61), (0, 190, 380, 570))
    want = playback_turn(scene, ob, 1, 61)
    assert smooth(ob, key_mode="SPARSE") == {"FINISHED"}
    for f, deg in zip((1, 21, 41, 61), (0, 190, 380, 570)):
        assert abs(channel_values(ob, f)[2] - math.radians(deg)) < 1e-5
    assert abs(playback_turn(scene, ob, 1, 61) - want) <= 0.01 * want


def test_bspline_refuses_spins_with_a_clear_message(scene):
    ob = wheel(scene, (1, 41), (0, 720))
    before = [tuple(kp.co) for kp in anim.channels(ob).find("rotation_euler", 2).keyframe_points]
    with pytest.raises(RuntimeError, match="Shortest Turns"):
        smooth(ob, method="BSPLINE")
    assert [tuple(kp.co) for kp in anim.channels(ob).find("rotation_euler", 2).keyframe_points] == before


def test_turntable_other_euler_order(scene):
    ob = wheel(scene, (1, 31), (0, 720), mode="ZXY")
    ob.rotation_euler[0] = 0.3  # a static tilt, not keyed
    want = playback_turn(scene, ob, 1, 31)
    smooth(ob)
    assert abs(channel_values(ob, 31)[2] - math.radians(720)) < 1e-5
    assert abs(playback_turn(scene, ob, 1, 31) - want) <= 0.01 * want
    assert abs(ob.rotation_euler[0] - 0.3) < 1e-7
    assert Euler((0.3, 0, 0)).to_quaternion()  # the static X stays unkeyed
    assert anim.channels(ob).find("rotation_euler", 0) is None


def test_cli_keeps_spins_and_shortest_turns_option(scene, tmp_path):
    from addon.blender import cli

    ob = wheel(scene, (1, 41), (0, 270))
    ob.name = "Wheel"
    src = tmp_path / "wheel.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    for extra, want in (([], 270.0), (["--shortest-turns"], -90.0)):
        out = tmp_path / f"out{len(extra)}.blend"
        assert cli.main(["smooth", str(src), "--objects", "Wheel", "-o", str(out), *extra]) == 0
        bpy.ops.wm.open_mainfile(filepath=str(out))
        z = anim.channels(bpy.data.objects["Wheel"]).find("rotation_euler", 2).evaluate(41)
        assert abs(math.degrees(z) - want) < 1e-3



def played_z(scene, ob, f0: int, f1: int) -> np.ndarray:
    """rotation_euler Z (degrees) as Blender plays it on every frame f0..f1."""
    z = []
    for f in range(f0, f1 + 1):
        scene.frame_set(f)
        z.append(ob.rotation_euler.z)
    return np.degrees(np.array(z))


@pytest.mark.parametrize("method", ["CATMULL_ROM", "C2", "SQUAD"])
@pytest.mark.parametrize("keys", [(0, 400, 720, 800), (0, -400, -720, -800)])
def test_spin_next_to_a_segment_without_extra_turns_keeps_going_forward(scene, method, keys):
    """Keys about one axis that only spin forward (or only backward), slowly enough at the
    ends that the method itself does not overshoot: played forward all the way. A segment
    with no extra whole turn next to one with a turn must not run back (a review found 720
    -> 700.6 -> 800 degrees: the turn-free segment took a reversed axis from rounding noise)."""
    frames = (1, 21, 41, 61)
    ob = wheel(scene, frames, keys)
    assert bpy.ops.spline_motion.smooth_rotation(method=method) == {"FINISHED"}
    z = played_z(scene, ob, 1, 61)
    assert np.abs(z[np.array(frames) - 1] - np.array(keys)).max() < 1e-4  # the keyed values at their keys
    steps = np.diff(z) * np.sign(keys[-1])
    assert steps.min() > 0, (method, keys, steps.min(), int(np.argmin(steps)) + 1)


@pytest.mark.parametrize("keys", [(0, 400, 720, 800), (0, 90, 450, 500), (0, -400, -720, -800)])
def test_c2_spin_is_the_natural_spline_of_the_keyed_angles(scene, keys):
    """Keys about one axis: Smooth C2 is exactly the natural cubic spline through the keyed
    angles (scipy as the oracle), next to turn-free segments too."""
    from scipy.interpolate import CubicSpline

    frames = (1, 21, 41, 61)
    ob = wheel(scene, frames, keys)
    assert bpy.ops.spline_motion.smooth_rotation(method="C2") == {"FINISHED"}
    want = CubicSpline(frames, keys, bc_type="natural")(np.arange(1, 62))
    assert np.abs(played_z(scene, ob, 1, 61) - want).max() < 1e-3  # degrees; float32 keys of up to 800
