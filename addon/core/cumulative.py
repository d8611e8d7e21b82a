"""Cumulative-basis quaternion curves (Kim, Kim and Shin 1995).

q(t) = q_0 prod_(i>=1) exp(omega_i Btilde_i(t)), omega_i = log(q_(i-1)^-1 q_i), where
Btilde_i = sum_(j>=i) B_j are the cumulative sums of a partition-of-unity basis. The
basis comes from the same code as the Euclidean curves: ``bspline_basis.basis_functions``
for B-splines, NURBS (rational basis) and Bezier (a B-spline with full-multiplicity
knots), and the ``KochanekBartels`` Bezier form with ``bernstein_basis`` for the
Catmull-Rom basis. On a knot span only degree + 1 basis functions are non-zero, so the
product has only ``degree`` non-trivial factors there; evaluation loops over those only.

The curve is as smooth as its basis (C^(p-1) for a degree-p B-spline with simple
knots), lies on the unit sphere exactly, and is invariant to the world frame.
"""

from __future__ import annotations

import numpy as np

from .bernstein import bernstein_basis
from .bspline import uniform_knots
from .bspline_basis import basis_functions, check_knots, nonempty_spans
from .hermite import KochanekBartels
from .quaternion import as_quaternions, conjugate, exp_vector, make_continuous, multiply, rotate
from .quaternion_jets import jconst, jexp_fixed, jmul
from .rotation_curves import FRAMES, RotationCurve, _local, check_keys, relative_logs
from .validation import as_increasing, check_finite

__all__ = [
    "CumulativeBSpline",
    "CumulativeBezier",
    "CumulativeCatmullRom",
    "CumulativeHermite",
    "CumulativeNURBS",
    "averaged_knots",
]


def _cumulative_jets(base: np.ndarray, omega: np.ndarray, ctilde: list[np.ndarray]) -> list[np.ndarray]:
    """base (..., 4) times prod_k exp(omega[..., k, :] ctilde_k): quaternion jet.

    ``ctilde`` is a jet of cumulative basis values (..., K) (list of value, derivatives).
    """
    order = len(ctilde) - 1
    out = jconst(base, order)
    for k in range(omega.shape[-2]):
        out = jmul(out, jexp_fixed(omega[..., k, :], [c[..., k] for c in ctilde]), multiply)
    return out


