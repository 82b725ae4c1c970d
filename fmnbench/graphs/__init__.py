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

from ..core.lazy_exports import lazy_exports

#: Imported on first use (:mod:`fmnbench.core.lazy_exports`): building an FMN imports
#: neither the proximity nor the topology-control families.
_EXPORTS = {name: module for module, names in (
    (".fmn_rules", ("fmn",)),
    (".proximity", ("connectivity_threshold", "delaunay", "gabriel", "restrict", "rgg")),
    (".topology_cones", ("cbtc", "knn", "theta", "yao")),
    (".topology_spanning", ("beta_skeleton", "emst", "lmst", "rng", "xtc")),
) for name in names}

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())

__all__ = ["connectivity_threshold", "delaunay", "fmn", "gabriel", "restrict", "rgg",
           "beta_skeleton", "cbtc", "emst", "knn", "lmst", "rng", "theta", "xtc", "yao"]
