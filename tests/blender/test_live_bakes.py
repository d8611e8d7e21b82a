"""Live bakes: recipes, ``spline_motion.update_bakes``, auto update, ``rebake``.

Every check reads the scene back as Blender plays it (``frame_set`` + evaluated
``matrix_world``) and measures it against an independent oracle of the edited road
(``test_ops_bake``: its own Bezier evaluation, arc length by Gauss-Legendre checked by
scipy's quad, projection by Newton).
"""

from __future__ import annotations

import hashlib

import bpy
import numpy as np
import pytest

from addon.blender import cli, recipes
from tests.blender.scene_state import scene_fingerprint
from tests.blender.scenes import convoy as _convoy
from tests.blender.scenes import edit_road as _edit_road
from tests.blender.scenes import prepare
from tests.blender.scenes import select as _select
from tests.blender.test_ops_bake import FRAMES, Arc, BezierOracle, figures, track

TOL = 1e-5  # of the path length: off the curve, and distance travelled by each frame
STEP_TOL = 1e-4  # spread of the per-frame steps (uniform speed)


@pytest.fixture
def scene(scene):
    return prepare(scene, FRAMES)


def _on_road(scene, road, *objects) -> list[tuple]:
    bpy.context.view_layer.update()
    oracle = BezierOracle(road)
    arc = Arc(oracle)
    return [figures(oracle, arc, track(scene, ob)) for ob in objects]


def _follows(f) -> bool:
    return f[0] <= TOL and f[1] <= TOL and f[2] <= STEP_TOL


def _location_keys(ob) -> np.ndarray:
    """(n, 2) frames and values of the location X keys."""
    from addon.blender import anim

    kp = anim.channels(ob).find("location", 0).keyframe_points
    buf = np.empty(2 * len(kp), np.float32)
    kp.foreach_get("co", buf)
    return buf.reshape(-1, 2)


def test_recipe_records_the_bake(scene):
    road, car, van = _convoy(scene)
    for i, ob in enumerate((car, van)):
        (r,) = ob.spline_motion_bakes
        assert r.path == road and (r.frame_start, r.frame_end) == FRAMES and r.order == i
        assert recipes.options_of(r).timing == "RANGE" and recipes.state(scene, ob, r) == recipes.UP_TO_DATE
    assert car.spline_motion_bakes[0].bake_id == van.spline_motion_bakes[0].bake_id


def test_update_follows_the_edited_path_and_a_second_update_changes_nothing(scene, capsys):
    road, car, van = _convoy(scene)
    assert all(_follows(f) for f in _on_road(scene, road, car, van))
    _edit_road(road)
    before = _on_road(scene, road, car, van)
    assert not any(_follows(f) for f in before)  # the edit moved the road away from the keys
    assert [recipes.state(scene, ob, ob.spline_motion_bakes[0]) for ob in (car, van)] == [recipes.CHANGED] * 2
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    after = _on_road(scene, road, car, van)
    with capsys.disabled():
        print(f"\nafter update, Blender {bpy.app.version_string}: " + "; ".join(
            f"{ob.name} off/L {f[0]:.2g} travelled/L {f[1]:.2g} spread {f[2]:.2g}" for ob, f in zip((car, van), after)))
    assert all(_follows(f) for f in after), after
    state = scene_fingerprint()
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert scene_fingerprint() == state  # every F-curve bit-identical


