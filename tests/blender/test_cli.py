"""The background bake CLI: ``spline_motion`` commands called as Blender would call the
registered command (an argv list), and once as ``python -m addon.blender``."""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

import addon
from addon.blender import anim, cli

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def blend(scene, tmp_path):
    """A saved scene: a straight Bezier road of length 10 along X and an empty."""
    addon.register()
    scene.frame_start, scene.frame_end = 1, 11
    data = bpy.data.curves.new("Road", "CURVE")
    data.dimensions = "3D"
    sp = data.splines.new("BEZIER")
    sp.bezier_points.add(1)
    for bp, x in zip(sp.bezier_points, (0.0, 10.0)):
        bp.co = (x, 0.0, 0.0)
        bp.handle_left = (x - 3.0, 0.0, 0.0)
        bp.handle_right = (x + 1.0, 0.0, 0.0)
    scene.collection.objects.link(bpy.data.objects.new("Road", data))
    scene.collection.objects.link(bpy.data.objects.new("Mover", None))
    path = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_help(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "bake" in out and "measure" in out
    assert cli.main(["bake", "--help"]) == 0
    out = capsys.readouterr().out
    for option in ("--objects", "--curve", "--frames", "--speed", "--duration", "--orientation", "--keys",
                   "--output", "--overwrite"):
        assert option in out


def test_bake_writes_a_new_file_and_leaves_the_input(blend, capsys):
    before = digest(blend)
    assert cli.main(["bake", str(blend), "--objects", "Mover", "--curve", "Road"]) == 0
    out = blend.with_name("scene_baked.blend")
    assert out.is_file() and digest(blend) == before
    assert "Baked Mover" in capsys.readouterr().out
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    mover = bpy.data.objects["Mover"]
    for f in range(1, 12):
        scene.frame_set(f)
        assert abs(mover.matrix_world.translation.x - (f - 1)) < 1e-5  # constant speed, 1 unit per frame


def test_bake_options(blend, tmp_path):
    out = tmp_path / "sub" / "out.blend"
    argv = ["bake", str(blend), "--objects", "Mover", "--curve", "Road", "--frames", "1", "21", "--speed", "12",
            "--every", "2", "--orientation", "follow", "--forward", "X", "--up", "Z", "-o", str(out)]
    assert cli.main(argv) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    mover = bpy.data.objects["Mover"]
    fc = anim.channels(mover).find("location", 0)
    co = np.empty(2 * len(fc.keyframe_points), np.float32)
    fc.keyframe_points.foreach_get("co", co)
    assert list(co[::2]) == list(range(1, 22, 2))
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    assert np.allclose(co[1::2], np.minimum((co[::2] - 1) * 12 / fps, 10.0), atol=1e-5)
    assert anim.channels(mover).find("rotation_euler", 2) is not None


@pytest.mark.parametrize("argv, code, message", [
    (["bake", "{blend}", "--objects", "Nope", "--curve", "Road"], 1, "no object named 'Nope'"),
    (["bake", "{blend}", "--objects", "Mover", "--curve", "Mover"], 1, "Curve or Curves"),
    (["bake", "{blend}", "--objects", "Mover", "--curve", "Road", "-o", "{blend}"], 1, "--overwrite"),
    (["bake", "{missing}", "--objects", "Mover", "--curve", "Road"], 1, "not found"),
    (["bake", "{blend}", "--objects", "Mover"], 2, "--curve"),
    (["bake", "{blend}", "--objects", "Mover", "--curve", "Road", "--frames", "9", "3"], 1, "frame"),
    (["explode"], 2, "invalid choice"),
    # degree options are checked in degrees, the unit typed (issue 12, item 8)
    (["bake", "{blend}", "--objects", "Mover", "--curve", "Road", "--bank-max", "100"], 1,
     "--bank-max must be from 0 to 90 degrees, got 100"),
    (["smooth", "{blend}", "--objects", "Mover", "--rotation-tolerance", "-1"], 1,
     "--rotation-tolerance must be at least 5.72958e-08 degrees, got -1"),
    # the curve named among the objects: the CLI says which name is the path (item 9)
    (["bake", "{blend}", "--objects", "Road", "--curve", "Road"], 1, "--objects names 'Road', which is the path"),
    (["bake", "{blend}", "--objects", "Mover", "Road", "--curve", "Road"], 1,
     "--objects names 'Road', which is the path (--curve)"),
])
def test_failures_exit_non_zero_with_one_line(blend, capsys, argv, code, message):
    before = digest(blend)
    argv = [a.format(blend=blend, missing=blend.with_name("missing.blend")) for a in argv]
    assert cli.main(argv) == code
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert digest(blend) == before
    assert not blend.with_name("scene_baked.blend").exists()


def test_overwrite_when_asked(blend):
    assert cli.main(["bake", str(blend), "--objects", "Mover", "--curve", "Road", "-o", str(blend),
                     "--overwrite"]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    assert anim.channels(bpy.data.objects["Mover"]) is not None


def test_measure_prints_the_figures(blend, capsys):
    assert cli.main(["bake", str(blend), "--objects", "Mover", "--curve", "Road"]) == 0
    capsys.readouterr()
    assert cli.main(["measure", str(blend.with_name("scene_baked.blend")), "--object", "Mover"]) == 0
    out = capsys.readouterr().out
    length = float(re.search(r"length ([0-9.e+-]+)", out).group(1))
    ratio = float(re.search(r"max/min ([0-9.e+-]+)", out).group(1))
    assert abs(length - 10.0) < 1e-5 and 1.0 <= ratio < 1.0 + 1e-5


def test_cli_command_is_registered_with_blender():
    addon.register()
    assert cli._HANDLE is not None
    addon.unregister()
    assert cli._HANDLE is None
    addon.register()


def test_python_dash_m_entry(blend):
    """The same entry with the bpy module, in a fresh interpreter."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-m", "addon.blender", "bake", str(blend), "--objects", "Mover",
                           "--curve", "Road", "-o", str(blend.with_name("m.blend"))],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert blend.with_name("m.blend").is_file()
    bad = subprocess.run([sys.executable, "-m", "addon.blender", "bake", str(blend), "--objects", "X", "--curve",
                          "Road"], capture_output=True, text=True, cwd=ROOT, env=env, timeout=120, check=False)
    assert bad.returncode == 1 and "no object named 'X'" in bad.stderr


def test_scene_option_evaluates_the_named_scene(blend, tmp_path, capsys):
    """--scene works on a scene that is not the file's active one (Blender evaluates
    objects only in the window's scene), and the saved file keeps its active scene."""
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    first = bpy.context.scene.name
    second = bpy.data.scenes.new("Second")
    mover = bpy.data.objects.new("Walker", None)
    second.collection.objects.link(mover)
    second.frame_start, second.frame_end = 1, 11
    for frame, x in ((1, 0.0), (11, 10.0)):
        mover.location = (x, 0.0, 0.0)
        mover.keyframe_insert("location", frame=frame)
    path = tmp_path / "two_scenes.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    capsys.readouterr()
    assert cli.main(["measure", str(path), "--object", "Walker", "--scene", "Second"]) == 0
    out = capsys.readouterr().out
    length = float(re.search(r"length ([0-9.eE+-]+)", out).group(1))
    assert abs(length - 10.0) < 1e-4  # measured in the named scene, not the active one
    bpy.data.scenes["Second"].collection.objects.link(bpy.data.objects["Road"])  # the file was reloaded
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    out_path = tmp_path / "baked.blend"
    assert cli.main(["bake", str(path), "--objects", "Walker", "--curve", "Road", "--scene", "Second",
                     "-o", str(out_path)]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out_path))
    assert bpy.context.scene.name == first
    bpy.context.window.scene = bpy.data.scenes["Second"]
    bpy.context.view_layer.update()
    scene = bpy.context.scene
    walker = bpy.data.objects["Walker"]
    for f in (1, 6, 11):
        scene.frame_set(f)
        assert abs(walker.matrix_world.translation.x - (f - 1)) < 1e-5
