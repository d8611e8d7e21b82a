"""Curves compare by value, survive deepcopy and pickle equal, and every public core
object has an informative repr (issue 16, item 9)."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from addon.core import (
    NURBS,
    ArcLengthCurve,
    Bezier,
    BSpline,
    CatmullRom,
    Hermite,
    KochanekBartels,
    PathFrames,
    PiecewiseBezier,
    Polyline,
    path_orientation,
)

RNG = np.random.default_rng(20261220)
PTS = RNG.normal(size=(6, 3))
KNOTS = np.concatenate([np.zeros(3), [0.2, 0.5, 0.7], np.ones(3)])

CURVES = {
    "polyline": lambda: Polyline(PTS),
    "catmull_rom": lambda: CatmullRom(PTS, alpha=0.5),
    "catmull_rom_cyclic": lambda: CatmullRom(PTS, cyclic=True),
    "kochanek_bartels": lambda: KochanekBartels(PTS, tension=0.2, times=[0, 1, 3, 4, 6, 9]),
    "hermite": lambda: Hermite(PTS, PTS[::-1]),
    "bezier": lambda: Bezier.from_control_points(PTS[:4]),
    "bspline": lambda: BSpline(PTS, 3),
    "nurbs": lambda: NURBS(PTS, 2, KNOTS, np.linspace(0.5, 2.0, 6)),
    "scalar": lambda: CatmullRom(PTS[:, 0]),
}


@pytest.mark.parametrize("name", sorted(CURVES))
def test_a_copy_equals_the_curve_and_a_different_curve_does_not(name):
    curve = CURVES[name]()
    curve.length()  # a cached arc-length table does not count
    for dup in (copy.deepcopy(curve), copy.copy(curve), pickle.loads(pickle.dumps(curve)), CURVES[name]()):
        assert dup == curve
        assert not (dup != curve)
    moved = curve.transformed(np.eye(curve.dim), np.full(curve.dim, 1e-9))
    assert moved != curve
    assert curve.reparameterized(curve.breakpoints * 2.0) != curve
    other = copy.deepcopy(curve)
    other.extrapolate = "clamp"
    assert other != curve


def test_value_not_identity_nor_class():
    a = Polyline(PTS)
    assert a == PiecewiseBezier(a.breakpoints, a.control_points)
    assert a != Polyline(PTS, cyclic=True)
    assert a != Polyline(PTS[:, :2])  # other dimension: no broadcasting error
    assert a != a.elevated(2)  # the same points, another degree: another value
    rational = NURBS(PTS, 2, KNOTS, np.linspace(0.5, 2.0, 6))
    assert rational != NURBS(PTS, 2, KNOTS)
    assert a != "a curve"


def test_curves_are_unhashable():
    with pytest.raises(TypeError):
        hash(Polyline(PTS))


def test_reprs_say_what_the_objects_are():
    curve = CatmullRom(PTS)
    arc = ArcLengthCurve(curve)
    r = repr(arc)
    assert r.startswith("<ArcLengthCurve: length ")
    assert f"{arc.length:.12g}" in r and "CatmullRom" in r
    assert "cyclic" in repr(ArcLengthCurve(CatmullRom(PTS, cyclic=True)))
    frames = PathFrames(curve, samples=8)
    r = repr(frames)
    assert r.startswith("<PathFrames: ") and f"{frames.grid.size} grid samples" in r and "CatmullRom" in r
    orient = path_orientation(curve, up_mode="world")
    r = repr(orient)
    assert r.startswith("<PathOrientation: ") and "'world'" in r and "CatmullRom" in r
