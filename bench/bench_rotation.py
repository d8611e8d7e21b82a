"""Rotation curves over 100 keys at 100,000 times: squad against numpy-quaternion's
C-compiled squad, the cumulative B-spline, the interpolating C2 curve and scipy's
RotationSpline, all in one section (times include building the curve from the keys,
as numpy-quaternion's ``squad`` call does); plus angular velocity/acceleration and frames,
and a bone's 2,000 frames with and without constant angular speed."""

from __future__ import annotations

import numpy as np

from addon.core import CatmullRom
from addon.core import quaternion as Q
from addon.core.cumulative import CumulativeBSpline
from addon.core.frames import path_orientation
from addon.core.interpolating_rotation import InterpolatingBSpline
from addon.core.rotation_curves import ConstantAngularSpeed, Squad

from .timing import Row, best_of, best_time

BASE = "numpy-quaternion squad (C)"


def _keys():
    rng = np.random.default_rng(11)
    t = np.cumsum(rng.uniform(0.5, 1.5, 100))
    q = Q.cumulative_product(Q.from_rotation_vector(rng.normal(size=(100, 3)) * 0.4))
    return t, Q.make_continuous(q)


def _jump(acc, k: np.ndarray, delta: float = 1e-6) -> float:
    return float(np.linalg.norm(acc(k + delta) - acc(k - delta), axis=-1).max())


def run() -> list[Row]:
    import quaternion as npq
    from scipy.spatial.transform import Rotation, RotationSpline

    t, q = _keys()
    tt = np.linspace(t[0], t[-1], 100_000)
    k = t[1:-1]
    sec = "rotation 100 keys x 1e5 t"
    r_in = npq.as_quat_array(q)
    ref = npq.as_float_array(npq.squad(r_in, t, tt))
    squad = Squad(t, q)
    bspline = CumulativeBSpline(q, 3, domain=(t[0], t[-1]))
    c2 = InterpolatingBSpline(t, q)
    rot = Rotation.from_quat(q[:, [1, 2, 3, 0]])
    sp = RotationSpline(t, rot)
    rows = [
        Row(sec, BASE, best_time(lambda: npq.squad(r_in, t, tt), 5)),
        Row(sec, "Squad build + eval", best_time(lambda: Squad(t, q)(tt), 5), BASE,
            extra={"max_angle_vs_npq": float(Q.angle_between(squad(tt), ref).max()),
                   "acc_jump": _jump(squad.angular_acceleration, k), "goal": "<= 1x"}),
        Row(sec, "Squad eval (built once)", best_time(lambda: squad(tt), 5), BASE),
        Row(sec, "CumulativeBSpline cubic eval", best_time(lambda: bspline(tt), 5), BASE,
            extra={"acc_jump": _jump(bspline.angular_acceleration, bspline.breakpoints[1:-1])}),
        Row(sec, "InterpolatingBSpline (C2) build", best_time(lambda: InterpolatingBSpline(t, q), 3), BASE,
            extra={"key_error": c2.key_error()}),
        Row(sec, "InterpolatingBSpline (C2) eval", best_time(lambda: c2(tt), 5), BASE,
            extra={"acc_jump": _jump(c2.angular_acceleration, k)}),
        Row(sec, "scipy RotationSpline build + eval", best_time(lambda: RotationSpline(t, rot)(tt), 5), BASE,
            extra={"acc_jump": _jump(lambda x: sp(x, 2), k),
                   "max_angle_vs_C2": float(Q.angle_between(c2(tt), sp(tt).as_quat()[:, [3, 0, 1, 2]]).max())}),
        Row(sec, "scipy RotationSpline eval", best_time(lambda: sp(tt), 5), BASE),
    ]
    sec2 = "rotation derivatives 1e5 t"
    rows += [
        Row(sec2, "scipy RotationSpline angular acceleration", best_time(lambda: sp(tt, 2), 3)),
        Row(sec2, "Squad angular acceleration (exact)", best_time(lambda: squad.angular_acceleration(tt), 3),
            "scipy RotationSpline angular acceleration"),
        Row(sec2, "C2 angular acceleration (exact)", best_time(lambda: c2.angular_acceleration(tt), 3),
            "scipy RotationSpline angular acceleration"),
        Row(sec2, "ConstantAngularSpeed(Squad) build", best_time(lambda: ConstantAngularSpeed(squad), 3)),
    ]
    retimed = ConstantAngularSpeed(squad)
    rows.append(Row(sec2, "ConstantAngularSpeed(Squad) eval", best_time(lambda: retimed(tt), 3),
                    "ConstantAngularSpeed(Squad) build", extra={"total_angle": retimed.total_angle_turned}))
    rows += _bone_rows()
    rng = np.random.default_rng(12)
    path = CatmullRom(np.cumsum(rng.normal(size=(50, 3)), axis=0))
    pt = np.linspace(*path.domain, 100_000)
    sec3 = "frames 49 segments x 1e5 t"
    rows += [
        Row(sec3, "path_orientation build (RMF grid)", best_time(lambda: path_orientation(path), 3)),
        Row(sec3, "path_orientation eval (tilt + bank)",
            best_time(lambda: path_orientation(path, tilt=0.2, bank=1.0, speed=10.0)(pt), 3),
            "path_orientation build (RMF grid)"),
    ]
    return rows


def _bone_keys() -> tuple[np.ndarray, np.ndarray]:
    """A bone keyed every 10 frames over 2,000 frames: small random turns, one long turn
    (about 150 degrees into one key) and keys stored with flipped signs."""
    rng = np.random.default_rng(13)
    t = np.arange(201) * 10.0 + 1.0
    rv = rng.normal(size=(201, 3)) * 0.25
    rv[67] = [0.0, 0.0, 2.6]
    q = Q.cumulative_product(Q.from_rotation_vector(rv))
    q[5::7] *= -1.0
    return t, q


def _bone_rows() -> list[Row]:
    """Smooth Rotation of one bone over 2,000 frames (keys to the values at every frame),
    each method with constant angular speed against the same curve without it: one run,
    rounds interleaved, best of each."""
    from addon.core.rotation_methods import rotation_curve

    t, q = _bone_keys()
    frames = np.arange(t[0], t[-1] + 0.5)
    sec = "bone 201 keys, 2000 frames"
    rows = []
    for method in ("catmull_rom", "c2"):
        plain = f"{method} curve + values"
        timed = best_of({plain: lambda m=method: rotation_curve(m, t, q)(frames),
                         "cas": lambda m=method: rotation_curve(m, t, q, constant_angular_speed=True)(frames)},
                        runs=3)
        cas = rotation_curve(method, t, q, constant_angular_speed=True)
        rows += [Row(sec, plain, timed[plain], runs=3),
                 Row(sec, f"{method} constant angular speed", timed["cas"], plain, runs=3,
                     extra={"panels": cas.table.n_panels, "inverse_nodes": int(cas._inverse[0].size)})]
    return rows
