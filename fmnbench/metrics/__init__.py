"""Layer 5, measures of a graph.

Owns hop and Euclidean efficiency (exact and sampled, bit-parallel BFS and Dial kernels), per
edge and per unit energy, the energies, degrees, betweenness and components
(``path_efficiency``; the exact hop totals of small graphs in NumPy, the kernel's numbers
without its compile, and the Morton labels: ``hop_totals``); the topology-control field's
measures: physical degree, interference, power cost, crossings (``field_measures``, on the
box tree of ``box_tree``) and stretch (``path_stretch``). New measures get a module of their
own here.

May import: ``core``, ``kernels``, ``tree``, ``graphs``, ``multipole``.
"""

from .field_measures import (
    crossings,
    interference,
    interference_summary,
    physical_degree,
    power_cost,
    transmission_radii,
)
from .path_efficiency import (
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
from .path_stretch import stretch

__all__ = ["betweenness", "degree_distribution", "efficiency", "efficiency_per_edge",
           "efficiency_per_energy", "energy_omni", "energy_uni", "n_components", "summary"]
__all__ += ["crossings", "interference", "interference_summary", "physical_degree", "power_cost",
            "stretch", "transmission_radii"]
