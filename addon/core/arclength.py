"""Arc length: a table s(t) built once by adaptive Gauss-Legendre quadrature, and its inverse t(s).

Works on anything with the *speed protocol*:

- ``domain`` -> (a, b), the parameter range;
- ``breakpoints`` -> 1-D array of parameters where the speed may be non-smooth
  (integration panels start there);
- ``speed(t)`` -> |dC/dt|, vectorized, shape t.shape (for rotation curves: angular speed);
- optional ``cyclic`` (bool).

The speed should be smooth between breakpoints: a kink elsewhere is found by halving
panels around it (more panels; accuracy still near ``tol``). ``PiecewiseBezier`` has all four, and the table uses an
exact fast path for it (|C'|^2 as a polynomial per segment, no segment search, panel
edges at cusps; polynomial degree <= 5, rational degree <= 3); any other object (and
higher degrees) goes through ``speed(t)`` alone. Units: s is in the curve's length
units (radians for angular speed), t in the curve's parameter units.
"""

from __future__ import annotations

import numpy as np

from .validation import as_parameters

__all__ = ["ArcLengthCurve", "ArcLengthTable", "equal_arc_parameters", "points_at_distances"]

_EPS = np.finfo(float).eps
_GL_ORDER = 8  # Gauss-Legendre nodes per panel
_GUESS_DEGREE = 8  # degree of the per-panel Chebyshev interpolant of t(s)
_MAX_LEVELS = 60  # panel halvings at most (a cusp needs about log2(1 / tol) of them)
_NEWTON_RTOL = 1e-13  # inverse residual, relative to the panel's length
_MAX_PANELS = 1 << 16  # panels in a table at most: beyond, accept the pending ones (``converged`` False)
_STALL_RATIO = 16.0  # a halving that shrinks the relative error estimate less than this much stalls
_NOISE_REL = 1e-6  # a stalled panel is accepted as noise-limited only below this relative error
_NOISE_COUNT = 16  # ... and only when at least this many panels stall at the same level
_PINCH_REACH = 1e-2  # a minimum of |C'|^2 this close to a segment end (either side) may pinch it
_PEAK_GRID = np.linspace(0.0, 1.0, 9)  # where a segment's largest |C'|^2 is sampled
_SLACK = 1e-12  # relative excess of s (or t) beyond its range that is clamped, not rejected

_GL_X, _GL_W = np.polynomial.legendre.leggauss(_GL_ORDER)
_GL_X = 0.5 * (_GL_X + 1.0)  # nodes on [0, 1]
_GL_W = 0.5 * _GL_W
_CHEB_X = 0.5 * (1.0 - np.cos(np.pi * np.arange(_GUESS_DEGREE + 1) / _GUESS_DEGREE))  # on [0, 1], ends included
# Gauss nodes leave the outer (1 - x_last) of a panel unseen: a kink there is missed by a panel
# and by its halves alike (both integrate the same extended polynomial), so the two estimates
# agree while both are wrong. The values at the panel's ends, against the extrapolation of the
# Gauss interpolant, bound what lies there: (1 - x_last) / 2 times the mismatch. Used through the
# speed protocol only: the exact Bezier path puts panel edges at its kinks (``dips``).
_GL_END_X = np.array([0.0, 1.0])
_GL_ENDS = np.polynomial.polynomial.polyvander(_GL_END_X, _GL_ORDER - 1) @ np.linalg.inv(
    np.polynomial.polynomial.polyvander(_GL_X, _GL_ORDER - 1)
)  # (2, k): the Gauss-node interpolant's value at x = 0 and x = 1
_GL_X_ENDS = np.concatenate([_GL_X, _GL_END_X])
# A curve's own protocol speed takes its right end a hair inside (1 - 2^-40): a panel that
# ends at a breakpoint then sees its own segment's speed, not the next one's (``speed(t)``
# at a joint is the right side's), so a speed that jumps at the joints (slerp) is not
# halved towards each of them. (Not the modelled Bezier fallback, whose results stay.)
_GL_END_X_IN = np.array([0.0, 1.0 - 2.0**-40])
_GL_ENDS_IN = np.polynomial.polynomial.polyvander(_GL_END_X_IN, _GL_ORDER - 1) @ np.linalg.inv(
    np.polynomial.polynomial.polyvander(_GL_X, _GL_ORDER - 1)
)
_GL_X_ENDS_IN = np.concatenate([_GL_X, _GL_END_X_IN])
_GL_BLIND = 0.5 * (1.0 - _GL_X[-1])  # a kink's divergence grows at least linearly from it


def _integration_matrix(x: np.ndarray) -> np.ndarray:
    """Q (k, k): integral from 0 to x_j of the polynomial interpolating values f_k at x_k
    is sum_k Q[j, k] f_k (x on [0, 1])."""
    cheb = np.polynomial.chebyshev
    lagrange = np.linalg.inv(cheb.chebvander(2 * x - 1, x.size - 1))  # column k: coefficients of l_k
    return 0.5 * cheb.chebval(2 * x - 1, cheb.chebint(lagrange, lbnd=-1)).T


_CHEB_INT = _integration_matrix(_CHEB_X)


def _differentiation_matrix(x: np.ndarray) -> np.ndarray:
    """D (k, k): the derivative at x_j of the polynomial interpolating values f_k at x_k is
    sum_k D[j, k] f_k (x on [0, 1])."""
    cheb = np.polynomial.chebyshev
    lagrange = np.linalg.inv(cheb.chebvander(2 * x - 1, x.size - 1))
    return 2.0 * cheb.chebval(2 * x - 1, cheb.chebder(lagrange)).T


_CHEB_DIFF = _differentiation_matrix(_CHEB_X)


