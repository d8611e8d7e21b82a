"""Frames along a path: rotation-minimizing frames, object axes, tilt and banking.

A frame is a rotation whose columns are (T, N, B): the unit tangent, a normal and
B = T x N. Rotation-minimizing frames (RMF) are built by the double reflection method
(Wang, Juttler, Zheng and Liu, "Computation of rotation minimizing frames", ACM TOG
27(1), 2008): each step is two reflections, a rotation that depends only on the two
samples, so the whole sequence is a running product of quaternions (a vectorized
prefix scan, no loop over samples). Its global error is O(h^4).

``PathFrames`` precomputes the RMF on a fine grid over the whole path once and then
evaluates at any parameters by one exact double-reflection step from the grid node
before each parameter: the frame is a function of the path parameter alone (the same
t gives the same frame whatever else is evaluated with it) and continuous in t.

``path_orientation`` turns frames into object orientations as Follow Path / Track To
do: the object's ``forward`` axis along the tangent, its ``up`` axis as close as
possible to the frame normal (which starts at world up and is carried along the path
without twisting, or is world up itself with ``up_mode="world"``), then rolled about
the tangent by the curve's tilt and by banking into turns.
"""

from __future__ import annotations

from math import radians

import numpy as np

from .quaternion import from_matrix, multiply, rotate, to_matrix
from .validation import as_parameters, check_finite

__all__ = [
    "AXES",
    "PathFrames",
    "PathOrientation",
    "axis_vector",
    "double_reflection",
    "local_axes",
    "path_orientation",
    "rotation_minimizing_frames",
]

AXES = ("X", "Y", "Z", "-X", "-Y", "-Z")
UP_MODES = ("minimal", "world")
GRAVITY = 9.80665  # standard gravity, m/s^2
BANK_KNEE = 0.8  # the bank follows the physical roll exactly up to this fraction of bank_max


def gravity(unit_scale: float = 1.0) -> float:
    """Standard gravity in scene units per second squared, for a scene whose unit is
    ``unit_scale`` metres (Blender's Unit Scale, ``scene.unit_settings.scale_length``)."""
    if not (np.isfinite(unit_scale) and unit_scale > 0):
        raise ValueError(f"the unit scale must be a positive number of metres, got {unit_scale}")
    return GRAVITY / float(unit_scale)


def soft_limit(angle, limit: float, knee: float = BANK_KNEE) -> np.ndarray:
    """``angle`` (radians) itself up to ``knee * limit`` in size, then bending smoothly
    (C2, tanh) toward ``limit``, never reaching it: the bank's saturation."""
    a = np.asarray(angle, dtype=float)
    if limit <= 0:
        return np.zeros_like(a)
    k = knee * limit
    room = limit - k
    big = np.abs(a) > k
    out = a.copy()
    out[big] = np.sign(a[big]) * (k + room * np.tanh((np.abs(a[big]) - k) / room))
    return out


def axis_vector(name: str) -> np.ndarray:
    """Unit vector (3,) of a Blender axis name: 'X', 'Y', 'Z', '-X', '-Y' or '-Z'."""
    if name not in AXES:
        raise ValueError(f"axis must be one of {AXES}, got {name!r}")
    v = np.zeros(3)
    v["XYZ".index(name[-1])] = -1.0 if name.startswith("-") else 1.0
    return v


def local_axes(forward: str = "Y", up: str = "Z") -> np.ndarray:
    """Rotation (3, 3) taking the object's forward axis to e_x (the frame's tangent slot)
    and its up axis to e_y (the normal slot): rows forward, up, forward x up."""
    f, u = axis_vector(forward), axis_vector(up)
    if abs(np.dot(f, u)) > 0.5:
        raise ValueError(f"the forward axis ({forward}) and the up axis ({up}) must be different axes")
    return np.stack([f, u, np.cross(f, u)])


_LOCAL_Q: dict[tuple[str, str], np.ndarray] = {}


def _local_quaternion(forward: str, up: str) -> np.ndarray:
    """``from_matrix(local_axes(forward, up))`` (4,), made once per axis pair (read-only)."""
    key = (forward, up)
    if key not in _LOCAL_Q:
        q = from_matrix(local_axes(forward, up))
        q.setflags(write=False)
        _LOCAL_Q[key] = q
    return _LOCAL_Q[key]


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.linalg.norm(v, axis=-1)
    return v / np.where(n > 0, n, 1.0)[..., None], n


