"""Sparse Bezier keys for a motion known exactly, within a tolerance.

A Blender Bezier F-curve segment from key (a, p_a) to key (b, p_b) whose handles sit
at one third of the spacing h = b - a in time, at heights p_a + h m_a / 3 and
p_b - h m_b / 3, is exactly the cubic Hermite in time with slopes m_a and m_b. Keys
that carry the exact value and slope of the motion therefore define the F-curve, and
a segment's error depends only on its two end keys. The fitter

1. splits every segment that is too far off, all at once per round, measuring at the
   candidate key times only (a cheap first partition: the local key spacing);
2. then, in blocks of 64 keys side by side, places each next key at the furthest
   candidate whose segment stays within tol on the full check grid (galloping and
   bisection, vectorized over the blocks), and redoes windows across the block ends:
   the fewest keys when shortening a segment never raises its error, within about one
   key per block otherwise;
3. a last refine and merge pass catches any segment left over. Where keys on whole
   frames cannot follow the motion within tol (a tight turn taken fast), the result
   has a key on every frame there and says its largest error: never more keys than
   allowed key times (frames), so a sparse bake never writes more than a dense one.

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
from .euler import EULER_ORDERS, from_euler
from .validation import as_parameters

DEFAULT_LOCATION_TOL = 1e-4  # scene units: 0.1 mm at metre scale
DEFAULT_ROTATION_TOL = radians(0.01)  # radians: 0.01 degree

ErrorFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

_MAX_ROUNDS = 200
_BLOCK = 64  # segments per block in the greedy sweep: larger is closer to optimal (more rounds, same samples)
_WINDOW = 16  # keys on each side of a block end that the second sweep redoes
_BLENDER_ULPS = 3.0  # float32 steps (of the largest value) Blender's evaluation may differ from exact
_MAX_PIECES = 64  # at most this many pieces per bad segment in one refinement round


# ----------------------------------------------------------------- error functions
def distance_error(fitted: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """Euclidean distance over the c channels, (n, c), (n, c) -> (n,)."""
    d = fitted - exact
    d *= d
    return np.sqrt(d.sum(axis=-1))


def quaternion_angle_error(fitted: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """Angle in radians between rotations given as quaternions (n, 4), (w, x, y, z).

    Both are normalized first (Blender normalizes a keyed quaternion before use);
    q and -q are the same rotation. 2 atan2(|vec(a* b)|, |w(a* b)|): exact for small
    and large angles alike, range [0, pi]. A zero quaternion gives NaN (never within
    any tolerance).
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        a = fitted / np.linalg.norm(fitted, axis=-1, keepdims=True)
        b = exact / np.linalg.norm(exact, axis=-1, keepdims=True)
    d = quaternion.multiply(quaternion.conjugate(a), b)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def euler_angle_error(order: str = "XYZ") -> ErrorFn:
    """Error function for Euler channels (n, 3) in radians, Blender rotation ``order``:
    the angle in radians between the rotations the fitted and exact angles make."""
    if order not in EULER_ORDERS:
        raise ValueError(f"order must be one of {EULER_ORDERS} (Blender's Euler rotation modes), got {order!r}")

    def error(fitted: np.ndarray, exact: np.ndarray) -> np.ndarray:
        return quaternion_angle_error(from_euler(fitted, order), from_euler(exact, order))

    error.__name__ = f"euler_angle_error_{order}"
    return error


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

    Channel values are kept channel-major, (c, n), so that per-sample arithmetic
    runs over long contiguous rows; error_fn still sees (n, c) arrays (views)."""

    def __init__(self, grid, exact, cand_grid, slopes, slopes_left, error_fn, float32):
        self.grid = grid
        self.exact_cm = np.ascontiguousarray(exact.T)  # (c, N)
        self.cand_grid = cand_grid  # grid index of each candidate key time
        self.cand_t = grid[cand_grid]
        self.cand_v = exact[cand_grid]  # (nC, c)
        self.cand_s = slopes  # (nC, c) outgoing
        self.cand_sl = slopes_left  # (nC, c) incoming
        self.error_fn = error_fn
        self.float32 = float32
        self.room = None  # (N,) error allowance added to each sample's error (float32 arithmetic)

    def segment_errors(self, ia: np.ndarray, ib: np.ndarray, room: bool = True) -> np.ndarray:
        """Max error over the grid samples in [cand_t[ia], cand_t[ib]] for each pair
        (m,) of candidate indices, ia < ib; the pairs may overlap. With ``room``, each
        sample's error counts with its allowance for Blender's float32 arithmetic."""
        if ia.size == 0:
            return np.zeros(0)
        gs, ge = self.cand_grid[ia], self.cand_grid[ib]
        counts = ge - gs + 1
        starts = np.cumsum(counts) - counts
        seg = np.repeat(np.arange(ia.size), counts)
        idx = np.arange(int(counts.sum())) - starts[seg] + gs[seg]
        fitted = _segment_curve(
            self.grid[idx], seg, self.cand_t[ia], self.cand_t[ib], self.cand_v[ia], self.cand_s[ia],
            self.cand_v[ib], self.cand_sl[ib], self.float32,
        )
        err = np.asarray(self.error_fn(fitted.T, np.take(self.exact_cm, idx, axis=1).T), dtype=float)
        if err.shape != idx.shape:
            raise ValueError(f"error_fn must return one error per sample, shape {idx.shape}; got {err.shape}")
        err = np.where(np.isfinite(err), err, np.inf)
        if room and self.room is not None:
            err = err + self.room[idx]
        return np.maximum.reduceat(err, starts)


def _f32(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=np.float64).astype(np.float32).astype(np.float64)


def _segment_curve(t, seg, ta, tb, p0, m0, p1, m1, float32: bool) -> np.ndarray:
    """The Bezier segments (m of them, handles at 1/3 spacing) at frames t (n,) that
    lie in segment seg (n,): channel-major (c, n). Key values and slopes are (m, c).

    With ``float32``, key and handle coordinates are rounded to float32 first, as an
    F-curve stores them, and the curve is evaluated exactly from the rounded ones
    (x(u) = t is solved to second order in the rounding)."""
    h3 = ((tb - ta) / 3.0)[:, None]
    c0, c1, c2, c3 = p0, p0 + m0 * h3, p1 - m1 * h3, p1
    if float32:
        c0, c1, c2, c3 = _f32(c0), _f32(c1), _f32(c2), _f32(c3)
        x = _f32(np.stack([ta, ta + h3[:, 0], tb - h3[:, 0], tb], axis=1))
        x0, span = x[:, 0], x[:, 3] - x[:, 0]
        d1 = (x[:, 1] - x0 - span / 3.0) / span  # handle offsets from 1/3 spacing, relative
        d2 = (x[:, 2] - x[:, 3] + span / 3.0) / span
        u = (t - x0[seg]) / span[seg]
        v = 1.0 - u
        u = np.clip(u - 3.0 * u * v * (v * d1[seg] + u * d2[seg]), 0.0, 1.0)
    else:
        u = np.clip((t - ta[seg]) / (tb - ta)[seg], 0.0, 1.0)
    # monomial coefficients in u per segment (channel-major), then Horner per sample
    coef = [c3 - c0 + 3.0 * (c1 - c2), 3.0 * (c0 - 2.0 * c1 + c2), 3.0 * (c1 - c0), c0]
    out = np.take(np.ascontiguousarray(coef[0].T), seg, axis=1)
    for c in coef[1:]:
        out *= u
        out += np.take(np.ascontiguousarray(c.T), seg, axis=1)
    return out


def _refine(prob: _Problem, keys: np.ndarray, tol: float, min_spacing: float) -> np.ndarray:
    """Split every segment whose error exceeds tol, all at once per round, until none
    does or none can be split (candidates or min_spacing leave no room)."""
    cand_t = prob.cand_t
    eps = 1e-9 * max(1.0, float(np.abs(cand_t).max()))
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
    ``redo`` gets new inner keys: from its start, the next key is the furthest
    candidate whose segment is within tol (galloping, then bisection over candidate
    indices); other blocks keep theirs. That is the fewest keys for the block when a
    segment within tol stays within tol when shortened."""
    cand_t = prob.cand_t
    eps = 1e-9 * max(1.0, float(np.abs(cand_t).max()))
    start, end = keys[bounds[:-1]], keys[bounds[1:]]
    hint = np.maximum((end - start) / np.diff(bounds), 1.0)  # mean segment, in candidate indices
    block = int(np.diff(bounds)[redo].max(initial=1))
    owner = np.clip(np.searchsorted(start, keys, side="right") - 1, 0, start.size - 1)
    kept = keys[~redo[owner]]
    pos = start.copy()
    found = [start, kept, keys[-1:]]
    active = np.flatnonzero(redo & (pos < end))
    for _ in range(4 * block + 8):
        if active.size == 0:
            break
        a, b_end = pos[active], end[active]
        step_min = np.minimum(np.searchsorted(cand_t, cand_t[a] + min_spacing - eps, side="left"), b_end)
        guess = np.clip(a + np.rint(1.5 * hint[active]).astype(np.int64), step_min, b_end)
        good = prob.segment_errors(a, guess) <= tol
        lo = np.where(good, guess, step_min)  # within tol (or the shortest step allowed)
        hi = np.where(good, b_end + 1, guess)  # beyond tol (b_end + 1: past the block end)
        # gallop: double the step while it stays within tol, then bisect
        for _ in range(8):
            g = np.flatnonzero(good & (hi - lo > 1))
            if g.size == 0:
                break
            probe = np.minimum(a[g] + 2 * (lo[g] - a[g]), hi[g] - 1)
            ok = prob.segment_errors(a[g], probe) <= tol
            lo[g] = np.where(ok, probe, lo[g])
            hi[g] = np.where(ok, hi[g], probe)
            good[g] = ok
        for _ in range(64):
            g = np.flatnonzero(hi - lo > 1)
            if g.size == 0:
                break
            mid = (lo[g] + hi[g]) // 2
            ok = prob.segment_errors(a[g], mid) <= tol
            lo[g] = np.where(ok, mid, lo[g])
            hi[g] = np.where(ok, hi[g], mid)
        # a key closer than min_spacing before the block end is not allowed: step back
        last = np.searchsorted(cand_t, cand_t[b_end] - min_spacing + eps, side="right") - 1
        nxt = np.where(lo >= b_end, b_end, np.minimum(lo, last))
        nxt = np.where(nxt < step_min, b_end, nxt)
        pos[active] = nxt
        found.append(nxt)
        active = active[nxt < b_end]
    if active.size:  # not converged (error far from monotone in the spacing): keep the old keys there
        unfinished = np.zeros(start.size, bool)
        unfinished[active] = True
        found.append(keys[unfinished[owner] & (keys > pos[owner])])
    return np.unique(np.concatenate(found))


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
    uniform = check_grid(t0, t1, samples_per_frame)
    if candidates is not None:
        cand = _frames_inside(candidates, t0, t1, "candidates", strict=False)
    else:
        cand = np.arange(np.ceil(t0), np.floor(t1) + 1.0)
    cand = np.unique(np.concatenate([[t0, t1], cand, brk]))
    # the grid holds every candidate exactly; drop uniform samples that nearly coincide with one
    eps = 1e-9 * max(1.0, abs(t0), abs(t1))
    near = np.clip(np.searchsorted(cand, uniform), 1, cand.size - 1)
    dist = np.minimum(np.abs(uniform - cand[near - 1]), np.abs(cand[near] - uniform))
    grid = np.union1d(cand, uniform[dist > eps])
    cand_grid = np.searchsorted(grid, cand)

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
    prob = _Problem(grid, exact, cand_grid, slopes, slopes_left, error_fn, float32)
    if margin is None:
        room = _float32_room(exact, error_fn) if float32 else np.zeros(grid.size)
    else:
        room = np.full(grid.size, float(margin))
    worst_room = float(room.max())
    if not (np.isfinite(worst_room) and room.min() >= 0 and worst_room < tol):
        i = int(np.argmax(room))
        raise ValueError(
            f"tol = {tol:g} is not above the float32 floor {worst_room:.3g} at frame {grid[i]:g}, where values are "
            f"{np.abs(exact[i]).max():.3g} in size: F-curves cannot hold them closer; raise tol (or give margin)"
        )
    prob.room = room
    # keys are candidates, so never more keys than candidates: two next to each other may be keys
    # (a key at 2 after an off-frame one at 1.5)
    min_spacing = min(min_spacing, float(np.diff(cand).min()))
    keys, seg_err = _solve(prob, fixed, tol, min_spacing)


    max_error = float(prob.segment_errors(keys[:-1], keys[1:], room=False).max())
    left_out = None if prob.cand_sl is prob.cand_s else prob.cand_sl[keys]
    return FittedKeys(prob.cand_t[keys], prob.cand_v[keys], prob.cand_s[keys], max_error, tol, float32, left_out,
                      worst_room, float(seg_err.max()))


