"""Eased F-curves (SINE ... ELASTIC) evaluated in numpy against Blender's own
``fcurve.evaluate``, and a retime on eased keys through ``frame_set``.

Blender computes its easing functions in float32 with the C library's sinf, cosf, powf
and asinf; ours rounds the float64 functions to float32 (correctly rounded), so the
types without those functions must match bit for bit and the others within an ulp or
two of the values involved (ELASTIC's phase comes from asinf: an ulp there moves the
wave by its slope times that ulp, which the bound adds).
"""

from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

import addon  # noqa: E402
from addon.blender import read_keys  # noqa: E402
from addon.blender.anim import channels  # noqa: E402
from addon.blender.read_keys import FCurveEvaluator  # noqa: E402

EASINGS = ("SINE", "QUAD", "CUBIC", "QUART", "QUINT", "EXPO", "CIRC", "BACK", "BOUNCE", "ELASTIC")
DIRECTIONS = ("AUTO", "EASE_IN", "EASE_OUT", "EASE_IN_OUT")
NO_LIBM = {"QUAD", "CUBIC", "QUART", "QUINT", "BACK", "BOUNCE", "CIRC"}  # + - * / sqrt only: bit-exact
SAMPLES_PER_FRAME = 8
WORST = {}  # (kind, direction) -> largest difference (ulps of the values involved, of the result), printed


def ulp(x) -> np.ndarray:
    return np.spacing(np.abs(np.asarray(x, np.float32))).astype(float)


def ordered(a) -> np.ndarray:
    """float32 values as integers in the order of the floats (their difference counts ulps)."""
    i = np.asarray(a, np.float32).view(np.int32).astype(np.int64)
    return np.where(i < 0, -(i & 0x7FFFFFFF), i)


def eased_fcurve(ob, kind, direction, seed):
    """Seven keys of location[0] with ``kind`` / ``direction`` easing, values over several
    orders of magnitude (and a hold), and non-default back / amplitude / period: zero
    (Blender's defaults apply), negative back, amplitude below and far above the change."""
    rng = np.random.default_rng(seed)
    n = 7
    frames = np.cumsum(rng.uniform(0.75, 9.0, n)).round(2) - 3.0
    values = rng.uniform(-50, 50, n) * 10.0 ** rng.integers(-3, 3, n)
    values[2] = values[1]
    fc = channels(ob, create=True).ensure("location", 0)
    kp = fc.keyframe_points
    kp.add(n)
    kp.foreach_set("co", np.c_[frames, values].astype(np.float32).ravel())
    for k in kp:
        k.interpolation = kind
        k.easing = direction
    back = rng.uniform(-1.0, 4.0, n)
    back[0] = 0.0
    amplitude = rng.uniform(0.0, 3.0, n)
    amplitude[0], amplitude[3] = 0.0, 1e3
    period = rng.uniform(0.2, 6.0, n)
    period[1] = 0.0
    for name, v in (("back", back), ("amplitude", amplitude), ("period", period)):
        kp.foreach_set(name, v.astype(np.float32))
    fc.update()
    return fc


def elastic_phase_noise(fc, seg, asin_only=False) -> np.ndarray:
    """How far float32 rounding of ELASTIC's wave argument (w d - s) 2pi / P moves its value,
    per segment index: an ulp of the argument's larger part (d, P or the phase s) times the
    wave's slope A 2pi / P (A = the larger of amplitude and change). With ``asin_only``,
    only the phase s = P / 2pi asin(change / A) of an amplitude above the change (an ulp
    of asinf, where libraries may differ): zero elsewhere."""
    kp = fc.keyframe_points
    key = np.array([[k.co[0], k.co[1], k.amplitude, k.period] for k in kp], np.float64)
    dur = key[seg + 1, 0] - key[seg, 0]
    change = np.abs(key[seg + 1, 1] - key[seg, 1])
    amp, per = key[seg, 2], key[seg, 3]
    per = np.abs(np.where(per == 0, dur * 0.3, per))
    noise = np.maximum(amp, change) * 2 * np.pi / per * 2 * ulp(np.maximum(dur, per))
    return np.where(amp >= change, noise, 0.0) if asin_only else noise


def blender(fc, t) -> np.ndarray:
    return np.array([fc.evaluate(float(x)) for x in t], np.float32)


@pytest.fixture
def mover(scene):
    ob = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(ob)
    return ob


