"""The canonical curve form: piecewise (rational) Bezier over breakpoints.

Every curve type in ``addon.core`` is built onto this one form; evaluation,
derivatives, segment lookup, splitting and transforms live here once.

Segment i covers t in [t_i, t_{i+1}] and is a degree-p Bezier in the local
parameter u = (t - t_i) / (t_{i+1} - t_i), with Euclidean control points
(m, p+1, d) and, when rational, weights (m, p+1).
"""

from __future__ import annotations

from bisect import bisect_right
from math import comb, isfinite

import numpy as np

from .arclength import ArcLengthTable
from .bernstein import de_casteljau_split, elevate, monomial_coefficients
from .validation import as_increasing, as_parameters, check_finite

EXTRAPOLATE = ("raise", "clamp", "extend")

# Parameters per block of the evaluation loop: a block's temporaries (a few arrays of
# _BLOCK floats) stay in the L2 cache; the Python loop runs once per block, not per point.
_BLOCK = 8192
# Below this many parameters the lookup bisects (no bucket table to build) and sorted
# input takes no path of its own.
_SMALL = 64
_NUMBERS = (float, int, np.float64)  # exact types the scalar fast path takes (not bool)


def _check_extrapolate(mode: str) -> str:
    if mode not in EXTRAPOLATE:
        raise ValueError(f"extrapolate must be one of {EXTRAPOLATE}, got {mode!r}")
    return mode


def _bernstein(p: int, u: np.ndarray) -> np.ndarray:
    """Bernstein basis of degree p at u, shape u.shape + (p+1,)."""
    k = np.arange(p + 1)
    c = np.array([comb(p, int(i)) for i in k], dtype=float)
    uu = np.asarray(u, dtype=float)[..., None]
    return c * uu**k * (1.0 - uu) ** (p - k)


def _pchip_local_handles(s: np.ndarray, t: np.ndarray, cyclic: bool) -> np.ndarray:
    """Per segment, the Bezier coefficients (m, 4) of the old local parameter u as a cubic
    in the new local v: the PCHIP map s -> t (scipy's slopes; periodic if cyclic)."""
    h = np.diff(s)
    delta = np.diff(t) / h  # all > 0
    m = h.size
    d = np.empty(m + 1)
    if m == 1:
        d[:] = delta[0]
    else:
        w1 = 2 * h[1:] + h[:-1]
        w2 = h[1:] + 2 * h[:-1]
        d[1:-1] = (w1 + w2) / (w1 / delta[:-1] + w2 / delta[1:])
        if cyclic:
            w1, w2 = 2 * h[0] + h[-1], h[0] + 2 * h[-1]
            d[0] = d[-1] = (w1 + w2) / (w1 / delta[-1] + w2 / delta[0])
        else:
            d[0] = max(((2 * h[0] + h[1]) * delta[0] - h[0] * delta[1]) / (h[0] + h[1]), 0.0)
            d[-1] = max(((2 * h[-1] + h[-2]) * delta[-1] - h[-1] * delta[-2]) / (h[-1] + h[-2]), 0.0)
    # du/dv at the segment's ends: dt/ds * (s span) / (t span)
    g0 = d[:-1] / delta
    g1 = d[1:] / delta
    return np.stack([np.zeros(m), g0 / 3.0, 1.0 - g1 / 3.0, np.ones(m)], axis=1)


