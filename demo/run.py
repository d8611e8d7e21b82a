"""The demo's main job: build, bake with the CLI, save, measure, print, plot."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import bpy

import addon
from addon.blender import cli

from . import compare
from . import scene as demo_scene

ROOT = Path(__file__).resolve().parents[1]


def parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m demo", description=__doc__)
    p.add_argument("--frames", type=int, default=250, help="length of the animation in frames (default 250)")
    p.add_argument("--output", default=str(ROOT / "demo_output"), help="folder for the .blend and the plot")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG plot")
    return p.parse_args(argv)


def _cli(argv: list[str]) -> None:
    print("$ spline_motion " + " ".join(f'"{a}"' if " " in a else a for a in argv))
    code = cli.main(argv)
    if code != 0:
        raise SystemExit(f"the CLI failed with exit code {code}")


def main(argv: list[str] | None = None) -> int:
    run(parse(argv or []))
    return 0


def run(args: argparse.Namespace) -> dict:
    """The whole demo; returns the figures (rows, prop and forearm turns) and the files written."""
    out_dir = Path(args.output).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    frames = (1, 1 + args.frames)
    start = time.perf_counter()

    addon.register()
    try:
        demo_scene.build(frames)
        scene = bpy.context.scene
        # the prop as keyed: Blender interpolates quaternion components, so the -q key spins it the long way
        keyed_turns = compare.turn_angles(compare.world_quaternions(scene, bpy.data.objects["Prop"], *frames))
        arm_keyed = compare.turn_angles(compare.bone_quaternions(scene, bpy.data.objects["Arm"], "Forearm", *frames))
        src = out_dir / "demo_scene.blend"
        result = out_dir / "spline_motion_demo.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(src))
        print(f"built the demo scene from nothing: {src}")

        _cli(["bake", str(src), "--objects", "Car", "--curve", "Road", "--orientation", "follow",
              "-o", str(result)])
        _cli(["bake", str(result), "--objects", "Camera", "--curve", "Camera Path", "--orientation", "follow",
              "--forward=-Z", "--up=Y", "-o", str(result), "--overwrite"])
        _cli(["smooth", str(result), "--objects", "Prop", "-o", str(result), "--overwrite"])
        _cli(["smooth", str(result), "--objects", "Arm", "--bones", "Forearm", "-o", str(result), "--overwrite"])

        # live bakes: the road is edited after the bake; rebake puts the car on the new road
        bpy.ops.wm.open_mainfile(filepath=str(result))
        demo_scene.edit_road(bpy.data.objects["Road"])
        edited = out_dir / "demo_road_edited.blend"
        rebaked = out_dir / "spline_motion_demo_rebaked.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(edited))
        print(f"edited the road after the bake: {edited}")
        _cli(["rebake", str(edited), "-o", str(rebaked)])
        bpy.ops.wm.open_mainfile(filepath=str(rebaked))
        live = compare.measure(bpy.context.scene, bpy.data.objects["Car"], bpy.data.objects["Road"],
                               "rebake, road edited", *frames)

        bpy.ops.wm.open_mainfile(filepath=str(result))
        scene = bpy.context.scene
        ob = bpy.data.objects
        rows = [
            compare.measure(scene, ob["Car"], ob["Road"], "Spline Motion bake", *frames),
            compare.measure(scene, ob["Car Follow Path"], ob["Road"], "Follow Path (linear offset)", *frames),
            compare.measure(scene, ob["Camera"], ob["Camera Path"], "Spline Motion bake (NURBS)", *frames),
        ]
        smooth_turns = compare.turn_angles(compare.world_quaternions(scene, ob["Prop"], *frames))
        arm_smooth = compare.turn_angles(compare.bone_quaternions(scene, ob["Arm"], "Forearm", *frames))
        print()
        print(compare.table(rows + [live]))
        print()
        print(compare.turn_table([("Prop", "as keyed", keyed_turns), ("Prop", "smooth_rotation", smooth_turns),
                                  ("Arm: Forearm", "as keyed", arm_keyed),
                                  ("Arm: Forearm", "smooth_rotation", arm_smooth)]))
        if not args.no_plot:
            png = out_dir / "speed.png"
            compare.plot(rows[:2], png)
            print(f"plot of speed over frames: {png}")
        print(f"baked scene: {result}  ({time.perf_counter() - start:.1f} s)")
    finally:
        addon.unregister()
    return {"rows": rows, "keyed_turns": keyed_turns, "smooth_turns": smooth_turns, "blend": result, "rebaked": live,
            "arm_keyed_turns": arm_keyed, "arm_smooth_turns": arm_smooth,
            "plot": None if args.no_plot else out_dir / "speed.png"}
