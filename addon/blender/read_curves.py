"""Curve objects into core curves, matching Blender's own evaluation.

``read_path(ob)`` reads one spline of a legacy Curve object (Bezier, NURBS, Poly)
or one curve of a new Curves object (Catmull-Rom, Bezier, NURBS, Poly) into a
core ``PiecewiseBezier`` in world space, over Blender's own spline parameter:

- Bezier and Poly: point i sits at t = i (cyclic adds the closing segment);
- Catmull-Rom (Curves): the uniform one, point i at t = i, end points duplicated;
- NURBS: the knot parameter, over [knots[order - 1], knots[n]] of the knot vector
  Blender derives from the point count, the order and the endpoint / Bezier / cyclic
  flags (``nurbs_knots``); cyclic splines wrap their first order - 1 points.

``blender_parameters`` gives the parameters of the points Blender evaluates for the
running version (5.0 samples NURBS per knot span, 4.x uniformly over the range), so
``path.curve(path.samples)`` lands on Blender's evaluated polyline.

All bulk data moves with ``foreach_get``; the world matrix is applied with numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from ..core import Bezier, CatmullRom, PiecewiseBezier, Polyline
from ..core.bspline_basis import bezier_extraction, check_knots
from .errors import SplineMotionError

#: Blender 5.0 evaluates legacy NURBS through the Curves code, per knot span.
LEGACY_NURBS_PER_SPAN = bpy.app.version >= (5, 0, 0)
#: Curves objects too sample NURBS per knot span from 5.0 (4.2 and 4.5: uniformly).
CURVES_NURBS_PER_SPAN = bpy.app.version >= (5, 0, 0)

KINDS = ("CATMULL_ROM", "POLY", "BEZIER", "NURBS")  # Curves ``curve_type`` values 0..3
KNOTS_MODES = ("NORMAL", "ENDPOINT", "BEZIER", "ENDPOINT_BEZIER", "CUSTOM")  # ``knots_mode`` 0..4
VECTOR_HANDLE = 2  # Curves ``handle_type_left/right`` value of VECTOR


class Path:
    """One spline of a curve object, read exactly, in world space.

    curve : 3-D ``PiecewiseBezier`` in world space over Blender's spline parameter.
    tilt, radius : scalar ``PiecewiseBezier`` over the same parameter (radians and
        Blender units), or None when the spline has no such data; built on first use
        (the constructor also takes a zero-argument function that builds one).
    cyclic : the spline is closed.
    source : a short description for messages, e.g. "Bezier spline 0 of 'Road'".
    kind : "BEZIER", "NURBS", "POLY" or "CATMULL_ROM" ("JOINED" for joined splines).
    samples : parameters (k,) of the points Blender evaluates for this spline in the
        running Blender version, in order (its evaluated polyline); the constructor also
        takes a zero-argument function that makes them (called on first use).
    """

    def __init__(self, curve: PiecewiseBezier, tilt, radius, cyclic: bool, source: str, kind: str = "",
                 samples: np.ndarray | None = None):
        self.curve = curve
        self._scalars = {"tilt": tilt, "radius": radius}
        self.cyclic = cyclic
        self.source = source
        self.kind = kind
        self._samples = np.zeros(0) if samples is None else samples

    def _scalar(self, name: str) -> PiecewiseBezier | None:
        value = self._scalars[name]
        if callable(value) and not isinstance(value, PiecewiseBezier):
            value = self._scalars[name] = value()
        return value

    @property
    def tilt(self) -> PiecewiseBezier | None:
        return self._scalar("tilt")

    @tilt.setter
    def tilt(self, value) -> None:
        self._scalars["tilt"] = value

    @property
    def radius(self) -> PiecewiseBezier | None:
        return self._scalar("radius")

    @radius.setter
    def radius(self, value) -> None:
        self._scalars["radius"] = value

    @property
    def samples(self) -> np.ndarray:
        """Parameters (k,) of Blender's evaluated points (made on first use)."""
        if callable(self._samples):
            self._samples = self._samples()
        return self._samples

    @samples.setter
    def samples(self, value) -> None:
        self._samples = value

    def __repr__(self) -> str:
        return f"Path({self.source}, {self.kind}, {self.curve!r})"


class _Once:
    """A zero-argument function that calls ``build`` on first use and keeps its result."""

    def __init__(self, build):
        self._build, self._done, self._value = build, False, None

    def __call__(self):
        if not self._done:
            self._value, self._done = self._build(), True
        return self._value


@dataclass
class _Spline:
    """Raw data of one spline in object space (float64 copies of Blender's float32)."""

    kind: str
    points: np.ndarray  # (n, 3)
    cyclic: bool
    resolution: int
    source: str
    left: np.ndarray | None = None  # (n, 3) Bezier handles
    right: np.ndarray | None = None
    vector_segments: np.ndarray | None = None  # (segments,) bool: both inner handles VECTOR
    weights: np.ndarray | None = None  # (n,) NURBS weights
    order: int = 4
    knots: np.ndarray | None = None  # NURBS knots (n + order (+ order - 1 when cyclic),)
    tilt: np.ndarray | None = None
    radius: np.ndarray | None = None
    legacy: bool = True
    bound: float = 0.0  # the largest |coordinate| of points and handles (set by ``_check``)


