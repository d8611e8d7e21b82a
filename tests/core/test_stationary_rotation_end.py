"""A rotation curve that stands still at an end (a B-spline whose first two keys are
equal) re-timed to constant angular speed: no 0/0 in the inverse's slopes (was a NaN
and a RuntimeWarning from rotation_curves._hermite_data), and the re-timed curve is
finite, unit and turns at one constant speed."""

from __future__ import annotations

import warnings

import numpy as np

from addon.core import rotation_curve


def test_constant_speed_bspline_with_a_stationary_start_is_clean():
    keys = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        curve = rotation_curve("bspline", [0.0, 1.0, 2.0], keys, constant_angular_speed=True)
        t = np.linspace(*curve.domain, 201)
        q = curve(t)
        speed = np.linalg.norm(curve.angular_velocity(t[1:-1]), axis=-1)
    assert np.all(np.isfinite(q)) and np.allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    assert np.ptp(speed) < 1e-6 * speed.mean()
