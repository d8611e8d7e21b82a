"""Background bake scripts: ``blender -b -c spline_motion <command> ...``.

The same entry runs with the bpy module: ``python -m addon.blender <command> ...``
(from the repository root). Commands:

- ``bake``: move objects along a curve (``spline_motion.bake_along_curve``);
- ``retime``: re-time keyed motion to constant speed (``retime_motion``);
- ``smooth``: smooth keyed rotation (``smooth_rotation``);
- ``measure``: print length and speed of an object (``measure_motion``), no file written;
- ``rebake``: re-run the stored bakes whose path changed (``update_bakes``);
- ``job-bundle``: an Open Job Description job bundle re-baking shots on a farm (``farm.py``).

Files are opened with Python auto-execution off, whatever the preferences say: a text
block registered to run on load, or a scripted driver, in a file that a farm opens does
not run.

Every command takes the input .blend (default: the file Blender has open) and writes
the result to a new file beside it (``<name>_baked.blend``) unless ``--output`` says
otherwise; the input is never overwritten without ``--overwrite``. Exit code 0 on
success; 1 with a one-line reason on stderr otherwise (2 for a bad command line).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from math import radians
from pathlib import Path
from types import SimpleNamespace

import bpy

from . import farm, ops_update, properties
from .errors import SplineMotionError

PROG = "spline_motion"
AXIS_ARGS = {"X": "POS_X", "Y": "POS_Y", "Z": "POS_Z", "-X": "NEG_X", "-Y": "NEG_Y", "-Z": "NEG_Z"}


class CliError(Exception):
    """A reason to stop with exit code 1."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2
        raise SystemExit(_fail(f"{self.prog}: {message} (see --help)", 2))


def _fail(message: str, code: int = 1) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return code


def defaults(props: dict) -> SimpleNamespace:
    """The default of every property in a ``properties.*_props()`` dict."""
    out = {}
    for name, deferred in props.items():
        kw = getattr(deferred, "keywords", {})
        out[name] = kw.get("default", False if deferred.function is bpy.props.BoolProperty else None)
    return SimpleNamespace(**out)


def check_ranges(opts: SimpleNamespace, props: dict) -> None:
    """Hold command-line values to the same limits as the operator's properties
    (``min`` / ``max``, finite numbers): the UI cannot go past them, neither can the CLI."""
    for name, deferred in props.items():
        value = getattr(opts, name, None)
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            continue
        kw = getattr(deferred, "keywords", {})
        flag = "--" + OPTION_NAMES.get(name, name.replace("_", "-"))
        if not math.isfinite(value):
            raise CliError(f"{flag} must be a finite number, got {value}")
        lo, hi = kw.get("min"), kw.get("max")
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            # angles are typed in degrees on the command line: speak degrees
            unit, shown = ("", (lambda x: x)) if kw.get("subtype") != "ANGLE" else (" degrees", math.degrees)
            if hi is None:
                bounds = f"at least {shown(lo):g}"
            else:
                bounds = f"from {shown(lo):g} to {shown(hi):g}" if lo is not None else f"at most {shown(hi):g}"
            raise CliError(f"{flag} must be {bounds}{unit}, got {shown(value):g}")


# property name -> command-line option, where they differ
OPTION_NAMES = {"start_offset": "offset", "spline_index": "spline", "key_step": "every",
                "tolerance_location": "tolerance", "tolerance_rotation": "rotation-tolerance"}


# ---------------------------------------------------------------- arguments
def _io_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", nargs="?", help="the .blend file to read (default: the file Blender has open)")
    p.add_argument("-o", "--output", help="the .blend file to write (default: <input>_baked.blend beside the input)")
    p.add_argument("--overwrite", action="store_true", help="allow the output to be the input file itself")


def _frame_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--frames", nargs=2, type=int, metavar=("START", "END"),
                   help="frame range to bake (default: the scene's frame range)")
    p.add_argument("--scene", help="scene name (default: the file's active scene)")


