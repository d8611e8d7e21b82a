"""``job-bundle``: an Open Job Description job bundle that re-bakes shots on a render farm.

``spline_motion job-bundle SHOT.blend... -o DIR [--command CMD] [--task T] [-- OPTIONS...]``
writes into DIR:

- ``template.yaml``: a job template (``jobtemplate-2023-09``) with one step and one task
  per shot; each task runs ``CMD T SHOT -o BAKED OPTIONS...``;
- ``parameter_values.yaml``: the job parameter values, as a Deadline Cloud submission
  (``deadline bundle submit DIR``) reads them (``parameterValues: [{name, value}]``);
- ``asset_references.yaml``: the shots as input files and the folders of the baked files
  as output folders, for Deadline Cloud's job attachments.

Shot paths are data, never shell text: each task's shot and output are PATH task
parameters (so a farm's path mapping applies to them), combined pairwise, and the
action runs the command with an argument list, not through a shell. Strings that Open Job
Description would read as a format string (``{{``) or cannot carry (control characters)
are refused with a message. The template is plain YAML with every string quoted, written
with the standard library (Blender ships no YAML package).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import unicodedata
from pathlib import Path

from .errors import SplineMotionError

SPEC = "jobtemplate-2023-09"
DEFAULT_COMMAND = "blender --background --command spline_motion"
TASKS = ("rebake", "bake", "smooth", "retime")
MAX_TASKS = 1024  # a task parameter's range holds at most 1024 values (2023-09)
MAX_VALUE = 1024  # characters in one task parameter value
RESERVED = {"-o", "--output", "--overwrite"}  # the bundle sets each task's output


def add_parser(sub) -> None:
    """The ``job-bundle`` sub-command, added to the CLI's sub-parsers."""
    p = sub.add_parser(
        "job-bundle", help="write an Open Job Description job bundle: one farm task per shot",
        description="Write an Open Job Description job bundle (template.yaml, parameter_values.yaml, "
        "asset_references.yaml) into DIR: one task per SHOT, each running CMD TASK SHOT -o <shot>_baked.blend "
        "followed by the options given after --. Run it with `openjd run DIR/template.yaml` or submit it with "
        "`deadline bundle submit DIR`.")
    p.add_argument("shots", nargs="+", metavar="SHOT.blend", help="the .blend files to re-bake, one task each")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the folder to write the bundle into")
    p.add_argument("--command", dest="task_command", default=DEFAULT_COMMAND, metavar="CMD",
                   help=f"how a farm worker starts this add-on's CLI, split like a shell would (default: "
                   f"{DEFAULT_COMMAND!r}; with the bpy module: 'python -m addon.blender')")
    p.add_argument("--task", choices=TASKS, default="rebake",
                   help="the command each task runs on its shot (default rebake)")
    p.add_argument("--baked-dir", metavar="DIR",
                   help="where the tasks write <shot>_baked.blend (default: beside each shot)")


def split_task_options(argv: list[str]) -> tuple[list[str], list[str]]:
    """``job-bundle ... -- OPTIONS``: the arguments before ``--`` and the options after it
    (passed to every task). Other commands are returned whole."""
    if argv[:1] == ["job-bundle"] and "--" in argv:
        i = argv.index("--")
        return argv[:i], argv[i + 1:]
    return argv, []


def check_text(what: str, text: str) -> str:
    """Refuse a string that Open Job Description would not carry as it is: ``{{`` starts
    a format-string expression (2023-09 has no escape), control characters are not
    allowed, and the YAML must stay printable."""
    if "{{" in text:
        raise SplineMotionError(f"{what} {text!r} holds '{{{{', which a job template would read as the start of "
                                "a format-string expression: rename it")
    bad = [c for c in text if unicodedata.category(c) in {"Cc", "Cs"} or c in "\ufffe\uffff"]
    if bad:
        raise SplineMotionError(f"{what} {text!r} holds a control character ({bad[0]!r}), which a job template "
                                "cannot carry: rename it")
    return text


