"""One shape rule for every curve: ``curve(t)`` has shape ``t.shape + (d,)`` (quaternions:
d = 4), with ``(d,)`` dropped for a scalar channel built from 1-D input; derivatives,
angular velocities and arc-length queries follow the same rule."""

from __future__ import annotations

import numpy as np
import pytest

from addon.core import (
    NURBS,
    BSpline,
    CatmullRom,
    ConstantAngularSpeed,
    CumulativeBezier,
    CumulativeBSpline,
    CumulativeCatmullRom,
    CumulativeHermite,
    CumulativeNURBS,
    Hermite,
    InterpolatingBSpline,
    KochanekBartels,
    Polyline,
    Slerp,
    SphericalCatmullRom,
    Squad,
    from_euler,
    rotation_curve,
)
from addon.core import Bezier as Bz
from addon.core.rotation_methods import ROTATION_METHODS

RNG = np.random.default_rng(16)
P3 = RNG.normal(size=(6, 3))
P1 = RNG.normal(size=6)
KNOTS = [0, 0, 0, 0, 0.3, 0.7, 1, 1, 1, 1]

POINT_CURVES = {
    "bezier": lambda p: Bz(p, p - 0.1, p + 0.1),
    "bezier_cyclic": lambda p: Bz(p, p - 0.1, p + 0.1, cyclic=True),
    "bezier_control_points": lambda p: Bz.from_control_points(p[:4]),
    "bspline": lambda p: BSpline(p),
    "bspline_cyclic": lambda p: BSpline(p, cyclic=True),
    "nurbs": lambda p: NURBS(p, 3, KNOTS, np.linspace(0.5, 2.0, 6)),
    "catmull_rom": lambda p: CatmullRom(p),
    "catmull_rom_cyclic": lambda p: CatmullRom(p, cyclic=True),
    "hermite": lambda p: Hermite(p, np.ones_like(p), times=np.arange(6.0) * 1.5),
    "kochanek_bartels": lambda p: KochanekBartels(p, tension=0.2),
    "polyline": lambda p: Polyline(p),
}


def _params(curve, shape):
    a, b = curve.domain
    return a + (b - a) * RNG.uniform(size=shape) if shape else 0.5 * (a + b)


@pytest.mark.parametrize("name", sorted(POINT_CURVES))
@pytest.mark.parametrize("shape", [(), (7,), (3, 5)])
@pytest.mark.parametrize("points", ["3d", "scalar"])
def test_point_curve_shapes(name, shape, points):
    scalar = points == "scalar"
    curve = POINT_CURVES[name](P1 if scalar else P3)
    t = _params(curve, shape)
    tail = () if scalar else (3,)
    assert curve(t).shape == shape + tail
    assert curve.derivative(t, 1).shape == shape + tail
    assert curve.derivative(t, 2).shape == shape + tail
    assert np.shape(curve.speed(t)) == shape
    # the scalar channel holds the same numbers as the same curve built from (n, 1) points
    if scalar:
        column = POINT_CURVES[name](P1[:, None])
        assert column(t).shape == shape + (1,)
        np.testing.assert_array_equal(curve(t), column(t)[..., 0])
        np.testing.assert_array_equal(curve.derivative(t, 1), column.derivative(t, 1)[..., 0])


def test_scalar_channel_of_a_split_and_transformed_curve_stays_scalar():
    curve = CatmullRom([0.0, 1.0, 3.0, 2.0], alpha=0.0)
    left, right = curve.split(1.5)
    assert left(1.0).shape == () and right(np.zeros((2, 2)) + 2.0).shape == (2, 2)
    assert curve.transformed([[2.0]])(1.0) == pytest.approx(2.0, abs=1e-15)
    assert curve.reversed()(np.array([0.0, 3.0])).shape == (2,)


T = np.cumsum(RNG.uniform(0.4, 1.6, 8))
Q = from_euler(RNG.normal(size=(8, 3)))
ROTATIONS = {
    "slerp": lambda: Slerp(T, Q),
    "squad": lambda: Squad(T, Q),
    "spherical_catmull_rom": lambda: SphericalCatmullRom(T, Q),
    "cumulative_catmull_rom": lambda: CumulativeCatmullRom(T, Q),
    "interpolating_bspline": lambda: InterpolatingBSpline(T, Q),
    "cumulative_hermite": lambda: CumulativeHermite(T, Q, RNG.normal(size=(8, 3))),
    "cumulative_bspline": lambda: CumulativeBSpline(Q, 3, domain=(0.0, 2.0)),
    "cumulative_nurbs": lambda: CumulativeNURBS(Q[:6], 3, KNOTS, weights=np.linspace(0.5, 2.0, 6)),
    "cumulative_bezier": lambda: CumulativeBezier(Q[:7], 3, [0.0, 1.0, 2.5]),
    "constant_squad": lambda: ConstantAngularSpeed(Squad(T, Q)),
    "constant_bspline": lambda: ConstantAngularSpeed(InterpolatingBSpline(T, Q)),
    **{f"method_{m}": (lambda m=m: rotation_curve(m, T, Q)) for m in ROTATION_METHODS},
    **{f"method_{m}_constant": (lambda m=m: rotation_curve(m, T, Q, constant_angular_speed=True))
       for m in ROTATION_METHODS},
}


@pytest.mark.parametrize("name", sorted(ROTATIONS))
@pytest.mark.parametrize("shape", [(), (7,), (3, 5)])
def test_rotation_curve_shapes(name, shape):
    curve = ROTATIONS[name]()
    t = _params(curve, shape)
    assert curve(t).shape == shape + (4,)
    assert curve(t, side="left").shape == shape + (4,)
    for q in curve.derivatives(t, 2):
        assert q.shape == shape + (4,)
    assert curve.angular_velocity(t).shape == shape + (3,)
    assert curve.angular_acceleration(t, frame="body").shape == shape + (3,)
    assert np.shape(curve.speed(t)) == shape
    # the values do not depend on the shape they are asked in
    flat = np.ravel(t)
    np.testing.assert_array_equal(curve(t).reshape(-1, 4), curve(flat))


@pytest.mark.parametrize("shape", [(), (7,), (3, 5)])
def test_arclength_shapes(shape):
    curve = CatmullRom(P3)
    table = curve.arclength()
    t = _params(curve, shape)
    assert np.shape(table.s(t)) == shape
    s = table.length * (RNG.uniform(size=shape) if shape else 0.5)
    assert np.shape(table.t(s)) == shape
