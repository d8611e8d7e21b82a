"""The one sparse-key fit of the blender layer (``core.keyfit.fit_keys`` on whole frames,
never more keys than frames, and notes for the report)."""

from __future__ import annotations

import math

import numpy as np

from .errors import SplineMotionError


def fit_sparse(f0: float, f1: float, values, slopes, tol: float, error_fn=None, candidates=None, what: str = "keys",
               required=None, left_slopes=None, degrees: bool = False):
    """Sparse keys within ``tol`` (``core.keyfit.fit_keys``) on whole frames (and
    ``candidates``): never more keys than frames plus ``required``. ``required``: frames
    that are always keys (original key frames, hold ends, on or off whole frames), with
    the incoming slope ``left_slopes(times)`` on their left handle (default ``slopes``).
    Where the motion turns too fast for the frames (a sharp corner), there is a key on
    every frame and the fit says its largest error between frames. ``degrees``: ``tol``
    and the errors are angles in radians, shown in degrees. Returns (FittedKeys, notes
    for the report)."""
    from ..core.keyfit import Float32FloorError, fit_keys

    breaks = None
    if required is not None:
        req = np.unique(np.asarray(required, dtype=float))
        breaks = req[(req > f0) & (req < f1)]
    scale, unit = (180.0 / math.pi, " deg") if degrees else (1.0, "")
    try:
        fit = fit_keys(f0, f1, values, slopes, tol, error_fn=error_fn, candidates=candidates, breaks=breaks,
                       left_slope_fn=left_slopes)
    except Float32FloorError as err:
        raise SplineMotionError(
            f"{what}: the tolerance {tol * scale:.3g}{unit} is finer than float32 keys can hold where the values are "
            f"{err.size:.3g} in size (frame {err.frame:g}: {err.floor * scale:.3g}{unit}); raise the tolerance to at "
            f"least {2.0 * err.floor * scale:.2g}{unit}, or bake every N frames") from None
    notes = []
    if not fit.within_tolerance:
        worst = fit.max_error if fit.worst_case is None else max(fit.worst_case, fit.max_error)
        rounding = (f" (up to {worst * scale:.3g}{unit} once Blender rounds the keys to float32)"
                    if worst > fit.max_error * (1.0 + 1e-9) else "")
        notes.append(f"{what} has a key on every frame where the tolerance {tol * scale:.3g}{unit} cannot be met; the "
                     f"largest error between frames is {fit.max_error * scale:.3g}{unit}{rounding}, measured at 8 "
                     "samples a frame (at a sharp corner between them it can be somewhat larger)")
    return fit, notes
