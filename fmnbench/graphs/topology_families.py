"""The topology-control families by name, for the CLI, sweeps, ``scale`` and motion studies.

``build_topology(name, points, r=None, k=6, beta=1.5, alpha=2π/3, shrink_back=False)`` builds
one of :data:`TOPOLOGY`; the families of :data:`NEEDS_RANGE` need a finite radio range ``r``
(the others take ``r = None`` as unlimited).
"""

from __future__ import annotations

import math

from ..core.graph import Graph
from ..core.validate import check_choice
from .topology_cones import cbtc, knn, theta, yao
from .topology_spanning import beta_skeleton, emst, lmst, rng, xtc

__all__ = ["TOPOLOGY", "NEEDS_RANGE", "build_topology", "topology_label"]

#: Command-line names of the topology-control families.
TOPOLOGY = ("emst", "rng", "beta", "xtc", "lmst", "lmst-i", "yao", "theta", "cbtc", "knn",
            "mknn")
#: Families defined only under a finite radio range.
NEEDS_RANGE = ("lmst", "lmst-i", "cbtc")


def build_topology(name: str, points, r=None, k: int = 6, beta: float = 1.5,
                   alpha: float = 2 * math.pi / 3, shrink_back: bool = False) -> Graph:
    """The family ``name`` of :data:`TOPOLOGY` on ``points`` within ``r`` (None: unlimited;
    ``k``: cones of Yao/Θ and neighbours of k-NN; ``beta``: the β-skeleton; ``alpha`` and
    ``shrink_back``: CBTC)."""
    check_choice(name, TOPOLOGY, "family")
    if name in NEEDS_RANGE and r is None:
        raise ValueError(f"family {name} needs a finite radio range r")
    if name == "emst":
        return emst(points, r)
    if name == "rng":
        return rng(points, r)
    if name == "beta":
        return beta_skeleton(points, beta, r)
    if name == "xtc":
        return xtc(points, r)
    if name in ("lmst", "lmst-i"):
        return lmst(points, r, "union" if name == "lmst" else "intersection")
    if name == "yao":
        return yao(points, k, r)
    if name == "theta":
        return theta(points, k, r)
    if name == "cbtc":
        return cbtc(points, r, alpha, shrink_back=shrink_back)
    return knn(points, k, r, mutual=name == "mknn")


def topology_label(name: str, k: int = 6, beta: float = 1.5) -> str:
    """A short display label: ``"EMST"``, ``"YAO6"``, ``"BETA1.5"``, ``"LMST∩"``, ..."""
    check_choice(name, TOPOLOGY, "family")
    return {"emst": "EMST", "rng": "RNG", "beta": f"BETA{beta:g}", "xtc": "XTC", "lmst": "LMST",
            "lmst-i": "LMST∩", "yao": f"YAO{k}", "theta": f"THETA{k}", "cbtc": "CBTC",
            "knn": f"KNN{k}", "mknn": f"MKNN{k}"}[name]
