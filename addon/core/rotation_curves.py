"""Rotation curves through keys at non-uniform times: slerp, squad, Catmull-Rom on the sphere.

Every rotation curve is callable on an array of times and returns unit quaternions
t.shape + (4,) in Blender's order (w, x, y, z). Keys are made hemisphere-consistent
first (each key the sign nearest the previous), so q and -q keys never make a long turn.
Angular velocity and acceleration are exact (derivative jets, no finite differences),
in rad per unit time (per unit time squared), in the world frame by default
(omega = 2 q' q*) or the body frame (2 q* q'). Curves also speak the speed protocol
of ``arclength``: ``domain``, ``breakpoints``, ``speed(t)`` = |angular velocity|,
``cyclic`` = False, so their arc length is the total angle turned.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .arclength import ArcLengthTable
from .quaternion import as_quaternions, conjugate, exp_vector, log_vector, make_continuous, multiply
from .quaternion_jets import jconst, jexp_fixed, jmul, jslerp
from .validation import as_increasing, as_parameters

__all__ = ["ConstantAngularSpeed", "RotationCurve", "Slerp", "SphericalCatmullRom", "Squad"]

FRAMES = ("world", "body")
_NO_TURN = 1e-12  # rad: a total turn this small is rounding (1e-159 made 1/sigma^3 overflow to NaN)
_STILL = 1e-60  # angular speeds below this times the mean one count as standing still
SIDES = ("right", "left")


def check_keys(times, quaternions, min_count: int) -> tuple[np.ndarray, np.ndarray]:
    """Validated key times (n,) strictly increasing and unit, hemisphere-consistent keys (n, 4)."""
    q = as_quaternions(quaternions, "quaternions", min_count=min_count)
    t = as_increasing(times, "times")
    if t.shape[0] != q.shape[0]:
        raise ValueError(f"times: expected one time per quaternion ({q.shape[0]}), got {t.shape[0]}")
    return t, make_continuous(q)


def relative_logs(q: np.ndarray) -> np.ndarray:
    """log(q_i^-1 q_(i+1)) vector parts (n-1, 3): half-angle times axis, body frame."""
    return log_vector(multiply(conjugate(q[:-1]), q[1:]))


class RotationCurve(ABC):
    """Base of the rotation curves: evaluation, angular velocity and acceleration, speed.

    Subclasses set ``self._breaks`` (segment joints) and implement ``_jets(t, order, side)``
    returning [q, dq/dt, d2q/dt2][: order + 1], each t.shape + (4,).
    """

    cyclic = False
    _breaks: np.ndarray

    @property
    def domain(self) -> tuple[float, float]:
        """(t_start, t_end): the first and last key time (or the knot domain)."""
        return float(self._breaks[0]), float(self._breaks[-1])

    @property
    def breakpoints(self) -> np.ndarray:
        """Times (1-D) where the curve's pieces join: the key times for interpolating curves."""
        return self._breaks.copy()

    def __repr__(self) -> str:
        return f"<{type(self).__name__}: {self._breaks.size - 1} segments over {self.domain}>"

    # ------------------------------------------------------------- lookup
    def _locate(self, t, side: str = "right") -> tuple[np.ndarray, np.ndarray]:
        """Segment index and clamped time for each t (``ValueError`` outside the domain).

        At a joint, ``side`` "right" takes the segment starting there, "left" the one ending.
        """
        if side not in SIDES:
            raise ValueError(f"side must be one of {SIDES}, got {side!r}")
        t = as_parameters(t)
        a, b = self._breaks[0], self._breaks[-1]
        slack = 1e-12 * max(b - a, abs(a), abs(b))
        if t.size and (t.min() < a - slack or t.max() > b + slack):
            raise ValueError(f"t must lie in the domain [{a}, {b}]; got values in [{t.min()}, {t.max()}]")
        t = np.clip(t, a, b)
        seg = np.searchsorted(self._breaks, t, side=side) - 1
        return np.clip(seg, 0, self._breaks.size - 2), t

    @abstractmethod
    def _jets(self, t: np.ndarray, order: int, side: str) -> list[np.ndarray]:
        """[q, dq/dt, ...] up to ``order`` at times t (unnormalized q allowed): what each curve defines."""

    def _shaped_jets(self, t, order: int, side: str) -> list[np.ndarray]:
        """``_jets`` with every output of shape t.shape + (4,) (the shape rule)."""
        shape = np.shape(t) + (4,)
        return [np.reshape(x, shape) for x in self._jets(t, order, side)]

    # --------------------------------------------------------- evaluation
    def __call__(self, t, side: str = "right") -> np.ndarray:
        """Unit quaternions t.shape + (4,) at times t (domain-clamped within 1e-12)."""
        q = self._shaped_jets(t, 0, side)[0]
        return q / np.linalg.norm(q, axis=-1, keepdims=True)

    def derivatives(self, t, order: int = 2, side: str = "right") -> list[np.ndarray]:
        """[q, dq/dt, d2q/dt2][: order + 1] at times t, each t.shape + (4,), exact."""
        if order not in (0, 1, 2):
            raise ValueError(f"order must be 0, 1 or 2, got {order}")
        return self._shaped_jets(t, order, side)

    def angular_velocity(self, t, frame: str = "world", side: str = "right") -> np.ndarray:
        """Angular velocity t.shape + (3,) in rad per unit time (world: 2 q' q*, body: 2 q* q')."""
        q, dq = self._shaped_jets(t, 1, side)
        return 2.0 * _frame_product(q, dq, frame)

    def angular_acceleration(self, t, frame: str = "world", side: str = "right") -> np.ndarray:
        """d/dt of the angular velocity, t.shape + (3,), rad per unit time squared.

        World frame: 2 q'' q*; body frame: 2 q* q'' (each the derivative of the angular
        velocity in its own frame).
        """
        q, _, ddq = self._shaped_jets(t, 2, side)
        return 2.0 * _frame_product(q, ddq, frame)

    def speed(self, t) -> np.ndarray:
        """Angular speed |omega| (rad per unit time), shape t.shape: the arc-length integrand."""
        q, dq = self._shaped_jets(t, 1, "right")
        return 2.0 * np.linalg.norm(dq, axis=-1) / np.linalg.norm(q, axis=-1)

    def total_angle(self, tol: float = 1e-10) -> float:
        """Total angle turned over the domain (radians): the integral of the angular speed."""
        return float(ArcLengthTable(self, tol=tol).length)


