"""Layer 2, the adaptive quad-tree of FMMLIB2D.

Owns ``QuadTree`` and its complete build (``build``: ``quadtree``, the leaf-size table, Morton
sort, leaf adjacency), the stable tree of moving points (``stable``: tracked root, split
hysteresis) and its incremental rebuild on the previous step's grid (``incremental``).

May import: ``core``, ``kernels``.
"""

from .build import (
    LEAF_SIZE_TABLE,
    MAX_LEVEL,
    QuadTree,
    box_keys,
    boxes_of_keys,
    leaf_size_for_eps,
    morton_sort,
    quadtree,
    remap_boxes,
)
from .stable import check_split_hysteresis, stable_quadtree

__all__ = ["LEAF_SIZE_TABLE", "MAX_LEVEL", "QuadTree", "box_keys", "boxes_of_keys",
           "check_split_hysteresis", "leaf_size_for_eps", "morton_sort", "quadtree",
           "remap_boxes", "stable_quadtree"]
