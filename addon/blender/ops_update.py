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
from bpy.props import BoolProperty, EnumProperty, IntProperty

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


def _recipe(ob, bake_id: str):
    """The recipe of ``ob`` from the bake ``bake_id`` (looked up afresh: re-baking replaces recipes)."""
    return next((r for r in ob.spline_motion_bakes if r.bake_id == bake_id), None)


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


def _groups(scene, obs) -> dict:
    """{bake id: [(object, recipe index)]}: every bake of ``obs``, each with all its members
    in ``scene`` (a bake group is updated as a whole: the scope expands to it)."""
    def collect(ids):
        groups = {}
        for ob in sorted(recipes.baked_objects(scene), key=lambda o: o.name):
            for i, r in enumerate(ob.spline_motion_bakes):
                if r.bake_id in ids:
                    groups.setdefault(r.bake_id, []).append((ob, i))
        return groups

    for members in collect({r.bake_id for ob in obs for r in ob.spline_motion_bakes}).values():
        _detach_copies(members)
    return collect({r.bake_id for ob in obs for r in ob.spline_motion_bakes})


def update_bakes(context, scene, objects=None, force: bool = False, known: dict | None = None) -> list[Outcome]:
    """Re-run the stale bakes of ``objects`` (default: every baked object of ``scene``).

    A bake group (the objects baked together) is updated as a whole or not at all: the
    members outside ``objects`` come with it, an up-to-date member is re-baked with its
    group, and when any member's keys were edited by hand a plain update skips the whole
    group (``force`` re-bakes every member, in the original order and train slots).
    force : also re-bake groups that are up to date or whose keys were edited by hand.
    known : {(object pointer, recipe index): state} already measured (the handler's).
    Returns one ``Outcome`` per recipe, in object-name order. A bake that fails leaves
    its objects as they were (the pipeline plans before it writes)."""
    from .ops_bake import run_bake

    obs = recipes.baked_objects(scene) if objects is None else [ob for ob in objects if len(ob.spline_motion_bakes)]
    scoped = {ob.name for ob in obs}
    outcomes = []
    for bake_id, members in _groups(scene, obs).items():
        states = [(known or {}).get((ob.as_pointer(), i)) or recipes.state(scene, ob, ob.spline_motion_bakes[i])
                  for ob, i in members]
        edited = [ob.name for (ob, _i), st in zip(members, states) if st == recipes.EDITED]
        if recipes.NO_PATH in states:
            outcomes += [Outcome(ob.name, "skipped", "its path is no longer in the scene") for ob, _i in members]
            continue
        if edited and not force:
            names = ", ".join(edited)
            outcomes += [Outcome(ob.name, "skipped", "edited by hand; force re-bakes it" if ob.name in edited else
                                 f"baked together with {names}, edited by hand: the group is updated as a whole "
                                 "or not at all; force re-bakes it") for ob, _i in members]
            continue
        if all(st == recipes.UP_TO_DATE for st in states) and not force:
            outcomes += [Outcome(ob.name, "up to date") for ob, _i in members]
            continue
        rows = sorted(((ob.spline_motion_bakes[i].order, ob.name, ob) for ob, i in members), key=lambda m: m[:2])
        first = _recipe(rows[0][2], bake_id)
        path_ob, opts = first.path, recipes.options_of(first)
        opts.new_action = False  # the keys are already in the action the bake made
        order = {name: o for o, name, _ob in rows}
        targets = [ob for _o, _name, ob in rows]
        old = {ob.name: ((r.frame_start, r.frame_end), recipes.channels_of(r))
               for ob in targets for r in [_recipe(ob, bake_id)]}
        try:
            with recipes.rebaking(bake_id, order):
                run_bake(context, scene, targets, path_ob, opts)
        except USER_ERRORS as err:
            outcomes += [Outcome(ob.name, "failed", _for_update(str(err))) for ob in targets]
            continue
        for ob in targets:  # a shorter range: the old bake's keys outside the new one go
            r = _recipe(ob, bake_id)
            span, chans = old[ob.name]
            if r is not None and span != (r.frame_start, r.frame_end):
                _drop_outside(ob, chans, span, (r.frame_start, r.frame_end))
                r.keys = recipes.recipe_keys(ob, r)
        lead = ", ".join(sorted(scoped & set(order)))
        outcomes += [Outcome(ob.name, "updated", f"along {path_ob.name}" +
                             ("" if ob.name in scoped else f", baked together with {lead}")) for ob in targets]
    outcomes.sort(key=lambda o: o.name)
    return outcomes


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
    scope: EnumProperty(name="Scope", default="SCENE", description="Which objects' bakes to update",
                        items=[("SCENE", "Scene", "Every baked object in the scene"),
                               ("SELECTED", "Selected", "The selected objects only"),
                               ("ACTIVE", "Active", "The active object only")])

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
        outcomes = update_bakes(context, scene, objects, self.force)
        for o in outcomes:
            if o.status in {"skipped", "failed"}:
                self.warn(o.line())
        updated = [o.name for o in outcomes if o.status == "updated"]
        return summary(outcomes) + (f" ({', '.join(updated)})" if updated else "")


class _RecipeOperator(SplineMotionOperator):
    modes = None
    index: IntProperty(name="Bake", description="Which of the active object's bakes (0 is the first)", default=0,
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
    """Select the path of the active object's bake and make it the active object"""

    bl_idname = "spline_motion.select_bake_path"
    bl_label = "Select Path"

    def run(self, context) -> str:
        from .errors import SplineMotionError

        ob, r = self.recipe(context)
        if not recipes.path_present(r, context.scene):
            raise SplineMotionError(f"the path of {ob.name}'s bake is no longer in the scene")
        for o in context.selected_objects:
            o.select_set(False)
        r.path.select_set(True)
        context.view_layer.objects.active = r.path
        return f"Selected {r.path.name}, the path of {ob.name}"


class SPLINE_MOTION_OT_forget_bake(_RecipeOperator, bpy.types.Operator):
    """Drop the stored bake of the active object (its keys stay; it no longer follows its path)"""

    bl_idname = "spline_motion.forget_bake"
    bl_label = "Forget Bake"

    def run(self, context) -> str:
        ob, r = self.recipe(context)
        path = r.path.name if r.path else "its path"
        ob.spline_motion_bakes.remove(self.index)
        return f"{ob.name} no longer follows {path} (its keys are kept)"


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
