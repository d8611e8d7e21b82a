"""Input checks shared by every constructor: clear ``ValueError`` messages."""

from __future__ import annotations

import numpy as np


def as_points(points, name: str = "points", min_count: int = 1, copy: bool = True) -> tuple[np.ndarray, bool]:
    """Return ``points`` as a float64 array (n, d) and whether the input was scalar.

    A 1-D array of n numbers is a scalar channel: it becomes (n, 1).
    ``copy=False``: a float64 input array comes back itself (or a view of it), for a caller
    that only reads it. Raises ``ValueError`` for wrong shapes, too few points, NaN or
    infinities.
    """
    try:
        arr = np.array(points, dtype=float) if copy else np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected numbers, got {type(points).__name__} ({exc})") from None
    scalar = arr.ndim == 1
    if scalar:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(
            f"{name}: expected an array (n,) of scalars or (n, d) of points, got shape {arr.shape}"
        )
    if arr.shape[1] == 0:
        raise ValueError(f"{name}: points must have at least one coordinate, got shape {arr.shape}")
    if arr.shape[0] < min_count:
        raise ValueError(f"{name}: need at least {min_count} points, got {arr.shape[0]}")
    check_finite(arr, name)
    return arr, scalar


def check_finite(arr: np.ndarray, name: str) -> None:
    """Raise ``ValueError`` naming the first non-finite entry of ``arr``."""
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name}: non-finite value {arr[idx]} at index {idx}; remove NaN or infinite values")


def as_parameters(t, name: str = "t") -> np.ndarray:
    """Return ``t`` as a float64 array (any shape); NaN, infinity or anything that is not a
    real number raises ``ValueError``."""
    try:
        arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: parameters must be real numbers, got {t!r}") from None
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: parameters must be finite numbers (found NaN or infinity)")
    return arr


def as_increasing(times, name: str, count: int | None = None) -> np.ndarray:
    """Return ``times`` as a strictly increasing float64 vector, else ``ValueError``."""
    arr = np.asarray(times, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D sequence, got shape {arr.shape}")
    if count is not None and arr.shape[0] != count:
        raise ValueError(f"{name}: expected {count} values, got {arr.shape[0]}")
    check_finite(arr, name)
    if arr.size > 1 and not (np.diff(arr) > 0).all():
        i = int(np.argmax(~(np.diff(arr) > 0)))
        raise ValueError(
            f"{name}: values must be strictly increasing; {name}[{i + 1}] = {arr[i + 1]} "
            f"does not exceed {name}[{i}] = {arr[i]}"
        )
    return arr