@pytest.mark.parametrize("kind", EASINGS)
def test_easing_values_match_blender(mover, kind):
    for j, direction in enumerate(DIRECTIONS):
        fc = eased_fcurve(mover, kind, direction, seed=100 * EASINGS.index(kind) + j)
        frames = np.array([k.co[0] for k in fc.keyframe_points], np.float32).astype(float)
        t = np.arange(np.floor(frames[0]) - 2, np.ceil(frames[-1]) + 2, 1.0 / SAMPLES_PER_FRAME)
        theirs = blender(fc, t)
        ours = FCurveEvaluator(fc)(t)
        assert ours.dtype == np.float64 and np.array_equal(ours, ours.astype(np.float32))  # float32 values
        ours = ours.astype(np.float32)
        kp = fc.keyframe_points
        seg = np.clip(np.searchsorted(frames, t, side="right") - 1, 0, len(kp) - 2)
        key = np.array([[k.co[1], k.amplitude, k.period] for k in kp], np.float64)
        begin, end = key[seg, 0], key[seg + 1, 0]
        scale = np.maximum.reduce([np.abs(begin), np.abs(end), np.abs(theirs.astype(float))])
        bound = 2.0 * ulp(scale)
        if kind == "ELASTIC":
            scale = np.maximum(scale, key[seg, 1])
            bound = 2.0 * ulp(scale) + elastic_phase_noise(fc, seg, asin_only=True)
        diff = np.abs(ours.astype(float) - theirs.astype(float))
        raw = int(np.abs(ordered(ours) - ordered(theirs)).max())
        WORST[(kind, direction)] = (float((diff / ulp(scale)).max()), raw)
        if kind in NO_LIBM:
            assert raw == 0, (kind, direction)  # bit for bit
        bad = diff > bound
        assert not bad.any(), (kind, direction, t[bad][:3], ours[bad][:3], theirs[bad][:3])
        channels(mover).remove(fc)
    if kind == EASINGS[-1]:
        print("\nlargest easing differences (ulps of the values involved, ulps of the result):",
              {f"{k}/{d}": (round(v, 2), raw) for (k, d), (v, raw) in sorted(WORST.items()) if raw})


@pytest.mark.parametrize("kind", EASINGS)
def test_easing_slopes_integrate_to_blender_values(mover, kind):
    """The slope (d value / d frame) integrated between samples 1/8 frame apart (16-point
    Gauss-Legendre on the pieces between ``breakpoints``) gives Blender's change of value
    there: a wrong slope, or a kink missing from the breakpoints, would not."""
    x, w = np.polynomial.legendre.leggauss(16)
    for j, direction in enumerate(DIRECTIONS):
        fc = eased_fcurve(mover, kind, direction, seed=7 + 100 * EASINGS.index(kind) + j)
        ev = FCurveEvaluator(fc)
        a, b = ev.domain
        t = np.arange(np.ceil(a), np.floor(b), 1.0 / SAMPLES_PER_FRAME) + 1.0 / 32
        lo, hi = t[:-1], t[1:]
        # not across keys; for CIRC not within 1/4 frame of a key or of the middle of an ease
        # in-out either: its slope is infinite there and Blender's float32 1 - u * u cancels
        gap, near = (0.25, ev.breakpoints) if kind == "CIRC" else (1e-3, ev.frames)
        keep = ~((near[None] >= lo[:, None] - gap) & (near[None] <= hi[:, None] + gap)).any(axis=1)
        lo, hi = lo[keep], hi[keep]
        total = np.zeros(lo.size)
        size = np.zeros(lo.size)
        for i in range(lo.size):
            edges = np.unique(np.concatenate([np.linspace(lo[i], hi[i], 9),
                                              ev.breakpoints[(ev.breakpoints > lo[i]) & (ev.breakpoints < hi[i])]]))
            m, r = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
            nodes = (m[:, None] + r[:, None] * x[None]).ravel()
            slope = ev.derivative(nodes).reshape(m.size, -1)
            total[i] = (r[:, None] * slope * w[None]).sum()
            size[i] = (r[:, None] * np.abs(slope) * w[None]).sum()
        change = blender(fc, hi).astype(float) - blender(fc, lo).astype(float)
        seg = np.searchsorted(ev.frames, lo) - 1
        keys = np.abs(ev.values)
        values = np.maximum.reduce([np.abs(blender(fc, hi)), np.abs(blender(fc, lo)), keys[seg], keys[seg + 1]])
        tol = 4 * ulp(values) + 1e-6 * size  # float32 rounding of Blender's values (of its largest terms)
        if kind == "ELASTIC":
            tol += 2 * elastic_phase_noise(fc, seg)
        err = np.abs(total - change)
        assert (err <= tol).all(), (kind, direction, lo[err > tol][:3], total[err > tol][:3], change[err > tol][:3])
        channels(mover).remove(fc)


