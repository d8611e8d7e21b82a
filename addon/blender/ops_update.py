"""Live bakes: ``spline_motion.update_bakes`` re-runs the stored recipes whose inputs changed.

Each stale recipe is re-baked through the bake pipeline (``ops_bake.run_bake``) with its
stored options, the objects baked together re-baked together in their original order.
Up-to-date recipes are not touched (their keys stay bit-for-bit); keys edited by hand are
skipped with a warning unless ``force``. Also here: Select Path and Forget for the panel,
and the ``rebake`` command of the CLI.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty

from . import recipes
from .ops_common import USER_ERRORS, SplineMotionOperator


@dataclass
class Outcome:
    """What an update did to one target: ``status`` is one of updated / up to date /
    skipped (edited by hand) / skipped (path missing) / failed; ``detail`` says why."""

    name: str
    status: str
    detail: str = ""

    def line(self) -> str:
        return f"{self.name}: {self.status}" + (f" ({self.detail})" if self.detail else "")


def _recipe(ob, bake_id: str, bone: str = ""):
    """The recipe of ``ob`` (of its bone ``bone``) from the bake ``bake_id`` (looked up
    afresh: re-baking replaces recipes)."""
    return next((r for r in ob.spline_motion_bakes if r.bake_id == bake_id and r.bone == bone), None)


SHARED_ADVICE = "turn on New Action, or make the action single-user first"  # check_editable's, for a bake


def _for_update(why: str) -> str:
    """A bake's refusal, with the advice Update Bakes can follow (it has no New Action)."""
    return why.replace(SHARED_ADVICE, "make the action single-user (Object > Relations > Make Single User > Object "
                       "Animation) and update again, or bake it again with New Action")


def _drop_outside(ob, channels, old: tuple, new: tuple) -> int:
    """Remove the keys an earlier bake wrote (on ``channels``, in the ``old`` frame range)
    that lie outside the ``new`` range of its re-bake; keys outside ``old`` stay.
    Returns how many keys were removed."""
    from . import anim
    from .write import read_key_fields, write_key_fields

    chans = anim.channels(ob) if ob.animation_data else None
    eps, removed = recipes.KEY_EPS, 0
    for data_path, index in channels:
        fc = chans.find(data_path, index) if chans is not None else None
        if fc is None or not len(fc.keyframe_points):
            continue
        data = read_key_fields(fc)
        x = data["co"][:, 0]
        drop = (x >= old[0] - eps) & (x <= old[1] + eps) & ((x < new[0] - eps) | (x > new[1] + eps))
        if drop.any():
            keep = ~drop
            write_key_fields(fc, {k: v[keep] for k, v in data.items()}, int(keep.sum()), np.ones(int(keep.sum()), bool))
            fc.update()
            removed += int(drop.sum())
    return removed


def _detach_copies(members: list) -> list:
    """Take Shift+D copies out of a bake group (``members``: [(object, recipe index)]):
    when objects share a slot, the one the bake was made for (``owner``; for recipes
    older than ``owner``, the first by name) keeps it; each other one gets a bake of its
    own (a new bake id, slot 0: it follows the same path with the same options, alone,
    so at the leader's place). Returns the members that stay."""
    by_slot = {}
    for ob, i in members:
        by_slot.setdefault(ob.spline_motion_bakes[i].order, []).append((ob, i))
    stay = []
    for claim in by_slot.values():
        keep = next(((ob, i) for ob, i in claim if ob.spline_motion_bakes[i].owner == ob.name), claim[0])
        stay.append(keep)
        for ob, i in claim:
            r = ob.spline_motion_bakes[i]
            if (ob, i) != keep:
                r.bake_id, r.order = uuid.uuid4().hex, 0
            r.owner = ob.name
    return stay


def _members(scene, ids) -> dict:
    """{bake id: [(object, recipe index)]} of the bakes ``ids`` in ``scene`` (indices as
    they are now: re-baking replaces a recipe at the end of its object's list, so they are
    looked up afresh before each group is updated)."""
    groups = {}
    for ob in sorted(recipes.baked_objects(scene), key=lambda o: o.name):
        for i, r in enumerate(ob.spline_motion_bakes):
            if r.bake_id in ids:
                groups.setdefault(r.bake_id, []).append((ob, i))
    return groups


