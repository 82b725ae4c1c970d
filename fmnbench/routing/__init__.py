"""Layer 6, routing over a graph.

Owns local domains (``domains``: maximal tree boxes of at most ``size`` robots, induced
subgraphs, k-edge augmentation), R3's linear programs (``r3_lp``, solved by HiGHS) and its
plan and online reconfiguration (``r3_plan``: ``r3``). Wide-area routing gets a module here.

May import: ``core``, ``kernels``, ``tree``, ``graphs``, ``multipole``, ``metrics``.
"""

from .domains import local_domains
from .r3_plan import r3

__all__ = ["local_domains", "r3"]
