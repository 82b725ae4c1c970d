"""Input checks shared by every entry point: clear ``ValueError``s before any kernel runs."""

from __future__ import annotations

import numbers

import numpy as np


def as_points(points, name: str = "points") -> np.ndarray:
    """Return ``points`` as a C-contiguous float64 array of shape (N, 2), N >= 0.

    Raises ValueError naming ``name`` for wrong shapes, non-numeric or non-finite values.
    """
    if points is None:
        raise ValueError(f"{name} is None; expected an array of shape (N, 2)")
    try:
        arr = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric coordinates of shape (N, 2): {exc}") from None
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2); got shape {arr.shape}")
    if not np.isfinite(arr).all():  # find the rows only when something is wrong
        bad = ~np.isfinite(arr).all(axis=1)
        first = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name} has {int(bad.sum())} row(s) with NaN or infinite coordinates "
            f"(first at row {first}: {arr[first].tolist()})"
        )
    return np.ascontiguousarray(arr)


def as_charges(charges, n: int, name: str = "charges") -> np.ndarray:
    """Return real charges as float64 of shape (n,)."""
    try:
        arr = np.asarray(charges, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be real numbers: {exc}") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},) to match the sources; got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or infinite values")
    return np.ascontiguousarray(arr)


def check_radius(r, name: str = "r") -> float:
    """A finite, non-negative radius."""
    if isinstance(r, bool) or not isinstance(r, numbers.Real):
        raise ValueError(f"{name} must be a real number; got {r!r}")
    r = float(r)
    if not np.isfinite(r) or r < 0:
        raise ValueError(f"{name} must be finite and >= 0; got {r}")
    return r


def check_eps(eps) -> float:
    """FMM precision: 0 < eps < 1."""
    if isinstance(eps, bool) or not isinstance(eps, numbers.Real):
        raise ValueError(f"eps must be a real number in (0, 1); got {eps!r}")
    eps = float(eps)
    if not (0.0 < eps < 1.0):
        raise ValueError(f"eps must be in (0, 1); got {eps}")
    return eps


def check_leaf_size(leaf_size) -> int:
    """Leaf size: an integer >= 1."""
    if isinstance(leaf_size, bool) or not isinstance(leaf_size, numbers.Integral):
        if isinstance(leaf_size, float) and leaf_size.is_integer():
            leaf_size = int(leaf_size)
        else:
            raise ValueError(f"leaf_size must be an integer >= 1; got {leaf_size!r}")
    if leaf_size < 1:
        raise ValueError(f"leaf_size must be >= 1; got {leaf_size}")
    return int(leaf_size)


def check_choice(value, choices, name: str):
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}; got {value!r}")
    return value
