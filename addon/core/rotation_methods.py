"""Build a rotation curve through keys by method name (for operators and scripts)."""

from __future__ import annotations

import numpy as np

from .cumulative import CumulativeCatmullRom, CumulativeNURBS, averaged_knots
from .interpolating_rotation import InterpolatingBSpline
from .quaternion import as_quaternions, make_continuous
from .rotation_curves import (
    ConstantAngularSpeed,
    RotationCurve,
    Slerp,
    SphericalCatmullRom,
    Squad,
    _catmull_rom_tables,
    _catmull_rom_values,
    check_keys,
)

__all__ = ["ROTATION_METHODS", "rotation_curve", "rotation_values_stack"]


def _bspline(times, quaternions, degree: int = 3) -> CumulativeNURBS:
    """Approximating cumulative B-spline: the keys are control rotations, control i near
    times[i] (averaged clamped knots); passes through the first and last key only."""
    t, q = check_keys(times, quaternions, 2)
    p = min(int(degree), t.size - 1)
    return CumulativeNURBS(q, p, averaged_knots(t, p))


ROTATION_METHODS = {
    "slerp": Slerp,  # C0, constant speed per segment
    "squad": Squad,  # C1 (Shoemake), non-uniform times
    "catmull_rom": SphericalCatmullRom,  # C1, de Casteljau on the sphere
    "cumulative_catmull_rom": CumulativeCatmullRom,  # C1, Kim-Kim-Shin with the Catmull-Rom basis
    "c2": InterpolatingBSpline,  # C2 through the keys, natural ends
    "bspline": _bspline,  # C2 approximating (smooths noisy keys), ends at the first and last key
}


def rotation_curve(method: str, times, quaternions, constant_angular_speed: bool = False,
                   **options) -> RotationCurve:
    """Rotation curve of ``method`` (a key of ``ROTATION_METHODS``) through keys at times.

    times (n,) strictly increasing, quaternions (n, 4) (w, x, y, z), any signs. With
    ``constant_angular_speed`` the curve is re-timed to turn at one rate over the same
    times. ``options`` go to the constructor (``degree`` for "bspline").

    >>> import numpy as np
    >>> from addon.core.quaternion import from_axis_angle
    >>> keys = from_axis_angle([0.0, 0.0, 1.0], np.array([0.0, 0.5, 2.0]))
    >>> curve = rotation_curve("squad", [0.0, 1.0, 3.0], keys, constant_angular_speed=True)
    >>> np.linalg.norm(curve.angular_velocity(np.linspace(0.0, 3.0, 4)), axis=-1).round(9).tolist()
    [0.666666667, 0.666666667, 0.666666667, 0.666666667]
    """
    if method not in ROTATION_METHODS:
        raise ValueError(f"method must be one of {tuple(ROTATION_METHODS)}, got {method!r}")
    curve = ROTATION_METHODS[method](np.asarray(times, dtype=float), quaternions, **options)
    return ConstantAngularSpeed(curve) if constant_angular_speed else curve


def rotation_values_stack(method: str, times, quaternions, t) -> np.ndarray:
    """Values (b, len(t), 4) of the curves of ``method`` through b key sets that share their
    times: quaternions (b, n, 4), times (n,) strictly increasing, t (k,) in the domain.

    The same numbers as ``rotation_curve(method, times, quaternions[i])(t)`` for each i
    (what the operators need for a whole rig keyed on the same frames); "catmull_rom" builds
    and evaluates all the curves in one array pass, the other methods curve by curve.
    """
    if method not in ROTATION_METHODS:
        raise ValueError(f"method must be one of {tuple(ROTATION_METHODS)}, got {method!r}")
    q = np.asarray(quaternions, dtype=float)
    if q.ndim != 3:
        raise ValueError(f"quaternions: expected a stack of key sets of shape (b, n, 4), got shape {q.shape}")
    if method != "catmull_rom" or q.shape[0] < 2:
        return np.stack([rotation_curve(method, times, keys)(t) for keys in q]) if q.shape[0] else np.zeros(
            (0, np.size(t), 4))
    ref = SphericalCatmullRom(times, q[0])  # validates the times and the first key set; its lookup serves all
    keys = make_continuous(as_quaternions(q, "quaternions"), axis=1)
    if keys.shape[1] != ref.times.size:
        raise ValueError(f"times: expected one time per quaternion ({keys.shape[1]}), got {ref.times.size}")
    _, _, fast = _catmull_rom_tables(ref.times, keys)
    seg, tt = ref._locate(np.asarray(t, dtype=float).reshape(-1))
    u = (tt - ref._breaks[seg]) / np.diff(ref._breaks)[seg]
    return np.swapaxes(_catmull_rom_values(fast, seg, u), -1, -2)
