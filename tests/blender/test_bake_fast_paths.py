"""The bake's fast paths, through Blender: a target whose map above its channels cannot
move is not measured frame by frame (no frame_set pass), one whose parent is driven or
NLA-animated still is; the check after writing still finds, at its few frames, what
moves a plain object besides its keys; the one-pass write gives Blender's own automatic
handles and keeps the keys outside the range."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

import addon
from addon.blender import anim
from addon.blender.ops_bake import CHECKS
from addon.blender.write import ChannelKeys, write_channels
from tests.blender.scene_state import scene_fingerprint
from tests.blender.test_targets import FRAMES, bake, circle, empty, length, off_path, parent_ctrl_p, played, polyline

N = FRAMES[1] - FRAMES[0] + 1


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = FRAMES
    yield scene
    addon.unregister()


def _baked_counting_frames(objects, path, **kw) -> tuple[set, int]:
    """(the operator's result, how many frame changes it made)."""
    calls = []

    def count(scene_, *_args):
        calls.append(scene_.frame_current)

    bpy.app.handlers.frame_change_post.append(count)
    try:
        result = bake(objects, path, **kw)
    finally:
        bpy.app.handlers.frame_change_post.remove(count)
    return result, len(calls)


def _on_path(scene, ob, path) -> float:
    poly = polyline(path)
    return off_path(played(scene, ob), poly) / length(poly)


# ------------------------------------------------------------------ static maps: no frame_set pass
@pytest.mark.parametrize("parented", [False, True])
def test_a_target_whose_parents_stand_still_is_not_measured_frame_by_frame(scene, parented):
    path = circle(scene, radius=3.0)
    mover = empty("Mover", location=(0.4, -0.2, 0.1))
    if parented:  # Ctrl+P to a still, turned and scaled empty
        rig = empty("Rig", location=(1.0, 2.0, -0.5))
        rig.rotation_euler = (0.3, -0.2, 0.9)
        rig.scale = (1.5, 1.5, 1.5)
        parent_ctrl_p(mover, rig)
    result, changes = _baked_counting_frames([mover], path, orientation="FOLLOW")
    assert result == {"FINISHED"}
    assert changes <= CHECKS + 1, changes  # the check after writing and its restore only
    assert _on_path(scene, mover, path) < 1e-5


def _driven_rig():
    rig = empty("Rig")
    fc = rig.driver_add("location", 0)
    fc.driver.type = "SCRIPTED"
    fc.driver.expression = "frame * 0.05"  # a simple expression: evaluated without Python
    return rig


def _nla_rig():
    rig = empty("Rig")
    rig.keyframe_insert("location", frame=1)
    rig.location = (0.0, 2.0, 1.0)
    rig.keyframe_insert("location", frame=61)
    ad = rig.animation_data
    action = ad.action
    track = ad.nla_tracks.new()
    track.strips.new("Move", 1, action)
    ad.action = None  # the motion plays from the strip below, not from an active action
    return rig


@pytest.mark.parametrize("make_rig", [_driven_rig, _nla_rig], ids=["driver", "nla_strip"])
def test_a_parent_moved_by_a_driver_or_an_nla_strip_is_measured(scene, make_rig):
    path = circle(scene, radius=3.0)
    rig = make_rig()
    mover = empty("Mover")
    parent_ctrl_p(mover, rig)
    scene.frame_set(30)
    assert np.abs(np.array(rig.matrix_world.translation)).max() > 0.5  # the rig moves
    scene.frame_set(1)
    result, changes = _baked_counting_frames([mover], path)
    assert result == {"FINISHED"}
    assert changes >= N  # one measuring pass over the range
    assert _on_path(scene, mover, path) < 1e-5


# ------------------------------------------------------------------ the check after writing, plain objects
def test_the_check_after_writing_finds_a_rig_script_moving_a_plain_object(scene):
    """A frame-change handler (a rig script) lifts the object from frame 31 on: nothing
    read before writing shows it (no frame_set pass for a plain object), the check after
    writing plays it at its frames, puts the keys back and refuses."""
    path = circle(scene, radius=3.0)
    mover = empty("Mover")
    mover.keyframe_insert("location", frame=1)
    mover.location = (1.0, 0.0, 0.0)
    mover.keyframe_insert("location", frame=61)
    scene.frame_set(1)

    def lift(scene_, *_args):
        mover.delta_location = (0.0, 0.0, 1.0 if scene_.frame_current > 30 else 0.0)

    bpy.app.handlers.frame_change_pre.append(lift)
    try:
        before = scene_fingerprint()
        keys_before = [np.array([tuple(k.co) for k in fc.keyframe_points]) for fc in anim.channels(mover)]
        with pytest.raises(RuntimeError, match="away from the path.*something else moves it"):
            bake([mover], path)
        assert scene_fingerprint() == before
        keys_after = [np.array([tuple(k.co) for k in fc.keyframe_points]) for fc in anim.channels(mover)]
        assert len(keys_after) == len(keys_before)
        assert all(np.array_equal(a, b) for a, b in zip(keys_before, keys_after))
    finally:
        bpy.app.handlers.frame_change_pre.remove(lift)


# ------------------------------------------------------------------ the write
def _handles(fc) -> np.ndarray:
    kp = fc.keyframe_points
    out = np.empty((2, 2 * len(kp)), np.float32)
    kp.foreach_get("handle_left", out[0])
    kp.foreach_get("handle_right", out[1])
    return out


def test_dense_keys_get_blenders_own_automatic_handles(scene):
    """The one-pass write (no kept keys) ends with the handles that Blender's fc.update()
    gives the same keys, bit for bit, and plays the values."""
    rng = np.random.default_rng(3)
    frames = np.arange(1.0, 402.0)
    values = np.cumsum(rng.normal(size=frames.size))
    ours = empty("Ours")
    ours.keyframe_insert("location", index=0, frame=500)  # a key inside the range, replaced
    write_channels(ours, [ChannelKeys("location", 0, frames, values)], frame_range=(1.0, 600.0))
    ref = empty("Reference")
    ref.keyframe_insert("location", index=0, frame=1)
    fc_ref = anim.channels(ref).find("location", 0)
    kp = fc_ref.keyframe_points
    kp.clear()
    kp.add(frames.size)
    kp.foreach_set("co", np.stack([frames, values], -1).astype(np.float32).ravel())
    kp.foreach_set("interpolation", np.full(frames.size, 1, np.int32))
    fc_ref.update()
    fc = anim.channels(ours).find("location", 0)
    assert len(fc.keyframe_points) == frames.size
    assert np.array_equal(_handles(fc), _handles(fc_ref))
    assert {k.interpolation for k in fc.keyframe_points} == {"LINEAR"}
    for f in (1, 57, 200, 401):
        scene.frame_set(f)
        assert ours.location.x == pytest.approx(float(np.float32(values[f - 1])), abs=1e-6)


@pytest.mark.parametrize("outside", ["first", "last", "middle, keys out of frame order"])
def test_a_key_outside_the_range_is_kept(scene, outside):
    """A key outside the range is kept exactly, wherever it is: first, last, or in the
    middle of keys a script left out of frame order (foreach_set without fc.update(),
    found by review: deciding from the first and last keys lost it)."""
    ob = empty("Ob")
    kept_frame = {"first": 0.0, "last": 30.0}.get(outside, 100.0)
    for f, v in ((kept_frame, 5.0), (10.0, 1.0), (15.0, 2.0)):
        ob.location.x = v
        ob.keyframe_insert("location", index=0, frame=f)
    fc = anim.channels(ob).find("location", 0)
    if outside.startswith("middle"):  # frames 10, 100, 15 as a script may leave them
        kp = fc.keyframe_points
        kp.foreach_set("co", np.array([10.0, 1.0, 100.0, 5.0, 15.0, 2.0], np.float32))
        assert [k.co[0] for k in kp] == [10.0, 100.0, 15.0]
    kept = next(k for k in fc.keyframe_points if k.co[0] == kept_frame)
    kept_fields = (tuple(kept.co), tuple(kept.handle_left), tuple(kept.handle_right), kept.interpolation)
    frames = np.arange(5.0, 21.0)
    write_channels(ob, [ChannelKeys("location", 0, frames, np.sin(frames))], frame_range=(5.0, 20.0))
    co = np.array([tuple(k.co) for k in fc.keyframe_points])
    assert len(co) == frames.size + 1
    k = next(k for k in fc.keyframe_points if k.co[0] == kept_frame)
    assert (tuple(k.co), tuple(k.handle_left), tuple(k.handle_right), k.interpolation) == kept_fields
    inside = co[(co[:, 0] >= 5.0) & (co[:, 0] <= 20.0)]
    assert np.array_equal(inside[:, 0], frames.astype(np.float32))
    assert np.allclose(inside[:, 1], np.sin(frames), atol=1e-6)
