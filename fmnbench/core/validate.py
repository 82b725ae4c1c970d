"""Input checks shared by every entry point: clear ``ValueError``s before any kernel runs,
and the working frame (:class:`Frame`) the numerical code computes in.

Working frame
-------------
The tree, FMM, FMN and baselines never compute in the caller's coordinates directly but in
working coordinates ``w = (x - shift) * scale`` (:func:`frame_of`), where ``scale`` is a power
of two and ``shift`` is 0 or a corner coordinate of the bounding box, chosen so that the map is
exact (no rounding) and the box side lies in ``[2**-FRAME_LOW, 2**FRAME_HIGH]``. Floating point
arithmetic commutes exactly with power-of-two scaling as long as nothing overflows or
underflows, and that window keeps squared distances, products of differences and box sides
finite and normal; so results are identical (graphs) or exactly scaled (lengths, gradients)
under rescaling by ``2**k``. Inputs already inside the window (e.g. points in [-1, 1]^2, or at
1e150) get the identity frame and are computed exactly as given.
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass

import numpy as np

#: Largest value of a 32-bit signed integer: the kernels' index type.
INT32_MAX = 2**31 - 1
#: Strictest FMM precision accepted: FMMLIB2D's last table entry. In f64 the FMM attains about
#: 4e-15 relative at best (the direct sum's own rounding), reached near eps = 1e-12; smaller
#: eps only raise the expansion order (and from p = 515, eps ~ 1e-170, the binomials overflow).
EPS_MIN = 0.5e-15
#: The working box side lies in [2**-FRAME_LOW, 2**FRAME_HIGH] (see the module notes).
FRAME_LOW = 64
FRAME_HIGH = 500
#: A box farther than this many box sides (times a power of two <= 2) from the origin is
#: shifted to its corner: the subtraction is then exact (the coordinates share the exponent
#: range of the box corner) and the FMM's box centres keep full precision.
_FAR = 8
#: Warn when the points' spread is below this fraction of their distance from the origin: f64
#: then resolves only a few hundred distinct positions across them.
RESOLUTION_MIN = 1e-13


class PrecisionWarning(UserWarning):
    """The input cannot be resolved well in float64 (results reflect its rounded values)."""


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
    """Return real charges as float64 of shape (n,); complex values are refused."""
    raw = np.asarray(charges) if not isinstance(charges, np.ndarray) else charges
    if np.iscomplexobj(raw):
        raise ValueError(f"{name} must be real numbers; got complex values (dtype {raw.dtype}): "
                         "pass the real part explicitly if that is what you mean")
    try:
        arr = np.asarray(raw, dtype=np.float64)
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
    """FMM precision: ``EPS_MIN <= eps < 1`` (see :data:`EPS_MIN` for the lower bound)."""
    allowed = f"[{EPS_MIN:g}, 1)"
    if isinstance(eps, bool) or not isinstance(eps, numbers.Real):
        raise ValueError(f"eps must be a real number in {allowed}; got {eps!r}")
    eps = float(eps)
    if not (0.0 < eps < 1.0):
        raise ValueError(f"eps must be in {allowed}; got {eps}")
    if eps < EPS_MIN:
        raise ValueError(
            f"eps must be in {allowed}; got {eps:g}, finer than float64 arithmetic can deliver "
            f"(the FMM's error bottoms out near 4e-15 relative)")
    return eps


def check_leaf_size(leaf_size) -> int:
    """Leaf size: an integer >= 1, clamped to :data:`INT32_MAX` (the kernels' index type; no
    box holds more points than that, so the clamp changes no tree)."""
    if isinstance(leaf_size, bool) or not isinstance(leaf_size, numbers.Integral):
        if isinstance(leaf_size, float) and leaf_size.is_integer():
            leaf_size = int(leaf_size)
        else:
            raise ValueError(f"leaf_size must be an integer >= 1; got {leaf_size!r}")
    if leaf_size < 1:
        raise ValueError(f"leaf_size must be >= 1; got {leaf_size}")
    return min(int(leaf_size), INT32_MAX)


def check_count(n: int, name: str = "points") -> int:
    """A point count the kernels can index (32-bit box ranges): ``n <= INT32_MAX``."""
    if n > INT32_MAX:
        raise ValueError(f"too many {name}: {n} > {INT32_MAX} (the kernels index with int32)")
    return int(n)


def check_instance(value, cls, name: str, expected: str | None = None):
    """``value`` if it is a ``cls``, else a ValueError naming ``name`` and the expected type."""
    if not isinstance(value, cls):
        what = expected or getattr(cls, "__name__", str(cls))
        raise ValueError(f"{name} must be a {what}; got {type(value).__name__} {value!r:.60}")
    return value


def as_edge_indices(edges, name: str = "edges") -> np.ndarray:
    """An edge list as an (E, 2) int64 array. Integer arrays and integral floats (3.0) are
    accepted; fractional, NaN/inf, boolean, complex or non-numeric entries are refused."""
    try:
        arr = np.asarray(edges)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be integer vertex indices: {exc}") from None
    if arr.dtype.kind in "iu":
        pass
    elif arr.dtype.kind == "f":
        if arr.size and not (np.isfinite(arr).all() and (arr == np.round(arr)).all()):
            bad = ~(np.isfinite(arr) & (arr == np.round(arr)))
            first = float(arr[bad].ravel()[0])
            raise ValueError(f"{name} must be integer vertex indices; got {first!r}")
        if arr.size and np.abs(arr).max() >= 2.0**63:
            raise ValueError(f"{name} has indices beyond int64")
    elif arr.size == 0:
        arr = arr.astype(np.int64)
    else:
        raise ValueError(f"{name} must be integer vertex indices; got dtype {arr.dtype}")
    arr = arr.astype(np.int64, copy=False)
    if arr.size % 2 or (arr.ndim == 2 and arr.shape[1] != 2) or arr.ndim > 2:
        raise ValueError(f"{name} must have shape (E, 2); got shape {arr.shape}")
    return arr.reshape(-1, 2)


def check_choice(value, choices, name: str):
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}; got {value!r}")
    return value


# ---- the working frame -------------------------------------------------------------------------
@dataclass(frozen=True)
class Frame:
    """The exact affine map ``w = (x - shift) * scale`` into working coordinates (module notes).

    ``scale`` is a power of two ``2**exponent``; ``shift`` (2,) is 0 or a corner coordinate of
    the points' bounding box. ``side`` is the box side in working units (0 when all points
    coincide)."""

    shift: tuple = (0.0, 0.0)
    exponent: int = 0
    side: float = 0.0

    @property
    def scale(self) -> float:
        return math.ldexp(1.0, self.exponent)

    @property
    def is_identity(self) -> bool:
        return self.exponent == 0 and self.shift == (0.0, 0.0)

    @property
    def log_scale(self) -> float:
        """``log(scale)``: ``sum q log|w - w_j| = sum q log|x - x_j| + (sum q) log_scale``."""
        return self.exponent * math.log(2.0)

    def to_work(self, pts: np.ndarray) -> np.ndarray:
        """(N, 2) caller coordinates -> working coordinates (the same array when identity)."""
        if self.is_identity:
            return pts
        w = pts - np.asarray(self.shift) if self.shift != (0.0, 0.0) else pts.copy()
        if self.exponent:
            np.ldexp(w, self.exponent, out=w)
        return np.ascontiguousarray(w)

    def to_caller(self, w: np.ndarray) -> np.ndarray:
        """Working coordinates (or box centres) -> caller coordinates."""
        if self.is_identity:
            return w
        with np.errstate(over="ignore"):  # a box wider than 1.8e308 has infinite corners
            return np.ldexp(w, -self.exponent) + np.asarray(self.shift)

    def length_to_caller(self, length):
        """A working length (or array of lengths) in caller units (inf beyond 1.8e308)."""
        if self.exponent == 0:
            return length
        with np.errstate(over="ignore"):
            return np.ldexp(length, -self.exponent)

    def length_to_work(self, length: float) -> float:
        """A caller length in working units (inf where it would overflow)."""
        if self.exponent == 0:
            return float(length)
        with np.errstate(over="ignore", under="ignore"):
            return float(np.ldexp(float(length), self.exponent))


def _minmax(arrays):
    """Column-wise lower and upper corners of the bounding box of non-empty (N, 2) arrays."""
    # Column-wise reductions: numpy's axis=0 reduction over (N, 2) is ~10x slower.
    lo = np.array([min(a[:, k].min() for a in arrays) for k in (0, 1)])
    hi = np.array([max(a[:, k].max() for a in arrays) for k in (0, 1)])
    return lo, hi


def frame_of(*arrays, warn: bool = True) -> Frame:
    """The working frame of the union of the (N, 2) float64 ``arrays`` (already checked by
    :func:`as_points`); a :class:`PrecisionWarning` when the points' spread is below
    ``RESOLUTION_MIN`` times their distance from the origin (``warn=False``: silent)."""
    return frame_and_box(*arrays, warn=warn)[0]


def frame_and_box(*arrays, warn: bool = True):
    """``(frame, lo, hi)``: :func:`frame_of` and the bounding box corners in the caller's
    coordinates (None when there are no points). The map is exact and monotone, so the box
    of the working points is ``frame.to_work`` of these corners."""
    arrays = [a for a in arrays if len(a)]
    if not arrays:
        return Frame(), None, None
    lo, hi = _minmax(arrays)
    return _frame(lo, hi, warn), lo, hi


def _frame(lo: np.ndarray, hi: np.ndarray, warn: bool) -> Frame:
    with np.errstate(over="ignore"):
        ext = hi - lo  # one rounding; inf only when the box is wider than 1.8e308
    if np.isfinite(ext).all():
        side_raw = float(ext.max())
        if side_raw == 0.0:  # all points coincide: shift them to the origin (exact)
            return Frame(shift=(float(lo[0]), float(lo[1])), exponent=0, side=0.0)
        g = math.frexp(side_raw)[1]  # the side lies in [2**(g-1), 2**g)
    else:
        side_raw = math.inf
        g = math.frexp(float((np.ldexp(hi, -4) - np.ldexp(lo, -4)).max()))[1] + 4
    if warn:
        # An axis along which the points spread, but by less than RESOLUTION_MIN of their
        # distance from the origin on that axis: its coordinates are coarsely rounded.
        mag = np.maximum(np.abs(lo), np.abs(hi))
        with np.errstate(over="ignore"):
            coarse = (ext > 0) & (side_raw < RESOLUTION_MIN * mag)
        if coarse.any():
            k = int(np.argmax(coarse))
            warnings.warn(
                f"the points spread over {side_raw:.3g} at a distance {mag[k]:.3g} from the "
                f"origin: float64 resolves only about {side_raw / np.spacing(mag[k]):.0f} "
                "positions across them, so the results reflect coarsely rounded coordinates "
                "(translate the points nearer the origin before rounding them to float64)",
                PrecisionWarning, stacklevel=3)
    exponent = 0
    if g > FRAME_HIGH:
        exponent = FRAME_HIGH - g
    elif g < -FRAME_LOW:
        exponent = -FRAME_LOW - g
    # Shift an axis whose points all lie at least _FAR * 2**g from 0 to its corner nearest 0:
    # x - corner is then exact (its ulp is at least that of the corner, its size below 2**g).
    far = math.ldexp(float(_FAR), g) if g < 1020 else math.inf
    shift = tuple(float(lo[k]) if lo[k] >= far else float(hi[k]) if hi[k] <= -far else 0.0
                  for k in (0, 1))
    if math.isfinite(side_raw):
        side = math.ldexp(side_raw, exponent)
    else:
        side = float((np.ldexp(hi, exponent) - np.ldexp(lo, exponent)).max())
    return Frame(shift=shift, exponent=exponent, side=side)
