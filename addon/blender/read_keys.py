"""Keyframes into arrays and exact F-curve evaluators.

- ``keyed_values(ob, path)``: the keyed values of every component at the union of
  their key frames (for re-interpolation through a new spline).
- ``rotation_keys(ob)``: keyed orientations as unit quaternions (w, x, y, z) in any
  rotation mode; ``location_keys`` likewise. Components without keys (keys on one
  channel only) take their current value (``StaticChannel``).
- ``FCurveEvaluator(fcurve)``: the F-curve exactly as ``fcurve.evaluate`` computes it
  (Bezier keys with the handles Blender computed, linear, constant, the easing
  interpolations of ``easing.py``; extrapolation),
  vectorized over frames. Its Bezier segments are 2-D Bezier curves (frame, value):
  the value at a frame solves x(u) = frame, as Blender does (``findzero`` /
  ``solve_cubic`` in fcurve.cc, after ``BKE_fcurve_correct_bezpart``), in Blender's
  float32 arithmetic.

F-curves are found through ``anim.channels`` (legacy and slotted actions).
"""

from __future__ import annotations

import bpy
import numpy as np

from ..core.euler import from_euler
from ..core.quaternion import from_axis_angle
from .anim import channels
from .easing import CIRC, EASING_TYPES, ease, ease_slope, kinks, singular_times
from .errors import SplineMotionError

_IPO = {item.identifier: item.value for item in bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items}
CONSTANT, LINEAR, BEZIER = _IPO["CONSTANT"], _IPO["LINEAR"], _IPO["BEZIER"]
BINARYSEARCH_THRESH = 1e-4  # BEZT_BINARYSEARCH_THRESH: a frame this close to a key gets the key's value
_SMALL = np.float32(-1.0e-10)
_END = np.float32(1.000001)
_FLT_EPSILON = np.float32(np.finfo(np.float32).eps)

COMPONENTS = {
    "location": "XYZ",
    "scale": "XYZ",
    "rotation_euler": "XYZ",
    "rotation_quaternion": "WXYZ",
    "rotation_axis_angle": ("angle", "X", "Y", "Z"),
}

f32 = np.float32