def _groups(scene, obs) -> dict:
    """{bake id: [(object, recipe index)]}: every bake of ``obs``, each with all its members
    in ``scene`` (a bake group is updated as a whole: the scope expands to it)."""
    for members in _members(scene, {r.bake_id for ob in obs for r in ob.spline_motion_bakes}).values():
        _detach_copies(members)
    return _members(scene, {r.bake_id for ob in obs for r in ob.spline_motion_bakes})


def _rebake_group(context, scene, bake_id: str, members: list, states: list, force: bool,
                  scoped: set) -> list[Outcome]:
    """Update one bake group (``members``: [(object, recipe index)], ``states`` theirs);
    see ``update_bakes``."""
    from .ops_bake import run_bake

    labels = [recipes.target_label(ob, ob.spline_motion_bakes[i]) for ob, i in members]
    edited = [name for name, st in zip(labels, states) if st == recipes.EDITED]
    if recipes.NO_BONE in states:
        gone = ", ".join(name for name, st in zip(labels, states) if st == recipes.NO_BONE)
        return [Outcome(name, "skipped", "its bone is no longer in the armature (deleted or renamed): bake it again"
                        if st == recipes.NO_BONE else f"baked together with {gone}, whose bone is no longer in the "
                        "armature (deleted or renamed): the group is updated as a whole or not at all; bake it "
                        "again") for name, st in zip(labels, states)]
    if recipes.NO_PATH in states:
        return [Outcome(name, "skipped", "its path is no longer in the scene") for name in labels]
    stripped = sorted({ob.name for ob, _i in members if recipes.keys_in_strips(ob)})
    if stripped:  # a re-bake would make a new action over the strip: the keys are to be edited in tweak mode
        return [Outcome(name, "skipped", f"the keys of {', '.join(stripped)} are in an NLA strip now, with no "
                        "active action: select that strip and press Tab (tweak mode), then update")
                for name in labels]
    editing = sorted({ob.name for ob, i in members if ob.spline_motion_bakes[i].bone and ob.mode == "EDIT"})
    if editing:  # the rest pose being edited is not the one the bones play: wait for Pose or Object Mode
        return [Outcome(name, "skipped", f"{', '.join(editing)} is in Edit Mode: leave it (Pose or Object Mode) "
                        "and update") for name in labels]
    if edited and not force:
        names = ", ".join(edited)
        return [Outcome(name, "skipped", "edited by hand; force re-bakes it" if name in edited else
                        f"baked together with {names}, edited by hand: the group is updated as a whole "
                        "or not at all; force re-bakes it") for name in labels]
    if all(st == recipes.UP_TO_DATE for st in states) and not force:
        return [Outcome(name, "up to date") for name in labels]
    rows = []
    for (ob, i), name in zip(members, labels):
        r = ob.spline_motion_bakes[i]
        rows.append((r.order, name, ob, r.bone, recipes.target_of(ob, r)))
    rows.sort(key=lambda m: m[:2])
    first = _recipe(rows[0][2], bake_id, rows[0][3])
    path_ob, opts = first.path, recipes.options_of(first)
    opts.new_action = False  # the keys are already in the action the bake made
    order = {name: o for o, name, *_rest in rows}
    targets = [target for *_rest, target in rows]
    old = {name: ((r.frame_start, r.frame_end), recipes.channels_of(r))
           for _o, name, ob, bone, _t in rows for r in [_recipe(ob, bake_id, bone)]}
    try:
        with recipes.rebaking(bake_id, order):
            run_bake(context, scene, targets, path_ob, opts)
    except USER_ERRORS as err:
        return [Outcome(name, "failed", _for_update(str(err))) for _o, name, *_rest in rows]
    for _o, name, ob, bone, _t in rows:  # a shorter range: the old bake's keys outside the new one go
        r = _recipe(ob, bake_id, bone)
        span, chans = old[name]
        if r is not None and span != (r.frame_start, r.frame_end):
            _drop_outside(ob, chans, span, (r.frame_start, r.frame_end))
            r.keys = recipes.recipe_keys(ob, r)
    lead = ", ".join(sorted(name for _o, name, ob, *_rest in rows if ob.name in scoped))
    return [Outcome(name, "updated", f"along {path_ob.name}" +
                    ("" if ob.name in scoped else f", baked together with {lead}")) for _o, name, ob, *_rest in rows]