def test_hand_edit_survives_a_plain_update_and_force_rebakes_it(scene):
    from addon.blender import anim
    from addon.blender.ops_update import update_bakes

    road, car, van = _convoy(scene)
    fc = anim.channels(car).find("location", 0)
    fc.keyframe_points[40].co.y += 2.0
    fc.update()
    edited = _location_keys(car).copy()
    _edit_road(road)
    assert recipes.state(scene, car, car.spline_motion_bakes[0]) == recipes.EDITED
    outcomes = {o.name: o for o in update_bakes(bpy.context, scene)}
    assert outcomes["Car"].status == "skipped" and "edited by hand" in outcomes["Car"].line()
    van_keys = _location_keys(van).copy()
    assert outcomes["Van"].status == "skipped"  # baked together with the car: the group is kept whole
    assert np.array_equal(_location_keys(car), edited) and np.array_equal(_location_keys(van), van_keys)
    car_f, van_f = _on_road(scene, road, car, van)
    assert not _follows(van_f) and not _follows(car_f)
    assert bpy.ops.spline_motion.update_bakes(force=True) == {"FINISHED"}
    assert all(_follows(f) for f in _on_road(scene, road, car, van))


def test_operator_warns_naming_the_hand_edited_object(scene, capfd):
    from addon.blender import anim

    road, car, _van = _convoy(scene)
    anim.channels(car).find("location", 1).keyframe_points[10].co.y += 1.0
    _edit_road(road)
    capfd.readouterr()
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    out = capfd.readouterr()
    text = out.out + out.err
    assert "Car: skipped (edited by hand" in text and "2 skipped" in text


def test_auto_update_on_edit_and_view_layer_update(scene):
    road, car, van = _convoy(scene)
    _edit_road(road)
    bpy.context.view_layer.update()  # auto update is off: nothing happens
    assert not any(_follows(f) for f in _on_road(scene, road, car, van))
    scene.spline_motion.auto_update = True
    bpy.context.view_layer.update()
    _edit_road(road, dx=-0.5)
    bpy.context.view_layer.update()  # the handler re-bakes, no operator call
    assert all(_follows(f) for f in _on_road(scene, road, car, van))
    # the path object's transform counts too, and so does the van's parent
    road.location.z += 0.75
    road.rotation_euler.z += 0.2
    bpy.context.view_layer.update()
    assert all(_follows(f) for f in _on_road(scene, road, car, van))
    bpy.data.objects["Rig"].rotation_euler.x += 0.4
    bpy.context.view_layer.update()
    assert all(_follows(f) for f in _on_road(scene, road, car, van))


def test_turning_auto_update_on_brings_stale_bakes_up_to_date(scene):
    road, car, van = _convoy(scene)
    _edit_road(road)
    bpy.context.view_layer.update()
    assert not any(_follows(f) for f in _on_road(scene, road, car, van))
    scene.spline_motion.auto_update = True  # a Python set tags nothing: the next update of the scene counts
    bpy.context.view_layer.update()
    assert not any(_follows(f) for f in _on_road(scene, road, car, van))
    scene.update_tag()
    bpy.context.view_layer.update()
    assert all(_follows(f) for f in _on_road(scene, road, car, van))


def test_auto_update_leaves_bakes_alone_when_nothing_they_use_changed(scene):
    road, car, van = _convoy(scene)
    scene.spline_motion.auto_update = True
    bpy.context.view_layer.update()
    state = scene_fingerprint()
    ids = [ob.spline_motion_bakes[0].inputs + ob.spline_motion_bakes[0].keys for ob in (car, van)]
    bpy.ops.mesh.primitive_uv_sphere_add(location=(5, 5, 5))  # something else changes
    bpy.context.active_object.location.x += 1
    bpy.context.view_layer.update()
    mesh = bpy.context.active_object.data
    bpy.data.objects.remove(bpy.context.active_object)
    bpy.data.meshes.remove(mesh)
    bpy.context.view_layer.update()
    road.data.splines[0].bezier_points[0].radius += 1  # the road changes in a way the bake does not use
    bpy.context.view_layer.update()
    road.data.splines[0].bezier_points[0].radius -= 1
    bpy.context.view_layer.update()
    assert scene_fingerprint() == state
    assert [ob.spline_motion_bakes[0].inputs + ob.spline_motion_bakes[0].keys for ob in (car, van)] == ids


