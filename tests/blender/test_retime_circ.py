"""Retime Motion's F-Curves path on Circ-eased location keys is exact: Circ's slope is
infinite at its keys (ease in: the segment's end; ease out: its start; in-out: its middle),
like 1 / sqrt(distance), and the path's arc length is integrated there with a change of
variable that removes it.

Before: a straight path of keys with Circ Ease In measured 0.18 % short (18.1497 against
18.1828), after 54,736 panels that did not converge, and the retime warned. Besides the
singularity, the slope within 1e-4 frames of a key was the next segment's (Blender gives
the key's value there), and float32 frames resolve Circ's value near its infinite slope
only to about 3e-4 of the change.

The truths are independent of our code: the length of the polyline through the keys (all
three channels keyed at the same frames with the same easing move along straight lines),
and for a curved path (Y keyed at one more frame) chord sums of Robert Penner's Circ
formulas in float64 (written here; checked against Blender's ``fcurve.evaluate``) at frames
graded towards every key (f = lo + W sin^2(pi s / 2), s uniform), with Richardson
extrapolation. (Chord sums of Blender's own float32 values come out 2e-6 long there: float32
resolves Circ near its infinite slope only coarsely, and the noise adds length.) The played
positions are read with ``frame_set``.
"""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

import addon  # noqa: E402
from addon.blender.anim import channels  # noqa: E402

KEYS = [(1, (0.0, 0.0, 0.0)), (30, (5.0, 2.0, 0.0)), (60, (6.0, 8.0, 1.0)), (100, (0.0, 10.0, 3.0))]
EASINGS = ("EASE_IN", "EASE_OUT", "EASE_IN_OUT", "AUTO")


def keyed_scene(easing: str, extra_y=None, kind: str = "CIRC"):
    """An Empty keyed as an animator does (Insert Keyframe on location at each frame), then
    every key set to ``kind`` with ``easing`` (T, then Ctrl+E in the Graph Editor);
    ``extra_y`` = (frame, value): one more key on location Y only."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    addon.register()
    ob = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(ob)
    for f, p in KEYS:
        ob.location = p
        ob.keyframe_insert("location", frame=f)
    if extra_y is not None:
        scene.frame_set(extra_y[0])
        ob.location[1] = extra_y[1]
        ob.keyframe_insert("location", index=1, frame=extra_y[0])
    for fc in channels(ob):
        for k in fc.keyframe_points:
            k.interpolation, k.easing = kind, easing
        fc.update()
    bpy.context.view_layer.update()
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    return scene, ob


def polyline_truth() -> float:
    keys = np.array([p for _, p in KEYS], np.float32).astype(float)
    return float(np.linalg.norm(np.diff(keys, axis=0), axis=1).sum())


def sampled_path(fcs, pieces: np.ndarray, n: int) -> np.ndarray:
    """Blender's positions (m, 3) at n graded steps on each piece between ``pieces``."""
    return np.array([[fc.evaluate(float(f)) for fc in fcs] for f in graded_frames(pieces, n)])


def graded_frames(pieces: np.ndarray, n: int) -> np.ndarray:
    """n steps on each piece, lo + W sin^2(pi s / 2) for s uniform in [0, 1]: dense at both ends."""
    s = np.linspace(0.0, 1.0, n + 1)[:-1]
    frames = np.concatenate([lo + (hi - lo) * np.sin(0.5 * np.pi * s) ** 2 for lo, hi in zip(pieces[:-1], pieces[1:])])
    return np.append(frames, pieces[-1])


def penner_circ(easing: str, u: np.ndarray) -> np.ndarray:
    """Robert Penner's Circ easing on [0, 1] -> [0, 1] in float64 (AUTO is ease in)."""
    if easing in ("EASE_IN", "AUTO"):
        return 1 - np.sqrt((1 - u) * (1 + u))
    if easing == "EASE_OUT":
        return np.sqrt(u * (2 - u))
    w = 2 * u
    first = 0.5 * (1 - np.sqrt(np.clip((1 - w) * (1 + w), 0, None)))
    second = 0.5 * (1 + np.sqrt(np.clip((w - 1) * (3 - w), 0, None)))  # 1 - (w - 2)^2
    return np.where(w < 1, first, second)


def circ_positions(ob, easing: str, frames: np.ndarray) -> np.ndarray:
    """The location (m, 3) at ``frames`` from the keys (read from the F-curves) by Penner's
    formulas in float64: the curve Blender's float32 values lie on."""
    out = []
    for i in range(3):
        kp = channels(ob).find("location", i).keyframe_points
        co = np.array([k.co[:] for k in kp], float)
        j = np.clip(np.searchsorted(co[:, 0], frames, side="right") - 1, 0, len(co) - 2)
        x0, x1, y0, y1 = co[j, 0], co[j + 1, 0], co[j, 1], co[j + 1, 1]
        out.append(y0 + (y1 - y0) * penner_circ(easing, np.clip((frames - x0) / (x1 - x0), 0, 1)))
    return np.stack(out, axis=1)