def _key_args(p: argparse.ArgumentParser, rotation: bool, location: bool) -> None:
    p.add_argument("--keys", choices=["every", "sparse"], default="every",
                   help="a linear key every N frames (default), or sparse Bezier keys within a tolerance")
    p.add_argument("--every", type=int, default=1, metavar="N", help="key every N frames (default 1)")
    if location:
        p.add_argument("--tolerance", type=float, default=properties.DEFAULT_LOCATION_TOL, metavar="DIST",
                       help="sparse keys: largest position error in scene units (default %(default)g)")
    if rotation:
        p.add_argument("--rotation-tolerance", type=float, default=0.01, metavar="DEG",
                       help="sparse keys: largest rotation error in degrees (default %(default)g)")
    p.add_argument("--new-action", action="store_true",
                   help="bake into a copy of each object's action, keeping the original")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Spline Motion background bakes: exact constant-speed motion along "
                     "curves and smooth rotations, written as keyframes into a .blend file.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("bake", help="move objects along a curve at constant speed",
                       description="Key world-space motion of OBJECTS along CURVE (spline_motion.bake_along_curve).")
    _io_args(p)
    p.add_argument("--objects", nargs="+", required=True, metavar="NAME", help="objects to move")
    p.add_argument("--bones", nargs="+", metavar="NAME",
                   help="pose bones of the armature given with --objects (one armature) to move instead of it")
    p.add_argument("--curve", required=True, metavar="NAME", help="the path: a Curve or Curves object")
    p.add_argument("--spline", type=int, default=0, help="which spline of the curve (default 0, the first)")
    p.add_argument("--join", action="store_true", help="follow all splines joined end to end")
    _frame_args(p)
    timing = p.add_mutually_exclusive_group()
    timing.add_argument("--duration", type=float, metavar="SECONDS", help="travel the whole path in SECONDS")
    timing.add_argument("--speed", type=float, metavar="UNITS_PER_S", help="travel at this speed (scene units/s)")
    p.add_argument("--ease-in", type=float, default=0.0, metavar="FRAMES", help="frames accelerating from rest")
    p.add_argument("--ease-out", type=float, default=0.0, metavar="FRAMES", help="frames slowing to rest")
    p.add_argument("--offset", type=float, default=0.0, metavar="DIST", help="start this far along the path")
    p.add_argument("--spacing", type=float, default=0.0, metavar="DIST",
                   help="keep the objects this far apart along the path, the one furthest along leading (0: together)")
    p.add_argument("--reverse", action="store_true", help="travel from the end of the path to its start")
    p.add_argument("--loop", action="store_true", help="go round again on a cyclic path")
    p.add_argument("--orientation", choices=["none", "follow", "bank"], default="none",
                   help="leave rotation (none, default), follow the path, or follow with banking")
    p.add_argument("--forward", choices=list(AXIS_ARGS), default="Y",
                   help="object axis along the path (default Y; write negative axes as --forward=-Z)")
    p.add_argument("--up", choices=list(AXIS_ARGS), default="Z", help="object axis pointing up (default Z)")
    p.add_argument("--no-tilt", action="store_true", help="ignore the curve's tilt")
    p.add_argument("--bank-factor", type=float, default=1.0, help="banking strength (default 1)")
    p.add_argument("--bank-max", type=float, default=45.0, metavar="DEG", help="largest bank angle (default 45)")
    _key_args(p, rotation=True, location=True)

    p = sub.add_parser("retime", help="re-time keyed motion to constant speed",
                       description="Re-time the location keys of OBJECTS to constant speed "
                       "(spline_motion.retime_motion).")
    _io_args(p)
    p.add_argument("--objects", nargs="+", required=True, metavar="NAME", help="objects with location keys")
    p.add_argument("--bones", nargs="+", metavar="NAME",
                   help="pose bones of the armature given with --objects (one armature) to re-time instead of it")
    p.add_argument("--path", choices=["catmull-rom", "fcurves"], default="catmull-rom",
                   help="the path through the keys (default catmull-rom) or the F-curves as they are")
    p.add_argument("--alpha", type=float, default=0.5, help="Catmull-Rom alpha (default 0.5, centripetal)")
    p.add_argument("--no-holds", action="store_true",
                   help="one constant speed through holds (default: holds stay, stretches between re-timed)")
    p.add_argument("--scene", help="scene name (default: the file's active scene)")
    _key_args(p, rotation=False, location=True)

    p = sub.add_parser("smooth", help="smooth keyed rotation",
                       description="Rotation along a spherical spline through the keyed orientations of OBJECTS "
                       "(spline_motion.smooth_rotation).")
    _io_args(p)
    p.add_argument("--objects", nargs="+", required=True, metavar="NAME", help="objects with rotation keys")
    p.add_argument("--bones", nargs="+", metavar="NAME",
                   help="pose bones of the armature given with --objects (one armature) to smooth instead of it")
    p.add_argument("--method", choices=[m[0].lower().replace("_", "-") for m in properties.ROTATION_METHODS],
                   default="catmull-rom", help="spherical spline (default catmull-rom)")
    p.add_argument("--constant-angular-speed", action="store_true", help="turn at constant angular speed")
    p.add_argument("--shortest-turns", action="store_true",
                   help="Euler keys turn the short way (default: keyed Euler values and spins are kept)")
    p.add_argument("--scene", help="scene name (default: the file's active scene)")
    _key_args(p, rotation=True, location=False)

    p = sub.add_parser("measure", help="print length and speed of an object",
                       description="Length travelled and speed min/mean/max of OBJECT as Blender evaluates it "
                       "(spline_motion.measure_motion). Writes nothing.")
    p.add_argument("input", nargs="?", help="the .blend file to read (default: the file Blender has open)")
    p.add_argument("--object", required=True, metavar="NAME", help="the object to measure")
    p.add_argument("--bone", metavar="NAME", help="measure this pose bone's head (of the armature given with --object)")
    p.add_argument("--samples", type=int, default=1, help="samples per frame (default 1)")
    _frame_args(p)
    ops_update.add_rebake_parser(sub, _io_args)
    farm.add_parser(sub)
    return parser


