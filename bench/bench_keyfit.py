"""Sparse Bezier keys: fitting 10,000 frames of location and rotation, and key counts
at the default tolerances (0.1 mm at metre scale, 0.01 degree).

Baselines (same run): evaluating the exact motion at the check grid (8 samples per
frame) and its slopes at every frame, which any fit has to do at least once: the floor
of a fit. The operator rows compare ``bake_along_curve`` with Sparse keys against the
same bake with a key every frame (both with Follow Path orientation).

The machine is noisy: each fit and its baseline are timed side by side in ROUNDS rounds
in this one process; a row's time is its best round, and ``best_round_ratio`` the best
ratio of one round (the fit over its baseline, timed back to back).
"""

from __future__ import annotations

import numpy as np

from addon.core import NURBS, uniform_knots
from addon.core.arclength import ArcLengthCurve
from addon.core.euler import to_euler_sequence
from addon.core.keyfit import (
    DEFAULT_LOCATION_TOL,
    DEFAULT_ROTATION_TOL,
    check_grid,
    euler_angle_error,
    euler_rates,
    fit_keys,
    quaternion_angle_error,
)
from addon.core.quaternion import conjugate, from_axis_angle, multiply
from addon.core.rotation_methods import rotation_curve
from addon.core.speed_profiles import ConstantSpeed, EaseInOut

from .timing import Row, best_time

FPS = 24.0
ROUNDS = 5  # rounds of (baseline, fit) timed back to back


def path_motion(curve, f0: float, f1: float, ease: float = 0.0):
    """(value, slope, joint frames) of travel along ``curve`` by arc length over [f0, f1]."""
    alc = ArcLengthCurve(curve)
    span = f1 - f0
    profile = (EaseInOut(alc.length, span, ease_in=ease, start=f0) if ease > 0
               else ConstantSpeed(duration=span, length=alc.length, start=f0))

    def value(t):
        return alc(profile.distance(t))

    def slope(t):
        return alc.derivative(profile.distance(t), 1) * profile.speed(t)[:, None]

    s_joint = alc.breakpoints[1:-1]
    t = np.linspace(f0, f1, int(20 * span) + 1)
    tj = np.interp(s_joint, profile.distance(t), t)
    for _ in range(4):
        tj = tj - (profile.distance(tj) - s_joint) / profile.speed(tj)
    return value, slope, tj