def _float32_room(exact: np.ndarray, error_fn: ErrorFn) -> np.ndarray:
    """Per check sample (N,), what Blender's float32 arithmetic may add to the error of
    float32 keys: the error ``error_fn`` gives for a change of _BLENDER_ULPS float32
    steps of the sample's largest value in every channel (two sign patterns)."""
    step = _BLENDER_ULPS * float(np.finfo(np.float32).eps) * np.abs(exact).max(axis=1, keepdims=True)
    c = exact.shape[1]
    room = np.zeros(exact.shape[0])
    for pattern in (np.ones(c), (-1.0) ** np.arange(c)):
        err = np.asarray(error_fn(exact + step * pattern, exact), dtype=float)
        if err.shape != room.shape:
            raise ValueError(f"error_fn must return one error per sample, shape {room.shape}; got {err.shape}")
        room = np.maximum(room, np.where(np.isfinite(err), err, np.inf))
    return room


def _solve(prob: _Problem, fixed: np.ndarray, tol: float, min_spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Key candidate indices and the error of each segment between them."""
    n = prob.cand_t.size
    ends = np.concatenate([[0], fixed, [n - 1]])
    # 1. a first partition, measured at the candidate times only (cheap): local key spacing
    coarse = _Problem(prob.cand_t, prob.cand_v, np.arange(n), prob.cand_s, prob.cand_sl, prob.error_fn, prob.float32)
    coarse.room = None if prob.room is None else prob.room[prob.cand_grid]
    keys = _refine(coarse, ends, tol, min_spacing)
    # 2. greedy furthest reach on the full check grid, all blocks of keys at once
    bounds = _with_fixed(np.arange(0, keys.size, _BLOCK), keys, ends)
    starts = keys[bounds]
    keys = _sweep(prob, keys, tol, min_spacing, bounds, np.ones(bounds.size - 1, bool))
    # again in windows across the block ends, where the first sweep had to stop
    inner = np.searchsorted(keys, np.setdiff1d(starts, ends))
    if inner.size:
        w = _WINDOW
        cuts = np.stack([inner - w, inner + w], 1).ravel()
        bounds = _with_fixed(cuts, keys, ends)
        # a block is redone when it starts inside some window [p - w, p + w)
        first = np.searchsorted(inner + w, bounds[:-1], side="right")
        window = first < inner.size
        window[window] = inner[first[window]] - w <= bounds[:-1][window]
        keys = _sweep(prob, keys, tol, min_spacing, bounds, window)
    # 3. the check; split what still fails (only when the error is not monotone in the spacing)
    seg_err = prob.segment_errors(keys[:-1], keys[1:])
    if (seg_err > tol).any():
        keys = _merge(prob, _refine(prob, keys, tol, min_spacing), tol, fixed)
        seg_err = prob.segment_errors(keys[:-1], keys[1:])
    return keys, seg_err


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
