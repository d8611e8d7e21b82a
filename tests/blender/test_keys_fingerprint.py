"""The live-bake keys fingerprint (``recipes.keys_fingerprint``): every edit that changes
what the keys play marks the bake EDITED, whatever the interpolation, and an edit that
plays nothing (easing or handle types of LINEAR keys, a handle no Bezier segment uses)
does not; recipes stored by earlier versions (the v1 and v2 digests) still read
UP_TO_DATE until their keys are edited."""

from __future__ import annotations

import bpy
import pytest

from addon.blender import anim, recipes
from tests.blender.scenes import convoy as _convoy
from tests.blender.scenes import edit_road, prepare, select
from tests.blender.test_ops_bake import FRAMES, bezier_path


@pytest.fixture
def scene(scene):
    return prepare(scene, FRAMES)


def _state(scene, ob):
    return recipes.state(scene, ob, ob.spline_motion_bakes[0])


def _key(ob, index=0, k=40):
    return anim.channels(ob).find("location", index).keyframe_points[k]


def _store_digest(ob):
    """Store the keys' current digest in the recipe, as a bake or an update does."""
    r = ob.spline_motion_bakes[0]
    r.keys = recipes.keys_fingerprint(ob, recipes.channels_of(r), r.frame_start, r.frame_end)


def test_a_fresh_bake_is_up_to_date_and_stores_the_current_format(scene):
    _road, car, _van = _convoy(scene)
    assert car.spline_motion_bakes[0].keys.startswith(recipes.KEYS_V3)
    assert _state(scene, car) == recipes.UP_TO_DATE


@pytest.mark.parametrize("edit", [
    "value", "frame", "interpolation", "easing on SINE", "Bezier handle",
    "left handle after a Bezier key", "Back's overshoot", "Elastic's period", "mute",
])
def test_every_edit_that_changes_playback_marks_the_bake_edited(scene, edit):
    _road, car, _van = _convoy(scene)
    kp = _key(car)
    if edit == "Bezier handle":  # make the key Bezier first: that alone is an edit ...
        kp.interpolation = "BEZIER"
        kp.handle_left_type = kp.handle_right_type = "FREE"
        _store_digest(car)
        assert _state(scene, car) == recipes.UP_TO_DATE
        kp.handle_right.y += 0.25  # ... then only the handle moves
    elif edit == "Back's overshoot":
        kp.interpolation = "BACK"
        _store_digest(car)
        kp.back = 2.5
    elif edit == "easing on SINE":
        kp.interpolation = "SINE"
        _store_digest(car)
        kp.easing = "EASE_OUT"  # AUTO is ease in for SINE
    elif edit == "value":
        kp.co.y += 1e-3
    elif edit == "frame":
        kp.co.x += 0.25
    elif edit == "interpolation":
        kp.interpolation = "CONSTANT"
    elif edit == "left handle after a Bezier key":
        _key(car, k=39).interpolation = "BEZIER"
        kp.handle_left_type = "FREE"
        _store_digest(car)
        kp.handle_left.y -= 0.4
    elif edit == "Elastic's period":
        kp.interpolation = "ELASTIC"
        _store_digest(car)
        kp.period = 0.5
    elif edit == "mute":
        anim.channels(car).find("location", 0).mute = True
    assert _state(scene, car) == recipes.EDITED, edit