def richardson_truth(ob, easing, pieces, n=4000) -> tuple[float, np.ndarray]:
    """The length of the curve of Penner's formulas: chord sums at n / 2 and n graded steps
    per piece, extrapolated (h^2); and the fine samples (checked against Blender's values)."""
    fine_f = graded_frames(pieces, n)
    coarse, fine = circ_positions(ob, easing, graded_frames(pieces, n // 2)), circ_positions(ob, easing, fine_f)
    fcs = [channels(ob).find("location", i) for i in range(3)]
    far = np.abs(fine_f[:, None] - pieces[None]).min(axis=1) > 0.1  # float32 frames resolve Circ poorly near its ends
    blender = np.array([[fc.evaluate(float(f)) for fc in fcs] for f in fine_f[far][::7]])
    assert np.abs(blender - fine[far][::7]).max() < 2e-5
    lc, lf = (float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) for p in (coarse, fine))
    return (4 * lf - lc) / 3, fine


def arc_coordinates(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance along the dense polyline ``path`` of each point's nearest point on it."""
    a, b = path[:-1], path[1:]
    ab = b - a
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(ab, axis=1))])
    out = []
    for p in points:
        x = np.clip(((p - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-300), 0.0, 1.0)
        d = np.linalg.norm(a + x[:, None] * ab - p, axis=1)
        i = int(np.argmin(d))
        out.append(cum[i] + x[i] * np.linalg.norm(ab[i]))
    return np.array(out)


def played(scene, ob, f0: int, f1: int) -> np.ndarray:
    track = []
    for f in range(f0, f1 + 1):
        scene.frame_set(f)
        track.append(np.array(ob.matrix_world.translation))
    return np.array(track)


def retime(capfd) -> str:
    capfd.readouterr()
    assert bpy.ops.spline_motion.retime_motion(path_source="FCURVES", keep_holds=False) == {"FINISHED"}
    return capfd.readouterr().out


@pytest.mark.parametrize("easing", EASINGS)
def test_circ_keys_on_straight_lines_retime_exactly(easing, capfd):
    scene, ob = keyed_scene(easing)
    fcs = [channels(ob).find("location", i) for i in range(3)]
    dense = sampled_path(fcs, np.array([1.0, 15.5, 30, 45, 60, 80, 100]), 800)  # the path as Blender plays it
    out = retime(capfd)
    assert "could not be measured" not in out and "Warning" not in out, out
    truth = polyline_truth()  # 18.18282839081428
    track = played(scene, ob, 1, 100)
    s = arc_coordinates(track, dense)
    length = s[-1] - s[0]
    # before: 0.18 % short (Ease In), and steps 18 % uneven near the keys
    assert abs(length - truth) <= 2e-6 * truth, (length, truth)
    step = truth / 99
    assert np.abs(np.diff(s) - step).max() <= 2e-5 * step, np.abs(np.diff(s) - step).max() / step
    # the report's length is the truth too
    said = float(out.split("length ")[1].split(" ")[0])
    assert said == pytest.approx(truth, abs=6e-5)  # printed to 6 digits


@pytest.mark.parametrize("easing", EASINGS)
def test_circ_keys_on_a_curved_path_retime_exactly(easing, capfd):
    # Y keyed once more, at frame 45: between 30 and 60 the channels ease differently (Y's
    # infinite slope at 45 while X and Z move smoothly there), so the path curves
    scene, ob = keyed_scene(easing, extra_y=(45, 3.0))
    pieces = np.array([1.0, 30, 37.5, 45, 52.5, 60, 80, 100])  # the keys and the in-out middles
    truth, dense = richardson_truth(ob, easing, pieces)
    out = retime(capfd)
    assert "could not be measured" not in out and "Warning" not in out, out
    track = played(scene, ob, 1, 100)
    s = arc_coordinates(track, dense)
    assert s[0] == pytest.approx(0.0, abs=1e-6) and s[-1] == pytest.approx(truth, rel=2e-6), (s[-1], truth)
    said = float(out.split("length ")[1].split(" ")[0])
    assert said == pytest.approx(truth, abs=6e-5)  # printed to 6 digits
    step = truth / 99
    assert np.abs(np.diff(s) - step).max() <= 5e-5 * step, np.abs(np.diff(s) - step).max() / step


def test_the_warning_stays_where_the_length_cannot_converge(capfd):
    # a key on every frame at random places, Bezier: the speed from Blender's float32
    # evaluation of so many sharp turns is noise at 1e-7; the length is measured as well as
    # the noise allows and the retime says so
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    ob = bpy.data.objects.new("Jitter", None)
    bpy.context.scene.collection.objects.link(ob)
    rng = np.random.default_rng(1)
    for f in range(1, 200):
        ob.location = rng.normal(size=3)
        ob.keyframe_insert("location", frame=f)
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    out = retime(capfd)
    assert "could not be measured to the tolerance (1e-07 relative)" in out and "Warning" in out, out
