"""Euler angles in Blender's six orders, to and from quaternions, with continuity.

Blender's order 'XYZ' applies X first, then Y, then Z: R = Rz Ry Rx (column vectors);
in general the first letter is applied first. Angles are radians, arrays (..., 3)
holding (x, y, z) whatever the order, as ``mathutils.Euler``.

``to_euler(q, order, compat)`` follows ``mathutils.Quaternion.to_euler(order, compat)``:
of the two Euler triples of a rotation it returns the one nearest ``compat`` after
wrapping each angle to within pi of it (without ``compat``: the one with the smallest
angles). ``to_euler_sequence`` does the same along a sequence, each triple compatible
with the previous one, vectorized (no loop over samples).
"""

from __future__ import annotations

import numpy as np

from .quaternion import as_quaternions, multiply
from .validation import check_finite

__all__ = ["EULER_ORDERS", "from_euler", "to_euler", "to_euler_sequence"]

EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")

# axes (i, j, k) and parity, as Blender's rotOrders table
_ORDER_INFO = {
    "XYZ": ((0, 1, 2), False),
    "XZY": ((0, 2, 1), True),
    "YXZ": ((1, 0, 2), True),
    "YZX": ((1, 2, 0), False),
    "ZXY": ((2, 0, 1), False),
    "ZYX": ((2, 1, 0), True),
}
_GIMBAL = 1e-12  # cos of the middle angle below this: gimbal lock (the outer angles merge)
_TINY2 = 1e-300  # squared norms below this are zero quaternions (as_quaternions: norm < 1e-150)


def _order(order: str) -> tuple[tuple[int, int, int], bool]:
    if order not in _ORDER_INFO:
        raise ValueError(f"order must be one of {EULER_ORDERS}, got {order!r}")
    return _ORDER_INFO[order]


def _as_euler(e, name: str) -> np.ndarray:
    arr = np.asarray(e, dtype=float)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"{name}: expected Euler angles (x, y, z) of shape (..., 3), got {arr.shape}")
    check_finite(arr, name)
    return arr


def from_euler(euler, order: str = "XYZ") -> np.ndarray:
    """Unit quaternions (..., 4) of Euler angles (..., 3) (radians, (x, y, z)) in ``order``."""
    _order(order)
    e = _as_euler(euler, "euler")
    q = None
    for letter in order:  # first letter first: q = q_last ... q_first
        a = "XYZ".index(letter)
        f = np.zeros(e.shape[:-1] + (4,))
        f[..., 0] = np.cos(0.5 * e[..., a])
        f[..., 1 + a] = np.sin(0.5 * e[..., a])
        q = f if q is None else multiply(f, q)
    return q


def _wrap_pi(e: np.ndarray) -> np.ndarray:
    """Angles moved by multiples of 2 pi into (-pi, pi] (the range of atan2)."""
    return np.pi - np.mod(np.pi - e, 2 * np.pi)


