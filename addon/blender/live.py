"""Auto update: with ``scene.spline_motion.auto_update`` on, editing a path re-bakes the
objects that follow it, from a ``depsgraph_update_post`` handler.

The handler does nothing while it runs (re-entry), while paused (``paused()``: the
CLI), during playback or rendering, or when no ID a recipe depends on (the path object
and its data, the target, its parents and its constraints' targets (recursively), their
data and actions, the scene; for a bone's bake, its armature object, data and action,
and the objects its bone chain's constraints read) was moved, reshaped or re-keyed
(selection and display updates do not count). Otherwise it compares fingerprints and
re-bakes only recipes whose inputs changed: the update that follows its own write finds
the fresh fingerprints equal and stops there. Keys edited by hand are left alone (the
panel says so).
"""

from __future__ import annotations

import contextlib
import traceback

import bpy
from bpy.app.handlers import persistent

from . import recipes

_STATE = {"busy": False, "paused": 0, "on": set()}  # on: scenes seen with auto update on


@contextlib.contextmanager
def paused():
    """No auto update inside the block."""
    _STATE["paused"] += 1
    try:
        yield
    finally:
        _STATE["paused"] -= 1


def _playing_or_rendering() -> bool:
    if bpy.app.is_job_running("RENDER"):
        return True
    wm = getattr(bpy.context, "window_manager", None)
    for win in getattr(wm, "windows", ()):
        if win.screen is not None and win.screen.is_animation_playing:
            return True
    return False


def _bone_dependencies(ob) -> list:
    """For the bone recipes of ``ob`` (an armature object): the armature itself (its
    action holds the parent bones' keys, its data the rest pose) and the objects the
    constraints of each baked bone's chain read, with what moves them."""
    bakes = recipes.bone_recipes(ob)
    out = [ob] if bakes else []
    for r in bakes:
        pb = recipes.target_of(ob, r)
        if pb is None:
            continue
        for b in recipes.bone_chain(pb):
            for q, _sub in (pair for c in b.constraints for pair in recipes.constraint_subtargets(c)):
                if q != ob:
                    out += [q, *recipes.dependencies(q)]
    return out


def _depends_on(scene, ob) -> set[int]:
    """Pointers of every ID the recipes of ``ob`` read."""
    ids = {ob.as_pointer(), scene.as_pointer()}
    for p in [*recipes.dependencies(ob), *_bone_dependencies(ob)]:  # parents and constraint targets, recursively
        for idb in (p, getattr(p, "data", None)):
            if idb is None:
                continue
            ids.add(idb.as_pointer())
            ad = getattr(idb, "animation_data", None)
            if ad is not None and ad.action is not None:
                ids.add(ad.action.as_pointer())
    for r in ob.spline_motion_bakes:
        if r.path is not None:
            ids.add(r.path.as_pointer())
            if r.path.data is not None:
                ids.add(r.path.data.as_pointer())
    return ids


def _changed(depsgraph) -> set[int]:
    """Pointers of the IDs the depsgraph updated in a way a bake can depend on: objects
    moved or reshaped, curve data, actions (a parent's keys), the scene (range, fps).
    Selection and other display-only updates do not count."""
    out = set()
    for u in depsgraph.updates:
        ident = u.id.original
        if isinstance(ident, bpy.types.Object) and not (u.is_updated_geometry or u.is_updated_transform):
            continue
        out.add(ident.as_pointer())
    return out


def stale_recipes(scene, changed: set[int]) -> dict:
    """{(object pointer, recipe index): CHANGED} for the recipes that depend on an ID in
    ``changed`` (pointers) and whose inputs changed (keys edited by hand excluded)."""
    out = {}
    if not changed:
        return out
    with recipes.batch():  # reads only
        for ob in recipes.baked_objects(scene):
            if changed.isdisjoint(_depends_on(scene, ob)):
                continue
            for i, r in enumerate(ob.spline_motion_bakes):
                if recipes.stale(scene, ob, r):
                    out[(ob.as_pointer(), i)] = recipes.CHANGED
    return out


@persistent
def on_depsgraph_update(scene, depsgraph=None) -> None:
    """``depsgraph_update_post``: bring the bakes that depend on what changed up to date."""
    if _STATE["busy"] or _STATE["paused"] or depsgraph is None:
        return
    settings = getattr(scene, "spline_motion", None)
    if settings is None or not settings.auto_update:
        _STATE["on"].discard(scene.as_pointer())
        return
    if _playing_or_rendering():
        return
    if scene.as_pointer() not in _STATE["on"]:  # just turned on (or a file just loaded): every stale bake
        _STATE["on"].add(scene.as_pointer())
        _update(bpy.context, scene, lambda: _all_stale(scene))
        return
    _update(bpy.context, scene, lambda: stale_recipes(scene, _changed(depsgraph)))


def _update(context, scene, find) -> None:
    """Re-bake the recipes ``find()`` returns ({(object pointer, index): state}),
    guarded against re-entry; errors are printed, never raised into Blender's update."""
    _STATE["busy"] = True
    try:
        known = find()
        if known:
            from .ops_update import update_bakes

            pointers = {key[0] for key in known}
            targets = [ob for ob in recipes.baked_objects(scene) if ob.as_pointer() in pointers]
            for o in update_bakes(context, scene, targets, known=known):
                if o.status in {"updated", "failed"}:
                    print(f"Spline Motion auto update: {o.line()}")
    except Exception:  # a handler must never break Blender's update
        traceback.print_exc()
    finally:
        _STATE["busy"] = False


def _all_stale(scene) -> dict:
    with recipes.batch():  # reads only
        return {(ob.as_pointer(), i): recipes.CHANGED for ob in recipes.baked_objects(scene)
                for i, r in enumerate(ob.spline_motion_bakes) if recipes.stale(scene, ob, r)}


@persistent
def on_load(*_args) -> None:
    """``load_post``: a new file: its scenes are new to auto update."""
    _STATE["on"].clear()


_HANDLERS = (("depsgraph_update_post", on_depsgraph_update), ("load_post", on_load))


def _remove(handlers, fn) -> None:
    """Remove ``fn`` and any copy a previous registration of this module left."""
    for h in [h for h in handlers if h is fn or (getattr(h, "__name__", "") == fn.__name__
                                                 and getattr(h, "__module__", "") == __name__)]:
        handlers.remove(h)


def register_extra() -> None:
    for name, fn in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        _remove(handlers, fn)
        handlers.append(fn)


def unregister_extra() -> None:
    for name, fn in _HANDLERS:
        _remove(getattr(bpy.app.handlers, name), fn)
    _STATE["on"].clear()