# ------------------------------------------------------------------ evaluator
def _sqrt3d(d: np.ndarray) -> np.ndarray:
    """Blender's real cube root: exp(log(|d|) / 3) with the sign of d, 0 at 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.exp(np.log(np.abs(d)) / 3.0)
    return np.where(d == 0.0, 0.0, np.where(d < 0.0, -r, r))


def _first_root(candidates: list[np.ndarray], masks: list[np.ndarray] | None = None):
    """The first candidate (rounded to float32) in [SMALL, 1.000001], as solve_cubic returns it."""
    root = np.zeros(candidates[0].shape, np.float32)
    found = np.zeros(candidates[0].shape, bool)
    for i, cand in enumerate(candidates):
        with np.errstate(invalid="ignore"):
            c = cand.astype(np.float32)
            ok = (c >= _SMALL) & (c <= _END) & ~found
        if masks is not None:
            ok &= masks[i]
        root = np.where(ok, c, root)
        found |= ok
    return root, found


def solve_cubic(c0, c1, c2, c3) -> tuple[np.ndarray, np.ndarray]:
    """Vectorized ``solve_cubic`` of Blender's fcurve.cc: the first root of
    c0 + c1 u + c2 u^2 + c3 u^3 in [0, 1] (float32) and whether there is one."""
    c0, c1, c2, c3 = (np.asarray(c, dtype=np.float64) for c in (c0, c1, c2, c3))
    cubic = c3 != 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        a = c2 / c3 / 3.0
        b = c1 / c3
        c = c0 / c3
        p = b / 3.0 - a * a
        q = (2.0 * a * a * a - a * b + c) / 2.0
        d = q * q + p * p * p
        t_pos = np.sqrt(d)
        r_pos = _sqrt3d(-q + t_pos) + _sqrt3d(-q - t_pos) - a
        t0 = _sqrt3d(-q)
        phi = np.arccos(-q / np.sqrt(-(p * p * p)))
        tt = np.sqrt(-p)
        pp = np.cos(phi / 3.0)
        qq = np.sqrt(3.0 - 3.0 * pp * pp)
        # quadratic and linear cases (c3 == 0)
        disc = c1 * c1 - 4.0 * c2 * c0
        sq = np.sqrt(disc)
        quad0 = (-c1 - sq) / (2.0 * c2)
        quad1 = (-c1 + sq) / (2.0 * c2)
        quad_double = -c1 / (2.0 * c2)
        lin = -c0 / c1
    pos, zero, neg = cubic & (d > 0.0), cubic & (d == 0.0), cubic & (d < 0.0)
    quad = ~cubic & (c2 != 0.0)
    linear = ~cubic & (c2 == 0.0) & (c1 != 0.0)
    const = ~cubic & (c2 == 0.0) & (c1 == 0.0) & (c0 == 0.0)
    candidates = [r_pos, 2.0 * t0 - a, -t0 - a, 2.0 * tt * pp - a, -tt * (pp + qq) - a, -tt * (pp - qq) - a,
                  quad0, quad1, quad_double, lin, np.zeros_like(c0)]
    masks = [pos, zero, zero, neg, neg, neg, quad & (disc > 0), quad & (disc > 0), quad & (disc == 0), linear,
             const]
    return _first_root(candidates, masks)


def correct_bezpart(v1, v2, v3, v4):
    """``BKE_fcurve_correct_bezpart`` vectorized (float32): shorten handles longer in time
    than their segment. Each argument is (..., 2) (frame, value); returns new v2, v3."""
    v1, v2, v3, v4 = (np.asarray(v, dtype=np.float32) for v in (v1, v2, v3, v4))
    h1 = v1 - v2
    h2 = v4 - v3
    seg = (v4[..., 0] - v1[..., 0])[..., None]
    len1 = np.abs(h1[..., :1])
    len2 = np.abs(h2[..., :1])
    some = (len1 + len2) != 0
    with np.errstate(divide="ignore", invalid="ignore"):
        new2 = np.where(some & (len1 > seg), v1 - (seg / len1) * h1, v2)
        new3 = np.where(some & (len2 > seg), v4 - (seg / len2) * h2, v3)
    return new2.astype(np.float32), new3.astype(np.float32)


def _describe_fcurve(fc) -> str:
    return f"{fc.data_path}[{fc.array_index}]"


class FCurveEvaluator:
    """An F-curve exactly as Blender evaluates it, vectorized over frames.

    Reads the keys (``co``, the handles Blender computed, interpolation) once with
    ``foreach_get``. ``self(frames)`` gives values (float64 of Blender's float32
    results) of shape frames.shape; ``derivative(frames)`` gives d value / d frame.
    Keys with easing interpolations (SINE ... ELASTIC, with their easing direction,
    Back overshoot and Elastic amplitude / period) are evaluated by ``easing.ease`` in
    Blender's float32 arithmetic (their slopes analytically, ``easing.ease_slope``).
    F-curves with active
    modifiers are refused (their effect is not reproduced).

    ``continuous=True`` (for measuring the curve, e.g. its arc length) gives instead the
    continuous curve that Blender's values lie on: frames in float64 and no snapping to a
    key within 1e-4 frames (Blender gives the key's value there: near Circ's infinite
    slope that skips 0.3 % of a segment), slopes of the segment containing each frame, and
    Circ segments in float64 (float32 resolves their value near the infinite slope only
    to about 3e-4 of the change).
    """

    def __init__(self, fcurve):
        self.fcurve = fcurve
        kp = fcurve.keyframe_points
        n = len(kp)
        if n == 0:
            raise SplineMotionError(f"the F-curve {_describe_fcurve(fcurve)} has no keyframes")
        from .anim import muted

        why = muted(fcurve)
        if why is not None:
            raise SplineMotionError(f"the F-curve {_describe_fcurve(fcurve)} is muted{why}: Blender does not play "
                                    "its keys; unmute it (or delete it) first")
        mods = [m for m in fcurve.modifiers if not m.mute and m.active]
        if mods:
            raise SplineMotionError(
                f"the F-curve {_describe_fcurve(fcurve)} has modifiers ({', '.join(m.type for m in mods)}); "
                "Spline Motion reads keys only: apply, mute or remove the modifiers first"
            )

        def get(attr, width, dtype=None):
            buf = np.empty(n * width, dtype=dtype or (np.float32 if width > 1 else np.int32))
            kp.foreach_get(attr, buf)
            return buf.reshape(n, width) if width > 1 else buf

        self.co = get("co", 2)
        self.left = get("handle_left", 2)
        self.right = get("handle_right", 2)
        self.ipo = get("interpolation", 1)
        self._eased = np.isin(self.ipo[:-1], list(EASING_TYPES.values()))
        if self._eased.any():  # per key: easing direction, Back overshoot, Elastic amplitude and period
            self.easing = get("easing", 1)
            self.back, self.amplitude, self.period = (get(a, 1, np.float32) for a in ("back", "amplitude", "period"))
        if n > 1 and (np.diff(self.co[:, 0]) < 0).any():
            raise SplineMotionError(
                f"the keys of the F-curve {_describe_fcurve(fcurve)} are not in time order; "
                "move a key in the Graph Editor (Blender sorts them) and try again"
            )
        self.linear_extrapolation = fcurve.extrapolation == "LINEAR"
        self.n = n
        # Per segment i (keys i, i+1): Blender's flat test, corrected Bezier, coefficients.
        if n > 1:
            v1, v4 = self.co[:-1], self.co[1:]
            v2, v3 = self.right[:-1], self.left[1:]
            eps = _FLT_EPSILON
            self.flat = (
                (np.abs(v1[:, 1] - v4[:, 1]) < eps) & (np.abs(v2[:, 1] - v3[:, 1]) < eps)
                & (np.abs(v3[:, 1] - v4[:, 1]) < eps)
            )
            w2, w3 = correct_bezpart(v1, v2, v3, v4)
            self.bez = np.stack([v1, w2, w3, v4], axis=1)  # (n-1, 4, 2) float32

    @property
    def frames(self) -> np.ndarray:
        """Key frames (n,)."""
        return self.co[:, 0].astype(float)

    @property
    def breakpoints(self) -> np.ndarray:
        """Frames (k,) increasing where the value may lose smoothness: the keys, and inside
        eased segments where the easing changes formula (``easing.kinks``)."""
        frames = self.co[:, 0].astype(float)
        if self.n < 2 or not self._eased.any():
            return np.unique(frames)
        seg = np.flatnonzero(self._eased)
        x0 = self.co[seg, 0]
        inner = kinks(self.ipo[seg], self.easing[seg], self.co[seg + 1, 1] - self.co[seg, 1], self.co[seg + 1, 0] - x0,
                      self.amplitude[seg], self.period[seg])
        inner = (x0.astype(float)[:, None] + inner).ravel()
        return np.unique(np.concatenate([frames, inner[np.isfinite(inner)]]))

    @property
    def singular_frames(self) -> np.ndarray:
        """Frames (k,) increasing where the slope is infinite, like 1 / sqrt(distance) (Circ
        easing: ``easing.singular_times``); among ``breakpoints``."""
        if self.n < 2 or not self._eased.any():
            return np.zeros(0)
        seg = np.flatnonzero(self._eased)
        x0 = self.co[seg, 0].astype(float)
        at = singular_times(self.ipo[seg], self.easing[seg], self.co[seg + 1, 0].astype(float) - x0)
        return np.unique((x0 + at)[np.isfinite(at)])

    @property
    def values(self) -> np.ndarray:
        """Key values (n,)."""
        return self.co[:, 1].astype(float)

    @property
    def domain(self) -> tuple[float, float]:
        """(first, last) key frame."""
        return float(self.co[0, 0]), float(self.co[-1, 0])

    # ------------------------------------------------------------------ parts
    def _extrapolate(self, t: np.ndarray, last: bool, slope_only: bool = False) -> np.ndarray:
        k = self.n - 1 if last else 0
        x, y = self.co[k]
        ipo = self.ipo[k]
        out_slope = f32(0.0)
        if not (ipo == CONSTANT or not self.linear_extrapolation):
            if ipo == LINEAR:
                if self.n > 1:
                    nb = self.co[k - 1 if last else 1]
                    fac = f32(nb[0] - x)
                    out_slope = f32(0.0) if fac == 0 else f32(f32(nb[1] - y) / fac)
            else:
                h = self.right[k] if last else self.left[k]
                fac = f32(x - h[0])
                out_slope = f32(0.0) if fac == 0 else f32(f32(y - h[1]) / fac)
        if slope_only:
            return np.full(t.shape, float(out_slope))
        dx = (x - t).astype(np.float32)
        return (y - out_slope * dx).astype(np.float32)

    def _locate(self, t: np.ndarray, snap: float = BINARYSEARCH_THRESH):
        """(segment index, exact key index or -1) for frames strictly inside the keys; a frame
        within ``snap`` of a key is at the key."""
        x = self.co[:, 0]
        nearest = np.clip(np.searchsorted(x, t), 1, self.n - 1)
        left_closer = np.abs(t - x[nearest - 1]) <= np.abs(x[nearest] - t)
        key = np.where(left_closer, nearest - 1, nearest)
        exact = np.abs(t.astype(np.float64) - x[key]) <= snap
        seg = np.clip(np.searchsorted(x, t, side="right") - 1, 0, self.n - 2)
        return seg, np.where(exact, key, -1)

    def _bezier(self, seg: np.ndarray, t: np.ndarray):
        """Root u (float32) of x(u) = t on each segment, whether found, and the y coefficients."""
        q = self.bez[seg]  # (k, 4, 2)
        qx, qy = q[..., 0], q[..., 1]
        c0 = (qx[:, 0] - t).astype(np.float32)
        c1 = f32(3.0) * (qx[:, 1] - qx[:, 0])
        c2 = f32(3.0) * (qx[:, 0] - f32(2.0) * qx[:, 1] + qx[:, 2])
        c3 = qx[:, 3] - qx[:, 0] + f32(3.0) * (qx[:, 1] - qx[:, 2])
        u, ok = solve_cubic(c0, c1, c2, c3)
        return u, ok, qx, qy

    def _evaluate(self, t: np.ndarray, derivative: bool, continuous: bool = False) -> np.ndarray:
        out = np.zeros(t.shape, np.float64)
        before = t <= self.co[0, 0]
        after = ~before & (t >= self.co[-1, 0])
        if before.any():
            out[before] = self._extrapolate(t[before], False, derivative)
        if after.any():
            out[after] = self._extrapolate(t[after], True, derivative)
        inside = ~(before | after)
        if not inside.any():
            return out
        ti = t[inside]
        seg, key = self._locate(ti, 0.0 if continuous else BINARYSEARCH_THRESH)
        res = np.zeros(ti.shape, np.float64)
        exact = key >= 0
        if not derivative:
            res[exact] = self.co[key[exact], 1]
        else:  # the slope of the segment that starts at the key (the last key: the one ending there)
            seg = np.where(exact, np.minimum(key, self.n - 2), seg)
            exact = np.zeros_like(exact)
        ipo = self.ipo[seg]
        x0, y0 = self.co[seg, 0], self.co[seg, 1]
        x1, y1 = self.co[seg + 1, 0], self.co[seg + 1, 1]
        duration = (x1 - x0).astype(np.float32)
        todo = ~exact
        const = todo & ((ipo == CONSTANT) | (duration == 0))
        res[const] = 0.0 if derivative else y0[const]
        lin = todo & ~const & (ipo == LINEAR)
        if lin.any():
            change = (y1[lin] - y0[lin]).astype(np.float32)
            if derivative:
                res[lin] = change / duration[lin]
            else:
                time = (ti[lin] - x0[lin]).astype(np.float32)
                res[lin] = (change * time / duration[lin] + y0[lin]).astype(np.float32)
        bez = todo & ~const & (ipo == BEZIER)
        flat = bez & self.flat[seg]
        res[flat] = 0.0 if derivative else y0[flat]
        bez &= ~flat
        if bez.any():
            u, ok, qx, qy = self._bezier(seg[bez], ti[bez])
            if derivative:
                res[bez] = np.where(ok, _bezier_slope(qx, qy, u.astype(np.float64)), 0.0)
            else:
                res[bez] = np.where(ok, _berekeny(qy, u), 0.0)
        eased = todo & ~const & ~lin & (ipo != BEZIER)
        if eased.any():
            res[eased] = self._easing(seg[eased], ti[eased], derivative, continuous)
        out[inside] = res
        return out

    def _easing(self, seg: np.ndarray, t: np.ndarray, derivative: bool, continuous: bool = False) -> np.ndarray:
        """Eased segments (SINE ... ELASTIC), vectorized as Blender computes them (``easing``);
        ``continuous``: Circ in float64 at the float64 frames ``t``."""
        known = self._eased[seg]
        res = np.zeros(t.shape, np.float64)
        if not known.all():  # an interpolation this code does not know: Blender's own value (and slope)
            ev = self.fcurve.evaluate
            h = 1e-3
            res[~known] = [(ev(float(f) + h) - ev(float(f) - h)) / (2 * h) if derivative else ev(float(f))
                           for f in t[~known]]
        if not known.any():
            return res
        seg, t = seg[known], t[known]
        x0, y0 = self.co[seg, 0], self.co[seg, 1]
        if continuous:  # the differences of float32 keys exactly
            x0, y0 = x0.astype(np.float64), y0.astype(np.float64)
        duration = self.co[seg + 1, 0] - x0
        change = self.co[seg + 1, 1] - y0
        params = (self.back[seg], self.amplitude[seg], self.period[seg])
        kind, easing = self.ipo[seg], self.easing[seg]
        if derivative:
            res[known] = ease_slope(kind, easing, t.astype(np.float64) - x0, change, duration, *params)
            return res
        res[known] = ease(kind, easing, (t - x0).astype(np.float32), y0, change, duration, *params)
        wide = (kind == CIRC) if continuous else None
        if wide is not None and wide.any():
            sub = np.flatnonzero(known)[wide]
            res[sub] = ease(kind[wide], easing[wide], t[wide] - x0[wide], y0[wide], change[wide], duration[wide],
                            *(p[wide] for p in params), dtype=np.float64)
        return res

    # ------------------------------------------------------------------ public
    def __call__(self, frames, continuous: bool = False) -> np.ndarray:
        """Values at ``frames`` (any shape), as ``fcurve.evaluate(frame)`` gives them (or the
        continuous curve they lie on: see the class)."""
        t = np.asarray(frames, dtype=np.float64)
        if not np.isfinite(t).all():
            raise ValueError("frames must be finite numbers")
        t32 = t.ravel() if continuous else t.astype(np.float32).ravel()
        return self._evaluate(t32, False, continuous).reshape(t.shape)

    def derivative(self, frames, continuous: bool = False) -> np.ndarray:
        """d value / d frame at ``frames`` (any shape); at a key, the slope leaving it (within
        1e-4 frames of it too, unless ``continuous``: see the class)."""
        t = np.asarray(frames, dtype=np.float64)
        if not np.isfinite(t).all():
            raise ValueError("frames must be finite numbers")
        t32 = t.ravel() if continuous else t.astype(np.float32).ravel()
        return self._evaluate(t32, True, continuous).reshape(t.shape)


def _berekeny(qy: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Blender's ``berekeny``: the cubic in y at u, in float32, in Blender's order of operations."""
    f1, f2, f3, f4 = qy[:, 0], qy[:, 1], qy[:, 2], qy[:, 3]
    c0 = f1
    c1 = f32(3.0) * (f2 - f1)
    c2 = f32(3.0) * (f1 - f32(2.0) * f2 + f3)
    c3 = f4 - f1 + f32(3.0) * (f2 - f3)
    u = u.astype(np.float32)
    return (c0 + u * c1 + u * u * c2 + u * u * u * c3).astype(np.float32)


