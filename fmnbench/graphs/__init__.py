"""Layer 3, graph families on points: each returns a ``core.graph.Graph``.

Owns the proximity families of the paper (``proximity``: RGG, Delaunay, Gabriel, the EMST,
``restrict`` to a radio range, the connectivity threshold) and the FMN's rules
(``fmn_rules``: ``fmn``, its clique variants, bridges and the stable FMN); the exact Delaunay
triangulation of points Qhull refuses (``exact_delaunay``: many scales). A new group of
families (e.g. topology control) gets a module of its own here.

May import: ``core``, ``kernels``, ``tree``.
"""

from .fmn_rules import fmn
from .proximity import connectivity_threshold, delaunay, gabriel, restrict, rgg

__all__ = ["connectivity_threshold", "delaunay", "fmn", "gabriel", "restrict", "rgg"]