def _frame_product(q: np.ndarray, d: np.ndarray, frame: str) -> np.ndarray:
    if frame == "world":
        return multiply(d, conjugate(q))[..., 1:]
    if frame == "body":
        return multiply(conjugate(q), d)[..., 1:]
    raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")


def _local(breaks: np.ndarray, seg: np.ndarray, t: np.ndarray, order: int) -> list[np.ndarray]:
    """The local parameter u = (t - t_i) / h_i as a jet in t."""
    h = breaks[seg + 1] - breaks[seg]
    u = [(t - breaks[seg]) / h, 1.0 / h, np.zeros_like(h)]
    return u[: order + 1]


class Slerp(RotationCurve):
    """Piecewise spherical linear interpolation through keys (n >= 2) at increasing times.

    Constant angular speed within each segment, the short way between keys; only C0
    at the keys. ``times`` (n,), ``quaternions`` (n, 4) in (w, x, y, z).

    >>> import numpy as np
    >>> half_turn_z = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    >>> Slerp([0.0, 2.0], half_turn_z)(1.0).round(12).tolist()  # a quarter turn about z
    [0.707106781187, 0.0, 0.0, 0.707106781187]
    >>> round(Slerp([0.0, 2.0], half_turn_z).total_angle(), 12)  # radians
    3.14159265359
    """

    def __init__(self, times, quaternions):
        self.times, self.quaternions = check_keys(times, quaternions, 2)
        self._breaks = self.times
        self._omega = relative_logs(self.quaternions)

    def _jets(self, t, order, side):
        seg, t = self._locate(t, side)
        u = _local(self._breaks, seg, t, order)
        e = jexp_fixed(self._omega[seg], u)
        return jmul(jconst(self.quaternions[seg], order), e, multiply)