def _pure(v: np.ndarray) -> np.ndarray:
    return np.concatenate([np.zeros(v.shape[:-1] + (1,)), v], axis=-1)


def _minimal_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Quaternions of the smallest rotations taking unit vectors a to b (..., 3)."""
    q = np.concatenate([1.0 + np.sum(a * b, axis=-1, keepdims=True), np.cross(a, b)], axis=-1)
    n = np.linalg.norm(q, axis=-1)
    # opposite vectors: a half turn about any axis perpendicular to a
    perp = np.cross(a, np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    half = _pure(_unit(perp)[0])
    q = np.where((n < 1e-12)[..., None], half, q / np.where(n > 0, n, 1.0)[..., None])
    return q


def _qmul_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a b of quaternions stored as rows (4, n) (or a (4, 1) constant)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def _reflection_rows(x0: np.ndarray, t0: np.ndarray, x1: np.ndarray, t1: np.ndarray,
                     tiny2: float) -> tuple[np.ndarray, np.ndarray]:
    """``reflection_steps`` on rows (3, n) (contiguous per coordinate), as quaternion rows
    (4, n), and |x1 - x0|. ``tiny2``: squared chord at or below which the step is the
    minimal rotation t0 -> t1 (a sample at a grid node).

    With v1 = x1 - x0 and v2 = t1 - t_L (t_L: t0 reflected in the plane normal to v1),
    the two reflections' product is (-v2.v1, v2 x v1) / (|v1| |v2|): normalized once.
    """
    # each sum and product as written, in that order, into a few preallocated rows (out=)
    tmp = np.empty(x0.shape[-1])

    def dot(a, b, out):  # a[0] b[0] + a[1] b[1] + a[2] b[2]
        np.multiply(a[0], b[0], out=out)
        for j in (1, 2):
            np.multiply(a[j], b[j], out=tmp)
            out += tmp
        return out

    v1 = np.subtract(x1, x0)
    c1 = dot(v1, v1, np.empty_like(tmp))
    ok = c1 > tiny2
    k = dot(v1, t0, np.empty_like(tmp))
    k *= 2.0
    k /= np.where(ok, c1, 1.0)
    v2 = np.subtract(t1, t0)
    v2 += k * v1
    q = np.empty((4, tmp.size))
    dot(v2, v1, q[0])
    np.negative(q[0], out=q[0])
    for row, (a, b) in enumerate(((1, 2), (2, 0), (0, 1)), start=1):  # v2 x v1
        np.multiply(v2[a], v1[b], out=q[row])
        np.multiply(v2[b], v1[a], out=tmp)
        q[row] -= tmp
    c2 = dot(v2, v2, k)  # k is no longer needed
    ok &= c2 > 1e-24
    norm = dot(q, q, c2)  # q0^2 + q1^2 + q2^2, then + q3^2
    np.multiply(q[3], q[3], out=tmp)
    norm += tmp
    np.sqrt(norm, out=norm)
    q /= np.where(ok, norm, 1.0)
    if not ok.all():
        bad = np.flatnonzero(~ok)
        q[:, bad] = _minimal_rotation(t0[:, bad].T, t1[:, bad].T).T
    return q, np.sqrt(c1)


def reflection_steps(x0: np.ndarray, t0: np.ndarray, x1: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) of the double-reflection rotations taking the frame at
    (x0, t0) to the one at (x1, t1) (points and unit tangents (..., 3))."""
    v1 = x1 - x0
    a, c1 = _unit(v1)
    t_l = t0 - 2.0 * np.sum(a * t0, axis=-1, keepdims=True) * a
    b, c2 = _unit(t1 - t_l)
    rho = multiply(_pure(b), _pure(a))
    scale = np.maximum(np.linalg.norm(x0, axis=-1), np.linalg.norm(x1, axis=-1))
    bad = (c1 <= 1e-13 * np.maximum(scale, 1e-300)) | (c2 <= 1e-12)
    if bad.any():
        rho = np.where(bad[..., None], _minimal_rotation(t0, t1), rho)
    return rho


