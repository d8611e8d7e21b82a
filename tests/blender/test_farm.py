"""The farm: ``job-bundle`` writes an Open Job Description bundle that ``openjd check``
accepts and ``openjd run`` runs end to end (the shots untouched, every output re-baked,
measured by opening it); shot paths travel as data; files the CLI opens run no Python."""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import bpy
import pytest
import yaml

import addon
from addon.blender import anim, cli, farm

ROOT = Path(__file__).resolve().parents[2]
OPENJD = Path(sys.executable).with_name("openjd")
# spaces, both quotes, $, ;, a backtick and a command substitution: each would change a shell command line
NASTY = "it's a \"shot\"; $HOME `id` $(echo x)"
FRAMES = 11


def make_shot(path: Path, length: float, baked_at: float | None = None) -> Path:
    """A shot: a straight Bezier road of ``length`` along X, an empty "Mover" and a
    rotation-keyed "Prop" (quarter turn), frames 1..11. With ``baked_at``, the Mover was
    baked along the road while it was ``baked_at`` long, and the road edited to ``length``
    afterwards (a stale live bake, as a farm's rebake finds it)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, FRAMES
    data = bpy.data.curves.new("Road", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("BEZIER")
    sp.bezier_points.add(1)
    def shape(road_length):
        for bp, x in zip(sp.bezier_points, (0.0, road_length)):
            bp.co = (x, 0.0, 0.0)
            bp.handle_left = (x - 3.0, 0.0, 0.0)
            bp.handle_right = (x + 1.0, 0.0, 0.0)

    shape(length if baked_at is None else baked_at)
    road = bpy.data.objects.new("Road", data)
    mover = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(road)
    scene.collection.objects.link(mover)
    if baked_at is not None:
        mover.select_set(True)
        road.select_set(True)
        bpy.context.view_layer.objects.active = road
        assert bpy.ops.spline_motion.bake_along_curve() == {"FINISHED"}
        shape(length)
    prop = bpy.data.objects.new("Prop", None)
    scene.collection.objects.link(prop)
    for frame, z in ((1, 0.0), (6, 0.8), (11, 1.5)):
        prop.rotation_euler = (0.0, 0.0, z)
        prop.keyframe_insert("rotation_euler", frame=frame)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def bundle(tmp_path: Path, shots, *extra: str, options=("--objects", "Mover", "--curve", "Road"),
           task: str = "bake") -> int:
    argv = ["job-bundle", *map(str, shots), "-o", str(tmp_path / "bundle"), "--task", task,
            "--command", f"{sys.executable} -m addon.blender", *extra]
    return cli.main([*argv, "--", *options] if options else argv)


@pytest.fixture
def shots(tmp_path):
    addon.register()
    folder = tmp_path / "shots"
    folder.mkdir()
    return [make_shot(folder / name, length)
            for name, length in (("shot_a.blend", 10.0), (f"{NASTY}.blend", 20.0), ("shot c.blend", 30.0))]


@pytest.fixture
def stale_shots(tmp_path):
    """Three shots whose Mover was baked (a live bake) before its road was lengthened."""
    addon.register()
    folder = tmp_path / "shots"
    folder.mkdir()
    return [make_shot(folder / name, length, baked_at=length / 2)
            for name, length in (("shot_a.blend", 10.0), (f"{NASTY}.blend", 20.0), ("shot c.blend", 30.0))]


@pytest.mark.parametrize("task", ["rebake", "bake"])
def test_three_shot_bundle_runs_with_openjd(task, request, tmp_path):
    """rebake (the default task): each shot's stale bake follows its edited road; bake:
    each shot baked from the options passed through."""
    shots = request.getfixturevalue("stale_shots" if task == "rebake" else "shots")
    before = {s: digest(s) for s in shots}
    assert bundle(tmp_path, shots, task=task, options=() if task == "rebake" else ("--objects", "Mover", "--curve",
                                                                                   "Road")) == 0
    folder = tmp_path / "bundle"
    check = subprocess.run([str(OPENJD), "check", str(folder / "template.yaml")], capture_output=True, text=True,
                           timeout=120, check=False)
    assert check.returncode == 0 and "passes validation" in check.stdout, check.stdout + check.stderr
    # the job parameters as a Deadline Cloud submission reads them, given to openjd run
    values = yaml.safe_load((folder / "parameter_values.yaml").read_text())["parameterValues"]
    params = [a for v in values for a in ("-p", f"{v['name']}={v['value']}")]
    start = time.perf_counter()
    run = subprocess.run([str(OPENJD), "run", str(folder / "template.yaml"), *params], capture_output=True,
                         text=True, cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=900,
                         check=False)
    seconds = time.perf_counter() - start
    assert run.returncode == 0 and "Session ended successfully" in run.stdout, run.stdout[-4000:] + run.stderr
    count = int(re.search(r"(?:Tasks|Chunks) run: (\d+)", run.stdout).group(1))
    print(f"openjd run: {count} tasks in {seconds:.1f} s")
    assert count == 3
    assert {s: digest(s) for s in shots} == before  # every input byte-identical
    for shot, length in zip(shots, (10.0, 20.0, 30.0)):
        out = shot.with_name(f"{shot.stem}_baked.blend")
        assert out.is_file(), sorted(p.name for p in shot.parent.iterdir())
        bpy.ops.wm.open_mainfile(filepath=str(out))
        scene = bpy.context.scene
        mover = bpy.data.objects["Mover"]
        assert anim.channels(mover).find("location", 0) is not None
        for frame in range(1, FRAMES + 1):
            scene.frame_set(frame)
            # constant speed over the whole road: this shot's own length, not another's
            assert abs(mover.matrix_world.translation.x - length * (frame - 1) / (FRAMES - 1)) < 1e-5 * length
    assert sorted(p.name for p in shots[0].parent.iterdir()) == sorted(
        [s.name for s in shots] + [f"{s.stem}_baked.blend" for s in shots])  # nothing else was written


def test_shot_paths_are_data(shots, tmp_path):
    """Each shot and its output are values of PATH task parameters, exactly as named, and
    the action is an argument list: nothing of the name is shell text."""
    assert bundle(tmp_path, shots, "--baked-dir", str(tmp_path / "baked")) == 0
    template = yaml.safe_load((tmp_path / "bundle" / "template.yaml").read_text())
    assert template["specificationVersion"] == "jobtemplate-2023-09"
    (step,) = template["steps"]
    space = {p["name"]: p for p in step["parameterSpace"]["taskParameterDefinitions"]}
    assert space["Shot"]["type"] == space["Baked"]["type"] == "PATH"
    assert space["Shot"]["range"] == [str(s) for s in shots]
    assert space["Baked"]["range"] == [str(tmp_path / "baked" / f"{s.stem}_baked.blend") for s in shots]
    assert NASTY in space["Shot"]["range"][1]
    assert step["parameterSpace"]["combination"] == "(Shot, Baked)"
    action = step["script"]["actions"]["onRun"]
    assert action["command"] == "{{Param.Executable}}"
    assert action["args"] == ["-m", "addon.blender", "bake", "{{Task.Param.Shot}}", "-o", "{{Task.Param.Baked}}",
                              "--objects", "Mover", "--curve", "Road"]
    assert "embeddedFiles" not in step["script"]  # no script file a shell would read
    refs = yaml.safe_load((tmp_path / "bundle" / "asset_references.yaml").read_text())["assetReferences"]
    assert refs["inputs"]["filenames"] == [str(s) for s in shots]
    assert refs["outputs"]["directories"] == [str(tmp_path / "baked")]
    values = yaml.safe_load((tmp_path / "bundle" / "parameter_values.yaml").read_text())["parameterValues"]
    assert values == [{"name": "Executable", "value": sys.executable}]


def test_smooth_task_and_default_command(shots, tmp_path):
    """--task smooth with its own options; the default command is Blender's."""
    assert cli.main(["job-bundle", str(shots[0]), "-o", str(tmp_path / "bundle"), "--task", "smooth", "--",
                     "--objects", "Prop", "--method", "squad"]) == 0
    template = yaml.safe_load((tmp_path / "bundle" / "template.yaml").read_text())
    action = template["steps"][0]["script"]["actions"]["onRun"]
    assert template["parameterDefinitions"][0]["default"] == "blender"
    assert action["args"] == ["--background", "--command", "spline_motion", "smooth", "{{Task.Param.Shot}}", "-o",
                              "{{Task.Param.Baked}}", "--objects", "Prop", "--method", "squad"]
    assert cli.build_parser().parse_args(["job-bundle", "x.blend", "-o", "d"]).task == "rebake"


