"""Rotation curves that keep whole extra turns between keys (Euler spins).

Quaternion keys store an orientation only, so a spline through them turns less than
pi between consecutive keys. Euler keys store more: a wheel keyed Z 0 -> 720 degrees
turns twice. ``WithTurns`` adds whole turns to any interpolating rotation curve
``base`` through the keys:

    q(t) = sign_i exp(b_i (E(t) - E_i) / 2) base(t),  t in segment i,

with b_i a unit world axis per segment, E_i = 2 pi sum_(j<i) k_j the extra turn at key
i (k_j whole turns of segment j), and E(t) the scalar counterpart of the same method
through (t_i, E_i) (it passes through E_i at the keys, so the factor is +-1 there: the
keys' orientations are kept). E(t) comes from the method itself on coaxial keys scaled
down (every method here is linear in the angles of coaxial keys), so for keys about one
axis (a wheel, a turntable) the result is exactly the method applied to the keyed
angles. ``sign_i`` keeps the quaternions continuous.
"""

from __future__ import annotations

import numpy as np

from .quaternion import multiply
from .quaternion_jets import jexp_fixed, jmul
from .rotation_curves import RotationCurve

__all__ = ["WithTurns", "extra_turns"]

TURN = 2.0 * np.pi


def extra_turns(base_q: np.ndarray, playback_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whole extra turns and their world axes of a played-back segment against the short one.

    base_q, playback_q : (m, s, 4) unit quaternions sampled densely along m segments
    (s samples from key to key, both ends included): the shortest-turn curve and what
    the keys play. Returns (k (m,) signed integers, axes (m, 3) unit world axes): the
    residual playback * base^-1 is the identity at both keys; the integral of its angular
    velocity is 2 pi k along the axis.
    """
    from .quaternion import conjugate, make_continuous, to_rotation_vector

    resid = make_continuous(multiply(playback_q, conjugate(base_q)), axis=1)
    steps = to_rotation_vector(multiply(resid[:, 1:], conjugate(resid[:, :-1])))  # world rotation vectors
    total = steps.sum(axis=1)
    size = np.linalg.norm(total, axis=-1)
    k = np.round(size / TURN).astype(int)
    axes = np.where(size[:, None] > 0, total / np.where(size > 0, size, 1.0)[:, None], [0.0, 0.0, 1.0])
    return k, axes


class WithTurns(RotationCurve):
    """``base`` (an interpolating rotation curve through keys at ``times``) with ``turns``
    (m,) whole extra turns per segment about world ``axes`` (m, 3); ``make_spin(times,
    quaternions)`` builds the same method through other keys (for E(t))."""

    def __init__(self, base: RotationCurve, times, turns, axes, make_spin):
        t = np.asarray(times, dtype=float)
        k = np.asarray(turns, dtype=int)
        if k.shape != (t.size - 1,):
            raise ValueError(f"turns: expected one count per segment ({t.size - 1}), got shape {k.shape}")
        self.base = base
        self._breaks = t
        self._axes = np.asarray(axes, dtype=float) / 2.0  # half-angle vectors per unit of E
        e = np.concatenate([[0.0], np.cumsum(k) * TURN])
        self._e = e
        self._sign = np.where(np.concatenate([[0], np.cumsum(k)]) % 2 == 1, -1.0, 1.0)
        biggest = float(np.abs(np.diff(e)).max()) if k.size else 0.0
        self._scale = (np.pi / 4) / biggest if biggest > 0 else 1.0
        ang = self._scale * e
        spin_q = np.zeros((t.size, 4))
        spin_q[:, 0], spin_q[:, 3] = np.cos(ang / 2), np.sin(ang / 2)
        self._spin = make_spin(t, spin_q)
        self._spin_keys = spin_q

    @property
    def turns(self) -> np.ndarray:
        """Extra whole turns per segment (m,)."""
        return np.round(np.diff(self._e) / TURN).astype(int)

    def _extra(self, t: np.ndarray, seg: np.ndarray, order: int, side: str) -> list[np.ndarray]:
        """Jet of E(t) - E_seg (scalar), from the coaxial spin curve."""
        from .quaternion import conjugate, to_rotation_vector

        rel = multiply(conjugate(self._spin_keys[seg]), self._spin(t, side))
        out = [to_rotation_vector(rel)[..., 2] / self._scale]
        if order >= 1:
            out.append(self._spin.angular_velocity(t, side=side)[..., 2] / self._scale)
        if order >= 2:
            out.append(self._spin.angular_acceleration(t, side=side)[..., 2] / self._scale)
        return out

    def _jets(self, t, order, side):
        seg, t = self._locate(t, side)
        base = self.base.derivatives(t, order, side)
        over = jexp_fixed(self._axes[seg], self._extra(t, seg, order, side))
        sign = self._sign[seg][..., None]
        return [sign * x for x in jmul(over, base, multiply)]
