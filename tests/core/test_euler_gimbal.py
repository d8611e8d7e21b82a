"""Euler angles near and at gimbal lock (issue 16): the round trip is as accurate as the
input allows, against scipy, in every order; continuous sequences stay continuous through
an exact lock sample."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from addon.core import EULER_ORDERS, from_euler, to_euler, to_euler_sequence
from addon.core.quaternion import angle_between

RNG = np.random.default_rng(1612)


def _scipy_quaternions(e: np.ndarray, order: str) -> np.ndarray:
    """Quaternions (w, x, y, z) of Blender Euler triples (x, y, z) by scipy: Blender's
    order 'XYZ' is scipy's extrinsic 'xyz' (the first letter applied first)."""
    axes = ["XYZ".index(c) for c in order]
    xyzw = Rotation.from_euler(order.lower(), e[:, axes]).as_quat()
    return xyzw[:, [3, 0, 1, 2]]


def _round_trip(angles: np.ndarray, order: str, q: np.ndarray) -> float:
    """Largest rotation angle (rad) between q and the rotation of the Euler angles, by scipy."""
    return float(angle_between(_scipy_quaternions(angles, order), q).max())


@pytest.mark.parametrize("order", EULER_ORDERS)
@pytest.mark.parametrize("offset", [1e-6, 1e-10, 1e-12, 1e-14, 0.0])
def test_round_trip_near_gimbal_lock_against_scipy(order, offset):
    j = "XYZ".index(order[1])
    e = RNG.uniform(-3, 3, size=(200, 3))
    e[:, j] = np.where(RNG.uniform(size=200) < 0.5, 1, -1) * (np.pi / 2 - offset)
    q = _scipy_quaternions(e, order)
    ours = _round_trip(to_euler(q, order), order, q)
    # scipy's own round trip (its angles back into scipy) is the yardstick of what the input allows
    axes = ["XYZ".index(c) for c in order]
    r = Rotation.from_quat(q[:, [1, 2, 3, 0]])
    with pytest.warns(UserWarning) if offset <= 1e-10 else _no_warning():
        theirs = r.as_euler(order.lower())
    back = np.empty_like(theirs)
    back[:, axes] = theirs
    scipy_err = _round_trip(back, order, q)
    assert ours <= 1e-11, (ours, scipy_err)
    assert ours <= max(4 * scipy_err, 1e-14), (ours, scipy_err)
    # with compat, the same rotation, and the split of the outer angles follows compat at a lock
    compat = e + RNG.normal(scale=1e-3, size=e.shape)
    near = to_euler(q, order, compat=compat)
    assert _round_trip(near, order, q) <= 1e-11
    if offset == 0.0:
        assert np.abs(near - e).max() < 1e-2


class _no_warning:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


@pytest.mark.parametrize("order", EULER_ORDERS)
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_sequence_is_continuous_through_an_exact_lock_sample(order, side):
    # issue 16: [0.3, 1.5708, 0.7] neighbours with the lock sample at [-0.4, 1.5708, 0.0]
    i, j, k = ("XYZ".index(c) for c in order)
    n = 21
    e = np.zeros((n, 3))
    e[:, i] = np.linspace(0.25, 0.35, n)
    e[:, j] = side * (np.pi / 2 + np.linspace(-1e-3, 1e-3, n))
    e[n // 2, j] = side * np.pi / 2  # exactly locked
    e[:, k] = np.linspace(0.65, 0.75, n)
    q = from_euler(e, order)
    seq = to_euler_sequence(q, order, compat=e[0])
    assert _round_trip(seq, order, q) <= 1e-11
    assert np.abs(np.diff(seq, axis=0)).max() < 0.02, np.abs(np.diff(seq, axis=0)).max()
    # and a leading lock takes its split from the first unlocked sample after it
    lead = to_euler_sequence(q[n // 2 :], order)
    assert np.abs(np.diff(lead, axis=0)).max() < 0.02
    assert _round_trip(lead, order, q[n // 2 :]) <= 1e-11