class Squad(RotationCurve):
    """Shoemake's spherical quadrangle interpolation, C1, correct for non-uniform times.

    Segment i: slerp(slerp(q_i, q_i+1, u), slerp(a_i, b_i, u), 2u(1 - u)). The inner
    quaternions scale the neighbouring key steps by the ratio of the segment lengths,
    so the angular velocity at each key is the same from both sides (the tangent is the
    mean of the two per-time log steps), as numpy-quaternion's ``squad``; the end
    segments use a_0 = q_0 and b_(n-2) = q_(n-1). Needs n >= 2 keys. Where neighbouring
    keys are so far apart (about 140 degrees) that the inner slerp's ends drift more than a
    half turn apart, numpy-quaternion jumps to the other sign mid-segment; this one keeps
    its sign and stays continuous (and C1).
    """

    def __init__(self, times, quaternions):
        self.times, self.quaternions = check_keys(times, quaternions, 2)
        t, q = self.times, self.quaternions
        self._breaks = t
        n = q.shape[0]
        v = relative_logs(q)  # v[i] = log(q_i^-1 q_i+1)
        h = np.diff(t)
        a = q[:-1].copy()  # outgoing inner quaternion of segment i (at key i)
        b = q[1:].copy()  # incoming inner quaternion of segment i (at key i+1)
        if n > 2:
            inner = (-v[1:] + v[:-1] * (h[1:] / h[:-1])[:, None]) * 0.25
            a[1:] = multiply(q[1:-1], exp_vector(inner))
            inner_b = -(v[1:] * (h[:-1] / h[1:])[:, None] - v[:-1]) * 0.25
            b[:-1] = multiply(q[1:-1], exp_vector(inner_b))
        # Each inner quaternion takes the sign of its own key, and the inner slerps keep their
        # sign along the segment: continuous and C1 even where the quadrangle is wide (the
        # short way is taken at both ends, where it matters for the tangents).
        a = np.where(np.sum(a * q[:-1], axis=-1, keepdims=True) < 0, -a, a)
        b = np.where(np.sum(b * q[1:], axis=-1, keepdims=True) < 0, -b, b)
        self._a, self._b = a, b
        self._omega = v
        self._mu = log_vector(multiply(conjugate(a), b))
        # value path: q_i exp(u w) = cos(u |w|) q_i + sin(u |w|) q_i (0, w/|w|), per component
        self._fast = [_arc_table(q[:-1], v), _arc_table(a, self._mu)]

    def __call__(self, t, side: str = "right") -> np.ndarray:
        """Unit quaternions t.shape + (4,) at times t (sine-form slerps, one pass)."""
        seg, t = self._locate(t, side)
        u = (t - self._breaks[seg]) / np.diff(self._breaks)[seg]
        p = _arc_values(self._fast[0], seg, u)
        s = _arc_values(self._fast[1], seg, u)
        h = 2.0 * u * (1.0 - u)
        cos_o = p[0] * s[0] + p[1] * s[1] + p[2] * s[2] + p[3] * s[3]
        omega = np.arccos(np.clip(cos_o, -1.0, 1.0))
        sin_o = np.sin(omega)
        tiny = sin_o < 1e-9
        inv = 1.0 / np.where(tiny, 1.0, sin_o)
        w1 = np.where(tiny, 1.0 - h, np.sin((1.0 - h) * omega) * inv)
        w2 = np.where(tiny, h, np.sin(h * omega) * inv)
        out = np.empty(np.shape(t) + (4,))
        for k in range(4):
            out[..., k] = w1 * p[k] + w2 * s[k]
        return out / np.linalg.norm(out, axis=-1, keepdims=True)

    def speed(self, t) -> np.ndarray:
        """Angular speed |omega| (rad per unit time), shape t.shape: the two arcs and the
        slerp between them with their first derivatives, component-major, in one pass (the
        arc-length integrand; the jets' numbers to rounding)."""
        seg, t = self._locate(t, "right")
        shape = np.shape(t)
        seg, t = seg.reshape(-1), t.reshape(-1)
        h = np.diff(self._breaks)[seg]
        u = (t - self._breaks[seg]) / h
        p, dp = _arc_slopes(self._fast[0], seg, u)
        s, ds = _arc_slopes(self._fast[1], seg, u)
        q, dq = _slerp_rows_slope(p, dp, s, ds, 2.0 * u * (1.0 - u), 2.0 - 4.0 * u)
        return (2.0 * np.sqrt(np.einsum("kn,kn->n", dq, dq) / np.einsum("kn,kn->n", q, q)) / h).reshape(shape)

    def _jets(self, t, order, side):
        seg, t = self._locate(t, side)
        u = _local(self._breaks, seg, t, order)
        p = jmul(jconst(self.quaternions[seg], order), jexp_fixed(self._omega[seg], u), multiply)
        s = jmul(jconst(self._a[seg], order), jexp_fixed(self._mu[seg], u), multiply)
        h = [2 * u[0] * (1 - u[0])] + ([2 * u[1] * (1 - 2 * u[0])] if order > 0 else [])
        if order > 1:
            h.append(-4 * u[1] * u[1] + 2 * u[2] * (1 - 2 * u[0]))
        return jslerp(p, s, h, shortest=False)


def _arc_table(start: np.ndarray, omega: np.ndarray) -> tuple:
    """Per-segment data for start exp(u omega): |omega|, and start, start (0, axis) by component."""
    theta = np.linalg.norm(omega, axis=-1)
    axis = omega / np.where(theta > 0, theta, 1.0)[:, None]
    side = multiply(start, np.concatenate([np.zeros((axis.shape[0], 1)), axis], axis=1))
    by_component = [np.ascontiguousarray(start[:, k]) for k in range(4)]
    return theta, by_component, [np.ascontiguousarray(side[:, k]) for k in range(4)]


def _arc_values(table: tuple, seg: np.ndarray, u: np.ndarray) -> list[np.ndarray]:
    theta, start, side = table
    a = theta[seg] * u
    c, s = np.cos(a), np.sin(a)
    return [c * start[k][seg] + s * side[k][seg] for k in range(4)]