def update_bakes(context, scene, objects=None, force: bool = False, known: dict | None = None,
                 bake: str = "") -> list[Outcome]:
    """Re-run the stale bakes of ``objects`` (default: every baked object of ``scene``;
    an armature object stands for the bakes of its bones too).

    A bake group (the objects or bones baked together) is updated as a whole or not at
    all: the members outside ``objects`` come with it, an up-to-date member is re-baked
    with its group, and when any member's keys were edited by hand a plain update skips
    the whole group (``force`` re-bakes every member, in the original order and train
    slots). A re-bake can make another bake of the scope stale (a parent bone's or a
    parent object's keys are its inputs): the update then runs again over the stale
    bakes, until none is (at most one pass per group), so one update leaves every bake
    of the scope that it may re-bake up to date.
    force : also re-bake groups that are up to date or whose keys were edited by hand.
    known : {(object pointer, recipe index): state} already measured (the handler's).
    bake : only the bake group with this bake id (the panel's Update of one bake), or "" for all.
    Returns one ``Outcome`` per recipe, in name order ("Car", "Rig: Tip"). A bake that
    fails leaves its objects as they were (the pipeline plans before it writes)."""
    obs = recipes.baked_objects(scene) if objects is None else [ob for ob in objects if len(ob.spline_motion_bakes)]
    scoped = {ob.name for ob in obs}
    results: dict[str, Outcome] = {}

    known = {(ob.as_pointer(), r.bake_id, r.bone): st for ob in obs for i, r in enumerate(ob.spline_motion_bakes)
             for st in [(known or {}).get((ob.as_pointer(), i))] if st is not None}
    ids = [i for i in _groups(scene, obs) if not bake or i == bake]

    def state_of(ob, i, first: bool) -> str:
        r = ob.spline_motion_bakes[i]
        return (first and known.get((ob.as_pointer(), r.bake_id, r.bone))) or recipes.state(scene, ob, r)

    for bake_id in ids:
        members = _members(scene, {bake_id}).get(bake_id, [])
        states = [state_of(ob, i, True) for ob, i in members]
        for o in _rebake_group(context, scene, bake_id, members, states, force, scoped):
            results[o.name] = o
    for _pass in range(len(ids)):  # bakes an earlier re-bake made stale (children of what moved)
        again = False
        for bake_id in ids:
            members = _members(scene, {bake_id}).get(bake_id, [])
            states = [state_of(ob, i, False) for ob, i in members]
            if recipes.CHANGED not in states:
                continue
            outcomes = _rebake_group(context, scene, bake_id, members, states, False, scoped)
            again = again or any(o.status == "updated" for o in outcomes)
            for o in outcomes:
                if results.get(o.name) is None or o.status != "up to date":
                    results[o.name] = o
        if not again:
            break
    return sorted(results.values(), key=lambda o: o.name)


def summary(outcomes: list[Outcome]) -> str:
    """One line: how many targets were updated, up to date, skipped, failed."""
    counts = {}
    for o in outcomes:
        counts[o.status] = counts.get(o.status, 0) + 1
    if not outcomes:
        return "No stored bakes to update"
    return "Update Bakes: " + ", ".join(f"{n} {status}" for status, n in counts.items())


class SPLINE_MOTION_OT_update_bakes(SplineMotionOperator, bpy.types.Operator):
    """Re-bake the stored bakes whose path (or parents, frame range, frame rate) changed since they were baked;
    keys edited by hand are kept unless Force is on"""

    bl_idname = "spline_motion.update_bakes"
    bl_label = "Update Bakes"
    modes = None  # also in Edit Mode of a path: bakes follow its edits

    force: BoolProperty(name="Force", default=False,
                        description="Also re-bake bakes that are up to date, and bakes whose keys were edited by "
                        "hand (the hand edits are lost)")
    scope: EnumProperty(name="Scope", default="SCENE", description="Which objects' bakes to update (an armature "
                        "object's include the bakes of its bones)",
                        items=[("SCENE", "Scene", "Every baked object in the scene"),
                               ("SELECTED", "Selected", "The selected objects only"),
                               ("ACTIVE", "Active", "The active object only")])
    bake: StringProperty(name="Bake", default="", options={"HIDDEN", "SKIP_SAVE"},
                         description="Only the bake with this id (and the objects or bones baked with it) within "
                         "the scope; empty: every bake in the scope")

    @classmethod
    def poll(cls, context):
        if context.scene is None or not hasattr(bpy.types.Object, "spline_motion_bakes"):
            return False
        if not recipes.baked_objects(context.scene):
            cls.poll_message_set("No object in the scene has a stored bake: bake along a curve first")
            return False
        return True

    def run(self, context) -> str:
        scene = context.scene
        if self.scope == "SCENE":
            objects = None
        elif self.scope == "SELECTED":
            objects = list(context.selected_objects)
        else:
            objects = [context.active_object] if context.active_object else []
        outcomes = update_bakes(context, scene, objects, self.force, bake=self.bake)
        for o in outcomes:
            if o.status in {"skipped", "failed"}:
                self.warn(o.line())
        updated = [o.name for o in outcomes if o.status == "updated"]
        return summary(outcomes) + (f" ({', '.join(updated)})" if updated else "")