def _bezier_slope(qx: np.ndarray, qy: np.ndarray, u: np.ndarray) -> np.ndarray:
    """dy/dx = y'(u) / x'(u) of the (frame, value) Bezier at u."""

    def d(q):
        q = q.astype(np.float64)
        return 3 * ((1 - u) ** 2 * (q[:, 1] - q[:, 0]) + 2 * u * (1 - u) * (q[:, 2] - q[:, 1])
                    + u**2 * (q[:, 3] - q[:, 2]))

    dx = d(qx)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(dx != 0, d(qy) / dx, 0.0)


# ----------------------------------------------------------------- keyed data
def _components(ob, data_path: str, n_components: int | None) -> int:
    if n_components is not None:
        return int(n_components)
    try:
        value = ob.path_resolve(data_path)
    except ValueError:
        raise SplineMotionError(f"'{ob.name}' has no property '{data_path}'") from None
    try:
        return len(value)
    except TypeError:
        return 1


class StaticChannel:
    """An unkeyed component: its current (static) value at every frame, with the
    ``FCurveEvaluator`` protocol (no keys: ``co`` is (0, 2))."""

    def __init__(self, value: float):
        self.value = float(value)
        self.co = np.zeros((0, 2), np.float32)
        self.breakpoints = np.zeros(0)
        self.singular_frames = np.zeros(0)

    def __call__(self, frames, continuous: bool = False) -> np.ndarray:
        return np.full(np.shape(frames), self.value)

    def derivative(self, frames, continuous: bool = False) -> np.ndarray:
        return np.zeros(np.shape(frames))


