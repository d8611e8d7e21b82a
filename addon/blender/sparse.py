"""The one sparse-key fit of the blender layer (``core.keyfit.fit_keys`` with the
fallback to keys between frames, and notes for the report)."""

from __future__ import annotations


def fit_sparse(f0: float, f1: float, values, slopes, tol: float, error_fn=None, candidates=None, what: str = "keys"):
    """Sparse keys within ``tol`` (``core.keyfit.fit_keys``): keys on whole frames (and
    ``candidates``) first; where the motion turns too fast for that (a sharp corner),
    keys may also sit between frames. Returns (FittedKeys, notes for the report)."""
    from ..core.keyfit import fit_keys

    fit = fit_keys(f0, f1, values, slopes, tol, error_fn=error_fn, candidates=candidates)
    notes = []
    if not fit.within_tolerance:
        fit = fit_keys(f0, f1, values, slopes, tol, error_fn=error_fn, any_frame=True, min_spacing=0.125)
        notes.append(f"{what} needed keys between frames to stay within the tolerance")
        if not fit.within_tolerance:
            notes.append(f"{what} error {fit.max_error:.3g} is above the tolerance {tol:.3g}")
    return fit, notes