@pytest.mark.parametrize("edit", [
    "easing", "handle types", "handle positions", "handle types before a Bezier key",
    "easing of a Bezier key", "AUTO easing to its default on SINE", "Back's overshoot on SINE",
    "handle types of a Bezier key",
])
def test_an_edit_that_plays_nothing_keeps_the_bake_up_to_date_and_following(scene, edit):
    """The baked keys are LINEAR: their easing, handle types and handle positions play
    nothing (Blender draws a straight line between them). Before, easing and handle-type
    edits read EDITED, and Update Bakes then skipped the bake with a warning: it stopped
    following its road."""
    road, car, _van = _convoy(scene)
    fc = anim.channels(car).find("location", 0)
    kp = _key(car)
    if edit == "easing":
        for k in fc.keyframe_points:
            k.easing = "EASE_IN_OUT"
    elif edit == "handle types":
        kp.handle_left_type, kp.handle_right_type = "VECTOR", "FREE"
        _key(car, k=41).handle_left_type = "AUTO"
        fc.update()
    elif edit == "handle positions":
        kp.handle_left_type = kp.handle_right_type = "FREE"
        kp.handle_left.y += 2.0
        kp.handle_right.x -= 0.3
    elif edit == "handle types before a Bezier key":  # key 40 Bezier: its left handle plays nothing
        kp.interpolation = "BEZIER"
        _store_digest(car)
        kp.handle_left_type = "FREE"
        kp.handle_left.y += 2.0
    elif edit == "easing of a Bezier key":
        kp.interpolation = "BEZIER"
        _store_digest(car)
        kp.easing = "EASE_OUT"
    elif edit == "AUTO easing to its default on SINE":  # AUTO is ease in for SINE
        kp.interpolation = "SINE"
        _store_digest(car)
        kp.easing = "EASE_IN"
    elif edit == "Back's overshoot on SINE":
        kp.interpolation = "SINE"
        _store_digest(car)
        kp.back = 3.0
    elif edit == "handle types of a Bezier key":  # the handles stay where they are
        kp.interpolation = "BEZIER"
        kp.handle_left_type = kp.handle_right_type = "FREE"
        kp.handle_right.y += 0.3
        fc.update()
        _store_digest(car)
        played = fc.evaluate(kp.co.x + 0.5)
        kp.handle_left_type, kp.handle_right_type = "VECTOR", "ALIGNED"
        assert (kp.handle_left_type, kp.handle_right_type) == ("VECTOR", "ALIGNED")
        assert fc.evaluate(kp.co.x + 0.5) == played
    assert _state(scene, car) == recipes.UP_TO_DATE, edit
    edit_road(road)
    bpy.context.view_layer.update()
    assert _state(scene, car) == recipes.CHANGED
    r = car.spline_motion_bakes[0]
    before = recipes.keys_fingerprint(car, recipes.channels_of(r), r.frame_start, r.frame_end)
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    r = car.spline_motion_bakes[0]
    assert recipes.keys_fingerprint(car, recipes.channels_of(r), r.frame_start, r.frame_end) != before  # re-baked
    assert _state(scene, car) == recipes.UP_TO_DATE


@pytest.mark.parametrize("version", ["v1", "v2"])
def test_a_recipe_stored_by_an_earlier_version_reads_up_to_date_then_edited(scene, version):
    _road, car, _van = _convoy(scene)
    r = car.spline_motion_bakes[0]
    old = recipes._keys_fingerprint_v1 if version == "v1" else recipes._keys_fingerprint_v2
    r.keys = old(car, recipes.channels_of(r), r.frame_start, r.frame_end)
    assert r.keys.startswith(recipes.KEYS_V2) == (version == "v2")
    assert not r.keys.startswith(recipes.KEYS_V3)
    assert _state(scene, car) == recipes.UP_TO_DATE
    _key(car, 1).co.y -= 0.5
    assert _state(scene, car) == recipes.EDITED
    assert bpy.ops.spline_motion.update_bakes(force=True) == {"FINISHED"}
    assert car.spline_motion_bakes[0].keys.startswith(recipes.KEYS_V3)
    assert _state(scene, car) == recipes.UP_TO_DATE


@pytest.mark.parametrize("case", ["every frame", "follow path, quaternion", "sparse keys", "keys kept outside"])
def test_the_digest_a_bake_records_is_the_one_its_keys_read_back_give(scene, case):
    """A bake records its keys' digest from the values it wrote (no read-back of co): it
    is the digest of the keys as Blender stores them, read back, bit for bit."""
    road = bezier_path(scene)
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    opts = {}
    if case == "follow path, quaternion":
        car.rotation_mode = "QUATERNION"
        opts = dict(orientation="FOLLOW")
    elif case == "sparse keys":
        opts = dict(orientation="FOLLOW", key_mode="SPARSE")
    elif case == "keys kept outside":
        for f in (scene.frame_start - 20, scene.frame_end + 20):
            car.location = (f, 0.0, 0.0)
            car.keyframe_insert("location", frame=f)
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve(**opts) == {"FINISHED"}
    r = car.spline_motion_bakes[0]
    read_back = recipes.keys_fingerprint(car, recipes.channels_of(r), r.frame_start, r.frame_end)
    assert r.keys == read_back
    assert _state(scene, car) == recipes.UP_TO_DATE


