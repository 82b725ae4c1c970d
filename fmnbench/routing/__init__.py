"""Layer 6, routing over a graph.

Owns local domains (``domains``: maximal tree boxes of at most ``size`` robots, induced
subgraphs, k-edge augmentation), R3's linear programs (``r3_lp``, solved by HiGHS) and its
plan and online reconfiguration (``r3_plan``: ``r3``); hierarchical routing over the domains
(``hierarchical``: ``wide_area``; its exits ``border_tables``, updated after inter-domain
failures by ``border_update``) and its baselines: flat shortest paths recomputed after
failures (``flat``) and GPSR on a planar subgraph (``geographic``: ``gpsr``).

May import: ``core``, ``kernels``, ``tree``, ``graphs``, ``multipole``, ``metrics``.
"""

from .domains import local_domains
from .flat import flat_routing
from .geographic import gpsr
from .hierarchical import wide_area
from .r3_plan import r3

__all__ = ["local_domains", "r3", "wide_area", "flat_routing", "gpsr"]
