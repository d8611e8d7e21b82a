"""Second-order jets: values with their first and second time derivatives, exactly.

A jet is a list [f, f', f''] (length 1, 2 or 3: the derivative order carried) of
arrays of one shape: scalars (...), vectors (..., 3) or quaternions (..., 4). The
rotation curves are written once with these operations and give the quaternion and
its time derivatives to rounding error, so angular velocity and acceleration are
exact (no finite differences). Value-only jets (length 1) take the fast paths.
"""

from __future__ import annotations

from math import factorial

import numpy as np

from .quaternion import conjugate, exp_vector, log_vector, multiply

__all__ = ["jconst", "jexp", "jexp_fixed", "jlog", "jmul", "jscale", "jslerp"]


def jconst(x: np.ndarray, order: int) -> list[np.ndarray]:
    """A constant as a jet of ``order``."""
    return [x] + [np.zeros_like(x) for _ in range(order)]


def jmul(a: list, b: list, op) -> list:
    """Leibniz rule for a bilinear ``op`` (quaternion product, scaling, dot ...)."""
    out = [op(a[0], b[0])]
    if len(a) > 1:
        out.append(op(a[1], b[0]) + op(a[0], b[1]))
    if len(a) > 2:
        out.append(op(a[2], b[0]) + 2.0 * op(a[1], b[1]) + op(a[0], b[2]))
    return out


def _smul(s: np.ndarray, v: np.ndarray) -> np.ndarray:
    return s[..., None] * v


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def jscale(s: list, v: list) -> list:
    """Scalar jet times vector (or quaternion) jet."""
    return jmul(s, v, _smul)


def _apply(x: list, f: np.ndarray, f1: np.ndarray, f2: np.ndarray) -> list:
    """Chain rule: the jet of g(x) from g, g', g'' at x[0]."""
    out = [f]
    if len(x) > 1:
        out.append(f1 * x[1])
    if len(x) > 2:
        out.append(f2 * x[1] * x[1] + f1 * x[2])
    return out


def _series(coef: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Power series sum c_k x^k with its first two derivatives (Horner)."""
    k = np.arange(coef.size, dtype=float)
    c1 = (coef * k)[1:]
    c2 = (coef * k * (k - 1))[2:]
    out = []
    for c in (coef, c1, c2):
        acc = np.full(x.shape, c[-1])
        for ck in c[-2::-1]:
            acc = acc * x + ck
        out.append(acc)
    return out[0], out[1], out[2]


_N_SERIES = 18
_COS_SQRT = np.array([(-1.0) ** k / factorial(2 * k) for k in range(_N_SERIES)])  # cos(sqrt x)
_SINC_SQRT = np.array([(-1.0) ** k / factorial(2 * k + 1) for k in range(_N_SERIES)])  # sin(sqrt x)/sqrt x
_ATANC = np.array([(-1.0) ** k / (2 * k + 1) for k in range(40)])  # atan(sqrt r)/sqrt r


def jexp(v: list) -> list:
    """exp of a pure-quaternion jet (vector part v (..., 3)): a unit quaternion jet (..., 4)."""
    if len(v) == 1:
        return [exp_vector(v[0])]
    x = jmul(v, v, _dot)
    x0 = x[0]
    small = x0 < 1.0
    cs, cs1, cs2 = _series(_COS_SQRT, np.where(small, x0, 0.0))
    ss, ss1, ss2 = _series(_SINC_SQRT, np.where(small, x0, 0.0))
    xb = np.where(small, 1.0, x0)
    s = np.sqrt(xb)
    cb = np.cos(s)
    sb = np.sin(s) / s
    sb1 = (cb - sb) / (2 * xb)
    cb1 = -0.5 * sb
    c = np.where(small, cs, cb)
    c1 = np.where(small, cs1, cb1)
    c2 = np.where(small, cs2, -0.5 * sb1)
    sn = np.where(small, ss, sb)
    sn1 = np.where(small, ss1, sb1)
    sn2 = np.where(small, ss2, (cb1 - 3 * sb1) / (2 * xb))
    cj = _apply(x, c, c1, c2)
    sv = jscale(_apply(x, sn, sn1, sn2), v)
    return [np.concatenate([a[..., None], b], axis=-1) for a, b in zip(cj, sv)]


def jexp_fixed(omega: np.ndarray, c: list) -> list:
    """exp(omega c(t)) for a fixed vector omega (..., 3) and a scalar jet c (...): quaternion jet."""
    theta = np.linalg.norm(omega, axis=-1)
    a = theta * c[0]
    f0 = np.empty(np.shape(a) + (4,))
    f0[..., 0] = np.cos(a)
    f0[..., 1:] = (np.sinc(a / np.pi) * c[0])[..., None] * omega
    out = [f0]
    if len(c) > 1:
        p1 = np.zeros(f0.shape)
        p1[..., 1:] = c[1][..., None] * omega
        out.append(multiply(f0, p1))
    if len(c) > 2:
        p2 = np.empty(f0.shape)
        p2[..., 0] = -(theta * c[1]) ** 2
        p2[..., 1:] = c[2][..., None] * omega
        out.append(multiply(f0, p2))
    return out


def jlog(q: list) -> list:
    """Vector part of log of a unit-quaternion jet (w >= 0 expected): vector jet (..., 3)."""
    if len(q) == 1:
        return [log_vector(q[0])]
    v = [a[..., 1:] for a in q]
    w = [a[..., 0] for a in q]
    x = jmul(v, v, _dot)
    x0, w0 = x[0], w[0]
    rho2 = x0 + w0 * w0
    lw = -1.0 / rho2
    lxw = 1.0 / (rho2 * rho2)
    lww = 2.0 * w0 / (rho2 * rho2)
    wpos = np.where(w0 > 0, w0, 1.0)
    r = x0 / (wpos * wpos)
    small = (w0 > 0) & (r < 0.25)
    a0, a1, a2 = _series(_ATANC, np.where(small, r, 0.0))
    xs = np.where(small, 1.0, x0)
    s = np.sqrt(xs)
    lb = np.arctan2(s, w0) / s
    lbx = (w0 / rho2 - lb) / (2 * xs)
    lbxx = (-w0 / (rho2 * rho2) - 3 * lbx) / (2 * xs)
    lval = np.where(small, a0 / wpos, lb)
    lx = np.where(small, a1 / wpos**3, lbx)
    lxx = np.where(small, a2 / wpos**5, lbxx)
    ell = [lval, lx * x[1] + lw * w[1]]
    if len(q) > 2:
        ell.append(
            lxx * x[1] ** 2 + 2 * lxw * x[1] * w[1] + lww * w[1] ** 2 + lx * x[2] + lw * w[2]
        )
    return jscale(ell, v)


def jslerp(a: list, b: list, h: list, shortest: bool = True) -> list:
    """Slerp jet a (a^-1 b)^h between two unit-quaternion jets.

    ``shortest`` picks the short way per sample (b or -b); curves whose end points move
    pass False and keep the sign they start with, so the result stays continuous.
    """
    d = jmul([conjugate(x) for x in a], b, multiply)
    if shortest:
        sign = np.where(d[0][..., :1] < 0, -1.0, 1.0)
        d = [x * sign for x in d]
    return jmul(a, jexp(jscale(h, jlog(d))), multiply)
