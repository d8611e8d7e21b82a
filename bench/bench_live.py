"""Live bakes: the cost of following a path edit, against a fresh bake, in one run.

One object baked along a Bezier road over 250 frames (a key every frame):

- ``fresh bake``: ``bpy.ops.spline_motion.bake_along_curve`` (the baseline);
- ``edit + auto update``: a path point moved, then ``view_layer.update()`` with
  auto update on: the depsgraph update, the handler's fingerprint check and the re-bake
  (the time from the edit to updated keys);
- ``edit, auto update off``: the same edit and ``view_layer.update()`` without the
  handler's work (what Blender spends anyway);
- ``handler, nothing stale (path reshaped)``: one handler call whose depsgraph updates
  name the path (geometry and transform) and the object, nothing a bake uses changed
  (the fingerprint check: the worst no-op);
- ``handler, path selected``: the path named without a geometry or transform update
  (selection, display);
- ``handler, unrelated update``: one handler call whose updates name another object.

Needs the bpy module.
"""

from __future__ import annotations

import statistics
from types import SimpleNamespace

from .timing import Row, best_time

FRAMES = 250
SECTION = "live bake 1 obj 250 frames"


def _median(times: list[float]) -> dict:
    return {"median_ms": 1e3 * statistics.median(times)}


def run() -> list[Row]:
    import bpy

    import addon
    from addon.blender import live, recipes

    from .bench_bake import _road

    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    try:
        scene = bpy.context.scene
        scene.frame_start, scene.frame_end = 1, FRAMES
        road = _road(bpy, scene)
        car = bpy.data.objects.new("Car", None)
        other = bpy.data.objects.new("Other", None)
        for ob in (car, other):
            scene.collection.objects.link(ob)
        car.select_set(True)
        road.select_set(True)
        bpy.context.view_layer.objects.active = road

        bp = road.data.splines[0].bezier_points[3]
        sign = [1.0]

        def edit_and_update():
            sign[0] = -sign[0]
            bp.co.x += 0.25 * sign[0]
            bp.handle_left.x += 0.25 * sign[0]
            bp.handle_right.x += 0.25 * sign[0]
            bpy.context.view_layer.update()

        def timed(fn) -> float:
            return best_time(fn, repeat=1)

        # interleaved, best (and median) of each: the machine's load falls on both alike
        scene.spline_motion.auto_update = True
        fresh, live_update, plain = [], [], []
        for _ in range(25):
            fresh.append(timed(lambda: bpy.ops.spline_motion.bake_along_curve()))
            live_update.append(timed(edit_and_update))
            r = car.spline_motion_bakes[0]
            assert recipes.state(scene, car, r) == recipes.UP_TO_DATE, "the handler did not update"
        scene.spline_motion.auto_update = False
        for _ in range(25):
            plain.append(timed(edit_and_update))  # the edit and the depsgraph, no handler work
        scene.spline_motion.auto_update = True
        bpy.ops.spline_motion.update_bakes()
        bpy.context.view_layer.update()

        def updates(*ids, moved=True):
            return SimpleNamespace(updates=[SimpleNamespace(id=i, is_updated_geometry=moved,
                                                            is_updated_transform=moved) for i in ids])

        reshaped, selected, unrelated = updates(road, road.data, car), updates(road, moved=False), updates(other)
        noop = best_time(lambda: live.on_depsgraph_update(scene, reshaped), repeat=200)
        noop_select = best_time(lambda: live.on_depsgraph_update(scene, selected), repeat=200)
        noop_other = best_time(lambda: live.on_depsgraph_update(scene, unrelated), repeat=200)
        assert car.spline_motion_bakes[0].inputs == r.inputs
    finally:
        addon.unregister()
    return [
        Row(SECTION, "fresh bake (bake_along_curve)", min(fresh), extra=_median(fresh)),
        Row(SECTION, "edit + auto update (view_layer.update)", min(live_update), "fresh bake (bake_along_curve)",
            extra={**_median(live_update), "median_ratio": statistics.median(live_update) / statistics.median(fresh)}),
        Row(SECTION, "edit, auto update off (view_layer.update)", min(plain), "fresh bake (bake_along_curve)",
            extra=_median(plain)),
        Row(SECTION, "handler, nothing stale (path reshaped)", noop, "fresh bake (bake_along_curve)"),
        Row(SECTION, "handler, path selected", noop_select, "fresh bake (bake_along_curve)"),
        Row(SECTION, "handler, unrelated update", noop_other, "fresh bake (bake_along_curve)"),
    ]