def _initial_normal(t0: np.ndarray, up) -> np.ndarray:
    """World up made perpendicular to the first tangent (another axis if they are parallel)."""
    for cand in (np.asarray(up, dtype=float), np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])):
        n = cand - np.dot(cand, t0) * t0
        if np.linalg.norm(n) > 1e-6 * max(np.linalg.norm(cand), 1e-300):
            return n / np.linalg.norm(n)
    raise ValueError("up: a non-zero vector is needed")


def _frame_quaternion(t: np.ndarray, n: np.ndarray) -> np.ndarray:
    return from_matrix(np.stack([t, n, np.cross(t, n)], axis=-1))


def double_reflection(points, tangents, normal=None, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Rotation-minimizing frames (n, 3, 3) (columns T, N, B) at samples of a curve.

    points (n, 3) and tangents (n, 3) (normalized here) along the curve, in order; the
    first normal is ``normal`` (made perpendicular to the first tangent) or world ``up``
    projected. Vectorized: the step rotations are chained by a prefix scan.
    """
    return to_matrix(rotation_minimizing_frames(points, tangents, normal, up))


def rotation_minimizing_frames(points, tangents, normal=None, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """As ``double_reflection``, as unit quaternions (n, 4) (hemisphere-continuous)."""
    x = np.array(points, dtype=float)
    t = np.array(tangents, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3 or t.shape != x.shape or x.shape[0] < 1:
        raise ValueError(f"points and tangents: expected two arrays (n, 3), got {x.shape} and {t.shape}")
    check_finite(x, "points")
    check_finite(t, "tangents")
    t, tn = _unit(t)
    if (tn == 0).any():
        raise ValueError(f"tangents: zero tangent at sample {int(np.argmax(tn == 0))}; give a direction there")
    n0 = _initial_normal(t[0], up if normal is None else normal)
    f0 = _frame_quaternion(t[0], n0)
    return np.ascontiguousarray(_frame_rows(x, t, f0).T)


def _frame_rows(x: np.ndarray, t: np.ndarray, f0: np.ndarray) -> np.ndarray:
    """``rotation_minimizing_frames`` of points x and unit tangents t (n, 3) from the first
    frame f0 (4,), as rows (4, n): ``make_continuous(cumulative_product(...))`` in the row
    layout (the same products, norms and sums in the same order: the same bits)."""
    xr, tr = np.ascontiguousarray(x.T), np.ascontiguousarray(t.T)
    tiny2 = (1e-13 * max(float(np.sqrt(np.einsum("ij,ij->i", x, x)).max()), 1e-300)) ** 2
    q = np.empty((4, x.shape[0]))
    q[:, 0] = f0
    q[:, 1:] = _reflection_rows(xr[:, :-1], tr[:, :-1], xr[:, 1:], tr[:, 1:], tiny2)[0]
    n, shift = q.shape[1], 1
    while shift < n:  # the prefix scan of quaternion.cumulative_product, renormalized each pass
        q[:, shift:] = _qmul_rows(q[:, shift:], q[:, :-shift])
        q /= np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        shift *= 2
    # quaternion.make_continuous: the sign nearest the previous one
    flips = np.empty(n, dtype=bool)
    flips[0] = False
    np.less(q[0, 1:] * q[0, :-1] + q[1, 1:] * q[1, :-1] + q[2, 1:] * q[2, :-1] + q[3, 1:] * q[3, :-1], 0,
            out=flips[1:])
    q *= 1.0 - 2.0 * (np.cumsum(flips) & 1)
    return q


def _tilt_values(tilt, t: np.ndarray) -> np.ndarray:
    """Tilt (radians) at parameters t from None, a number, an array like t, or a callable."""
    if tilt is None:
        return np.zeros(t.shape)
    if callable(tilt):
        v = np.asarray(tilt(t), dtype=float)
        if v.shape == t.shape + (1,):
            v = v[..., 0]
    else:
        v = np.broadcast_to(np.asarray(tilt, dtype=float), t.shape)
    if v.shape != t.shape:
        raise ValueError(f"tilt: expected values of shape {t.shape}, got {v.shape}")
    check_finite(v, "tilt")
    return v


class PathFrames:
    """Rotation-minimizing frames along a curve, as a function of its parameter.

    curve : a ``PiecewiseBezier`` (or anything with ``__call__``, ``derivative``,
        ``domain``, ``breakpoints``, ``cyclic``) in 3-D.
    up : world up; the first normal is ``up`` made perpendicular to the first tangent
        (``normal`` gives it directly).
    samples : grid steps per segment (between breakpoints); the RMF error is O(h^4).
    close : for a cyclic curve, spread the RMF's twist mismatch over one loop (by arc
        length) so the frame closes; default True for cyclic curves.

    ``frames(t)`` -> (..., 3, 3) columns (T, N, B); ``quaternions(t)`` -> (..., 4).
    """

    def __init__(self, curve, up=(0.0, 0.0, 1.0), normal=None, samples: int = 64, close: bool | None = None):
        if int(samples) != samples or samples < 1:
            raise ValueError(f"samples must be a positive integer, got {samples}")
        self.curve = curve
        a, b = curve.domain
        breaks = np.asarray(curve.breakpoints, dtype=float)
        u = np.linspace(0.0, 1.0, int(samples) + 1)[:-1]
        grid = (breaks[:-1, None] + np.diff(breaks)[:, None] * u).ravel()
        self.grid = np.concatenate([grid, [b]])
        self.cyclic = bool(getattr(curve, "cyclic", False))
        x = self._points(self.grid)
        if x.shape[-1] != 3:
            raise ValueError(f"frames need a 3-D path, got points of dimension {x.shape[-1]}")
        self._x = x
        scale = np.abs(self._points(np.asarray(curve.domain, dtype=float))).max()
        self._tangent_floor = 1e-12 * (scale + 1e-300)  # |C'| at or below: a zero derivative
        self._t = self.tangents(self.grid)
        # rows (3, G) and (4, G) of the grid for the evaluation's gathers; a chord to a grid
        # node at or below 1e-13 of the path's size is a sample at that node
        self._x_rows, self._t_rows = np.ascontiguousarray(x.T), np.ascontiguousarray(self._t.T)
        self._tiny2 = (1e-13 * max(float(np.sqrt(np.sum(x * x, axis=-1)).max()), 1e-300)) ** 2
        up = np.asarray(up, dtype=float)
        if up.shape != (3,) or not np.isfinite(up).all() or not np.linalg.norm(up) > 0:
            raise ValueError(f"up: expected a non-zero vector (3,), got {up}")
        self.up = up / np.linalg.norm(up)
        self._q = rotation_minimizing_frames(x, self._t, normal, self.up)
        self._q_rows = np.ascontiguousarray(self._q.T)
        chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=-1))])
        self._s = chord  # approximate arc length at the grid (for closing and smoothing)
        self.twist_correction = 0.0
        if close is None:
            close = self.cyclic
        if close:
            end = to_matrix(self._q[-1])
            start = to_matrix(self._q[0])
            if np.dot(end[:, 0], start[:, 0]) > 1 - 1e-9:  # the loop closes smoothly
                n_end, n0, t0 = end[:, 1], start[:, 1], start[:, 0]
                self.twist_correction = float(np.arctan2(np.dot(np.cross(n_end, n0), t0), np.dot(n_end, n0)))

    def __repr__(self) -> str:
        return (
            f"<PathFrames: {self.grid.size} grid samples, up {self.up.round(6).tolist()}"
            f"{', cyclic' if self.cyclic else ''}, twist correction {self.twist_correction:.6g} rad, "
            f"of {self.curve!r}>"
        )

    def _points(self, t: np.ndarray) -> np.ndarray:
        return np.asarray(self.curve(t), dtype=float)

    def _points_and_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """curve(t) and curve.derivative(t) (n, 3); for a polynomial ``PiecewiseBezier`` in
        one pass (one segment lookup, Horner for the point carrying the derivative along)."""
        from .piecewise import PiecewiseBezier

        c = self.curve
        if isinstance(c, PiecewiseBezier) and type(c).__call__ is PiecewiseBezier.__call__ \
                and type(c).derivative is PiecewiseBezier.derivative:
            return c.point_and_derivative(t)
        return self._points(t), np.asarray(c.derivative(t), dtype=float)

    def tangents(self, t, derivative: np.ndarray | None = None) -> np.ndarray:
        """Unit tangents (..., 3); where the derivative vanishes, the chord direction across t
        (``derivative``: curve.derivative(t) when already known)."""
        t = as_parameters(t)
        d = np.asarray(self.curve.derivative(t) if derivative is None else derivative, dtype=float)
        n = np.sqrt(np.einsum("...i,...i->...", d, d))
        a, b = self.curve.domain
        small = n <= self._tangent_floor
        if small.any():
            eps = 1e-6 * (b - a)
            lo = np.clip(t - eps, a, b) if not self.cyclic else t - eps
            hi = np.clip(t + eps, a, b) if not self.cyclic else t + eps
            chord = self._points(hi) - self._points(lo)
            d = np.where(small[..., None], chord, d)
            n = np.linalg.norm(d, axis=-1)
        if (n == 0).any():
            raise ValueError("the path has no direction at some parameters (a zero-length path?)")
        return d / n[..., None]

    def _wrap(self, t: np.ndarray) -> np.ndarray:
        a, b = self.curve.domain
        if self.cyclic:
            return a + np.mod(t - a, b - a)
        slack = 1e-12 * max(b - a, abs(a), abs(b))
        if t.size and (t.min() < a - slack or t.max() > b + slack):
            raise ValueError(f"t must lie in the path's domain [{a}, {b}]; got values in [{t.min()}, {t.max()}]")
        return np.clip(t, a, b)

    def quaternions(self, t) -> np.ndarray:
        """Frame rotations (..., 4) (e_x -> T, e_y -> N, e_z -> B) at path parameters t."""
        t = as_parameters(t)
        return np.ascontiguousarray(self._quaternion_rows(t.ravel()).T).reshape(t.shape + (4,))

    def _quaternion_rows(self, t: np.ndarray) -> np.ndarray:
        """``quaternions`` at parameters t (n,), as rows (4, n): one exact double-reflection
        step from the grid node at or before each t."""
        t = self._wrap(t)
        i = np.clip(np.searchsorted(self.grid, t, side="right") - 1, 0, self.grid.size - 2)
        x, d = self._points_and_derivatives(t)
        tan = self.tangents(t, d)
        x0, t0 = np.take(self._x_rows, i, axis=1), np.take(self._t_rows, i, axis=1)
        rho, chord = _reflection_rows(x0, t0, x.T, tan.T, self._tiny2)
        q = _qmul_rows(rho, np.take(self._q_rows, i, axis=1))
        if self.twist_correction:
            frac = np.clip((self._s[i] + chord) / self._s[-1], 0.0, 1.0)
            half = 0.5 * self.twist_correction * frac
            c, s = np.cos(half), np.sin(half)  # q times the roll (c, s, 0, 0) about e_x
            q = np.array([c * q[0] - s * q[1], c * q[1] + s * q[0], c * q[2] + s * q[3], c * q[3] - s * q[2]])
        return q

    def frames(self, t) -> np.ndarray:
        """Frames (..., 3, 3), columns (T, N, B), at path parameters t."""
        return to_matrix(self.quaternions(t))

    __call__ = frames

    def arc_position(self, t) -> np.ndarray:
        """Approximate arc length from the start (grid chords plus the last chord) at t."""
        t = self._wrap(as_parameters(t))
        i = np.clip(np.searchsorted(self.grid, t, side="right") - 1, 0, self.grid.size - 2)
        return self._s[i] + np.linalg.norm(self._points(t) - self._x[i], axis=-1)


def _gaussian_smooth(values: np.ndarray, s: np.ndarray, sigma: float, cyclic: bool) -> np.ndarray:
    """Gaussian smoothing (width ``sigma`` in s units) of values sampled at increasing s."""
    if sigma <= 0 or values.size < 3:
        return values
    total = s[-1] - s[0]
    n = max(int(np.ceil(8 * total / sigma)), 256)
    n = min(n, 1 << 16)
    grid = np.linspace(s[0], s[-1], n)
    v = np.interp(grid, s, values)
    ds = grid[1] - grid[0]
    half = int(np.ceil(4 * sigma / ds))
    k = np.exp(-0.5 * (np.arange(-half, half + 1) * ds / sigma) ** 2)
    k /= k.sum()
    if cyclic:
        pad = np.concatenate([v[-half - 1 : -1] if half else v[:0], v, v[1 : half + 1]])
    else:
        pad = np.concatenate([np.full(half, v[0]), v, np.full(half, v[-1])])
    if pad.size < k.size:  # a kernel wider than the path: the mean
        return np.full(values.shape, v.mean())
    sm = np.convolve(pad, k, mode="valid")[: grid.size]
    return np.interp(s, grid, sm)


class PathOrientation:
    """Object orientations along a path (see ``path_orientation``): callable on path
    parameters t (and optionally the speed at each), giving rotation matrices
    (..., 3, 3) that map the object's local axes to world axes."""

    def __init__(self, curve, forward: str = "Y", up: str = "Z", tilt=None, bank: float = 0.0,
                 bank_max: float = radians(45.0), up_mode: str = "minimal", world_up=(0.0, 0.0, 1.0),
                 speed=None, gravity: float = GRAVITY, bank_smoothing: float | None = None, samples: int = 64):
        if up_mode not in UP_MODES:
            raise ValueError(f"up_mode must be one of {UP_MODES}, got {up_mode!r}")
        for name, val in (("bank", bank), ("bank_max", bank_max), ("gravity", gravity)):
            if not np.isfinite(val):
                raise ValueError(f"{name} must be a finite number, got {val}")
        if bank < 0 or not 0 <= bank_max <= np.pi / 2:
            raise ValueError(f"bank must be >= 0 and bank_max in [0, pi/2] radians; got {bank}, {bank_max}")
        if not gravity > 0:
            raise ValueError(f"gravity must be positive, got {gravity}")
        self.local = local_axes(forward, up)
        self._local_q = _local_quaternion(forward, up)
        self.frames = PathFrames(curve, up=world_up, samples=samples)
        self.up_mode = up_mode
        self.tilt = tilt
        self.bank, self.bank_max, self.gravity, self.speed = float(bank), float(bank_max), float(gravity), speed
        self._lateral = None
        if self.bank > 0 and self.bank_max > 0:
            g = self.frames.grid
            s = self.frames._s
            sigma = 0.02 * s[-1] if bank_smoothing is None else float(bank_smoothing)
            if not sigma >= 0:
                raise ValueError(f"bank_smoothing must be >= 0 (a length along the path), got {bank_smoothing}")
            self.bank_smoothing = sigma
            raw = self._lateral_curvature(g, self._base(g))
            self._lateral = _gaussian_smooth(raw, s, sigma, self.frames.cyclic)

    def __repr__(self) -> str:
        return (
            f"<PathOrientation: up_mode {self.up_mode!r}, bank {self.bank:.6g} (max {self.bank_max:.6g} rad), "
            f"{'tilt, ' if self.tilt is not None else ''}along {self.frames.curve!r}>"
        )

    def _base(self, t: np.ndarray) -> np.ndarray:
        """Frame quaternions before roll: minimal, or world-up (minimal where vertical)."""
        q = self.frames.quaternions(t)
        if self.up_mode == "world":
            q = self._world_up(q)
        return q

    def _world_up(self, q: np.ndarray) -> np.ndarray:
        """Frames q (..., 4) turned about their tangent so the normal is world up projected."""
        m = to_matrix(q)
        tan = m[..., :, 0]
        up = self.frames.up
        n = up - np.sum(tan * up, axis=-1, keepdims=True) * tan
        nn = np.linalg.norm(n, axis=-1)
        ok = nn > 1e-9
        n = np.where(ok[..., None], n / np.where(ok, nn, 1.0)[..., None], m[..., :, 1])
        return _frame_quaternion(tan, n)

    def _lateral_curvature(self, t: np.ndarray, base: np.ndarray) -> np.ndarray:
        """Signed curvature toward the frame's B axis (1/length): the turn direction."""
        c = self.frames.curve
        d1 = np.asarray(c.derivative(t, 1), dtype=float)
        d2 = np.asarray(c.derivative(t, 2), dtype=float)
        sp2 = np.maximum(np.sum(d1 * d1, axis=-1), 1e-300)
        kappa = (d2 - (np.sum(d2 * d1, axis=-1) / sp2)[..., None] * d1) / sp2[..., None]  # curvature vector
        b_axis = rotate(base, np.array([0.0, 0.0, 1.0]))
        return np.sum(kappa * b_axis, axis=-1)

    def roll(self, t, speed=None) -> np.ndarray:
        """Roll about the tangent (radians, right-handed): tilt plus banking, shape t.shape."""
        t = as_parameters(t)
        r = _tilt_values(self.tilt, t)
        if self._lateral is not None:
            r = r + self._bank(t, speed)
        return r

    def _bank(self, t: np.ndarray, speed) -> np.ndarray:
        v = self.speed if speed is None else speed
        if v is None:
            raise ValueError("banking needs the speed along the path (world units per second): pass speed=")
        v = np.asarray(v(t) if callable(v) else v, dtype=float)
        v = np.broadcast_to(v, t.shape)
        check_finite(v, "speed")
        if self.bank_smoothing > 0:
            kappa = np.interp(self.frames.arc_position(t), self.frames._s, self._lateral)
        else:
            kappa = self._lateral_curvature(t, self._base(t))
        raw = np.arctan(self.bank * v * v * kappa / self.gravity)
        return soft_limit(raw, self.bank_max)  # the physical roll up to 80 % of bank_max, then saturating

    def quaternions(self, t, speed=None) -> np.ndarray:
        """Object rotations (..., 4) at path parameters t (``speed`` for banking)."""
        t = as_parameters(t)
        # no tilt, no banking: the roll is 0 at every t, so one column of the same sums serves all
        roll = self.roll(t, speed).ravel() if self.tilt is not None or self._lateral is not None else np.zeros(1)
        base = self.frames._quaternion_rows(t.ravel())
        if self.up_mode == "world":
            base = self._world_up(base.T).T
        # base * roll(about e_x) * local, with roll * local = cos(r/2) L + sin(r/2) (e_x L)
        L = self._local_q
        ex_l = np.array([-L[1], L[0], -L[3], L[2]])
        half = 0.5 * roll
        rl = L[:, None] * np.cos(half) + ex_l[:, None] * np.sin(half)
        return np.ascontiguousarray(_qmul_rows(base, rl).T).reshape(t.shape + (4,))

    def __call__(self, t, speed=None) -> np.ndarray:
        """Object rotation matrices (..., 3, 3) (local axes to world) at path parameters t."""
        return to_matrix(self.quaternions(t, speed))