def _solutions(q: np.ndarray, order: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both Euler triples (..., 3) of unit quaternions q (..., 4), and the gimbal-lock mask.

    The triples are Blender's (``Quaternion.to_euler``: the first has its middle angle in
    [-pi/2, pi/2], the second is (a + pi, pi - b, c + pi) of it; at a lock both are the same,
    with the last axis' angle 0), but computed from the quaternion by the half-angle sums
    and differences of Bernardes and Viollet (2022), as scipy does: the rotation round trip
    is as accurate as the input at every angle, where the matrix entries Blender reads lose
    the outer angles' split to rounding near the lock (2e-4 rad at 1e-12 from it).
    """
    (i, j, k), parity = _order(order)
    sign = -1.0 if parity else 1.0
    w, v = q[..., 0], q[..., 1:]
    qi, qj, qk = v[..., i], v[..., j], sign * v[..., k]
    a, b, c, d = w - qj, qi + qk, qj + w, qk - qi  # the quaternion turned to a proper-Euler axis set
    mid = 2.0 * np.arctan2(np.hypot(c, d), np.hypot(a, b))  # in [0, pi]: the middle angle + pi/2
    half_sum, half_diff = np.arctan2(b, a), np.arctan2(d, c)
    e1 = np.empty(q.shape[:-1] + (3,))
    e1[..., i] = half_sum - half_diff
    e1[..., j] = mid - 0.5 * np.pi
    e1[..., k] = sign * (half_sum + half_diff)
    # gimbal lock: cos(middle) = sin(mid) at most _GIMBAL; the outer angles merge into one
    lock = np.minimum(mid, np.pi - mid) <= _GIMBAL
    if lock.any():
        low = mid <= 0.5 * np.pi
        e1[..., i] = np.where(lock, np.where(low, 2.0 * half_sum, -2.0 * half_diff), e1[..., i])
        e1[..., k] = np.where(lock, 0.0, e1[..., k])
    e1 = _wrap_pi(e1)
    e2 = np.where(lock[..., None], e1, _other(e1, j))
    return e1, e2, lock


def _other(e: np.ndarray, j: int) -> np.ndarray:
    """The other Euler triple of the same rotations: (a + pi, pi - b, c + pi), in (-pi, pi]."""
    out = e + np.pi
    out[..., j] = np.pi - e[..., j]
    return _wrap_pi(out)


def _split_lock(e: np.ndarray, lock: np.ndarray, ref: np.ndarray, order: str) -> np.ndarray:
    """At a gimbal lock only e_i - s e_k is defined (s = +-1 by the lock's side and the
    order's parity): take e_k from ``ref`` (a neighbour or ``compat``) and move e_i with it."""
    if not lock.any():
        return e
    (i, j, k), parity = _order(order)
    s = np.sign(e[..., j]) * (-1.0 if parity else 1.0)
    shift = np.where(lock, ref[..., k] - e[..., k], 0.0)
    out = e.copy()
    out[..., k] = e[..., k] + shift
    out[..., i] = e[..., i] + s * shift
    return out


def _wrap_to(e: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Each angle of e moved by a multiple of 2 pi to within pi of ref (Blender's compatible_eul)."""
    d = e - ref
    return e - np.round(d / (2 * np.pi)) * (2 * np.pi)


def _choose(e1: np.ndarray, e2: np.ndarray, compat) -> tuple[np.ndarray, np.ndarray]:
    """The triple Blender picks, and whether it is the second one."""
    if compat is None:
        d1 = np.abs(e1).sum(-1)
        d2 = np.abs(e2).sum(-1)
    else:
        ref = _as_euler(compat, "compat")
        e1 = _wrap_to(e1, ref)
        e2 = _wrap_to(e2, ref)
        d1 = np.abs(e1 - ref).sum(-1)
        d2 = np.abs(e2 - ref).sum(-1)
    second = d1 > d2
    return np.where(second[..., None], e2, e1), second


def to_euler(q, order: str = "XYZ", compat=None) -> np.ndarray:
    """Euler angles (..., 3) of quaternions (..., 4), as ``Quaternion.to_euler(order, compat)``.

    ``compat`` (broadcastable to (..., 3)) picks the triple nearest it (sum of absolute
    differences after 2 pi wrapping); without it the triple with the smallest angles. At
    gimbal lock only one combination of the outer angles is defined: the last axis' angle
    is 0 (as Blender), or with ``compat`` it is taken from ``compat``.

    >>> import numpy as np
    >>> to_euler(from_euler([0.1, 0.2, 0.3], "XYZ"), "XYZ").round(12).tolist()
    [0.1, 0.2, 0.3]
    """
    q = as_quaternions(q, "q")
    e1, e2, lock = _solutions(q, order)
    if compat is not None and lock.any():  # the split of the locked angles from compat
        ref = np.broadcast_to(_as_euler(compat, "compat"), e1.shape)
        e1 = _split_lock(e1, lock, ref, order)
        e2 = np.where(lock[..., None], _other(e1, _order(order)[0][1]), e2)
    return _choose(e1, e2, compat)[0]


def _unit_sequence(q) -> np.ndarray:
    """``as_quaternions(q, "q", min_count=1)`` with a fast path for valid float input."""
    arr = np.asarray(q)
    if arr.dtype == np.float64 and arr.ndim == 2 and arr.shape[0] >= 1 and arr.shape[1] == 4:
        n2 = np.einsum("ij,ij->i", arr, arr)
        if np.isfinite(n2).all() and n2.min() >= _TINY2:
            return arr / np.sqrt(n2)[:, None]
    return as_quaternions(q, "q", min_count=1)  # anything else: its checks and messages


def to_euler_sequence(q, order: str = "XYZ", compat=None) -> np.ndarray:
    """Continuous Euler angles (n, 3) of a sequence of quaternions (n, 4).

    Equal to calling ``to_euler(q[i], order, compat=previous)`` in a loop (the first
    with ``compat``, or none), without the loop: the other Euler triple of a rotation
    is an isometry of the angle torus, so the branch choice is a running parity and
    the 2 pi wrapping a running sum.
    """
    q = _unit_sequence(q)
    e1, e2, lock = _solutions(q, order)
    out = _continuous(e1.T, e2.T, compat)
    if lock.any() and not lock.all():
        # a locked sample takes the split of its outer angles from the last unlocked one
        # before it (the first unlocked one after it, for a leading run), then all again
        idx = np.arange(lock.size)
        before = np.maximum.accumulate(np.where(lock, -1, idx))
        after = np.minimum.accumulate(np.where(lock, lock.size, idx)[::-1])[::-1]
        src = np.where(before >= 0, before, after)
        fixed = _split_lock(e1, lock, out[src], order)
        other = np.where(lock[:, None], _other(fixed, _order(order)[0][1]), e2)
        out = _continuous(fixed.T, other.T, compat)
    return out


def _continuous(e1: np.ndarray, e2: np.ndarray, compat) -> np.ndarray:
    """The running branch choice and 2 pi wrapping of ``to_euler_sequence`` over the two
    triples as rows (3, n)."""
    first, start2 = _choose(e1[:, 0], e2[:, 0], compat)
    turn = 2 * np.pi
    # swap[i]: the branch changes from sample i-1 to i (e2[i] nearer e1[i-1] than e1[i] is)
    prev = e1[:, :-1]
    same = e1[:, 1:] - prev
    same -= np.round(same / turn) * turn
    other = e2[:, 1:] - prev
    other -= np.round(other / turn) * turn
    np.abs(same, out=same)
    np.abs(other, out=other)
    swap = np.empty(e1.shape[1], dtype=bool)
    swap[0] = bool(start2)
    np.greater(same[0] + same[1] + same[2], other[0] + other[1] + other[2], out=swap[1:])
    branch = np.logical_xor.accumulate(swap)
    raw = np.where(branch, e2, e1)
    out = np.empty((e1.shape[1], 3))
    out[0] = first
    steps = np.diff(raw, axis=1)
    steps -= np.round(steps / turn) * turn
    np.cumsum(steps, axis=1, out=steps)
    out[1:] = (first[:, None] + steps).T
    return out
