"""The one sparse-key fit of the blender layer (``core.keyfit.fit_keys`` on whole frames,
never more keys than frames, and notes for the report)."""

from __future__ import annotations

import math


def fit_sparse(f0: float, f1: float, values, slopes, tol: float, error_fn=None, candidates=None, what: str = "keys",
               degrees: bool = False):
    """Sparse keys within ``tol`` (``core.keyfit.fit_keys``) on whole frames (and
    ``candidates``): never more keys than frames. Where the motion turns too fast for
    that (a sharp corner), there is a key on every frame and the fit says its largest
    error between frames. ``degrees``: ``tol`` and the errors are angles in radians, shown
    in degrees. Returns (FittedKeys, notes for the report)."""
    from ..core.keyfit import fit_keys

    fit = fit_keys(f0, f1, values, slopes, tol, error_fn=error_fn, candidates=candidates)
    notes = []
    if not fit.within_tolerance:
        scale, unit = (180.0 / math.pi, " deg") if degrees else (1.0, "")
        notes.append(f"{what} has a key on every frame where the tolerance {tol * scale:.3g}{unit} cannot be met; the "
                     f"largest error between frames is {fit.max_error * scale:.3g}{unit}")
    return fit, notes
