"""Quaternion algebra on float64 arrays (..., 4) in Blender's order (w, x, y, z), vectorized.

Rotations are unit quaternions; q and -q are the same rotation. A quaternion q acts
on a vector v as q v q* (active rotation, right-handed, as in Blender and mathutils:
a rotation matrix built from q multiplies column vectors). Angles are in radians.

The logarithm of a unit quaternion (cos a, sin a n) is the pure quaternion (0, a n):
half the rotation angle times the axis. A *rotation vector* is the full angle times
the axis (``to_rotation_vector``, as scipy's ``as_rotvec``).
"""

from __future__ import annotations

import numpy as np

from .validation import check_finite

__all__ = [
    "angle_between",
    "as_quaternions",
    "conjugate",
    "cumulative_product",
    "exp",
    "exp_vector",
    "from_axis_angle",
    "from_matrix",
    "from_rotation_vector",
    "identity",
    "inverse",
    "log",
    "log_vector",
    "make_continuous",
    "multiply",
    "normalize",
    "rotate",
    "to_axis_angle",
    "to_matrix",
    "to_rotation_vector",
]

_TINY = 1e-150  # norms below this are treated as zero quaternions


# ------------------------------------------------------------------ validation
def as_quaternions(q, name: str = "quaternions", min_count: int | None = None, normalize: bool = True) -> np.ndarray:
    """Return ``q`` as float64 (..., 4) quaternions, unit length when ``normalize``.

    With ``min_count`` the input must be a sequence (n, 4) with n >= min_count.
    Raises ``ValueError`` for a wrong shape, NaN or infinity, or a zero quaternion.
    """
    try:
        arr = np.array(q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected numbers (w, x, y, z), got {type(q).__name__} ({exc})") from None
    if arr.ndim == 0 or arr.shape[-1] != 4:
        raise ValueError(f"{name}: expected quaternions (w, x, y, z) of shape (..., 4), got shape {arr.shape}")
    if min_count is not None:
        if arr.ndim != 2:
            raise ValueError(f"{name}: expected a sequence of quaternions of shape (n, 4), got shape {arr.shape}")
        if arr.shape[0] < min_count:
            raise ValueError(f"{name}: need at least {min_count} quaternions, got {arr.shape[0]}")
    check_finite(arr, name)
    norm = np.linalg.norm(arr, axis=-1)
    if (norm < _TINY).any():
        idx = tuple(int(i) for i in np.argwhere(norm < _TINY)[0])
        raise ValueError(f"{name}: quaternion at index {idx} is zero; a rotation needs a non-zero quaternion")
    return arr / norm[..., None] if normalize else arr


def identity(shape=()) -> np.ndarray:
    """Identity rotations (1, 0, 0, 0) of shape ``shape + (4,)``."""
    out = np.zeros(tuple(np.atleast_1d(shape)) + (4,) if shape != () else (4,))
    out[..., 0] = 1.0
    return out


# --------------------------------------------------------------------- algebra
def multiply(a, b) -> np.ndarray:
    """Hamilton product a b (broadcast over leading axes); b is applied first as a rotation."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    shape = np.broadcast_shapes(a.shape, b.shape)
    out = np.empty(shape)
    out[..., 0] = aw * bw - ax * bx - ay * by - az * bz
    out[..., 1] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 2] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 3] = aw * bz + ax * by - ay * bx + az * bw
    return out


def conjugate(q) -> np.ndarray:
    """(w, -x, -y, -z): the inverse rotation of a unit quaternion."""
    out = np.array(q, dtype=float)
    out[..., 1:] *= -1.0
    return out


def inverse(q) -> np.ndarray:
    """q^-1 = q* / |q|^2 (``ValueError`` for a zero quaternion)."""
    q = as_quaternions(q, "q", normalize=False)
    return conjugate(q) / np.sum(q * q, axis=-1, keepdims=True)


def normalize(q) -> np.ndarray:
    """q / |q| (``ValueError`` for zero, NaN or infinite quaternions)."""
    return as_quaternions(q, "q")


def exp(q) -> np.ndarray:
    """Quaternion exponential of (a, v): e^a (cos|v|, sin|v| v/|v|), shape (..., 4).

    A pure quaternion (0, v) maps to the unit quaternion of rotation angle 2|v| about v.
    """
    q = np.asarray(q, dtype=float)
    v = q[..., 1:]
    n = np.linalg.norm(v, axis=-1)
    out = np.empty(np.shape(q))
    out[..., 0] = np.cos(n)
    out[..., 1:] = (np.sinc(n / np.pi))[..., None] * v
    return out * np.exp(q[..., :1])


def log(q) -> np.ndarray:
    """Quaternion logarithm (ln|q|, atan2(|v|, w) v/|v|), shape (..., 4).

    For a unit quaternion the real part is 0 and the vector part is half the rotation
    angle (in [0, pi]) times the axis. Zero quaternions raise ``ValueError``.
    """
    q = as_quaternions(q, "q", normalize=False)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    angle = np.arctan2(s, q[..., 0])
    ratio = np.where(s > 0, angle / np.where(s > 0, s, 1.0), 1.0 / np.where(q[..., 0] != 0, q[..., 0], 1.0))
    out = np.empty(q.shape)
    out[..., 0] = np.log(np.linalg.norm(q, axis=-1))
    out[..., 1:] = ratio[..., None] * v
    return out


def log_vector(q) -> np.ndarray:
    """Vector part (..., 3) of log of (near) unit quaternions (..., 4): half the rotation
    angle times the axis. No validation (the fast form used inside the curves).

    >>> import numpy as np
    >>> log_vector(np.array([np.cos(0.25), np.sin(0.25), 0.0, 0.0])).round(12)
    array([0.25, 0.  , 0.  ])
    """
    q = np.asarray(q, dtype=float)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    w = q[..., 0]
    angle = np.arctan2(s, w)
    safe = s > 1e-300
    ratio = np.where(safe, angle / np.where(safe, s, 1.0), 1.0)
    return ratio[..., None] * v


def exp_vector(v) -> np.ndarray:
    """exp of the pure quaternions (0, v) for v (..., 3): unit quaternions (..., 4), the
    rotation by angle 2|v| about v (the inverse of ``log_vector``). No validation."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v, axis=-1)
    out = np.empty(v.shape[:-1] + (4,))
    out[..., 0] = np.cos(n)
    out[..., 1:] = np.sinc(n / np.pi)[..., None] * v
    return out


_log_vec = log_vector  # the former private names (kept importable)
_exp_vec = exp_vector


def angle_between(a, b) -> np.ndarray:
    """Rotation angle in [0, pi] taking rotation a to rotation b (sign of a, b ignored)."""
    a = as_quaternions(a, "a")
    b = as_quaternions(b, "b")
    d = multiply(conjugate(a), b)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def rotate(q, v) -> np.ndarray:
    """Vectors v (..., 3) rotated by the unit quaternions q (..., 4): q v q*."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def cumulative_product(q, axis: int = 0) -> np.ndarray:
    """Running products p_k = q_k q_(k-1) ... q_0 along ``axis`` (each new factor on the left).

    A parallel prefix scan: log2(n) vectorized passes, renormalized after each pass.
    """
    q = np.moveaxis(np.array(q, dtype=float), axis, 0)
    n = q.shape[0]
    shift = 1
    while shift < n:
        q[shift:] = multiply(q[shift:], q[:-shift])
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
        shift *= 2
    return np.moveaxis(q, 0, axis)


def make_continuous(q, reference=None, axis: int = 0) -> np.ndarray:
    """Hemisphere-consistent signs: each quaternion along ``axis`` is given the sign (q or -q)
    nearest the previous one (the first nearest ``reference`` when given). Same rotations.
    """
    q = np.asarray(q, dtype=float)
    if axis not in (0, -q.ndim):
        q = np.moveaxis(q, axis, 0)
    if q.shape[0] == 0:
        return np.moveaxis(q.copy(), 0, axis)
    flips = np.empty(q.shape[:-1], dtype=bool)
    np.less(np.sum(q[1:] * q[:-1], axis=-1), 0, out=flips[1:])
    flips[0] = False if reference is None else np.sum(q[0] * np.asarray(reference, dtype=float), axis=-1) < 0
    sign = 1.0 - 2.0 * (np.cumsum(flips, axis=0) & 1)  # -1 after an odd number of flips
    out = q * sign[..., None]
    return out if axis in (0, -q.ndim) else np.moveaxis(out, 0, axis)


# ------------------------------------------------------------ matrices, vectors
def to_matrix(q) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (normalized first); M @ v rotates v."""
    q = as_quaternions(q, "q")
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - w * z)
    m[..., 0, 2] = 2 * (x * z + w * y)
    m[..., 1, 0] = 2 * (x * y + w * z)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - w * x)
    m[..., 2, 0] = 2 * (x * z - w * y)
    m[..., 2, 1] = 2 * (y * z + w * x)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def from_matrix(m) -> np.ndarray:
    """Unit quaternions (..., 4) with w >= 0 of rotation matrices (..., 3, 3).

    Robust on every rotation (Shepperd's choice of the largest component). Matrices
    that are not rotations raise ``ValueError``; small scale and shear are removed by
    taking the nearest rotation only when ``m`` is orthogonal to 1e-6.
    """
    m = np.array(m, dtype=float)
    if m.shape[-2:] != (3, 3):
        raise ValueError(f"matrix: expected shape (..., 3, 3), got {m.shape}")
    check_finite(m, "matrix")
    gram = np.einsum("...ji,...jk->...ik", m, m)
    if not np.allclose(gram, np.eye(3), atol=1e-6) or (np.linalg.det(m) < 0).any():
        raise ValueError("matrix: not a rotation (columns must be orthonormal and right-handed); remove scale first")
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    # Four branches, each dividing by its own largest component (Shepperd); pick the best.
    r = np.sqrt(np.maximum(np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22,
                                     1 - m00 + m11 - m22, 1 - m00 - m11 + m22]), 1e-300))
    a, b, c = m21 - m12, m02 - m20, m10 - m01
    d, e, f = m01 + m10, m02 + m20, m12 + m21
    cand = np.stack([
        np.stack([r[0] * r[0], a, b, c], axis=-1) / (2 * r[0])[..., None],
        np.stack([a, r[1] * r[1], d, e], axis=-1) / (2 * r[1])[..., None],
        np.stack([b, d, r[2] * r[2], f], axis=-1) / (2 * r[2])[..., None],
        np.stack([c, e, f, r[3] * r[3]], axis=-1) / (2 * r[3])[..., None],
    ])
    k = np.argmax(r, axis=0)
    q = np.take_along_axis(cand, k[None, ..., None], axis=0)[0]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def to_rotation_vector(q) -> np.ndarray:
    """Rotation vectors (..., 3): angle in [0, pi] times the unit axis (the short way)."""
    q = as_quaternions(q, "q")
    q = np.where(q[..., :1] < 0, -q, q)
    return 2.0 * _log_vec(q)