def plan_tasks(shots: list[str], baked_dir: str | None) -> list[tuple[Path, Path]]:
    """(shot, baked) absolute paths, one pair per task; refuses missing shots, outputs
    that collide or that would overwrite a shot."""
    if len(shots) > MAX_TASKS:
        raise SplineMotionError(f"{len(shots)} shots: a job holds at most {MAX_TASKS} tasks per step; split them "
                                "into several bundles")
    pairs, seen = [], {}
    for name in shots:
        shot = Path(os.path.abspath(name))
        if not shot.is_file():
            raise SplineMotionError(f"the shot {name} is not a file" if shot.exists() else f"shot not found: {name}")
        folder = Path(os.path.abspath(baked_dir)) if baked_dir else shot.parent
        baked = folder / f"{shot.stem}_baked.blend"
        for path in (shot, baked):
            check_text("the path", str(path))
            if len(str(path)) > MAX_VALUE:
                raise SplineMotionError(f"the path {str(path)[:60]}... is longer than {MAX_VALUE} characters")
        if shot in seen:
            raise SplineMotionError(f"the shot {shot} is named twice")
        if baked in seen.values():
            raise SplineMotionError(f"two shots would write the same {baked}: give them different names, or "
                                    "leave out --baked-dir to write each beside its shot")
        seen[shot] = baked
        pairs.append((shot, baked))
    inputs = {s for s, _ in pairs}
    clash = next((b for _, b in pairs if b in inputs), None)
    if clash is not None:
        raise SplineMotionError(f"the baked file {clash} would overwrite one of the shots: rename that shot")
    return pairs


def job_template(pairs: list[tuple[Path, Path]], command: list[str], task: str, options: list[str]) -> dict:
    """The job template: one step, one task per (shot, baked) pair, each running
    ``command[0]`` (the job parameter ``Executable``) with an argument list."""
    args = [*command[1:], task, "{{Task.Param.Shot}}", "-o", "{{Task.Param.Baked}}", *options]
    return {
        "specificationVersion": SPEC,
        "name": f"Spline Motion {task}: {len(pairs)} shot{'s' if len(pairs) != 1 else ''}",
        "description": f"Re-bake each shot with the Spline Motion add-on ({task}), writing <shot>_baked.blend. "
                       "Made by `spline_motion job-bundle`.",
        "parameterDefinitions": [{
            "name": "Executable",
            "type": "STRING",
            "description": "The program that starts the add-on's command line on a worker (Blender, or a Python "
                           "with the bpy module); its fixed arguments are in the step's command.",
            "default": command[0],
            "minLength": 1,
        }],
        "steps": [{
            "name": task.capitalize(),
            "parameterSpace": {
                "taskParameterDefinitions": [
                    {"name": "Shot", "type": "PATH", "range": [str(s) for s, _ in pairs]},
                    {"name": "Baked", "type": "PATH", "range": [str(b) for _, b in pairs]},
                ],
                "combination": "(Shot, Baked)",
            },
            "script": {"actions": {"onRun": {"command": "{{Param.Executable}}", "args": args}}},
        }],
    }


def parameter_values(command: list[str]) -> dict:
    """The job parameter values as Deadline Cloud reads them from ``parameter_values.yaml``."""
    return {"parameterValues": [{"name": "Executable", "value": command[0]}]}


def asset_references(pairs: list[tuple[Path, Path]]) -> dict:
    """Deadline Cloud job attachments: the shots in, the folders of the baked files out."""
    outs = sorted({str(b.parent) for _, b in pairs})
    return {"assetReferences": {"inputs": {"filenames": [str(s) for s, _ in pairs], "directories": []},
                                "outputs": {"directories": outs}}}


def to_yaml(value, indent: int = 0) -> str:
    """Block-style YAML for dicts, lists, strings, ints and bools; every string is a
    double-quoted scalar (a JSON string literal is one), so no value is read as syntax."""
    pad = " " * indent
    if isinstance(value, (dict, list)):
        if not value:
            return pad + ("{}" if isinstance(value, dict) else "[]") + "\n"
        pairs = value.items() if isinstance(value, dict) else ((None, item) for item in value)
        return "".join(_entry(pad, key, item, indent) for key, item in pairs)
    return pad + _scalar(value) + "\n"