def _static_values(ob, data_path: str, c: int) -> np.ndarray:
    value = ob.path_resolve(data_path)
    return np.array(value, dtype=float).reshape(-1) if c > 1 else np.array([float(value)])


def keyed_components(ob, data_path: str, n_components: int | None = None) -> list[int]:
    """Indices of the components of ``data_path`` on ``ob`` that have keys (maybe none)."""
    c = _components(ob, data_path, n_components)
    ch = channels(ob)
    if ch is None:
        return []
    fcs = [ch.find(data_path, i) for i in range(c)]
    return [i for i, fc in enumerate(fcs) if fc is not None and len(fc.keyframe_points)]


def no_keys_advice(ob, data_path: str) -> str:
    """What to add to "has no keys on ...; key it first" when the keys are likely
    elsewhere: in NLA strips (the action pushed down), or on bones of an armature worked
    on in Object Mode. '' when nothing suggests it."""
    ad = ob.animation_data
    if ad is not None and any(len(t.strips) for t in ad.nla_tracks):
        return (" (or, if the keys are in an NLA strip: select the strip in the NLA Editor and press Tab to edit "
                "it in tweak mode, then run this again)")
    if ob.type == "ARMATURE" and not data_path.startswith("pose.bones"):
        ch = channels(ob)
        if ch is not None and any(fc.data_path.startswith("pose.bones") for fc in ch):
            return " (its bones have keys: to work on them, switch to Pose Mode and select the bones)"
    return ""


