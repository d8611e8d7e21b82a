"""The nearest point of a curve to given points."""

from __future__ import annotations

import numpy as np

from .validation import check_finite


def _as_query(curve, points) -> tuple[np.ndarray, tuple[int, ...]]:
    """Query points as rows (n, d) of the curve's dimension, and the output shape."""
    scalar = bool(getattr(curve, "scalar", False))
    d = int(curve.dim) if hasattr(curve, "dim") else int(np.shape(curve(curve.domain[0]))[-1])
    try:
        arr = np.array(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"points: expected numbers, got {type(points).__name__} ({exc})") from None
    if scalar:  # a scalar channel: every number is a point
        shape = arr.shape
        arr = arr.reshape(-1, 1)
    else:
        if arr.ndim == 0 or arr.shape[-1] != d:
            raise ValueError(
                f"points: the curve has {d} coordinates, so expected one point ({d},) or points (..., {d}); "
                f"got shape {arr.shape}"
            )
        shape = arr.shape[:-1]
        arr = arr.reshape(-1, d)
    check_finite(arr, "points")
    return arr, shape


def nearest_parameters(curve, points, samples: int = 20001, chunk: int = 32) -> np.ndarray | float:
    """Curve parameters of the points of ``curve`` nearest to ``points``.

    ``points`` is one point (d,) (a float comes back) or points (..., d) (parameters of
    shape (...)); for a scalar channel every number is a point (parameters of its shape).
    The nearest of ``samples`` points spaced evenly in the parameter (compared ``chunk``
    points at a time to bound memory), refined by Newton steps on (C(t) - p) . C'(t) = 0,
    each held within two sample spacings. A point near two equally close stretches of the
    curve may land on either.

    >>> from addon.core import Polyline
    >>> float(nearest_parameters(Polyline([[0.0, 0.0], [10.0, 0.0]]), [2.5, 3.0]))
    0.25
    """
    pts, shape = _as_query(curve, points)
    if pts.shape[0] == 0:
        return np.zeros(shape)
    a, b = curve.domain
    grid = np.linspace(a, b, int(samples))
    evaluate = getattr(curve, "evaluate", curve)  # rows (..., d) even for a scalar channel
    derivative = getattr(curve, "evaluate_derivative", curve.derivative)
    on_curve = evaluate(grid)
    idx = np.concatenate([np.argmin(((block[:, None, :] - on_curve[None]) ** 2).sum(-1), axis=1)
                          for block in np.array_split(pts, max(1, len(pts) // chunk))])
    t = grid[idx]
    h = 2 * (grid[1] - grid[0])
    for _ in range(30):
        d = evaluate(t) - pts
        d1, d2 = derivative(t, 1), derivative(t, 2)
        denom = (d1 * d1).sum(-1) + (d * d2).sum(-1)
        step = np.clip((d * d1).sum(-1) / np.where(denom > 0, denom, np.inf), -h, h)
        t = np.clip(t - step, a, b)
        if np.abs(step).max() < 1e-14 * max(1.0, abs(a), abs(b)):
            break
    return float(t[0]) if shape == () else t.reshape(shape)