# ---------------------------------------------------------------------- knots
def nurbs_knots(n_points: int, order: int, endpoint: bool, bezier: bool, cyclic: bool) -> np.ndarray:
    """The knot vector Blender derives for a NURBS spline (legacy flags or Curves knots mode).

    Returns n_points + order knots (+ order - 1 when cyclic: the points then wrap),
    float64 copies of Blender's float32 values. Follows ``calcknots`` in curve.cc and
    ``calculate_knots`` in curve_nurbs.cc: inner knots repeat once (order - 1 times in
    Bezier mode), endpoint mode repeats the first knot order times (order - 1 when
    cyclic), the tail copies the widths of the head.
    """
    repeat = order - 1 if bezier else 1
    head = (order - (1 if cyclic else 0)) if endpoint else (min(2, repeat) if bezier else 1)
    tail = 2 * order - 1 if cyclic else (order if endpoint else 0)
    count = n_points + order + (order - 1 if cyclic else 0)
    offset = 1 if endpoint and cyclic else 0
    knots = np.zeros(count)
    body = count - offset - tail
    j = np.arange(body)
    knots[offset : offset + body] = offset + np.where(j < head, 0, 1 + (j - head) // repeat)
    current = offset + (0 if body < head else 1 + (body - head) // repeat)
    start = count - tail
    for i in range(tail):  # at most 2 * order - 1: may read knots it has just written
        knots[start + i] = current + (knots[i] - knots[0])
    return knots


def nurbs_valid_message(n_points: int, order: int, bezier: bool, endpoint: bool, cyclic: bool) -> str:
    """Why Blender will not evaluate this NURBS ("" when it will), worded as Blender's
    ``Spline.valid_message`` (the rule of ``check_valid_num_and_order`` in curve_nurbs.cc)."""
    if n_points < order:
        return f"At least {order} points needed"
    if bezier:
        if cyclic and n_points % (order - 1):
            return f"{order - 1 - n_points % (order - 1)} more point(s) needed for Bézier"
        if not endpoint and n_points <= order:
            return f"{order + 1 - n_points} more point(s) needed for Bézier"
    return ""


def _enum_value(rna_type, prop: str, item: str) -> int:
    return rna_type.bl_rna.properties[prop].enum_items[item].value


# ----------------------------------------------------------- sample parameters
def _f32(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float32)


def _nurbs_samples(spl: _Spline) -> np.ndarray:
    k = _f32(spl.knots)
    n, order, res = spl.points.shape[0], spl.order, spl.resolution
    n_w = n + order - 1 if spl.cyclic else n
    per_span = LEGACY_NURBS_PER_SPAN if spl.legacy else CURVES_NURBS_PER_SPAN
    if per_span:
        j = np.arange(order - 1, n_w)
        j = j[k[j + 1] > k[j]]
        step = (k[j + 1] - k[j]) / _f32(res)
        params = k[j][:, None] + _f32(np.arange(res))[None, :] * step[:, None]
        params = params.ravel()
        if not spl.cyclic:
            params = np.concatenate([params, k[n_w : n_w + 1]])
        return params.astype(float)
    lo, hi = k[order - 1], k[n_w]
    count = res * (n if spl.cyclic else n - 1)
    # BKE_nurb_makeCurve (legacy) and calculate_basis_cache (Curves) in 4.x: uniform steps
    params = np.linspace(float(lo), float(hi), count, endpoint=not spl.cyclic)
    return params


def _samples(spl: _Spline) -> np.ndarray:
    n = spl.points.shape[0]
    if spl.kind == "POLY":
        return np.arange(n, dtype=float)
    if spl.kind == "NURBS":
        return _nurbs_samples(spl)
    m = n if spl.cyclic else n - 1
    res = max(int(spl.resolution), 1)
    steps = np.arange(res) / res
    vec = spl.vector_segments
    if vec is None or not vec.any():  # every segment sampled res times: no mask, one output array
        params = np.empty(m * res + (0 if spl.cyclic else 1))
        np.add(np.arange(m)[:, None], steps, out=params[: m * res].reshape(m, res))
        if not spl.cyclic:
            params[-1] = float(m)
        return params
    keep = np.ones((m, res), dtype=bool)
    keep[vec, 1:] = False
    params = (np.arange(m)[:, None] + steps)[keep]
    if not spl.cyclic:
        params = np.concatenate([params, [float(m)]])
    return params


# -------------------------------------------------------------- legacy splines
def _get(collection, attr: str, n: int, width: int = 1, dtype=np.float32) -> np.ndarray:
    buf = np.empty(n * width, dtype=dtype)
    collection.foreach_get(attr, buf)
    return buf.reshape(n, width) if width > 1 else buf


def _read_legacy(sp, index: int, name: str) -> _Spline:
    kind = sp.type
    label = {"BEZIER": "Bezier", "NURBS": "NURBS", "POLY": "Poly"}.get(kind, kind)
    source = f"{label} spline {index} of '{name}'"
    res = int(sp.resolution_u)
    if kind == "BEZIER":
        bp = sp.bezier_points
        n = len(bp)
        pts = _get(bp, "co", n, 3).astype(float)
        left = _get(bp, "handle_left", n, 3).astype(float)
        right = _get(bp, "handle_right", n, 3).astype(float)
        tilt = _get(bp, "tilt", n).astype(float)
        radius = _get(bp, "radius", n).astype(float)
        vec = _enum_value(bpy.types.BezierSplinePoint, "handle_left_type", "VECTOR")
        vl = _get(bp, "handle_left_type", n, dtype=np.uint8) == vec  # stored as chars: uint8 is the fast copy
        vr = _get(bp, "handle_right_type", n, dtype=np.uint8) == vec
        vec = vr & np.roll(vl, -1)
        vec = vec if sp.use_cyclic_u else vec[:-1]
        return _Spline(kind, pts, bool(sp.use_cyclic_u), res, source, left=left, right=right,
                       vector_segments=vec, tilt=tilt, radius=radius)
    if kind in ("NURBS", "POLY"):
        pp = sp.points
        n = len(pp)
        co = _get(pp, "co", n, 4).astype(float)
        tilt = _get(pp, "tilt", n).astype(float)
        radius = _get(pp, "radius", n).astype(float)
        spl = _Spline(kind, co[:, :3], bool(sp.use_cyclic_u), res, source, tilt=tilt, radius=radius)
        if kind == "NURBS":
            spl.weights = co[:, 3]
            spl.order = int(sp.order_u)
            msg = sp.valid_message(0) or nurbs_valid_message(
                n, spl.order, sp.use_bezier_u, sp.use_endpoint_u, spl.cyclic
            )
            if msg:
                raise SplineMotionError(
                    f"{source} is not a valid NURBS (Blender says: {msg}); Blender shows only its control "
                    "points. Add points, lower the order or turn off the Bezier option."
                )
            spl.knots = nurbs_knots(n, spl.order, bool(sp.use_endpoint_u), bool(sp.use_bezier_u), spl.cyclic)
        return spl
    raise SplineMotionError(f"{source} has the unsupported type {kind}")


# -------------------------------------------------------------- Curves objects
def _curves_attr(cv, name: str, n: int, width: int = 1, dtype=np.float32) -> np.ndarray | None:
    """A Curves attribute as an array (n,) or (n, width); None when it does not exist."""
    attr = cv.attributes.get(name)
    if attr is None:
        return None
    buf = np.empty(n * width, dtype=dtype)
    attr.data.foreach_get("vector" if width == 3 else "value", buf)
    return buf.reshape(n, width) if width > 1 else buf


def _read_curves(cv, index: int, name: str) -> _Spline:
    n_curves = len(cv.curves)
    n_all = len(cv.points)
    offsets = np.empty(n_curves + 1, dtype=np.int32)
    cv.curve_offset_data.foreach_get("value", offsets)
    lo, hi = int(offsets[index]), int(offsets[index + 1])

    def curve_value(attr: str, default, dtype=np.int32):
        arr = _curves_attr(cv, attr, n_curves, dtype=dtype)
        return default if arr is None else arr[index]

    def point_values(attr: str, width: int = 1):
        arr = _curves_attr(cv, attr, n_all, width)
        return None if arr is None else arr[lo:hi].astype(float)

    kind_id = int(curve_value("curve_type", 0))
    if not 0 <= kind_id < len(KINDS):
        raise SplineMotionError(f"curve {index} of '{name}' has an unknown curve_type {kind_id}")
    kind = KINDS[kind_id]
    label = {"CATMULL_ROM": "Catmull-Rom", "POLY": "Poly", "BEZIER": "Bezier", "NURBS": "NURBS"}[kind]
    source = f"{label} curve {index} of '{name}'"
    pts = point_values("position", 3)
    cyclic = bool(curve_value("cyclic", False, dtype=bool))
    res = int(curve_value("resolution", 12))
    tilt = point_values("tilt")
    radius = point_values("radius")
    n = hi - lo
    spl = _Spline(kind, pts, cyclic, res, source, legacy=False,
                  tilt=np.zeros(n) if tilt is None else tilt,
                  radius=np.ones(n) if radius is None else radius)
    if kind == "BEZIER":
        spl.left, spl.right = point_values("handle_left", 3), point_values("handle_right", 3)
        if spl.left is None or spl.right is None:
            raise SplineMotionError(
                f"{source} has no handle positions (the handle_left / handle_right attributes are missing), "
                "so Blender evaluates it to the origin; set its handles (e.g. Set Handle Positions) first"
            )
        tl, tr = _curves_attr(cv, "handle_type_left", n_all, dtype=np.int32), _curves_attr(
            cv, "handle_type_right", n_all, dtype=np.int32
        )
        vl = np.zeros(n, bool) if tl is None else tl[lo:hi] == VECTOR_HANDLE
        vr = np.zeros(n, bool) if tr is None else tr[lo:hi] == VECTOR_HANDLE
        vec = vr & np.roll(vl, -1)
        spl.vector_segments = vec if cyclic else vec[:-1]
    elif kind == "NURBS":
        spl.order = int(curve_value("nurbs_order", 4))
        mode = int(curve_value("knots_mode", 0))
        if mode == 4:
            raise SplineMotionError(
                f"{source} uses CUSTOM knots, which cannot be read from Python; set its knots mode to "
                "Normal, Endpoint, Bezier or Endpoint Bezier (or convert it to a Bezier curve)"
            )
        if not 0 <= mode < 4:
            raise SplineMotionError(f"{source} has an unknown knots mode {mode}")
        endpoint, bezier = mode in (1, 3), mode in (2, 3)
        w = point_values("nurbs_weight")
        spl.weights = np.ones(n) if w is None else w
        msg = nurbs_valid_message(n, spl.order, bezier, endpoint, cyclic)
        if res < 1:
            msg = msg or "the resolution must be at least 1"
        if msg:
            raise SplineMotionError(
                f"{source} is not a valid NURBS ({msg}); Blender shows only its control points. "
                "Add points, lower the order or change the knots mode."
            )
        spl.knots = nurbs_knots(n, spl.order, endpoint, bezier, cyclic)
    return spl


# -------------------------------------------------------------------- building
MAX_COORDINATE = 1e9
"""Largest coordinate accepted on a path (scene units): float32 keys are 64 units apart there."""


def _check(spl: _Spline) -> None:
    n = spl.points.shape[0]
    if n < 2:
        raise SplineMotionError(f"{spl.source} has only {n} point; a path needs at least 2 points")
    arrays = [("point", spl.points), ("left handle of point", spl.left), ("right handle of point", spl.right),
              ("weight of point", spl.weights)]
    for what, arr in arrays:
        if arr is None:
            continue
        big = np.abs(arr).max()  # one pass when all is well (NaN fails both tests)
        if what != "weight of point":
            spl.bound = max(spl.bound, float(big))
        if big <= MAX_COORDINATE or (what == "weight of point" and np.isfinite(big)):
            continue
        bad = ~np.isfinite(arr.reshape(n, -1)).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise SplineMotionError(
                f"{spl.source}: the {what} {i} is not a finite number (NaN or infinity); fix or delete that point"
            )
        far = np.abs(arr.reshape(n, -1)).max(axis=1) > MAX_COORDINATE
        if what != "weight of point" and far.any():
            i = int(np.argmax(far))
            raise SplineMotionError(
                f"{spl.source}: the {what} {i} lies {np.abs(arr.reshape(n, -1)[i]).max():.3g} units out; beyond "
                f"{MAX_COORDINATE:.0e} units Blender's float32 keys cannot hold positions usefully: scale the "
                "scene down"
            )
    if spl.weights is not None and (spl.weights <= 0).any():
        i = int(np.argmax(spl.weights <= 0))
        raise SplineMotionError(
            f"{spl.source}: point {i} has weight {spl.weights[i]:g}; NURBS weights must be positive"
        )


def _scalar(values: np.ndarray | None, spl: _Spline, interpolation: int = 0) -> PiecewiseBezier | None:
    """Tilt or radius over the spline parameter, interpolated as Blender does."""
    if values is None or not np.isfinite(values).all():
        return None
    if spl.kind == "CATMULL_ROM":
        return CatmullRom(values, alpha=0.0, cyclic=spl.cyclic, ends="duplicate")
    if spl.kind == "BEZIER" and spl.legacy and interpolation == 3:  # EASE: 3u^2 - 2u^3 per segment
        return Bezier(values, values, values, cyclic=spl.cyclic)
    return Polyline(values, cyclic=spl.cyclic)


def _nurbs_parts(values: np.ndarray, spl: _Spline) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Breakpoints, Bezier control points (m, p+1, d) and weights (m, p+1) or None of
    ``values`` (n, d) on the spline's knots and weights (exact Bezier extraction).

    Cyclic splines wrap their first order - 1 points. Blender's knot vectors can repeat
    an end knot more than order times (e.g. order 3, endpoint + Bezier); the extra
    control point there has no influence on the evaluated range, so it is dropped with
    one copy of the knot (exact over the range). One extraction serves every channel.
    """
    n = values.shape[0]
    idx = np.arange(n + (spl.order - 1 if spl.cyclic else 0)) % n
    knots, p = spl.knots, spl.order - 1
    lo, hi = 0, idx.size
    while hi - lo > p + 1 and np.count_nonzero(knots[lo : hi + p + 1] == knots[hi + p]) > p + 1:
        hi -= 1
    while hi - lo > p + 1 and np.count_nonzero(knots[lo : hi + p + 1] == knots[lo]) > p + 1:
        lo += 1
    k = check_knots(knots[lo : hi + p + 1], p, hi - lo)
    w = spl.weights[idx[lo:hi]]
    vals = values[idx[lo:hi]]
    if np.all(w == 1.0):
        breaks, ctrl = bezier_extraction(k, p, vals)
        return breaks, ctrl, None
    breaks, hom = bezier_extraction(k, p, np.concatenate([vals * w[:, None], w[:, None]], axis=1))
    weights = hom[..., -1]
    return breaks, hom[..., :-1] / weights[..., None], weights


def _build(spl: _Spline, tilt_interp: int = 0, radius_interp: int = 0):
    """(curve, tilt, radius) in object space for one checked spline; tilt and radius are
    zero-argument functions that build theirs (or None) on first call."""
    _check(spl)
    try:
        if spl.kind == "BEZIER":
            curve = Bezier(spl.points, spl.left, spl.right, cyclic=spl.cyclic)
        elif spl.kind == "POLY":
            curve = Polyline(spl.points, cyclic=spl.cyclic)
        elif spl.kind == "CATMULL_ROM":
            curve = CatmullRom(spl.points, alpha=0.0, cyclic=spl.cyclic, ends="duplicate")
        else:
            return _build_nurbs(spl)
    except ValueError as exc:
        raise SplineMotionError(f"{spl.source}: {exc}") from None
    if spl.kind == "BEZIER":  # the arrays the control points are made of (no copy of them)
        m = spl.points.shape[0] - (0 if spl.cyclic else 1)
        _check_length([spl.points, spl.right[:m], spl.left if spl.cyclic else spl.left[1:]], spl, spl.bound)
    else:
        _check_length([curve._ctrl.reshape(-1, 3)], spl)

    def scalar(values, interpolation):
        def build():
            try:
                return _scalar(values, spl, interpolation)
            except ValueError as exc:
                raise SplineMotionError(f"{spl.source}: {exc}") from None
        return _Once(build)

    return curve, scalar(spl.tilt, tilt_interp), scalar(spl.radius, radius_interp)


def _check_length(parts: list[np.ndarray], spl: _Spline, bound: float = 0.0) -> None:
    """Refuse a path whose control points ``parts`` (arrays (k, 3), together all of them)
    all sit at one place. ``bound``: a number >= every |coordinate| of ``parts`` (0: unknown)."""
    if bound > 0:  # two points further apart than the tolerance at the bound settle it without a pass
        tol, first = 1e-12 * (1.0 + bound), parts[0]
        if max(np.abs(first[-1] - first[0]).max(), np.abs(first[len(first) // 2] - first[0]).max()) > tol:
            return
    # per coordinate column (numpy's axis-0 reduction of an (n, 3) array is ~10x slower);
    # the largest |coordinate| is the larger of |min| and |max|: the same test as before
    lo = np.array([min(a[:, j].min() for a in parts) for j in range(3)])
    hi = np.array([max(a[:, j].max() for a in parts) for j in range(3)])
    if (hi - lo).max() <= 1e-12 * (1.0 + max(np.abs(lo).max(), np.abs(hi).max())):
        raise SplineMotionError(
            f"every point of {spl.source} is at the same place, so the path has zero length; move its points apart"
        )


def _build_nurbs(spl: _Spline):
    """NURBS curve, and functions that build its tilt and radius (one Bezier extraction
    of both, on first call of either)."""
    try:
        # a NURBS is one point over its range only if all its control points are (its basis
        # functions are independent and each is nonzero there): check the n points, not the 4m
        _check_length([spl.points], spl, spl.bound)
        breaks, ctrl, w = _nurbs_parts(spl.points, spl)
        curve = PiecewiseBezier(breaks, ctrl, w, cyclic=spl.cyclic)
    except ValueError as exc:
        raise SplineMotionError(f"{spl.source}: {exc}") from None
    scal = [v if v is not None and np.isfinite(v).all() else None for v in (spl.tilt, spl.radius)]

    def build():
        chans = [v[:, None] for v in scal if v is not None]
        if not chans:
            return None, None
        try:
            breaks, ctrl, w = _nurbs_parts(np.concatenate(chans, axis=1), spl)
            out, j = [], 0
            for v in scal:
                out.append(None if v is None else PiecewiseBezier(breaks, ctrl[..., j : j + 1], w, cyclic=spl.cyclic,
                                                                  scalar=True))
                j += v is not None
            return tuple(out)
        except ValueError as exc:
            raise SplineMotionError(f"{spl.source}: {exc}") from None

    both = _Once(build)
    return curve, (lambda: both()[0]), (lambda: both()[1])


# ------------------------------------------------------------------- read_path
def _describe(ob) -> str:
    return f"'{getattr(ob, 'name', ob)}'"


def _enabled_modifiers(ob) -> list:
    return [m for m in ob.modifiers if m.show_viewport]


def _splines(src, name: str) -> tuple[int, callable]:
    """(count, read(i) -> (_Spline, tilt_interp, radius_interp)) for a Curve or Curves object."""
    data = src.data
    if src.type == "CURVES":
        return len(data.curves), lambda i: (_read_curves(data, i, name), 0, 0)
    splines = data.splines

    def read(i):
        sp = splines[i]
        return (_read_legacy(sp, i, name), _enum_idx(sp, "tilt_interpolation"), _enum_idx(sp, "radius_interpolation"))

    return len(splines), read


def _enum_idx(sp, prop: str) -> int:
    return _enum_value(bpy.types.Spline, prop, getattr(sp, prop))


def read_path(ob, spline_index: int = 0, join: bool = False, depsgraph=None) -> Path:
    """Read one spline of a Curve or Curves object as a world-space ``Path``.

    spline_index : which spline (legacy Curve) or curve (Curves) to read; the first
        by default, as Follow Path does.
    join : join all splines end to end instead (each must start where the previous
        ends; none may be cyclic); the parameter spans follow each other.
    depsgraph : read the evaluated object from it (the default when the object has
        modifiers: the context's evaluated depsgraph).

    Raises ``SplineMotionError`` with a message for the user on anything Blender would
    not evaluate as a path; the scene is never changed.
    """
    kind = getattr(ob, "type", None)
    if kind not in ("CURVE", "CURVES"):
        what = "nothing" if ob is None else f"the {kind.title() if kind else type(ob).__name__} object {_describe(ob)}"
        raise SplineMotionError(f"the path must be a Curve or Curves object, got {what}")
    name = ob.name
    src = ob
    keys = getattr(ob.data, "shape_keys", None)
    if keys is not None and any(k.value != 0 for k in keys.key_blocks[1:] if not k.mute):
        raise SplineMotionError(
            f"the path {_describe(ob)} is deformed by shape keys, whose result Python cannot read; apply or mute "
            "the shape keys first"
        )
    mods = _enabled_modifiers(ob)
    if depsgraph is not None or mods:
        src = ob.evaluated_get(depsgraph or bpy.context.evaluated_depsgraph_get())
    count, read = _splines(src, name)
    what = "curves" if kind == "CURVES" else "splines"
    if count == 0:
        raise SplineMotionError(f"{_describe(ob)} has no {what}; draw or add a spline first")
    if join:
        indices = list(range(count))
    else:
        if not -count <= spline_index < count:
            raise SplineMotionError(
                f"{_describe(ob)} has {count} {what if count > 1 else what[:-1]}; there is no {what[:-1]} "
                f"{spline_index} (the first is 0)"
            )
        indices = [spline_index % count]
    matrix = np.array(src.matrix_world, dtype=float)
    hooks, mesh_only = _path_modifiers(ob, mods, matrix, depsgraph) if kind == "CURVE" else ([], False)
    starts = _vertex_starts(src.data) if hooks else None
    parts = []
    for i in indices:
        spl, ti, ri = read(i)
        if hooks:
            stored = [a.copy() for a in (spl.points, spl.left, spl.right) if a is not None]
            for hook in hooks:
                _apply_hook(spl, hook, starts[i])
            if _recalculated(src.data.splines[i], stored, spl):
                raise SplineMotionError(hook_recalc_message(name))
        _to_world(spl, matrix)
        curve, tilt, radius = _build(spl, ti, ri)
        parts.append((spl, curve, tilt, radius, _Once(lambda spl=spl: _samples(spl))))
    if kind == "CURVE" and mods and not mesh_only and not (hooks and _has_volume(src.data)):
        _check_modifiers(src, ob, mods, indices, parts, read, count, matrix, hooks)
    if len(parts) == 1:
        spl, curve, tilt, radius, samples = parts[0]
        path = Path(curve, tilt, radius, spl.cyclic, spl.source, spl.kind, samples)
    else:
        path = _join(parts, name, what)
    return path


def _to_world(spl: _Spline, matrix: np.ndarray) -> None:
    """Apply the world matrix to the points and handles (exact: Bezier and NURBS are affine
    invariant, rational ones too)."""
    lin_t, off = np.ascontiguousarray(matrix[:3, :3].T), matrix[:3, 3]

    def world(x: np.ndarray) -> np.ndarray:
        out = np.dot(x, lin_t)  # the same product (same bits) as x @ lin.T, without the strided operand
        out += off
        return out

    spl.points = world(spl.points)
    if spl.left is not None:
        spl.left = world(spl.left)
        spl.right = world(spl.right)


def _join(parts, name: str, what: str) -> Path:
    cyc = [p[0].source for p in parts if p[0].cyclic]
    if cyc:
        raise SplineMotionError(f"cannot join the {what} of '{name}' end to end: {cyc[0]} is cyclic")
    curves = [p[1] for p in parts]
    try:
        curve = PiecewiseBezier.concatenate(curves, tol=1e-5)
    except ValueError as exc:
        raise SplineMotionError(
            f"cannot join the {what} of '{name}' end to end ({exc}); move their ends together or read one "
            "spline at a time"
        ) from None
    scal = {}
    for key, k in (("tilt", 2), ("radius", 3)):
        chans = [p[k]() if callable(p[k]) else p[k] for p in parts]
        scal[key] = None if any(c is None for c in chans) else _join_scalar(chans, curves)
    samples, shift = [], 0.0
    for (_, c, *_rest, s) in parts:
        s = s()
        a, b = c.domain
        samples.append(s - a + shift if not samples else (s - a + shift)[1:])
        shift += b - a
    return Path(curve, scal["tilt"], scal["radius"], False, f"{len(parts)} {what} of '{name}' joined", "JOINED",
                np.concatenate(samples))


def _join_scalar(chans, curves) -> PiecewiseBezier:
    """Scalar channels laid end to end over the joined parameter (jumps allowed)."""
    p = max(c.degree for c in chans)
    breaks, ctrl, weights, shift = [], [], [], 0.0
    rational = any(c.is_rational for c in chans)
    for c, geo in zip(chans, curves):
        up = c.elevated(p)
        b = up.breakpoints
        breaks.append((b - b[0] + shift) if not breaks else (b - b[0] + shift)[1:])
        ctrl.append(up.control_points)
        weights.append(up.weights if up.is_rational else np.ones(up.control_points.shape[:2]))
        shift += geo.domain[1] - geo.domain[0]
    return PiecewiseBezier(np.concatenate(breaks), np.concatenate(ctrl), np.concatenate(weights) if rational else None,
                           scalar=True)


# Modifiers that move a legacy Curve's control points (and so the path Follow Path
# follows) rather than its mesh: Blender's ``curve_get_tessellate_point``.
_ON_SPLINE = {"HOOK", "SOFT_BODY", "MESH_DEFORM"}
_DEFORM_ONLY = {"ARMATURE", "CAST", "CURVE", "DISPLACE", "HOOK", "LAPLACIANDEFORM", "LATTICE", "MESH_DEFORM",
                "SHRINKWRAP", "SIMPLE_DEFORM", "SMOOTH", "CORRECTIVE_SMOOTH", "LAPLACIANSMOOTH", "SURFACE_DEFORM",
                "WARP", "WAVE", "SOFT_BODY"}


@dataclass
class _Hook:
    matrix: np.ndarray  # (4, 4) object space -> object space
    strength: float
    indices: np.ndarray  # (k,) vertex indices (Bezier points count 3: left handle, point, right handle)


def _path_modifiers(ob, mods, matrix: np.ndarray, depsgraph) -> tuple[list[_Hook], bool]:
    """(hooks that move the control points, True when the other modifiers only build or
    change the mesh made from the path). Refuses, naming it, a modifier whose effect on
    the path cannot be read exactly."""
    if not mods:  # nothing to look at (and no depsgraph to ask for)
        return [], False
    pre_end = 0
    for k, m in enumerate(mods):
        if m.type not in _DEFORM_ONLY:
            break
        if m.type in _ON_SPLINE or getattr(m, "use_apply_on_spline", False):
            pre_end = k + 1
    hooks = []
    dg = depsgraph or bpy.context.evaluated_depsgraph_get()
    for m in mods[:pre_end]:
        falloff = m.type == "HOOK" and m.falloff_type != "NONE" and m.falloff_radius > 0  # Blender: radius 0 = none
        if m.type != "HOOK" or falloff or m.vertex_group or m.object is None:
            why = ("only a Hook without falloff (or radius 0) and no vertex group can be read exactly"
                   if m.type == "HOOK"
                   else "its effect on the control points cannot be read from Python")
            raise SplineMotionError(
                f"the modifier '{m.name}' ({m.type.replace('_', ' ').title()}) on '{ob.name}' moves the path's "
                f"control points and {why}: apply it, or disable it in the viewport"
            )
        target = m.object.evaluated_get(dg)
        world = np.array(target.matrix_world, dtype=float)
        if m.subtarget and target.pose is not None and m.subtarget in target.pose.bones:
            world = world @ np.array(target.pose.bones[m.subtarget].matrix, dtype=float)
        hooks.append(_Hook(np.linalg.inv(matrix) @ world @ np.array(m.matrix_inverse, dtype=float),
                           float(m.strength), np.array(m.vertex_indices, dtype=int)))
    rest = mods[pre_end:]
    deforming = [m for m in rest if m.type in _DEFORM_ONLY]
    built = next((m for m in rest if m.type not in _DEFORM_ONLY), None)
    if deforming and (built is None or rest.index(deforming[0]) < rest.index(built)):
        m = deforming[0]
        raise SplineMotionError(
            f"the modifier '{m.name}' ({m.type.replace('_', ' ').title()}) on '{ob.name}' bends the curve you see "
            "but not the path that Follow Path and this bake follow: apply it, or disable it in the viewport"
        )
    mesh_only = built is not None and not deforming
    return hooks, mesh_only


def _vertex_starts(data) -> list[int]:
    """First vertex index of each spline as Blender's deform modifiers count them."""
    sizes = [3 * len(sp.bezier_points) if sp.type == "BEZIER" else len(sp.points) for sp in data.splines]
    return [int(v) for v in np.concatenate([[0], np.cumsum(sizes)])[:-1]]


def _apply_hook(spl: _Spline, hook: _Hook, start: int) -> None:
    """Move the spline's points (and handles) as the Hook does: p + s (M p - p)."""
    lin, off = hook.matrix[:3, :3], hook.matrix[:3, 3]
    if spl.left is not None:
        arrays = [spl.left, spl.points, spl.right]
        width = 3
    else:
        arrays, width = [spl.points], 1
    n = len(spl.points)
    for j, arr in enumerate(arrays):
        local = hook.indices - start - j
        rows = local[(local >= 0) & (local < width * n) & (local % width == 0)] // width
        arr[rows] += hook.strength * (arr[rows] @ lin.T + off - arr[rows])


def hook_recalc_message(name: str) -> str:
    """The refusal of a path whose hooked points make Blender recalculate its handles."""
    return (
        f"a Hook moves points of the path '{name}', and Blender then recalculates its Automatic, Vector and "
        "Aligned handles from the moved points: such a path can be read only from Blender 4.3 on, one spline at a "
        "time, with Hooks as its only modifiers. Set the path's handles to Free (Edit Mode: select all, V > Free; "
        "they then stay where they are and move only with the Hook), or apply the Hook modifiers, and bake again"
    )


def _recalculated(sp, stored: list[np.ndarray], spl: _Spline) -> bool:
    """True when Blender recalculates, after the hooks moved ``spl`` (object space; the
    arrays ``stored`` before), a handle of the Bezier spline ``sp`` to other than where
    the hooks put it: an Automatic or Vector handle of a point that moved or whose
    neighbour did, or an Aligned handle (its other one not Free) no longer opposite its
    other one (Blender's ``calchandleNurb_intern``: a point moved with both its handles by
    the Hook's affine map keeps them aligned)."""
    if sp.type != "BEZIER":
        return False
    bp = sp.bezier_points
    n = len(bp)
    enum = {k: _enum_value(bpy.types.BezierSplinePoint, "handle_left_type", k) for k in ("FREE", "VECTOR", "AUTO",
                                                                                            "ALIGNED")}
    hl = _get(bp, "handle_left_type", n, dtype=np.uint8)
    hr = _get(bp, "handle_right_type", n, dtype=np.uint8)
    size = max(float(np.ptp(np.concatenate(stored), axis=0).max()), 1.0)
    tol = 1e-6 * size
    moved = np.abs(spl.points - stored[0]).max(axis=1) > tol
    near = moved.copy()
    if n > 1:
        near[1:] |= moved[:-1]
        near[:-1] |= moved[1:]
        if spl.cyclic:
            near[0] |= moved[-1]
            near[-1] |= moved[0]
    auto = np.isin(hl, (enum["AUTO"], enum["VECTOR"])) | np.isin(hr, (enum["AUTO"], enum["VECTOR"]))
    if np.any(auto & near):
        return True
    aligned = ((hl == enum["ALIGNED"]) | (hr == enum["ALIGNED"])) & (hl != enum["FREE"]) & (hr != enum["FREE"])
    if not aligned.any():
        return False
    d1, d2 = spl.left[aligned] - spl.points[aligned], spl.right[aligned] - spl.points[aligned]
    n1, n2 = np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1)
    cross = np.linalg.norm(np.cross(d1, d2), axis=1)
    off = (cross > 1e-5 * n1 * n2) | (np.sum(d1 * d2, axis=1) > 0)
    return bool(np.any(off & (n1 > tol) & (n2 > tol)))


def vector_segment_gap(spl: _Spline, curve, samples: np.ndarray, verts: np.ndarray) -> float:
    """Largest distance from ``curve`` inside its Vector-Vector segments to the straight
    line Blender draws there (Blender evaluates such a segment as one point, its start:
    the drawn path, and Follow Path, run straight to the next point).

    spl : the spline as read (its ``vector_segments`` mask (m,) of such segments).
    samples : its Blender parameters (k,); verts : Blender's evaluated points (k, 3),
    in the same space as ``curve``. 0.0 when there is no such segment.
    """
    vec = getattr(spl, "vector_segments", None)
    if vec is None or not np.any(vec) or len(samples) < 2:
        return 0.0
    seg = np.flatnonzero(vec).astype(float)
    j = np.searchsorted(samples, seg)
    a, b = verts[j], verts[(j + 1) % len(samples)]
    u = np.linspace(0.0, 1.0, 17)[1:-1]  # 15 inside points per segment
    ours = curve((seg[:, None] + u[None, :]).ravel()).reshape(len(seg), len(u), -1)
    ab = (b - a)[:, None, :]
    w = np.clip(np.sum((ours - a[:, None, :]) * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-300), 0, 1)
    return float(np.linalg.norm(ours - (a[:, None, :] + w[..., None] * ab), axis=-1).max())


def _has_volume(data) -> bool:
    return bool(data.bevel_depth or data.extrude or data.bevel_object is not None)


def _check_modifiers(src, ob, mods, indices, parts, read, count, matrix, hooks=()) -> None:
    """A legacy Curve's modified splines are not exposed to Python: make sure the
    splines as read (hooks applied) are what Blender tessellates (compare with the
    evaluated mesh)."""
    counts = []
    starts = _vertex_starts(src.data) if hooks else None
    for i in range(count):
        if i in indices:
            spl = parts[indices.index(i)][0]
        else:
            spl = read(i)[0]
            for hook in hooks:
                _apply_hook(spl, hook, starts[i])
        counts.append(_samples(spl).size)
    ok = True
    try:
        mesh = src.to_mesh()
        try:
            verts = _get(mesh.vertices, "co", len(mesh.vertices), 3).astype(float) @ matrix[:3, :3].T + matrix[:3, 3]
        finally:
            src.to_mesh_clear()
        if verts.shape[0] != sum(counts):
            ok = False
        else:
            starts = np.concatenate([[0], np.cumsum(counts)])
            for i, (_spl, curve, *_rest, s) in zip(indices, parts):
                s = s()
                ours = curve(s)
                size = max(float(np.ptp(ours, axis=0).max()), 1e-9)
                mine = verts[starts[i] : starts[i + 1]]
                if max(float(np.abs(ours - mine).max()), vector_segment_gap(_spl, curve, s, mine)) > 1e-4 * size:
                    ok = False
    except RuntimeError:
        ok = False
    if not ok:
        names = ", ".join(m.name for m in mods)
        raise SplineMotionError(
            f"'{ob.name}' has modifiers ({names}) that change its shape, and the modified splines of a legacy "
            "Curve cannot be read from Python: apply the modifiers (or disable them) first"
        )
