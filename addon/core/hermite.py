"""Interpolating cubics from tangents: Hermite, Catmull-Rom, Kochanek-Bartels.

Each becomes cubic Bezier segments exactly: over a segment of length h in t, the
handles sit at P_i + h m_i / 3 and P_{i+1} - h m_{i+1} / 3.
"""

from __future__ import annotations

import numpy as np

from .piecewise import PiecewiseBezier
from .validation import as_increasing, as_points

END_CONDITIONS = ("natural", "duplicate")


def hermite_control_points(pts: np.ndarray, m_out: np.ndarray, m_in: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Cubic Bezier control points (m, 4, d) of Hermite segments.

    Segment i goes from pts[i] (outgoing tangent m_out[i]) to pts[i+1] (incoming
    tangent m_in[i+1]) over [times[i], times[i+1]]; tangents are dC/dt. For a
    cyclic curve pass pts, m_in and times with the first key repeated at the end.
    """
    h = np.diff(times)[:, None]
    return np.stack([pts[:-1], pts[:-1] + h * m_out[:-1] / 3, pts[1:] - h * m_in[1:] / 3, pts[1:]], axis=1)


def _natural_end(p0: np.ndarray, p1: np.ndarray, h: float, m_other: np.ndarray) -> np.ndarray:
    """Tangent at one end that makes the second derivative there zero."""
    return 1.5 * (p1 - p0) / h - 0.5 * m_other


class Hermite(PiecewiseBezier):
    """Cubic Hermite through points (n, d) with tangents (n, d) (dC/dt) at times.

    times default to 0, 1, ..., n-1 and must be strictly increasing.
    """

    def __init__(self, points, tangents, times=None):
        pts, scalar = as_points(points, "points", min_count=2)
        tan, _ = as_points(tangents, "tangents")
        if tan.shape != pts.shape:
            raise ValueError(f"tangents {tan.shape} must have the shape of points {pts.shape}")
        n = pts.shape[0]
        t = np.arange(n, dtype=float) if times is None else as_increasing(times, "times", n)
        super().__init__(t, hermite_control_points(pts, tan, tan, t), scalar=scalar)


def _tcb_tangents(pts, times, tension, continuity, bias, cyclic):
    """Incoming and outgoing Kochanek-Bartels tangents at the interior (or all) keys."""
    if cyclic:
        prev, nxt = np.roll(pts, 1, 0), np.roll(pts, -1, 0)
        period = times[-1] - times[0]
        tk = times[:-1]
        dt_prev = np.diff(np.concatenate([[tk[-1] - period], tk]))
        dt_next = np.diff(np.concatenate([tk, [tk[0] + period]]))
        x = pts
    else:
        prev, x, nxt = pts[:-2], pts[1:-1], pts[2:]
        dt_prev, dt_next = np.diff(times)[:-1], np.diff(times)[1:]
    v_prev = (x - prev) / dt_prev[:, None]
    v_next = (nxt - x) / dt_next[:, None]
    T, C, B = (c[:, None] for c in (tension, continuity, bias))
    a = (1 - T) * (1 + C) * (1 + B)
    b = (1 - T) * (1 - C) * (1 - B)
    c = (1 - T) * (1 - C) * (1 + B)
    d = (1 - T) * (1 + C) * (1 - B)
    s = (dt_prev + dt_next)[:, None]
    dp, dn = dt_prev[:, None], dt_next[:, None]
    incoming = (c * dn * v_prev + d * dp * v_next) / s
    outgoing = (a * dn * v_prev + b * dp * v_next) / s
    return incoming, outgoing


def _tcb_curve(pts, times, tension, continuity, bias, cyclic, ends):
    """Bezier control points for Kochanek-Bartels (Catmull-Rom when all are zero)."""
    n = pts.shape[0]
    if ends not in END_CONDITIONS:
        raise ValueError(f"ends must be one of {END_CONDITIONS}, got {ends!r}")
    if cyclic:
        m_in, m_out = _tcb_tangents(pts, times, tension, continuity, bias, True)
        loop = np.concatenate([pts, pts[:1]])
        return hermite_control_points(loop, np.concatenate([m_out, m_out[:1]]), np.concatenate([m_in, m_in[:1]]), times)
    if n == 2:
        v = (pts[1] - pts[0]) / (times[1] - times[0])
        tan = np.stack([v, v])
        return hermite_control_points(pts, tan, tan, times)
    m_in, m_out = _tcb_tangents(pts, times, tension, continuity, bias, False)
    h = np.diff(times)
    if ends == "natural":
        start = _natural_end(pts[0], pts[1], h[0], m_in[0])
        end = -_natural_end(pts[-1], pts[-2], h[-1], -m_out[-1])
    else:  # duplicate: a phantom key on each end at the end point, one interval away
        start = 0.5 * (pts[1] - pts[0]) / h[0]
        end = 0.5 * (pts[-1] - pts[-2]) / h[-1]
    m_out = np.concatenate([start[None], m_out, end[None]])
    m_in = np.concatenate([start[None], m_in, end[None]])
    return hermite_control_points(pts, m_out, m_in, times)


def _per_key(value, name: str, n_keys: int, n_inner: int) -> np.ndarray:
    """A tension/continuity/bias value for each inner key: a number, n_keys or n_inner values
    (on an open curve the end keys' values of n_keys have no effect: the ends are natural)."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: give numbers, got {value!r}") from None
    if not np.isfinite(v).all():
        raise ValueError(f"{name}: must be finite numbers (found NaN or infinity)")
    if v.ndim == 0:
        return np.full(n_inner, float(v))
    if v.shape == (n_keys,):
        return v if n_inner == n_keys else v[1:-1]
    if v.shape == (n_inner,):
        return v
    raise ValueError(f"{name}: give one number, or one per key ({n_keys}), got shape {v.shape}")


def chord_times(pts: np.ndarray, alpha: float, cyclic: bool) -> np.ndarray:
    """Knot times 0, |d_0|^alpha, ... of the alpha parameterization (n or n+1 values)."""
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must lie in [0, 1] (0 uniform, 0.5 centripetal, 1 chordal), got {alpha}")
    loop = np.concatenate([pts, pts[:1]]) if cyclic else pts
    dist = np.linalg.norm(np.diff(loop, axis=0), axis=1)
    if alpha > 0 and (dist == 0).any():
        i = int(np.argmax(dist == 0))
        raise ValueError(
            f"points {i} and {(i + 1) % len(pts)} coincide; with alpha > 0 the knot spacing would be zero: "
            "remove the repeated point or use alpha=0"
        )
    times = np.concatenate([[0.0], np.cumsum(dist**alpha)])
    gaps = np.diff(times)
    if (gaps <= 1e-12 * times[-1]).any():
        i = int(np.argmin(gaps))
        raise ValueError(
            f"points {i} and {(i + 1) % len(pts)} are {dist[i]:.3g} apart: too close to tell apart with "
            f"alpha = {alpha} (they coincide to 1e-12 of the curve's knot span); remove one or use alpha=0"
        )
    return times


class CatmullRom(PiecewiseBezier):
    """Catmull-Rom spline through points (n, d), alpha in [0, 1] or keys at given times.

    alpha 0 is uniform, 0.5 centripetal, 1 chordal (default 0.5): key i sits at t_i with
    t_{i+1} - t_i = |P_{i+1} - P_i|^alpha, t_0 = 0 (the Barry-Goldman form, written
    as Bezier handles). ``times`` instead puts key i at times[i] (frames, say; n
    strictly increasing values, n+1 for a cyclic curve, the last closing the loop):
    the Barry-Goldman pyramid with those knots, so the curve passes through point i
    at times[i]. alpha is a rule for making knots from the points, so giving both
    ``alpha`` and ``times`` is refused. Open curves interpolate all points; ``ends`` sets the end
    tangents: "natural" (second derivative zero, as the ``splines`` package) or
    "duplicate" (a phantom key repeating the end point, as Blender's Curves).
    Cyclic curves close through the first point, domain [0, t_n].

    >>> import numpy as np
    >>> curve = CatmullRom([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    >>> curve(curve.breakpoints).round(12).tolist()  # through every point
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    >>> curve(np.zeros((2, 5))).shape
    (2, 5, 3)
    >>> keyed = CatmullRom([0.0, 2.0, 3.0, 7.0], times=[1, 10, 12, 30])  # keys at frames
    >>> keyed([1, 10, 12, 30]).round(12).tolist()
    [0.0, 2.0, 3.0, 7.0]
    >>> keyed.domain
    (1.0, 30.0)
    """

    def __init__(self, points, alpha: float | None = None, cyclic: bool = False, ends: str = "natural", times=None):
        pts, scalar = as_points(points, "points", min_count=3 if cyclic else 2)
        if times is None:
            times = chord_times(pts, 0.5 if alpha is None else float(alpha), cyclic)
        elif alpha is not None:
            raise ValueError(
                "give either alpha (knots made from the point distances) or times (knots given), not both"
            )
        else:
            n_t = pts.shape[0] + 1 if cyclic else pts.shape[0]
            times = as_increasing(times, "times", n_t)
        zeros = np.zeros(pts.shape[0] if cyclic else pts.shape[0] - 2)
        self.times = times
        super().__init__(times, _tcb_curve(pts, times, zeros, zeros, zeros, cyclic, ends), cyclic=cyclic, scalar=scalar)


class KochanekBartels(PiecewiseBezier):
    """Kochanek-Bartels (TCB) spline through points (n, d), key i at times[i].

    tension, continuity, bias : one number for all keys, or one per key (n values;
    the end keys' values are unused on open curves). All zero is Catmull-Rom
    (``CatmullRom(points, times=times)``). ``times`` : n strictly increasing key
    times (frames, say; n+1 for a cyclic curve, the last closing the loop); default
    0, 1, ..., n-1 (cyclic: 0..n). Open ends are "natural" (second derivative zero).

    >>> tcb = KochanekBartels([0.0, 2.0, 3.0, 7.0], tension=0.5, times=[1, 10, 12, 30])
    >>> tcb([1, 10, 12, 30]).round(12).tolist()  # through each key at its time
    [0.0, 2.0, 3.0, 7.0]
    >>> bool(abs(KochanekBartels([0.0, 2.0, 3.0], times=[0, 1, 3])(2.0)
    ...          - CatmullRom([0.0, 2.0, 3.0], times=[0, 1, 3])(2.0)) < 1e-15)
    True
    """

    def __init__(self, points, tension=0.0, continuity=0.0, bias=0.0, cyclic: bool = False, times=None):
        pts, scalar = as_points(points, "points", min_count=3 if cyclic else 2)
        n = pts.shape[0]
        n_t = n + 1 if cyclic else n
        t = np.arange(n_t, dtype=float) if times is None else as_increasing(times, "times", n_t)
        inner = n if cyclic else max(n - 2, 0)
        named = ((tension, "tension"), (continuity, "continuity"), (bias, "bias"))
        tcb = [_per_key(v, name, n, inner) for v, name in named]
        super().__init__(t, _tcb_curve(pts, t, *tcb, cyclic, "natural"), cyclic=cyclic, scalar=scalar)
