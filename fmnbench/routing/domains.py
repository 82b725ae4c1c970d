"""Local domains: the quad-tree partition of the robots into groups of at most ``size``.

A *domain* is a maximal tree box holding at most ``size`` vertices: a box with at most ``size``
vertices whose parent holds more (or the root, when it holds at most ``size``). A leaf that holds
more than ``size`` vertices (``size`` below the tree's leaf size, or coincident points at the
depth cap) is a domain of its own, so every vertex lies in exactly one domain. A family's *local
subgraph* is its graph induced on a domain (vertices renumbered 0.. in ascending id order).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.graph import Graph
from ..tree.build import QuadTree

__all__ = ["Domains", "local_domains", "induced", "augment"]


@dataclass(frozen=True, eq=False)
class Domains:
    """``boxes`` (K,) the tree box of each domain (pre-order); ``members[k]`` its vertex ids
    (ascending); ``label`` (N,) the domain of each vertex; ``size`` the bound used."""

    tree: QuadTree
    boxes: np.ndarray
    members: tuple
    label: np.ndarray
    size: int

    def __len__(self) -> int:
        return int(self.boxes.size)

    @property
    def sizes(self) -> np.ndarray:
        return np.array([m.size for m in self.members], np.int64)

    def rectangles(self) -> np.ndarray:
        """(K, 4) x0, y0, x1, y1 of each domain's box (for plots)."""
        c, s = self.tree.center[self.boxes], self.tree.side[self.boxes]
        return np.column_stack([c[:, 0] - s / 2, c[:, 1] - s / 2, c[:, 0] + s / 2, c[:, 1] + s / 2])


def local_domains(graph_or_tree, size: int = 50) -> Domains:
    """The domains of a :class:`QuadTree`, or of a graph's tree (``graph.meta["tree"]``, as the
    FMN stores it; other graphs get a quad-tree of their points at the default precision)."""
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
        raise ValueError(f"domain size must be an integer >= 1; got {size!r}")
    if isinstance(graph_or_tree, QuadTree):
        tree = graph_or_tree
    elif isinstance(graph_or_tree, Graph):
        tree = graph_or_tree.meta.get("tree")
        if tree is None:
            from ..tree.build import quadtree

            tree = quadtree(graph_or_tree.points)
    else:
        raise ValueError(f"local_domains needs a Graph or a QuadTree; got "
                         f"{type(graph_or_tree).__name__}")
    n_in = (tree.vertex_end - tree.vertex_start).astype(np.int64)
    fits = (n_in <= size) | tree.is_leaf
    parent_big = np.ones(tree.n_boxes, bool)
    has_parent = tree.parent >= 0
    parent_big[has_parent] = n_in[tree.parent[has_parent]] > size
    boxes = np.flatnonzero(fits & parent_big & (n_in > 0)).astype(np.int32)
    members = tuple(np.sort(tree.box_vertices(b)) for b in boxes)
    label = np.full(len(tree.vertices), -1, np.int64)
    for k, m in enumerate(members):
        label[m] = k
    if (label < 0).any():  # cannot happen for a complete tree; guards the invariant
        raise RuntimeError("some vertices lie in no domain")
    return Domains(tree, boxes, members, label, int(size))


def induced(graph: Graph, vertices) -> Graph:
    """``graph`` induced on ``vertices`` (ascending ids), renumbered 0..len-1; ``meta["ids"]``
    holds the original ids."""
    v = np.asarray(vertices, np.int64)
    pos = np.full(graph.n_nodes, -1, np.int64)
    pos[v] = np.arange(v.size)
    e = pos[graph.edges]
    keep = (e >= 0).all(axis=1)
    return Graph.from_edges(graph.points[v], e[keep], name=graph.name, meta={"ids": v})


def augment(graph: Graph, k: int) -> tuple[Graph, np.ndarray, float]:
    """Add the shortest non-edges needed to make ``graph`` k-edge-connected
    (``networkx.k_edge_augmentation`` over all non-edges, weighted by length). Returns the
    augmented graph, the added edges (A, 2) and their energy Σ d²; ValueError when ``graph`` has
    fewer than k + 1 vertices (no simple graph on them is k-edge-connected)."""
    import networkx as nx

    n = graph.n_nodes
    if n < k + 1:
        raise ValueError(f"a graph on {n} vertices cannot be {k}-edge-connected")
    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(graph.edges.tolist())
    i, j = np.triu_indices(n, 1)
    have = np.zeros((n, n), bool)
    have[graph.edges[:, 0], graph.edges[:, 1]] = True
    free = ~have[i, j]
    d = np.hypot(*(graph.points[i[free]] - graph.points[j[free]]).T)
    avail = [(int(a), int(b), float(w)) for a, b, w in zip(i[free], j[free], d)]
    added = np.array(sorted(tuple(sorted(e)) for e in nx.k_edge_augmentation(
        g, k, avail=avail, partial=False)), np.int64).reshape(-1, 2)
    out = Graph.from_edges(graph.points, np.vstack([graph.edges, added]), name=graph.name,
                           meta=dict(graph.meta))
    if len(added):
        dd = graph.points[added[:, 0]] - graph.points[added[:, 1]]
        energy = float((dd ** 2).sum())
    else:
        energy = 0.0
    return out, added, energy
