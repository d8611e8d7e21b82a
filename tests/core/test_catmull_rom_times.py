"""CatmullRom with keys at given times (issue 16, item 7), against ``splines`` (grid=)."""

from __future__ import annotations

import numpy as np
import pytest
import splines

from addon.core import CatmullRom, KochanekBartels

RNG = np.random.default_rng(20261218)


def _times(n: int) -> np.ndarray:
    return 3.0 + np.cumsum(RNG.uniform(0.2, 9.0, n))  # frames, far from uniform


def _scale(pts) -> float:
    return float(np.ptp(pts, axis=0).max())


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("n", [3, 4, 7])
def test_open_matches_splines_grid(dim, n):
    pts = RNG.normal(size=(n, dim))
    times = _times(n)
    ours = CatmullRom(pts, times=times)
    ref = splines.CatmullRom(pts, grid=times, endconditions="natural")
    t = np.linspace(times[0], times[-1], 501)
    err = np.abs(ours.evaluate(t) - ref.evaluate(t)).max() / _scale(pts)
    assert err < 1e-12
    derr = np.abs(ours.evaluate_derivative(t, 1) - ref.evaluate(t, 1)).max() / _scale(pts)
    assert derr < 1e-11


@pytest.mark.parametrize("n", [3, 5, 8])
def test_cyclic_matches_splines_grid(n):
    pts = RNG.normal(size=(n, 3))
    times = _times(n + 1)
    ours = CatmullRom(pts, times=times, cyclic=True)
    ref = splines.CatmullRom(pts, grid=times, endconditions="closed")
    t = np.linspace(times[0], times[-1], 501)
    assert np.abs(ours(t) - ref.evaluate(t)).max() / _scale(pts) < 1e-12
    # wraps: one period later is the same point
    assert np.abs(ours(t[:50] + (times[-1] - times[0])) - ours(t[:50])).max() < 1e-12


@pytest.mark.parametrize("cyclic", [False, True])
@pytest.mark.parametrize("ends", ["natural", "duplicate"])
def test_passes_through_point_i_at_times_i(cyclic, ends):
    n = 6
    pts = RNG.normal(size=(n, 3))
    times = _times(n + 1 if cyclic else n)
    curve = CatmullRom(pts, times=times, cyclic=cyclic, ends=ends)
    at = curve(times)
    expect = np.concatenate([pts, pts[:1]]) if cyclic else pts
    assert np.abs(at - expect).max() < 1e-12 * max(1.0, _scale(pts))
    assert curve.domain == (times[0], times[-1])


def test_scalar_channel_keys_at_frames_shape_rule():
    curve = CatmullRom([0.0, 1.0, 0.5, 2.0], times=[1, 4, 5, 20])
    assert curve(4.0).shape == ()
    assert curve(np.zeros((2, 3)) + 7).shape == (2, 3)
    assert curve([1, 4, 5, 20]).tolist() == pytest.approx([0.0, 1.0, 0.5, 2.0], abs=1e-14)


def test_same_as_kochanek_bartels_with_zero_tcb_at_those_times():
    pts = RNG.normal(size=(6, 2))
    times = _times(6)
    t = np.linspace(times[0], times[-1], 200)
    cr = CatmullRom(pts, times=times)
    kb = KochanekBartels(pts, times=times)
    assert np.abs(cr(t) - kb(t)).max() < 1e-13 * _scale(pts)


def test_chordal_times_reproduce_alpha():
    pts = RNG.normal(size=(5, 3))
    by_alpha = CatmullRom(pts, alpha=1.0)
    by_times = CatmullRom(pts, times=np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]))
    t = np.linspace(*by_alpha.domain, 100)
    assert np.abs(by_alpha(t) - by_times(t)).max() < 1e-12


def test_alpha_default_is_centripetal():
    pts = RNG.normal(size=(5, 3))
    ref = splines.CatmullRom(pts, alpha=0.5, endconditions="natural")
    ours = CatmullRom(pts)
    t = np.linspace(*ours.domain, 300)
    assert np.abs(ours(t) - ref.evaluate(t)).max() < 1e-12 * _scale(pts)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"alpha": 0.5, "times": [0, 1, 2]}, "not both"),
        ({"times": [0, 1]}, "expected 3 values"),
        ({"times": [0, 2, 1]}, "strictly increasing"),
        ({"times": [0, 1, 2], "cyclic": True}, "expected 4 values"),
    ],
)
def test_bad_times_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CatmullRom([[0.0, 0], [1, 0], [1, 1]], **kwargs)