def test_in_nla_tweak_mode_a_hand_edit_of_the_baked_keys_is_kept(scene):
    """Baked in tweak mode on a strip at frame 101 (keys at action frames 1..50): the
    recipe's digest covers those keys, so a hand edit reads EDITED and Update Bakes keeps
    it (before, the digest looked at action frames 101..150, held no key, and an update
    would have overwritten the edit)."""
    scene.frame_start, scene.frame_end = 101, 150
    road = bezier_path(scene)
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    car.keyframe_insert("location", frame=1)
    car.location.x = 3.0
    car.keyframe_insert("location", frame=50)
    ad = car.animation_data
    ad.nla_tracks.new().strips.new("Drive", 101, ad.action).select = True
    ad.action = None
    ad.use_tweak_mode = True
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    fc = anim.channels(car).find("location", 0)
    assert fc.keyframe_points[0].co[0] == 1.0 and fc.keyframe_points[-1].co[0] == 50.0
    assert _state(scene, car) == recipes.UP_TO_DATE
    fc.keyframe_points[20].co.y += 5.0
    fc.update()
    edited = fc.keyframe_points[20].co.y
    assert _state(scene, car) == recipes.EDITED
    edit_road(road)
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert anim.channels(car).find("location", 0).keyframe_points[20].co.y == edited


def _plays(ob, f0: float, f1: float):
    """Every location channel evaluated by Blender from 10 frames before to 10 after."""
    import numpy as np

    frames = np.arange(f0 - 10.0, f1 + 10.001, 0.25)
    return np.array([[fc.evaluate(f) for f in frames] for fc in anim.channels(ob) if fc.data_path == "location"])


@pytest.mark.parametrize("keys", ["EVERY", "SPARSE"])
@pytest.mark.parametrize("extrapolation", ["CONSTANT", "LINEAR"])
@pytest.mark.parametrize("edit", ["last key CONSTANT", "last key BEZIER", "first key's left handle",
                                  "last key's right handle"])
def test_the_ends_of_the_keys_count_only_where_the_extrapolation_plays_them(scene, keys, extrapolation, edit):
    """The last key's interpolation and right handle and the first key's left handle play
    only the extrapolation: with Constant extrapolation nothing (before: read EDITED), with
    Linear the slope beyond the keys where Blender uses them (measured): EDITED exactly
    when what Blender plays, inside or outside the range, changed."""
    road = bezier_path(scene)
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    select([car], road)
    assert bpy.ops.spline_motion.bake_along_curve(key_mode=keys) == {"FINISHED"}
    r = car.spline_motion_bakes[0]
    for fc in anim.channels(car):
        fc.extrapolation = extrapolation
    _store_digest(car)
    assert _state(scene, car) == recipes.UP_TO_DATE
    before = _plays(car, r.frame_start, r.frame_end)
    for fc in anim.channels(car):
        kp = fc.keyframe_points
        if edit.startswith("last key "):
            kp[-1].interpolation = edit.split()[-1]
        elif edit == "first key's left handle":
            kp[0].handle_left_type = "FREE"
            kp[0].handle_left.y += 0.7
        else:
            kp[-1].handle_right_type = "FREE"
            kp[-1].handle_right.y += 0.7
    changed = bool(abs(_plays(car, r.frame_start, r.frame_end) - before).max() > 1e-6)
    if extrapolation == "CONSTANT":
        assert not changed  # measured: plays nothing ...
    assert _state(scene, car) == (recipes.EDITED if changed else recipes.UP_TO_DATE)