def _step_table(omega: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """|omega| and the unit axis by component (contiguous) for a table of steps (M, 3)."""
    theta = np.linalg.norm(omega, axis=-1)
    axis = omega / np.where(theta > 0, theta, 1.0)[:, None]
    return theta, [np.ascontiguousarray(axis[:, k]) for k in range(3)]


def _cumulative_values(base: np.ndarray, table: tuple, idx: np.ndarray, ctilde: np.ndarray) -> np.ndarray:
    """Value-only path of ``_cumulative_jets``: base (N, 4) times prod_k exp(omega_idx[k] ctilde_k),
    with the steps taken from ``table`` (``_step_table``) at indices idx (N, K), by component."""
    theta, (ax, ay, az) = table
    pw, px, py, pz = (np.ascontiguousarray(base[..., k]) for k in range(4))
    for k in range(idx.shape[-1]):
        j = idx[..., k]
        a = theta[j] * ctilde[..., k]
        cs, sn = np.cos(a), np.sin(a)
        nx, ny, nz = ax[j], ay[j], az[j]
        # p (cos a, sin a n) = cos a p + sin a p (0, n)
        qw = -(px * nx + py * ny + pz * nz)
        qx = pw * nx + py * nz - pz * ny
        qy = pw * ny - px * nz + pz * nx
        qz = pw * nz + px * ny - py * nx
        pw, px, py, pz = cs * pw + sn * qw, cs * px + sn * qx, cs * py + sn * qy, cs * pz + sn * qz
    return np.stack([pw, px, py, pz], axis=-1)


def _cumulative_slopes(base: np.ndarray, table: tuple, idx: np.ndarray, ctilde: np.ndarray,
                       dctilde: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``_cumulative_values`` and its time derivative, by component ((N, 4) each): each factor
    exp(omega c) = (cos a, sin a n), a = |omega| c, turns p into cos a p + sin a p (0, n) and
    p' into cos a p' + sin a p' (0, n) + |omega| c' (cos a p (0, n) - sin a p)."""
    theta, (ax, ay, az) = table
    p = [np.ascontiguousarray(base[..., k]) for k in range(4)]
    d = [np.zeros_like(p[0]) for _ in range(4)]

    def side(x, nx, ny, nz):  # x (0, n)
        xw, xx, xy, xz = x
        return (-(xx * nx + xy * ny + xz * nz), xw * nx + xy * nz - xz * ny, xw * ny - xx * nz + xz * nx,
                xw * nz + xx * ny - xy * nx)

    for k in range(idx.shape[-1]):
        j = idx[..., k]
        th = theta[j]
        a = th * ctilde[..., k]
        cs, sn = np.cos(a), np.sin(a)
        rate = th * dctilde[..., k]
        nx, ny, nz = ax[j], ay[j], az[j]
        sp, sd = side(p, nx, ny, nz), side(d, nx, ny, nz)
        d = [cs * d[i] + sn * sd[i] + rate * (cs * sp[i] - sn * p[i]) for i in range(4)]
        p = [cs * p[i] + sn * sp[i] for i in range(4)]
    return np.stack(p, axis=-1), np.stack(d, axis=-1)


def _reverse_cumsum(b: np.ndarray) -> np.ndarray:
    """Btilde_l = sum_(j>=l) b_j over the last axis, for l = 1..K-1 (shape (..., K-1))."""
    return np.cumsum(b[..., :0:-1], axis=-1)[..., ::-1]


def _raise_derivative(knots: np.ndarray, vals: np.ndarray, q: int, span: np.ndarray) -> np.ndarray:
    """Derivatives of the degree-q basis N_(span-q..span) from values of the degree-(q-1)
    functions N_(span-q+1..span) (or their derivatives): q (N_i / (u_(i+q) - u_i)
    - N_(i+1) / (u_(i+q+1) - u_(i+1))), with 0/0 = 0."""
    pad = np.concatenate([np.zeros(vals.shape[:-1] + (1,)), vals, np.zeros(vals.shape[:-1] + (1,))], axis=-1)
    i = span[..., None] - q + np.arange(q + 1)
    d0 = knots[i + q] - knots[i]
    d1 = knots[i + q + 1] - knots[i + 1]
    a = np.where(d0 > 0, pad[..., :-1] / np.where(d0 > 0, d0, 1.0), 0.0)
    b = np.where(d1 > 0, pad[..., 1:] / np.where(d1 > 0, d1, 1.0), 0.0)
    return q * (a - b)


def basis_jets(knots: np.ndarray, degree: int, t: np.ndarray, span: np.ndarray, order: int) -> list[np.ndarray]:
    """The degree + 1 non-zero B-spline basis values at t and their first ``order``
    derivatives, each t.shape + (p+1,), from ``basis_functions`` of degrees p, p-1, p-2."""
    p = degree
    out = [basis_functions(knots, p, t, span)]
    for r in range(1, order + 1):
        if r > p:
            out.append(np.zeros_like(out[0]))
            continue
        vals = basis_functions(knots, p - r, t, span) if p - r > 0 else np.ones(np.shape(t) + (1,))
        for q in range(p - r + 1, p + 1):
            vals = _raise_derivative(knots, vals, q, span)
        out.append(vals)
    return out


def averaged_knots(times, degree: int) -> np.ndarray:
    """Clamped knots for n control rotations associated with n increasing times:
    the ends repeated degree + 1 times, the interior knots the averages of degree
    consecutive times (de Boor), so control i sits near times[i]."""
    t = np.asarray(times, dtype=float)
    n, p = t.size, degree
    inner = np.array([t[j : j + p].mean() for j in range(1, n - p)]) if n > p + 1 else np.zeros(0)
    return np.concatenate([np.full(p + 1, t[0]), inner, np.full(p + 1, t[-1])])


class CumulativeNURBS(RotationCurve):
    """Cumulative-basis rotation curve over control rotations (n, 4) with a B-spline basis.

    degree : p >= 1, n >= p + 1; knots : n + p + 1 non-decreasing values (clamped,
    unclamped or periodic, multiplicity <= p + 1); weights : optional (n,) positive,
    making the basis rational (Btilde_i = sum_(j>=i) w_j N_j / sum_k w_k N_k). The
    domain is [knots[p], knots[n]]; a clamped curve starts at the first control rotation
    and ends at the last. C^(p - multiplicity) at each knot.
    """

    def __init__(self, quaternions, degree: int, knots, weights=None):
        q = as_quaternions(quaternions, "quaternions", min_count=2)
        n = q.shape[0]
        if int(degree) != degree or degree < 1:
            raise ValueError(f"degree must be an integer >= 1, got {degree}")
        p = int(degree)
        k = check_knots(knots, p, n)
        w = None
        if weights is not None:
            w = np.array(weights, dtype=float)
            if w.shape != (n,):
                raise ValueError(f"weights: expected {n} values, one per control rotation, got shape {w.shape}")
            check_finite(w, "weights")
            if (w <= 0).any():
                raise ValueError(f"weights must be positive; weights[{int(np.argmax(w <= 0))}] is not")
        self.control_rotations = make_continuous(q)
        self.degree = p
        self.knots = k
        self.weights = w
        spans = nonempty_spans(k, p, n)
        self._spans = spans
        self._breaks = np.concatenate([k[spans], k[spans[-1] + 1 : spans[-1] + 2]])
        self._omega = np.concatenate([np.zeros((1, 3)), relative_logs(self.control_rotations)])

    def _span(self, t: np.ndarray, side: str) -> np.ndarray:
        span = np.searchsorted(self.knots, t, side=side) - 1
        return np.clip(span, self._spans[0], self._spans[-1])

    def _basis(self, t: np.ndarray, order: int, side: str) -> tuple[np.ndarray, list[np.ndarray]]:
        """Span index and the jet of the p + 1 non-zero (rational) basis values."""
        _, t = self._locate(t, side)
        span = self._span(t, side)
        p = self.degree
        nj = basis_jets(self.knots, p, t, span, order)
        if self.weights is None:
            return span, nj
        w = self.weights[span[..., None] - p + np.arange(p + 1)]
        wn = [w * b for b in nj]
        big_w = [x.sum(-1, keepdims=True) for x in wn]
        r = [wn[0] / big_w[0]]
        if order > 0:
            r.append((wn[1] - r[0] * big_w[1]) / big_w[0])
        if order > 1:
            r.append((wn[2] - 2 * r[1] * big_w[1] - r[0] * big_w[2]) / big_w[0])
        return span, r

    def basis(self, t, order: int = 0, side: str = "right") -> tuple[np.ndarray, np.ndarray]:
        """First control index (span - p) and the p + 1 non-zero basis values (or their
        ``order``-th derivative) at t, shape t.shape + (p+1,)."""
        span, b = self._basis(np.asarray(t, dtype=float), order, side)
        return span - self.degree, b[order]

    def _jets(self, t, order, side):
        span, b = self._basis(t, order, side)
        p = self.degree
        base = self.control_rotations[span - p]
        idx = span[..., None] - p + np.arange(1, p + 1)
        if order == 0:
            if getattr(self, "_table_of", None) is not self._omega:
                self._table, self._table_of = _step_table(self._omega), self._omega
            return [_cumulative_values(base, self._table, idx, _reverse_cumsum(b[0]))]
        return _cumulative_jets(base, self._omega[idx], [_reverse_cumsum(x) for x in b])

    def speed(self, t) -> np.ndarray:
        """Angular speed |omega| (rad per unit time), shape t.shape: the cumulative product
        with its first derivative, by component, in one pass (the arc-length integrand; the
        jets' numbers to rounding)."""
        t = np.asarray(t, dtype=float)
        span, b = self._basis(t, 1, "right")
        p = self.degree
        if getattr(self, "_table_of", None) is not self._omega:
            self._table, self._table_of = _step_table(self._omega), self._omega
        idx = span[..., None] - p + np.arange(1, p + 1)
        q, dq = _cumulative_slopes(self.control_rotations[span - p], self._table, idx, _reverse_cumsum(b[0]),
                                   _reverse_cumsum(b[1]))
        return (2.0 * np.sqrt(np.sum(dq * dq, axis=-1) / np.sum(q * q, axis=-1))).reshape(t.shape)


class CumulativeBSpline(CumulativeNURBS):
    """Uniform cumulative B-spline rotation curve over control rotations (n, 4).

    Unclamped (default): domain [0, n - degree], C^(degree-1) everywhere; ``clamped``
    starts at the first and ends at the last control rotation. ``domain`` = (t0, t1)
    maps the knot parameter linearly onto those times.
    """

    def __init__(self, quaternions, degree: int = 3, clamped: bool = False, domain=None):
        q = as_quaternions(quaternions, "quaternions", min_count=2)
        if int(degree) != degree or degree < 1:
            raise ValueError(f"degree must be an integer >= 1, got {degree}")
        n = q.shape[0]
        if n < degree + 1:
            raise ValueError(f"degree {degree} needs at least {degree + 1} control rotations, got {n}")
        knots = uniform_knots(n, int(degree), clamped)
        if domain is not None:
            t0, t1 = as_increasing(domain, "domain", 2)
            knots = t0 + (knots - 0.0) * (t1 - t0) / (n - degree)
        super().__init__(q, degree, knots)


class CumulativeBezier(CumulativeNURBS):
    """Composite Bezier rotation curve in cumulative form (Kim, Kim and Shin).

    ``quaternions`` (degree * m + 1, 4): the control rotations of m segments of
    ``degree``, segment i over [breakpoints[i], breakpoints[i+1]] (default 0, 1, ..., m).
    Each segment's basis is the Bernstein basis (a B-spline with knots of multiplicity
    ``degree``); it passes through every degree-th control rotation.
    """

    def __init__(self, quaternions, degree: int = 3, breakpoints=None):
        q = as_quaternions(quaternions, "quaternions", min_count=2)
        if int(degree) != degree or degree < 1:
            raise ValueError(f"degree must be an integer >= 1, got {degree}")
        p = int(degree)
        if (q.shape[0] - 1) % p:
            raise ValueError(
                f"a composite Bezier of degree {p} needs {p} * segments + 1 control rotations, got {q.shape[0]}"
            )
        m = (q.shape[0] - 1) // p
        b = np.arange(m + 1, dtype=float) if breakpoints is None else as_increasing(breakpoints, "breakpoints", m + 1)
        knots = np.concatenate([[b[0]], np.repeat(b, p), [b[-1]]])
        super().__init__(q, p, knots)


class CumulativeHermite(CumulativeBezier):
    """Hermite rotation curve: keys (n, 4) at times (n,) with angular velocities (n, 3).

    Each segment is the cumulative cubic Bezier with control rotations q_i,
    q_i exp(h W_i / 6), q_(i+1) exp(-h W_(i+1) / 6), q_(i+1) (W in the body frame, as
    rad per unit time): it passes through the keys with exactly the given angular
    velocities (C1). ``frame`` says how the angular velocities are given ("world" or
    "body"). Needs each segment's turn h |W| / 3 below pi.
    """

    def __init__(self, times, quaternions, angular_velocities, frame: str = "world"):
        t, q = check_keys(times, quaternions, 2)
        w = np.array(angular_velocities, dtype=float)
        if w.shape != (q.shape[0], 3):
            raise ValueError(f"angular_velocities: expected shape {(q.shape[0], 3)}, got {w.shape}")
        check_finite(w, "angular_velocities")
        if frame not in FRAMES:
            raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")
        body = rotate(conjugate(q), w) if frame == "world" else w
        self.times, self.quaternions = t, q
        super().__init__(hermite_controls(t, q, body, body), 3, t)


def hermite_controls(t: np.ndarray, q: np.ndarray, w_out: np.ndarray, w_in: np.ndarray) -> np.ndarray:
    """Cubic Bezier control rotations (3 m + 1, 4) from keys and body angular velocities."""
    h = np.diff(t)[:, None]
    m = t.size - 1
    ctrl = np.empty((3 * m + 1, 4))
    ctrl[0::3] = q
    ctrl[1::3] = multiply(q[:-1], exp_vector(w_out[:-1] * h / 6))
    ctrl[2::3] = multiply(q[1:], exp_vector(-w_in[1:] * h / 6))
    return ctrl


class CumulativeCatmullRom(RotationCurve):
    """Cumulative-basis curve with the non-uniform Catmull-Rom basis, through keys (n >= 2).

    Segment i uses keys i-1 .. i+2 with the basis functions of the Euclidean
    Catmull-Rom spline at the same times (``KochanekBartels`` with zero tension,
    continuity and bias: natural ends), written in Bernstein form; it interpolates the
    keys and is C1 (the keys' tangents are shared by both segments).
    """

    def __init__(self, times, quaternions):
        self.times, self.quaternions = check_keys(times, quaternions, 2)
        t, q = self.times, self.quaternions
        n = q.shape[0]
        self._breaks = t
        k = min(n, 4)
        # Colours k mod 5 are distinct within any window of 4 keys: the Bezier control
        # points of the colour curves are the basis coefficients of those keys.
        colours = np.eye(5)[np.arange(n) % 5]
        ctrl = KochanekBartels(colours, times=t).control_points  # (m, 4, 5)
        m = n - 1
        start = np.clip(np.arange(m) - 1, 0, n - k)
        keys = start[:, None] + np.arange(k)
        g = np.take_along_axis(ctrl, (keys % 5)[:, None, :], axis=2)  # (m, 4, k)
        self._start = start
        self._coef = [g, 3 * np.diff(g, axis=1), 6 * np.diff(g, n=2, axis=1)]
        logs = relative_logs(q)
        self._omega = logs[start[:, None] + np.arange(k - 1)]  # (m, k-1, 3)

    def _jets(self, t, order, side):
        seg, t = self._locate(t, side)
        u = _local(self._breaks, seg, t, order)
        h = self._breaks[seg + 1] - self._breaks[seg]
        b = []
        for r in range(order + 1):
            basis = bernstein_basis(3 - r, u[0])
            b.append(np.einsum("...r,...rl->...l", basis, self._coef[r][seg]) / (h**r)[..., None])
        base = self.quaternions[self._start[seg]]
        if order == 0:
            k = self._omega.shape[1]
            table = _step_table(self._omega.reshape(-1, 3))
            return [_cumulative_values(base, table, seg[..., None] * k + np.arange(k), _reverse_cumsum(b[0]))]
        return _cumulative_jets(base, self._omega[seg], [_reverse_cumsum(x) for x in b])