def test_save_reopen_edit_update(scene, tmp_path):
    road, car, van = _convoy(scene)
    path = tmp_path / "live.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    road, car, van = (bpy.data.objects[n] for n in ("Road", "Car", "Van"))
    assert [recipes.state(scene, ob, ob.spline_motion_bakes[0]) for ob in (car, van)] == [recipes.UP_TO_DATE] * 2
    _edit_road(road)
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert all(_follows(f) for f in _on_road(scene, road, car, van))


def test_duplicate_keeps_the_recipe_and_follows_too(scene):
    road, car, van = _convoy(scene)
    _select([van], van)
    bpy.ops.object.duplicate()
    copy = bpy.context.active_object
    assert copy != van and len(copy.spline_motion_bakes) == 1 and copy.spline_motion_bakes[0].path == road
    _edit_road(road)
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert all(_follows(f) for f in _on_road(scene, road, car, van, copy))


def test_forget_keeps_the_keys_and_stops_following(scene):
    road, car, van = _convoy(scene)
    keys = _location_keys(car).copy()
    _select([car], car)
    assert bpy.ops.spline_motion.forget_bake(index=0) == {"FINISHED"}
    assert len(car.spline_motion_bakes) == 0 and np.array_equal(_location_keys(car), keys)
    _edit_road(road)
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    assert np.array_equal(_location_keys(car), keys)
    assert _follows(_on_road(scene, road, van)[0])


def test_select_path(scene):
    road, car, _van = _convoy(scene)
    _select([car], car)
    assert bpy.ops.spline_motion.select_bake_path(index=0) == {"FINISHED"}
    assert bpy.context.active_object == road and list(bpy.context.selected_objects) == [road]


def test_update_scope_selected(scene):
    road, car, van = _convoy(scene)
    _edit_road(road)
    _select([car], car)
    assert bpy.ops.spline_motion.update_bakes(scope="SELECTED") == {"FINISHED"}
    car_f, van_f = _on_road(scene, road, car, van)
    assert _follows(car_f) and _follows(van_f)  # baked together: the scope expands to the whole group


def test_deleted_path_is_skipped_with_a_warning(scene):
    from addon.blender.ops_update import update_bakes

    road, car, van = _convoy(scene)
    keys = _location_keys(car).copy()
    bpy.data.objects.remove(road)
    outcomes = update_bakes(bpy.context, scene)
    assert [o.status for o in outcomes] == ["skipped", "skipped"] and "no longer in the scene" in outcomes[0].line()
    assert np.array_equal(_location_keys(car), keys)


def _lines(capsys) -> list[str]:
    """What the CLI printed, without Blender's own Info lines."""
    return [line for line in capsys.readouterr().out.splitlines() if not line.startswith("Info:")]


def test_rebake_cli(scene, tmp_path, capsys):
    road, car, van = _convoy(scene)
    _edit_road(road)  # the road is edited after the bake, then the file is saved
    src = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    digest = hashlib.sha256(src.read_bytes()).hexdigest()
    out = tmp_path / "shot_rebaked.blend"
    capsys.readouterr()
    assert cli.main(["rebake", str(src), "-o", str(out)]) == 0
    lines = _lines(capsys)
    assert lines[:2] == ["Car: updated (along Road)", "Van: updated (along Road)"] and lines[2].startswith("saved")
    assert hashlib.sha256(src.read_bytes()).hexdigest() == digest
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    road, car, van = (bpy.data.objects[n] for n in ("Road", "Car", "Van"))
    assert all(_follows(f) for f in _on_road(scene, road, car, van))
    assert cli.main(["rebake", str(out), "--objects", "Car", "--overwrite", "-o", str(out)]) == 0
    assert _lines(capsys)[0] == "Car: up to date"