def channel_evaluators(ob, data_path: str, n_components: int | None = None) -> list:
    """One evaluator per component of ``data_path`` on ``ob``: ``FCurveEvaluator`` for a
    keyed component, ``StaticChannel`` (its current value) for one without keys (keys
    on one channel, e.g. location X only). At least one component must be keyed."""
    c = _components(ob, data_path, n_components)
    ch = channels(ob)
    if ch is None or len(ch) == 0:
        raise SplineMotionError(f"'{ob.name}' has no animation; key its {data_path.replace('_', ' ')} "
                                f"first{no_keys_advice(ob, data_path)}")
    have = keyed_components(ob, data_path, c)
    if not have:
        raise SplineMotionError(f"'{ob.name}' has no keys on {data_path}; key it first{no_keys_advice(ob, data_path)}")
    static = _static_values(ob, data_path, c)
    return [FCurveEvaluator(ch.find(data_path, i)) if i in have else StaticChannel(static[i]) for i in range(c)]


def keyed_values(ob, data_path: str, n_components: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Frames (k,) and values (k, c) of ``data_path`` at the union of its key frames.

    ``n_components`` defaults to the property's length (1 for a scalar). A component
    without keys at a frame takes its F-curve's value there (as Blender evaluates it);
    a component without any keys takes its current value. Raises ``SplineMotionError``
    when the object has no animation or no component has keys.
    """
    evs = channel_evaluators(ob, data_path, n_components)
    frames = np.unique(np.concatenate([e.co[:, 0] for e in evs])).astype(float)
    return frames, np.stack([e(frames) for e in evs], axis=1)


def location_keys(ob, owner=None) -> tuple[np.ndarray, np.ndarray]:
    """Frames (k,) and keyed locations (k, 3) of ``owner`` (default the object itself,
    in its parent space; a pose bone of ``ob``: its ``pose.bones["name"].location``)."""
    return keyed_values(ob, (ob if owner is None else owner).path_from_id("location"), 3)


def rotation_path(ob) -> tuple[str, int]:
    """The rotation channel of the object's ``rotation_mode`` and its size."""
    mode = ob.rotation_mode
    if mode == "QUATERNION":
        return "rotation_quaternion", 4
    if mode == "AXIS_ANGLE":
        return "rotation_axis_angle", 4
    return "rotation_euler", 3


def needed_components(keyed: list[int], values: np.ndarray, static: np.ndarray, tol: float = 1e-7) -> list[int]:
    """Components to write back: the keyed ones, and those whose new values (n, c) leave
    their static value (c,) by more than ``tol`` anywhere."""
    moves = np.abs(np.asarray(values) - np.asarray(static)[None]).max(axis=0) > tol
    return [i for i in range(len(static)) if i in keyed or moves[i]]


# ---------------------------------------------------------------- rotations
def axis_angle_to_quaternion(axis_angle: np.ndarray) -> np.ndarray:
    """Quaternions (k, 4) of Blender axis-angle values (k, 4) (angle, x, y, z); a zero
    axis gives the identity, as in Blender (the core refuses a zero axis)."""
    aa = np.asarray(axis_angle, dtype=float)
    q = np.tile([1.0, 0.0, 0.0, 0.0], aa.shape[:-1] + (1,))
    turning = np.linalg.norm(aa[..., 1:], axis=-1) > 0
    q[turning] = from_axis_angle(aa[turning][..., 1:], aa[turning][..., 0])
    return q


def rotation_keys(ob, owner=None) -> tuple[np.ndarray, np.ndarray]:
    """Frames (k,) and keyed orientations as unit quaternions (k, 4) (w, x, y, z).

    Reads the channel of the ``rotation_mode`` of ``owner`` (default the object itself;
    a pose bone of ``ob``, whose F-curves are ``pose.bones["name"].rotation_*`` in the
    armature's action): quaternion, any of the six Euler orders, axis-angle, converted
    as Blender does; quaternion keys are normalized (Blender normalizes them when it
    builds the matrix), signs are kept.
    """
    owner = ob if owner is None else owner
    mode = owner.rotation_mode
    if mode == "QUATERNION":
        frames, q = keyed_values(ob, owner.path_from_id("rotation_quaternion"), 4)
        norm = np.linalg.norm(q, axis=1, keepdims=True)
        if (norm == 0).any():
            f = frames[int(np.argmax(norm[:, 0] == 0))]
            raise SplineMotionError(f"'{owner.name}' has a zero quaternion key at frame {f:g}; it is not a rotation")
        return frames, q / norm
    if mode == "AXIS_ANGLE":
        frames, aa = keyed_values(ob, owner.path_from_id("rotation_axis_angle"), 4)
        return frames, axis_angle_to_quaternion(aa)
    frames, e = keyed_values(ob, owner.path_from_id("rotation_euler"), 3)
    return frames, from_euler(e, mode)
