"""read_path's fast paths (issue 15) against Blender: the zero-length refusal decides as
before on every control point the curve uses (and ignores the two handles no segment
uses), the samples made on first use land on Blender's evaluated points, and a read
never changes the scene."""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.errors import SplineMotionError  # noqa: E402
from addon.blender.read_curves import read_path  # noqa: E402
from tests.blender.test_read_curves import add_bezier, fingerprint, mesh_vertices, new_curve_object  # noqa: E402

N = 9


def _bezier(pts, left, right, cyclic=False, resolution=6, name="Path"):
    ob = new_curve_object(name)
    add_bezier(ob.data, pts, left, right, cyclic, resolution)
    return ob


def _still(n=N, at=(1.5, -2.0, 0.25)):
    p = np.tile(np.asarray(at, float), (n, 1))
    return p, p.copy(), p.copy()


def test_every_control_point_at_one_place_is_refused(scene):
    ob = _bezier(*_still())
    with pytest.raises(SplineMotionError, match="zero length"):
        read_path(ob)


@pytest.mark.parametrize("which, index", [("point", 3), ("left", 4), ("right", 2), ("right", 0), ("left", N - 1)])
def test_one_control_point_elsewhere_makes_a_path(scene, which, index):
    """First, middle and last points coincide: the quick test cannot decide, the full one
    finds the one point (or handle) that is elsewhere; Blender draws a curve there."""
    pts, left, right = _still()
    {"point": pts, "left": left, "right": right}[which][index] += (0.0, 0.5, 0.0)
    ob = _bezier(pts, left, right)
    path = read_path(ob)
    assert path.curve.length() > 0.0
    blender = mesh_vertices(ob)
    assert np.abs(path.curve(path.samples) - blender).max() < 1e-5


@pytest.mark.parametrize("which, index", [("left", 0), ("right", N - 1)])
def test_handles_outside_an_open_spline_do_not_count(scene, which, index):
    """No segment of an open spline uses its first left or last right handle: moving only
    those leaves a path of zero length (Blender draws every point at one place)."""
    pts, left, right = _still()
    {"left": left, "right": right}[which][index] += (3.0, 0.0, 0.0)
    ob = _bezier(pts, left, right)
    assert np.ptp(mesh_vertices(ob), axis=0).max() == 0.0
    with pytest.raises(SplineMotionError, match="zero length"):
        read_path(ob)
    ob.data.splines[0].use_cyclic_u = True  # cyclic: the closing segment uses both
    assert read_path(ob).curve.length() > 0.0


@pytest.mark.parametrize("cyclic", [False, True])
def test_samples_made_on_first_use_are_blenders_points(scene, cyclic):
    rng = np.random.default_rng(7)
    pts = rng.normal(size=(N, 3)).cumsum(axis=0)
    ob = _bezier(pts, pts - 0.4, pts + 0.3, cyclic=cyclic, resolution=5)
    ob.location, ob.rotation_euler, ob.scale = (3.0, -1.0, 2.0), (0.4, 0.1, -0.7), (2.0, 0.5, 1.0)
    bpy.context.view_layer.update()
    before = fingerprint()
    path = read_path(ob)
    assert fingerprint() == before
    m = np.array(ob.matrix_world)
    blender = mesh_vertices(ob) @ m[:3, :3].T + m[:3, 3]
    assert path.samples.shape == (blender.shape[0],)
    assert np.abs(path.curve(path.samples) - blender).max() < 1e-4
    assert path.samples is path.samples  # made once
