"""Random rotation keys and times for every method (hypothesis): unit norm, keys hit
by the interpolating methods, antipodal keys change nothing, only the documented
ValueError; and random paths: orthonormal frames, arc-length round trip."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from addon.core import CatmullRom, path_orientation, rotation_curve
from addon.core.quaternion import angle_between

# issue 17: a hold (zero angular speed) made 0 / 0 in the constant-speed re-timing
pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

EXAMPLES = 120
INTERPOLATING = ("slerp", "squad", "catmull_rom", "cumulative_catmull_rom", "c2")

finite = st.floats(-1.0, 1.0, allow_nan=False, width=64)


@st.composite
def rotation_keys(draw):
    n = draw(st.integers(2, 9))
    q = np.array(draw(st.lists(st.lists(finite, min_size=4, max_size=4), min_size=n, max_size=n)))
    gaps = np.array(draw(st.lists(st.floats(0.05, 20.0), min_size=n - 1, max_size=n - 1)))
    times = np.concatenate([[draw(st.floats(-100, 100))], gaps]).cumsum()
    return times, q


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rotation_keys(), st.sampled_from(sorted(INTERPOLATING + ("bspline",))), st.booleans())
def test_random_rotation_keys(keys, method, constant):
    times, q = keys
    norms = np.linalg.norm(q, axis=1)
    try:
        curve = rotation_curve(method, times, q, constant_angular_speed=constant)
    except ValueError as exc:  # documented refusals: zero keys, too few keys, no turn, unsolvable C2
        assert (norms < 1e-6).any() or len(times) < 4 or "turn" in str(exc) or "method" in str(exc), str(exc)
        return
    t = np.linspace(times[0], times[-1], 301)
    r = curve(t)
    assert np.isfinite(r).all()
    assert np.abs(np.linalg.norm(r, axis=-1) - 1).max() <= 1e-12
    if method in INTERPOLATING:
        unit = q / norms[:, None]
        # every key is hit, at its own time (constant speed moves the times, not the path)
        if constant:  # the re-timed curve reaches key i when it has turned as far as the original had
            hit = curve(times[0] + curve.table.s(times) / curve.angular_speed)
        else:
            hit = curve(times)
        assert np.abs(angle_between(hit, unit)).max() <= 1e-9
    # the same keys with every other one stored as -q give the same rotations (unless two
    # neighbours are half a turn apart: then both ways round are shortest, and the sign picks)
    if (angle_between(q[1:] / norms[1:, None], q[:-1] / norms[:-1, None]) > np.pi - 1e-3).any():
        return
    flipped = q.copy()
    flipped[1::2] *= -1
    again = rotation_curve(method, times, flipped, constant_angular_speed=constant)(t)
    assert np.abs(angle_between(again, r)).max() <= 1e-9


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(3, 8).flatmap(lambda n: st.lists(st.lists(st.floats(-50, 50), min_size=3, max_size=3),
                                                      min_size=n, max_size=n)),
       st.sampled_from(["Y", "X", "-Z"]), st.sampled_from(["Z", "-Y"]))
def test_random_paths_frames_and_arc_length(pts, forward, up):
    pts = np.array(pts) + np.arange(len(pts))[:, None] * np.array([0.5, 0.0, 0.0])  # keys apart
    if forward.lstrip("-") == up.lstrip("-"):
        return
    try:
        curve = CatmullRom(pts, alpha=0.5)
    except ValueError as exc:  # repeated points: documented
        assert "coincide" in str(exc) or "too close" in str(exc), str(exc)
        return
    table = curve.arclength()
    s = np.linspace(0, table.length, 257)
    assert np.abs(table.s(table.t(s)) - s).max() <= 1e-10 * table.length
    t = table.t(s)
    try:
        orient = path_orientation(curve, forward=forward, up=up)
    except ValueError as exc:  # a path that stops or doubles back exactly has no direction there
        assert "direction" in str(exc), str(exc)
        return
    m = orient(t)
    assert np.abs(np.einsum("nji,njk->nik", m, m) - np.eye(3)).max() <= 1e-9
    assert np.abs(np.linalg.det(m) - 1).max() <= 1e-9