# ---------------------------------------------------------------- running
def _open(path: str | None) -> Path | None:
    if path is None:
        return Path(bpy.data.filepath) if bpy.data.filepath else None
    src = Path(path)
    if not src.is_file():
        raise CliError(f"input file not found: {src}")
    try:  # use_scripts=False: no Python from the file runs, even where the preferences or -y allow it
        bpy.ops.wm.open_mainfile(filepath=str(src.resolve()), use_scripts=False)
    except RuntimeError as err:
        raise CliError(f"cannot open {src}: {str(err).strip().splitlines()[-1]}") from None
    return src.resolve()


def _output_path(src: Path | None, output: str | None, overwrite: bool) -> Path:
    if output is None:
        if src is None:
            raise CliError("no input file: give the .blend to read, or --output for the unsaved scene")
        out = src.with_name(f"{src.stem}_baked.blend")
    else:
        out = Path(output)
    out = out.resolve()
    if src is not None and out == src.resolve() and not overwrite:
        raise CliError(f"the output would overwrite the input {src}: pass --overwrite to allow it")
    blocker = next((p for p in out.parents if p.exists()), None)
    if blocker is not None and not blocker.is_dir():
        raise CliError(f"cannot write {out}: {blocker} is a file, not a folder")
    return out


@contextlib.contextmanager
def _scene(name: str | None):
    """The scene to work on, for the length of the ``with`` block. Blender evaluates
    objects (frame_set, matrix_world) only in the window's scene, so a named scene is
    made the window's scene inside the block, and the file's own active scene is put back
    after it (before saving, and on failure)."""
    window = bpy.context.window
    active = bpy.context.scene
    scene = active if name is None else bpy.data.scenes.get(name)
    if scene is None:
        raise CliError(f"no scene named {name!r}; scenes: {', '.join(s.name for s in bpy.data.scenes)}")
    if scene == active:
        yield scene
        return
    if window is None:
        raise CliError(f"cannot evaluate scene {name!r} without a window; make it the file's active scene")
    window.scene = scene
    bpy.context.view_layer.update()  # 4.2 builds the new scene's depsgraph only when asked
    try:
        yield scene
    finally:
        window.scene = active