def _random_quats(n: int, seed: int, step=(0.6, 1.2)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return from_axis_angle(rng.normal(size=(n, 3)), np.cumsum(rng.uniform(*step, n)))


def _counts(fk, f0: float, f1: float) -> dict:
    seconds = (f1 - f0) / FPS
    every = int(np.floor(f1) - np.ceil(f0)) + 1
    return {"keys": len(fk), "keys_per_s": len(fk) / seconds, "every_frame_per_s": every / seconds,
            "x_fewer": every / len(fk), "max_error": fk.max_error, "within": fk.within_tolerance}


def _rotation_fns(curve):
    def value(t):
        return curve(t)

    def slope(t):
        return curve.derivatives(t, 1)[1]

    return value, slope


def _euler_fns(curve, order: str):
    cache = {}

    def value(t):
        cache["t"], cache["e"] = t, to_euler_sequence(curve(t), order)
        return cache["e"]

    def slope(t):
        q, dq = curve.derivatives(t, 1)
        omega = 2.0 * multiply(dq, conjugate(q))[:, 1:]
        return euler_rates(cache["e"][np.searchsorted(cache["t"], t)], omega, order)

    return value, slope


def _paired(fit, base, rounds: int = ROUNDS) -> tuple[float, float, float]:
    """Best times of ``fit`` and ``base`` over rounds that time both back to back, and
    the best ratio fit / base of one round."""
    t_fit, t_base, ratio = float("inf"), float("inf"), float("inf")
    for _ in range(rounds):
        b = best_time(base, 1)
        f = best_time(fit, 1)
        t_fit, t_base, ratio = min(t_fit, f), min(t_base, b), min(ratio, f / b)
    return t_fit, t_base, ratio


def _fit_rows(sec: str, base_name: str, fit_name: str, fit, base, extra: dict) -> list[Row]:
    t_fit, t_base, ratio = _paired(fit, base)
    return [Row(sec, base_name, t_base, extra={"floor": "the exact motion on the check grid"}),
            Row(sec, fit_name, t_fit, base_name, extra={**extra, "best_round_ratio": ratio})]


def _ten_thousand() -> list[Row]:
    f0, f1 = 0.0, 10_000.0
    grid = check_grid(f0, f1, 8)
    frames = np.arange(f0, f1 + 1)
    sec = "keyfit 10k frames"
    rows = []

    # location: a smooth NURBS through 40 points (about 1 unit per 25 frames), ease in/out
    rng = np.random.default_rng(11)
    pts = np.cumsum(rng.normal(scale=[10.0, 10.0, 2.0], size=(40, 3)), axis=0)
    value, slope, _ = path_motion(NURBS(pts, 3, uniform_knots(40, 3, clamped=True)), f0, f1, ease=240.0)
    fk = fit_keys(f0, f1, value, slope, DEFAULT_LOCATION_TOL)
    rows += _fit_rows(sec, "location: exact motion at the check grid (baseline)",
                      "location: fit_keys (c=3, 1e-4 units)",
                      lambda: fit_keys(f0, f1, value, slope, DEFAULT_LOCATION_TOL),
                      lambda: (value(grid), slope(frames)), _counts(fk, f0, f1))

    # rotation: spherical Catmull-Rom through 41 keys (35 to 70 degrees apart), 250 frames apart
    curve = rotation_curve("catmull_rom", np.linspace(f0, f1, 41), _random_quats(41, 4))
    rv, rs = _rotation_fns(curve)
    fq = fit_keys(f0, f1, rv, rs, DEFAULT_ROTATION_TOL, error_fn=quaternion_angle_error)
    rows += _fit_rows(sec, "rotation: exact motion at the check grid (baseline)",
                      "rotation: fit_keys quaternion (c=4, 0.01 deg)",
                      lambda: fit_keys(f0, f1, rv, rs, DEFAULT_ROTATION_TOL, error_fn=quaternion_angle_error),
                      lambda: (rv(grid), rs(frames)),
                      {**_counts(fq, f0, f1), "max_error_deg": np.degrees(fq.max_error)})
    ev, es = _euler_fns(curve, "XYZ")
    err = euler_angle_error("XYZ")
    fe = fit_keys(f0, f1, ev, es, DEFAULT_ROTATION_TOL, error_fn=err)
    rows += _fit_rows(sec, "rotation: exact Euler XYZ at the check grid (baseline)",
                      "rotation: fit_keys Euler XYZ (c=3, 0.01 deg)",
                      lambda: fit_keys(f0, f1, ev, es, DEFAULT_ROTATION_TOL, error_fn=err),
                      lambda: (ev(grid), es(frames)),
                      {**_counts(fe, f0, f1), "max_error_deg": np.degrees(fe.max_error)})
    return rows


def _demo_rows() -> list[Row]:
    """The demo scene (demo/scene.py, built with bpy; paths read by read_path)."""
    try:
        import bpy  # noqa: F401

        from addon.blender.read_curves import read_path
        from demo import scene as demo
    except ImportError:
        return []
    sc = demo.build()
    f0, f1 = float(sc.frame_start), float(sc.frame_end)
    sec = "keyfit key counts (default tol)"
    rows = []
    cases = [
        ("demo Car on Road (Bezier, constant speed)", sc.objects["Road"], True),
        ("demo Camera on Camera Path (NURBS, constant speed)", sc.objects["Camera Path"], False),
    ]
    for name, ob, joints in cases:
        value, slope, tj = path_motion(read_path(ob).curve, f0, f1)
        brk = tj if joints else None  # a Bezier path's curvature jumps at its joints
        fk = fit_keys(f0, f1, value, slope, DEFAULT_LOCATION_TOL, breaks=brk)
        sec_t = best_time(lambda v=value, s=slope, b=brk: fit_keys(f0, f1, v, s, DEFAULT_LOCATION_TOL, breaks=b), 3)
        rows.append(Row(sec, f"{name}, {int(f1 - f0)} frames", sec_t, extra=_counts(fk, f0, f1)))
    # the demo Prop: quaternion keys smoothed by the default method (Catmull-Rom on the sphere)
    axis = np.array([0.3, 0.4, 1.0])
    key_frames = np.linspace(f0, f1, 6).round()
    quats = from_axis_angle(np.broadcast_to(axis, (6, 3)), np.radians(100.0) * np.arange(6))
    quats[2] *= -1
    curve = rotation_curve("catmull_rom", key_frames, quats)
    rv, rs = _rotation_fns(curve)
    fq = fit_keys(f0, f1, rv, rs, DEFAULT_ROTATION_TOL, error_fn=quaternion_angle_error)
    rows.append(Row(sec, "demo Prop rotation (catmull_rom, quaternion)",
                    best_time(lambda: fit_keys(f0, f1, rv, rs, DEFAULT_ROTATION_TOL,
                                               error_fn=quaternion_angle_error), 3),
                    extra={**_counts(fq, f0, f1), "max_error_deg": np.degrees(fq.max_error)}))
    # a smooth 1,000-frame path: the demo's NURBS camera path with ease in/out
    g0, g1 = 1.0, 1001.0
    value, slope, _ = path_motion(read_path(sc.objects["Camera Path"]).curve, g0, g1, ease=100.0)
    fk = fit_keys(g0, g1, value, slope, DEFAULT_LOCATION_TOL)
    rows.append(Row(sec, "1000-frame smooth path (Camera Path, ease in/out)",
                    best_time(lambda: fit_keys(g0, g1, value, slope, DEFAULT_LOCATION_TOL), 3),
                    extra=_counts(fk, g0, g1)))
    return rows


def _operator_rows() -> list[Row]:
    """``bake_along_curve`` over 10,000 frames with Follow Path orientation: Sparse keys
    against a key every frame (the bench_bake road, an Empty)."""
    try:
        import bpy
    except ImportError:
        return []
    import addon
    from addon.blender import cli, ops_bake, properties

    from .bench_bake import FRAMES, _scene

    addon.register()
    try:
        scene, road = _scene(bpy)
        mover = bpy.data.objects.new("Mover", None)
        scene.collection.objects.link(mover)
        every = cli.defaults(properties.bake_props())
        every.orientation = "FOLLOW"
        sparse = cli.defaults(properties.bake_props())
        sparse.orientation, sparse.key_mode = "FOLLOW", "SPARSE"
        ctx = bpy.context

        def bake(opts):
            return lambda: ops_bake.run_bake(ctx, scene, [mover], road, opts)

        t_sparse, t_every, ratio = _paired(bake(sparse), bake(every), rounds=3)
        plan = ops_bake.plan_bake(ctx, scene, [mover], road, sparse)
        keys = {k.data_path: k.frames.size for k in plan.keys[mover]}
    finally:
        addon.unregister()
    sec = "keyfit operator 10k frames"
    base = "bake_along_curve Follow Path, every frame (baseline)"
    return [Row(sec, base, t_every, extra={"frames": FRAMES + 1, "floor": "the every-frame bake"}),
            Row(sec, "bake_along_curve Follow Path, Sparse", t_sparse, base,
                extra={"location_keys": keys.get("location"), "rotation_keys": keys.get("rotation_euler"),
                       "best_round_ratio": ratio})]


def run() -> list[Row]:
    return _ten_thousand() + _operator_rows() + _demo_rows()
