"""Layer 3, graph families on points: each returns a ``core.graph.Graph``.

Owns the proximity families of the paper (``proximity``: RGG, Delaunay, Gabriel, the EMST,
``restrict`` to a radio range, the connectivity threshold) and the FMN's rules
(``fmn_rules``: ``fmn``, its clique variants, bridges and the stable FMN); the exact Delaunay
triangulation of points Qhull refuses (``exact_delaunay``: many scales). Topology control is
``topology_spanning`` (EMST, RNG, β-skeleton, XTC, LMST), ``topology_cones`` (Yao, Θ, CBTC,
k-NN), their shared ``topology_links`` (the link order, neighbour rows, Delaunay candidates,
cones) and ``topology_families`` (the families by name).

May import: ``core``, ``kernels``, ``tree``.
"""

from .fmn_rules import fmn
from .proximity import connectivity_threshold, delaunay, gabriel, restrict, rgg
from .topology_cones import cbtc, knn, theta, yao
from .topology_spanning import beta_skeleton, emst, lmst, rng, xtc

__all__ = ["connectivity_threshold", "delaunay", "fmn", "gabriel", "restrict", "rgg",
           "beta_skeleton", "cbtc", "emst", "knn", "lmst", "rng", "theta", "xtc", "yao"]