def _objects(names: list[str], scene=None) -> list:
    """The objects named ``names``; with ``scene``, each must be in it."""
    obs = []
    for name in names:
        ob = bpy.data.objects.get(name)
        if ob is None:
            raise CliError(f"no object named {name!r} in the file")
        if scene is not None and scene.objects.get(name) is None:
            where = [s.name for s in bpy.data.scenes if s.objects.get(name) is not None]
            hint = f"it is in {', '.join(repr(w) for w in where)}" if where else "it is in no scene"
            raise CliError(f"object {name!r} is not in scene {scene.name!r} ({hint}); give --scene with its scene")
        obs.append(ob)
    return obs


def _targets(args, scene=None) -> list:
    """The objects of ``--objects`` (with ``scene``, each in it), or with ``--bones``
    those pose bones of its one armature."""
    from .bones import named_bones

    _check_bones(args)
    obs = _objects(args.objects, scene)
    if not getattr(args, "bones", None):
        return obs
    return named_bones(obs[0], args.bones)


def _check_bones(args) -> None:
    if getattr(args, "bones", None) and len(args.objects) != 1:
        raise CliError("--bones needs exactly one armature in --objects")
    for option in ("objects", "bones"):
        names = getattr(args, option, None) or []
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            kind = "bone" if option == "bones" else "object"
            raise CliError(f"--{option} names the {kind} {', '.join(repr(n) for n in twice)} twice: give each "
                           f"{kind} once")


def _frames(opts: SimpleNamespace, args) -> None:
    if getattr(args, "frames", None):
        opts.use_scene_range = False
        opts.frame_start, opts.frame_end = args.frames


def _keys(opts: SimpleNamespace, args) -> None:
    opts.key_mode = "SPARSE" if args.keys == "sparse" else "EVERY"
    opts.key_step = args.every
    if hasattr(args, "tolerance"):
        opts.tolerance_location = args.tolerance
    if hasattr(args, "rotation_tolerance"):
        opts.tolerance_rotation = radians(args.rotation_tolerance)
    opts.new_action = args.new_action


def _save(out: Path) -> None:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        bpy.ops.wm.save_as_mainfile(filepath=str(out), copy=True)
    except (OSError, RuntimeError) as err:
        reason = str(err).strip().splitlines()[-1] if str(err).strip() else type(err).__name__
        raise CliError(f"cannot write {out}: {reason}") from None


def _fill_bake(opts: SimpleNamespace, args) -> None:
    _frames(opts, args)
    if args.duration is not None:
        opts.timing, opts.duration = "DURATION", args.duration
    elif args.speed is not None:
        opts.timing, opts.speed = "SPEED", args.speed
    opts.ease_in, opts.ease_out, opts.start_offset = args.ease_in, args.ease_out, args.offset
    opts.spacing = args.spacing
    opts.reverse, opts.loop, opts.spline_index, opts.join_splines = args.reverse, args.loop, args.spline, args.join
    opts.orientation = {"none": "NONE", "follow": "FOLLOW", "bank": "BANK"}[args.orientation]
    opts.forward_axis, opts.up_axis = AXIS_ARGS[args.forward], AXIS_ARGS[args.up]
    opts.use_tilt = not args.no_tilt
    opts.bank_factor, opts.bank_max = args.bank_factor, radians(args.bank_max)
    if args.frames and args.frames[1] <= args.frames[0]:
        raise CliError(f"--frames {args.frames[0]} {args.frames[1]}: the last frame must come after the first")


def _check_path_not_moved(args) -> None:
    if args.curve in args.objects:
        raise CliError(f"--objects names {args.curve!r}, which is the path (--curve): list only the objects to "
                       "move along it")


def _fill_retime(opts: SimpleNamespace, args) -> None:
    opts.path_source = "FCURVES" if args.path == "fcurves" else "CATMULL_ROM"
    opts.alpha = args.alpha
    opts.keep_holds = not args.no_holds


def _fill_smooth(opts: SimpleNamespace, args) -> None:
    opts.method = args.method.upper().replace("-", "_")
    opts.constant_angular_speed = args.constant_angular_speed
    opts.shortest_turns = args.shortest_turns


