"""Figures for the demo: motion as Blender evaluates it, against the true curve.

For each object the positions come from ``frame_set`` + ``matrix_world`` at every
frame; the true curve is the path read exactly (``read_path``: Blender's own spline
in world space) and measured by exact arc length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from addon.blender.read_curves import read_path
from addon.core.arclength import ArcLengthTable
from addon.core.projection import nearest_parameters


@dataclass
class Figures:
    """One object's motion along one path over frames f0..f1."""

    name: str
    method: str
    path: str
    length: float
    frames: np.ndarray
    speed: np.ndarray  # per-frame speed along the true curve, scene units per second (len n-1)
    chord_speed: np.ndarray  # per-frame straight-line speed, scene units per second (len n-1)
    off_curve: float  # largest distance from the true curve (scene units)
    travelled: float  # largest |s(frame k) - k/N L| (scene units)
    step_spread: float  # max |arc step / mean - 1| of the per-frame steps along the curve

    @property
    def speed_ratio(self) -> float:
        return float(self.speed.max() / self.speed.min())


def positions(scene, ob, f0: int, f1: int) -> np.ndarray:
    """World positions (n, 3) of ``ob`` at frames f0..f1 as Blender evaluates them."""
    out = np.empty((f1 - f0 + 1, 3))
    for i, f in enumerate(range(f0, f1 + 1)):
        scene.frame_set(f)
        out[i] = ob.matrix_world.translation
    return out


def measure(scene, ob, path_ob, method: str, f0: int, f1: int) -> Figures:
    path = read_path(path_ob)
    table = ArcLengthTable(path.curve, tol=1e-12)
    pos = positions(scene, ob, f0, f1)
    t = nearest_parameters(path.curve, pos)
    off = float(np.linalg.norm(path.curve(t) - pos, axis=-1).max())
    s = table.s(t)
    n = f1 - f0
    travelled = float(np.abs(s - np.arange(n + 1) / n * table.length).max())
    steps = np.diff(s)
    fps = scene.render.fps / scene.render.fps_base
    chord = np.linalg.norm(np.diff(pos, axis=0), axis=-1) * fps
    return Figures(ob.name, method, path_ob.name, float(table.length), np.arange(f0, f1 + 1), steps * fps, chord,
                   off, travelled, float(np.abs(steps / steps.mean() - 1).max()))


def world_quaternions(scene, ob, f0: int, f1: int) -> np.ndarray:
    """World orientations (n, 4) (w, x, y, z) of ``ob`` at frames f0..f1."""
    out = np.empty((f1 - f0 + 1, 4))
    for i, f in enumerate(range(f0, f1 + 1)):
        scene.frame_set(f)
        out[i] = ob.matrix_world.to_quaternion()
    return out


def bone_quaternions(scene, arm, bone: str, f0: int, f1: int) -> np.ndarray:
    """World orientations (n, 4) of a pose bone (``arm.matrix_world @ pose_bone.matrix``) at frames f0..f1."""
    out = np.empty((f1 - f0 + 1, 4))
    for i, f in enumerate(range(f0, f1 + 1)):
        scene.frame_set(f)
        out[i] = (arm.matrix_world @ arm.pose.bones[bone].matrix).to_quaternion()
    return out


def turn_angles(q: np.ndarray) -> np.ndarray:
    """Angle (degrees) turned from each frame to the next (q and -q the same rotation)."""
    a, b = q[:-1], np.where((np.einsum("ij,ij->i", q[:-1], q[1:]) < 0)[:, None], -q[1:], q[1:])
    # the atan2 form: exact for small turns, where arccos of the dot product loses digits
    return np.degrees(4 * np.arctan2(np.linalg.norm(a - b, axis=1), np.linalg.norm(a + b, axis=1)))


def table(rows: list[Figures]) -> str:
    head = (f"{'object':<18} {'method':<26} {'path':<12} {'length':>9} {'speed max/min':>14} {'step spread':>12} "
            f"{'off curve':>11} {'travel err':>11}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r.name:<18} {r.method:<26} {r.path:<12} {r.length:>9.4f} {r.speed_ratio:>14.6f} "
            f"{r.step_spread:>12.2e} {r.off_curve:>11.2e} {r.travelled:>11.2e}"
        )
    lines.append("speed max/min: largest over smallest per-frame speed along the true curve, as Blender plays "
                 "the scene (1 = perfectly even); step spread: the largest relative deviation of a per-frame step "
                 "from the mean; off curve: largest distance from the true curve; travel err: largest error of the "
                 "distance travelled by frame k against k/N of the length (scene units).")
    return "\n".join(lines)


def turn_table(rows: list[tuple[str, str, np.ndarray]]) -> str:
    """Rotation figures: (object, method, per-frame turns in degrees) per row."""
    head = f"{'object':<14} {'rotation':<16} {'total turn':>11} {'peak deg/frame':>15} {'angular speed max/min':>22}"
    lines = [head, "-" * len(head)]
    for name, method, turns in rows:
        ratio = turns.max() / turns.min() if turns.min() > 0 else float("inf")
        lines.append(f"{name:<14} {method:<16} {turns.sum():>11.1f} {turns.max():>15.3f} {ratio:>22.3f}")
    lines.append("turns as Blender plays them (world orientation per frame); a key stored as -q makes the keyed "
                 "quaternion F-curves turn the long way.")
    return "\n".join(lines)


def plot(rows: list[Figures], path) -> None:
    """Speed over frames for each row, as a PNG (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5), dpi=120)
    for r in rows:
        ax.plot(r.frames[1:], r.speed, label=f"{r.name}: {r.method} (max/min {r.speed_ratio:.5f})")
    ax.set_xlabel("frame")
    ax.set_ylabel("speed along the road (scene units per second)")
    ax.set_title("Speed along the road, as Blender plays it")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)

