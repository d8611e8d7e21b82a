"""reparameterized(..., smooth=True): a C1 monotone (PCHIP) time map, so the velocity does
not jump at joints (issue 16, item 8); against scipy's PchipInterpolator."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from addon.core import NURBS, BSpline, CatmullRom, Hermite

RNG = np.random.default_rng(20261221)


def _new_breaks(curve) -> np.ndarray:
    m = curve.n_segments
    return 2.0 + np.cumsum(np.concatenate([[0.0], RNG.uniform(0.2, 6.0, m)]))  # far from proportional


def _joint_velocities(curve):
    """Velocities at the end of each segment and at the start of each, (m, d) each: the
    (rational) Bezier end rule C'(1) = p w_{p-1}/w_p (P_p - P_{p-1}) / h."""
    c, h, p = curve.control_points, np.diff(curve.breakpoints), curve.degree
    w = curve.weights if curve.is_rational else np.ones(c.shape[:2])
    ends = p * (w[:, -2] / w[:, -1])[:, None] * (c[:, -1] - c[:, -2]) / h[:, None]
    starts = p * (w[:, 1] / w[:, 0])[:, None] * (c[:, 1] - c[:, 0]) / h[:, None]
    return ends, starts


def _curves():
    pts = RNG.normal(size=(8, 3))
    knots = np.concatenate([np.zeros(4), np.sort(RNG.uniform(0.05, 0.95, 4)), np.ones(4)])
    return {
        "catmull_rom": CatmullRom(pts),
        "hermite_frames": Hermite(pts[:5], RNG.normal(size=(5, 3)), [1, 4, 5, 11, 30]),
        "bspline": BSpline(pts, 3),
        "nurbs": NURBS(pts, 3, knots, RNG.uniform(0.5, 2.0, 8)),
    }


CURVES = _curves()


@pytest.mark.parametrize("name", sorted(CURVES))
def test_matches_the_curve_through_scipy_pchip(name):
    curve = CURVES[name]
    new = _new_breaks(curve)
    smooth = curve.reparameterized(new, smooth=True)
    phi = PchipInterpolator(new, curve.breakpoints)
    s = np.linspace(new[0], new[-1], 3001)
    scale = float(np.abs(curve(np.linspace(*curve.domain, 200))).max())
    assert np.abs(smooth(s) - curve(phi(s))).max() < 1e-12 * max(scale, 1.0)
    want = curve.derivative(phi(s)) * phi.derivative()(s)[:, None]
    assert np.abs(smooth.derivative(s) - want).max() < 1e-11 * max(1.0, np.abs(want).max())
    # breakpoints land where asked
    assert np.abs(smooth(new) - curve(curve.breakpoints)).max() < 1e-12 * max(scale, 1.0)
    assert smooth.domain == (new[0], new[-1])
    assert smooth.is_rational == curve.is_rational


@pytest.mark.parametrize("name", sorted(CURVES))
def test_no_velocity_jump_at_joints_where_the_linear_map_jumps(name):
    curve = CURVES[name]
    new = _new_breaks(curve)
    ends, starts = _joint_velocities(curve)
    assert np.abs(ends[:-1] - starts[1:]).max() < 1e-12 * np.abs(ends).max()  # the curve is C1
    ends, starts = _joint_velocities(curve.reparameterized(new))
    assert np.abs(ends[:-1] - starts[1:]).max() > 1e-2 * np.abs(ends).max()  # the linear map jumps
    smooth = curve.reparameterized(new, smooth=True)
    ends, starts = _joint_velocities(smooth)
    assert np.abs(ends[:-1] - starts[1:]).max() < 1e-12 * np.abs(ends).max()
    # and they are the velocities the curve has there, from both sides
    joints = new[1:-1]
    assert np.abs(smooth.derivative(joints) - ends[:-1]).max() < 1e-12 * np.abs(ends).max()


def test_cyclic_curves_stay_c1_through_the_seam():
    curve = CatmullRom(RNG.normal(size=(6, 3)), cyclic=True)
    new = _new_breaks(curve)
    smooth = curve.reparameterized(new, smooth=True)
    assert smooth.cyclic
    ends, starts = _joint_velocities(smooth)
    jumps = ends - np.roll(starts, -1, axis=0)  # includes the last segment into the first
    assert np.abs(jumps).max() < 1e-12 * np.abs(ends).max()
    assert np.abs(smooth(new[:-1]) - curve(curve.breakpoints[:-1])).max() < 1e-12


def test_monotone_time_map_keeps_the_path():
    curve = CatmullRom(RNG.normal(size=(5, 2)))
    smooth = curve.reparameterized([0.0, 0.1, 5.0, 5.2, 40.0], smooth=True)
    # the same path: every point of the smooth curve is on the original (its own parameter)
    s = np.linspace(0.0, 40.0, 800)
    phi = PchipInterpolator([0.0, 0.1, 5.0, 5.2, 40.0], curve.breakpoints)
    assert np.all(np.diff(phi(s)) >= 0)
    assert np.abs(smooth(s) - curve(phi(s))).max() < 1e-12


def test_bad_breakpoints_are_refused():
    curve = CatmullRom(RNG.normal(size=(4, 3)))
    with pytest.raises(ValueError, match="expected 4 values"):
        curve.reparameterized([0, 1, 2], smooth=True)
    with pytest.raises(ValueError, match="strictly increasing"):
        curve.reparameterized([0, 2, 1, 3], smooth=True)
