"""Sparse Bezier keys for a motion known exactly, within a tolerance.

A Blender Bezier F-curve segment from key (a, p_a) to key (b, p_b) whose handles sit
at one third of the spacing h = b - a in time, at heights p_a + h m_a / 3 and
p_b - h m_b / 3, is exactly the cubic Hermite in time with slopes m_a and m_b. Keys
that carry the exact value and slope of the motion therefore define the F-curve, and
a segment's error depends only on its two end keys. The fitter

1. splits every segment that is too far off, all at once per round, measuring at the
   candidate key times only (a cheap first partition: the local key spacing);
2. then, in blocks of 32 keys of that partition side by side, places each next key at
   the furthest candidate whose segment stays within tol, from both ends of each block
   at once, joined where the two meet (rounds of several trial ends per search, led by
   the 4th-power growth of the error with the spacing, vectorized over the searches),
   checked on a sub-grid of 2 samples per frame: the fewest keys when shortening a
   segment never raises its error, within about one key per block;
3. checks every segment on the full check grid, once; a segment that fails there (its
   error peaks between the sub-grid's samples) is fitted again on the full grid with
   the next ones, and a last refine and merge pass catches any segment left over.
   Where keys on whole frames cannot follow the motion within tol (a tight turn taken
   fast), the result has a key on every frame there and says its largest error: never
   more keys than allowed key times (frames), so a sparse bake never writes more than
   a dense one.

The exact motion is evaluated once, on the check grid; error functions that are
``SampleError``s prepare their side of it once (an Euler error its quaternions, and the
cosines and sines of its half angles, from which those of fitted angles near them
follow by angle addition).

Errors are measured on the keys and handles rounded to float32, as an F-curve stores
them, plus a per-sample room for Blender's own float32 arithmetic.

Times are frames (float). Values have c channels: (n, c) arrays. Slopes are
derivatives per frame. Errors are in the units of ``error_fn`` (scene units for the
default distance, radians for the rotation errors below).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from math import radians

import numpy as np

from . import quaternion
from .euler import EULER_ORDERS
from .validation import as_parameters

DEFAULT_LOCATION_TOL = 1e-4  # scene units: 0.1 mm at metre scale
DEFAULT_ROTATION_TOL = radians(0.01)  # radians: 0.01 degree

ErrorFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

_MAX_ROUNDS = 200
_BLOCK = 32  # keys of the first partition per block in the sweep: larger is closer to optimal (more rounds)
_PROBES = 8  # segment ends tried per start in one round of the search
_PROBES_FIRST = 8  # in its first round
_SPREAD = 0.3  # first round: ends from exp(-s) to exp(s) times the predicted reach
_FIRST_REACH = 1.4  # the first reach of a block, predicted: this times its mean coarse segment
_ROUNDS_BEFORE_SPLIT = 4  # rounds led by the prediction; then the bracket is split evenly
_SEARCH_SPF = 2  # samples per frame (at least) of the grid the search checks; the full grid checks the result
_REPAIR_SPAN = 3  # segments redone on the full grid from one that fails there
_BLENDER_ULPS = 3.0  # float32 steps (of the largest value) Blender's evaluation may differ from exact
_MAX_PIECES = 64  # at most this many pieces per bad segment in one refinement round


class Float32FloorError(ValueError):
    """``tol`` is not above what float32 keys can hold (``floor``, in the error's units)
    where the values are ``size`` large, at ``frame``."""

    def __init__(self, message: str, floor: float, size: float, frame: float):
        super().__init__(message)
        self.floor, self.size, self.frame = floor, size, frame


# ----------------------------------------------------------------- error functions
class SampleError:
    """An error per sample that prepares its exact side once.

    Called as any error function: ``error(fitted (n, c), exact (n, c)) -> (n,)`` (any
    leading shape, channels last). The fitter instead calls ``reference(exact)`` once
    on the whole check grid, channel-major (c, N) -> (k, N), and then
    ``against(fitted (c, n), reference columns (k, n)) -> (n,)`` per check, so that
    what depends on the exact motion alone (its quaternions, its image under a matrix)
    is computed once. A plain function (fitted, exact) -> (n,) is an error function
    too; its exact side is then passed as it is.

    ``search``: a cheaper SampleError that agrees to first order in the difference
    (a small-angle form), used only to choose keys; the keys are then checked with
    this one.

    ``moved``: optionally, ``moved(reference (k, N), step (N,), signs (c,)) -> (N,)``,
    the error of the exact motion moved by ``signs * step`` per channel, as
    ``against(exact + signs[:, None] * step, reference)`` gives it (to rounding): the
    float32 room's errors, from the reference alone.
    """

    def __init__(self, name: str, reference: Callable[[np.ndarray], np.ndarray],
                 against: Callable[[np.ndarray, np.ndarray], np.ndarray], doc: str = "",
                 search: SampleError | None = None, moved: Callable | None = None) -> None:
        self.__name__ = name
        self.__doc__ = doc
        self.reference = reference
        self.against = against
        self.search = search
        self.moved = moved

    def __call__(self, fitted, exact) -> np.ndarray:
        f = np.moveaxis(np.asarray(fitted, dtype=float), -1, 0)
        e = np.moveaxis(np.asarray(exact, dtype=float), -1, 0)
        return self.against(f, self.reference(e))

    def __repr__(self) -> str:
        return f"<SampleError {self.__name__}>"


def _as_sample_error(error_fn) -> SampleError:
    """``error_fn`` as a SampleError (a plain function sees (n, c) rows of the exact motion)."""
    if isinstance(error_fn, SampleError):
        return error_fn
    return SampleError(getattr(error_fn, "__name__", "error_fn"), lambda e: e,
                       lambda f, e: error_fn(f.T, e.T))


def _same(e: np.ndarray) -> np.ndarray:
    return e


def _distance_cm(f: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Euclidean distance between channel-major rows (c, ...) -> (...)."""
    d = f[0] - r[0]
    s = d * d
    for i in range(1, f.shape[0]):
        d = f[i] - r[i]
        d *= d
        s += d
    return np.sqrt(s, out=s)


distance_error = SampleError("distance_error", _same, _distance_cm,
                             """Euclidean distance over the c channels, (n, c), (n, c) -> (n,).""")


def linear_distance_error(matrix) -> SampleError:
    """Euclidean distance of the channel difference mapped by ``matrix`` (d, c):
    |M (fitted - exact)|, e.g. local location channels measured in world units
    through a parent's 3x3 matrix. (n, c), (n, c) -> (n,)."""
    m = np.array(matrix, dtype=float)
    if m.ndim != 2:
        raise ValueError(f"matrix must be 2-D (d, c), got shape {m.shape}")

    def reference(e: np.ndarray) -> np.ndarray:
        return np.tensordot(m, e, axes=1)

    def against(f: np.ndarray, r: np.ndarray) -> np.ndarray:
        return _distance_cm(np.tensordot(m, f, axes=1), r)

    return SampleError("linear_distance_error", reference, against, linear_distance_error.__doc__)


def _quaternion_angle_cm(f: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Angle between channel-major quaternions f (4, ...) and r (4, ...), any lengths:
    2 atan2(|vec(r* f)|, |w(r* f)|), which does not depend on either length. NaN where
    either is zero (|r* f| = |r| |f|)."""
    rw, rx, ry, rz = r[0], r[1], r[2], r[3]
    fw, fx, fy, fz = f[0], f[1], f[2], f[3]
    dw = rw * fw + rx * fx + ry * fy + rz * fz
    dx = rw * fx - fw * rx - (ry * fz - rz * fy)
    dy = rw * fy - fw * ry - (rz * fx - rx * fz)
    dz = rw * fz - fw * rz - (rx * fy - ry * fx)
    dx *= dx
    dy *= dy
    dz *= dz
    dx += dy
    dx += dz  # |vec|^2
    out = np.arctan2(np.sqrt(dx), np.abs(dw))
    out *= 2.0
    dw *= dw
    dw += dx  # |r* f|^2 = |r|^2 |f|^2
    return np.where(dw > 0, out, np.nan)


quaternion_angle_error = SampleError(
    "quaternion_angle_error", _same, _quaternion_angle_cm,
    """Angle in radians between rotations given as quaternions (n, 4), (w, x, y, z).

    Neither needs unit length (Blender normalizes a keyed quaternion before use, and
    the angle 2 atan2(|vec(a* b)|, |w(a* b)|) does not depend on the lengths); q and
    -q are the same rotation. Exact for small and large angles alike, range [0, pi].
    A zero quaternion gives NaN (never within any tolerance).
    """)


def _euler_quaternions_cm(e: np.ndarray, order: str) -> np.ndarray:
    """Unit quaternions (4, ...) of channel-major Euler angles (3, ...) (radians, x y z
    rows) in Blender ``order`` (first letter applied first): q = q_k q_j q_i in closed form."""
    half = 0.5 * e
    return _euler_compose(np.cos(half), np.sin(half), order)


def _euler_compose(c: np.ndarray, s: np.ndarray, order: str) -> np.ndarray:
    """The quaternions (4, ...) of Euler angles given by the cosines and sines (3, ...)
    of their halves (x y z rows), Blender ``order``: q = q_k q_j q_i."""
    i, j, k = ("XYZ".index(a) for a in order)
    par = 1.0 if order in ("XYZ", "YZX", "ZXY") else -1.0  # e_i x e_j = par e_k
    ci, cj, ck, si, sj, sk = c[i], c[j], c[k], s[i], s[j], s[k]
    pw, p_i, pj, pk = cj * ci, cj * si, sj * ci, -par * (sj * si)  # q_j q_i
    q = np.empty((4,) + c.shape[1:])
    q[0] = ck * pw - sk * pk
    q[1 + i] = ck * p_i - par * (sk * pj)
    q[1 + j] = ck * pj + par * (sk * p_i)
    q[1 + k] = ck * pk + sk * pw
    return q


_SMALL_HALF = 1e-3  # |x| up to which the short Taylor series below give cos x and sin x to rounding


def _small_sin_cos(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """sin d and cos d by their series to d^5 and d^6: exact to rounding for |d| <= _SMALL_HALF."""
    d2 = d * d
    sd = d2 * (-1.0 / 20.0)
    sd += 1.0
    sd *= d2 * (-1.0 / 6.0)
    sd += 1.0
    sd *= d  # sin d = d (1 - d^2/6 (1 - d^2/20))
    cd = d2 * (-1.0 / 30.0)
    cd += 1.0
    cd *= d2 * (-1.0 / 12.0)
    cd += 1.0
    cd *= d2 * -0.5
    cd += 1.0  # cos d = 1 - d^2/2 (1 - d^2/12 (1 - d^2/30))
    return sd, cd


def _near_quaternions_cm(f: np.ndarray, r: np.ndarray, order: str) -> np.ndarray:
    """``_euler_quaternions_cm(f)`` from an Euler reference ``r`` (13, n): the exact
    angles e (rows 4:7) and the cosines and sines of their halves (rows 7:10, 10:13).
    Where f is near e, cos and sin of f / 2 come by the angle-addition formulas from
    those of e / 2 and of d = (f - e) / 2, whose series (to d^5 and d^6) are exact to
    rounding for |d| <= _SMALL_HALF; elsewhere they are computed directly."""
    d = f - r[4:7]
    d *= 0.5
    sd, cd = _small_sin_cos(d)
    ce, se = r[7:10], r[10:13]
    with np.errstate(invalid="ignore"):  # a non-finite angle: computed directly below
        c = ce * cd
        c -= se * sd
        s = se * cd
        s += ce * sd
    far = np.flatnonzero(~(np.abs(d) <= _SMALL_HALF).all(axis=0))
    if far.size:
        half = 0.5 * f[:, far]
        c[:, far], s[:, far] = np.cos(half), np.sin(half)
    return _euler_compose(c, s, order)


def euler_angle_error(order: str = "XYZ") -> SampleError:
    """Error function for Euler channels (n, 3) in radians, Blender rotation ``order``:
    the angle in radians between the rotations the fitted and exact angles make."""
    if order not in EULER_ORDERS:
        raise ValueError(f"order must be one of {EULER_ORDERS} (Blender's Euler rotation modes), got {order!r}")

    def reference(e: np.ndarray) -> np.ndarray:
        # the quaternions of e, then e and the cosines and sines of its halves (for fitted angles near e)
        half = 0.5 * e
        c, s = np.cos(half), np.sin(half)
        return np.concatenate([_euler_compose(c, s, order), e, c, s])

    def against(f: np.ndarray, r: np.ndarray) -> np.ndarray:
        if f.ndim != 2:
            return _quaternion_angle_cm(_euler_quaternions_cm(f, order), r[:4])
        return _quaternion_angle_cm(_near_quaternions_cm(f, r, order), r[:4])

    def moved(r: np.ndarray, step: np.ndarray, signs: np.ndarray) -> np.ndarray | None:
        # every angle moved by +-step: the half-angle changes d = +-step / 2 share cos d and |sin d|
        d = 0.5 * step
        if not (np.abs(d) <= _SMALL_HALF).all():
            return None
        sd, cd = _small_sin_cos(d)
        ce, se = r[7:10], r[10:13]
        sd = signs[:, None] * sd
        c = ce * cd
        c -= se * sd
        s = se * cd
        s += ce * sd
        return _quaternion_angle_cm(_euler_compose(c, s, order), r[:4])

    return SampleError(f"euler_angle_error_{order}", reference, against, euler_angle_error.__doc__,
                       _euler_linear_error(order), moved)


def _euler_linear_error(order: str) -> SampleError:
    """|J(e) (f - e)|: the angle between the rotations of Euler angles f and e to first
    order in f - e, with J(e) the map from Euler angle changes to the rotation vector
    (R = R_k(e_k) R_j(e_j) R_i(e_i): omega = d_k a_k + d_j R_k a_j + d_i R_k R_j a_i)."""
    i, j, k = ("XYZ".index(a) for a in order)
    par = 1.0 if order in ("XYZ", "YZX", "ZXY") else -1.0  # a_i x a_j = par a_k

    def reference(e: np.ndarray) -> np.ndarray:
        cj, sj, ck, sk = np.cos(e[j]), np.sin(e[j]), np.cos(e[k]), np.sin(e[k])
        return np.stack([e[i], e[j], e[k], cj * ck, par * sk, par * (cj * sk), ck, par * sj])

    def against(f: np.ndarray, r: np.ndarray) -> np.ndarray:
        di, dj, dk = f[i] - r[0], f[j] - r[1], f[k] - r[2]
        wi = di * r[3] - dj * r[4]  # in the (a_i, a_j, a_k) basis
        wj = di * r[5] + dj * r[6]
        wk = dk - di * r[7]
        return np.sqrt(wi * wi + wj * wj + wk * wk)

    return SampleError(f"euler_linear_error_{order}", reference, against)


def euler_rates(euler: np.ndarray, angular_velocity: np.ndarray, order: str = "XYZ") -> np.ndarray:
    """Time derivatives (n, 3) of Euler angles (n, 3) (radians, (x, y, z) slots, Blender
    ``order``) for a world-frame angular velocity (n, 3) (rad per frame, 2 q' q*): the
    exact slopes for Euler channels. Infinite or NaN at gimbal lock (the middle angle
    at +-90 degrees), where Euler rates do not exist.

    With R = R_k(e_k) R_j(e_j) R_i(e_i) (i applied first), omega = e_k' a_k +
    e_j' R_k a_j + e_i' R_k R_j a_i; this solves that 3x3 system per sample.
    """
    if order not in EULER_ORDERS:
        raise ValueError(f"order must be one of {EULER_ORDERS} (Blender's Euler rotation modes), got {order!r}")
    e = np.asarray(euler, dtype=float)
    w = np.asarray(angular_velocity, dtype=float)
    if e.ndim != 2 or e.shape[1] != 3 or w.shape != e.shape:
        raise ValueError(f"euler and angular_velocity must both be (n, 3); got {e.shape} and {w.shape}")
    i, j, k = ("XYZ".index(a) for a in order)
    axes = np.eye(3)
    qk = quaternion.from_axis_angle(axes[k], e[:, k])
    qkj = quaternion.multiply(qk, quaternion.from_axis_angle(axes[j], e[:, j]))
    col_k = np.broadcast_to(axes[k], e.shape)
    cols = np.stack([quaternion.rotate(qkj, axes[i]), quaternion.rotate(qk, axes[j]), col_k], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        try:
            r = np.linalg.solve(cols, w[..., None])[..., 0]
        except np.linalg.LinAlgError:  # an exactly singular sample (gimbal lock)
            r = np.full(e.shape, np.nan)
    out = np.empty_like(r)
    out[:, i], out[:, j], out[:, k] = r[:, 0], r[:, 1], r[:, 2]
    return out


# ----------------------------------------------------------------- result
@dataclass(frozen=True)
class FittedKeys:
    """Keys for c cubic F-curves (one per channel) that share key times.

    times : (k,) key frames, increasing. values : (k, c) exact values there.
    slopes : (k, c) exact derivatives per frame there (outgoing: from the right).
    max_error : the largest error measured on the check grid (in the units of the
    error function). tol : the tolerance asked for. stored_as_float32 : whether
    max_error was measured on the keys rounded to float32 as an F-curve stores them.
    slopes_left : (k, c) incoming slopes (from the left), which differ from ``slopes``
    only at the ``breaks`` given to ``fit_keys``; None when equal everywhere.
    margin : the largest room left below tol for Blender's float32 arithmetic (each
    check sample's error plus its own room must stay within tol).
    worst_case : the largest error plus room over the check samples: the bound on
    what Blender can show (None: max_error).
    """

    times: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    max_error: float
    tol: float
    stored_as_float32: bool = True
    slopes_left: np.ndarray | None = None
    margin: float = 0.0
    worst_case: float | None = None

    def __len__(self) -> int:
        return int(self.times.shape[0])

    @property
    def channels(self) -> int:
        return int(self.values.shape[1])

    @property
    def incoming_slopes(self) -> np.ndarray:
        """(k, c) slopes from the left: ``slopes_left``, or ``slopes`` when None."""
        return self.slopes if self.slopes_left is None else self.slopes_left

    @property
    def within_tolerance(self) -> bool:
        """Whether the error, with the room for Blender's arithmetic, stays within tol."""
        worst = self.max_error if self.worst_case is None else self.worst_case
        return bool(worst <= self.tol)

    def co(self) -> np.ndarray:
        """Key positions (k, c, 2) as Blender (frame, value) pairs."""
        t = np.broadcast_to(self.times[:, None], self.values.shape)
        return np.stack([t, self.values], axis=-1)

    def handles(self) -> tuple[np.ndarray, np.ndarray]:
        """Left and right handles, each (k, c, 2) as (frame, value), for FREE handles.

        Each handle sits one third of the spacing to the neighbouring key away in
        time, along the key's slope. The outer handles of the first and last key
        mirror the inner ones (they do not change the curve inside the range).
        """
        k = len(self)
        if k == 1:
            co = self.co()
            return co.copy(), co.copy()
        h = np.diff(self.times)
        h_left = np.concatenate([h[:1], h])[:, None] / 3.0
        h_right = np.concatenate([h, h[-1:]])[:, None] / 3.0
        shape = self.values.shape
        left = np.stack(
            [np.broadcast_to(self.times[:, None] - h_left, shape), self.values - self.incoming_slopes * h_left], -1
        )
        right = np.stack(
            [np.broadcast_to(self.times[:, None] + h_right, shape), self.values + self.slopes * h_right], -1
        )
        return left, right

    def __call__(self, t) -> np.ndarray:
        """The fitted curve (float64 Hermite) at frames t, shape t.shape + (c,);
        constant before the first and after the last key, as Blender extrapolates."""
        t = as_parameters(t)
        tt = np.clip(t.ravel(), self.times[0], self.times[-1])
        if len(self) == 1:
            return np.broadcast_to(self.values[0], t.shape + (self.channels,)).copy()
        seg = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, len(self) - 2)
        a, b = self.times[seg], self.times[seg + 1]
        out = _hermite(
            (tt - a) / (b - a), b - a, self.values[seg], self.slopes[seg], self.values[seg + 1],
            self.incoming_slopes[seg + 1],
        )
        return out.reshape(t.shape + (self.channels,))


def _hermite(u, h, p0, m0, p1, m1) -> np.ndarray:
    """Cubic Hermite at local u in [0, 1] over spacing h: (n,), (n,), (n, c) x 4 -> (n, c)."""
    u = u[:, None]
    u2 = u * u
    h00 = (2 * u - 3) * u2 + 1
    h10 = (u2 - 2 * u + 1) * u
    h01 = (3 - 2 * u) * u2
    h11 = (u - 1) * u2
    return h00 * p0 + h01 * p1 + h[:, None] * (h10 * m0 + h11 * m1)


# ----------------------------------------------------------------- the fitter
class _Problem:
    """The check grid, the candidate key times and the segment error E(a, b).

    Channel values are kept channel-major, (c, n), so that per-sample arithmetic runs
    over long contiguous rows; the error's reference of the exact motion (its
    ``SampleError.reference`` on the grid) is computed once."""

    def __init__(self, grid, ref, cand_grid, cand_v, slopes, slopes_left, error: SampleError, float32: bool,
                 room: np.ndarray, same_keys: _Problem | None = None):
        self.grid = grid  # (N,) frames
        self.ref = np.ascontiguousarray(ref)  # (k, N) the error's reference of the exact motion (rows contiguous)
        self.cand_grid = cand_grid  # grid index of each candidate key time
        self.cand_t = grid[cand_grid]
        self.cand_v = cand_v  # (nC, c) exact values at the candidates
        self.cand_s = slopes  # (nC, c) outgoing
        self.cand_sl = slopes_left  # (nC, c) incoming
        self.error = error
        self.float32 = float32
        self.room = room  # (N,) error allowance added to each sample's error (float32 arithmetic)
        if same_keys is not None:  # a subset: the same candidates
            self.cand_v32, self.cand_t32 = same_keys.cand_v32, same_keys.cand_t32
            self._at_start, self._at_end = same_keys._at_start, same_keys._at_end
            return
        self.cand_v32, self.cand_t32 = (_f32(cand_v), _f32(self.cand_t)) if float32 else (cand_v, self.cand_t)
        # what a segment needs of its start and of its end key, channel-major (one gather each):
        # time, its float32, the value, its float32, the slope (outgoing at the start, incoming at the end)
        # (keys as an F-curve stores them in float32; without float32 the same as the exact ones)
        t32, v32 = self.cand_t32, self.cand_v32
        self._at_start = np.ascontiguousarray(np.vstack([self.cand_t, t32, cand_v.T, v32.T, slopes.T]))
        self._at_end = self._at_start if slopes_left is slopes else np.ascontiguousarray(
            np.vstack([self.cand_t, t32, cand_v.T, v32.T, slopes_left.T]))

    def subset(self, keep: np.ndarray, error: SampleError | None = None, ref: np.ndarray | None = None) -> _Problem:
        """The same problem checked at the grid samples ``keep`` (a mask that holds every
        candidate), optionally with another error (and its reference there)."""
        pos = np.cumsum(keep) - 1
        at = np.flatnonzero(keep)
        return _Problem(self.grid[at], np.take(self.ref, at, axis=1) if ref is None else ref, pos[self.cand_grid],
                        self.cand_v, self.cand_s, self.cand_sl, self.error if error is None else error,
                        self.float32, self.room[at], self)

    def _against(self, fitted: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """The error of fitted samples (c, n) against their reference columns (k, n)."""
        err = np.asarray(self.error.against(fitted, ref), dtype=float)
        if err.shape != fitted.shape[1:]:
            raise ValueError(f"error_fn must return one error per sample, shape {fitted.shape[1:]}; got {err.shape}")
        if not np.isfinite(err).all():
            err[~np.isfinite(err)] = np.inf
        return err

    def _sample_errors(self, ia: np.ndarray, ib: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Error at every grid sample of each segment (ia[i], ib[i]), concatenated; the
        start of each segment's run, and the samples' grid indices."""
        gs = self.cand_grid[ia]
        counts = self.cand_grid[ib] - gs + 1
        starts = counts.cumsum() - counts
        idx = np.arange(int(counts.sum())) + (gs - starts).repeat(counts)
        return self._against(self._fitted(ia, ib, counts, idx), self.ref.take(idx, axis=1)), starts, idx

    def _maxima(self, ia: np.ndarray, ib: np.ndarray, room: bool, bare: bool):
        """Per segment (ia[i], ib[i]): the largest error with the room (when ``room``)
        and without it (when ``bare``), else None.

        A chain of segments (each starting where the one before ends, as the keys of a
        fit) is measured on its grid samples once each, each by the segment it starts
        or lies in (the reference and room rows used in place, not gathered), and the
        samples at its inner keys again by the segment they end: the same errors."""
        if ia.size < 2 or not np.array_equal(ia[1:], ib[:-1]):
            err, starts, idx = self._sample_errors(ia, ib)
            out_bare = np.maximum.reduceat(err, starts) if bare else None
            if not room:
                return None, out_bare
            err += self.room[idx]
            return np.maximum.reduceat(err, starts), out_bare
        gs, ge = self.cand_grid[ia], self.cand_grid[ib]
        g0, g1 = int(gs[0]), int(ge[-1]) + 1
        counts = ge - gs
        counts[-1] += 1
        err = self._against(self._fitted(ia, ib, counts, np.arange(g0, g1)), self.ref[:, g0:g1])
        inner = ge[:-1]
        err_end = self._against(self._fitted(ia[:-1], ib[:-1], np.ones(inner.size, np.int64), inner),
                                np.take(self.ref, inner, axis=1))
        starts = gs - g0
        out_bare = None
        if bare:
            out_bare = np.maximum.reduceat(err, starts)
            np.maximum(out_bare[:-1], err_end, out=out_bare[:-1])
        if not room:
            return None, out_bare
        err += self.room[g0:g1]
        err_end += self.room[inner]
        out = np.maximum.reduceat(err, starts)
        np.maximum(out[:-1], err_end, out=out[:-1])
        return out, out_bare

    def segment_errors(self, ia: np.ndarray, ib: np.ndarray, room: bool = True) -> np.ndarray:
        """Max error over the grid samples in [cand_t[ia], cand_t[ib]] for each pair
        (m,) of candidate indices, ia < ib; the pairs may overlap. With ``room``, each
        sample's error counts with its allowance for Blender's float32 arithmetic."""
        if ia.size == 0:
            return np.zeros(0)
        with_room, bare = self._maxima(ia, ib, room, not room)
        return with_room if room else bare

    def segment_errors_both(self, ia: np.ndarray, ib: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(with the room, without it): ``segment_errors`` both ways in one pass."""
        if ia.size == 0:
            return np.zeros(0), np.zeros(0)
        return self._maxima(ia, ib, True, True)

    def _fitted(self, ia: np.ndarray, ib: np.ndarray, counts: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """The Bezier segments (ia, ib) (handles at 1/3 spacing) at their grid samples
        ``idx`` (``counts`` per segment): channel-major (c, n).

        With ``float32``, key and handle coordinates are rounded to float32 first, as an
        F-curve stores them, and the curve is evaluated exactly from the rounded ones
        (x(u) = t is solved to second order in the rounding)."""
        c = self.cand_v.shape[1]
        at_a, at_b = self._at_start.take(ia, axis=1), self._at_end.take(ib, axis=1)
        ta, tb = at_a[0], at_b[0]
        h3 = (tb - ta) / 3.0
        c1 = at_a[2:2 + c] + at_a[2 + 2 * c:] * h3
        c2 = at_b[2:2 + c] - at_b[2 + 2 * c:] * h3
        per = np.empty((4 + 4 * c, ia.size))  # per segment: x0, span, d1, d2, then the monomial coefficients
        if self.float32:
            c0, c1, c2, c3 = at_a[2 + c:2 + 2 * c], _f32(c1), _f32(c2), at_b[2 + c:2 + 2 * c]
            x0, x3 = at_a[1], at_b[1]
            span = x3 - x0
            per[0], per[1] = x0, span
            per[2] = (_f32(ta + h3) - x0 - span / 3.0) / span  # handle offsets from 1/3 spacing, relative
            per[3] = (_f32(tb - h3) - x3 + span / 3.0) / span
        else:
            c0, c3 = at_a[2:2 + c], at_b[2:2 + c]
            per[0], per[1] = ta, tb - ta
        # monomial coefficients in u per segment (channel-major), then Horner per sample
        coef = per[4:].reshape(4, c, ia.size)
        coef[0] = c3 - c0 + 3.0 * (c1 - c2)
        coef[1] = 3.0 * (c0 - 2.0 * c1 + c2)
        coef[2] = 3.0 * (c1 - c0)
        coef[3] = c0
        rep = (per if self.float32 else np.delete(per, [2, 3], axis=0)).repeat(counts, axis=1)
        u = self.grid.take(idx)
        u -= rep[0]
        u /= rep[1]
        if self.float32:
            v = 1.0 - u
            w = v * rep[2]
            w += u * rep[3]
            w *= v
            w *= u
            w *= 3.0
            u -= w
        np.maximum(u, 0.0, out=u)
        np.minimum(u, 1.0, out=u)
        coef = rep[-4 * c:].reshape(4, c, -1)
        out = coef[0]
        for k in coef[1:]:
            out *= u
            out += k
        return out


def _f32(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=np.float64).astype(np.float32).astype(np.float64)


def _refine(prob: _Problem, keys: np.ndarray, tol: float, min_spacing: float,
            seg_err: np.ndarray | None = None) -> np.ndarray:
    """Split every segment whose error exceeds tol, all at once per round, until none
    does or none can be split (candidates or min_spacing leave no room). ``seg_err``:
    the errors of the segments of ``keys`` when known."""
    cand_t = prob.cand_t
    eps = 1e-9 * max(1.0, float(np.abs(cand_t).max()))
    if seg_err is None:
        seg_err = prob.segment_errors(keys[:-1], keys[1:])
    for _ in range(_MAX_ROUNDS):
        bad = np.flatnonzero(seg_err > tol)
        if bad.size == 0:
            break
        ta, tb = cand_t[keys[bad]], cand_t[keys[bad + 1]]
        h = tb - ta
        # a cubic's error shrinks as h^4: ask for enough pieces to meet tol at once
        with np.errstate(over="ignore", invalid="ignore"):
            want = np.ceil(np.nan_to_num((seg_err[bad] / tol) ** 0.25, posinf=_MAX_PIECES))
        pieces = np.clip(want, 2, _MAX_PIECES)
        pieces = np.minimum(pieces, np.floor(h / min_spacing + 1e-9)).astype(np.int64)
        lo = np.searchsorted(cand_t, ta + min_spacing - eps, side="left")
        hi = np.searchsorted(cand_t, tb - min_spacing + eps, side="right") - 1
        ok = (pieces >= 2) & (lo <= hi)
        if not ok.any():
            break
        ta, h, pieces, lo, hi = ta[ok], h[ok], pieces[ok], lo[ok], hi[ok]
        n_new = pieces - 1
        owner = np.repeat(np.arange(pieces.size), n_new)
        j = np.arange(int(n_new.sum())) - (np.cumsum(n_new) - n_new)[owner] + 1
        target = ta[owner] + h[owner] * j / pieces[owner]
        near = np.clip(np.searchsorted(cand_t, target), 1, cand_t.size - 1)
        near = near - ((target - cand_t[near - 1]) < (cand_t[near] - target))
        new = np.clip(near, lo[owner], hi[owner])
        # merge; drop a new key closer than min_spacing to the one before it
        allk = np.concatenate([keys, new])
        is_new = np.concatenate([np.zeros(keys.size, bool), np.ones(new.size, bool)])
        order = np.argsort(allk, kind="stable")  # old keys first among equal indices
        allk, is_new = allk[order], is_new[order]
        gap = np.diff(cand_t[allk], prepend=-np.inf)
        keep = ~is_new | (gap >= min_spacing - eps)
        allk, is_new = allk[keep], is_new[keep]
        if not is_new.any():
            break
        # re-measure only the segments that touch a new key
        fresh = is_new[:-1] | is_new[1:]
        old_pos = np.searchsorted(keys, allk[:-1])
        new_err = np.where(fresh, 0.0, seg_err[np.minimum(old_pos, seg_err.size - 1)])
        fi = np.flatnonzero(fresh)
        new_err[fi] = prob.segment_errors(allk[fi], allk[fi + 1])
        keys, seg_err = allk, new_err
    return keys


def _sweep(prob: _Problem, keys: np.ndarray, tol: float, min_spacing: float, bounds: np.ndarray,
           redo: np.ndarray) -> np.ndarray:
    """Greedy furthest reach inside blocks of ``keys``, all blocks at once.

    ``bounds`` are increasing positions in ``keys`` (first 0, last keys.size - 1)
    that cut it into blocks; the keys at the bounds stay. Each block flagged in
    ``redo`` gets new inner keys, the fewest for the block when a segment within tol
    stays within tol when shortened (``_greedy``: from both ends of the block at once,
    joined where they meet); other blocks keep theirs."""
    start = keys[bounds[:-1]]
    owner = np.clip(np.searchsorted(start, keys, side="right") - 1, 0, start.size - 1)
    new, unfinished = _greedy(prob, keys, tol, min_spacing, bounds, redo, True)
    # not converged (error far from monotone in the spacing): keep the old keys there
    found = [start, keys[~redo[owner] | unfinished[owner]], keys[-1:], new]
    return np.unique(np.concatenate(found))


def _greedy(prob: _Problem, keys: np.ndarray, tol: float, min_spacing: float, bounds: np.ndarray,
            redo: np.ndarray, both: bool) -> tuple[np.ndarray, np.ndarray]:
    """The greedy of ``_sweep`` in the blocks flagged in ``redo``: the inner keys
    found there, and the blocks not finished (whose keys are not among them).

    From the start of each block the next key is the furthest candidate whose
    segment is within tol; with ``both``, at the same time from its end the next key
    back is the furthest one back. Under monotone errors the i-th key forward F_i is
    the furthest any i keys reach and the j-th back B_j the furthest back from which
    j keys reach the end, so the fewest segments are the least i + j with F_i >= B_j:
    keys F_0 .. F_(i-1), B_j .. B_0, in about half the steps. The join (F_(i-1), B_j)
    is a shortening of (F_(i-1), F_i); it is checked, and where it fails (the error
    not monotone there), so is (F_i, B_(j-1)) (as many keys); where both fail, the
    greedy forward fills (F_(i-1), B_(j-1)).

    The search for each next key (``_probes``: rounds of trial ends, all searches at
    once) runs per search: one whose key is found starts the search for its next one
    in the next round, without waiting for the others. A backward search runs forward
    in a mirrored copy of the candidate times (index x -> 2n - 1 - x)."""
    cand_t = prob.cand_t
    n = cand_t.size
    eps = 1e-9 * max(1.0, float(np.abs(cand_t).max()))
    start, end = keys[bounds[:-1]], keys[bounds[1:]]
    nb = start.size
    block = int(np.diff(bounds)[redo].max(initial=1))
    limit = 4 * block + 8  # keys per search at most (then the old keys stay in that block)
    m2 = 2 * n - 1
    times = np.concatenate([cand_t, (2.0 * float(np.abs(cand_t).max()) + 2.0 * min_spacing + 1.0) - cand_t[::-1]])
    # searches 0 .. nb - 1 forward from the block starts, nb .. 2 nb - 1 back from the ends (mirrored)
    a = np.concatenate([start, m2 - end])
    goal = np.concatenate([end, m2 - start])
    # predicted reach (candidate indices): the mean segment of the block, then the last one found
    guess = np.tile(_FIRST_REACH * np.maximum((end - start) / np.diff(bounds), 1.0), 2)
    last = np.searchsorted(times, times[goal] - min_spacing + eps, side="right") - 1  # the last key before the goal
    # the search state: the bracket lo (within tol, or the shortest step) < hi (beyond tol, or past the
    # goal) with the errors measured there (NaN: not), its round, the keys placed
    lo, hi, step_min = np.zeros_like(a), np.zeros_like(a), np.zeros_like(a)
    e_lo, e_hi = np.full(a.size, np.nan), np.full(a.size, np.nan)
    rnd = np.zeros(a.size, np.int64)
    count = np.zeros(a.size, np.int64)
    # the keys found per block, forward (unused: n, after every key) and back (unused: -1, before every key)
    fwd = np.full((nb, limit + 1), n, np.int64)
    bwd = np.full((nb, limit + 1), -1, np.int64)
    fwd[:, 0], bwd[:, 0] = start, end
    done = ~redo  # blocks finished (or not redone)
    unfinished = np.zeros(nb, bool)
    cut_i, cut_j = np.zeros(nb, np.int64), np.zeros(nb, np.int64)  # the join: F_(i-1) to B_j

    def begin(s: np.ndarray) -> None:
        step_min[s] = np.minimum(np.searchsorted(times, times[a[s]] + min_spacing - eps, side="left"), goal[s])
        lo[s], hi[s] = step_min[s], goal[s] + 1
        e_lo[s] = e_hi[s] = np.nan
        rnd[s] = 0

    blocks = np.arange(nb)
    block_of = np.concatenate([blocks, blocks])  # the block of each search
    live = np.concatenate([redo, redo & both]) & (a < goal)
    done |= ~live[:nb] & ~live[nb:]  # an empty block (start == end)
    begin(np.flatnonzero(live))
    for _ in range(limit * _MAX_ROUNDS):
        act = np.flatnonzero(live)
        if act.size == 0:
            break
        # searches whose bracket is closed (or that ran out of rounds) place their key
        closed = act[(hi[act] - lo[act] <= 1) | (rnd[act] >= _MAX_ROUNDS)]
        if closed.size:
            r, g_end = lo[closed], goal[closed]
            # a key closer than min_spacing before the goal is not allowed: step back
            nxt = np.where(r >= g_end, g_end, np.minimum(r, last[closed]))
            nxt = np.where(nxt < step_min[closed], g_end, nxt)
            guess[closed] = np.maximum(r - a[closed], 1)
            a[closed] = nxt
            count[closed] += 1
            ahead = closed < nb
            f, bk = closed[ahead], closed[~ahead] - nb
            fwd[f, count[f]] = nxt[ahead]
            bwd[bk, count[bk + nb]] = m2 - nxt[~ahead]
            # where the two meet (some F_i >= B_j: then the last keys cross, F_p >= B_q): the least
            # i + j with F_i >= B_j, among the pairs with a new key (the older ones did not cross)
            p, q = count[:nb], count[nb:]
            met = ~done & (fwd[blocks, p] >= bwd[blocks, q])
            if met.any():
                blk = met.nonzero()[0]
                p, q = p[blk], q[blk]
                j_star = (bwd[blk] > fwd[blk, p][:, None]).sum(axis=1)  # the first B_j <= F_p
                i_star = (fwd[blk] < bwd[blk, q][:, None]).sum(axis=1)  # the first F_i >= B_q
                by_f = np.where(j_star <= q, p + j_star, _BIG)
                by_b = np.where(i_star <= p, i_star + q, _BIG)
                pick_f = by_f <= by_b
                cut_i[blk] = np.where(pick_f, p, i_star)
                cut_j[blk] = np.where(pick_f, j_star, q)
                done[blk] = True
            if count.max() >= limit:
                stuck = ~done & ((count[:nb] >= limit) | (count[nb:] >= limit))
                unfinished[stuck] = True
                done[stuck] = True
            live &= ~done[block_of] & (a < goal)
            going = closed[live[closed]]
            begin(going)
            act = np.flatnonzero(live)
            if act.size == 0:
                break
        ag, lg, hg = a[act], lo[act], hi[act]
        probes, valid = _probes(rnd[act], ag, lg, hg, e_lo[act], e_hi[act], guess[act], tol)
        rows, cols = valid.nonzero()
        ends = probes[rows, cols]
        starts = ag[rows]
        back = act[rows] >= nb
        err = np.full(probes.shape, np.nan)
        err[rows, cols] = prob.segment_errors(np.where(back, m2 - ends, starts), np.where(back, m2 - starts, ends))
        # the furthest end within tol, then the nearest one beyond tol past it
        row = np.arange(act.size)
        good = np.where(err <= tol, probes, -1)
        col = good.argmax(axis=1)
        best = good[row, col]
        up = best > lg
        e_lo[act] = np.where(up, err[row, col], e_lo[act])
        lg = np.where(up, best, lg)
        lo[act] = lg
        bad = np.where((err > tol) & (probes > lg[:, None]), probes, _BIG)
        col = bad.argmin(axis=1)
        first_bad = bad[row, col]
        down = first_bad < hg
        e_hi[act] = np.where(down, err[row, col], e_hi[act])
        hi[act] = np.where(down, first_bad, hg)
        rnd[act] += 1
    unfinished |= ~done
    finished = redo & ~unfinished
    cols = np.arange(limit + 1)
    take_f = finished[:, None] & (cols >= 1) & (cols < cut_i[:, None])
    take_b = finished[:, None] & (cols >= 1) & (cols <= cut_j[:, None])
    # check the joins between a key forward and one back (a shortening of a segment found: holds when
    # the error is monotone)
    join = np.flatnonzero(finished & (cut_i >= 1) & (cut_j >= 1))
    extra = []
    if join.size:
        bad = _bad_joins(prob, fwd[join, cut_i[join] - 1], bwd[join, cut_j[join]], tol, min_spacing, eps)
        if bad.any():
            join = join[bad]
            ok = ~_bad_joins(prob, fwd[join, cut_i[join]], bwd[join, cut_j[join] - 1], tol, min_spacing, eps)
            take_f[join[ok], cut_i[join[ok]]] = True  # keys F_0 .. F_i, B_(j-1) .. B_0
            take_b[join, cut_j[join]] = False
            gap = join[~ok]
            if gap.size:  # forward from F_(i-1) to B_(j-1)
                ga, gb = fwd[gap, cut_i[gap] - 1], bwd[gap, cut_j[gap] - 1]
                sub = np.unique(np.concatenate([ga, gb]))
                inner = np.isin(sub[:-1], ga) & np.isin(sub[1:], gb)
                filled, stuck = _greedy(prob, sub, tol, min_spacing, np.arange(sub.size), inner, False)
                extra.append(filled)
                back = gap[stuck[np.searchsorted(sub, ga)]]  # not filled: the join stays as it was
                take_b[back, cut_j[back]] = True
    return np.concatenate([fwd[take_f], bwd[take_b]] + extra), unfinished


def _bad_joins(prob: _Problem, ia: np.ndarray, ib: np.ndarray, tol: float, min_spacing: float,
               eps: float) -> np.ndarray:
    """Which joins (ia, ib) (candidate indices) are closer than min_spacing or beyond tol."""
    t = prob.cand_t
    return ~((t[ib] - t[ia] >= min_spacing - eps) & (prob.segment_errors(ia, ib) <= tol))


_BIG = np.iinfo(np.int64).max


def _probes(rnd: np.ndarray, a: np.ndarray, lo: np.ndarray, hi: np.ndarray, e_lo: np.ndarray, e_hi: np.ndarray,
            guess: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Trial segment ends (m, k) for starts ``a`` in their brackets (lo, hi), sorted,
    and which of them are new (not repeated in their row).

    A start's first round spreads _PROBES_FIRST ends around ``guess`` (its predicted
    reach, in candidate indices); the next ones _PROBES around where the errors measured
    at lo and hi put tol (E grows about as the 4th power of the spacing); after
    _ROUNDS_BEFORE_SPLIT rounds the bracket is split evenly; every untested end once
    the bracket holds few. Exact when E grows with b; otherwise some b with
    E(a, b) <= tol < E(a, b + 1)."""
    lo_all, hi_all = lo, hi
    first = rnd == 0
    # every untested end once the bracket holds few
    few = hi - lo - 1 <= np.where(first, _PROBES_FIRST, _PROBES)
    probes = lo[:, None] + np.where(first[:, None], _FILL_FIRST, _FILL_LATER)
    rest = np.flatnonzero(~few)
    if rest.size:
        a, lo, hi, e_lo, e_hi, first = a[rest], lo[rest], hi[rest], e_lo[rest], e_hi[rest], first[rest]
        la, ha = lo - a, hi - a
        target = _predicted_reach(la, ha, e_lo, e_hi, tol)
        # bracketed: spread over a part of it (the log-linear guess is close); else as wide as at first
        width = np.log(np.maximum(ha, 1) / np.maximum(la, 1))
        spread = np.where(np.isfinite(e_lo) & np.isfinite(e_hi), np.minimum(_SPREAD, 0.25 * width), _SPREAD)
        centre = np.where(first, np.maximum(guess[rest], 1.0), target)
        logs = np.where(first[:, None], _FIRST_LOGS, _LATER_LOGS * spread[:, None])
        at = np.rint(a[:, None] + centre[:, None] * np.exp(logs))
        # guaranteed progress: split the bracket evenly
        split = rnd[rest] >= _ROUNDS_BEFORE_SPLIT
        if split.any():
            at = np.where(split[:, None], lo[:, None] + ((hi - lo)[:, None] * _SPLIT_AT) // (_PROBES + 1), at)
        probes[rest] = at
    probes = np.minimum(np.maximum(probes, (lo_all + 1)[:, None]), (hi_all - 1)[:, None])
    probes.sort(axis=1)
    valid = np.ones(probes.shape, bool)
    valid[:, 1:] = probes[:, 1:] != probes[:, :-1]
    return probes, valid


# the probes' offsets per round, _PROBES_FIRST columns (later rounds repeat their last probe)
_FIRST_LOGS = np.linspace(-_SPREAD, _SPREAD, _PROBES_FIRST)  # logs of the lengths over the guess
_LATER_LOGS = np.concatenate([np.linspace(-1.0, 1.0, _PROBES), np.ones(_PROBES_FIRST - _PROBES)])  # times the spread
_SPLIT_AT = np.minimum(np.arange(1, _PROBES_FIRST + 1), _PROBES)
_FILL_FIRST = np.arange(1, _PROBES_FIRST + 1)
_FILL_LATER = np.minimum(_FILL_FIRST, _PROBES)


def _predicted_reach(len_lo: np.ndarray, len_hi: np.ndarray, e_lo: np.ndarray, e_hi: np.ndarray,
                     tol: float) -> np.ndarray:
    """Where E = tol, as a segment length, from the lengths and errors measured at the
    bracket ends (NaN where not measured): log-linear between both, the 4th-power law
    from one; a doubling when the error measured is 0."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lo_len, hi_len = np.maximum(len_lo, 1.0), np.maximum(len_hi, 1.0)
        log_lo, log_e_lo = np.log(lo_len), np.log(e_lo)
        frac = (np.log(tol) - log_e_lo) / (np.log(e_hi) - log_e_lo)
        both = np.exp(log_lo + np.minimum(np.maximum(frac, 0.0), 1.0) * (np.log(hi_len) - log_lo))
        from_lo = np.where(e_lo > 0, lo_len * (tol / e_lo) ** 0.25, 2.0 * lo_len)
        from_hi = hi_len * (tol / e_hi) ** 0.25
        middle = 0.5 * (lo_len + hi_len)
        one = np.where(np.isfinite(e_lo), from_lo, np.where(np.isfinite(from_hi), from_hi, middle))
        out = np.where(np.isfinite(both) & (e_hi > e_lo) & (e_lo > 0), both, one)
    return np.where(np.isfinite(out), out, middle)


def _merge(prob: _Problem, keys: np.ndarray, tol: float, fixed: np.ndarray) -> np.ndarray:
    """Remove keys while every merged segment stays within tol, in rounds: each round
    measures, for every interior key, the segment that would replace its two, and
    removes every other key of each run of removable ones. Keys at the candidate
    indices ``fixed`` stay."""
    merged = np.full(keys.size, np.inf)
    dirty = np.zeros(keys.size, bool)
    dirty[1:-1] = ~np.isin(keys[1:-1], fixed)
    for _ in range(_MAX_ROUNDS):
        if keys.size <= 2:
            break
        di = np.flatnonzero(dirty)
        merged[di] = prob.segment_errors(keys[di - 1], keys[di + 1])
        dirty[:] = False
        ok = merged <= tol
        ok[0] = ok[-1] = False
        if not ok.any():
            break
        # position of each key within its run of removable keys: remove the even ones
        run_start = ok & ~np.concatenate([[False], ok[:-1]])
        run_id = np.cumsum(run_start)
        first = np.flatnonzero(run_start)
        pos = np.arange(keys.size) - first[np.maximum(run_id - 1, 0)]
        remove = ok & (pos % 2 == 0)
        ri = np.flatnonzero(remove)
        dirty[ri - 1] = True
        dirty[ri + 1] = True
        keep = ~remove
        keys, merged, dirty = keys[keep], merged[keep], dirty[keep]
        dirty[0] = dirty[-1] = False
        dirty &= ~np.isin(keys, fixed)
    return keys


def _as_channels(arr, n: int, name: str) -> np.ndarray:
    out = np.asarray(arr, dtype=float)
    if out.ndim == 1:
        out = out[:, None]
    if out.ndim != 2 or out.shape[0] != n:
        raise ValueError(f"{name} must return an array (n, c) for n = {n} times; got shape {np.shape(arr)}")
    if not np.isfinite(out).all():
        raise ValueError(f"{name} returned NaN or infinite values; the motion must be finite over the range")
    return out


def check_grid(t0: float, t1: float, samples_per_frame: int) -> np.ndarray:
    """The check grid: t0, t0 + 1/samples_per_frame, ..., and t1 (frames, increasing)."""
    n = int(np.ceil((t1 - t0) * samples_per_frame - 1e-9))
    grid = t0 + np.arange(n + 1) / samples_per_frame
    grid[-1] = t1
    return grid


def fit_keys(
    t0: float,
    t1: float,
    value_fn: Callable[[np.ndarray], np.ndarray],
    slope_fn: Callable[[np.ndarray], np.ndarray],
    tol: float,
    error_fn: ErrorFn | None = None,
    samples_per_frame: int = 8,
    candidates=None,
    float32: bool = True,
    breaks=None,
    left_slope_fn: Callable[[np.ndarray], np.ndarray] | None = None,
    margin: float | None = None,
) -> FittedKeys:
    """Few Bezier keys over frames [t0, t1] that follow a motion within ``tol``.

    value_fn(times (n,)) -> (n, c) exact values; slope_fn(times) -> (n, c) exact
    derivatives per frame. error_fn(fitted (n, c), exact (n, c)) -> (n,) error per
    sample; default: Euclidean distance over the channels (world-space distance for
    location). Rotation: ``quaternion_angle_error`` (c = 4, w x y z) or
    ``euler_angle_error(order)`` (c = 3, radians); tol is then in radians.

    The error is checked at ``samples_per_frame`` samples per frame over the whole
    range. Keys sit at integer frames (plus t0 and t1) by default; ``candidates``
    gives the allowed key times explicitly (t0 and t1 are always keys). With
    ``float32`` (default) the error is measured on the keys and handles rounded to
    float32, as an F-curve stores them.

    ``breaks``: frames inside the range where the motion's derivative jumps (a
    slerp's keys, a path's corners); each becomes a key, with the slope from the
    left given by ``left_slope_fn(times)`` (default ``slope_fn``) on its left handle.

    ``margin``: room left below tol at every check sample for the float32 arithmetic
    of Blender's own evaluation (measured: up to 2.5 float32 steps of the values);
    default with ``float32``: per sample, the error of a change of 3 float32 steps of
    the sample's largest value; else 0.

    When no set of allowed keys meets tol (a motion faster than the key spacing can
    follow), the result has a key at every allowed time there, ``within_tolerance``
    False, and says its ``max_error`` (the largest error between keys): never more keys
    than allowed times.
    """
    t0, t1 = float(t0), float(t1)
    if not (np.isfinite(t0) and np.isfinite(t1)):
        raise ValueError(f"t0 and t1 must be finite frames, got {t0}, {t1}")
    if t1 < t0:
        raise ValueError(f"the frame range is reversed: t1 = {t1} is before t0 = {t0}; swap them")
    tol = float(tol)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive number (in the units of the error), got {tol}")
    if int(samples_per_frame) != samples_per_frame or samples_per_frame < 1:
        raise ValueError(f"samples_per_frame must be an integer >= 1, got {samples_per_frame}")
    samples_per_frame = int(samples_per_frame)
    min_spacing = 1.0  # frames between keys, at least
    error_fn = distance_error if error_fn is None else error_fn
    float32 = bool(float32)

    if t1 == t0:
        v = _as_channels(value_fn(np.array([t0])), 1, "value_fn")
        s = _as_channels(slope_fn(np.array([t0])), 1, "slope_fn")
        return FittedKeys(np.array([t0]), v, s, 0.0, tol, float32)

    brk = _frames_inside(breaks, t0, t1, "breaks", strict=True)
    if candidates is not None:
        cand = _frames_inside(candidates, t0, t1, "candidates", strict=False)
    else:
        cand = np.arange(np.ceil(t0), np.floor(t1) + 1.0)
    cand = np.unique(np.concatenate([[t0, t1], cand, brk]))
    # the search checks a sub-grid (the candidates and every step-th uniform sample)
    grid, cand_grid, search = _check_samples(t0, t1, samples_per_frame, cand,
                                             max(1, samples_per_frame // _SEARCH_SPF))

    exact = _as_channels(value_fn(grid), grid.size, "value_fn")
    slopes = _as_channels(slope_fn(cand), cand.size, "slope_fn")
    if slopes.shape[1] != exact.shape[1]:
        raise ValueError(f"slope_fn gives {slopes.shape[1]} channels but value_fn gives {exact.shape[1]}")
    fixed = np.searchsorted(cand, brk)  # candidate indices that must be keys
    slopes_left = slopes
    if brk.size and left_slope_fn is not None:
        slopes_left = slopes.copy()
        left = _as_channels(left_slope_fn(brk), brk.size, "left_slope_fn")
        if left.shape[1] != slopes.shape[1]:
            raise ValueError(f"left_slope_fn gives {left.shape[1]} channels but value_fn gives {slopes.shape[1]}")
        slopes_left[fixed] = left
    error = _as_sample_error(error_fn)
    exact_cm = np.ascontiguousarray(exact.T)
    ref = np.asarray(error.reference(exact_cm), dtype=float)
    if ref.ndim != 2 or ref.shape[1] != grid.size:
        raise ValueError(f"error_fn's reference must be (k, {grid.size}) for the check grid; got {ref.shape}")
    if margin is None:
        room = _float32_room(exact_cm, error, ref) if float32 else np.zeros(grid.size)
    else:
        room = np.full(grid.size, float(margin))
    worst_room = float(room.max())
    if not (np.isfinite(worst_room) and room.min() >= 0 and worst_room < tol):
        i = int(np.argmax(room))
        raise Float32FloorError(
            f"tol = {tol:g} is not above the float32 floor {worst_room:.3g} at frame {grid[i]:g}, where values are "
            f"{np.abs(exact[i]).max():.3g} in size: F-curves cannot hold them closer; raise tol (or give margin)",
            floor=worst_room, size=float(np.abs(exact[i]).max()), frame=float(grid[i]))
    prob = _Problem(grid, ref, cand_grid, exact[cand_grid], slopes, slopes_left, error, float32, room)
    # the search checks a sub-grid (the candidates and every step-th uniform sample), with the error's
    # cheaper form if it has one; the result is checked on the full grid with the error itself
    if error.search is not None:
        sub = prob.subset(search, error.search, np.asarray(error.search.reference(exact[search].T), dtype=float))
    else:
        sub = prob if search.all() else prob.subset(search)
    # keys are candidates, so never more keys than candidates: two next to each other may be keys
    # (a key at 2 after an off-frame one at 1.5)
    min_spacing = min(min_spacing, float(np.diff(cand).min()))
    keys, seg_err, seg_bare = _solve(prob, sub, fixed, tol, min_spacing)
    left_out = None if prob.cand_sl is prob.cand_s else prob.cand_sl[keys]
    return FittedKeys(prob.cand_t[keys], prob.cand_v[keys], prob.cand_s[keys], float(seg_bare.max()), tol, float32,
                      left_out, worst_room, float(seg_err.max()))


def _check_samples(t0: float, t1: float, samples_per_frame: int, cand: np.ndarray,
                   step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The check grid (the uniform grid of ``check_grid`` and every candidate ``cand``),
    the candidates' indices in it, and the search's samples (a mask: the candidates and
    every ``step``-th uniform sample). Uniform samples that nearly coincide with a
    candidate give way to it. Keys on every whole frame of a whole-frame range (the
    default) lie on the uniform grid: then it is the check grid as it is."""
    uniform = check_grid(t0, t1, samples_per_frame)
    eps = 1e-9 * max(1.0, abs(t0), abs(t1))
    n = cand.size
    if (t0 == np.floor(t0) and t1 - t0 == n - 1 and 1.0 / samples_per_frame > 4 * eps
            and np.array_equal(cand, t0 + np.arange(n))):
        at = np.arange(uniform.size)
        return uniform, at[::samples_per_frame], (at % step == 0) | (at % samples_per_frame == 0)
    near = np.clip(np.searchsorted(cand, uniform), 1, n - 1)
    dist = np.minimum(np.abs(uniform - cand[near - 1]), np.abs(cand[near] - uniform))
    uniform_at = np.flatnonzero(dist > eps)
    uniform_kept = uniform[uniform_at]
    grid = np.union1d(cand, uniform_kept)
    cand_grid = np.searchsorted(grid, cand)
    search = np.zeros(grid.size, bool)
    search[np.searchsorted(grid, uniform_kept[uniform_at % step == 0])] = True
    search[cand_grid] = True
    return grid, cand_grid, search


def _float32_room(exact: np.ndarray, error: SampleError, ref: np.ndarray) -> np.ndarray:
    """Per check sample (N,), what Blender's float32 arithmetic may add to the error of
    float32 keys: the error ``error`` gives for a change of _BLENDER_ULPS float32 steps
    of the sample's largest value in every channel (two sign patterns); ``exact`` is the
    exact motion channel-major (c, N), ``ref`` the error's reference of it."""
    size = np.abs(exact[0])
    for row in exact[1:]:
        np.maximum(size, np.abs(row), out=size)
    step = size
    step *= _BLENDER_ULPS * float(np.finfo(np.float32).eps)
    c = exact.shape[0]
    room = np.zeros(exact.shape[1])
    for pattern in (np.ones(c), (-1.0) ** np.arange(c)):
        err = None if error.moved is None else error.moved(ref, step, pattern)
        if err is None:
            err = error.against(exact + pattern[:, None] * step, ref)
        err = np.asarray(err, dtype=float)
        if err.shape != room.shape:
            raise ValueError(f"error_fn must return one error per sample, shape {room.shape}; got {err.shape}")
        room = np.maximum(room, np.where(np.isfinite(err), err, np.inf))
    return room


def _solve(prob: _Problem, sub: _Problem, fixed: np.ndarray, tol: float,
           min_spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Key candidate indices, and the error of each segment between them with and
    without the room for float32 arithmetic (on the full check grid of ``prob``);
    ``sub``: the search's problem (a sub-grid, a cheaper error)."""
    n = prob.cand_t.size
    ends = np.concatenate([[0], fixed, [n - 1]])
    # 1. a first partition, measured at the candidate times only (cheap): local key spacing
    at_cand = np.zeros(sub.grid.size, bool)
    at_cand[sub.cand_grid] = True
    keys = _refine(sub.subset(at_cand), ends, tol, min_spacing)
    # 2. greedy furthest reach, all blocks of keys at once, checked by the search's problem
    bounds = _with_fixed(np.arange(0, keys.size, _BLOCK), keys, ends)
    keys = _sweep(sub, keys, tol, min_spacing, bounds, np.ones(bounds.size - 1, bool))
    # 3. the check on the full grid; where a segment fails there, the greedy again on the full grid
    seg_err, seg_bare = prob.segment_errors_both(keys[:-1], keys[1:])
    bad = np.flatnonzero((seg_err > tol) & _splittable(prob.cand_t, keys, min_spacing))
    if bad.size and sub is not prob:
        old = keys
        bounds, redo = _repair_blocks(keys, bad, np.searchsorted(keys, ends))
        keys = _sweep(prob, keys, tol, min_spacing, bounds, redo)
        seg_err, seg_bare = _remeasure(prob, old, keys, seg_err, seg_bare)
        bad = np.flatnonzero((seg_err > tol) & _splittable(prob.cand_t, keys, min_spacing))
    # 4. split what still fails (only when the error is not monotone in the spacing), then merge there
    if bad.size:
        old = keys
        refined = _refine(prob, keys, tol, min_spacing, seg_err)
        movable = np.union1d(np.setdiff1d(refined, keys), np.union1d(keys[bad], keys[bad + 1]))
        keys = _merge(prob, refined, tol, np.union1d(fixed, np.setdiff1d(refined, movable)))
        seg_err, seg_bare = _remeasure(prob, old, keys, seg_err, seg_bare)
    return keys, seg_err, seg_bare


def _splittable(cand_t: np.ndarray, keys: np.ndarray, min_spacing: float) -> np.ndarray:
    """For each segment between ``keys``, whether a candidate fits inside at min_spacing from both ends."""
    eps = 1e-9 * max(1.0, float(np.abs(cand_t).max()))
    lo = np.searchsorted(cand_t, cand_t[keys[:-1]] + min_spacing - eps, side="left")
    hi = np.searchsorted(cand_t, cand_t[keys[1:]] - min_spacing + eps, side="right") - 1
    return lo <= hi


def _repair_blocks(keys: np.ndarray, bad: np.ndarray, ends_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Blocks (bounds, redo) for ``_sweep`` that redo each bad segment and the
    _REPAIR_SPAN - 1 after it (overlapping ones joined), cut at the fixed keys."""
    covered = np.zeros(keys.size - 1, bool)
    covered[np.minimum((bad[:, None] + np.arange(_REPAIR_SPAN)).ravel(), keys.size - 2)] = True
    edges = np.flatnonzero(np.diff(np.concatenate([[0], covered.astype(np.int8), [0]])))
    bounds = np.unique(np.concatenate([[0, keys.size - 1], edges, ends_pos]))
    return bounds, covered[bounds[:-1]]


def _remeasure(prob: _Problem, old: np.ndarray, keys: np.ndarray, err: np.ndarray,
               bare: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment errors (with room, without) for ``keys``, kept from ``old`` where a segment is unchanged."""
    pos = np.minimum(np.searchsorted(old, keys[:-1]), old.size - 2)
    same = (old[pos] == keys[:-1]) & (old[pos + 1] == keys[1:])
    new_err, new_bare = err[pos], bare[pos]
    fresh = np.flatnonzero(~same)
    new_err[fresh], new_bare[fresh] = prob.segment_errors_both(keys[fresh], keys[fresh + 1])
    return new_err, new_bare


def _frames_inside(frames, t0: float, t1: float, name: str, strict: bool) -> np.ndarray:
    """Frames as a sorted float vector inside [t0, t1] (open interval when strict)."""
    if frames is None:
        return np.zeros(0)
    arr = np.unique(np.asarray(frames, dtype=float).ravel())
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite frames")
    if arr.size and ((arr.min() <= t0 or arr.max() >= t1) if strict else (arr.min() < t0 or arr.max() > t1)):
        where = "strictly inside" if strict else "in"
        raise ValueError(f"{name} must lie {where} the frame range [{t0}, {t1}]; got [{arr.min()}, {arr.max()}]")
    return arr


def _with_fixed(positions: np.ndarray, keys: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Block bounds: positions in ``keys`` plus those of the keys ``ends`` (sorted, unique)."""
    pos = np.clip(positions, 0, keys.size - 1)
    return np.unique(np.concatenate([pos, np.searchsorted(keys, ends)]))
