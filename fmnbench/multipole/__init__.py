"""Layer 4, the 2-D Laplace fast multipole method on the quad-tree.

Owns the FMM driver (``driver``: ``fmm``, its reusable plan, ``direct`` summation as the
oracle, ``FMMResult``, the expansion order and leaf size for a precision).

May import: ``core``, ``kernels``, ``tree``.
"""

from .driver import FMMResult, direct, fmm

__all__ = ["FMMResult", "direct", "fmm"]
