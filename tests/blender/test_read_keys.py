"""read_keys against Blender: fcurve.evaluate, frame_set, mathutils rotations (both APIs)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from mathutils import Euler, Quaternion  # noqa: E402

from addon.blender.anim import channels  # noqa: E402
from addon.blender.errors import SplineMotionError  # noqa: E402
from addon.blender.read_keys import (  # noqa: E402
    FCurveEvaluator,
    axis_angle_to_quaternion,
    keyed_values,
    location_keys,
    rotation_keys,
)
from addon.core.euler import from_euler  # noqa: E402

RNG = np.random.default_rng(7)
HANDLE_TYPES = ("FREE", "ALIGNED", "VECTOR", "AUTO", "AUTO_CLAMPED")
EASINGS = ("SINE", "QUAD", "CUBIC", "QUART", "QUINT", "EXPO", "CIRC", "BACK", "BOUNCE", "ELASTIC")


def enum_values(prop: str, names) -> np.ndarray:
    items = bpy.types.Keyframe.bl_rna.properties[prop].enum_items
    return np.array([items[n].value for n in names], np.int32)


def new_object(name="Mover"):
    ob = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def make_fcurve(ob, data_path, index, frames, values, interpolation, handle_type, free_handles=None):
    """An F-curve with keys written in bulk; FREE handles given, others computed by update()."""
    fc = channels(ob, create=True).ensure(data_path, index)
    kp = fc.keyframe_points
    kp.add(len(frames))
    kp.foreach_set("co", np.c_[frames, values].astype(np.float32).ravel())
    kp.foreach_set("interpolation", enum_values("interpolation", interpolation))
    ht = enum_values("handle_left_type", [handle_type] * len(frames))
    kp.foreach_set("handle_left_type", ht)
    kp.foreach_set("handle_right_type", ht)
    if free_handles is not None:
        kp.foreach_set("handle_left", free_handles[0].astype(np.float32).ravel())
        kp.foreach_set("handle_right", free_handles[1].astype(np.float32).ravel())
    fc.update()
    return fc


def sample_frames(fc, pad=6.0):
    """4 samples per frame over the keyed range, plus some extrapolation either side."""
    a, b = fc.range()
    return np.arange(np.floor(a) - pad, np.ceil(b) + pad + 1e-9, 0.25)


def blender_values(fc, frames):
    return np.array([fc.evaluate(float(f)) for f in frames])


def random_keys(n=9):
    frames = np.cumsum(RNG.uniform(0.6, 9.0, n)) + 1.0
    frames[::3] = np.round(frames[::3])  # some keys on whole frames, some between
    return frames, RNG.uniform(-2.0, 2.0, n)


def free_handles(frames, values, overlap=False):
    """Random FREE handles; with ``overlap`` some reach past the neighbouring key in time."""
    n = len(frames)
    reach = RNG.uniform(0.1, 2.5 if overlap else 0.45, (2, n)) * np.r_[np.diff(frames), 3.0][None]
    left = np.c_[frames - reach[0], values + RNG.normal(size=n)]
    right = np.c_[frames + reach[1], values + RNG.normal(size=n)]
    return left, right


def test_fcurve_evaluator_every_handle_type_and_interpolation(scene):
    ob = new_object()
    worst = {}
    count = 0
    for handle, extrap, ipo in itertools.product(HANDLE_TYPES, ("CONSTANT", "LINEAR"),
                                                 ("BEZIER", "LINEAR", "CONSTANT", "MIXED")):
        for overlap in ((False, True) if handle == "FREE" else (False,)):
            frames, values = random_keys()
            n = len(frames)
            interp = [ipo] * n if ipo != "MIXED" else list(RNG.choice(["BEZIER", "LINEAR", "CONSTANT"], n))
            hand = free_handles(frames, values, overlap) if handle == "FREE" else None
            fc = make_fcurve(ob, "location", count % 3, frames, values, interp, handle, hand)
            fc.extrapolation = extrap
            t = sample_frames(fc)
            err = np.abs(FCurveEvaluator(fc)(t) - blender_values(fc, t)).max()
            key = f"{handle}/{ipo}"
            worst[key] = max(worst.get(key, 0.0), err)
            count += 1
            channels(ob).remove(fc)
    print(f"\nF-curves, Blender {bpy.app.version_string}: {count} curves, 4 samples per frame; max error per "
          "handle type / interpolation:\n" + "\n".join(f"  {k}: {v:.2e}" for k, v in worst.items()))
    assert max(worst.values()) < 1e-6


def test_fcurve_evaluator_corner_cases(scene):
    """One key, two keys on close frames, flat handles, keys a hair apart from samples."""
    ob = new_object()
    cases = [
        ([5.0], [1.5]),
        ([1.0, 1.00005, 8.0], [0.0, 1.0, -1.0]),
        ([1.0, 4.0, 9.0], [0.5, 0.5, 0.5]),
        ([0.3, 2.7, 2.75, 6.1], [1.0, -1.0, 2.0, 0.0]),
    ]
    for frames, values in cases:
        for extrap in ("CONSTANT", "LINEAR"):
            fc = make_fcurve(ob, "location", 0, frames, values, ["BEZIER"] * len(frames), "AUTO_CLAMPED")
            fc.extrapolation = extrap
            t = np.concatenate([sample_frames(fc, 3.0), np.array(frames) + 5e-5, np.array(frames) - 2e-4])
            assert np.abs(FCurveEvaluator(fc)(t) - blender_values(fc, t)).max() < 1e-6
            channels(ob).remove(fc)


def test_easing_interpolations_match(scene):
    ob = new_object()
    worst = 0.0
    for ipo in EASINGS:
        frames, values = random_keys(5)
        fc = make_fcurve(ob, "location", 1, frames, values, [ipo] * 5, "AUTO_CLAMPED")
        t = sample_frames(fc, 2.0)
        worst = max(worst, np.abs(FCurveEvaluator(fc)(t) - blender_values(fc, t)).max())
        channels(ob).remove(fc)
    assert worst < 1e-6


def test_fcurve_derivative_against_differences(scene):
    ob = new_object()
    frames, values = random_keys()
    fc = make_fcurve(ob, "location", 0, frames, values, ["BEZIER"] * len(frames), "FREE",
                     free_handles(frames, values, overlap=True))
    fc.extrapolation = "LINEAR"
    ev = FCurveEvaluator(fc)
    t = sample_frames(fc) + 0.125  # away from the keys
    h = 1e-3
    numeric = (blender_values(fc, t + h) - blender_values(fc, t - h)) / (2 * h)
    scale = 1.0 + np.abs(numeric)
    assert np.max(np.abs(ev.derivative(t) - numeric) / scale) < 2e-3  # float32 differences


def test_vectorized_over_any_shape(scene):
    ob = new_object()
    frames, values = random_keys()
    fc = make_fcurve(ob, "location", 0, frames, values, ["BEZIER"] * len(frames), "AUTO")
    t = sample_frames(fc)[:40].reshape(4, 10)
    ev = FCurveEvaluator(fc)
    assert ev(t).shape == (4, 10)
    assert np.array_equal(ev(t).ravel(), ev(t.ravel()))


# ------------------------------------------------------------------ keyed data
def test_location_keys_union_of_frames(scene):
    ob = new_object()
    for i, fr in enumerate(([1, 10, 20], [1, 5, 20], [3, 20])):
        for f in fr:
            scene.frame_set(f)
            ob.location[i] = RNG.uniform(-3, 3)
            ob.keyframe_insert("location", index=i, frame=f)
    frames, values = location_keys(ob)
    assert frames.tolist() == [1, 3, 5, 10, 20]
    for f, v in zip(frames, values):
        scene.frame_set(int(f))
        assert np.allclose(v, ob.location[:], atol=1e-6)


def test_scalar_property_and_custom_path(scene):
    ob = new_object()
    ob.empty_display_size = 1.0
    for f, v in ((1, 0.5), (12, 2.0), (30, 1.0)):
        ob.empty_display_size = v
        ob.keyframe_insert("empty_display_size", frame=f)
    frames, values = keyed_values(ob, "empty_display_size")
    assert values.shape == (3, 1) and np.allclose(values[:, 0], [0.5, 2.0, 1.0])


@pytest.mark.parametrize("mode", ["QUATERNION", "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "AXIS_ANGLE"])
def test_rotation_keys_every_mode(scene, mode):
    ob = new_object()
    ob.rotation_mode = mode
    key_frames = [1, 7, 15, 31]
    for f in key_frames:
        if mode == "QUATERNION":
            ob.rotation_quaternion = RNG.normal(size=4) * 1.7  # not unit: Blender normalizes
            ob.keyframe_insert("rotation_quaternion", frame=f)
        elif mode == "AXIS_ANGLE":
            ob.rotation_axis_angle = [RNG.uniform(-4, 4), *RNG.normal(size=3)]
            ob.keyframe_insert("rotation_axis_angle", frame=f)
        else:
            ob.rotation_euler = RNG.uniform(-3, 3, 3)
            ob.keyframe_insert("rotation_euler", frame=f)
    frames, q = rotation_keys(ob)
    assert frames.tolist() == key_frames
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0)
    for f, qi in zip(frames, q):
        scene.frame_set(int(f))
        expected = np.array(ob.matrix_basis.to_quaternion())
        assert min(np.abs(qi - expected).max(), np.abs(qi + expected).max()) < 1e-6


def test_rotation_conversions_against_mathutils():
    e = RNG.uniform(-4, 4, (20, 3))
    for order in ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"):
        ours = from_euler(e, order)
        ref = np.array([Euler(x, order).to_quaternion()[:] for x in e])
        assert np.abs(ours - ref).max() < 1e-12 or np.allclose(np.abs((ours * ref).sum(1)), 1, atol=1e-12)
    aa = np.c_[RNG.uniform(-5, 5, 20), RNG.normal(size=(20, 3))]
    aa[3, 1:] = 0
    ref = np.array([Quaternion(x[1:], x[0]).normalized()[:] if np.any(x[1:]) else (1, 0, 0, 0) for x in aa])
    assert np.allclose(np.abs((axis_angle_to_quaternion(aa) * ref).sum(1)), 1.0, atol=1e-12)


def test_bad_input_messages_and_scene_unchanged(scene):
    ob = new_object("Still")
    with pytest.raises(SplineMotionError, match="'Still' has no animation"):
        location_keys(ob)
    ob.rotation_mode = "XYZ"
    for f in (1, 10):
        ob.keyframe_insert("rotation_euler", index=0, frame=f)
        ob.keyframe_insert("rotation_euler", index=2, frame=f)
    state = (ob.rotation_euler[:], ob.location[:], [(fc.data_path, fc.array_index, len(fc.keyframe_points))
                                                    for fc in channels(ob)])
    ob.rotation_euler[1] = 0.25  # not keyed: its static value (keys on some channels are fine)
    frames, q = rotation_keys(ob)
    want = np.array(Euler((ob.rotation_euler[0], 0.25, ob.rotation_euler[2]), "XYZ").to_quaternion())
    assert np.allclose(np.abs(q @ want), 1.0, atol=1e-6)
    state = (ob.rotation_euler[:], ob.location[:], [(fc.data_path, fc.array_index, len(fc.keyframe_points))
                                                    for fc in channels(ob)])
    with pytest.raises(SplineMotionError, match="no keys on location"):
        location_keys(ob)
    with pytest.raises(SplineMotionError, match="no property"):
        keyed_values(ob, "no_such_thing")
    assert state == (ob.rotation_euler[:], ob.location[:], [(fc.data_path, fc.array_index,
                                                            len(fc.keyframe_points)) for fc in channels(ob)])
    fc = channels(ob).find("rotation_euler", 0)
    fc.modifiers.new("NOISE")
    with pytest.raises(SplineMotionError, match="has modifiers"):
        FCurveEvaluator(fc)