def from_rotation_vector(r) -> np.ndarray:
    """Unit quaternions (..., 4) of rotation vectors r (..., 3) (angle |r| about r)."""
    r = np.asarray(r, dtype=float)
    if r.shape[-1:] != (3,):
        raise ValueError(f"rotation vector: expected shape (..., 3), got {r.shape}")
    check_finite(r, "rotation vector")
    return _exp_vec(0.5 * r)


def to_axis_angle(q, continuous: bool = False, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Unit axes (..., 3) and angles (...) of quaternions, as Blender's axis-angle mode.

    angle = 2 atan2(|v|, w) in [0, 2 pi] (w < 0 gives angles above pi, so a
    hemisphere-continuous sequence stays continuous); the identity has axis (0, 1, 0)
    as in Blender. With ``continuous`` the sequence along ``axis`` is made continuous:
    each axis is flipped (with its angle negated) to lie nearest the previous one and
    the angles are unwrapped by 2 pi steps.
    """
    q = as_quaternions(q, "q")
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    small = s < 1e-300
    ax = np.where(small[..., None], np.array([0.0, 1.0, 0.0]), v / np.where(small, 1.0, s)[..., None])
    if not continuous:
        return ax, angle
    ax = np.moveaxis(ax, axis if axis >= 0 else axis + q.ndim - 1, 0)
    angle = np.moveaxis(angle, axis if axis >= 0 else axis + q.ndim - 1, 0)
    if ax.shape[0] > 1:
        dots = np.sum(ax[1:] * ax[:-1], axis=-1)
        # an axis of a (near) zero rotation carries no information: never flip there
        flip = (dots < 0) & (np.abs(np.sin(angle[1:] / 2)) > 1e-12)
        flips = np.concatenate([np.zeros((1,) + flip.shape[1:], dtype=bool), flip])
        sign = np.where(np.cumsum(flips, axis=0) % 2 == 1, -1.0, 1.0)
        ax = ax * sign[..., None]
        angle = np.unwrap(angle * sign, axis=0)
    back = axis if axis >= 0 else axis + q.ndim - 1
    return np.moveaxis(ax, 0, back), np.moveaxis(angle, 0, back)


def from_axis_angle(axis, angle) -> np.ndarray:
    """Unit quaternions (..., 4) rotating by ``angle`` (radians) about ``axis`` (..., 3).

    The axis is normalized; a zero axis raises ``ValueError``.
    """
    ax = np.asarray(axis, dtype=float)
    ang = np.asarray(angle, dtype=float)
    if ax.shape[-1:] != (3,):
        raise ValueError(f"axis: expected shape (..., 3), got {ax.shape}")
    check_finite(ax, "axis")
    check_finite(ang, "angle")
    n = np.linalg.norm(ax, axis=-1)
    if (n < 1e-300).any():
        raise ValueError("axis: a rotation axis must be non-zero")
    half = 0.5 * ang
    shape = np.broadcast_shapes(ax.shape[:-1], ang.shape)
    out = np.empty(shape + (4,))
    out[..., 0] = np.cos(half)
    out[..., 1:] = (np.sin(half) / n)[..., None] * ax
    return out
