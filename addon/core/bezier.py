"""Bezier curves as Blender stores them, single Bezier segments, and polylines."""

from __future__ import annotations

import numpy as np

from .piecewise import PiecewiseBezier
from .validation import as_points


class Bezier(PiecewiseBezier):
    """Composite cubic Bezier from points and handles, as Blender stores a spline.

    points, handles_left, handles_right : (n, d) arrays (or (n,) for a scalar).
    Segment i runs from points[i] through handles_right[i] and handles_left[i+1]
    to points[i+1] over t in [i, i+1]; ``cyclic`` adds the closing segment n-1 -> 0,
    so the domain is [0, n-1] open or [0, n] cyclic.
    """

    def __init__(self, points, handles_left, handles_right, cyclic: bool = False):
        # the inputs are only read (copied once, into the control points), and checked once
        pts, scalar = as_points(points, "points", min_count=1 if cyclic else 2, copy=False)
        left, _ = as_points(handles_left, "handles_left", copy=False)
        right, _ = as_points(handles_right, "handles_right", copy=False)
        if left.shape != pts.shape or right.shape != pts.shape:
            raise ValueError(
                f"points {pts.shape}, handles_left {left.shape} and handles_right {right.shape} "
                "must have the same shape"
            )
        n, d = pts.shape
        m = n if cyclic else n - 1
        ctrl = np.empty((m, 4, d))
        ctrl[:, 0] = pts[:m]
        ctrl[:, 1] = right[:m]
        ctrl[: n - 1, 2] = left[1:]
        ctrl[: n - 1, 3] = pts[1:]
        if cyclic:  # the closing segment n-1 -> 0
            ctrl[n - 1, 2] = left[0]
            ctrl[n - 1, 3] = pts[0]
        # breakpoints 0, 1, ..., m: valid by construction (no check, no copy)
        self._setup(np.arange(m + 1, dtype=float), ctrl, None, cyclic, scalar, "raise", spans=np.ones(m))

    @classmethod
    def from_control_points(cls, control_points) -> PiecewiseBezier:
        """One Bezier segment of degree n from n+1 control points, over t in [0, 1]."""
        ctrl, scalar = as_points(control_points, "control_points", min_count=2)
        return PiecewiseBezier([0.0, 1.0], ctrl[None], scalar=scalar)


class Polyline(PiecewiseBezier):
    """Straight segments through points (n, d), segment i over t in [i, i+1].

    ``cyclic`` adds the closing segment back to the first point.

    >>> line = Polyline([[0.0, 0.0], [3.0, 4.0]])
    >>> line(0.5).tolist(), line.length()
    ([1.5, 2.0], 5.0)
    >>> Polyline([0.0, 2.0, 1.0])(1.5).item()  # 1-D input: a scalar channel, shape t.shape
    1.5
    """

    def __init__(self, points, cyclic: bool = False):
        pts, scalar = as_points(points, "points", min_count=2)
        nxt = np.roll(pts, -1, axis=0)
        m = pts.shape[0] if cyclic else pts.shape[0] - 1
        ctrl = np.stack([pts[:m], nxt[:m]], axis=1)
        super().__init__(np.arange(m + 1, dtype=float), ctrl, cyclic=cyclic, scalar=scalar)