@pytest.mark.parametrize("case, code, message", [
    ("braces", 1, "format-string"),
    ("newline", 1, "control character"),
    ("missing", 1, "shot not found"),
    ("output option", 1, "set by the bundle"),
    ("help option", 1, "would print help"),
    ("unknown option", 2, "unrecognized arguments: --bogus"),
    ("required option", 2, "--curve"),
    ("same output", 1, "would write the same"),
    ("bundle is a file", 1, "not a folder"),
    ("empty command", 1, "--command is empty"),
    ("negative speed", 1, "--speed must be at least"),
    ("frames backwards", 1, "the last frame must come after the first"),
    ("bank over the limit", 1, "--bank-max must be from 0 to 90 degrees"),
    ("path among the objects", 1, "which is the path (--curve)"),
])
def test_refusals_write_nothing(shots, tmp_path, capsys, case, code, message):
    extra, options, named = [], ("--objects", "Mover", "--curve", "Road"), list(shots)
    if case == "braces":
        named.append(make_shot(tmp_path / "shots" / "x{{Param.Executable}}.blend", 5.0))
    elif case == "newline":
        named.append(make_shot(tmp_path / "shots" / "two\nlines.blend", 5.0))
    elif case == "missing":
        named.append(tmp_path / "shots" / "nope.blend")
    elif case == "output option":
        options = (*options, "--output", "/tmp/elsewhere.blend")
    elif case == "help option":
        options = ("--help",)
    elif case == "unknown option":
        options = (*options, "--bogus")
    elif case == "required option":
        options = ("--objects", "Mover")
    elif case == "same output":
        (tmp_path / "other").mkdir()
        named.append(make_shot(tmp_path / "other" / "shot_a.blend", 5.0))
        extra = ["--baked-dir", str(tmp_path / "baked")]
    elif case == "bundle is a file":
        (tmp_path / "bundle").write_text("not a folder")
    elif case == "empty command":
        extra = ["--command", "  "]
    elif case == "negative speed":  # values the bake command refuses: every task would fail on the farm
        options = (*options, "--speed", "-3")
    elif case == "frames backwards":
        options = (*options, "--frames", "5", "1")
    elif case == "bank over the limit":
        options = (*options, "--bank-max", "100")
    elif case == "path among the objects":
        options = ("--objects", "Road", "--curve", "Road")
    capsys.readouterr()
    assert bundle(tmp_path, named, *extra, options=options) == code
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not (tmp_path / "bundle").is_dir() or not list((tmp_path / "bundle").iterdir())