def _non_decreasing(t: np.ndarray) -> bool:
    """Whether the 1-D t never decreases (a strided sample first: random input fails it
    at once)."""
    if t.size < 2:
        return True
    step = t[:: max(1, t.size // 64)]
    return bool((step[1:] >= step[:-1]).all() and (t[1:] >= t[:-1]).all())


def _gather(seg: np.ndarray):
    """``pick`` for ``_horner``: a per-segment row's values at segments seg."""
    return lambda values: values[seg]


def _horner(table: np.ndarray, pick, u: np.ndarray) -> np.ndarray:
    """One coordinate by Horner's rule: table (q+1, m) monomial coefficients, highest
    power first; ``pick`` maps a per-segment row (m,) to its values at the n points
    (``_gather`` or the sorted path's repeat); u (n,). Each step multiplies by u and adds
    (the same two roundings, in the same order, for every path that evaluates the curve)."""
    acc = pick(table[0])
    for row in table[1:]:
        acc *= u
        acc += pick(row)
    return acc


class PiecewiseBezier:
    """A piecewise Bezier curve in d dimensions, rational when weights differ.

    Parameters
    ----------
    breakpoints : (m+1,) strictly increasing parameters t_0 < ... < t_m.
    control_points : (m, p+1, d) Euclidean Bezier control points per segment.
    weights : optional (m, p+1) positive weights; None (or all equal) is polynomial.
    cyclic : the curve is closed; parameters wrap modulo the domain length.
    scalar : the curve is a scalar channel (d == 1) built from 1-D input.
    extrapolate : what an open curve does at t outside its domain (a relative excess
        of 1e-12 always counts as the end): "raise" (``ValueError``, the default),
        "clamp" (the end point; derivatives zero outside) or "extend" (the end
        segments' polynomials, or rational functions, continued). Cyclic curves wrap.
        Every curve type has the attribute ``extrapolate`` (settable) and takes
        ``extrapolate=`` on each call to override it.

    >>> line = PiecewiseBezier([0.0, 1.0], [[[0.0, 0.0], [1.0, 2.0]]])  # one linear segment
    >>> line.extrapolate = "extend"
    >>> line([-1.0, 2.0]).tolist()
    [[-1.0, -2.0], [2.0, 4.0]]
    >>> line(2.0, extrapolate="clamp").tolist()
    [1.0, 2.0]
    """

    def __init__(
        self,
        breakpoints,
        control_points,
        weights=None,
        cyclic: bool = False,
        scalar: bool = False,
        extrapolate: str = "raise",
    ):
        breaks = np.array(breakpoints, dtype=float)
        ctrl = np.array(control_points, dtype=float)
        if ctrl.ndim != 3:
            raise ValueError(f"control_points: expected shape (segments, degree+1, dim), got {ctrl.shape}")
        m, p1, d = ctrl.shape
        if m < 1 or p1 < 2 or d < 1:
            raise ValueError(f"control_points: need >= 1 segment of degree >= 1, got shape {ctrl.shape}")
        if breaks.shape != (m + 1,):
            raise ValueError(f"breakpoints: expected {m + 1} values for {m} segments, got shape {breaks.shape}")
        check_finite(breaks, "breakpoints")
        check_finite(ctrl, "control_points")
        spans = np.diff(breaks)
        if not (spans > 0).all():
            raise ValueError("breakpoints must be strictly increasing")
        total = breaks[-1] - breaks[0]
        if not np.isfinite(total) or spans.min() < 1e-12 * total:
            i = int(np.argmin(spans))
            raise ValueError(
                f"segment {i} spans {spans[i]:.3g} of a domain of length {total:.3g}: parameters closer than "
                "1e-12 of the domain cannot be told apart; merge the nearly equal knots or times"
            )
        w = None
        if weights is not None:
            w = np.array(weights, dtype=float)
            if w.shape != (m, p1):
                raise ValueError(f"weights: expected shape {(m, p1)}, got {w.shape}")
            check_finite(w, "weights")
            if (w <= 0).any():
                raise ValueError("weights must be positive")
            if np.all(w == w.flat[0]):
                w = None
        self._setup(breaks, ctrl, w, cyclic, scalar, extrapolate)

    def _setup(self, breaks: np.ndarray, ctrl: np.ndarray, w: np.ndarray | None, cyclic: bool, scalar: bool,
               extrapolate: str, spans: np.ndarray | None = None) -> None:
        """Set the fields from checked arrays the curve owns: breaks (m+1,), ctrl
        (m, p+1, d), weights (m, p+1) or None (``spans``: np.diff(breaks) when known).
        The monomial coefficients are made on first evaluation (``_coefficients``)."""
        self._breaks = breaks
        self._ctrl = ctrl
        self._weights = w
        self.cyclic = bool(cyclic)
        self.scalar = bool(scalar) and ctrl.shape[2] == 1
        self.extrapolate = extrapolate
        self._inv_h = 1.0 / (np.diff(breaks) if spans is None else spans)
        self._homog = ctrl if w is None else np.concatenate([ctrl * w[..., None], w[..., None]], axis=-1)
        # Monomial coefficients per derivative order, highest power first, each (m, D)
        self._coef: dict[int, list[np.ndarray]] = {}
        self._tables: dict[int, np.ndarray] = {}
        self._inner = breaks[1:-1]
        self._finder: tuple | None = None
        self._scalar_data: tuple | None = None

    # ----------------------------------------------------------------- access
    @property
    def extrapolate(self) -> str:
        """"raise", "clamp" or "extend": the open curve's rule outside its domain."""
        return self._extrapolate

    @extrapolate.setter
    def extrapolate(self, mode: str) -> None:
        self._extrapolate = _check_extrapolate(mode)

    @property
    def breakpoints(self) -> np.ndarray:
        """Breakpoints (m+1,): segment i covers [breakpoints[i], breakpoints[i+1]]."""
        return self._breaks.copy()

    @property
    def control_points(self) -> np.ndarray:
        """Euclidean Bezier control points per segment, (m, p+1, d)."""
        return self._ctrl.copy()

    @property
    def weights(self) -> np.ndarray | None:
        """Weights (m, p+1), or None for a polynomial curve."""
        return None if self._weights is None else self._weights.copy()

    @property
    def degree(self) -> int:
        return self._ctrl.shape[1] - 1

    @property
    def dim(self) -> int:
        return self._ctrl.shape[2]

    @property
    def n_segments(self) -> int:
        return self._ctrl.shape[0]

    @property
    def is_rational(self) -> bool:
        return self._weights is not None

    @property
    def domain(self) -> tuple[float, float]:
        """(t_start, t_end) of the parameter."""
        return float(self._breaks[0]), float(self._breaks[-1])

    def __repr__(self) -> str:
        kind = "rational " if self.is_rational else ""
        return (
            f"<{type(self).__name__}: {self.n_segments} {kind}segments of degree {self.degree}, "
            f"dim {self.dim}, domain {self.domain}{', cyclic' if self.cyclic else ''}>"
        )

    def __eq__(self, other) -> bool:
        """Equal in value: the same breakpoints, control points, weights, cyclic, scalar
        and extrapolate (whatever the subclass that built them)."""
        if not isinstance(other, PiecewiseBezier):
            return NotImplemented
        if (self.cyclic, self.scalar, self._extrapolate) != (other.cyclic, other.scalar, other._extrapolate):
            return False
        if (self._weights is None) != (other._weights is None):
            return False
        return (
            np.array_equal(self._breaks, other._breaks)
            and np.array_equal(self._ctrl, other._ctrl)
            and (self._weights is None or np.array_equal(self._weights, other._weights))
        )

    __hash__ = None  # mutable (extrapolate) and compared by value

    # ----------------------------------------------------------------- lookup
    def segment_index(self, t, extrapolate: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Segment index (int array) and local parameter u for each t.

        u lies in [0, 1], except with extrapolate="extend" outside the domain (then the
        end segment with u < 0 or u > 1). See the class for ``extrapolate`` (default:
        the curve's own). Cyclic curves wrap t modulo the domain length.
        """
        seg, u, _ = self._locate(t, extrapolate)
        return seg, u

    def _locate(self, t, extrapolate: str | None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Segment, local u and (clamp only) the mask of t beyond the domain, else None;
        each of t's shape."""
        shape, tl, tr, outside = self._prepare(t, extrapolate)
        seg = self._segments(tl)
        u = (tr - self._breaks[seg]) * self._inv_h[seg]
        return seg.reshape(shape), u.reshape(shape), None if outside is None else outside.reshape(shape)

    def _prepare(self, t, extrapolate: str | None):
        """t's shape and, flat: the parameter for the lookup (inside the domain), the one
        for u (differs only with "extend" outside the domain) and the clamp mask (or None).

        Checks and raises as ``_locate`` documents (finite t; "raise" outside the domain)."""
        mode = self._extrapolate if extrapolate is None else _check_extrapolate(extrapolate)
        t = as_parameters(t)
        shape = t.shape
        t = t.ravel()
        a, b = self._breaks[0], self._breaks[-1]
        outside = None
        raw = None
        if self.cyclic:
            t = a + np.mod(t - a, b - a)
        elif t.size:
            lo, hi = t.min(), t.max()
            if lo < a or hi > b:
                slack = 1e-12 * max(b - a, abs(a), abs(b))
                if mode == "raise":
                    if lo < a - slack or hi > b + slack:
                        raise ValueError(
                            f"t must lie in the domain [{a}, {b}] of this open curve; got values in "
                            f"[{lo}, {hi}] (extrapolate='clamp' or 'extend' allows that)"
                        )
                elif mode == "clamp":
                    outside = (t < a - slack) | (t > b + slack)
                else:
                    raw = np.where((t < a - slack) | (t > b + slack), t, np.clip(t, a, b))
                t = np.clip(t, a, b)
        return shape, t, (t if raw is None else raw), outside

    def _segments(self, t: np.ndarray) -> np.ndarray:
        """Segment index of each t (flat, inside the domain): the number of interior
        breakpoints <= t, as ``searchsorted`` gives it, found by the fastest exact way."""
        seg = self._sorted_segments(t)
        if seg is not None:
            return seg
        if t.size <= _BLOCK:
            return self._find(t)
        return np.concatenate([self._find(t[i : i + _BLOCK]) for i in range(0, t.size, _BLOCK)])

    def _sorted_segments(self, t: np.ndarray) -> np.ndarray | None:
        """``_segments`` of a non-decreasing t (how animation samples); None for other t,
        or too few for this to pay."""
        bounds = self._sorted_bounds(t)
        return None if bounds is None else np.repeat(np.arange(self.n_segments), np.diff(bounds))

    def _sorted_bounds(self, t: np.ndarray) -> np.ndarray | None:
        """For a non-decreasing t: where each segment's run of t starts, and n at the end
        (m+1,), from where each interior breakpoint falls among the t; else None."""
        n = t.size
        if n < max(_SMALL, self.n_segments) or not _non_decreasing(t):
            return None
        return np.concatenate([[0], np.searchsorted(t, self._inner, side="left"), [n]])

    def _find(self, t: np.ndarray) -> np.ndarray:
        """``_segments`` for any order of t: a bucket table over the domain, then at most
        a few exact comparisons with the breakpoints; ``searchsorted`` for a few t (no
        table to build) and when clustered breakpoints would need more comparisons."""
        finder = None if t.size < _SMALL else self._segment_finder()
        if finder is None:
            return np.searchsorted(self._inner, t, side="right")
        steps, last, scale, first, nxt = finder
        x = t - self._breaks[0]
        x *= scale
        bucket = x.astype(np.intp)
        np.minimum(bucket, last, out=bucket)
        seg = first[bucket]
        for _ in range(steps):
            seg += t >= nxt[seg]
        return seg

    def _segment_finder(self) -> tuple | None:
        """(steps, last bucket, scale, first segment per bucket, next breakpoint per segment),
        built once; None when the breakpoints cluster so much that a bisection is cheaper.

        Bucket k holds the t with int((t - t_0) * scale) == k (the last bucket also those
        beyond). That map is non-decreasing in t, so each t lies in a segment from the
        first one whose breakpoint is in or after its bucket, at most ``steps`` further
        (the most interior breakpoints any bucket holds): the result equals
        ``searchsorted`` exactly, whatever the rounding of the bucket map."""
        if self._finder is None:
            m = self.n_segments
            a, b = self._breaks[0], self._breaks[-1]
            best = None
            for per in (1, 2, 4, 8):
                k = per * m
                scale = k / (b - a)
                buckets = np.minimum(((self._inner - a) * scale).astype(np.intp), k - 1)
                steps = int(np.bincount(buckets, minlength=k).max()) if m > 1 else 0
                if best is None or steps < best[0]:
                    best = (steps, k, scale, buckets)
                if steps <= 1:
                    break
            steps, k, scale, buckets = best
            if steps > 3:
                self._finder = (None,)
            else:
                first = np.searchsorted(buckets, np.arange(k), side="left")
                self._finder = (steps, k - 1, scale, first, np.append(self._inner, np.inf))
        return None if self._finder[0] is None else self._finder

    # ------------------------------------------------------------- evaluation
    def _coefficients(self, order: int) -> list[np.ndarray]:
        """Monomial coefficients (highest first) of the order-th u-derivative."""
        if order not in self._coef:
            if order == 0:  # Horner-ready: made once, on first use (a read that only builds pays none)
                self._coef[0] = monomial_coefficients(self._homog)[::-1]
                return self._coef[0]
            prev = self._coefficients(order - 1)
            q = len(prev) - 1  # degree of the previous derivative
            self._coef[order] = [c * (q - k) for k, c in enumerate(prev[:-1])] if q > 0 else [prev[0] * 0.0]
        return self._coef[order]

    def _table(self, order: int) -> np.ndarray:
        """``_coefficients(order)`` as one array (q+1, D, m): for each power and coordinate a
        contiguous row over the segments, so one Horner step is a gather and two
        contiguous ufunc passes."""
        if order not in self._tables:
            self._tables[order] = np.ascontiguousarray(np.stack(self._coefficients(order)).transpose(0, 2, 1))
        return self._tables[order]

    def _homogeneous(self, seg: np.ndarray, u: np.ndarray, order: int) -> np.ndarray:
        """order-th t-derivative of the homogeneous numerator, shape u.shape + (D,)."""
        seg, flat = seg.ravel(), u.ravel()
        table = self._table(order)
        out = np.empty((flat.size, table.shape[1]))
        for i in range(0, flat.size, _BLOCK):
            s, uu, o = seg[i : i + _BLOCK], flat[i : i + _BLOCK], out[i : i + _BLOCK]
            scale = self._inv_h[s] ** order if order else None
            for j in range(table.shape[1]):
                acc = _horner(table[:, j], _gather(s), uu)
                if scale is not None:
                    acc *= scale
                o[:, j] = acc
        return out.reshape(u.shape + (table.shape[1],))

    def __call__(self, t, extrapolate: str | None = None) -> np.ndarray:
        """Points on the curve, shape t.shape + (d,); t.shape for a scalar channel.

        Outside the domain of an open curve: ``extrapolate`` "raise" (``ValueError``),
        "clamp" (the end point) or "extend" (the end segment continued); None takes
        the curve's ``extrapolate`` attribute (default "raise").
        """
        return self._shaped(self.evaluate(t, extrapolate))

    def evaluate(self, t, extrapolate: str | None = None) -> np.ndarray:
        """Points on the curve, shape t.shape + (d,) always (a scalar channel keeps d = 1)."""
        if type(t) in _NUMBERS:
            point = self._evaluate_number(float(t), extrapolate)
            if point is not None:
                return point
        shape, tl, tr, _ = self._prepare(t, extrapolate)
        n = tl.size
        table = self._table(0)
        dim = self.dim
        out = np.empty((n, dim))
        for i, pick in self._blocks(tl):
            u = tr[i : i + _BLOCK] - pick(self._breaks)
            u *= pick(self._inv_h)
            o = out[i : i + _BLOCK]
            if self._weights is None:
                for j in range(dim):
                    o[:, j] = _horner(table[:, j], pick, u)
            else:
                w = _horner(table[:, dim], pick, u)
                for j in range(dim):
                    np.divide(_horner(table[:, j], pick, u), w, out=o[:, j])
        return out.reshape(shape + (dim,))

    def _blocks(self, tl: np.ndarray):
        """(start, pick) per block of _BLOCK parameters of the flat tl (inside the domain):
        ``pick`` maps a per-segment row (m,) to its values at the block's parameters (a
        gather; for sorted tl, each segment's values repeated over its run)."""
        n = tl.size
        bounds = self._sorted_bounds(tl)
        for i in range(0, n, _BLOCK):
            if bounds is None:
                yield i, _gather(self._find(tl[i : i + _BLOCK]))
                continue
            lo, hi = np.searchsorted(bounds, [i, min(i + _BLOCK, n) - 1], side="right") - 1
            runs = np.diff(np.clip(bounds[lo : hi + 2], i, i + _BLOCK))

            def pick(values, lo=lo, hi=hi, runs=runs):
                return np.repeat(values[lo : hi + 1], runs)
            yield i, pick

    def _evaluate_number(self, t: float, extrapolate: str | None) -> np.ndarray | None:
        """``evaluate`` of one Python number in plain float arithmetic (the same IEEE
        operations as the array path, so the same bits); None leaves the cases that
        raise to the array path, which words the error."""
        mode = self._extrapolate if extrapolate is None else _check_extrapolate(extrapolate)
        if not isfinite(t):
            return None
        if self._scalar_data is None:
            self._scalar_data = (self._breaks.tolist(), self._inv_h.tolist())
        breaks, inv_h = self._scalar_data
        a, b = breaks[0], breaks[-1]
        raw = t
        if self.cyclic:
            t = raw = a + (t - a) % (b - a)
        elif t < a or t > b:
            slack = 1e-12 * max(b - a, abs(a), abs(b))
            beyond = t < a - slack or t > b + slack
            if beyond and mode == "raise":
                return None
            t = min(max(t, a), b)
            if not (beyond and mode == "extend"):
                raw = t
        seg = min(max(bisect_right(breaks, t) - 1, 0), len(inv_h) - 1)
        u = (raw - breaks[seg]) * inv_h[seg]
        coef = self._table(0)[:, :, seg].tolist()  # (p+1, D)
        acc = coef[0]
        for c in coef[1:]:
            acc = [x * u + y for x, y in zip(acc, c)]
        if self._weights is not None:
            w = acc[-1]
            acc = [x / w for x in acc[:-1]]
        return np.array(acc)

    def _shaped(self, values: np.ndarray) -> np.ndarray:
        """The public shape: the trailing (1,) dropped for a scalar channel."""
        return values[..., 0] if self.scalar else values

    def derivative(self, t, order: int = 1, extrapolate: str | None = None) -> np.ndarray:
        """order-th derivative with respect to t, shape t.shape + (d,) (t.shape for a
        scalar channel).

        Polynomial curves give zeros above their degree; rational curves use the
        Leibniz rule on the homogeneous numerator. order 0 is the point itself.
        ``extrapolate`` as in ``__call__``: "clamp" gives zero derivatives outside the
        domain, "extend" the end segment's.
        """
        return self._shaped(self.evaluate_derivative(t, order, extrapolate))

    def evaluate_derivative(self, t, order: int = 1, extrapolate: str | None = None) -> np.ndarray:
        """``derivative`` with the shape t.shape + (d,) always."""
        if int(order) != order or order < 0:
            raise ValueError(f"order must be a non-negative integer, got {order}")
        order = int(order)
        seg, u, outside = self._locate(t, extrapolate)
        out = self._derivative_at(seg, u, order)
        if outside is not None and order > 0 and outside.any():
            out[outside] = 0.0
        return out

    def _derivative_at(self, seg: np.ndarray, u: np.ndarray, order: int) -> np.ndarray:
        if self._weights is None:
            return self._homogeneous(seg, u, order)
        derivs = [self._homogeneous(seg, u, k) for k in range(order + 1)]
        w = [dk[..., -1:] for dk in derivs]
        pts: list[np.ndarray] = []
        for k in range(order + 1):
            acc = derivs[k][..., :-1].copy()
            for i in range(1, k + 1):
                acc -= comb(k, i) * w[i] * pts[k - i]
            pts.append(acc / w[0])
        return pts[order]

    def point_and_derivative(self, t) -> tuple[np.ndarray, np.ndarray]:
        """curve(t) and curve.derivative(t), each t.shape + (d,), from one segment lookup
        (polynomial curves: one Horner pass carries the derivative along)."""
        if self._weights is not None:
            return self.evaluate(t), self.evaluate_derivative(t)
        shape, tl, tr, outside = self._prepare(t, None)
        table = self._table(0)
        p = np.empty((tl.size, table.shape[1]))
        d = np.empty_like(p)
        for i, pick in self._blocks(tl):  # as ``evaluate``: sorted t takes no gathers
            inv_h = pick(self._inv_h)
            uu = tr[i : i + _BLOCK] - pick(self._breaks)
            uu *= inv_h
            for j in range(table.shape[1]):
                pj = pick(table[0, j])
                dj = np.zeros_like(pj)
                for row in table[1:, j]:
                    dj *= uu
                    dj += pj
                    pj *= uu
                    pj += pick(row)
                dj *= inv_h
                p[i : i + _BLOCK, j] = pj
                d[i : i + _BLOCK, j] = dj
        p, d = p.reshape(shape + (-1,)), d.reshape(shape + (-1,))
        if outside is not None and outside.any():
            d[outside] = 0.0
        return p, d

    def speed(self, t) -> np.ndarray:
        """|C'(t)|, shape t.shape: the integrand of arc length."""
        return np.linalg.norm(self.evaluate_derivative(t, 1), axis=-1)

    speed.bezier_form_speed = True  # arclength's exact fast path applies (a subclass's own speed has no mark)

    def arclength(self, tol: float = 1e-10):
        """The arc-length table (``ArcLengthTable``) at relative tolerance ``tol``, built once
        per tol and cached: ``.length``, ``.s(t)``, ``.t(s)``."""
        cache = self.__dict__.setdefault("_arclength_tables", {})
        key = float(tol)
        if key not in cache:
            cache[key] = ArcLengthTable(self, key)
        return cache[key]

    def length(self, tol: float = 1e-10) -> float:
        """Total arc length over the domain, to relative tolerance ``tol``."""
        return self.arclength(tol).length

    # ------------------------------------------------------------- operations
    def _with(self, breaks, ctrl, weights, cyclic=None) -> PiecewiseBezier:
        return PiecewiseBezier(
            breaks,
            ctrl,
            weights,
            cyclic=self.cyclic if cyclic is None else cyclic,
            scalar=self.scalar,
            extrapolate=self._extrapolate,
        )

    def _homog_weights(self) -> np.ndarray:
        return np.ones(self._ctrl.shape[:2]) if self._weights is None else self._weights

    def split(self, t: float) -> tuple[PiecewiseBezier, PiecewiseBezier]:
        """Two open curves: [t_start, t] and [t, t_end], same parameterization, exact."""
        if self.cyclic:
            raise ValueError("split() needs an open curve; a cyclic curve has no ends to split between")
        a, b = self.domain
        t = float(as_parameters(t))
        if not a < t < b:
            raise ValueError(f"split parameter must lie strictly inside the domain ({a}, {b}); got {t}")
        seg, u = self.segment_index(t)
        seg, u = int(seg), float(u)
        w = self._homog_weights()
        if u == 0.0:  # exactly at a breakpoint
            lo_c, hi_c = self._ctrl[:seg], self._ctrl[seg:]
            lo_w, hi_w = w[:seg], w[seg:]
            lo_b, hi_b = self._breaks[: seg + 1], self._breaks[seg:]
        else:
            hom = np.concatenate([self._ctrl[seg] * w[seg][:, None], w[seg][:, None]], axis=-1)
            left, right = de_casteljau_split(hom, u)
            lw, rw = left[:, -1], right[:, -1]
            lc, rc = left[:, :-1] / lw[:, None], right[:, :-1] / rw[:, None]
            lo_c = np.concatenate([self._ctrl[:seg], lc[None]])
            hi_c = np.concatenate([rc[None], self._ctrl[seg + 1 :]])
            lo_w = np.concatenate([w[:seg], lw[None]])
            hi_w = np.concatenate([rw[None], w[seg + 1 :]])
            lo_b = np.concatenate([self._breaks[: seg + 1], [t]])
            hi_b = np.concatenate([[t], self._breaks[seg + 1 :]])
        rational = self._weights is not None
        return (
            self._with(lo_b, lo_c, lo_w if rational else None),
            self._with(hi_b, hi_c, hi_w if rational else None),
        )

    def transformed(self, matrix, offset=None) -> PiecewiseBezier:
        """The curve under the affine map x -> A x + b (exact, rational or not).

        ``matrix`` is (d, d) with optional ``offset`` (d,), or a homogeneous
        (d+1, d+1) affine matrix (for example a Blender ``matrix_world``, d = 3).
        """
        mat = np.asarray(matrix, dtype=float)
        d = self.dim
        if mat.shape == (d + 1, d + 1):
            if offset is not None:
                raise ValueError("give either a homogeneous matrix or a linear matrix with an offset")
            if not np.allclose(mat[d, :d], 0.0) or mat[d, d] == 0:
                raise ValueError("the homogeneous matrix must be affine (last row 0 ... 0 1)")
            lin, off = mat[:d, :d] / mat[d, d], mat[:d, d] / mat[d, d]
        elif mat.shape == (d, d):
            lin = mat
            off = np.zeros(d) if offset is None else np.asarray(offset, dtype=float)
            if off.size != d:
                raise ValueError(f"offset: expected {d} coordinates, got shape {off.shape}")
            off = off.reshape(d)
        else:
            raise ValueError(f"matrix: expected shape {(d, d)} or {(d + 1, d + 1)}, got {mat.shape}")
        check_finite(lin, "matrix")
        check_finite(off, "offset")
        return self._with(self._breaks, self._ctrl @ lin.T + off, self._weights)

    def reversed(self) -> PiecewiseBezier:
        """The same curve traversed backwards over the same domain."""
        a, b = self.domain
        w = None if self._weights is None else self._weights[::-1, ::-1]
        return self._with(a + b - self._breaks[::-1], self._ctrl[::-1, ::-1], w)

    def reparameterized(self, breakpoints, smooth: bool = False) -> PiecewiseBezier:
        """The same path over new breakpoints (m+1,): breakpoint i moves to breakpoints[i].

        smooth=False maps time linearly on each segment (same segments, same degree), so
        the velocity jumps at joints where the span ratios change. smooth=True maps it
        by a C1 monotone cubic (PCHIP, as scipy's ``PchipInterpolator``, of the new
        breakpoints to the old; periodic for a cyclic curve), so a C1 curve stays C1;
        exact, each segment composed with that cubic: the degree triples.

        >>> curve = PiecewiseBezier([0.0, 1.0, 2.0], [[[0.0], [1.0]], [[1.0], [3.0]]])  # a polyline
        >>> smooth = curve.reparameterized([0.0, 1.0, 4.0], smooth=True)
        >>> smooth([0.0, 1.0, 4.0]).round(12).tolist()  # breakpoints land where asked
        [[0.0], [1.0], [3.0]]
        >>> smooth.degree
        3
        """
        if not smooth:
            return self._with(breakpoints, self._ctrl, self._weights)
        new = as_increasing(breakpoints, "breakpoints", self.n_segments + 1)
        g = _pchip_local_handles(new, self._breaks, self.cyclic)  # (m, 4) Bezier of u_old(v)
        p = self.degree
        n = 3 * p
        # interior Chebyshev nodes; the end control points are the old ones exactly
        v = 0.5 - 0.5 * np.cos(np.pi * np.arange(1, n) / n)
        bv = _bernstein(n, v)  # (n-1, n+1)
        u = np.einsum("mk,jk->mj", g, _bernstein(3, v))  # u_old at the nodes, (m, n-1)
        bu = _bernstein(p, u)  # (m, n-1, p+1)
        homog = np.concatenate([self._ctrl * self._homog_weights()[..., None], self._homog_weights()[..., None]], -1)
        vals = np.einsum("mjk,mkd->mjd", bu, homog)
        first, last = homog[:, 0], homog[:, -1]
        rhs = vals - bv[None, :, :1] * first[:, None] - bv[None, :, -1:] * last[:, None]
        inner = np.einsum("ij,mjd->mid", np.linalg.inv(bv[:, 1:-1]), rhs)
        out = np.concatenate([first[:, None], inner, last[:, None]], axis=1)
        w = out[..., -1]
        return self._with(new, out[..., :-1] / w[..., None], w if self.is_rational else None)

    def elevated(self, degree: int) -> PiecewiseBezier:
        """The same curve with every segment raised to ``degree`` (exact)."""
        if degree == self.degree:
            return self
        hom = np.concatenate([self._ctrl * self._homog_weights()[..., None], self._homog_weights()[..., None]], -1)
        up = elevate(hom, degree)
        w = up[..., -1]
        return self._with(self._breaks, up[..., :-1] / w[..., None], w if self.is_rational else None)

    def to_blender_handles(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points, left handles, right handles (k, d) of a Blender Bezier spline.

        Needs a polynomial curve of degree <= 3 (raised to cubic). Blender runs each
        segment over a unit parameter; the shape is exact, the timing is Blender's.
        Open curves give m+1 points (outer handles mirrored), cyclic curves m.
        """
        if self.is_rational:
            raise ValueError("a rational curve has no exact Blender Bezier form; sample it or use NURBS")
        if self.degree > 3:
            raise ValueError(f"degree {self.degree} has no exact cubic Bezier form")
        c = self.elevated(3)._ctrl
        pts = np.concatenate([c[:, 0], c[-1:, 3]])
        right = np.concatenate([c[:, 1], 2 * c[-1:, 3] - c[-1:, 2]])
        left = np.concatenate([2 * c[:1, 0] - c[:1, 1], c[:, 2]])
        if self.cyclic:
            left[0] = c[-1, 2]
            return pts[:-1], left[:-1], right[:-1]
        return pts, left, right

    @staticmethod
    def concatenate(curves, tol: float = 1e-9) -> PiecewiseBezier:
        """Join open curves end to end (each must start where the previous ends,
        within ``tol`` times the size of the curves). Degrees are raised to the
        highest; each curve keeps its parameter span, shifted to follow the last.
        """
        curves = list(curves)
        if not curves:
            raise ValueError("concatenate needs at least one curve")
        if any(c.cyclic for c in curves):
            raise ValueError("cyclic curves cannot be joined end to end")
        d = curves[0].dim
        if any(c.dim != d for c in curves):
            raise ValueError("all curves must have the same dimension")
        p = max(c.degree for c in curves)
        size = max(float(np.ptp(c._ctrl.reshape(-1, d), axis=0).max()) for c in curves) or 1.0
        ups = [c.elevated(p) for c in curves]
        for i in range(1, len(ups)):
            gap = np.linalg.norm(ups[i - 1]._ctrl[-1, -1] - ups[i]._ctrl[0, 0])
            if gap > tol * size:
                raise ValueError(f"curve {i} starts {gap:.3g} away from where curve {i - 1} ends")
        breaks = [ups[0]._breaks]
        for c in ups[1:]:
            shift = breaks[-1][-1] - c._breaks[0]  # 0 when the spans already follow (no rounding)
            breaks.append(c._breaks[1:] + shift if shift else c._breaks[1:])
        rational = any(c.is_rational for c in ups)
        w = np.concatenate([c._homog_weights() for c in ups]) if rational else None
        return PiecewiseBezier(
            np.concatenate(breaks), np.concatenate([c._ctrl for c in ups]), w, scalar=curves[0].scalar
        )