class _RecipeOperator(SplineMotionOperator):
    modes = None
    index: IntProperty(name="Bake", description="Which of the active object's bakes (0 is the first; an armature's "
                       "list holds its bones' bakes too)", default=0,
                       min=0)

    @classmethod
    def poll(cls, context):
        ob = context.active_object
        if ob is None or not len(getattr(ob, "spline_motion_bakes", ())):
            cls.poll_message_set("The active object has no stored bake")
            return False
        return True

    def recipe(self, context):
        from .errors import SplineMotionError

        ob = context.active_object
        if self.index >= len(ob.spline_motion_bakes):
            raise SplineMotionError(f"{ob.name} has {len(ob.spline_motion_bakes)} stored bakes, not {self.index + 1}")
        return ob, ob.spline_motion_bakes[self.index]


class SPLINE_MOTION_OT_select_bake_path(_RecipeOperator, bpy.types.Operator):
    """Select the path of a bake of the active object (or of one of its bones) and make it the active object"""

    bl_idname = "spline_motion.select_bake_path"
    bl_label = "Select Path"

    def run(self, context) -> str:
        from .errors import SplineMotionError

        ob, r = self.recipe(context)
        if not recipes.path_present(r, context.scene):
            raise SplineMotionError(f"the path of {recipes.target_label(ob, r)}'s bake is no longer in the scene")
        for o in context.selected_objects:
            o.select_set(False)
        r.path.select_set(True)
        context.view_layer.objects.active = r.path
        return f"Selected {r.path.name}, the path of {recipes.target_label(ob, r)}"


class SPLINE_MOTION_OT_forget_bake(_RecipeOperator, bpy.types.Operator):
    """Drop a stored bake of the active object (or, on an armature, of one of its bones): its keys stay; it no longer
    follows its path"""

    bl_idname = "spline_motion.forget_bake"
    bl_label = "Forget Bake"

    def run(self, context) -> str:
        ob, r = self.recipe(context)
        path, name = (r.path.name if r.path else "its path"), recipes.target_label(ob, r)
        ob.spline_motion_bakes.remove(self.index)
        return f"{name} no longer follows {path} (its keys are kept)"


CLASSES = (SPLINE_MOTION_OT_update_bakes, SPLINE_MOTION_OT_select_bake_path, SPLINE_MOTION_OT_forget_bake)


# ------------------------------------------------------------------ CLI
def add_rebake_parser(sub, io_args) -> None:
    """The ``rebake`` command's arguments (``io_args`` adds input, -o, --overwrite)."""
    p = sub.add_parser("rebake", help="update the stored bakes whose path changed",
                       description="Re-run every stale stored bake of the file (spline_motion.update_bakes) and "
                       "write the result; prints a line per target: updated / up to date / skipped.")
    io_args(p)
    p.add_argument("--scene", help="scene name (default: the file's active scene)")
    p.add_argument("--objects", nargs="+", metavar="NAME", help="only these objects (default: every baked object)")
    p.add_argument("--force", action="store_true",
                   help="also re-bake bakes that are up to date or whose keys were edited by hand")


def cli_rebake(args, cli) -> str:
    """Run ``rebake`` with the CLI's helpers (``cli`` is the cli module); returns the report."""
    from . import live

    with live.paused():
        src = cli._open(args.input)
        out = cli._output_path(src, args.output, args.overwrite)
        with cli._scene(args.scene) as scene:
            objects = cli._objects(args.objects) if args.objects else None
            outcomes = update_bakes(bpy.context, scene, objects, args.force)
        if not outcomes:  # a shot that lost its bakes must not pass as re-baked (a farm counts exit 0)
            which = "of the objects named" if objects else "in the file"
            raise cli.CliError(f"no stored bakes {which} ({src.name}): nothing to rebake; bake it with Bake Along "
                               "Curve first (or run the bake command)")
        cli._save(out)
    lines = [o.line() for o in outcomes]
    return "\n".join(lines + [f"saved {out}"])