def _entry(pad: str, key, item, indent: int) -> str:
    """One mapping entry ``key: ...``, or with ``key`` None one sequence item ``- ...``."""
    nested = isinstance(item, (dict, list)) and bool(item)
    if key is None:
        return f"{pad}- {to_yaml(item, indent + 2)[indent + 2:]}" if nested else f"{pad}- {_scalar(item)}\n"
    return f"{pad}{key}:\n{to_yaml(item, indent + 2)}" if nested else f"{pad}{key}: {_scalar(item)}\n"


def _scalar(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (dict, list)):
        return "{}" if isinstance(value, dict) else "[]"
    return json.dumps(str(value), ensure_ascii=False)


def _check_options(task: str, options: list[str], parser: argparse.ArgumentParser, values=None) -> None:
    """The options after ``--`` must suit the task: no output options (the bundle sets
    them), nothing Open Job Description would read as syntax, and, where this build
    has the task's command, a command line its parser accepts with values the command
    accepts (``values(task, args)`` raises on those it refuses, as the command would)."""
    for opt in options:
        check_text("the task option", opt)
        if opt.split("=", 1)[0] in {"-h", "--help"}:
            raise SplineMotionError(f"the task option {opt} would print help instead of baking: see "
                                    f"`spline_motion {task} --help`")
        if opt.split("=", 1)[0] in RESERVED:
            raise SplineMotionError(f"the task option {opt} is set by the bundle (each task writes its own "
                                    "<shot>_baked.blend): leave it out")
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    if task not in sub.choices:
        raise SplineMotionError(f"this build of Spline Motion has no '{task}' command yet: use --task "
                                f"{'|'.join(t for t in TASKS if t in sub.choices)}")
    # a bad option line exits 2 with argparse's one-line message, before anything is written
    parsed = sub.choices[task].parse_args(["/shot.blend", "-o", "/shot_baked.blend", *options])
    if values is not None and task != "rebake":
        from .cli import CliError  # cli imports this module: import it when it runs

        try:
            values(task, parsed)
        except CliError as err:  # the command's own refusal, which every task would meet
            raise SplineMotionError(f"the task options refused: {err}; every task would fail on them") from None


def _write(folder: Path, files: dict[str, str]) -> None:
    """Write every file, or none: each goes to a temporary name first, then is renamed."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        temps = {}
        for name, text in files.items():
            tmp = folder / f".{name}.tmp"
            tmp.write_text(text, encoding="utf-8")
            temps[tmp] = folder / name
        for tmp, final in temps.items():
            os.replace(tmp, final)
    except OSError as err:
        for tmp in folder.glob(".*.tmp") if folder.is_dir() else ():
            tmp.unlink(missing_ok=True)
        raise SplineMotionError(f"cannot write the bundle into {folder}: {err.strerror or err}") from None


def job_bundle(args, parser: argparse.ArgumentParser, values=None) -> str:
    """Run ``job-bundle``: check everything, then write the three files."""
    try:
        command = shlex.split(args.task_command)
    except ValueError as err:
        raise SplineMotionError(f"--command {args.task_command!r}: {err}") from None
    if not command:
        raise SplineMotionError("--command is empty: give the program that starts the add-on's CLI")
    for word in command:
        check_text("the command", word)
    options = list(getattr(args, "task_options", []))
    _check_options(args.task, options, parser, values)
    pairs = plan_tasks(args.shots, args.baked_dir)
    folder = Path(os.path.abspath(args.output))
    if folder.exists() and not folder.is_dir():
        raise SplineMotionError(f"cannot write the bundle into {folder}: it is a file, not a folder")
    _write(folder, {
        "template.yaml": f"# Open Job Description job: spline_motion {args.task}, one task per shot.\n"
                         + to_yaml(job_template(pairs, command, args.task, options)),
        "parameter_values.yaml": to_yaml(parameter_values(command)),
        "asset_references.yaml": to_yaml(asset_references(pairs)),
    })
    return (f"Wrote a job bundle of {len(pairs)} task{'s' if len(pairs) != 1 else ''} ({args.task}) into {folder}: "
            f"run it with `openjd run {folder / 'template.yaml'}` or submit it with `deadline bundle submit "
            f"{folder}`")
