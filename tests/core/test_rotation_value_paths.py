"""The value path of the spherical Catmull-Rom (``curve(t)``: sine-form slerps in one pass)
gives the rotations of its exact derivative jets (``derivatives(t, 0)``), which the
splines package checks elsewhere, on keys that stress each branch: holds (zero turns),
half turns between keys with antipodal signs, control steps of nearly half a turn
(uneven times), tiny turns, every shape of t, both sides of a joint."""

from __future__ import annotations

import numpy as np
import pytest

from addon.core import quaternion as Q
from addon.core.rotation_curves import SphericalCatmullRom


def _jets_value(curve, t, side="right"):
    q = curve.derivatives(t, order=0, side=side)[0]
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _keys(kind: str, seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 12))
    times = np.cumsum(rng.uniform(0.05, 7.0, n))
    if kind == "random":
        q = Q.from_rotation_vector(rng.normal(size=(n, 3)) * rng.uniform(0.01, 3.0))
    elif kind == "chain":  # each key turned on from the last, as animators key a long move
        q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(n, 3)) * 0.6))
    elif kind == "holds":  # the same key twice or more in a row: steps of zero turn
        q = Q.from_rotation_vector(rng.normal(size=(n, 3)))
        q[1::2] = q[0::2][: q[1::2].shape[0]]
    elif kind == "half_turns":  # keys nearly half a turn apart, signs flipped at random
        axis = rng.normal(size=3)
        q = Q.from_axis_angle(axis / np.linalg.norm(axis), np.arange(n) * (np.pi - 1e-3))
        q[rng.random(n) < 0.5] *= -1.0
    elif kind == "uneven":  # a short step of a big turn before a long one: controls more than a half turn apart
        times = np.cumsum(np.where(np.arange(n) % 2 == 0, 0.05, 9.0))
        q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(n, 3)) * 1.2))
    else:  # tiny turns: the small-angle branch of every slerp
        q = Q.from_rotation_vector(rng.normal(size=(n, 3)) * 1e-9)
    return times, q


@pytest.mark.parametrize("kind", ["random", "chain", "holds", "half_turns", "uneven", "tiny"])
@pytest.mark.parametrize("seed", range(6))
def test_values_equal_the_jets(kind, seed):
    times, q = _keys(kind, seed)
    curve = SphericalCatmullRom(times, q)
    t = np.concatenate([np.linspace(times[0], times[-1], 777), times])
    for side in ("right", "left"):
        got = curve(t, side)
        assert got.shape == t.shape + (4,)
        np.testing.assert_allclose(np.linalg.norm(got, axis=-1), 1.0, atol=1e-15)
        assert np.abs(got - _jets_value(curve, t, side)).max() < 1e-13


def test_values_keep_the_shape_of_t_and_hit_the_keys():
    times, q = _keys("chain", 3)
    curve = SphericalCatmullRom(times, q)
    assert curve(float(times[1])).shape == (4,)
    grid = np.linspace(times[0], times[-1], 12).reshape(3, 4)
    np.testing.assert_array_equal(curve(grid), curve(grid.ravel()).reshape(3, 4, 4))
    at_keys = curve(times)
    cont = Q.make_continuous(q)
    assert np.abs(np.abs(np.sum(at_keys * cont, axis=-1)) - 1.0).max() < 1e-14