# ----------------------------------------------------------------- polynomial helpers
def _polymul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of polynomials with ascending coefficients along the last axis (batched)."""
    out = np.zeros(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]) + (a.shape[-1] + b.shape[-1] - 1,))
    for i in range(a.shape[-1]):
        out[..., i : i + b.shape[-1]] += a[..., i : i + 1] * b
    return out


def _polyder(a: np.ndarray) -> np.ndarray:
    """Derivative of ascending coefficients along axis -2 (shape (..., k, D))."""
    k = np.arange(1, a.shape[-2], dtype=float)[:, None]
    return a[..., 1:, :] * k


def _taylor_shift(coef: np.ndarray, u0: np.ndarray, du: np.ndarray) -> np.ndarray:
    """Ascending coefficients (P, K+1) of q(u0 + du x) in x, given those of q(u)."""
    c = coef.copy()
    k = c.shape[1] - 1
    for i in range(k):
        for j in range(k - 1, i - 1, -1):
            c[:, j] += u0 * c[:, j + 1]
    return c * du[:, None] ** np.arange(k + 1)


def _horner(cols: list[np.ndarray], x: np.ndarray) -> np.ndarray:
    """Evaluate with coefficient columns, highest power first (each broadcast against x)."""
    if len(cols) == 1:
        return np.broadcast_to(cols[0], np.broadcast_shapes(cols[0].shape, x.shape)).copy()
    acc = cols[0] * x
    acc += cols[1]
    for c in cols[2:]:
        acc *= x
        acc += c
    return acc


def _horner_gathered(rows: np.ndarray, p: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Polynomials of panels p (n,) at x (m, n), from coefficient rows (K+1, P) highest first
    (the long axis last: numpy's inner loops run over the targets)."""
    acc = rows[0][p] * x if rows.shape[0] > 1 else np.broadcast_to(rows[0][p], x.shape).copy()
    for k in range(1, rows.shape[0]):
        acc += rows[k][p]
        if k < rows.shape[0] - 1:
            acc *= x
    return acc


def _horner_and_slope(rows: np.ndarray, xs: np.ndarray, n_p: int) -> tuple[np.ndarray, np.ndarray]:
    """Values and x-derivatives (k, P) of every panel's polynomial (rows (K+1, P), highest
    first) at the local nodes xs (k, 1)."""
    val = np.broadcast_to(rows[0], (xs.shape[0], n_p)).copy()
    der = np.zeros_like(val)
    for c in rows[1:]:
        der *= xs
        der += val
        val *= xs
        val += c
    return val, der


