"""Smooth Rotation shows progress on long work (the preferences' Progress Above, in frames
summed over the targets): bones keyed alike advance it per group, the others per target,
in increasing steps up to the whole; short work shows none. Blender's own progress calls
(``window_manager.progress_begin/update/end``) cannot be observed headless, so the test
records what the operator hands ``ops_common.progress``, and checks the keys are the same
as without it (measured through Blender, ``fcurve.evaluate``)."""

from __future__ import annotations

import contextlib
import math

import bpy
import numpy as np
import pytest
from mathutils import Quaternion

import addon
from addon.blender import anim, ops_rotation
from tests.blender.scenes import select_bones

FRAMES = (1, 41, 81, 121)


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 121
    return scene


def _rig():
    """Add > Armature with five bones: three quaternion bones keyed on FRAMES (computed
    together), one on other frames and one in Euler mode (each alone); all selected."""
    bpy.ops.object.armature_add()
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    eb = arm.data.edit_bones
    for i in range(4):
        b = eb.new(f"B{i}")
        b.head, b.tail = (0.3 * i, 0.0, 1.0), (0.3 * i, 0.2, 1.5)
    bpy.ops.object.mode_set(mode="POSE")
    names = [pb.name for pb in arm.pose.bones]
    for n, pb in enumerate(arm.pose.bones):
        frames = FRAMES if n < 3 else (1, 31, 91, 121)
        if n == 4:
            pb.rotation_mode = "YXZ"
        for k, f in enumerate(frames):
            q = Quaternion((0.2 * n, 1.0, 0.3), math.radians(50 * k + 7 * n))
            if n == 4:
                pb.rotation_euler = q.to_euler("YXZ")
                pb.keyframe_insert("rotation_euler", frame=f)
            else:
                pb.rotation_quaternion = q
                pb.keyframe_insert("rotation_quaternion", frame=f)
    select_bones(arm, names)
    return arm


def _recorder(calls):
    @contextlib.contextmanager
    def fake(context, total, threshold=None):
        calls.append(("begin", total))
        yield lambda fraction: calls.append(("update", fraction))
    return fake


def _played(arm) -> np.ndarray:
    out = []
    for fc in anim.channels(arm):
        out.append([fc.evaluate(f) for f in np.arange(1.0, 121.5, 0.5)])
    return np.array(out)


def test_progress_rises_to_the_whole_and_changes_nothing(scene, monkeypatch):
    calls = []
    monkeypatch.setattr(ops_rotation, "progress", _recorder(calls))
    arm = _rig()
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    assert calls[0] == ("begin", 5 * 121)  # frames summed over the five bones
    fractions = [f for kind, f in calls[1:] if kind == "update"]
    assert fractions == [3 / 5, 4 / 5, 1.0]  # the group of three, then the two alone
    with_progress = _played(arm)
    monkeypatch.undo()
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 121
    arm = _rig()
    assert bpy.ops.spline_motion.smooth_rotation() == {"FINISHED"}
    np.testing.assert_array_equal(_played(arm), with_progress)


def test_short_work_shows_no_progress(scene):
    from addon.blender.ops_common import progress

    shown = []

    class WM:
        def progress_begin(self, a, b):
            shown.append("begin")

        def progress_update(self, v):
            shown.append(v)

        def progress_end(self):
            shown.append("end")

    class Ctx:
        window_manager = WM()

    with progress(Ctx(), 100, threshold=2000) as update:
        update(0.5)
    assert shown == []
    with progress(Ctx(), 5000, threshold=2000) as update:
        update(0.5)
    assert shown == ["begin", 500, "end"]


