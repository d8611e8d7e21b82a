"""``rotation_values_stack``: the curves of many key sets sharing their times in one pass.
The peer is the ``splines`` package's spherical Catmull-Rom (inner segments); beside it, as a
regression check, each key set's own curve must give the very same numbers."""

from __future__ import annotations

import numpy as np
import pytest
import splines.quaternion as sq

from addon.core import quaternion as Q
from addon.core.rotation_methods import ROTATION_METHODS, rotation_curve, rotation_values_stack


def _stack(b: int, n: int, seed: int, step: float = 0.7):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.5, 3.0, n))
    q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(b, n, 3)) * step), axis=1)
    q[rng.random((b, n)) < 0.3] *= -1.0  # sign flips
    q[:, 2] = q[:, 1]  # a hold
    return times, q


def _angle(a, b):
    d = Q.multiply(Q.conjugate(a), b)
    return 2 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def test_catmull_rom_stack_is_the_spherical_catmull_rom_of_each_key_set():
    times, q = _stack(5, 9, seed=2)
    t = np.linspace(times[1], times[-2], 401)  # inner segments: the peer's natural ends differ
    got = rotation_values_stack("catmull_rom", times, q, t)
    assert got.shape == (5, t.size, 4)
    for keys, values in zip(q, got):
        peer = sq.CatmullRom([sq.UnitQuaternion.from_unit_xyzw(x[[1, 2, 3, 0]]) for x in Q.make_continuous(keys)],
                             grid=times)
        assert _angle(values, np.array([v.wxyz for v in peer.evaluate(t)])).max() < 1e-13


@pytest.mark.parametrize("method", sorted(ROTATION_METHODS))
@pytest.mark.parametrize("n", [2, 3, 7])
def test_stack_gives_each_curves_own_numbers(method, n):
    times, q = _stack(4, max(n, 3), seed=n)
    times, q = times[:n], q[:, :n]
    if n < 3:
        q[:, 1] = Q.multiply(q[:, 0], Q.from_rotation_vector([0.3, 0.2, -0.1]))
    t = np.unique(np.concatenate([np.linspace(times[0], times[-1], 97), times]))
    got = rotation_values_stack(method, times, q, t)
    for keys, values in zip(q, got):
        assert np.array_equal(values, rotation_curve(method, times, keys)(t))


def test_stack_refuses_what_the_curves_refuse():
    times, q = _stack(3, 5, seed=1)
    with pytest.raises(ValueError, match="method must be one of"):
        rotation_values_stack("bezier", times, q, times)
    with pytest.raises(ValueError, match=r"shape \(b, n, 4\)"):
        rotation_values_stack("catmull_rom", times, q[0], times)
    with pytest.raises(ValueError, match="domain"):
        rotation_values_stack("catmull_rom", times, q, [times[-1] + 1.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        rotation_values_stack("catmull_rom", times[::-1], q, times)
