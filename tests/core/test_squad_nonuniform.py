"""Squad at strongly non-uniform key times (uniform times hide a swapped time ratio of the
inner quaternions): the tangent at each key, C1 from both sides, numpy-quaternion as the
oracle, and the re-timed and rotation_curve forms."""

from __future__ import annotations

import numpy as np
import pytest
import quaternion as npq

from addon.core import Squad, rotation_curve
from addon.core import quaternion as Q

RATIOS = [(1.0, 8.0), (8.0, 1.0), (0.5, 4.0, 1.0, 6.0), (3.0, 0.5, 3.0, 0.5)]  # neighbour ratios up to 8


def _keys(gaps, seed):
    rng = np.random.default_rng(seed)
    t = np.concatenate([[rng.uniform(-5, 5)], np.cumsum(gaps)])
    t[1:] += t[0]
    q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(t.size, 3)) * 0.3))
    return t, q


@pytest.mark.parametrize("gaps", RATIOS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tangent_at_each_key_is_the_mean_per_time_step(gaps, seed):
    t, q = _keys(np.array(gaps * 2), seed)
    curve = Squad(t, q)
    k = curve.quaternions  # the keys made hemisphere-consistent
    v = Q.log_vector(Q.multiply(Q.conjugate(k[:-1]), k[1:]))  # half-angle steps, body frame
    h = np.diff(t)
    # body angular velocity 2 d/dt log: twice the mean of the two per-time half-angle steps
    expected = v[:-1] / h[:-1, None] + v[1:] / h[1:, None]
    for side in ("left", "right"):
        got = curve.angular_velocity(t[1:-1], frame="body", side=side)
        np.testing.assert_allclose(got, expected, atol=1e-12)
    assert Q.angle_between(curve(t), q).max() < 1e-12


@pytest.mark.parametrize("gaps", RATIOS)
def test_matches_numpy_quaternion_squad_at_non_uniform_times(gaps):
    t, q = _keys(np.array(gaps * 2), 5)
    tt = np.linspace(t[0], t[-1], 777)
    ref = npq.as_float_array(npq.squad(npq.as_quat_array(Q.make_continuous(q)), t, tt))
    assert Q.angle_between(Squad(t, q)(tt), ref).max() < 1e-12


@pytest.mark.parametrize("gaps", RATIOS)
def test_constant_angular_speed_squad_at_non_uniform_times(gaps):
    t, q = _keys(np.array(gaps * 2), 7)
    curve = rotation_curve("squad", t, q, constant_angular_speed=True)
    tt = np.linspace(t[0], t[-1], 301)
    speed = np.linalg.norm(curve.angular_velocity(tt), axis=-1)
    np.testing.assert_allclose(speed, curve.angular_speed, rtol=1e-8)
    # the same path on the sphere: each re-timed sample is a squad sample at its original time
    plain = Squad(t, q)
    assert Q.angle_between(curve(tt), plain(curve.original_time(tt))).max() < 1e-12
    # and C1 at the original keys, where it passes them
    at_keys = t[0] + curve.table.s(t[1:-1]) / curve.angular_speed
    jump = curve.angular_velocity(at_keys, side="left") - curve.angular_velocity(at_keys)
    assert np.abs(jump).max() < 1e-7
