"""Frame ranges of a bake: the scene's fps, the range from the options, key frames, and
the longest range one bake accepts."""

from __future__ import annotations

import numpy as np

from .errors import SplineMotionError


def scene_fps(scene) -> float:
    """Frames per second of the scene (fps / fps_base)."""
    return scene.render.fps / scene.render.fps_base


MAX_FRAMES = 1_000_000
"""The longest frame range one bake accepts (keys per channel at most this + 1): a
bounded memory use (see README, "Limits"), and a clear refusal instead of a stall."""


def check_frame_span(f0: float, f1: float, where: str = "the frame range") -> None:
    """Refuse a range longer than ``MAX_FRAMES`` frames with a message that says why."""
    if f1 - f0 > MAX_FRAMES:
        raise SplineMotionError(
            f"{where} {f0:g}..{f1:g} spans {f1 - f0:,.0f} frames; one bake handles at most {MAX_FRAMES:,}: "
            "bake a shorter range (or several ranges one after another)"
        )


def frame_range(scene, props) -> tuple[int, int]:
    """(first, last) frame from ``use_scene_range`` / ``frame_start`` / ``frame_end``."""
    if getattr(props, "use_scene_range", True):
        f0, f1 = scene.frame_start, scene.frame_end
        where = "the scene's frame range"
    else:
        f0, f1 = props.frame_start, props.frame_end
        where = "Start and End"
    if f1 <= f0:
        raise SplineMotionError(f"{where} is {f0}..{f1}: the last frame must come after the first; fix the range")
    check_frame_span(f0, f1, where)
    return int(f0), int(f1)


def key_frames(f0: float, f1: float, step: int = 1) -> np.ndarray:
    """f0, f0 + step, ... and always f1 (float frames)."""
    if step < 1:
        raise SplineMotionError(f"key every {step} frames: the step must be 1 or more")
    check_frame_span(f0, f1, "the keyed range")
    frames = np.arange(f0, f1, step, dtype=float)
    return np.append(frames, float(f1))