def test_a_task_this_build_lacks_is_refused():
    """Until a build has the task's command (rebake comes with Live bakes), the bundle is
    refused rather than written to fail on every task."""
    parser = argparse.ArgumentParser()
    parser.add_subparsers(dest="command").add_parser("smooth")
    with pytest.raises(addon.blender.errors.SplineMotionError, match="no 'rebake' command yet: use --task smooth"):
        farm._check_options("rebake", [], parser)


def make_trap(path: Path, markers: Path) -> Path:
    """A shot that runs Python if allowed to: a text block registered to run on load and a
    scripted driver (beyond Blender's simple expressions), each leaving a marker file."""
    make_shot(path, 10.0)
    text = bpy.data.texts.new("on_load.py")
    text.write(f"open({str(markers / 'text_ran')!r}, 'w').write('x')\n")
    text.use_module = True
    gadget = bpy.data.objects.new("Gadget", None)
    bpy.context.scene.collection.objects.link(gadget)
    driver = gadget.driver_add("location", 0).driver
    driver.type = "SCRIPTED"
    driver.expression = f"open({str(markers / 'driver_ran')!r}, 'w').write('x') * 0 + frame"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    for marker in markers.glob("*_ran"):
        marker.unlink()
    return path


def test_opened_files_run_no_python(tmp_path):
    """Auto-execution stays off when the CLI opens a file, even with the preference on
    (as a farm user's might be): the text block and the driver do not run while the CLI
    bakes, nor after, when the scene is evaluated. The same file opened with scripts
    allowed runs both (the trap is real on this Blender line)."""
    addon.register()
    markers = tmp_path / "markers"
    markers.mkdir()
    trap = make_trap(tmp_path / "trap.blend", markers)
    prefs = bpy.context.preferences.filepaths
    saved = prefs.use_scripts_auto_execute
    prefs.use_scripts_auto_execute = True
    try:
        for argv in (["smooth", str(trap), "--objects", "Prop", "-o", str(tmp_path / "s.blend")],
                     ["bake", str(trap), "--objects", "Mover", "--curve", "Road", "-o", str(tmp_path / "b.blend")]):
            assert cli.main(argv) == 0
            bpy.context.scene.frame_set(7)
            bpy.context.view_layer.update()
            assert not list(markers.iterdir()), argv[0]
            assert bpy.data.objects["Gadget"].location.x == 0.0 and bpy.app.autoexec_fail
        bpy.ops.wm.open_mainfile(filepath=str(trap), use_scripts=True)
        bpy.context.scene.frame_set(7)
        bpy.context.view_layer.update()
    finally:
        prefs.use_scripts_auto_execute = saved
    assert sorted(p.name for p in markers.iterdir()) == ["driver_ran", "text_ran"]
    assert bpy.data.objects["Gadget"].location.x == 7.0