def test_rebake_cli_fails_on_a_file_without_bakes(scene, tmp_path, capsys):
    """A shot with no stored bakes is an error (exit 1, nothing written): a farm counts exit 0 as re-baked."""
    scene.collection.objects.link(bpy.data.objects.new("Empty", None))
    src = tmp_path / "nobake.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    out = tmp_path / "nobake_out.blend"
    capsys.readouterr()
    assert cli.main(["rebake", str(src), "-o", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no stored bakes in the file" in err, err
    assert not out.exists()


def test_rebake_cli_skips_hand_edits_unless_forced(scene, tmp_path, capsys):
    from addon.blender import anim

    road, car, van = _convoy(scene)
    anim.channels(car).find("location", 2).keyframe_points[5].co.y += 1.0
    src = tmp_path / "edited.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src))
    capsys.readouterr()
    assert cli.main(["rebake", str(src)]) == 0
    lines = _lines(capsys)
    assert lines[0].startswith("Car: skipped (edited by hand")
    assert lines[1].startswith("Van: skipped (baked together with Car")
    assert cli.main(["rebake", str(src), "--force", "--overwrite", "-o", str(src)]) == 0
    assert _lines(capsys)[:2] == ["Car: updated (along Road)", "Van: updated (along Road)"]
    bpy.ops.wm.open_mainfile(filepath=str(src))
    road, car = bpy.data.objects["Road"], bpy.data.objects["Car"]
    assert _follows(_on_road(bpy.context.scene, road, car)[0])


def test_panel_shows_the_active_objects_recipe(scene):
    from addon.blender import panel
    from tests.blender.test_register import _draw

    road, car, _van = _convoy(scene)
    context = type("Context", (), {"scene": scene, "active_object": car})()
    record: list = []
    _draw(panel.SPLINE_MOTION_PT_live, context, record)
    assert record == ["auto_update", "spline_motion.update_bakes", "spline_motion.update_bakes",
                      "spline_motion.select_bake_path", "spline_motion.forget_bake"]


def test_moving_parent_rebakes_under_auto_update_and_on_a_parent_key_edit(scene):
    """A van under a rig that is keyed to move: the bake samples the rig per frame; an
    edit of the road, and an edit of the rig's keys, both re-bake it (auto update)."""
    from addon.blender import anim

    road, car, van = _convoy(scene)
    rig = bpy.data.objects["Rig"]
    rig.keyframe_insert("location", frame=FRAMES[0])
    rig.location.x += 3.0
    rig.keyframe_insert("location", frame=FRAMES[1])
    _select([van], road)
    assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
    assert _follows(_on_road(scene, road, van)[0])
    scene.spline_motion.auto_update = True
    bpy.context.view_layer.update()
    _edit_road(road)
    bpy.context.view_layer.update()
    assert all(_follows(f) for f in _on_road(scene, road, car, van))
    key = anim.channels(rig).find("location", 1).keyframe_points[1]
    key.co.y += 2.0
    key.handle_left.y += 2.0
    key.handle_right.y += 2.0
    bpy.context.view_layer.update()
    assert recipes.state(scene, van, van.spline_motion_bakes[0]) == recipes.UP_TO_DATE
    assert _follows(_on_road(scene, road, van)[0])


def test_a_path_that_can_no_longer_be_baked_fails_with_its_reason_and_keys_stay(scene, capfd):
    road, car, van = _convoy(scene)
    state = scene_fingerprint()  # (the road is edited below; the baked objects must stay as they are)
    for bp in road.data.splines[0].bezier_points:  # every point and handle in one spot: zero length
        bp.co = bp.handle_left = bp.handle_right = (1.0, 2.0, 3.0)
    keys = [_location_keys(ob).copy() for ob in (car, van)]
    capfd.readouterr()
    assert bpy.ops.spline_motion.update_bakes() == {"FINISHED"}
    text = "".join(capfd.readouterr())
    assert "Car: failed" in text and "zero length" in text
    assert all(np.array_equal(_location_keys(ob), k) for ob, k in zip((car, van), keys))
    assert [recipes.state(scene, ob, ob.spline_motion_bakes[0]) for ob in (car, van)] == [recipes.CHANGED] * 2
    assert [r for r in scene_fingerprint()[0] if r[0] in ("Car", "Van")] == [
        r for r in state[0] if r[0] in ("Car", "Van")]
