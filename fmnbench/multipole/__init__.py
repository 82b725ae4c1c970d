"""Layer 4, the 2-D Laplace fast multipole method on the quad-tree.

Owns the FMM driver (``driver``: ``fmm``, its reusable plan, ``direct`` summation as the
oracle, ``FMMResult``, the expansion order and leaf size for a precision) and the plan itself
(``fmm_plan``: box arrays, sorted points and interaction lists of a tree).

May import: ``core``, ``kernels``, ``tree``.
"""

from .driver import FMMResult, direct, fmm

__all__ = ["FMMResult", "direct", "fmm"]
