"""fmnbench: fast multipole networks (Huntsman, arXiv 1904.04869) in Taichi.

Public API (re-exports only)::

    import fmnbench as fb
    tree = fb.quadtree(points, eps=0.5e-3)               # adaptive quad-tree (FMMLIB2D rules)
    g = fb.fmn(points, extra_points=charges_xy)          # fast multipole network (Graph)
    res = fb.fmm(sources, charges, targets=robots)       # 2-D Laplace FMM: potential, gradient
    fb.efficiency(fb.restrict(g, 0.14), metric="hop")    # network metrics
"""

from .core.graph import KIND_NAMES, Graph, Kind
from .core.runtime import configure
from .graphs.fmn_rules import fmn
from .graphs.proximity import connectivity_threshold, delaunay, gabriel, restrict, rgg
from .graphs.topology_cones import cbtc, knn, theta, yao
from .graphs.topology_spanning import beta_skeleton, emst, lmst, rng, xtc
from .metrics.field_measures import (
    crossings,
    interference,
    interference_summary,
    physical_degree,
    power_cost,
    transmission_radii,
)
from .metrics.path_efficiency import (
    betweenness,
    degree_distribution,
    efficiency,
    efficiency_per_edge,
    efficiency_per_energy,
    energy_omni,
    energy_uni,
    n_components,
    summary,
)
from .metrics.path_stretch import stretch
from .multipole.driver import FMMResult, direct, fmm
from .routing.domains import augment, induced, local_domains
from .routing.flat import flat_routing
from .routing.geographic import gpsr
from .routing.hierarchical import wide_area
from .routing.r3_plan import r3
from .tree.build import QuadTree, leaf_size_for_eps, quadtree

__version__ = "0.1.0"

__all__ = [
    "KIND_NAMES",
    "FMMResult",
    "Graph",
    "Kind",
    "QuadTree",
    "betweenness",
    "configure",
    "connectivity_threshold",
    "degree_distribution",
    "delaunay",
    "direct",
    "efficiency",
    "efficiency_per_edge",
    "efficiency_per_energy",
    "energy_omni",
    "energy_uni",
    "fmm",
    "fmn",
    "gabriel",
    "leaf_size_for_eps",
    "local_domains",
    "n_components",
    "quadtree",
    "r3",
    "restrict",
    "rgg",
    "summary",
    "wide_area",
    "flat_routing",
    "gpsr",
    # topology control
    "beta_skeleton",
    "cbtc",
    "emst",
    "knn",
    "lmst",
    "rng",
    "theta",
    "xtc",
    "yao",
]
# the topology-control field's measures (issue 20)
__all__ += ["crossings", "interference", "interference_summary", "physical_degree", "power_cost",
            "stretch", "transmission_radii"]
# a domain's local subgraph (issue 24): fb.induced(g, domains.members[k]), fb.augment(sub, F + 1)
__all__ += ["augment", "induced"]
