"""A fast run of the demo (``python -m demo`` with fewer frames): it builds, bakes with
the CLI, saves, measures through Blender and plots."""

from __future__ import annotations

import bpy
import numpy as np

from addon.blender import anim
from demo.run import parse, run


def test_demo_end_to_end(tmp_path):
    out = run(parse(["--frames", "60", "--output", str(tmp_path)]))
    assert out["blend"].is_file() and out["plot"].is_file() and out["plot"].stat().st_size > 10_000
    ours, follow_path, camera = out["rows"]
    for row in (ours, camera):
        assert row.step_spread < 1e-4 and row.off_curve < 1e-5 * row.length and row.travelled < 1e-5 * row.length
    live = out["rebaked"]  # the road edited after the bake, then rebake: the car is on the new road
    assert live.step_spread < 1e-4 and live.off_curve < 1e-5 * live.length and live.travelled < 1e-5 * live.length
    assert abs(live.length - ours.length) > 1e-3 * ours.length  # the edit changed the road
    assert follow_path.step_spread > 10 * ours.step_spread and follow_path.off_curve > 100 * ours.off_curve
    # the sign flip: Blender's keyed interpolation turns the long way; the smoothed prop does not
    assert out["smooth_turns"].sum() < out["keyed_turns"].sum() - 90
    assert np.isclose(out["smooth_turns"].sum(), 500.0, rtol=2e-3)  # five 100-degree turns, the short way
    # the rig: the forearm bone's -q key turns the long way as keyed; smoothed, its four 80-degree turns the short
    # way at an even angular speed (keys evenly spaced about one axis)
    arm_keyed, arm_smooth = out["arm_keyed_turns"], out["arm_smooth_turns"]
    assert arm_keyed.sum() > 320.0 + 90.0 and arm_keyed.max() / arm_keyed.min() > 10.0
    assert np.isclose(arm_smooth.sum(), 320.0, rtol=2e-3)
    assert arm_smooth.max() / arm_smooth.min() < 1.01 and arm_smooth.max() < 0.2 * arm_keyed.max()
    # the saved file holds the bake
    bpy.ops.wm.open_mainfile(filepath=str(out["blend"]))
    car = bpy.data.objects["Car"]
    assert car.animation_data is not None and car.animation_data.action is not None
    chans = anim.channels(bpy.data.objects["Arm"])
    assert len(chans.find('pose.bones["Forearm"].rotation_quaternion', 0).keyframe_points) > 5  # the smoothed keys