def path_orientation(curve, forward: str = "Y", up: str = "Z", tilt=None, bank: float = 0.0,
                     bank_max: float = radians(45.0), **options) -> PathOrientation:
    """Orientation of an object following ``curve``: a callable (t, speed=None) -> (..., 3, 3).

    forward, up : the object's axes ('X', 'Y', 'Z', '-X', '-Y', '-Z') that point along
        the path and (as nearly as possible) along the frame normal.
    tilt : roll about the tangent in radians: None, a number, an array like t, or a
        callable of the path parameter (a scalar ``PiecewiseBezier``, as curve tilt).
    bank : banking factor; the roll into a turn is atan(bank v^2 kappa / g) (1 = a
        coordinated turn: v the speed in world units per second, kappa the curvature,
        g = ``gravity`` in scene units per second squared: ``gravity(unit_scale)``),
        exactly that up to 80 % of ``bank_max`` (radians), then softly limited to it
        (``soft_limit``), and smoothed along the
        path over ``bank_smoothing`` (a length; default 2 % of the path) so it never snaps.
        Give the speed as ``speed=`` here (number or callable of t) or per call.
    options : up_mode ("minimal": rotation-minimizing, no flips; "world": world up, as
        Blender's Z-up twist, undefined where the path is vertical), world_up, speed,
        gravity, bank_smoothing, samples (RMF grid steps per segment).
    """
    return PathOrientation(curve, forward, up, tilt, bank, bank_max, **options)