# command -> (the operator's properties, how the arguments set them)
_OPTIONS = {"bake": (properties.bake_props, _fill_bake), "retime": (properties.retime_props, _fill_retime),
            "smooth": (properties.rotation_props, _fill_smooth)}


def command_options(command: str, args, names: bool = True) -> SimpleNamespace:
    """The operator options of a writing ``command`` from its parsed ``args``: the
    property defaults, set from the arguments and held to the property limits (CliError
    otherwise). Needs no file, so ``job-bundle`` checks a task's options with it;
    ``names``: also refuse a bake whose ``--objects`` name its ``--curve``, and
    ``--bones`` with other than one armature in ``--objects``."""
    props_fn, fill = _OPTIONS[command]
    props = props_fn()
    opts = defaults(props)
    fill(opts, args)
    _keys(opts, args)
    check_ranges(opts, props)
    if names and command == "bake":
        _check_path_not_moved(args)
    if names:
        _check_bones(args)
    return opts


def _write_command(args, command: str, run) -> str:
    """The frame of every command that writes: open the input, the options
    (``command_options``), ``run(scene, opts)``, save."""
    src = _open(args.input)
    out = _output_path(src, args.output, args.overwrite)
    opts = command_options(command, args, names=False)  # run() says first whether the path is a curve
    with _scene(args.scene) as scene:
        report = run(scene, opts)
    _save(out)
    return f"{report}; saved {out}"


def _cmd_bake(args) -> str:
    from .ops_bake import run_bake

    def run(scene, opts):
        path = _objects([args.curve], scene)[0]
        if path.type not in {"CURVE", "CURVES"}:
            raise CliError(f"--curve {path.name!r} is a {path.type.lower()} object, not a Curve or Curves object")
        _check_path_not_moved(args)
        return run_bake(bpy.context, scene, _targets(args, scene), path, opts)

    return _write_command(args, "bake", run)


def _cmd_retime(args) -> str:
    from .ops_retime import run_retime

    return _write_command(args, "retime", lambda scene, opts: run_retime(bpy.context, scene, _targets(args), opts))


def _cmd_smooth(args) -> str:
    from .ops_rotation import run_smooth

    return _write_command(args, "smooth", lambda scene, opts: run_smooth(bpy.context, scene, _targets(args), opts))


def _cmd_measure(args) -> str:
    from .ops_measure import run_measure

    _open(args.input)
    ob = _objects([args.object])[0]
    if args.bone:
        from .bones import named_bones

        ob = named_bones(ob, [args.bone])[0]
    with _scene(args.scene) as scene:
        f0, f1 = args.frames if args.frames else (scene.frame_start, scene.frame_end)
        return run_measure(scene, ob, int(f0), int(f1), args.samples, digits=9)


def _cmd_rebake(args) -> str:
    return ops_update.cli_rebake(args, sys.modules[__name__])


COMMANDS = {"bake": _cmd_bake, "retime": _cmd_retime, "smooth": _cmd_smooth, "measure": _cmd_measure,
            "rebake": _cmd_rebake, "job-bundle": lambda args: farm.job_bundle(args, build_parser(), command_options)}


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns the exit code (0 success, 1 failure, 2 bad arguments)."""
    argv, task_options = farm.split_task_options(list(sys.argv[1:] if argv is None else argv))
    try:
        args = build_parser().parse_args(argv)
        args.task_options = task_options
        print(COMMANDS[args.command](args))
    except SystemExit as done:  # --help, or a bad command line (already printed)
        return int(done.code or 0)
    except (CliError, SplineMotionError, ValueError) as err:
        return _fail(str(err).strip().replace("\n", " "))
    return 0


# ---------------------------------------------------------------- registration
_HANDLE = None


def register_extra() -> None:
    global _HANDLE
    if hasattr(bpy.utils, "register_cli_command") and _HANDLE is None:
        _HANDLE = bpy.utils.register_cli_command(PROG, main)


def unregister_extra() -> None:
    global _HANDLE
    if _HANDLE is not None:
        bpy.utils.unregister_cli_command(_HANDLE)
        _HANDLE = None