# ------------------------------------------------------------------ retime
KEYS = {1: (0.0, 0.0, 0.0), 9: (3.0, 1.0, 0.5), 21: (5.0, 4.0, -1.0), 30: (1.0, 6.0, 0.0)}


def _old_easing(self, seg, t, derivative, continuous=False):
    """The evaluation before the vectorized easing: Blender's fcurve.evaluate per sample
    (its slope by central differences)."""
    ev = self.fcurve.evaluate
    if not derivative:
        return np.array([ev(float(f)) for f in t])
    h = 1e-3
    return np.array([(ev(float(f) + h) - ev(float(f) - h)) / (2 * h) for f in t])


def _retimed_track(scene, kind, monkeypatch=None):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    addon.register()
    try:
        ob = bpy.data.objects.new("Mover", None)
        scene.collection.objects.link(ob)
        for f, p in KEYS.items():
            ob.location = p
            ob.keyframe_insert("location", frame=f)
        for fc in channels(ob):
            for k in fc.keyframe_points:
                k.interpolation = kind
        fcs = [channels(ob).find("location", i) for i in range(3)]
        f0, f1 = min(KEYS), max(KEYS)
        dense_t = np.linspace(f0, f1, 400 * (f1 - f0) + 1)
        dense = np.array([[fc.evaluate(x) for fc in fcs] for x in dense_t])
        bpy.context.view_layer.update()
        ob.select_set(True)
        bpy.context.view_layer.objects.active = ob
        if monkeypatch is not None:
            monkeypatch.setattr(read_keys.FCurveEvaluator, "_easing", _old_easing)
        assert bpy.ops.spline_motion.retime_motion(path_source="FCURVES") == {"FINISHED"}
        if monkeypatch is not None:
            monkeypatch.undo()
        track = []
        for f in range(f0, f1 + 1):
            scene.frame_set(f)
            track.append(np.array(ob.matrix_world.translation))
        return np.array(track), dense
    finally:
        addon.unregister()


def _arc_error(track, dense) -> tuple[float, float]:
    """Largest distance of the retimed positions from the old path's points at equal
    arc length (the path densely sampled by Blender), and the path length."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    want_s = np.linspace(0.0, cum[-1], len(track))
    want = np.stack([np.interp(want_s, cum, dense[:, i]) for i in range(3)], axis=1)
    return float(np.linalg.norm(track - want, axis=1).max()), float(cum[-1])


def test_retime_on_sine_keys_as_before(scene, monkeypatch):
    new, dense = _retimed_track(scene, "SINE")
    old, _ = _retimed_track(scene, "SINE", monkeypatch)
    err_new, length = _arc_error(new, dense)
    err_old, _ = _arc_error(old, dense)
    # the same result as the per-sample evaluation within the retime's tolerance
    # (test_ops_curve_retime: 2e-4 of the length), and at least as close to the truth
    assert np.linalg.norm(new - old, axis=1).max() < 2e-4 * length
    assert err_new < 2e-5 * length
    assert err_new <= err_old + 1e-6 * length


def test_a_circ_eased_f_curve_path_retime_no_longer_warns(capfd):
    """Circ easing's speed is infinite at its keys: the F-Curves path's arc length used not
    to converge (a straight path of keys with Circ Ease In measured 0.18% short, review) and
    the retime warned. It is integrated with a change of variable now (test_retime_circ.py):
    no warning, and the length is the polyline's (every channel eases the same way)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    ob = bpy.data.objects.new("M", None)
    bpy.context.scene.collection.objects.link(ob)
    keys = [(1, (0, 0, 0)), (30, (5, 2, 0)), (60, (6, 8, 1)), (100, (0, 10, 3))]
    for f, p in keys:
        ob.location = p
        ob.keyframe_insert("location", frame=f)
    for fc in channels(ob):
        for k in fc.keyframe_points:
            k.interpolation, k.easing = "CIRC", "EASE_IN"
        fc.update()
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    capfd.readouterr()
    assert bpy.ops.spline_motion.retime_motion(path_source="FCURVES", keep_holds=False) == {"FINISHED"}
    out = capfd.readouterr().out
    assert "could not be measured to the tolerance" not in out and "Warning" not in out, out
    truth = np.linalg.norm(np.diff(np.array([p for _, p in keys], float), axis=0), axis=1).sum()
    assert float(out.split("length ")[1].split(" ")[0]) == pytest.approx(truth, abs=6e-5)  # 18.1828
