"""fmnbench: fast multipole networks (Huntsman, arXiv 1904.04869) in Taichi.

Public API (re-exports only)::

    import fmnbench as fb
    tree = fb.quadtree(points, eps=0.5e-3)               # adaptive quad-tree (FMMLIB2D rules)
    g = fb.fmn(points, extra_points=charges_xy)          # fast multipole network (Graph)
    res = fb.fmm(sources, charges, targets=robots)       # 2-D Laplace FMM: potential, gradient
    fb.efficiency(fb.restrict(g, 0.14), metric="hop")    # network metrics
"""

from .core import runtime as _runtime  # noqa: F401  (Taichi's banners off before taichi loads)
from .core.frontend import install_at_taichi_import
from .core.lazy_exports import lazy_exports

install_at_taichi_import()  # Taichi's own decorators, when it is imported, check faster

#: Each public name and the module holding it, imported when the name is first read (a
#: script that builds one FMN then imports neither routing nor metrics; see
#: :mod:`fmnbench.core.lazy_exports`).
_EXPORTS = {name: module for module, names in (
    (".core.graph", ("KIND_NAMES", "Graph", "Kind")),
    (".core.runtime", ("configure",)),
    (".graphs.fmn_rules", ("fmn",)),
    (".graphs.proximity", ("connectivity_threshold", "delaunay", "gabriel", "restrict", "rgg")),
    (".graphs.topology_cones", ("cbtc", "knn", "theta", "yao")),
    (".graphs.topology_spanning", ("beta_skeleton", "emst", "lmst", "rng", "xtc")),
    (".metrics.field_measures", (
        "crossings", "interference", "interference_summary", "physical_degree", "power_cost",
        "transmission_radii")),
    (".metrics.path_efficiency", (
        "betweenness", "degree_distribution", "efficiency", "efficiency_per_edge",
        "efficiency_per_energy", "energy_omni", "energy_uni", "n_components", "summary")),
    (".metrics.path_stretch", ("stretch",)),
    (".multipole.driver", ("FMMResult", "direct", "fmm")),
    (".routing.domains", ("augment", "induced", "local_domains")),
    (".routing.flat", ("flat_routing",)),
    (".routing.geographic", ("gpsr",)),
    (".routing.hierarchical", ("wide_area",)),
    (".routing.r3_plan", ("r3",)),
    (".tree.build", ("QuadTree", "leaf_size_for_eps", "quadtree")),
) for name in names}

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())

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