def _arc_slopes(table: tuple, seg: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``_arc_values`` (4, N) and their derivatives d/du (4, N)."""
    theta, start, side = table
    th = theta[seg]
    a = th * u
    c, s = np.cos(a), np.sin(a)
    p0, p1 = np.stack([x[seg] for x in start]), np.stack([x[seg] for x in side])
    return c * p0 + s * p1, th * (c * p1 - s * p0)


def _slerp_rows(a: np.ndarray, b: np.ndarray, u: np.ndarray) -> np.ndarray:
    """a (a^-1 b)^u for unit quaternions a, b (..., 4, n) stored component-major, u (n,),
    without taking the short way (as ``jslerp(shortest=False)``): (sin((1 - u) phi) a +
    sin(u phi) b) / sin(phi), phi = acos(a . b); (1 - u) a + u b where sin(phi) < 1e-12.
    On the de Casteljau levels phi <= pi / 2 (neighbouring controls are hemisphere-
    continuous), where acos loses digits only near 0, and there the weights are u and 1 - u
    to far better than rounding."""
    phi = np.arccos(np.clip(np.einsum("...kn,...kn->...n", a, b), -1.0, 1.0))
    sin_phi = np.sin(phi)
    tiny = sin_phi < 1e-12
    inv = 1.0 / np.where(tiny, 1.0, sin_phi)
    w1 = np.where(tiny, 1.0 - u, np.sin((1.0 - u) * phi) * inv)
    w2 = np.where(tiny, u, np.sin(u * phi) * inv)
    out = w1[..., None, :] * a
    out += w2[..., None, :] * b
    return out


class SphericalCatmullRom(RotationCurve):
    """Catmull-Rom on the sphere through keys (n >= 2) at non-uniform times, C1.

    The tangent at key i weights the per-time rotation rates of the neighbouring
    steps by the other step's length (the non-uniform Catmull-Rom / Barry-Goldman
    tangent); each segment is the cubic Bezier of slerps (de Casteljau on the sphere)
    over the key and control rotations exp(-w dt_in / 3) q_i, exp(w dt_out / 3) q_i.
    Open ends are natural (the second control halfway from the key to the third control,
    as b1 = (b0 + b2) / 2 in the plane). Inner segments equal the ``splines`` package's
    ``quaternion.CatmullRom``; its ends put the second control halfway to the next key.
    """

    def __init__(self, times, quaternions):
        self.times, self.quaternions = check_keys(times, quaternions, 2)
        self._breaks = self.times
        self.control_rotations, self._steps, self._fast = _catmull_rom_tables(self.times, self.quaternions)

    def __call__(self, t, side: str = "right") -> np.ndarray:
        """Unit quaternions t.shape + (4,) at times t (de Casteljau of sine-form slerps, one pass;
        the same rotations as the jets to rounding)."""
        seg, t = self._locate(t, side)
        shape = np.shape(t)
        seg, t = seg.reshape(-1), t.reshape(-1)
        u = (t - self._breaks[seg]) / np.diff(self._breaks)[seg]
        return _catmull_rom_values(self._fast, seg, u).T.reshape(shape + (4,))

    def speed(self, t) -> np.ndarray:
        """Angular speed |omega| (rad per unit time), shape t.shape: the de Casteljau slerps
        with their first derivatives, component-major, in one pass (the arc-length
        integrand; the jets' numbers to rounding)."""
        seg, t = self._locate(t, "right")
        shape = np.shape(t)
        seg, t = seg.reshape(-1), t.reshape(-1)
        h = np.diff(self._breaks)[seg]
        u = (t - self._breaks[seg]) / h
        q, dq = _catmull_rom_slopes(self._fast, seg, u)
        return (2.0 * np.sqrt(np.einsum("kn,kn->n", dq, dq) / np.einsum("kn,kn->n", q, q)) / h).reshape(shape)

    def _jets(self, t, order, side):
        seg, t = self._locate(t, side)
        u = _local(self._breaks, seg, t, order)
        c = self.control_rotations[seg]
        steps = self._steps[seg]
        level = [jmul(jconst(c[..., r, :], order), jexp_fixed(steps[..., r, :], u), multiply) for r in range(3)]
        while len(level) > 1:
            level = [jslerp(level[r], level[r + 1], u, shortest=False) for r in range(len(level) - 1)]
        return level[0]


def _halfway(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """slerp(a, b, 1/2), the short way, for rotations a, b (..., 4): one pair or a stack. The
    dot products are ``np.dot``'s (a batched matmul takes the same BLAS dot), so a stack
    gives the very numbers of its rows one by one."""
    dot = np.matmul(a[..., None, :], b[..., :, None])[..., 0]
    b = np.where(dot >= 0, b, -b)
    m = a + b
    return m / np.sqrt(np.matmul(m[..., None, :], m[..., :, None])[..., 0])


def _catmull_rom_tables(t: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple]:
    """(control rotations (..., m, 4, 4), steps (..., m, 3, 3), value tables) of the spherical
    Catmull-Rom through hemisphere-consistent keys q (..., n, 4) at times t (n,), n >= 2:
    one key set, or a stack of them sharing the times (leading axes), in one pass."""
    n = q.shape[-2]
    h = np.diff(t)
    # world-frame per-time rates of each step: log(q_i+1 q_i^-1) / h_i
    rate = log_vector(multiply(q[..., 1:, :], conjugate(q[..., :-1, :]))) / h[:, None]
    ctrl = np.empty(q.shape[:-2] + (n - 1, 4, 4))
    ctrl[..., 0, :], ctrl[..., 3, :] = q[..., :-1, :], q[..., 1:, :]
    if n == 2:
        step = exp_vector(rate[..., 0, :] * h[0] / 3)
        ctrl[..., 0, 1, :] = multiply(step, q[..., 0, :])
        ctrl[..., 0, 2, :] = multiply(conjugate(step), q[..., 1, :])
    else:
        dp, dn = h[:-1, None], h[1:, None]
        w = (dn * rate[..., :-1, :] + dp * rate[..., 1:, :]) / (dp + dn)  # tangent at keys 1..n-2
        before = multiply(exp_vector(-w * dp / 3), q[..., 1:-1, :])
        after = multiply(exp_vector(w * dn / 3), q[..., 1:-1, :])
        ctrl[..., 1:, 1, :] = after
        ctrl[..., :-1, 2, :] = before
        ctrl[..., 0, 1, :] = _halfway(q[..., 0, :], before[..., 0, :])
        ctrl[..., -1, 2, :] = _halfway(q[..., -1, :], after[..., -1, :])
    ctrl = make_continuous(ctrl, axis=-2)
    steps = log_vector(multiply(conjugate(ctrl[..., :-1, :]), ctrl[..., 1:, :]))  # (..., m, 3, 3)
    # value path: the three first-level slerps c_r exp(u step_r) = cos(u theta) c_r + sin(u theta) side_r,
    # component-major (..., 3, 4, m) so that each step below is one array operation for all three
    theta = np.linalg.norm(steps, axis=-1)  # (..., m, 3)
    axis = steps / np.where(theta > 0, theta, 1.0)[..., None]
    side_r = multiply(ctrl[..., :3, :], np.concatenate([np.zeros(axis.shape[:-1] + (1,)), axis], axis=-1))
    fast = tuple(np.ascontiguousarray(x) for x in (np.swapaxes(theta, -1, -2), np.moveaxis(ctrl[..., :3, :], -3, -1),
                                                   np.moveaxis(side_r, -3, -1)))
    return ctrl, steps, fast


def _catmull_rom_values(fast: tuple, seg: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4, N), component-major, of the Catmull-Rom value tables ``fast``
    (``_catmull_rom_tables``) on segments seg (N,) at local parameters u (N,)."""
    theta, start, side_r = fast
    a = theta[..., seg] * u  # (..., 3, N)
    level = start[..., seg]  # (..., 3, 4, N), then cos(a) start + sin(a) side in place
    level *= np.cos(a)[..., None, :]
    turn = side_r[..., seg]
    turn *= np.sin(a)[..., None, :]
    level += turn
    while level.shape[-3] > 1:
        level = _slerp_rows(level[..., :-1, :, :], level[..., 1:, :, :], u)
    q = level[..., 0, :, :]
    return q / np.sqrt(np.einsum("...kn,...kn->...n", q, q))[..., None, :]


def _series_g() -> np.ndarray:
    """Coefficients c (n, i) of N(v, phi) = v cos(v phi) sin(phi) - sin(v phi) cos(phi)
    = sum_n phi^(2n+1) (-1)^n sum_i c[n, i] v^(2i+1), for n = 1 .. 5."""
    from math import factorial as f

    out = np.zeros((5, 6))
    for n in range(1, 6):
        for i in range(n + 1):
            j = n - i
            out[n - 1, i] = (-1) ** n * (1 / (f(2 * i) * f(2 * j + 1)) - 1 / (f(2 * i + 1) * f(2 * j)))
    return out


_G_SERIES = _series_g()
_G_SMALL = 0.05  # rad: below, G(v, phi) by its series (the closed form cancels as phi^2)


def _g_weight(v: np.ndarray, phi: np.ndarray, sin_phi: np.ndarray, cos_phi: np.ndarray, cos_v: np.ndarray,
              sin_v: np.ndarray) -> np.ndarray:
    """G(v, phi) = d/dphi (sin(v phi) / sin(phi)) / sin(phi), smooth to phi = 0 (v (1 - v^2) / 3
    there): the slerp weight's response to the angle, per unit of -d(a . b); cos_v, sin_v
    are cos(v phi), sin(v phi)."""
    small = phi < _G_SMALL
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (v * cos_v * sin_phi - sin_v * cos_phi) / (sin_phi * sin_phi * sin_phi)
    if not small.any():
        return out
    vs, ps = v[small], phi[small]
    v2, p2 = vs * vs, ps * ps
    acc = np.zeros_like(vs)
    for n in range(_G_SERIES.shape[0] - 1, -1, -1):  # sum_n N_n(v) phi^(2n - 2), Horner in phi^2
        c = _G_SERIES[n]
        poly = np.zeros_like(vs)
        for k in range(n + 1, -1, -1):
            poly = poly * v2 + c[k]
        acc = acc * p2 + poly * vs
    ratio = np.where(ps > 0, ps / np.where(ps > 0, np.sin(ps), 1.0), 1.0)
    out[small] = acc * ratio**3
    return out


def _slerp_rows_slope(a, da, b, db, u, du=1.0):
    """``_slerp_rows`` and its derivative in x, for ends a, b (..., 4, n) moving at da, db
    (d/dx) and the slerp's parameter u (n,) at du (d/dx): r = w1 a + w2 b,
    w1 = sin((1 - u) phi) / sin(phi), w2 = sin(u phi) / sin(phi), phi = acos(a . b), with
    dw = dw/du du + G d(a . b)/dx (``_g_weight``)."""
    cos_phi = np.clip(np.einsum("...kn,...kn->...n", a, b), -1.0, 1.0)
    phi = np.arccos(cos_phi)
    sin_phi = np.sin(phi)
    tiny = sin_phi < 1e-12
    inv = 1.0 / np.where(tiny, 1.0, sin_phi)
    v1, v2 = np.broadcast_to(1.0 - u, phi.shape), np.broadcast_to(u, phi.shape)
    c1, s1 = np.cos(v1 * phi), np.sin(v1 * phi)
    c2, s2 = np.cos(v2 * phi), np.sin(v2 * phi)
    w1 = np.where(tiny, v1, s1 * inv)
    w2 = np.where(tiny, v2, s2 * inv)
    ratio = np.where(tiny, 1.0, phi * inv)
    ddot = np.einsum("...kn,...kn->...n", da, b) + np.einsum("...kn,...kn->...n", a, db)
    dw1 = -ratio * c1 * du - _g_weight(v1, phi, sin_phi, cos_phi, c1, s1) * ddot
    dw2 = ratio * c2 * du - _g_weight(v2, phi, sin_phi, cos_phi, c2, s2) * ddot
    out = w1[..., None, :] * a
    out += w2[..., None, :] * b
    slope = dw1[..., None, :] * a
    slope += w1[..., None, :] * da
    slope += dw2[..., None, :] * b
    slope += w2[..., None, :] * db
    return out, slope


def _catmull_rom_slopes(fast: tuple, seg: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quaternions (4, N), unnormalized (unit to rounding), and their derivatives d/du (4, N)
    of the Catmull-Rom value tables ``fast`` on segments seg (N,) at local parameters u (N,)."""
    theta, start, side_r = fast
    th = theta[..., seg]  # (3, N)
    a = th * u
    c, s = np.cos(a)[..., None, :], np.sin(a)[..., None, :]
    p0, p1 = start[..., seg], side_r[..., seg]
    level = c * p0 + s * p1
    slope = th[..., None, :] * (c * p1 - s * p0)
    while level.shape[-3] > 1:
        level, slope = _slerp_rows_slope(level[..., :-1, :, :], slope[..., :-1, :, :], level[..., 1:, :, :],
                                         slope[..., 1:, :, :], u)
    return level[..., 0, :, :], slope[..., 0, :, :]


class ConstantAngularSpeed(RotationCurve):
    """Any rotation curve re-timed to constant angular speed over the same domain.

    The path on the sphere is unchanged; time is re-mapped through the arc length of the
    rotation (its total angle, ``arclength.ArcLengthTable`` to ``tol``), so the angle
    turned grows linearly from the first to the last time. ``angular_speed`` (rad per
    unit time) = ``total_angle`` / (t1 - t0). Breakpoints are the times the original
    breakpoints are reached. Where the original curve stands still (zero angular speed)
    the re-timed one passes through without stopping. The inverse of the arc length is a
    quintic Hermite interpolant refined to ``tol`` times the domain's width in time (the
    table's exact inverse is used only where the angular speed nearly vanishes).
    """

    def __init__(self, curve, tol: float = 1e-10):
        for attr in ("domain", "breakpoints", "speed", "_jets"):
            if not hasattr(curve, attr):
                raise ValueError(f"curve: expected a rotation curve (with {attr}), got {type(curve).__name__}")
        self.curve = curve
        self.table = ArcLengthTable(curve, tol=tol)
        a, b = curve.domain
        length = float(self.table.length)
        if not length > _NO_TURN:
            raise ValueError(f"the rotation curve does not turn (total angle {length:.3g} rad, at most {_NO_TURN:g}); "
                             "there is nothing to re-time")
        self.total_angle_turned = length
        self.angular_speed = length / (b - a)
        self._t0 = a
        self._orig_breaks = np.asarray(curve.breakpoints, dtype=float)
        self._s_breaks = self.table.s(self._orig_breaks)
        mapped = a + self._s_breaks / self.angular_speed
        mapped = np.unique(np.clip(mapped, a, b))
        mapped[0], mapped[-1] = a, b
        self._breaks = mapped
        self._build_inverse(tol)

    # The table's inverse t(s) integrates the speed afresh for every target; for bulk
    # evaluation a quintic Hermite interpolant of tau(s) (slopes 1/sigma, -sigma'/sigma^3 from
    # the curve's exact derivatives) is built once, refined until it agrees with table.t at
    # every interval's midpoint, and table.t is kept only where the speed nearly vanishes.
    # Each round measures only what is new: the slopes at the nodes added and table.t at the
    # midpoints of the intervals they split (every value is computed per node or per target,
    # so the interpolant is the very one of measuring everything afresh each round).
    def _build_inverse(self, tol: float) -> None:
        a, b = self.curve.domain
        edges = np.unique(np.concatenate([self.table.panel_t, np.asarray(self.curve.breakpoints, dtype=float)]))
        edges = edges[(edges >= a) & (edges <= b)]
        nodes = np.unique(np.concatenate([edges, 0.5 * (edges[1:] + edges[:-1])]))
        s_nodes = self._distances(nodes)
        slopes = self._node_slopes(nodes)  # (right, left), each (sigma, 1/sigma, -sigma'/sigma^3) per node
        exact = np.full(nodes.size - 1, np.nan)  # table.t at each interval's midpoint, once known
        limit = max(tol, 1e-13) * (b - a)
        for _ in range(12):
            data = self._hermite_from(nodes, s_nodes, slopes)
            s_mid = 0.5 * (s_nodes[1:] + s_nodes[:-1])
            todo = np.isnan(exact)
            exact[todo] = self.table.t(s_mid[todo])
            approx = self._hermite_eval(data, s_mid)
            bad = ~(np.abs(approx - exact) <= limit) & ~data[-1]
            if not bad.any() or nodes.size > 200_000:
                break
            added = exact[bad]
            new_slopes = self._node_slopes(added)
            origin = np.concatenate([np.arange(nodes.size), np.full(added.size, -1)])
            nodes = np.concatenate([nodes, added])
            s_nodes = np.concatenate([s_nodes, s_mid[bad]])
            order = np.argsort(nodes, kind="stable")
            nodes, s_nodes, origin = nodes[order], s_nodes[order], origin[order]
            slopes = tuple(tuple(np.concatenate([old, new])[order] for old, new in zip(o, n))
                           for o, n in zip(slopes, new_slopes))
            kept = (origin[:-1] >= 0) & (origin[1:] == origin[:-1] + 1)  # intervals not split
            was = exact
            exact = np.full(nodes.size - 1, np.nan)
            exact[kept] = was[origin[:-1][kept]]
        self._inverse = data

    def _distances(self, nodes: np.ndarray) -> np.ndarray:
        """table.s at increasing nodes: at a panel's start it is the table's own cumulative
        entry (what table.s gives there, 0 from the panel's start), elsewhere table.s."""
        table = self.table
        edge = np.clip(np.searchsorted(table.panel_t, nodes), 0, table.n_panels - 1)
        at_edge = table.panel_t[edge] == nodes
        s = np.empty(nodes.size)
        s[at_edge] = table.panel_s[edge[at_edge]]
        s[~at_edge] = table.s(nodes[~at_edge])
        return s

    def _node_slopes(self, nodes: np.ndarray) -> tuple:
        """Per node, from the right and from the left: (sigma, 1/sigma, -sigma'/sigma^3), the
        angular speed and tau's first two derivatives in s. The two sides differ only at the
        curve's breakpoints, where the left side is evaluated separately."""
        right = self._slopes(self.curve._jets(nodes, 2, "right"))
        joint = np.flatnonzero(np.isin(nodes, np.asarray(self.curve.breakpoints, dtype=float)))
        if joint.size == 0:
            return right, right
        at_joint = self._slopes(self.curve._jets(nodes[joint], 2, "left"))
        left = tuple(x.copy() for x in right)
        for x, y in zip(left, at_joint):
            x[joint] = y
        return right, left

    def _slopes(self, jets: list) -> tuple:
        q, dq, ddq = jets
        w = 2.0 * multiply(dq, conjugate(q))[..., 1:]
        acc = 2.0 * multiply(ddq, conjugate(q))[..., 1:]
        sigma = np.linalg.norm(w, axis=-1)
        # where the curve stands still the slopes of tau(s) are infinite: such intervals are
        # ``slow`` (the table's inverse serves them), so their slopes are set to 0, not
        # computed (1 / sigma^3 overflows, and 0 / 0 at a hold made NaN)
        live = sigma > _STILL * self.angular_speed
        safe = np.where(live, sigma, 1.0)
        dsigma = np.sum(w * acc, axis=-1) / safe
        return sigma, np.where(live, 1.0 / safe, 0.0), np.where(live, -dsigma / safe**3, 0.0)

    def _hermite_from(self, nodes: np.ndarray, s_nodes: np.ndarray, slopes: tuple) -> tuple:
        right, left = slopes
        h = np.diff(s_nodes)
        slow = (np.minimum(right[0][:-1], left[0][1:]) < 1e-6 * self.angular_speed) | (h <= 0)
        return (nodes, s_nodes, h, (right[1][:-1], right[2][:-1]), (left[1][1:], left[2][1:]), slow)

    def _hermite_data(self, nodes: np.ndarray, s_nodes: np.ndarray) -> tuple:
        """The interpolant's data over nodes (k,) with their distances s_nodes (k,)."""
        return self._hermite_from(nodes, s_nodes, self._node_slopes(nodes))

    @staticmethod
    def _hermite_eval(data: tuple, s: np.ndarray) -> np.ndarray:
        nodes, s_nodes, h, (m0, a0), (m1, a1), _slow = data
        i = np.clip(np.searchsorted(s_nodes, s, side="right") - 1, 0, h.size - 1)
        hi = h[i]
        x = (s - s_nodes[i]) / np.where(hi > 0, hi, 1.0)
        x2, x3 = x * x, x * x * x
        x4, x5 = x3 * x, x3 * x2
        return (nodes[i] * (1 - 10 * x3 + 15 * x4 - 6 * x5) + hi * m0[i] * (x - 6 * x3 + 8 * x4 - 3 * x5)
                + hi * hi * a0[i] * 0.5 * (x2 - 3 * x3 + 3 * x4 - x5) + hi * hi * a1[i] * 0.5 * (x3 - 2 * x4 + x5)
                + hi * m1[i] * (-4 * x3 + 7 * x4 - 3 * x5) + nodes[i + 1] * (10 * x3 - 15 * x4 + 6 * x5))

    def _original(self, s: np.ndarray) -> np.ndarray:
        """tau(s): the interpolant, and the table's exact inverse on near-stationary intervals."""
        data = self._inverse
        tau = self._hermite_eval(data, s)
        i = np.clip(np.searchsorted(data[1], s, side="right") - 1, 0, data[2].size - 1)
        slow = data[-1][i]
        if slow.any():
            tau = np.where(slow, 0.0, tau)
            tau[slow] = self.table.t(s[slow])
        # at a breakpoint's distance, land on the original breakpoint exactly, so that a
        # one-sided evaluation there (side="left"/"right") picks the intended segment
        j = np.clip(np.searchsorted(self._s_breaks, s), 1, self._s_breaks.size - 1)
        j = np.where(np.abs(self._s_breaks[j - 1] - s) < np.abs(self._s_breaks[j] - s), j - 1, j)
        at_break = np.abs(self._s_breaks[j] - s) <= 1e-12 * self.table.length
        tau = np.where(at_break, self._orig_breaks[j], tau)
        a, b = self.curve.domain
        return np.clip(tau, a, b)

    def original_time(self, t) -> np.ndarray:
        """Time of the original curve reached at re-timed time t (same shape)."""
        _, t = self._locate(t)
        return self._original(np.clip(self.angular_speed * (t - self._t0), 0.0, self.table.length))

    def _jets(self, t, order, side):
        _, t = self._locate(t, side)
        c = self.angular_speed
        tau = self._original(np.clip(c * (t - self._t0), 0.0, self.table.length))
        jets = self.curve._jets(tau, order, side)
        if order == 0:
            return jets
        q, dq = jets[0], jets[1]
        sigma = 2.0 * np.linalg.norm(dq, axis=-1) / np.linalg.norm(q, axis=-1)
        # at an instant where the original curve stands still (sigma = 0) the re-timed one passes
        # through in no time: its derivatives there are reported as 0 (not 0 * infinity = NaN)
        live = sigma > _STILL * c
        safe = np.where(live, sigma, 1.0)
        dtau = np.where(live, c / safe, 0.0)
        out = [q, dq * dtau[..., None]]
        if order > 1:
            ddq = jets[2]
            w = multiply(dq, conjugate(q))[..., 1:]
            acc = multiply(ddq, conjugate(q))[..., 1:]
            dsigma = 4.0 * np.sum(w * acc, axis=-1) / safe  # d|omega|/dtau, omega = 2 w, alpha = 2 acc
            ddtau = np.where(live, -c * c * dsigma / safe**3, 0.0)
            out.append(ddq * (dtau**2)[..., None] + dq * ddtau[..., None])
        return out
