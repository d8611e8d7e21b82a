"""Motion along a path over frames (pure numpy): a speed profile maps frames to the
distance travelled, the arc-length table maps distance to the curve parameter.

``timing_profile`` turns the timing options into a profile; ``PathMotion`` evaluates
positions, velocities and orientations at frames, vectorized. Raises ``ValueError``
with a message for the user on options that cannot be met.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .speed_profiles import ConstantSpeed, EaseInOut, path_distance


@dataclass
class PathMotion:
    """The exact motion along ``curve`` (world space), as functions of the frame.

    ``position(frames)`` -> (n, 3); ``velocity(frames)`` -> (n, 3) units per frame;
    ``orientation(frames)`` -> (n, 4) quaternions (w, x, y, z) from ``orient(t,
    frames)``, or None when there is no ``orient``. ``offset`` is where the motion
    starts along the direction of travel, ``lag`` how far behind the profile it runs
    (a follower in a train).
    """

    curve: object
    table: object  # an ArcLengthTable of curve
    f0: float
    f1: float
    profile: object  # a SpeedProfile over frames
    wrap: bool
    offset: float = 0.0
    reverse: bool = False
    orient: Callable | None = None
    lag: float = 0.0
    notes: list = field(default_factory=list)

    @property
    def length(self) -> float:
        return float(self.table.length)

    def _travelled(self, frames) -> np.ndarray:
        return self.profile.distance(np.asarray(frames, dtype=float)) - self.lag

    def distances(self, frames) -> np.ndarray:
        """Distance along the path (from its start) at frames; open paths hold at the ends."""
        return path_distance(self._travelled(frames), self.length, self.offset, self.reverse, self.wrap, clamp=True)

    def moving(self, frames) -> np.ndarray:
        """1.0 where the motion is on the path, 0.0 where it holds at an end of an open path."""
        if self.wrap:
            return np.ones(np.shape(frames))
        s = self.offset + self._travelled(frames)
        return ((s >= 0.0) & (s <= self.length)).astype(float)

    def parameters(self, frames) -> np.ndarray:
        return self.table.t(self.distances(frames))

    def position(self, frames) -> np.ndarray:
        return self.curve(self.parameters(frames))

    def velocity(self, frames) -> np.ndarray:
        """d position / d frame: the unit tangent times the profile's speed (0 while held)."""
        frames = np.asarray(frames, dtype=float)
        speed = self.profile.speed(frames) * (-1.0 if self.reverse else 1.0) * self.moving(frames)
        d = self.curve.derivative(self.parameters(frames))
        unit = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-300)
        return unit * speed[:, None]

    def orientation(self, frames, t=None) -> np.ndarray | None:
        """World rotations (n, 4) at frames (``t``: their path parameters, if known)."""
        if self.orient is None:
            return None
        return self.orient(self.parameters(frames) if t is None else t, frames)

    def along(self, s: np.ndarray) -> np.ndarray:
        """How far along the direction of travel path distances ``s`` lie (for ordering)."""
        out = (self.length - s) if self.reverse else np.asarray(s, dtype=float)
        return np.mod(out - self.offset, self.length) if self.wrap else out


def timing_profile(timing: str, length: float, fps: float, f0: float, f1: float, cyclic: bool, *,
                   offset: float = 0.0, loop: bool = False, duration: float = 0.0, speed: float = 0.0,
                   ease_in: float = 0.0, ease_out: float = 0.0):
    """(speed profile over frames, wrap, notes) for the timing options.

    timing : "RANGE" (the whole path over f0..f1), "DURATION" (``duration`` seconds) or
        "SPEED" (``speed`` units per second); ``fps`` converts seconds to frames.
    loop : on a cyclic path, go round until the end of the range (at the cruise speed).
    """
    if loop and not cyclic:
        raise ValueError("Loop needs a cyclic path: make the spline cyclic (Alt+C) or turn Loop off")
    if offset >= length and not loop:
        raise ValueError(f"the start offset {offset:g} is not shorter than the path ({length:.6g}); use a smaller "
                         "offset")
    span = float(f1 - f0)
    eases = 0.5 * (ease_in + ease_out)
    travel = length if loop else length - offset  # a loop goes a whole lap from the offset
    if timing == "RANGE":
        frames_total = span
    elif timing == "DURATION":
        if not duration > 0:
            raise ValueError("the duration must be more than 0 seconds")
        frames_total = float(duration) * fps
    else:
        if not speed > 0:
            raise ValueError("the speed must be more than 0")
        frames_total = travel / (float(speed) / fps) + eases
    if loop and timing != "RANGE" and frames_total < span:
        if frames_total <= eases + 1e-9:
            lap = (f"the Duration ({duration:g} s, {frames_total:.6g} frames)" if timing == "DURATION"
                   else f"one lap at this Speed ({frames_total:.6g} frames)")
            raise ValueError(f"with Loop, {lap} must last longer than half of ease in + ease out ({eases:g} "
                             "frames): lengthen the Duration (or lower the Speed), or shorten the eases")
        # keep the cruise speed and go round until the end of the range
        cruise = travel / (frames_total - eases)
        frames_total = span
        travel = cruise * (span - eases)
    if ease_in + ease_out > frames_total + 1e-9:
        raise ValueError(f"ease in ({ease_in:g}) and ease out ({ease_out:g}) together last longer than the motion "
                         f"({frames_total:.6g} frames); shorten them")
    try:
        if ease_in > 0 or ease_out > 0:
            profile = EaseInOut(travel, frames_total, ease_in, ease_out, start=f0)
        else:
            profile = ConstantSpeed(duration=frames_total, length=travel, start=f0)
    except ValueError as err:
        raise ValueError(f"timing: {err}") from None
    notes = []
    if frames_total < span - 1e-9:
        notes.append(f"reaches the end at frame {f0 + frames_total:.6g} and holds there")
    return profile, loop, notes
