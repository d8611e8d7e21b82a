"""Bernstein-basis helpers: monomial conversion, de Casteljau split, degree elevation.

Control-point arrays have shape (..., p + 1, D): the Bernstein coefficients of a
degree-p polynomial on u in [0, 1], D coordinates each.
"""

from __future__ import annotations

from math import comb

import numpy as np


def bernstein_to_monomial(degree: int) -> np.ndarray:
    """Matrix M (p+1, p+1) with sum_i P_i B_i^p(u) = sum_k (M @ P)_k u^k."""
    p = degree
    m = np.zeros((p + 1, p + 1))
    for k in range(p + 1):
        for i in range(k + 1):
            m[k, i] = comb(p, k) * comb(k, i) * (-1) ** (k - i)
    return m


def monomial_coefficients(ctrl: np.ndarray) -> list[np.ndarray]:
    """Power-basis coefficients of Bezier segments: ``ctrl`` (m, p+1, D) control points
    gives p+1 arrays (m, D), lowest power first, with sum_k c_k u^k the segment at u in
    [0, 1]. The same sums, in the same order, as ``einsum("ki,mid->kmd", M, ctrl)`` with
    M = ``bernstein_to_monomial(p)`` (same bits), skipping M's zeros: about 3x faster."""
    conv = bernstein_to_monomial(ctrl.shape[1] - 1)
    rows = [np.ascontiguousarray(ctrl[:, i, :]) for i in range(ctrl.shape[1])]
    out = []
    for k in range(conv.shape[0]):  # one pass per power (p+1 of them), not per segment
        acc = None
        for i in np.flatnonzero(conv[k]):
            term = conv[k, i] * rows[i]
            acc = term if acc is None else acc + term
        out.append(acc)
    return out


def bernstein_basis(degree: int, u: np.ndarray) -> np.ndarray:
    """Bernstein basis values, shape u.shape + (p+1,), for u in [0, 1]."""
    u = np.asarray(u, dtype=float)[..., None]
    i = np.arange(degree + 1)
    binom = np.array([comb(degree, k) for k in range(degree + 1)], dtype=float)
    return binom * u**i * (1.0 - u) ** (degree - i)


def de_casteljau_split(ctrl: np.ndarray, u) -> tuple[np.ndarray, np.ndarray]:
    """Split Bezier control points (..., p+1, D) at u in [0, 1] (scalar or (...)).

    Returns the control points of [0, u] and [u, 1], each (..., p+1, D).
    """
    u = np.asarray(u, dtype=float)[..., None, None]
    p = ctrl.shape[-2] - 1
    left = [ctrl[..., 0, :]]
    right = [ctrl[..., p, :]]
    cur = ctrl
    for _ in range(p):
        cur = (1.0 - u) * cur[..., :-1, :] + u * cur[..., 1:, :]
        left.append(cur[..., 0, :])
        right.append(cur[..., -1, :])
    return np.stack(left, axis=-2), np.stack(right[::-1], axis=-2)


def elevate(ctrl: np.ndarray, degree: int) -> np.ndarray:
    """Raise Bezier control points (..., p+1, D) to ``degree`` >= p (exact)."""
    p = ctrl.shape[-2] - 1
    if degree < p:
        raise ValueError(f"cannot lower the degree from {p} to {degree} exactly")
    cur = ctrl
    for q in range(p, degree):
        a = (np.arange(1, q + 1) / (q + 1))[:, None]
        mid = a * cur[..., :-1, :] + (1.0 - a) * cur[..., 1:, :]
        cur = np.concatenate([cur[..., :1, :], mid, cur[..., -1:, :]], axis=-2)
    return cur