def _column(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    return a.reshape(a.shape + (1,) * (x.ndim - a.ndim))


# ----------------------------------------------------------------------- speed kernels
# A kernel gives g(x) = W * speed(lo + W x) on panels [lo, lo + W], x in [0, 1], so that a
# panel's length is the integral of g over [0, 1]. ``panel_data`` builds per-panel arrays and
# ``g`` evaluates them (rows (N,), x (N,) or (N, k)); ``tables`` lays them out by coefficient
# for ``g_at`` (targets in panels p at x (m, n)) and ``slope_at`` (g, g' at nodes of every panel).
class _ProtocolKernel:
    """Through ``curve.speed(t)`` only: any object with the speed protocol."""

    def __init__(self, curve, modelled: bool = False):
        self.curve = curve
        self.modelled = modelled  # a float64 speed of our own (no noise floor to detect)

    def panel_data(self, lo, width, seg):
        return (lo, width)

    @staticmethod
    def noise(width, seg, data, vals):
        """Unknown for a protocol curve: taken as 1e3 eps times the largest speed seen."""
        return None

    @staticmethod
    def tables(data):
        """Per-panel data laid out for ``g_at`` (gathers of 1-D arrays)."""
        return data

    def slope_at(self, tables, x, n_p):
        """g at the local nodes x (k,) of every panel, (k, P), and g' (k, P) there from the
        interpolant through them (at the Chebyshev nodes of the inverse's guess; else None).

        The slope lets the inverse take a Newton step unverified when its error bound,
        max|g'| dx^2 / 2 with twice the largest |g'| at the nodes for max|g'|, is well within
        its tolerance: one speed evaluation per target instead of two. Not for the modelled
        fallback of a Bezier curve (its speed dips towards a cusp, where the interpolant's
        slope says little).
        """
        g = self.g_at(tables, np.arange(n_p), np.repeat(x[:, None], n_p, axis=1))
        if self.modelled or x.shape != _CHEB_X.shape or not np.array_equal(x, _CHEB_X):
            return g, None
        return g, _CHEB_DIFF @ g

    def g_at(self, tables, p, x):
        """g at local x (m, n) of panels p (n,)."""
        lo, width = tables[0][p], tables[1][p]
        val = np.asarray(self.curve.speed(lo + width * x), dtype=float)
        if val.shape != x.shape:
            raise ValueError(f"curve.speed(t) must return the shape of t, {x.shape}; got {val.shape}")
        return width * val

    def g(self, rows, x):
        lo, width = (_column(a, x) for a in rows)
        val = np.asarray(self.curve.speed(lo + width * x), dtype=float)
        if val.shape != np.shape(x):
            raise ValueError(f"curve.speed(t) must return the shape of t, {np.shape(x)}; got {val.shape}")
        return width * val


class _BezierKernel:
    """Exact fast path for PiecewiseBezier: |dC/du|^2 as a polynomial per segment.

    Polynomial segments: speed = sqrt(q(u)) / h. Rational: with homogeneous numerator
    A(u) and weight w(u), C' = (A' w - A w') / w^2, so speed = sqrt(|A' w - A w'|^2) / (w^2 h).
    """

    def __init__(self, curve):
        from .bernstein import bernstein_to_monomial

        ctrl = curve.control_points  # (m, p+1, d)
        weights = curve.weights
        p = ctrl.shape[1] - 1
        conv = bernstein_to_monomial(p)
        self.breaks = curve.breakpoints
        self.h = np.diff(self.breaks)
        if weights is None:
            d1 = _polyder(np.einsum("ki,mid->mkd", conv, ctrl))  # (m, p, d) ascending
            self.num = sum(_polymul(d1[..., j], d1[..., j]) for j in range(d1.shape[-1]))
            self.den = None
        else:
            hom = np.einsum("ki,mid->mkd", conv, ctrl * weights[..., None])
            w = np.einsum("ki,mi->mk", conv, weights)[..., None]
            dh, dw = _polyder(hom), _polyder(w)
            cross = [_polymul(dh[..., j], w[..., 0]) - _polymul(hom[..., j], dw[..., 0]) for j in range(hom.shape[-1])]
            self.num = sum(_polymul(c, c) for c in cross)
            self.den = w[..., 0]
            self.wmin = weights.min(axis=1)  # w(u) >= the smallest weight (convex hull)
        self.q_err = 16 * _EPS * np.abs(self.num).sum(axis=1)

    def noise(self, width, seg, data, vals):
        """Rounding noise of each panel's Gauss-Legendre sum (P,), from the values g (P, k).

        |dC/du|^2 evaluated by Horner has an absolute error E of about eps times the sum of
        its segment coefficients' magnitudes; its square root then errs by
        min(sqrt(E), E / (2 g)), which matters only near zeros of the speed (cusps,
        coincident control points). Rational: w(u)^2 >= the smallest weight squared.
        """
        err = (self.q_err[seg] * (width / self.h[seg]) ** 2)[:, None]
        w2 = 1.0 if self.den is None else (self.wmin[seg] ** 2)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            per_node = np.fmin(np.sqrt(err), err / (2.0 * w2 * vals))  # fmin: 0 / 0 gives 0
        return (per_node @ _GL_W) / (w2 if np.ndim(w2) == 0 else w2[:, 0])

    def dips(self) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and parameter t of each deep minimum of |dC/du|^2: cusps and
        near-cusps inside segments (the speed below 1e-3 of the segment's largest), and
        pinched ends (a minimum within 1e-2 of an end, on either side of it, with the end's
        speed below 1e-2 of the largest but above the rounding noise; an exact zero there,
        coincident control points, is a smooth stop, unless |C'| / |u - end| is pinched
        there in turn). Panel edges there, graded towards
        them, keep the speed's structure (sqrt(a u^2 + b), b tiny) at panel boundaries,
        where quadrature converges: Gauss nodes see nothing of a kink or a pinch within a
        panel's outer 2 %, so a panel and its halves would miss it alike."""
        q = self.num  # (m, K+1) ascending
        k = q.shape[1] - 1
        if k < 2:
            return np.zeros(0, int), np.zeros(0)
        dq = q[:, 1:] * np.arange(1, k + 1)  # (m, k) ascending, degree k-1
        lead = dq[:, -1]
        scale = np.abs(dq).max(axis=1)
        ok = np.abs(lead) > 1e-12 * scale
        if not ok.any():
            return np.zeros(0, int), np.zeros(0)
        seg = np.flatnonzero(ok)
        if k == 2:
            roots = (-dq[seg, 0] / dq[seg, 1])[:, None]
        else:
            comp = np.zeros((seg.size, k - 1, k - 1))
            comp[:, 1:, :-1] = np.eye(k - 2)
            comp[:, :, -1] = -dq[seg, :-1] / lead[seg, None]
            roots = np.linalg.eigvals(comp)
        real = np.abs(roots.imag) <= 1e-9
        u = roots.real
        rows, cols = np.nonzero(real & (u > -_PINCH_REACH) & (u < 1 + _PINCH_REACH))
        seg_r, u_r = seg[rows], u[rows, cols]
        inside = (u_r > 1e-9) & (u_r < 1 - 1e-9)
        u_r = np.where(inside, u_r, np.clip(np.round(u_r), 0.0, 1.0))  # a pinched end: the end itself
        q_at = np.polynomial.polynomial.polyval(u_r, q[seg_r].T, tensor=False)
        # the segment's largest |C'|^2, from a few samples (its ends among them)
        peak = np.maximum(np.polynomial.polynomial.polyval(_PEAK_GRID, q[seg_r].T).max(axis=1), 0.0)
        stop = ~inside & (q_at <= self.q_err[seg_r])
        deep = np.where(inside, q_at <= 1e-6 * peak, (q_at <= 1e-4 * peak) & ~stop)
        if stop.any():
            # a stop: the speed is |u - e| sqrt(r(u)) with r = q / (u - e)^2, and r may be
            # pinched at the end e (r(e) = q''(e) / 2 tiny against r's largest)
            i, kk, g = np.flatnonzero(stop), np.arange(2, k + 1), _PEAK_GRID[1:-1]
            qs, us = q[seg_r[i]], u_r[i]
            r_end = np.polynomial.polynomial.polyval(us, (0.5 * qs[:, 2:] * kk * (kk - 1)).T, tensor=False)
            r_peak = (np.polynomial.polynomial.polyval(g, qs.T) / (g - us[:, None]) ** 2).max(axis=1)
            deep[i] = r_end <= 1e-4 * np.maximum(r_peak, 0.0)
        return seg_r[deep], self.breaks[seg_r[deep]] + u_r[deep] * self.h[seg_r[deep]]

    def panel_data(self, lo, width, seg):
        u0 = (lo - self.breaks[seg]) / self.h[seg]
        du = width / self.h[seg]
        num = _taylor_shift(self.num[seg], u0, du) * (width / self.h[seg])[:, None] ** 2
        data = [num[:, ::-1].copy()]
        if self.den is not None:
            data.append(_taylor_shift(self.den[seg], u0, du)[:, ::-1].copy())
        return tuple(data)

    def g(self, rows, x):
        val = _horner([_column(c, x) for c in rows[0].T], x)
        np.maximum(val, 0.0, out=val)
        np.sqrt(val, out=val)
        if len(rows) > 1:
            w = _horner([_column(c, x) for c in rows[1].T], x)
            val = val / (w * w)
        return val

    @staticmethod
    def tables(data):
        """Per-panel coefficients as rows (K+1, P), highest power first, for ``g_at``."""
        return tuple(np.ascontiguousarray(a.T) for a in data)

    @staticmethod
    def g_at(tables, p, x):
        """g at local x (m, n) of panels p (n,): Horner on gathered coefficient columns."""
        acc = _horner_gathered(tables[0], p, x)
        np.maximum(acc, 0.0, out=acc)
        np.sqrt(acc, out=acc)
        if len(tables) > 1:
            w = _horner_gathered(tables[1], p, x)
            acc /= w * w
        return acc

    @staticmethod
    def slope_at(tables, x, n_p):
        """g and g' at the local nodes x (k,) of every panel, each (k, P)."""
        xs = x[:, None]
        val, der = _horner_and_slope(tables[0], xs, n_p)
        root = np.sqrt(np.maximum(val, 0.0))
        with np.errstate(invalid="ignore", divide="ignore"):
            droot = np.where(root > 0, 0.5 * der / root, 0.0)
        if len(tables) == 1:
            return root, droot
        w, dw = _horner_and_slope(tables[1], xs, n_p)
        return root / (w * w), droot / (w * w) - 2.0 * root * dw / (w * w * w)



def _is_bezier_form(curve) -> bool:
    """A ``PiecewiseBezier`` whose speed is its own (not overridden): known by the mark on its
    ``speed`` method, so this module needs no import of ``piecewise`` (which imports it)."""
    return bool(getattr(getattr(type(curve), "speed", None), "bezier_form_speed", False))


def _kernel_for(curve):
    if _is_bezier_form(curve):
        # |C'|^2 in the monomial basis squares the conditioning of the derivative: exact to
        # about 1e-15 up to these degrees (measured), beyond them speed(t) is more accurate
        if curve.degree <= (3 if curve.is_rational else 5):
            return _BezierKernel(curve)
    return _ProtocolKernel(curve)


# ------------------------------------------------------------------------ the table
class ArcLengthTable:
    """Arc length s(t) of a curve and its inverse t(s), built once and reused.

    >>> from addon.core import NURBS
    >>> w = 0.5 ** 0.5  # the exact unit circle: 9 points, degree 2
    >>> circle = NURBS([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], 2,
    ...                [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], [1, w, 1, w, 1, w, 1, w, 1])
    >>> table = circle.arclength()
    >>> round(table.length, 12), round(float(table.t(table.length / 4)), 12)  # a quarter of the way
    (6.28318530718, 1.0)

    Parameters
    ----------
    curve : anything with the speed protocol (see the module docstring).
    tol : relative tolerance of the length, in (0, 1); default 1e-10. Each panel is
        halved until two Gauss-Legendre estimates (the panel, its two halves) agree to
        ``tol`` of the panel's length (or to ``tol * 1e-2`` of its share of the total,
        for panels of near-zero speed); the halves' estimate is kept. Values below about
        1e-14 act as 1e-14 (rounding).

    Noise and limits
    ----------------
    A speed that is smooth only to its rounding (values computed in float32, sampled
    through F-curves: relative noise of 1e-7 or so) cannot meet a tolerance below its
    noise: halving no longer shrinks the two estimates' difference. Such panels are
    detected and accepted: a panel stops being refined when its error estimate and its
    sibling's shrank less than 16-fold in each of the last two halvings (a smooth panel's
    shrinks about 65,000-fold; at a kink only one side stalls, so kinks are still
    refined) while already below 1e-6 of the panel's length, and when at least 16
    panels do so at once (noise is everywhere; a near-cusp stalls a panel or two). This
    applies to speeds through the protocol: the exact ``PiecewiseBezier`` path models
    its own rounding. The length is then as
    accurate as the noise allows (float32 noise: about 1e-8 relative), ``converged`` is
    False and ``noise_limited`` True. Work is capped as well: at most 60 halvings of a
    panel and 65,536 panels (plus 16 per initial panel), so a table costs at most about
    two million speed evaluations (0.2 s for a numpy speed of a cubic curve); panels
    still pending at the cap are accepted (``converged`` False).

    Attributes
    ----------
    length : total arc length L (float, >= 0).
    domain : (a, b) of the curve's parameter.
    cyclic : whether the curve is closed.
    panel_t, panel_s : (P+1,) parameters of the integration panels and the arc length at
        each (a cumulative table; the curve's breakpoints are among ``panel_t``).
    converged : False if some panels were accepted before meeting ``tol``: at a noise
        floor of the speed or at the work limits (see above); the length is then the
        best estimate reached.
    noise_limited : True if some panels stopped at a noise floor of the speed.
    error_estimate : sum over the panels of the difference between their two estimates
        when accepted (length units): an upper estimate of the length's error (for
        converged smooth panels far above the true error, which is that of the kept,
        finer estimate); compare ``error_estimate / length`` with ``tol``.

    Range rules
    -----------
    ``s(t)``: open curves take t in [a, b] (an excess of 1e-12 relative is clamped, more
    raises ``ValueError``); cyclic curves take any t and count whole turns, so
    s(t + (b - a)) = s(t) + L. NaN or infinite t raises ``ValueError``.

    ``t(s)``: s in [0, L] (an excess of 1e-12 * L is clamped to the end); negative s,
    s > L, NaN or infinity raise ``ValueError``, except with ``wrap=True`` on a cyclic
    curve, where any finite s is taken modulo L. s = 0 gives a and s = L gives b exactly.
    A zero-length curve builds a table (length 0, s(t) = 0) but cannot be inverted:
    ``t(s)`` raises ``ValueError``.
    """

    def __init__(self, curve, tol: float = 1e-10):
        try:
            tol = float(tol)
        except (TypeError, ValueError):
            raise ValueError(f"tol must be a number in (0, 1), got {tol!r}") from None
        if not 0.0 < tol < 1.0:
            raise ValueError(f"tol must lie in (0, 1) (a relative tolerance, e.g. 1e-10), got {tol}")
        for attr in ("domain", "breakpoints", "speed"):
            if not hasattr(curve, attr):
                raise ValueError(
                    f"{type(curve).__name__} has no '{attr}': an arc-length table needs domain, breakpoints "
                    "and speed(t)"
                )
        a, b = (float(v) for v in curve.domain)
        if not (np.isfinite(a) and np.isfinite(b) and a < b):
            raise ValueError(f"curve.domain must be finite with start < end, got {curve.domain}")
        self.curve = curve
        self.tol = tol
        self.domain = (a, b)
        self.cyclic = bool(getattr(curve, "cyclic", False))
        self._kernel = _kernel_for(curve)
        breaks = np.asarray(curve.breakpoints, dtype=float).ravel()
        self._dip_edges = np.zeros(0)
        if isinstance(self._kernel, _BezierKernel):
            # panel edges at the speed's deep dips inside segments, graded towards them
            dseg, dips = self._kernel.dips()
            self._dip_edges = np.concatenate([dips, self._graded(dseg, dips)])
        self._dip_edges = np.concatenate([self._dip_edges, self._weight_edges()])
        self._build(breaks)
        self._check_with_chords(breaks)
        if self._dip_edges.size and self._rounding > max(0.1 * tol, 1e-13) * self.length:
            # |C'|^2 near a flat dip (a speed zero of higher order, a near-cusp) is rounding
            # noise of the coefficients: measure there through speed(t), |C'| itself
            self._kernel = _ProtocolKernel(curve, modelled=True)
            self._build(breaks)

    # ------------------------------------------------------------------ build
    def _build(self, breaks: np.ndarray) -> None:
        a, b = self.domain
        if not np.isfinite(breaks).all():
            raise ValueError("curve.breakpoints must be finite numbers")
        edges = np.unique(np.concatenate([[a, b], breaks[(breaks > a) & (breaks < b)], self._dip_edges]))
        if isinstance(self._kernel, _BezierKernel):
            seg = np.clip(np.searchsorted(self._kernel.breaks, edges[:-1], side="right") - 1, 0, None)
        else:
            seg = np.zeros(edges.size - 1, dtype=int)
        lo, width = edges[:-1], np.diff(edges)
        whole, _, vmax, _ = self._integrate(lo, width, seg)
        self._vmax = vmax  # the largest speed seen: the noise scale of a protocol curve
        done_lo, done_w, done_seg, done_len, done_noise = [], [], [], [], []
        span = b - a
        tiny = 64 * _EPS * max(span, abs(a), abs(b))
        rtol = max(self.tol, 50 * _EPS)
        self.converged = True
        self.noise_limited = False
        error = 0.0  # sum of |whole - halves| over accepted panels
        done_total = 0.0
        n_done = 0
        max_panels = _MAX_PANELS + 16 * lo.size
        # the exact kernel's rounding is modelled (``noise``); a protocol speed may be noisier
        detect_noise = isinstance(self._kernel, _ProtocolKernel) and not self._kernel.modelled
        self._rounding = 0.0  # the modelled rounding noise of the accepted panels' estimates
        parent_rel = np.full(lo.size, np.inf)  # the parent's relative error estimate
        parent_stalled = np.zeros(lo.size, dtype=bool)  # both the parent and its sibling stalled
        paired = False  # pending panels are [left halves..., right halves...] of their parents
        for level in range(_MAX_LEVELS + 1):
            half = 0.5 * width
            parts, noise, _, blind = self._integrate(
                np.concatenate([lo, lo + half]), np.concatenate([half, width - half]), np.concatenate([seg, seg]),
                isinstance(self._kernel, _ProtocolKernel),
            )
            left, right = parts[: lo.size], parts[lo.size :]
            halves = left + right
            total = done_total + float(halves.sum())
            # below the rounding noise of the two estimates, halving cannot make them agree better
            noise = 4 * (noise[: lo.size] + noise[lo.size :])
            share = 1e-2 * self.tol * total * width / span
            err = np.maximum(np.abs(whole - halves), blind[: lo.size] + blind[lo.size :])
            met = (err <= np.maximum(rtol * halves, share) + noise) | (half <= tiny)
            ok = met.copy()
            # a noise floor: the error estimate of a panel and of its sibling no longer shrinks
            # with halving (a smooth panel's drops 2^16-fold; a kink stalls one side only),
            # twice running, while already below 1e-6 of the panel's length
            if detect_noise:
                scale = np.maximum(halves, 100 * share)
                with np.errstate(invalid="ignore", divide="ignore"):
                    rel = err / scale
                stalled = rel * _STALL_RATIO >= parent_rel
                if paired:
                    m = lo.size // 2
                    stalled = np.tile(stalled[:m] & stalled[m:], 2)
                else:
                    stalled[:] = False
                floor = ~ok & stalled & parent_stalled & (rel <= _NOISE_REL)
                # noise is everywhere at once; a near-kink stalls a panel or two: many stalls are noise
                if np.count_nonzero(floor) >= _NOISE_COUNT:
                    self.noise_limited = True
                    self.converged = False
                    ok |= floor
            n_next = n_done + 2 * int(ok.sum()) + 4 * int((~ok).sum())
            if level == _MAX_LEVELS or n_next > max_panels:
                self.converged = self.converged and bool(ok.all())
                ok[:] = True
            error += float(err[ok].sum())
            done_lo += [lo[ok], (lo + half)[ok]]
            done_w += [half[ok], (width - half)[ok]]
            done_seg += [seg[ok], seg[ok]]
            done_len += [left[ok], right[ok]]
            self._rounding += 0.25 * float(noise[ok].sum())
            unmet = np.where(met[ok], 0.0, err[ok])  # the error left in panels accepted short of tol
            done_noise += [unmet, unmet]
            done_total += float(halves[ok].sum())
            n_done += 2 * int(ok.sum())
            more = ~ok
            if not more.any():
                break
            lo = np.concatenate([lo[more], (lo + half)[more]])
            width = np.concatenate([half[more], (width - half)[more]])
            seg = np.concatenate([seg[more], seg[more]])
            whole = np.concatenate([left[more], right[more]])
            if detect_noise:
                parent_rel = np.tile(rel[more], 2)
                parent_stalled = np.tile(stalled[more], 2)
            paired = True
        self.error_estimate = error
        plo, pw, pseg, plen, pnoise = (np.concatenate(x) for x in (done_lo, done_w, done_seg, done_len, done_noise))
        order = np.argsort(plo, kind="stable")
        plo, pw, pseg, plen = plo[order], pw[order], pseg[order], plen[order]
        self._lo, self._w, self._len = plo, pw, plen
        # t(s) cannot resolve s below a panel's own error (a noisy speed): Newton stops there
        self._newton_floor = pnoise[order]
        self._data = self._kernel.panel_data(plo, pw, pseg)
        self._tables = self._kernel.tables(self._data)
        self.panel_s = np.concatenate([[0.0], np.cumsum(plen)])
        self.panel_t = np.concatenate([plo, [b]])
        self.length = float(self.panel_s[-1])
        self._guess = self._build_guess()

    def _weight_edges(self, step: float = 0.125, samples: int = 256) -> np.ndarray:
        """Panel edges inside rational segments wherever the weight function w(t) has
        changed by a factor exp(step) since the last edge: the speed of a rational curve
        varies on the scale on which w does, which can be far below a segment (extreme
        weights), so each panel then sees a gently varying integrand."""
        curve = self.curve
        if not (_is_bezier_form(curve) and curve.is_rational):
            return np.zeros(0)
        from .bernstein import bernstein_basis

        u = np.linspace(0.0, 1.0, samples + 1)
        w = curve.weights @ bernstein_basis(curve.degree, u).T  # (m, samples + 1), positive
        var = np.concatenate([np.zeros((w.shape[0], 1)), np.cumsum(np.abs(np.diff(np.log(w), axis=1)), axis=1)], 1)
        counts = np.floor(var[:, -1] / step).astype(int)
        if counts.sum() == 0:
            return np.zeros(0)
        seg = np.repeat(np.arange(w.shape[0]), counts)
        level = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + 1) * step
        # invert each row's (monotone) variation: rows stacked with an offset keep one sorted array
        offset = np.arange(w.shape[0])[:, None] * (var[:, -1:].max() + 1.0)
        flat = (var + offset).ravel()
        pos = np.clip(np.searchsorted(flat, level + offset[seg, 0]), 1, flat.size - 1)
        lo_v, hi_v = flat[pos - 1], flat[pos]
        frac = np.where(hi_v > lo_v, (level + offset[seg, 0] - lo_v) / np.where(hi_v > lo_v, hi_v - lo_v, 1.0), 0.0)
        uu = u[(pos - 1) % (samples + 1)] + frac * (u[1] - u[0])
        b = curve.breakpoints
        return b[seg] + np.clip(uu, 0.0, 1.0) * (b[seg + 1] - b[seg])

    def _check_with_chords(self, breaks: np.ndarray, chords: int = 16, rounds: int = 8) -> None:
        """A lower bound that catches what quadrature can miss on rational curves: a narrow
        speed peak (an extreme weight) that both Gauss-Legendre estimates of a panel step
        over. The chords of a panel can never be longer than its arc; where they are, the
        panel is cut into ``chords`` pieces and the table rebuilt (a few rounds at most)."""
        curve = self.curve
        if not (_is_bezier_form(curve) and curve.is_rational):
            return
        x = np.linspace(0.0, 1.0, chords + 1)
        for _ in range(rounds):
            t = self._lo[:, None] + self._w[:, None] * x
            pts = curve.evaluate(np.minimum(t, self.domain[1]))
            chord = np.linalg.norm(np.diff(pts, axis=1), axis=-1).sum(axis=1)
            short = chord > self._len + max(self.tol, 1e-13) * max(self.length, float(chord.sum())) / self._len.size
            if not short.any():
                return
            cuts = (self._lo[short, None] + self._w[short, None] * x[1:-1]).ravel()
            self._dip_edges = np.concatenate([self._dip_edges, cuts])
            self._build(breaks)
        self.converged = False

    def _graded(self, seg: np.ndarray, dips: np.ndarray) -> np.ndarray:
        """Panel edges closing in geometrically on each dip (halving the distance, down to
        about ``tol`` of its segment): a near-cusp's speed has structure at a scale far
        below a panel (sqrt(a x^4 + b) with b tiny), which two Gauss-Legendre estimates can
        both miss; on graded panels each feature is at least a panel's width away."""
        if dips.size == 0:
            return dips
        levels = int(min(np.ceil(np.log2(1.0 / self.tol)) + 2, 52))
        frac = 0.5 ** np.arange(1, levels + 1)
        ta, tb = self._kernel.breaks[seg], self._kernel.breaks[seg + 1]
        left = dips[:, None] - (dips - ta)[:, None] * frac
        right = dips[:, None] + (tb - dips)[:, None] * frac
        out = np.concatenate([left.ravel(), right.ravel()])
        return out[(out > self.domain[0]) & (out < self.domain[1])]

    def _integrate(self, lo, width, seg, ends: bool = False) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """Gauss-Legendre estimate of each panel's length (P,), its rounding noise (P,), the
        largest speed seen, and (``ends``) a bound (P,) of what the Gauss nodes cannot see at
        the panel's ends (else zeros)."""
        data = self._kernel.panel_data(lo, width, seg)
        inside = ends and not getattr(self._kernel, "modelled", True)
        nodes = (_GL_X_ENDS_IN if inside else _GL_X_ENDS) if ends else _GL_X
        vals = self._kernel.g(data, np.broadcast_to(nodes, (lo.size, nodes.size)))
        blind = np.zeros(lo.size)
        if ends:
            vals, end_vals = vals[:, :_GL_ORDER], vals[:, _GL_ORDER:]
            if np.isfinite(end_vals).all():
                blind = _GL_BLIND * np.abs(vals @ (_GL_ENDS_IN if inside else _GL_ENDS).T - end_vals).sum(axis=1)
        if not np.isfinite(vals).all():
            raise ValueError("curve.speed returned NaN or infinity inside the domain; check the curve's data")
        if (vals < 0).any():
            raise ValueError("curve.speed returned negative values; a speed is a magnitude, >= 0")
        vmax = float((vals.max(axis=1) / width).max())
        noise = self._kernel.noise(width, seg, data, vals)
        if noise is None:
            noise = 1e3 * _EPS * getattr(self, "_vmax", vmax) * width
        return vals @ _GL_W, noise, vmax, blind

    def _local_s(self, p: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Arc length from the start of panels p (n,) to local x in [0, 1] (n,)."""
        return x * (_GL_W @ self._kernel.g_at(self._tables, p, _GL_X[:, None] * x))

    def _build_guess(self) -> np.ndarray:
        """Interpolant of x(sigma) per panel: the local parameter x in [0, 1] against the
        panel's fraction of length sigma, through K+1 Chebyshev points in x, as powers of
        sigma (rows (K+1, P), highest first). Panels where this is not well posed (zero
        length, speed vanishing over an interval) get x = sigma."""
        n_p = self._lo.size
        g, dg = self._kernel.slope_at(self._tables, _CHEB_X, n_p)  # (K+1, P): the same nodes in every panel
        # s at the nodes by integrating the interpolant of g through them (enough for a guess)
        s_nodes = _CHEB_INT @ g
        with np.errstate(invalid="ignore", divide="ignore"):
            sig = s_nodes / s_nodes[-1]
        sig[0], sig[-1] = 0.0, 1.0
        # twice the largest |g'| at the nodes bounds g' over the panel (GL-smooth panels)
        self._slope_max = None if dg is None else 2.0 * np.abs(dg).max(axis=0)
        bad = ~(np.isfinite(sig).all(axis=0) & (np.diff(sig, axis=0) > 1e-9).all(axis=0))
        sig[:, bad] = _CHEB_X[:, None]
        cf = np.repeat(_CHEB_X[:, None], n_p, axis=1)  # divided differences of x over sigma
        for k in range(1, _CHEB_X.size):
            cf[k:] = (cf[k:] - cf[k - 1 : -1]) / (sig[k:] - sig[:-k])
        # the nested Newton form expanded to powers of sigma (rows highest first, (K+1, P)):
        # one gather per coefficient when evaluating (the guess needs no more than ~1e-12)
        mono = np.zeros((_CHEB_X.size, n_p))
        mono[-1] = cf[-1]
        for k in range(_GUESS_DEGREE - 1, -1, -1):  # poly <- poly * (sigma - node_k) + coef_k
            top = k  # rows above hold zeros (the degree so far is K - 1 - k)
            mono[top:-1] = mono[top + 1 :] - sig[k] * mono[top:-1]
            mono[-1] = cf[k] - sig[k] * mono[-1]
        return mono

    # ------------------------------------------------------------------ queries
    @property
    def n_panels(self) -> int:
        """Number of integration panels after adaptive refinement."""
        return int(self._lo.size)

    def __repr__(self) -> str:
        return f"<ArcLengthTable: length {self.length:.12g}, {self.n_panels} panels, tol {self.tol:g}>"

    def s(self, t) -> np.ndarray:
        """Arc length from the domain start to each t, shape t.shape (see the range rules)."""
        t = as_parameters(t, "t")
        a, b = self.domain
        shape = t.shape
        t = t.ravel()
        turns = np.zeros_like(t)
        if self.cyclic:
            turns = np.floor((t - a) / (b - a))
            t = np.clip(t - turns * (b - a), a, b)
        else:
            slack = _SLACK * max(b - a, abs(a), abs(b))
            if t.size and (t.min() < a - slack or t.max() > b + slack):
                raise ValueError(
                    f"t must lie in the domain [{a}, {b}] of this open curve; got values in [{t.min()}, {t.max()}]"
                )
            t = np.clip(t, a, b)
        p = np.clip(np.searchsorted(self._lo, t, side="right") - 1, 0, self.n_panels - 1)
        x = np.clip((t - self._lo[p]) / self._w[p], 0.0, 1.0)
        out = self.panel_s[p] + self._local_s(p, x)
        return (out + turns * self.length).reshape(shape)

    def speed(self, t) -> np.ndarray:
        """ds/dt at t (the curve's own speed), shape t.shape."""
        return np.asarray(self.curve.speed(as_parameters(t, "t")), dtype=float)

    def check_distances(self, s, wrap: bool = False) -> np.ndarray:
        """Validate distances s against the range rules; return them in [0, L] (a float array)."""
        s = np.asarray(s, dtype=float)
        if not np.isfinite(s).all():
            raise ValueError("s: distances must be finite numbers (found NaN or infinity)")
        L = self.length
        if wrap:
            if not self.cyclic:
                raise ValueError("wrap=True needs a cyclic curve; on an open curve s must lie in [0, length]")
            return np.mod(s, L) if L > 0 else np.zeros_like(s)
        slack = _SLACK * L
        if s.size and s.min() < -slack:
            raise ValueError(f"s must not be negative (got {s.min()}); distances run from 0 to length = {L}")
        if s.size and s.max() > L + slack:
            raise ValueError(
                f"s = {s.max()} lies beyond the end of the curve (length {L}); "
                + ("pass wrap=True to go round the closed curve" if self.cyclic else "clamp it, or use a longer path")
            )
        return np.clip(s, 0.0, L)

    def t(self, s, wrap: bool = False) -> np.ndarray:
        """Parameter t with s(t) = s for each distance s, shape s.shape (see the range rules).

        Newton's method on s(t) - s*, started from a per-panel Chebyshev interpolant of
        t(s) and safeguarded by bisection inside the panel; converged to 1e-13 of the
        panel's length (the table itself is accurate to ``tol``).
        """
        if self.length <= 0.0:
            raise ValueError("the curve has zero length: there is no parameter for a distance along it")
        s = self.check_distances(s, wrap)
        shape = s.shape
        s = s.ravel()
        a, b = self.domain
        p = np.clip(np.searchsorted(self.panel_s[1:], s, side="left"), 0, self.n_panels - 1)
        plen = self._len[p]
        with np.errstate(invalid="ignore", divide="ignore"):
            r = s - self.panel_s[p]
            sigma = np.where(plen > 0, np.clip(r / plen, 0.0, 1.0), 0.0)
        x = np.clip(self._eval_guess(p, sigma), 0.0, 1.0)
        x[sigma <= 0.0] = 0.0
        x[sigma >= 1.0] = 1.0
        x = self._solve(p, r, plen, x)
        t = self._lo[p] + x * self._w[p]
        t = np.where(x >= 1.0, self.panel_t[p + 1], t)
        t[s <= 0.0] = a
        t[s >= self.length] = b
        return t.reshape(shape)

    def _eval_guess(self, p: np.ndarray, sigma: np.ndarray) -> np.ndarray:
        """The per-panel interpolant of x(sigma) at each target (Horner on gathered powers)."""
        rows = self._guess
        acc = rows[0][p] * sigma
        for k in range(1, _GUESS_DEGREE):
            acc += rows[k][p]
            acc *= sigma
        acc += rows[_GUESS_DEGREE][p]
        return acc

    def _s_and_g(self, p: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arc length from each target's panel start to local x (n,), and g(x) (n,): one
        kernel evaluation at the Gauss-Legendre nodes of [0, x] and at x itself."""
        nodes = np.empty((_GL_ORDER + 1, x.size))
        np.multiply(_GL_X[:, None], x, out=nodes[:_GL_ORDER])
        nodes[_GL_ORDER] = x
        vals = self._kernel.g_at(self._tables, p, nodes)
        return x * (_GL_W @ vals[:_GL_ORDER]), vals[_GL_ORDER]

    def _solve(self, p, r, plen, x) -> np.ndarray:
        """Safeguarded Newton on f(x) = s_local(x) - r, x in [0, 1], all targets at once."""
        active = np.flatnonzero((r > 0) & (r < plen))
        lo = np.zeros(active.size)  # brackets of the active targets
        hi = np.ones(active.size)
        pa, ra = p[active], r[active]
        tol_a = np.maximum(_NEWTON_RTOL * plen[active], self._newton_floor[pa]) + 4 * _EPS * self.length
        slope_max = None if self._slope_max is None else self._slope_max[pa]
        xa = x[active]
        for _ in range(200):
            if active.size == 0:
                break
            f, g = self._s_and_g(pa, xa)
            f -= ra
            la = np.where(f < 0, xa, lo)
            ha = np.where(f > 0, xa, hi)
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                dx = f / g
                newton = xa - dx
            inside = (g > 0) & (newton > la) & (newton < ha)
            done = (np.abs(f) <= tol_a) | (ha - la <= 4 * _EPS)
            if slope_max is not None:
                # a Newton step leaves an error of at most max|g'| dx^2 / 2 in s: take it
                # unverified when that is well within tolerance
                with np.errstate(invalid="ignore", over="ignore"):
                    polish = inside & (np.abs(dx) <= 1e-2) & (slope_max * dx * dx <= tol_a)
                done |= polish
                xa = np.where(polish, newton, xa)
            step = np.where(inside, newton, 0.5 * (la + ha))
            x[active] = np.where(done, xa, step)
            more = ~done
            if not more.any():
                break
            active, pa, ra, tol_a = active[more], pa[more], ra[more], tol_a[more]
            xa, lo, hi = step[more], la[more], ha[more]
            if slope_max is not None:
                slope_max = slope_max[more]
        return x


# ----------------------------------------------------------------------- sampling
def _table_of(curve_or_table, tol: float) -> ArcLengthTable:
    if isinstance(curve_or_table, ArcLengthTable):
        return curve_or_table
    if hasattr(curve_or_table, "arclength"):
        return curve_or_table.arclength(tol)
    return ArcLengthTable(curve_or_table, tol)


def _count(n, name: str = "n") -> int:
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f"{name} must be a positive integer, got {n!r}")
    return int(n)


def equal_arc_parameters(curve_or_table, n: int, endpoint: bool = True, tol: float = 1e-10) -> np.ndarray:
    """n parameters (n,) whose points are equally spaced in arc length, from the start.

    endpoint=True: spacing L / (n - 1), the last parameter is the domain end (n = 1 gives
    the start only). endpoint=False: spacing L / n, the natural choice on a closed curve.
    ``curve_or_table`` is a curve with the speed protocol or an ``ArcLengthTable``.
    """
    n = _count(n)
    table = _table_of(curve_or_table, tol)
    s = np.linspace(0.0, table.length, n, endpoint=endpoint) if n > 1 else np.zeros(1)
    return table.t(s)


def points_at_distances(curve, s, tol: float = 1e-10, wrap: bool = False) -> np.ndarray:
    """Points at arc-length distances s from the start, shape s.shape + (d,).

    ``curve`` must be callable (a point curve) or an ``ArcLengthTable`` of one; s follows
    the range rules of ``ArcLengthTable.t``.
    """
    table = _table_of(curve, tol)
    return table.curve(table.t(s, wrap=wrap))


class ArcLengthCurve:
    """A curve re-parameterized by arc length: evaluate it at distances s in [0, L].

    ``curve`` must be callable and have ``derivative(t, order)`` besides the speed
    protocol. Cyclic curves wrap s modulo L; open curves follow the range rules of
    ``ArcLengthTable.t``. It has the speed protocol itself (speed 1).
    """

    def __init__(self, curve, tol: float = 1e-10):
        self.table = _table_of(curve, tol)
        self.curve = self.table.curve
        if not callable(self.curve) or not hasattr(self.curve, "derivative"):
            raise ValueError("ArcLengthCurve needs a point curve: callable, with derivative(t, order)")
        if self.table.length <= 0.0:
            raise ValueError("the curve has zero length: it cannot be parameterized by arc length")
        self.length = self.table.length
        self.cyclic = self.table.cyclic
        self.domain = (0.0, self.length)

    def __repr__(self) -> str:
        return (
            f"<ArcLengthCurve: length {self.length:.12g}{', cyclic' if self.cyclic else ''}, "
            f"tol {self.table.tol:g}, of {self.curve!r}>"
        )

    @property
    def breakpoints(self) -> np.ndarray:
        """Distances of the underlying curve's breakpoints."""
        a, b = self.table.domain
        tb = np.asarray(self.curve.breakpoints, dtype=float)
        return self.table.s(tb[(tb >= a) & (tb <= b)])

    def parameter(self, s) -> np.ndarray:
        """The underlying curve's parameter at distances s."""
        return self.table.t(s, wrap=self.cyclic)

    def __call__(self, s) -> np.ndarray:
        """Points at distances s, shape s.shape + (d,)."""
        return self.curve(self.parameter(s))

    def speed(self, s) -> np.ndarray:
        """1 everywhere (shape s.shape): the curve is traversed at unit speed."""
        return np.ones(np.shape(self.table.check_distances(s, self.cyclic)))

    def derivative(self, s, order: int = 1) -> np.ndarray:
        """d^k C / ds^k for order k in 0, 1, 2: point, unit tangent, curvature vector.

        Where the underlying speed is zero (a cusp, coincident control points) the
        tangent is taken a tiny step inside the domain.
        """
        if order not in (0, 1, 2):
            raise ValueError(f"order must be 0, 1 or 2 for an arc-length curve, got {order}")
        t = self.parameter(s)
        if order == 0:
            return self.curve(t)
        scalar = bool(getattr(self.curve, "scalar", False))

        def deriv(t, k):  # rows (..., d) even for a scalar channel
            d = self.curve.derivative(t, k)
            return d[..., None] if scalar else d

        d1 = deriv(t, 1)
        v = np.linalg.norm(d1, axis=-1)
        a, b = self.table.domain
        floor = 1e-9 * self.length / (b - a)
        if (v <= floor).any():
            nudge = 1e-7 * (b - a)
            tn = np.where(t + nudge <= b, t + nudge, t - nudge)
            t = np.where(v <= floor, tn, t)
            d1 = deriv(t, 1)
            v = np.linalg.norm(d1, axis=-1)
        tangent = d1 / v[..., None]
        if order == 1:
            return tangent[..., 0] if scalar else tangent
        d2 = deriv(t, 2)
        along = np.sum(d2 * tangent, axis=-1)[..., None]
        out = (d2 - along * tangent) / (v * v)[..., None]
        return out[..., 0] if scalar else out
