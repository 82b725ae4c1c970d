"""Layer 5, measures of a graph.

Owns hop and Euclidean efficiency (exact and sampled, bit-parallel BFS and Dial kernels), per
edge and per unit energy, the energies, degrees, betweenness and components
(``path_efficiency``). New measures (interference, stretch, degree measures) get a module of
their own here.

May import: ``core``, ``kernels``, ``tree``, ``graphs``, ``multipole``.
"""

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

__all__ = ["betweenness", "degree_distribution", "efficiency", "efficiency_per_edge",
           "efficiency_per_energy", "energy_omni", "energy_uni", "n_components", "summary"]
